"""The validation report: both models side by side, cost against accuracy, where methods fail.

`build_report(out, quick=...)` computes every section with the functions of
`comparisons.agreement`, `comparisons.reduced_methods`, `comparisons.thinfilm_methods` and
`comparisons.predict` (the same code paths the tests assert), draws the figures as PNG files
and writes ``index.html`` beside them, and ``numbers.json`` with the report's scalar numbers.
The page opens with its conclusions, computed from the run (`summary`), then a table of
contents; each section ends with the sentence that follows from its charts, and the
package versions close the page. It returns a `ReportResult`: the page's path and every
number the report states.
"""

from __future__ import annotations

import dataclasses
import html
import json
import math
import pathlib
import platform
import re
import sys
import time
from importlib import metadata

import numpy as np
from matplotlib.colors import BoundaryNorm, ListedColormap
from matplotlib.lines import Line2D
from matplotlib.patches import Patch
from tqdm.auto import tqdm

import reduced
import thinfilm
from reduced import Scene, theory
from reduced.plotting import pyplot

from . import agreement, fit_methods, predict, reduced_methods, thinfilm_methods
from .html import table
from .progress import Stages

#: the ring-radius difference below which the two models count as agreeing
RING_TOLERANCE = 0.02
#: the ring-radius error the speed comparison asks of every integrator
SPEED_ACCURACY = 1e-6


