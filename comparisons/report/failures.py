"""Section 4: where methods fail: integrators over k_ev, explicit Euler on the film, stick friction."""

from __future__ import annotations

import math

import numpy as np
import xarray as xr
from matplotlib.colors import BoundaryNorm, ListedColormap
from matplotlib.patches import Patch

from reduced import Scene, theory
from reduced.plotting import pyplot

from .. import reduced_methods, thinfilm_methods
from ..reduced_methods import Verdict
from . import html
from .progress import stage, update
from .settings import ReportSettings
from .text import fmt, sci, span

TITLE = "4. Where methods fail"
ANCHOR = "failures"
#: the failure map's colours, one per `reduced_methods.Verdict`, in its order
VERDICT_COLOURS = ("#4a90c2", "#e6a23c", "#c0392b", "#7f7f7f")


def alpha_100_k_ev(alpha: float = 100.0, scene: Scene | None = None) -> float:
    """The k_ev below which a stick friction alpha no longer pins (Eq. 16; g is linear in k_ev)."""
    scene = Scene() if scene is None else scene
    theta = scene.theta_c if scene.theta_r < scene.theta_c else scene.theta_r
    g_per_k_ev = float(theory.g(scene.replace(k_ev=1.0), theta))
    return 1.0 / ((1.0 + 4.0 * alpha) * g_per_k_ev)


# ----------------------------------------------------------------------------- compute
def _stability_variables(stab: xr.Dataset) -> dict:
    return {
        "euler_stable": (("n_cells", "dt_factor"), stab.stable.values.astype(np.int8),
                         {"units": "1", "long_name": "1: explicit Euler stayed finite and non-negative"}),
        "largest_rate": ("n_cells", stab.largest_rate.values, stab.largest_rate.attrs),
        "steps_to_dry": ("n_cells", stab.steps_to_dry.values, stab.steps_to_dry.attrs),
    }  # fmt: skip


def _alpha_variables(study: xr.Dataset) -> dict:
    alpha_star = study.attrs["alpha_threshold_eq16"]
    return {
        "first_ring_creep": ("alpha", study.first_ring_creep.values, study.first_ring_creep.attrs),
        "creep_estimate": ("alpha", study.creep_estimate.values, study.creep_estimate.attrs),
        "ring_count": ("alpha", study.ring_count.values, study.ring_count.attrs),
        "alpha_threshold_eq16": ((), alpha_star, {"units": "1", "long_name": "Eq. 16 pinning threshold alpha*"}),
        "alpha_threshold_simulated": ((), reduced_methods.simulated_alpha_threshold(study), {
            "units": "1", "long_name": "alpha below which the first ring creeps past one ring spacing"}),
        "alpha_100_k_ev": ((), alpha_100_k_ev(), {
            "units": "1", "long_name": "k_ev below which alpha = 100 no longer pins (Eq. 16, paper's scene)"}),
    }  # fmt: skip


def compute_failures(settings: ReportSettings, progress=None) -> xr.Dataset:
    """The failure map of the reduced model's integrators, explicit Euler's stability on the
    thin film (over ``n_cells`` and ``dt_factor``) and the creep of a finite stick friction
    (over ``alpha``), with the thresholds of Eq. 16."""
    methods = (reduced_methods.OURS,) + reduced_methods.SCIPY_METHODS
    bar = stage(progress, "failure map", len(methods) * len(settings.failure_k_ev) * len(settings.failure_theta_r))
    fmap = reduced_methods.failure_map(
        k_evs=np.asarray(settings.failure_k_ev),
        theta_rs=settings.failure_theta_r,
        timeout=settings.failure_timeout,
        progress=bar,
    )
    bar = stage(progress, "explicit Euler and stick friction", 2, "studies")
    stab = thinfilm_methods.explicit_stability(n_cells=settings.explicit_cells)
    update(bar)
    study = reduced_methods.alpha_threshold_study()
    update(bar)
    ds = fmap.rename_vars(wall_time="failure_wall_time").assign(_stability_variables(stab))
    ds = ds.assign(_alpha_variables(study)).assign_coords(
        n_cells=stab.n_cells.values,
        dt_factor=stab.dt_factor.values,
        alpha=("alpha", study.alpha.values, study.alpha.attrs),
    )
    attrs = {("failure_alpha" if key == "alpha" else key): value for key, value in fmap.attrs.items()}
    attrs.update(euler_k_ev=stab.attrs["k_ev"], euler_steps=stab.attrs["n_steps"])
    attrs.update({f"study_{key}": value for key, value in study.attrs.items() if key.startswith("scene_")})
    attrs["ring_spacing_eq15"] = study.attrs["ring_spacing_eq15"]
    ds.attrs = attrs
    return ds


