"""The validation report: both models side by side, cost against accuracy, where methods fail.

`build_report(out, quick=...)` computes every section with the functions of
`comparisons.agreement`, `comparisons.reduced_methods`, `comparisons.thinfilm_methods` and
`comparisons.predict` (the same code paths the tests assert), draws the figures as PNG files
and writes ``index.html`` beside them, and ``numbers.json`` with the report's scalar numbers.
It returns a `ReportResult`: the page's path and every number the report states.
"""

from __future__ import annotations

import dataclasses
import html
import json
import math
import pathlib
import platform
import time
from importlib import metadata

import numpy as np
from matplotlib.colors import ListedColormap

import reduced
import thinfilm
from reduced import Scene, theory
from reduced.plotting import pyplot

from . import agreement, fit_methods, predict, reduced_methods, thinfilm_methods
from .html import table


@dataclasses.dataclass(frozen=True, kw_only=True)
class ReportSettings:
    """How much to compute: `quick()` for the test suite, `full()` for the real report."""

    n_cells: int
    fig3_theta_r: tuple
    k_ev_series: tuple
    map_k_ev: tuple
    map_theta_r: tuple
    wp_cells: tuple
    wp_rtols: tuple
    wp_reference_cells: int
    failure_k_ev: tuple
    failure_theta_r: tuple
    failure_timeout: float
    explicit_cells: tuple

    @classmethod
    def quick(cls) -> ReportSettings:
        return cls(
            n_cells=50,
            fig3_theta_r=(0.0, 0.16, 0.32),
            k_ev_series=(1e-4, 1e-3, 1e-2),
            map_k_ev=(1e-4, 1e-3, 1e-2),
            map_theta_r=(0.1, 0.25),
            wp_cells=(25, 50),
            wp_rtols=(1e-4, 1e-5),
            wp_reference_cells=100,
            failure_k_ev=(1e-7, 1e-4, 1e-2),
            failure_theta_r=(0.2,),
            failure_timeout=1.0,
            explicit_cells=(16, 32),
        )

    @classmethod
    def full(cls) -> ReportSettings:
        return cls(
            n_cells=100,
            fig3_theta_r=(0.0, 0.08, 0.16, 0.24, 0.32, 0.4),
            k_ev_series=(1e-4, 3e-4, 1e-3, 3e-3, 1e-2),
            map_k_ev=(1e-4, 3e-4, 1e-3, 3e-3, 1e-2),
            map_theta_r=(0.08, 0.16, 0.24, 0.32),
            wp_cells=(25, 50, 100, 200),
            wp_rtols=(1e-4, 1e-5, 1e-6),
            wp_reference_cells=400,
            failure_k_ev=tuple(np.geomspace(1e-8, 1e-1, 8)),
            failure_theta_r=(0.1, 0.2, 0.3),
            failure_timeout=5.0,
            explicit_cells=(16, 32, 64),
        )


def _versions() -> dict:
    names = ("multiring", "numpy", "scipy", "xarray", "py-pde", "numba", "matplotlib", "h5netcdf")
    out = {"python": platform.python_version()}
    for name in names:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


def cell_edges(centres, log: bool = False) -> np.ndarray:
    """Edges of the cells around grid points (midpoints; geometric midpoints if `log`)."""
    x = np.log(np.asarray(centres, dtype=float)) if log else np.asarray(centres, dtype=float)
    if x.size == 1:
        edges = np.array([x[0] - 0.5, x[0] + 0.5])
    else:
        mid = 0.5 * (x[1:] + x[:-1])
        edges = np.concatenate([[2 * x[0] - mid[0]], mid, [2 * x[-1] - mid[-1]]])
    return np.exp(edges) if log else edges


def _fmt(x, spec=".3g"):
    if isinstance(x, (float, np.floating)) and not math.isfinite(x):
        return "-" if math.isnan(x) else "inf"
    return format(x, spec)