@dataclasses.dataclass(frozen=True, kw_only=True)
class ReportSettings:
    """How much to compute: `quick()` for the test suite, `full()` for the real report.

    The validity map runs its thin films at `map_cells` cells to V = `map_volume_end`
    (the rings laid down before then, and the profile while V >= 0.1, are what it compares).
    """

    n_cells: int
    fig3_theta_r: tuple
    k_ev_series: tuple
    map_k_ev: tuple
    map_theta_r: tuple
    map_cells: int
    map_volume_end: float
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
            map_k_ev=tuple(float(k) for k in np.geomspace(1e-4, 1e-2, 8)),
            map_theta_r=tuple(float(t) for t in np.linspace(0.04, 0.36, 8)),
            map_cells=32,
            map_volume_end=0.05,
            wp_cells=(25, 50),
            wp_rtols=(1e-4, 1e-5),
            wp_reference_cells=100,
            failure_k_ev=tuple(float(k) for k in np.geomspace(1e-8, 1e-1, 8)),
            failure_theta_r=(0.2,),
            failure_timeout=3.0,  # a loaded machine stalls Radau and BDF at 1 s
            explicit_cells=(16, 32),
        )

    @classmethod
    def full(cls) -> ReportSettings:
        return cls(
            n_cells=100,
            fig3_theta_r=(0.0, 0.08, 0.16, 0.24, 0.32, 0.4),
            k_ev_series=(1e-4, 3e-4, 1e-3, 3e-3, 1e-2),
            map_k_ev=tuple(float(k) for k in np.geomspace(1e-4, 1e-2, 10)),
            map_theta_r=tuple(float(t) for t in np.linspace(0.04, 0.36, 10)),
            map_cells=50,
            map_volume_end=1e-9,
            wp_cells=(25, 50, 100, 200),
            wp_rtols=(1e-4, 1e-5, 1e-6),
            wp_reference_cells=400,
            failure_k_ev=tuple(float(k) for k in np.geomspace(1e-8, 1e-1, 8)),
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


def _pct(x: float) -> str:
    """A fraction as a percentage with two significant digits ("1.3 %")."""
    return "-" if not math.isfinite(x) else f"{100 * x:.2g} %"


def _sci(x: float) -> str:
    """A number in short scientific notation: 1e-08 -> "1e-8", 2.7e-03 -> "2.7e-3", 0.5 -> "0.5"."""
    if x == 0 or not math.isfinite(x) or 1e-2 <= abs(x) < 1e3:
        return f"{x:.2g}"
    mantissa, exponent = f"{x:.1e}".split("e")
    mantissa = mantissa.rstrip("0").rstrip(".")
    return f"{mantissa}e{int(exponent)}"


def _range(values, fmt=_sci) -> str:
    """The span of `values`: "0.1 to 0.9", or the one value."""
    values = sorted(float(v) for v in values)
    if not values:
        return "none"
    return fmt(values[0]) if len(values) == 1 else f"{fmt(values[0])} to {fmt(values[-1])}"


def _times(ratio: float) -> str:
    """A speed ratio: "94 times", "2,346 times"."""
    return f"{ratio:,.0f} times" if ratio >= 10 else f"{ratio:.2g} times"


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
        elif isinstance(value, dict) and all(isinstance(v, (int, float)) for v in value.values()):
            out[key] = {str(k): v for k, v in value.items()}
    return out


def _anchor(title: str) -> str:
    """An HTML id from a section title: "3. Speed against accuracy" -> "speed-against-accuracy"."""
    words = re.sub(r"[^a-z0-9]+", "-", re.sub(r"^\d+\.\s*", "", title.lower())).strip("-")
    return words or "section"


class Report:
    """Collects sections (HTML), figures and findings while the report is computed.

    `section` opens a section (with an anchor for the table of contents), `figure` saves
    and places a chart with its caption, `conclusion` closes a section with what follows
    from it, and `findings` (name -> sentence) feed the summary the page opens with.
    """

    def __init__(self, out: pathlib.Path):
        self.out = pathlib.Path(out)
        self.parts: list[str] = []
        self.numbers: dict = {}
        self.toc: list[tuple[str, str]] = []
        self.findings: dict[str, str] = {}

    def section(self, title: str, anchor: str | None = None) -> str:
        """Start a section: an ``<h2>`` with an id, listed in the table of contents."""
        anchor = _anchor(title) if anchor is None else anchor
        if any(a == anchor for a, _ in self.toc):
            raise ValueError(f"section anchor {anchor!r} is used twice")
        self.toc.append((anchor, title))
        self.parts.append(f'<h2 id="{anchor}">{html.escape(title)}</h2>')
        return anchor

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

    def conclusion(self, sentence: str):
        """The sentence that follows from a section's charts, at its end."""
        self.parts.append(f'<p class="conclusion"><strong>What follows:</strong> {html.escape(sentence)}</p>')


class ReportProgress:
    """The report's stages (`comparisons.progress.Stages`) and a bar for the runs of each.

    On a terminal the stage bar names the stage and its size ("multiring report 3/10:
    validity map [64 runs]") and a second bar counts its runs; piped, each stage is one
    line on stderr and nothing else is written; disabled, nothing at all.
    """

    #: the stages of the report, in order
    NAMES = (
        "ring positions",
        "parabolic profile",
        "validity map",
        "reduced integrators",
        "thin-film grid and tolerance",
        "failure map",
        "explicit Euler and stick friction",
        "model choice",
        "identifiability map",
        "whole deposits",
    )

    def __init__(self, enabled: bool = True):
        self.stages = Stages("report", total=len(self.NAMES), enabled=enabled)
        self.bar = None

    def stage(self, name: str, runs: int, unit: str = "runs"):
        """Start stage `name` of `runs` steps; returns the object its steps `update`."""
        if name not in self.NAMES or self.NAMES.index(name) != self.stages.count:
            expected = self.NAMES[self.stages.count] if self.stages.count < len(self.NAMES) else None
            raise ValueError(f"stage {name!r} out of order: the next stage is {expected!r} (of {self.NAMES})")
        self._close_bar()
        self.stages.start(f"{name} [{runs} {unit if runs != 1 else unit.rstrip('s')}]")
        if self.stages.bar is not None:
            self.bar = tqdm(total=runs, desc=name, unit=unit.rstrip("s"), leave=False, file=sys.stderr)
            return self.bar
        return None

    def _close_bar(self):
        if self.bar is not None:
            self.bar.close()
            self.bar = None

    def close(self):
        self._close_bar()
        self.stages.close()


def _update(bar):
    if bar is not None:
        bar.update()


# ----------------------------------------------------------------------------- section 1
#: the volume (V0) at which `withdrawn_liquid` looks, and the fraction of the line's radius
#: below which the film's liquid counts as withdrawn inside the line
WITHDRAWN_VOLUME = 0.1
WITHDRAWN = 0.9


def withdrawn_liquid(film) -> tuple[float, float]:
    """Where the film's liquid ends and where its line is (R0) at V = `WITHDRAWN_VOLUME`."""
    if not (film.volume.values <= WITHDRAWN_VOLUME).any():
        return math.nan, math.nan
    k = int(np.flatnonzero(film.volume.values <= WITHDRAWN_VOLUME)[0])
    return agreement.receding_film_edge(film, WITHDRAWN_VOLUME), float(film.contact_radius.values[k])


def theta_r_zero_note(red, film) -> tuple[str, dict]:
    """Why the models' deposits differ at theta_R = 0, with the numbers of this run.

    The line never depins (theta falls to 0 while stuck): the reduced model's drop stays a
    cap whose outward flow carries every particle to the stuck line; the thin film's
    uniform evaporation empties the film near the line faster than capillary flow refills
    it once the drop is flat, so the liquid withdraws inside the stuck line and the dry edge
    lays down the solute it passes where it is.
    """
    facts = {
        "film_inside_half": float(thinfilm.cumulative_deposit(film, np.array([0.5]))[0]),
        "reduced_inside_half": float(reduced.cumulative_deposit(red, np.array([0.5]))[0]),
        "edge_at_0.1": agreement.receding_film_edge(film, 0.1),
        "edge_at_0.01": agreement.receding_film_edge(film, 0.01),
        "line_radius": float(film.contact_radius.values[-1]),
        "film_left": 1.0 - float(film.deposited_fraction.values[-1]),
        "cutoff": float(film.attrs["film_cutoff_height"]),
    }
    text = (
        "At theta_R = 0 the line never depins in either model. The reduced model keeps the drop a spherical cap "
        "to the end of drying, and its outward flow carries every particle to the stuck line: "
        f"{facts['reduced_inside_half']:.1e} of the solute ends inside r = 0.5 R0. The thin film's line stays "
        f"stuck too (at R = {facts['line_radius']:.3f} R0), but under uniform evaporation the film near the line "
        "of a flattening drop empties faster than capillary flow refills it (the film relaxes ever more slowly as "
        f"the angle falls): it thins below the cut-off height {facts['cutoff']:g} R0 and the liquid withdraws "
        f"inside the stuck line, to r = {facts['edge_at_0.1']:.2f} R0 at V = 0.1 V0 and "
        f"{facts['edge_at_0.01']:.2f} R0 at V = 0.01 V0. The dry edge lays down the solute it passes where it is: "
        f"{_pct(facts['film_inside_half'])} of the solute ends inside r = 0.5 R0 (and the last "
        f"{_pct(facts['film_left'])} dries in place at the end). The floor of the film's profile is this receding "
        "film, a limit of the reduced model's cap assumption at vanishing angle, not a numerical artefact."
    )
    return text, facts


def section_rings(rep: Report, s: ReportSettings, progress: ReportProgress):
    plt = pyplot()
    bar = progress.stage("ring positions", len(s.fig3_theta_r) + len(s.k_ev_series))
    rep.section("1. Ring positions: reduced model against thin film", "rings")
    rep.text(
        f"<p>Thin film at N = {s.n_cells} cells, angle measured by a parabola fitted to the film "
        f"(<code>angle='{agreement.COMPARISON_ANGLE}'</code>), run to its end of drying. "
        "Relative differences of the first four pinning radii; 'left to dry in place' is the solute the thin film "
        "still held when it ended (nowhere thicker than two cut-off heights), which it lays down where it is.</p>"
    )
    scenes = [Scene(theta_r=t) for t in s.fig3_theta_r]
    edges = np.linspace(0.0, 1.0, 101)
    cols = min(3, len(scenes))
    rows = math.ceil(len(scenes) / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 3.4 * rows), constrained_layout=True, squeeze=False)
    table_rows = []
    fig3_worst = []  # largest ring difference of each scene whose line slips
    withdrawn = []  # (theta_R, liquid edge, line) of the other scenes whose liquid withdrew inside the line
    zero_note = None
    for ax, scene in zip(axes.flat, scenes):
        red, film, message = agreement.run_both(scene, n_cells=s.n_cells)
        mu_red = reduced.deposit_profile(red, edges)
        ax.step(mu_red.radius, mu_red.values, where="mid", color="k", lw=1, label="reduced")
        left = math.nan
        if film is not None:
            ax.step(
                mu_red.radius,
                agreement.film_deposit_profile(film, edges),
                where="mid",
                color="C1",
                lw=1,
                label="thin film",
            )
            left = 1.0 - float(film.deposited_fraction.values[-1])
            if scene.theta_r == 0.0:
                zero_note, facts = theta_r_zero_note(red, film)
                rep.numbers["theta_r_zero"] = facts
                ax.text(
                    0.03,
                    0.5,
                    "stuck line: the film's liquid\nwithdraws inside it and its\ndry edge leaves solute behind",
                    transform=ax.transAxes,
                    fontsize=7,
                    color="C1",
                    va="center",
                )
            else:
                edge, line = withdrawn_liquid(film)
                if edge < WITHDRAWN * line:
                    withdrawn.append((scene.theta_r, edge, line))
        ax.set(
            yscale="log",
            xlabel=r"$r/R_0$",
            ylabel=r"deposit density $\mu$ (solute per $R_0^2$)",
            title=rf"$\theta_R$ = {scene.theta_r:g}, $k_\mathrm{{ev}}$ = {scene.k_ev:g}",
        )
        ax.legend(fontsize=7, loc="upper center")
        diff = agreement.ring_difference(red, film)
        if scene.theta_r > 0 and np.isfinite(diff).any():
            fig3_worst.append(float(np.nanmax(np.abs(diff))))
        how = message.split(" at t=")[0]  # how the run ended, without its time and state
        table_rows.append([scene.theta_r, scene.k_ev] + [_fmt(d, ".2e") for d in diff] + [_pct(left), how])
        _update(bar)
    for ax in list(axes.flat)[len(scenes) :]:
        ax.set_visible(False)
    series = agreement.comparison_table([Scene(k_ev=k) for k in s.k_ev_series], n_cells=s.n_cells, progress=bar)
    rep.figure(
        fig,
        "rings_overlay.png",
        "Deposit profiles (annulus means, 100 bins) of the paper's Fig. 3 scenes: where the line slips the rings "
        "of both models nearly coincide"
        + (f" (first four rings within {_pct(max(fig3_worst))})" if fig3_worst else "")
        + "; at theta_R = 0 the thin film's floor across the spot comes from its receding film (below).",
    )
    rep.text(
        table(
            ["theta_R", "k_ev", "ring 1", "ring 2", "ring 3", "ring 4", "left to dry in place", "thin-film outcome"],
            table_rows,
        )
    )
    if zero_note is not None:
        also = "".join(
            f" The same withdrawal shapes the thin film's deposit at theta_R = {t:g}: at V = {WITHDRAWN_VOLUME:g} V0 "
            f"its liquid ends at r = {edge:.2f} R0 inside the line at {line:.2f} R0."
            for t, edge, line in withdrawn
        )
        rep.text(f'<p class="note"><strong>Why theta_R = 0 differs.</strong> {html.escape(zero_note + also)}</p>')
    fig, ax = plt.subplots(figsize=(6.5, 4.2), constrained_layout=True)
    for ring in range(1, 4):
        ax.loglog(series.k_ev, np.abs(series.relative_difference[:, ring]), "o-", label=f"ring {ring + 1}")
    ax.axhline(RING_TOLERANCE, color="C3", ls="--", lw=1, label=f"{100 * RING_TOLERANCE:g} % tolerance")
    ax.set(
        xlabel=r"evaporation rate $k_\mathrm{ev}$ (1)",
        ylabel=r"$|R_\mathrm{pin}^\mathrm{film}/R_\mathrm{pin}^\mathrm{red} - 1|$ (1)",
        title=r"$\theta_R$ = 0.2, $\theta_0=\theta_e$ = 0.4",
    )
    ax.legend(fontsize=8)
    worst = np.nanmax(np.abs(series.relative_difference.values[:, 1:]), axis=1)
    rep.figure(
        fig,
        "rings_vs_kev.png",
        "Ring-radius difference between the models against the evaporation rate: the largest of rings 2-4 "
        f"{'grows' if worst[-1] > worst[0] else 'falls'} from {_pct(worst[0])} at k_ev = {_sci(s.k_ev_series[0])} to "
        f"{_pct(worst[-1])} at k_ev = {_sci(s.k_ev_series[-1])}.",
    )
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
    agree = [k for k, w in zip(s.k_ev_series, worst) if w < RING_TOLERANCE]
    rep.conclusion(
        f"The reduced model places the rings where the thin film does, within {100 * RING_TOLERANCE:g} %, for "
        + (f"k_ev <= {_sci(max(agree))}" if agree else "none of these k_ev")
        + f" (theta_R = 0.2); at k_ev = {_sci(s.k_ev_series[-1])} its rings are {_pct(worst[-1])} off"
        + (
            ", and at theta_R = 0, where the angle falls to zero with the line stuck, the two deposits differ in kind."
            if zero_note is not None
            else "."
        )
    )