# ----------------------------------------------------------------------------- draw
def draw_failure_map(ds: xr.Dataset):
    """Each integrator's verdict over k_ev, one panel per theta_R, every verdict in the legend."""
    plt = pyplot()
    verdicts = list(Verdict)
    cmap = ListedColormap(VERDICT_COLOURS[: len(verdicts)])
    norm = BoundaryNorm(np.arange(len(verdicts) + 1) - 0.5, cmap.N)
    panels = ds.sizes["theta_r"]
    fig, axes = plt.subplots(1, panels, figsize=(4.6 * panels + 1.6, 4.0), constrained_layout=True, squeeze=False)
    for ax, theta_r in zip(axes[0], ds.theta_r.values):
        data = ds.outcome.sel(theta_r=theta_r).values
        ax.pcolormesh(np.arange(ds.sizes["k_ev"] + 1), np.arange(ds.sizes["method"] + 1), data, cmap=cmap, norm=norm)
        ax.set_xticks(np.arange(ds.sizes["k_ev"]) + 0.5, [f"{k:.0e}" for k in ds.k_ev.values], rotation=45, fontsize=7)
        ax.set_yticks(np.arange(ds.sizes["method"]) + 0.5, ds.method.values, fontsize=7)
        ax.set(xlabel=r"evaporation rate $k_\mathrm{ev}$ (1)", title=rf"$\theta_R$ = {theta_r:g}")
    axes[0][0].set_ylabel("integrator")
    fig.legend(
        handles=[Patch(color=VERDICT_COLOURS[int(v)], label=f"{v.name.lower()}: {v.message}") for v in verdicts],
        loc="outside lower center",
        ncol=2,
        fontsize=7,
        frameon=False,
    )
    return fig


def draw_alpha_threshold(ds: xr.Dataset):
    """The first ring's creep against the stick friction, with Eq. 16's estimate and threshold."""
    plt = pyplot()
    alpha_star = float(ds.alpha_threshold_eq16)
    fig, ax = plt.subplots(figsize=(6.5, 4.2), constrained_layout=True)
    ax.loglog(ds.alpha, ds.first_ring_creep, "o", label="simulated creep of the first stick")
    ax.loglog(ds.alpha, ds.creep_estimate, "-", label=r"estimate $\alpha^*(1-x^2)^2/3(1+\alpha)$")
    ax.axvline(alpha_star, color="C3", ls="--", label=rf"Eq. 16 threshold $\alpha^*$ = {alpha_star:.0f}")
    ax.axhline(-math.log(1 - ds.attrs["ring_spacing_eq15"]), color="0.5", ls=":", label="creep = ring spacing (Eq. 15)")
    scene = f"$k_\\mathrm{{ev}}$ = {ds.attrs['study_scene_k_ev']:g}, $\\theta_R$ = {ds.attrs['study_scene_theta_r']:g}"
    ax.set(
        xlabel=r"stick friction $\alpha$ (1)",
        ylabel=r"creep $\ln(R_\mathrm{pin}/R_\mathrm{depin})$ of the first ring (1)",
        title=scene,
    )
    ax.legend(fontsize=7)
    return fig


def draw_failures(ds: xr.Dataset) -> dict:
    """Figure name -> Figure of section 4."""
    return {"failure_map": draw_failure_map(ds), "alpha_threshold": draw_alpha_threshold(ds)}


# ----------------------------------------------------------------------------- html
def failure_summary(fmap) -> dict:
    """Per method: the verdicts other than OK and the k_ev where each occurred (over theta_R)."""
    out = {}
    for i, method in enumerate(fmap.method.values):
        bad = {}
        for verdict in Verdict:
            if verdict is Verdict.OK:
                continue
            hit = (fmap.outcome.values[i] == verdict).any(axis=1)
            if hit.any():
                bad[verdict.name.lower()] = [float(k) for k in fmap.k_ev.values[hit]]
        out[str(method)] = bad
    return out


#: each verdict other than OK as the words of a sentence ("RK45 gives up at k_ev ...")
_VERDICT_WORDS = {
    "wrong": "completes with a ring missing, extra or misplaced",
    "failed": "gives up",
    "stalled": "hits its time or step limit",
}


def failure_sentence(fmap) -> str:
    """Which integrator fails how, and where, over the failure map's k_ev."""
    k = fmap.k_ev.values
    summary = failure_summary(fmap)
    right = [m for m, bad in summary.items() if not bad]
    parts = []
    for method, bad in summary.items():
        for verdict, where in bad.items():
            parts.append(f"{method} {_VERDICT_WORDS[verdict]} at k_ev {span(where)}")
    k_span = f"k_ev {sci(k.min())} to {sci(k.max())}"
    sentence = "; ".join(parts) if parts else "no integrator fails"
    if right:
        sentence += f"; {', '.join(right)} {'is' if len(right) == 1 else 'are'} right over all of {k_span}"
    return sentence + f" (rtol = {sci(fmap.attrs['rtol'])}, timeout {fmap.attrs['timeout_s']:g} s)"