@dataclasses.dataclass(frozen=True)
class ReportResult:
    """What `build_report` made: the page, and the numbers it states (Datasets and scalars)."""

    path: pathlib.Path
    numbers: dict


def _scalars(numbers: dict) -> dict:
    """The JSON-safe part of the report's numbers (floats, ints, strings and tuples of them)."""
    out = {}
    for key, value in numbers.items():
        if isinstance(value, (int, float, str)):
            out[key] = value
        elif isinstance(value, tuple) and all(isinstance(v, (int, float)) for v in value):
            out[key] = list(value)
    return out


class Report:
    """Collects sections (HTML) and figures while the report is computed."""

    def __init__(self, out: pathlib.Path):
        self.out = out
        self.parts: list[str] = []
        self.numbers: dict = {}

    def figure(self, fig, name: str, caption: str):
        plt = pyplot()
        fig.savefig(self.out / name, dpi=110)
        plt.close(fig)
        self.parts.append(
            f'<figure><img src="{name}" alt="{html.escape(caption)}">'
            f"<figcaption>{html.escape(caption)}</figcaption></figure>"
        )

    def text(self, markup: str):
        self.parts.append(markup)


def section_rings(rep: Report, s: ReportSettings, progress):
    plt = pyplot()
    rep.text(
        "<h2>1. Ring positions: reduced model against thin film</h2>"
        f"<p>Thin film at N = {s.n_cells} cells, angle measured by a parabola fitted to the film "
        f"(<code>angle='{agreement.COMPARISON_ANGLE}'</code>). "
        "Relative differences of the first four pinning radii.</p>"
    )
    scenes = [Scene(theta_r=t) for t in s.fig3_theta_r]
    edges = np.linspace(0.0, 1.0, 101)
    cols = min(3, len(scenes))
    rows = math.ceil(len(scenes) / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 3.4 * rows), constrained_layout=True, squeeze=False)
    table_rows = []
    for ax, scene in zip(axes.flat, scenes):
        red, film, message = agreement.run_both(scene, n_cells=s.n_cells)
        mu_red = reduced.deposit_profile(red, edges)
        ax.step(mu_red.radius, mu_red.values, where="mid", color="k", lw=1, label="reduced")
        if film is not None:
            ax.step(
                mu_red.radius,
                agreement.film_deposit_profile(film, edges),
                where="mid",
                color="C1",
                lw=1,
                label="thin film",
            )
        ax.set(
            yscale="log",
            xlabel=r"$r/R_0$",
            ylabel=r"$\mu$ (per $R_0^2$)",
            title=rf"$\theta_R$={scene.theta_r}, $k_{{ev}}$=1e-3",
        )
        ax.legend(fontsize=7)
        diff = agreement.ring_difference(red, film)
        table_rows.append([scene.theta_r, scene.k_ev] + [_fmt(d, ".2e") for d in diff] + [message[:60]])
        if progress:
            progress.update()
    for ax in list(axes.flat)[len(scenes) :]:
        ax.set_visible(False)
    rep.figure(
        fig,
        "rings_overlay.png",
        "Deposit profiles (annulus means, 100 bins) of the paper's Fig. 3 scenes: reduced model and thin film.",
    )
    rep.text(table(["theta_R", "k_ev", "ring 1", "ring 2", "ring 3", "ring 4", "thin-film outcome"], table_rows))
    series = agreement.comparison_table([Scene(k_ev=k) for k in s.k_ev_series], n_cells=s.n_cells, progress=progress)
    fig, ax = plt.subplots(figsize=(6, 4), constrained_layout=True)
    for ring in range(1, 4):
        ax.loglog(series.k_ev, np.abs(series.relative_difference[:, ring]), "o-", label=f"ring {ring + 1}")
    ax.axhline(0.02, color="C3", ls="--", lw=1, label="2 %")
    ax.set(
        xlabel=r"$k_{ev}$",
        ylabel="|thin film / reduced - 1| of the pinning radius",
        title=r"$\theta_R$=0.2, $\theta_0=\theta_e$=0.4",
    )
    ax.legend(fontsize=8)
    rep.figure(fig, "rings_vs_kev.png", "Ring-radius difference between the models against the evaporation rate.")
    rep.text(
        table(
            ["k_ev", "ring 2", "ring 3", "ring 4", "max deviation from parabola"],
            [
                [_fmt(k)]
                + [_fmt(d, ".2e") for d in series.relative_difference.values[i, 1:]]
                + [_fmt(float(series.max_profile_deviation[i]))]
                for i, k in enumerate(s.k_ev_series)
            ],
        )
    )
    rep.numbers["ring_difference_by_k_ev"] = series