# ----------------------------------------------------------------------------- section 2
def section_profile(rep: Report, s: ReportSettings, progress: ReportProgress):
    plt = pyplot()
    bar = progress.stage("parabolic profile", len(s.k_ev_series))
    rep.section("2. The parabolic-profile check and the validity map", "profile")
    rep.text(
        "<p>The reduced model assumes the drop is a spherical cap (a parabola in the small-angle limit). Largest "
        "|h - parabola| / H of the same volume and radius over the thin film, against time and over "
        "(k_ev, theta_R).</p>"
    )
    fig, ax = plt.subplots(figsize=(6.5, 4.2), constrained_layout=True)
    maxima = []
    floor = math.inf  # the smallest deviation after the start (the initial cap is exact)
    for k in s.k_ev_series:
        ds = thinfilm.simulate(Scene(k_ev=k, alpha=math.inf, theta_r=0.0), n_cells=s.n_cells, progress=False)
        ax.semilogy(ds.time, ds.profile_deviation_max, label=rf"$k_\mathrm{{ev}}$ = {k:g}")
        maxima.append(agreement.deviation_at(ds, 0.5))
        floor = min(floor, float(ds.profile_deviation_max.values[ds.time.values >= 0.02].min()))
        _update(bar)
    if math.isfinite(floor) and floor > 0:
        ax.set_ylim(bottom=0.3 * floor)
    ax.set(
        xlabel=r"time $t/\tau_\mathrm{ev}$",
        ylabel=r"max $|h-h_\mathrm{parabola}|/H$ (1)",
        title=r"pinned drop ($\alpha=\infty$), to the end of drying",
    )
    ax.legend(fontsize=8)
    slope = agreement.deviation_slope(s.k_ev_series, maxima)
    rep.numbers["deviation_slope"] = slope
    rep.numbers["deviation_at_half_volume"] = tuple(float(m) for m in maxima)
    rep.figure(
        fig,
        "deviation_vs_time.png",
        f"Deviation of the thin film from the parabola during drying, pinned line: it scales as k_ev^{slope:.2f} "
        "and grows late in drying, when the flat drop relaxes ever more slowly.",
    )
    rep.text(
        f"<p>Pinned drop at V = V0/2: the deviation scales as k_ev^{slope:.2f} "
        f"({', '.join(f'{m:.2g}' for m in maxima)} at k_ev = {', '.join(f'{k:g}' for k in s.k_ev_series)}).</p>"
    )
    cells = len(s.map_k_ev) * len(s.map_theta_r)
    bar = progress.stage("validity map", cells)
    vmap = agreement.validity_map(
        s.map_k_ev, s.map_theta_r, n_cells=s.map_cells, progress=bar, volume_end=s.map_volume_end
    )
    theta_e = Scene().theta_e
    ratio = vmap.theta_r.values / theta_e
    x_edges, y_edges = cell_edges(ratio), cell_edges(vmap.k_ev, log=True)
    # Eq. 17's multi-ring boundary: above it the drop lays a single ring, and there is no second ring to compare
    fine = np.linspace(x_edges[0], x_edges[-1], 200)
    boundary = np.array([theory.critical_k_ev(Scene(theta_r=max(x, 1e-3) * theta_e)) for x in fine])
    ring_diff = vmap.ring_difference.values
    fig, axes = plt.subplots(1, 2, figsize=(11.5, 4.6), constrained_layout=True)
    for ax, name, label in zip(
        axes,
        ("max_profile_deviation", "ring_difference"),
        (r"$\log_{10}$ max $|h-h_\mathrm{parabola}|/H$ while $V \geq 0.1$", r"$\log_{10}$ largest ring difference"),
    ):
        values = vmap[name].values
        shown = np.log10(np.where(values > 0, values, np.nan))  # NaN: nothing to compare, the grey background
        ax.set_facecolor("0.85")
        mesh = ax.pcolormesh(x_edges, y_edges, shown, cmap="viridis")
        fig.colorbar(mesh, ax=ax, label=label)
        handles = []
        crosses = (ring_diff < RING_TOLERANCE).any() and (ring_diff > RING_TOLERANCE).any()
        if np.isfinite(ring_diff).sum() >= 4 and crosses:
            filled = np.where(np.isfinite(ring_diff), ring_diff, 0.0)  # no second ring: nothing disagrees
            ax.contour(ratio, vmap.k_ev, filled, levels=[RING_TOLERANCE], colors="C3", linewidths=2)
            handles.append(Line2D([], [], color="C3", lw=2, label=f"{100 * RING_TOLERANCE:g} % ring difference"))
        ax.plot(fine, boundary, color="w", ls="--", lw=1.5)
        handles.append(Line2D([], [], color="w", ls="--", lw=1.5, label="Eq. 17: a single ring above"))
        if name == "ring_difference" and np.isnan(ring_diff).any():
            handles.append(Patch(color="0.85", label="no second ring to compare"))
        ax.set(
            yscale="log",
            ylim=(y_edges[0], y_edges[-1]),
            xlabel=r"$\theta_R/\theta_e$",
            ylabel=r"evaporation rate $k_\mathrm{ev}$ (1)",
        )
    for handle in handles:
        if isinstance(handle, Line2D) and handle.get_color() == "w":
            handle.set_color("k")  # white on the map, black on the page
    fig.legend(handles=handles, loc="outside lower center", ncol=len(handles), fontsize=8, frameon=False)
    axes[0].set_title("thin film's deviation from the parabola", fontsize="medium")
    axes[1].set_title("ring-radius difference, thin film against reduced", fontsize="medium")
    limit = agreement.agreement_limit(vmap, RING_TOLERANCE)
    limit_half = agreement.agreement_limit(vmap, RING_TOLERANCE, min_theta_r=0.5 * theta_e)
    compared = np.isfinite(ring_diff)
    agree, miss = compared & (ring_diff < RING_TOLERANCE), compared & (ring_diff >= RING_TOLERANCE)
    within = float(agree.sum() / compared.sum()) if compared.any() else math.nan
    deviation = vmap.max_profile_deviation.values
    miss_radius = float(np.median(vmap.worst_ring_radius.values[miss])) if miss.any() else math.nan
    rep.numbers["validity_map"] = vmap
    rep.numbers["agreement_k_ev_limit"] = limit
    rep.numbers["agreement_k_ev_limit_half"] = limit_half
    rep.numbers["agreement_fraction"] = within

    def upto(k):
        return f"k_ev <= {_sci(k)}" if math.isfinite(k) else "no k_ev of the map"

    region = (
        f"{upto(limit)} at every theta_R/theta_e of {_range(ratio)} and {upto(limit_half)} at theta_R/theta_e >= 0.5"
    )
    misses = (
        f"where they differ by more, the ring that differs most lies at a median radius of {miss_radius:.2g} R0 and "
        f"the film deviates from the parabola by a median {_pct(float(np.median(deviation[miss])))}, against "
        f"{_pct(float(np.median(deviation[agree])))} where they agree"
        if miss.any() and agree.any()
        else "no mapped scene differs by more"
    )
    rep.figure(
        fig,
        "validity_map.png",
        f"Validity map of the reduced model ({len(s.map_k_ev)} x {len(s.map_theta_r)} scenes, thin film at "
        f"N = {s.map_cells}, rings 2-4 laid down while V >= {s.map_volume_end:g}): inside the red contour the rings "
        f"differ by more than {100 * RING_TOLERANCE:g} %. They agree in {_pct(within)} of the compared scenes, "
        f"for {region}.",
    )
    rep.findings["validity"] = (
        f"Validity of the reduced model: its rings lie within {100 * RING_TOLERANCE:g} % of the thin film's in "
        f"{_pct(within)} of the mapped (k_ev, theta_R) scenes, for {region}; {misses}. The pinned film's deviation "
        f"from the parabola grows as k_ev^{slope:.2f}."
    )
    rep.conclusion(f"The reduced model is valid for {region}; {misses}.")