def _euler_table(ds: xr.Dataset) -> str:
    header = ["N", "lambda (1/tau_ev)", "steps to t = tau_ev"] + [f"dt = {f:g} dt*" for f in ds.dt_factor.values]
    rows = [
        [int(n), fmt(float(ds.largest_rate[i])), fmt(float(ds.steps_to_dry[i]))]
        + ["stable" if x else "blows up" for x in ds.euler_stable.values[i]]
        for i, n in enumerate(ds.n_cells.values)
    ]
    return html.table(header, rows)


def _alpha_parts(ds: xr.Dataset, figure_paths: dict) -> list[str]:
    alpha_star, alpha_s = float(ds.alpha_threshold_eq16), float(ds.alpha_threshold_simulated)
    k_pin = float(ds.alpha_100_k_ev)
    return [
        html.figure(
            figure_paths["alpha_threshold"],
            "With finite alpha the stuck line creeps; below the Eq. 16 threshold the first ring smears over more "
            f"than a ring spacing (simulated threshold {alpha_s / alpha_star:.2g} times Eq. 16's), so the paper's "
            f"alpha = 100 pins only for k_ev >= {sci(k_pin)}.",
        ),
        f"<p>Eq. 16 threshold alpha* = {alpha_star:.4g}; simulated (first ring creeps past one ring spacing) "
        f"{alpha_s:.4g}, ratio {alpha_s / alpha_star:.3g}. The paper's alpha = 100 pins the line (alpha >= alpha*) "
        f"only for k_ev >= {k_pin:.3g} (theta_R = 0.2, theta_0 = theta_e = 0.4).</p>",
    ]


def _conclusion(ds: xr.Dataset) -> str:
    survivors = [m for m, bad in failure_summary(ds).items() if not bad]
    return (
        (f"Only {', '.join(survivors)} stay right" if survivors else "No integrator stays right")
        + f" over the whole k_ev range at a {ds.attrs['timeout_s']:g} s budget, explicit stepping rules itself out "
        f"for the thin film, and a finite stick friction is a limit of the model, not of the numerics: below "
        f"k_ev = {sci(float(ds.alpha_100_k_ev))} alpha = 100 no longer pins."
    )


def html_failures(ds: xr.Dataset, figure_paths: dict) -> str:
    """Section 4 as HTML: the failure map, explicit Euler's table, the stick friction and what follows."""
    return "".join(
        [
            html.heading(TITLE, ANCHOR),
            html.figure(
                figure_paths["failure_map"],
                f"Outcome of each reduced-model integrator at rtol={ds.attrs['rtol']:g}, pinned stick (alpha = inf), "
                f"timeout {ds.attrs['timeout_s']:g} s; wrong = count of distinct rings or a radius (R > 0.01 R0) off "
                f"by more than 1e-3. What follows: {failure_sentence(ds)}.",
            ),
            "<p>py-pde's explicit Euler on the pinned thin film (k_ev = 1e-3): stable only below dt* = 2/lambda, "
            "with lambda ~ N^4; the steps it would need to dry the drop:</p>" + _euler_table(ds),
            *_alpha_parts(ds, figure_paths),
            html.conclusion(_conclusion(ds)),
        ]
    )


def findings_failures(ds: xr.Dataset) -> dict:
    """The conclusions section 4 adds to the page's opening list."""
    alpha_star, alpha_s = float(ds.alpha_threshold_eq16), float(ds.alpha_threshold_simulated)
    k_pin = float(ds.alpha_100_k_ev)
    euler = (
        f"py-pde's explicit Euler blows up above dt* = 2/lambda and would need {sci(float(ds.steps_to_dry[-1]))} "
        f"steps per tau_ev at N = {int(ds.n_cells[-1])}"
    )
    return {
        "failures": f"Where methods fail: {failure_sentence(ds)}; {euler}.",
        "alpha": f"The paper's alpha = 100 pins the line only for k_ev >= {sci(k_pin)} (Eq. 16, theta_R = 0.2; "
        f"simulated threshold {alpha_s / alpha_star:.2g} times Eq. 16's): below it the stuck line creeps and the "
        "rings smear, so slower drops need alpha = inf.",
    }


def numbers_failures(ds: xr.Dataset) -> dict:
    """The report's numbers from section 4."""
    return {
        "alpha_100_k_ev": float(ds.alpha_100_k_ev),
        "alpha_threshold": (float(ds.alpha_threshold_eq16), float(ds.alpha_threshold_simulated)),
    }


def failure_map(ds: xr.Dataset) -> xr.Dataset:
    """The failure map alone (`reduced_methods.failure_map`'s variables) from section 4's Dataset."""
    return ds[["outcome", "failure_wall_time"]]