def section_profile(rep: Report, s: ReportSettings, progress):
    plt = pyplot()
    rep.text(
        "<h2>2. The parabolic-profile check</h2><p>Largest |h - parabola| / H of the same volume and radius "
        "over the film, against time and over (k_ev, theta_R).</p>"
    )
    fig, ax = plt.subplots(figsize=(6, 4), constrained_layout=True)
    maxima = []
    for k in s.k_ev_series:
        ds = thinfilm.simulate(Scene(k_ev=k, alpha=math.inf, theta_r=0.0), n_cells=s.n_cells, progress=False)
        ax.semilogy(ds.time, ds.profile_deviation_max, label=rf"$k_{{ev}}$={k:g}")
        maxima.append(agreement.deviation_at(ds, 0.5))
        if progress:
            progress.update()
    ax.set(
        xlabel=r"$t/\tau_{ev}$", ylabel=r"max $|h-h_{parabola}|/H$", title="pinned drop (alpha = inf), to V = 0.01 V0"
    )
    ax.legend(fontsize=8)
    rep.figure(fig, "deviation_vs_time.png", "Deviation of the thin film from the parabola during drying, pinned line.")
    slope = agreement.deviation_slope(s.k_ev_series, maxima)
    rep.numbers["deviation_slope"] = slope
    rep.text(
        f"<p>Pinned drop at V = V0/2: the deviation scales as k_ev^{slope:.2f} "
        f"({', '.join(f'{m:.2g}' for m in maxima)} at k_ev = {', '.join(f'{k:g}' for k in s.k_ev_series)}).</p>"
    )
    vmap = agreement.validity_map(s.map_k_ev, s.map_theta_r, n_cells=s.n_cells, progress=progress)
    fig, axes = plt.subplots(1, 2, figsize=(11, 4), constrained_layout=True)
    for ax, name, title in zip(
        axes,
        ("max_profile_deviation", "ring_difference"),
        ("max deviation from the parabola", "largest ring-radius difference"),
    ):
        values = vmap[name].values
        shown = np.log10(np.where(values > 0, values, np.nan))  # zero (agreement) and NaN (no run) blank
        mesh = ax.pcolormesh(cell_edges(vmap.theta_r / 0.4), cell_edges(vmap.k_ev, log=True), shown, cmap="viridis")
        fig.colorbar(mesh, ax=ax, label=f"log10 {title}")
        if np.isfinite(vmap.ring_difference).sum() >= 4 and len(s.map_theta_r) >= 2 and len(s.map_k_ev) >= 2:
            ax.contour(vmap.theta_r / 0.4, vmap.k_ev, vmap.ring_difference, levels=[0.02], colors="C3")
        ax.set(
            yscale="log", xlabel=r"$\theta_R/\theta_e$", ylabel=r"$k_{ev}$", title=f"{title} (red: 2 % ring difference)"
        )
    rep.figure(
        fig,
        "validity_map.png",
        "Validity map of the reduced model: where the thin film departs from the parabola and moves the rings.",
    )
    rep.numbers["validity_map"] = vmap