# ----------------------------------------------------------------------------- section 3
def speed_comparison(wp, accuracy: float = SPEED_ACCURACY) -> dict:
    """Per method of a work-precision Dataset: the fastest run with ring error <= `accuracy`.

    Returns method -> (seconds, error), NaN seconds when no run of the method reached it.
    """
    out = {}
    for method in dict.fromkeys(wp.method.values):
        sel = (wp.method.values == method) & (wp.error.values <= accuracy)
        if sel.any():
            k = np.flatnonzero(sel)[np.argmin(wp.wall_time.values[sel])]
            out[str(method)] = (float(wp.wall_time.values[k]), float(wp.error.values[k]))
        else:
            out[str(method)] = (math.nan, float(np.min(wp.error.values[wp.method.values == method])))
    return out


def section_cost(rep: Report, s: ReportSettings, progress: ReportProgress, quick: bool):
    plt = pyplot()
    bar = progress.stage("reduced integrators", 1)
    rep.section("3. Speed against accuracy", "speed")
    wp = reduced_methods.work_precision(
        our_rtols=np.geomspace(1e-4, 1e-12, 5 if quick else 9),
        scipy_rtols=np.geomspace(1e-4, 1e-9, 3 if quick else 6),
        repeats=2 if quick else 5,
        timeout=5.0 if quick else 20.0,
    )
    analytic = reduced_methods.analytic_points()
    _update(bar)
    fig, ax = plt.subplots(figsize=(8.5, 5), constrained_layout=True)
    for i, method in enumerate(dict.fromkeys(wp.method.values)):
        sel = wp.method.values == method
        err = np.clip(wp.error.values[sel], 1e-16, None)
        ax.loglog(wp.wall_time.values[sel], err, "o-", color=f"C{i}", label=method)
    for point in analytic:
        ax.loglog(point["wall_time"], max(point["error"], 1e-16), "*", ms=12, label=point["formula"])
    ax.axhline(SPEED_ACCURACY, color="0.6", ls=":", lw=1, label=f"ring error {SPEED_ACCURACY:g}")
    ax.set(
        xlabel="wall time of one run (s)",
        ylabel="largest relative error of the ring radii (1)",
        title="reduced model, default scene (error against rtol=1e-13)",
    )
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0)
    speeds = speed_comparison(wp)
    ours = speeds[reduced_methods.OURS][0]
    rep.numbers["work_precision_reduced"] = wp
    rep.numbers["analytic_points"] = analytic
    rep.numbers["speed_at_accuracy"] = {m: t for m, (t, _) in speeds.items()}

    def cost(method):
        seconds, best = speeds.get(method, (math.nan, math.nan))
        if math.isfinite(seconds):
            return f"{method} {1e3 * seconds:.3g} ms ({_times(seconds / ours)} slower)"
        return f"{method} never reached it (best {_sci(best)})"

    if reduced_methods.PEER in speeds:
        peer_part = f"the compiled peer, {cost(reduced_methods.PEER)}; "
    else:
        peer_part = f"(the compiled peer, numbalsoda, was not run: {wp.attrs['peer']}) "
    speed_sentence = (
        f"At a ring-radius error of {_sci(SPEED_ACCURACY)} the reduced kernel takes {1e3 * ours:.3g} ms a run; "
        + peer_part
        + "scipy's "
        + ", ".join(cost(method) for method in reduced_methods.SCIPY_METHODS)
        + "."
    )
    rep.figure(
        fig,
        "work_precision_reduced.png",
        "Work-precision of the reduced model's integrators; stars: analytic formulas at zero cost. " + speed_sentence,
    )
    rep.text(
        table(
            ["formula", "error against simulation", "cost (s)"],
            [[p["formula"], _fmt(p["error"]), _fmt(p["wall_time"])] for p in analytic],
        )
    )
    bar = progress.stage("thin-film grid and tolerance", len(s.wp_cells) * len(s.wp_rtols) + 1)
    twp = thinfilm_methods.work_precision(
        n_cells=s.wp_cells, rtols=s.wp_rtols, reference_cells=s.wp_reference_cells, progress=bar
    )
    _update(bar)  # the reference run
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.4), constrained_layout=True)
    labels = {"ring_error": "largest relative error of the first 4 rings (1)", "profile_error": None}
    labels["profile_error"] = r"max $|h-h_\mathrm{ref}|/H_\mathrm{ref}$ at V = 0.5 (1)"
    # colour: the tolerance, marker: the grid (labels beside the points overlapped where two sit close)
    markers = dict(zip(s.wp_cells, "osD^v<>p"))
    for ax, name in zip(axes, ("ring_error", "profile_error")):
        for j, rtol in enumerate(s.wp_rtols):
            sel = twp.rtol.values == rtol
            x, y = twp.wall_time.values[sel], np.clip(twp[name].values[sel], 1e-16, None)
            ax.loglog(x, y, "-", color=f"C{j}")
            for n, xi, yi in zip(twp.n_cells.values[sel], x, y):
                ax.loglog(xi, yi, markers[int(n)], color=f"C{j}", ms=7)
        ax.margins(x=0.15, y=0.2)
        ax.set(xlabel="wall time of one run (s)", ylabel=labels[name])
        ax.set_title(f"thin film: {name.replace('_', ' ')}", fontsize="medium")
        handles = [Line2D([], [], color=f"C{j}", label=f"rtol = {rtol:g}") for j, rtol in enumerate(s.wp_rtols)]
        handles += [
            Line2D([], [], color="0.4", marker=m, ls="none", label=f"N = {n} cells") for n, m in markers.items()
        ]
        ax.legend(handles=handles, fontsize=7)
    rep.numbers["work_precision_thinfilm"] = twp
    good = np.isfinite(twp.ring_error.values) & (twp.ring_error.values < RING_TOLERANCE / 10)
    film_seconds = float(twp.wall_time.values[good].min()) if good.any() else math.nan
    rep.numbers["thinfilm_seconds"] = film_seconds
    film_sentence = (
        f"The thin film needs {film_seconds:.2g} s a run for rings within {_pct(RING_TOLERANCE / 10)} of its "
        f"converged run, {_times(film_seconds / ours)} the reduced kernel's {1e3 * ours:.2g} ms."
        if math.isfinite(film_seconds)
        else f"No thin-film run of this grid reached rings within {_pct(RING_TOLERANCE / 10)} of its converged run."
    )
    errors = np.full((len(s.wp_cells), len(s.wp_rtols)), np.nan)
    for n, rtol, err in zip(twp.n_cells.values, twp.rtol.values, twp.ring_error.values):
        errors[list(s.wp_cells).index(int(n)), list(s.wp_rtols).index(float(rtol))] = err
    with np.errstate(divide="ignore", invalid="ignore"):
        by_rtol = float(np.nanmedian(errors[:, 0] / errors[:, -1]))  # loosest tolerance over tightest, per grid
        by_grid = float(np.nanmedian(errors[0, :] / errors[-1, :]))  # coarsest grid over finest, per tolerance
    setter = "tolerance more than by the grid" if by_rtol > by_grid else "grid more than by the tolerance"
    rep.figure(
        fig,
        "work_precision_thinfilm.png",
        f"Thin film against grid size and tolerance; reference N={s.wp_reference_cells}, rtol=1e-7. The ring error "
        f"is set by the {setter} (the loosest tolerance raises it {by_rtol:.2g} times, the coarsest grid "
        f"{by_grid:.2g} times). " + film_sentence,
    )
    rep.findings["speed"] = speed_sentence + " " + film_sentence
    rivals = [t for m, (t, _) in speeds.items() if m != reduced_methods.OURS and math.isfinite(t)]
    lead = (
        f"{_times(min(rivals) / ours)} faster than the fastest scipy method that reaches it"
        if rivals
        else "and no scipy method reaches it"
    )
    rep.conclusion(
        f"For ring radii to {_sci(SPEED_ACCURACY)} the reduced kernel is the cheapest method, {lead}; the thin film "
        "is the check, not the tool, and the analytic formulas are free but only as accurate as the table says."
    )


# ----------------------------------------------------------------------------- section 4
#: the failure map's colours, one per `reduced_methods.Verdict`, in its order
VERDICT_COLOURS = ("#4a90c2", "#e6a23c", "#c0392b", "#7f7f7f")


def failure_summary(fmap) -> dict:
    """Per method: the verdicts other than OK and the k_ev where each occurred (over theta_R)."""
    out = {}
    for i, method in enumerate(fmap.method.values):
        bad = {}
        for verdict in reduced_methods.Verdict:
            if verdict is reduced_methods.Verdict.OK:
                continue
            hit = (fmap.outcome.values[i] == verdict).any(axis=1)
            if hit.any():
                bad[verdict.name.lower()] = [float(k) for k in fmap.k_ev.values[hit]]
        out[str(method)] = bad
    return out


def _failure_sentence(fmap) -> str:
    k = fmap.k_ev.values
    summary = failure_summary(fmap)
    right = [m for m, bad in summary.items() if not bad]
    parts = []
    for method, bad in summary.items():
        for verdict, where in bad.items():
            parts.append(f"{method} is {verdict} at k_ev {_range(where)}")
    span = f"k_ev {_sci(k.min())} to {_sci(k.max())}"
    sentence = "; ".join(parts) if parts else "no integrator fails"
    if right:
        sentence += f"; {', '.join(right)} {'is' if len(right) == 1 else 'are'} right over all of {span}"
    return sentence + f" (rtol = {_sci(fmap.attrs['rtol'])}, timeout {fmap.attrs['timeout_s']:g} s)"