def section_cost(rep: Report, s: ReportSettings, progress, quick: bool):
    plt = pyplot()
    rep.text("<h2>3. Speed against accuracy</h2>")
    wp = reduced_methods.work_precision(
        our_rtols=np.geomspace(1e-4, 1e-12, 5 if quick else 9),
        scipy_rtols=np.geomspace(1e-4, 1e-9, 3 if quick else 6),
        repeats=2 if quick else 5,
        timeout=5.0 if quick else 20.0,
    )
    analytic = reduced_methods.analytic_points()
    fig, ax = plt.subplots(figsize=(7, 5), constrained_layout=True)
    for i, method in enumerate(dict.fromkeys(wp.method.values)):
        sel = wp.method.values == method
        err = np.clip(wp.error.values[sel], 1e-16, None)
        ax.loglog(wp.wall_time.values[sel], err, "o-", color=f"C{i}", label=method)
    for point in analytic:
        ax.loglog(point["wall_time"], max(point["error"], 1e-16), "*", ms=12, label=point["formula"])
    ax.axhline(1e-6, color="0.6", ls=":", lw=1)
    ax.set(
        xlabel="wall time of one run (s)",
        ylabel="largest relative error of the ring radii",
        title="reduced model, default scene (error against rtol=1e-13)",
    )
    ax.legend(fontsize=7)
    rep.figure(
        fig,
        "work_precision_reduced.png",
        "Work-precision of the reduced model's integrators; stars: analytic formulas at zero cost.",
    )
    rep.numbers["work_precision_reduced"] = wp
    rep.numbers["analytic_points"] = analytic
    rep.text(
        table(
            ["formula", "error against simulation", "cost (s)"],
            [[p["formula"], _fmt(p["error"]), _fmt(p["wall_time"])] for p in analytic],
        )
    )
    twp = thinfilm_methods.work_precision(
        n_cells=s.wp_cells, rtols=s.wp_rtols, reference_cells=s.wp_reference_cells, progress=progress
    )
    fig, axes = plt.subplots(1, 2, figsize=(11, 4), constrained_layout=True)
    for ax, name in zip(axes, ("ring_error", "profile_error")):
        for j, rtol in enumerate(s.wp_rtols):
            sel = twp.rtol.values == rtol
            ax.loglog(
                twp.wall_time.values[sel],
                np.clip(twp[name].values[sel], 1e-16, None),
                "o-",
                color=f"C{j}",
                label=f"rtol={rtol:g}",
            )
            for n, x, y in zip(twp.n_cells.values[sel], twp.wall_time.values[sel], twp[name].values[sel]):
                ax.annotate(f"N={n}", (x, max(y, 1e-16)), fontsize=7)
        ax.set(
            xlabel="wall time (s)", ylabel=twp[name].attrs["long_name"], title=f"thin film: {name.replace('_', ' ')}"
        )
        ax.legend(fontsize=7)
    rep.figure(
        fig,
        "work_precision_thinfilm.png",
        f"Thin film against grid size and tolerance; reference N={s.wp_reference_cells}, rtol=1e-7.",
    )
    rep.numbers["work_precision_thinfilm"] = twp