def section_failures(rep: Report, s: ReportSettings, progress: ReportProgress):
    plt = pyplot()
    methods = (reduced_methods.OURS,) + reduced_methods.SCIPY_METHODS
    bar = progress.stage("failure map", len(methods) * len(s.failure_k_ev) * len(s.failure_theta_r))
    rep.section("4. Where methods fail", "failures")
    fmap = reduced_methods.failure_map(
        k_evs=np.asarray(s.failure_k_ev), theta_rs=s.failure_theta_r, timeout=s.failure_timeout, progress=bar
    )
    verdicts = list(reduced_methods.Verdict)
    cmap = ListedColormap(VERDICT_COLOURS[: len(verdicts)])
    norm = BoundaryNorm(np.arange(len(verdicts) + 1) - 0.5, cmap.N)
    panels = len(s.failure_theta_r)
    fig, axes = plt.subplots(1, panels, figsize=(4.6 * panels + 1.6, 4.0), constrained_layout=True, squeeze=False)
    for ax, theta_r in zip(axes[0], s.failure_theta_r):
        data = fmap.outcome.sel(theta_r=theta_r).values
        ax.pcolormesh(
            np.arange(fmap.sizes["k_ev"] + 1), np.arange(fmap.sizes["method"] + 1), data, cmap=cmap, norm=norm
        )
        ax.set_xticks(
            np.arange(fmap.sizes["k_ev"]) + 0.5, [f"{k:.0e}" for k in fmap.k_ev.values], rotation=45, fontsize=7
        )
        ax.set_yticks(np.arange(fmap.sizes["method"]) + 0.5, fmap.method.values, fontsize=7)
        ax.set(xlabel=r"evaporation rate $k_\mathrm{ev}$ (1)", title=rf"$\theta_R$ = {theta_r:g}")
    axes[0][0].set_ylabel("integrator")
    fig.legend(
        handles=[Patch(color=VERDICT_COLOURS[int(v)], label=f"{v.name.lower()}: {v.message}") for v in verdicts],
        loc="outside lower center",
        ncol=2,
        fontsize=7,
        frameon=False,
    )
    failure_sentence = _failure_sentence(fmap)
    rep.figure(
        fig,
        "failure_map.png",
        f"Outcome of each reduced-model integrator at rtol={fmap.attrs['rtol']:g}, pinned stick (alpha = inf), "
        f"timeout {s.failure_timeout:g} s; wrong = count of distinct rings or a radius (R > 0.01 R0) off by more "
        f"than 1e-3. What follows: {failure_sentence}.",
    )
    rep.numbers["failure_map"] = fmap
    bar = progress.stage("explicit Euler and stick friction", 2, "studies")
    stab = thinfilm_methods.explicit_stability(n_cells=s.explicit_cells)
    _update(bar)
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
    _update(bar)
    alpha_s = reduced_methods.simulated_alpha_threshold(study)
    alpha_star = study.attrs["alpha_threshold_eq16"]
    fig, ax = plt.subplots(figsize=(6.5, 4.2), constrained_layout=True)
    ax.loglog(study.alpha, study.first_ring_creep, "o", label="simulated creep of the first stick")
    ax.loglog(study.alpha, study.creep_estimate, "-", label=r"estimate $\alpha^*(1-x^2)^2/3(1+\alpha)$")
    ax.axvline(alpha_star, color="C3", ls="--", label=rf"Eq. 16 threshold $\alpha^*$ = {alpha_star:.0f}")
    ax.axhline(
        -math.log(1 - study.attrs["ring_spacing_eq15"]), color="0.5", ls=":", label="creep = ring spacing (Eq. 15)"
    )
    ax.set(
        xlabel=r"stick friction $\alpha$ (1)",
        ylabel=r"creep $\ln(R_\mathrm{pin}/R_\mathrm{depin})$ of the first ring (1)",
        title=rf"$k_\mathrm{{ev}}$ = {study.attrs['scene_k_ev']:g}, $\theta_R$ = {study.attrs['scene_theta_r']:g}",
    )
    ax.legend(fontsize=7)
    k_pin = alpha_100_k_ev()
    rep.numbers["alpha_100_k_ev"] = k_pin
    rep.figure(
        fig,
        "alpha_threshold.png",
        "With finite alpha the stuck line creeps; below the Eq. 16 threshold the first ring smears over more "
        f"than a ring spacing (simulated threshold {alpha_s / alpha_star:.2g} times Eq. 16's), so the paper's "
        f"alpha = 100 pins only for k_ev >= {_sci(k_pin)}.",
    )
    rep.text(
        f"<p>Eq. 16 threshold alpha* = {alpha_star:.4g}; simulated (first ring creeps past one ring spacing) "
        f"{alpha_s:.4g}, ratio {alpha_s / alpha_star:.3g}. The paper's alpha = 100 pins the line (alpha >= alpha*) "
        f"only for k_ev >= {k_pin:.3g} (theta_R = 0.2, theta_0 = theta_e = 0.4).</p>"
    )
    rep.numbers["alpha_threshold"] = (alpha_star, alpha_s)
    i = len(stab.n_cells) - 1
    euler = (
        f"py-pde's explicit Euler blows up above dt* = 2/lambda and would need {_sci(float(stab.steps_to_dry[i]))} "
        f"steps per tau_ev at N = {int(stab.n_cells[i])}"
    )
    rep.findings["failures"] = f"Where methods fail: {failure_sentence}; {euler}."
    rep.findings["alpha"] = (
        f"The paper's alpha = 100 pins the line only for k_ev >= {_sci(k_pin)} (Eq. 16, theta_R = 0.2; simulated "
        f"threshold {alpha_s / alpha_star:.2g} times Eq. 16's): below it the stuck line creeps and the rings smear, "
        "so slower drops need alpha = inf."
    )
    survivors = [m for m, bad in failure_summary(fmap).items() if not bad]
    rep.conclusion(
        (f"Only {', '.join(survivors)} stay right" if survivors else "No integrator stays right")
        + f" over the whole k_ev range at a {s.failure_timeout:g} s budget, explicit stepping rules itself out "
        f"for the thin film, and a finite stick friction is a limit of the model, not of the numerics: below "
        f"k_ev = {_sci(k_pin)} alpha = 100 no longer pins."
    )


def alpha_100_k_ev(alpha: float = 100.0, scene: Scene | None = None) -> float:
    """The k_ev below which a stick friction alpha no longer pins (Eq. 16; g is linear in k_ev)."""
    scene = Scene() if scene is None else scene
    theta = scene.theta_c if scene.theta_r < scene.theta_c else scene.theta_r
    g_per_k_ev = float(theory.g(scene.replace(k_ev=1.0), theta))
    return 1.0 / ((1.0 + 4.0 * alpha) * g_per_k_ev)


# ----------------------------------------------------------------------------- section 5
PREDICT_CASES = ((Scene(), 1e-2), (Scene(k_ev=0.01, theta_r=0.3), 1e-2), (Scene(k_ev=0.01, theta_r=0.3), 1e-3))


def section_predict(rep: Report, progress: ReportProgress):
    questions = [q for q in predict.QUESTIONS if q != "deposit_profile"]
    bar = progress.stage("model choice", len(PREDICT_CASES) * len(questions), "questions")
    rep.section("5. Model no more than a scene needs", "predict")
    rep.text("<p><code>multiring predict</code> answers with the cheapest model valid for the scene and tolerance:</p>")
    rows = []
    models = []
    for scene, tol in PREDICT_CASES:
        for question in questions:
            p = predict.predict(scene, question, tol, thin_film_cells=50)
            answer = p.answer
            if isinstance(answer, np.ndarray):
                answer = np.array2string(answer[:4], precision=4) + (" ..." if answer.size > 4 else "")
            elif isinstance(answer, float):
                answer = f"{answer:.6g}"
            models.append(p.model)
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
            _update(bar)
    rep.text(table(["scene", "tolerance", "question", "answer", "model", "cost (s)", "why"], rows))
    formulas = sum(m.startswith("Eq.") for m in models)
    by_model = {"reduced": [], "thinfilm": []}
    for model, row in zip(models, rows):
        key = "thinfilm" if model.startswith("thinfilm") else "reduced" if model == "reduced" else None
        if key is not None:
            by_model[key].append(float(row[5]) if row[5] not in ("-", "inf") else math.nan)
    parts = [f"{formulas} of the {len(models)} questions are answered by a formula at no cost"]
    for key, name in (("reduced", "the reduced model"), ("thinfilm", "the thin film")):
        if by_model[key]:
            parts.append(f"{len(by_model[key])} by {name} (at most {_fmt(max(by_model[key]), '.2g')} s)")
    rep.conclusion(
        ", ".join(parts) + ": a question costs a thin-film run only where the reduced model's parabola is off by "
        "more than the tolerance."
    )