def section_failures(rep: Report, s: ReportSettings, progress):
    plt = pyplot()
    rep.text("<h2>4. Where methods fail</h2>")
    fmap = reduced_methods.failure_map(
        k_evs=np.asarray(s.failure_k_ev), theta_rs=s.failure_theta_r, timeout=s.failure_timeout, progress=progress
    )
    cmap = ListedColormap(["#4a90c2", "#e6a23c", "#c0392b", "#7f7f7f"])
    fig, axes = plt.subplots(
        1, len(s.failure_theta_r), figsize=(5 * len(s.failure_theta_r), 3.5), constrained_layout=True, squeeze=False
    )
    for ax, theta_r in zip(axes[0], s.failure_theta_r):
        data = fmap.outcome.sel(theta_r=theta_r).values
        ax.pcolormesh(
            np.arange(fmap.sizes["k_ev"] + 1), np.arange(fmap.sizes["method"] + 1), data, cmap=cmap, vmin=-0.5, vmax=3.5
        )
        ax.set_xticks(
            np.arange(fmap.sizes["k_ev"]) + 0.5, [f"{k:.0e}" for k in fmap.k_ev.values], rotation=45, fontsize=7
        )
        ax.set_yticks(np.arange(fmap.sizes["method"]) + 0.5, fmap.method.values, fontsize=7)
        ax.set(xlabel=r"$k_{ev}$", title=rf"$\theta_R$={theta_r}")
    rep.figure(
        fig,
        "failure_map.png",
        f"Outcome of each reduced-model integrator (blue ok, orange wrong, red failed, grey "
        f"stalled) at rtol=1e-8, pinned stick (alpha = inf), "
        f"timeout {s.failure_timeout:g} s; wrong = count of distinct rings or a radius (R > 0.01 R0) "
        "off by more than 1e-3.",
    )
    rep.numbers["failure_map"] = fmap
    stab = thinfilm_methods.explicit_stability(n_cells=s.explicit_cells)
    rep.text(
        "<p>py-pde's explicit Euler on the pinned thin film (k_ev = 1e-3): stable only below dt* = 2/lambda, "
        "with lambda ~ N^4; the steps it would need to dry the drop:</p>"
        + table(
            ["N", "lambda (1/tau_ev)", "steps to t = tau_ev"] + [f"dt = {f:g} dt*" for f in stab.dt_factor.values],
            [
                [int(n), _fmt(float(stab.largest_rate[i])), _fmt(float(stab.steps_to_dry[i]))]
                + ["stable" if x else "blows up" for x in stab.stable.values[i]]
                for i, n in enumerate(stab.n_cells.values)
            ],
        )
    )
    rep.numbers["explicit_stability"] = stab
    study = reduced_methods.alpha_threshold_study()
    alpha_s = reduced_methods.simulated_alpha_threshold(study)
    alpha_star = study.attrs["alpha_threshold_eq16"]
    fig, ax = plt.subplots(figsize=(6.5, 4.2), constrained_layout=True)
    ax.loglog(study.alpha, study.first_ring_creep, "o", label="simulated creep of the first stick")
    ax.loglog(study.alpha, study.creep_estimate, "-", label=r"estimate $\alpha^*(1-x^2)^2/3(1+\alpha)$")
    ax.axvline(alpha_star, color="C3", ls="--", label=rf"Eq. 16 threshold $\alpha^*$={alpha_star:.0f}")
    ax.axhline(
        -math.log(1 - study.attrs["ring_spacing_eq15"]), color="0.5", ls=":", label="creep = ring spacing (Eq. 15)"
    )
    ax.set(
        xlabel=r"stick friction $\alpha$",
        ylabel=r"$\ln(R_{pin}/R_{depin})$ of the first ring",
        title=rf"$k_{{ev}}$={study.attrs['scene_k_ev']:g}, $\theta_R$={study.attrs['scene_theta_r']}",
    )
    ax.legend(fontsize=7)
    rep.figure(
        fig,
        "alpha_threshold.png",
        "With finite alpha the stuck line creeps; below the Eq. 16 threshold the first ring smears over more "
        "than a ring spacing.",
    )
    rep.text(
        f"<p>Eq. 16 threshold alpha* = {alpha_star:.4g}; simulated (first ring creeps past one ring spacing) "
        f"{alpha_s:.4g}, ratio {alpha_s / alpha_star:.3g}. The paper's alpha = 100 pins the line (alpha >= alpha*) "
        f"only for k_ev >= {alpha_100_k_ev():.3g} (theta_R = 0.2, theta_0 = theta_e = 0.4).</p>"
    )
    rep.numbers["alpha_threshold"] = (alpha_star, alpha_s)


def alpha_100_k_ev(alpha: float = 100.0, scene: Scene | None = None) -> float:
    """The k_ev below which a stick friction alpha no longer pins (Eq. 16; g is linear in k_ev)."""
    scene = Scene() if scene is None else scene
    theta = scene.theta_c if scene.theta_r < scene.theta_c else scene.theta_r
    g_per_k_ev = float(theory.g(scene.replace(k_ev=1.0), theta))
    return 1.0 / ((1.0 + 4.0 * alpha) * g_per_k_ev)