# ----------------------------------------------------------------------------- the page
def summary(rep: Report) -> list[str]:
    """The findings the page opens with, in order, from what the sections computed."""
    n = rep.numbers
    out = []
    series = n.get("ring_difference_by_k_ev")
    if series is not None:
        worst = np.nanmax(np.abs(series.relative_difference.values[:, 1:]), axis=1)
        out.append(
            "Ring agreement: on the paper's scene (theta_R = 0.2) the thin film lays rings 2-4 within "
            + ", ".join(f"{_pct(w)} (k_ev = {_sci(k)})" for w, k in zip(worst, series.k_ev.values))
            + " of the reduced model's."
        )
    for key in ("validity", "speed", "failures", "alpha", "deposits", "fit"):
        if key in rep.findings:
            out.append(rep.findings[key])
    if "theta_r_zero" in n:
        facts = n["theta_r_zero"]
        out.append(
            "At theta_R = 0 the deposits differ in kind, from the scene: the reduced model carries all but "
            f"{facts['reduced_inside_half']:.0e} of the solute to the stuck line, while the thin film leaves "
            f"{_pct(facts['film_inside_half'])} inside r = 0.5 R0, because its liquid withdraws inside the stuck "
            "line of the flattening drop (section 1)."
        )
    return out


STYLE = """body{font-family:sans-serif;max-width:1150px;margin:2em auto;padding:0 1em;color:#222}
table{border-collapse:collapse;margin:1em 0;font-size:0.85em}td,th{border:1px solid #bbb;padding:3px 7px}
.scroll{overflow-x:auto;max-width:100%}
figure{margin:1.5em 0}img{max-width:100%;height:auto}figcaption{font-size:0.9em;color:#444}code{background:#f2f2f2}
.summary{background:#f4f8fb;border-left:4px solid #4a90c2;padding:0.5em 1.2em}.summary li{margin:0.4em 0}
.conclusion{border-left:4px solid #6a9f58;padding-left:0.8em}.note{background:#fbf6ee;padding:0.5em 0.8em}
nav ul{columns:2;list-style:none;padding-left:0}nav li{margin:0.2em 0}"""


def build_report(out, quick: bool = False, progress: bool = True) -> ReportResult:
    """Compute the report and write ``index.html``, its figures and ``numbers.json`` into `out`.

    `progress`: on a terminal a bar per stage, piped one line per stage on stderr
    (`ReportProgress`); False is silent.
    """
    out = pathlib.Path(out)
    out.mkdir(parents=True, exist_ok=True)
    settings = ReportSettings.quick() if quick else ReportSettings.full()
    start = time.perf_counter()
    rep = Report(out)
    stages = ReportProgress(enabled=progress)
    try:
        section_rings(rep, settings, stages)
        section_profile(rep, settings, stages)
        section_cost(rep, settings, stages, quick)
        section_failures(rep, settings, stages)
        section_predict(rep, stages)
        fit_methods.section_fit(
            rep, settings, stages.stage("identifiability map", fit_methods.fit_report_steps(settings), "fits")
        )
        agreement.section_deposits(
            rep, settings, stages.stage("whole deposits", agreement.deposit_scene_count(settings))
        )
    finally:
        stages.close()
    seconds = time.perf_counter() - start
    rep.numbers["seconds"] = seconds
    scene = Scene()
    findings = summary(rep)
    rep.numbers["summary"] = " ".join(findings)
    head = (
        f"<h1>multiring validation report{' (quick mode)' if quick else ''}</h1>"
        f"<p>Wu, Man &amp; Doi's reduced model of a drying drop against a thin-film (lubrication) solution of the "
        f"same scene. Base scene: {html.escape(str(scene))}; C = 10 is an assumed value (the paper gives none). "
        "Units: lengths R0, volumes V0, times tau_ev.</p>"
        '<section class="summary"><h2 id="summary">Conclusions</h2><ul>'
        + "".join(f"<li>{html.escape(f)}</li>" for f in findings)
        + "</ul></section>"
    )
    rep.toc.append(("provenance", "Provenance: how this report was made"))
    toc = (
        '<nav><h2 id="contents">Contents</h2><ul>'
        + "".join(f'<li><a href="#{a}">{html.escape(t)}</a></li>' for a, t in rep.toc)
        + "</ul></nav>"
    )
    provenance = (
        '<h2 id="provenance">Provenance: how this report was made</h2>'
        f"<p>Built in {seconds:.0f} s{' in quick mode (coarse grids)' if quick else ''} on {platform.platform()}"
        "; every number above is computed in this run and also written to "
        "<code>numbers.json</code>.</p>" + table(["package", "version"], sorted(_versions().items()))
    )
    (out / "index.html").write_text(
        f"<!doctype html><html lang='en'><head><meta charset='utf-8'>"
        f"<meta name='viewport' content='width=device-width, initial-scale=1'><title>multiring report</title>"
        f"<style>{STYLE}</style></head><body>{head}{toc}{''.join(rep.parts)}{provenance}</body></html>"
    )
    (out / "numbers.json").write_text(json.dumps(_scalars(rep.numbers), indent=1, allow_nan=True))
    return ReportResult(out / "index.html", rep.numbers)