def section_predict(rep: Report):
    rep.text(
        "<h2>5. Model no more than a scene needs</h2><p><code>multiring predict</code> answers with the "
        "cheapest model valid for the scene and tolerance:</p>"
    )
    rows = []
    for scene, tol in ((Scene(), 1e-2), (Scene(k_ev=0.01, theta_r=0.3), 1e-2), (Scene(k_ev=0.01, theta_r=0.3), 1e-3)):
        for question in predict.QUESTIONS:
            if question in ("deposit_profile",):
                continue
            p = predict.predict(scene, question, tol, thin_film_cells=50)
            answer = p.answer
            if isinstance(answer, np.ndarray):
                answer = np.array2string(answer[:4], precision=4) + (" ..." if answer.size > 4 else "")
            elif isinstance(answer, float):
                answer = f"{answer:.6g}"
            rows.append(
                [
                    f"theta_R={scene.theta_r}, k_ev={scene.k_ev:g}",
                    tol,
                    question,
                    answer,
                    p.model,
                    _fmt(p.seconds),
                    p.reason,
                ]
            )
    rep.text(table(["scene", "tolerance", "question", "answer", "model", "cost (s)", "why"], rows))


STYLE = """body{font-family:sans-serif;max-width:1150px;margin:2em auto;color:#222}
table{border-collapse:collapse;margin:1em 0;font-size:0.85em}td,th{border:1px solid #bbb;padding:3px 7px}
figure{margin:1.5em 0}img{max-width:100%}figcaption{font-size:0.9em;color:#444}code{background:#f2f2f2}"""


def build_report(out, quick: bool = False, progress: bool = True) -> ReportResult:
    """Compute the report and write ``index.html``, its figures and ``numbers.json`` into `out`."""
    from tqdm.auto import tqdm

    out = pathlib.Path(out)
    out.mkdir(parents=True, exist_ok=True)
    settings = ReportSettings.quick() if quick else ReportSettings.full()
    start = time.perf_counter()
    rep = Report(out)
    total = (
        len(settings.fig3_theta_r)
        + 2 * len(settings.k_ev_series)
        + len(settings.map_k_ev) * len(settings.map_theta_r)
        + len(settings.wp_cells) * len(settings.wp_rtols)
        + 5 * len(settings.failure_k_ev) * len(settings.failure_theta_r)
        + fit_methods.fit_report_steps(settings)
        + agreement.deposit_scene_count(settings)
    )
    bar = tqdm(total=total, desc="multiring report", disable=None if progress else True)
    section_rings(rep, settings, bar)
    section_profile(rep, settings, bar)
    section_cost(rep, settings, bar, quick)
    section_failures(rep, settings, bar)
    section_predict(rep)
    fit_methods.section_fit(rep, settings, bar)
    agreement.section_deposits(rep, settings, bar)
    bar.close()
    scene = Scene()
    head = (
        f"<h1>multiring validation report{' (quick mode)' if quick else ''}</h1>"
        f"<p>Built in {time.perf_counter() - start:.0f} s. Base scene: {html.escape(str(scene))}; "
        "C = 10 is an assumed value (the paper gives none). Units: lengths R0, volumes V0, times tau_ev.</p>"
        + table(["package", "version"], sorted(_versions().items()))
    )
    (out / "index.html").write_text(
        f"<!doctype html><html><head><meta charset='utf-8'><title>multiring report</title>"
        f"<style>{STYLE}</style></head><body>{head}{''.join(rep.parts)}</body></html>"
    )
    rep.numbers["seconds"] = time.perf_counter() - start
    (out / "numbers.json").write_text(json.dumps(_scalars(rep.numbers), indent=1, allow_nan=True))
    return ReportResult(out / "index.html", rep.numbers)
