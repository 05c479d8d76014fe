"""Section 3: speed against accuracy, the reduced kernel against scipy and the thin film."""

from __future__ import annotations

import math

import numpy as np
import xarray as xr
from matplotlib.lines import Line2D
from matplotlib.ticker import FuncFormatter

from reduced.plotting import pyplot

from .. import reduced_methods, thinfilm_methods
from . import html
from .progress import stage, update
from .settings import RING_TOLERANCE, SPEED_ACCURACY, ReportSettings
from .text import fmt, pct, sci, times

TITLE = "3. Speed against accuracy"
ANCHOR = "speed"
#: the thin film's ring error that counts as converged, against its finest run
FILM_ACCURACY = RING_TOLERANCE / 10
#: one marker per grid size of the thin film's work-precision points
MARKERS = "osD^v<>p"
#: the finite-element reference of the pinned drop's chart: (elements, rtol) by the report's
#: reference grid (quick: 100 cells, ~3 s of FE runs; full: 400 cells, ~25 s)
PINNED_FEM = {100: ((25, 50, 100), 1e-7), 400: ((100, 200, 400), 1e-9)}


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


# ----------------------------------------------------------------------------- compute
def _reduced_variables(wp: xr.Dataset, analytic: list[dict]) -> dict:
    speeds = speed_comparison(wp)
    seconds, error = (np.array([v[k] for v in speeds.values()]) for k in (0, 1))
    return {
        "reduced_error": ("reduced_point", wp.error.values, wp.error.attrs),
        "reduced_wall_time": ("reduced_point", wp.wall_time.values, wp.wall_time.attrs),
        "analytic_error": ("formula", np.array([p["error"] for p in analytic], dtype=float),
                           {"units": "1", "long_name": "error of the formula against the simulation"}),
        "analytic_wall_time": ("formula", np.array([p["wall_time"] for p in analytic], dtype=float),
                               {"units": "s", "long_name": "median wall time of one evaluation"}),
        "speed_seconds": ("method", seconds, {"units": "s", "long_name": (
            f"fastest run with ring error <= {SPEED_ACCURACY:g} (NaN: none reached it)")}),
        "speed_error": ("method", error, {"units": "1", "long_name": (
            "ring error of that run (where none reached it, the method's best)")}),
    }  # fmt: skip


def _error_ratios(twp: xr.Dataset, settings: ReportSettings) -> tuple[float, float]:
    """How much the loosest tolerance and the coarsest grid raise the film's ring error (medians)."""
    errors = np.full((len(settings.wp_cells), len(settings.wp_rtols)), np.nan)
    for n, rtol, err in zip(twp.n_cells.values, twp.rtol.values, twp.ring_error.values):
        errors[list(settings.wp_cells).index(int(n)), list(settings.wp_rtols).index(float(rtol))] = err
    with np.errstate(divide="ignore", invalid="ignore"):
        by_rtol = float(np.nanmedian(errors[:, 0] / errors[:, -1]))  # loosest tolerance over tightest, per grid
        by_grid = float(np.nanmedian(errors[0, :] / errors[-1, :]))  # coarsest grid over finest, per tolerance
    return by_rtol, by_grid


def _film_variables(twp: xr.Dataset, settings: ReportSettings) -> dict:
    good = np.isfinite(twp.ring_error.values) & (twp.ring_error.values < FILM_ACCURACY)
    by_rtol, by_grid = _error_ratios(twp, settings)
    return {
        "film_ring_error": ("film_point", twp.ring_error.values, twp.ring_error.attrs),
        "film_profile_error": ("film_point", twp.profile_error.values, twp.profile_error.attrs),
        "film_wall_time": ("film_point", twp.wall_time.values, twp.wall_time.attrs),
        "thinfilm_seconds": ((), float(twp.wall_time.values[good].min()) if good.any() else math.nan, {
            "units": "s", "long_name": f"fastest thin-film run with rings within {FILM_ACCURACY:g} of the reference"}),
        "film_error_by_rtol": ((), by_rtol, {"units": "1", "long_name": "ring error, loosest over tightest rtol"}),
        "film_error_by_grid": ((), by_grid, {"units": "1", "long_name": "ring error, coarsest over finest grid"}),
    }  # fmt: skip


def compute_cost(settings: ReportSettings, progress=None) -> xr.Dataset:
    """Work-precision of the reduced model's integrators (``reduced_*``), the analytic formulas
    (``analytic_*``) and the thin film over grid and tolerance (``film_*``), with the fastest
    run of each method at `SPEED_ACCURACY` (``speed_*``)."""
    bar = stage(progress, "reduced integrators", 1)
    wp = reduced_methods.work_precision(
        our_rtols=np.asarray(settings.wp_our_rtols),
        scipy_rtols=np.asarray(settings.wp_scipy_rtols),
        repeats=settings.wp_repeats,
        timeout=settings.wp_timeout,
    )
    analytic = reduced_methods.analytic_points()
    update(bar)
    grid_levels = (*settings.wp_cells, settings.wp_reference_cells)
    rtol_levels = (*settings.wp_rtols, min(settings.wp_rtols) / 10.0)
    fem_elements, fem_rtol = PINNED_FEM.get(settings.wp_reference_cells, PINNED_FEM[400])
    runs = len(settings.wp_cells) * len(settings.wp_rtols) + 1 + 2 * (len(grid_levels) + len(rtol_levels))
    runs += len(fem_elements)
    bar = stage(progress, "thin-film grid and tolerance", runs)
    twp = thinfilm_methods.work_precision(
        n_cells=settings.wp_cells, rtols=settings.wp_rtols, reference_cells=settings.wp_reference_cells, progress=bar
    )
    update(bar)  # the reference run
    # the film's own error estimates, by refining the grid and the tolerance (same stage)
    ewp = thinfilm_methods.estimated_work_precision(
        n_cells=grid_levels, rtols=rtol_levels, fixed_rtol=min(rtol_levels), fixed_cells=settings.wp_cells[-1],
        progress=bar,
    )  # fmt: skip
    # the pinned drop's profile: the film in N and in rtol, and the finite-element reference
    pwp = thinfilm_methods.pinned_work_precision(
        n_cells=grid_levels, rtols=rtol_levels, fixed_rtol=min(rtol_levels), fixed_cells=settings.wp_cells[-1],
        fem_elements=fem_elements, fem_rtol=fem_rtol, progress=bar,
    )  # fmt: skip
    coords = {
        "pinned_series": ("pinned_point", pwp.series.values),
        "pinned_level": ("pinned_point", pwp.level.values),
        "reduced_method": ("reduced_point", wp.method.values.astype(str)),
        "reduced_rtol": ("reduced_point", wp.rtol.values, {"units": "1"}),
        "formula": ("formula", [p["formula"] for p in analytic]),
        "method": ("method", list(dict.fromkeys(wp.method.values.astype(str)))),
        "film_n_cells": ("film_point", twp.n_cells.values),
        "film_rtol": ("film_point", twp.rtol.values, {"units": "1"}),
        "estimate_refine": ("estimate_point", ewp.refine.values),
        "estimate_level": ("estimate_point", ewp.level.values),
    }
    attrs = {**wp.attrs, "speed_accuracy": SPEED_ACCURACY, "film_accuracy": FILM_ACCURACY, "ours": reduced_methods.OURS}
    attrs.update(
        {f"film_{key}": twp.attrs[key] for key in ("reference_cells", "reference_rtol", "reference_wall_time")}
    )
    attrs.update(wp_cells=np.asarray(settings.wp_cells), wp_rtols=np.asarray(settings.wp_rtols))
    attrs.update(estimate_fixed_rtol=ewp.attrs["fixed_rtol"], estimate_fixed_cells=ewp.attrs["fixed_cells"])
    attrs.update({f"pinned_{key}": pwp.attrs[key] for key in ("volume", "common_cells", "fixed_rtol", "fixed_cells")})
    attrs.update(pinned_fem_rtol=fem_rtol)
    estimates = {
        **{
            f"pinned_{name}": ("pinned_point", pwp[name].values, pwp[name].attrs)
            for name in ("estimated_error", "error_against_fem", "cpu_time", "observed_order")
        },
        "estimate_error": ("estimate_point", ewp.estimated_error.values, ewp.estimated_error.attrs),
        "estimate_cpu_time": ("estimate_point", ewp.cpu_time.values, ewp.cpu_time.attrs),
        "estimate_order": ("estimate_point", ewp.observed_order.values, ewp.observed_order.attrs),
    }
    return xr.Dataset(
        {**_reduced_variables(wp, analytic), **_film_variables(twp, settings), **estimates}, coords, attrs
    )


# ----------------------------------------------------------------------------- draw
def draw_work_precision_reduced(ds: xr.Dataset):
    """Ring error against wall time of each reduced-model integrator; the formulas as stars."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(8.5, 5), constrained_layout=True)
    methods = ds.reduced_method.values
    for i, method in enumerate(ds.method.values):
        sel = methods == method
        err = np.clip(ds.reduced_error.values[sel], 1e-16, None)
        ax.loglog(ds.reduced_wall_time.values[sel], err, "o-", color=f"C{i}", label=method)
    for formula, error, seconds in zip(ds.formula.values, ds.analytic_error.values, ds.analytic_wall_time.values):
        ax.loglog(seconds, max(error, 1e-16), "*", ms=12, label=formula)
    accuracy = ds.attrs["speed_accuracy"]
    ax.axhline(accuracy, color="0.6", ls=":", lw=1, label=f"ring error {accuracy:g}")
    ax.set(
        xlabel="wall time of one run (s)",
        ylabel="largest relative error of the ring radii (1)",
        title="reduced model, default scene (error against rtol=1e-13)",
    )
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0)
    return fig


def draw_work_precision_thinfilm(ds: xr.Dataset):
    """Ring and profile error of the thin film against wall time: colour the rtol, marker the grid."""
    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.4), constrained_layout=True)
    labels = {
        "ring_error": "largest relative error of the first 4 rings (1)",
        "profile_error": r"max $|h-h_\mathrm{ref}|/H_\mathrm{ref}$ at V = 0.5 (1)",
    }
    rtols = np.atleast_1d(ds.attrs["wp_rtols"])
    # colour: the tolerance, marker: the grid (labels beside the points overlapped where two sit close)
    markers = dict(zip((int(n) for n in np.atleast_1d(ds.attrs["wp_cells"])), MARKERS))
    for ax, name in zip(axes, labels):
        for j, rtol in enumerate(rtols):
            sel = ds.film_rtol.values == rtol
            x, y = ds.film_wall_time.values[sel], np.clip(ds[f"film_{name}"].values[sel], 1e-16, None)
            ax.loglog(x, y, "-", color=f"C{j}")
            for n, xi, yi in zip(ds.film_n_cells.values[sel], x, y):
                ax.loglog(xi, yi, markers[int(n)], color=f"C{j}", ms=7)
        ax.margins(x=0.15, y=0.2)
        plain_time_axis(ax)
        ax.set(xlabel="wall time of one run (s)", ylabel=labels[name])
        ax.set_title(f"thin film: {name.replace('_', ' ')}", fontsize="medium")
        handles = [Line2D([], [], color=f"C{j}", label=f"rtol = {rtol:g}") for j, rtol in enumerate(rtols)]
        handles += [
            Line2D([], [], color="0.4", marker=m, ls="none", label=f"N = {n} cells") for n, m in markers.items()
        ]
        ax.legend(handles=handles, fontsize=7)
    return fig


def label_points(ax, x, y, texts, colour) -> None:
    """Label each point of a series, above and below it in turn: the levels of a series whose
    runs cost about the same (a coarse grid's, set by overheads) lie close together."""
    for k, (xi, yi, text) in enumerate(zip(x, y, texts)):
        offset = (4, 4) if k % 2 == 0 else (4, -10)
        ax.annotate(text, (xi, yi), textcoords="offset points", xytext=offset, fontsize=7, color=colour)


def _seconds(value, _position) -> str:
    """A time axis's tick label: plain numbers at 1, 2 and 5 times a power of ten, no other."""
    if not value > 0:
        return ""
    mantissa = value / 10.0 ** math.floor(math.log10(value) + 1e-9)
    return f"{value:g}" if any(abs(mantissa - m) < 1e-6 for m in (1.0, 2.0, 5.0)) else ""


def plain_time_axis(ax) -> None:
    """Label a logarithmic time axis of less than a few decades at 1, 2, 5 x 10^k in plain
    numbers: matplotlib labels every minor tick of so short an axis, and they overlap."""
    ax.xaxis.set_major_formatter(FuncFormatter(_seconds))
    ax.xaxis.set_minor_formatter(FuncFormatter(_seconds))


def draw_work_precision_estimated(ds: xr.Dataset):
    """The film's estimated ring error against CPU time, refining the grid and the tolerance."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.8, 4.4), constrained_layout=True)
    for j, (refine, label) in enumerate(
        (("n_cells", f"grid N (rtol = {ds.attrs['estimate_fixed_rtol']:g})"),
         ("rtol", f"tolerance rtol (N = {ds.attrs['estimate_fixed_cells']})"))
    ):  # fmt: skip
        sel = ds.estimate_refine.values == refine
        x, y = ds.estimate_cpu_time.values[sel], np.clip(ds.estimate_error.values[sel], 1e-12, None)
        ax.loglog(x, y, "o-", color=f"C{j}", label=label)
        levels = ds.estimate_level.values[sel]
        label_points(ax, x, y, [f"{int(v)}" if refine == "n_cells" else f"{v:.0e}" for v in levels], f"C{j}")
    ax.margins(x=0.15, y=0.25)
    plain_time_axis(ax)
    ax.set(
        xlabel="CPU time of one run (s)",
        ylabel="estimated relative error of rings 2-4 (1)",
        title=r"thin film, $\theta_R$ = 0.2, $k_\mathrm{ev}$ = 1e-3: error from its own refinement",
    )
    ax.legend(fontsize=8)
    return fig


#: the pinned drop's series: label, colour, marker
PINNED_SERIES = {
    "film n_cells": ("film, grid N (rtol = {fixed_rtol:g})", "C0", "o"),
    "film rtol": ("film, tolerance rtol (N = {fixed_cells})", "C1", "s"),
    "fem": ("finite elements, P2 graded (rtol = {fem_rtol:g})", "C3", "D"),
}


def draw_work_precision_pinned(ds: xr.Dataset):
    """The pinned drop's h at V = 0.25: estimated error against CPU time, the film refining N
    and rtol, and the finite-element reference; hollow markers: the film against the FE."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7.6, 4.6), constrained_layout=True)
    names = {"fixed_rtol": ds.attrs["pinned_fixed_rtol"], "fixed_cells": ds.attrs["pinned_fixed_cells"]}
    names["fem_rtol"] = ds.attrs["pinned_fem_rtol"]
    for series, (label, colour, marker) in PINNED_SERIES.items():
        sel = ds.pinned_series.values == series
        x = ds.pinned_cpu_time.values[sel]
        y = np.clip(ds.pinned_estimated_error.values[sel], 1e-13, None)
        ax.loglog(x, y, "-", color=colour, marker=marker, label=label.format(**names) + ", estimated")
        levels = ds.pinned_level.values[sel]
        label_points(ax, x, y, [f"{v:.0e}" if series == "film rtol" else f"{int(v)}" for v in levels], colour)
        if series != "fem":
            against = np.clip(ds.pinned_error_against_fem.values[sel], 1e-13, None)
            ax.loglog(
                x,
                against,
                ":",
                color=colour,
                marker=marker,
                mfc="none",
                label=label.split(" (")[0] + ", against the FE",
            )
    ax.margins(x=0.15, y=0.25)
    plain_time_axis(ax)
    ax.set(
        xlabel="CPU time of one run (s)",
        ylabel=f"error of h at V = {ds.attrs['pinned_volume']:g} (R0, max over cells)",
        title=r"pinned drop ($\theta_R$ = 0, $k_\mathrm{ev}$ = 1e-3): the film and the finite-element reference",
    )
    ax.title.set_fontsize("medium")
    ax.legend(fontsize=7)
    return fig


def draw_cost(ds: xr.Dataset) -> dict:
    """Figure name -> Figure of section 3."""
    return {
        "work_precision_reduced": draw_work_precision_reduced(ds),
        "work_precision_thinfilm": draw_work_precision_thinfilm(ds),
        "work_precision_estimated": draw_work_precision_estimated(ds),
        "work_precision_pinned": draw_work_precision_pinned(ds),
    }


# ----------------------------------------------------------------------------- html
def speeds(ds: xr.Dataset) -> dict:
    """Method -> (seconds, error) of `speed_comparison`, from section 3's Dataset."""
    return {
        str(m): (float(t), float(e))
        for m, t, e in zip(ds.method.values, ds.speed_seconds.values, ds.speed_error.values)
    }


def speed_sentence(ds: xr.Dataset) -> str:
    """The reduced kernel's cost at `SPEED_ACCURACY` and every other method's against it."""
    by_method = speeds(ds)
    ours = by_method[ds.attrs["ours"]][0]

    def cost(method):
        seconds, best = by_method.get(method, (math.nan, math.nan))
        if math.isfinite(seconds):
            return f"{method} {1e3 * seconds:.3g} ms ({times(seconds / ours)} slower)"
        return f"{method} never reached it (best {sci(best)})"

    if reduced_methods.PEER in by_method:
        peer = f"the compiled peer, {cost(reduced_methods.PEER)}; "
    else:
        peer = "(the compiled peer, numbalsoda, was not run: see the note below the formulas) "
    return (
        f"At a ring-radius error of {sci(ds.attrs['speed_accuracy'])} the reduced kernel takes {1e3 * ours:.3g} ms "
        "a run; " + peer + "scipy's " + ", ".join(cost(m) for m in reduced_methods.SCIPY_METHODS) + "."
    )


def film_sentence(ds: xr.Dataset) -> str:
    """What the thin film costs for converged rings, against the reduced kernel."""
    film_seconds, ours = float(ds.thinfilm_seconds), speeds(ds)[ds.attrs["ours"]][0]
    accuracy = pct(ds.attrs["film_accuracy"])
    if not math.isfinite(film_seconds):
        return f"No thin-film run of this grid reached rings within {accuracy} of its converged run."
    return (
        f"The thin film needs {film_seconds:.2g} s a run for rings within {accuracy} of its converged run, "
        f"{times(film_seconds / ours)} the reduced kernel's {1e3 * ours:.2g} ms."
    )


def _film_caption(ds: xr.Dataset) -> str:
    by_rtol, by_grid = float(ds.film_error_by_rtol), float(ds.film_error_by_grid)
    setter = "tolerance more than by the grid" if by_rtol > by_grid else "grid more than by the tolerance"
    return (
        f"Thin film against grid size and tolerance; reference N={ds.attrs['film_reference_cells']}, rtol=1e-7. "
        f"The ring error is set by the {setter} (the loosest tolerance raises it {by_rtol:.2g} times, the coarsest "
        f"grid {by_grid:.2g} times). " + film_sentence(ds)
    )


def _estimate_caption(ds: xr.Dataset) -> str:
    """What the film's refinement says of its own error, and at what cost."""
    parts = []
    for refine, what in (("n_cells", "grid"), ("rtol", "tolerance")):
        sel = ds.estimate_refine.values == refine
        error, seconds = ds.estimate_error.values[sel], ds.estimate_cpu_time.values[sel]
        order = float(ds.estimate_order.values[sel][0])
        parts.append(
            f"refining the {what}, the finest run ({seconds[-1]:.2g} s CPU) is estimated within {sci(error[-1])}"
            f" (median observed order {order:.2g})"
        )
    return (
        "The thin film's work-precision by its own error estimate: each run's ring radii against the Richardson "
        "extrapolation of its refinement (no external reference; an estimate where the order is not trusted is the "
        "last difference). " + "; ".join(parts) + "."
    )


def _pinned_caption(ds: xr.Dataset) -> str:
    """The pinned drop's chart: each series' finest estimate and cost, the film against the FE."""
    series = ds.pinned_series.values

    def finest(name):
        k = np.flatnonzero(series == name)[-1]
        return k, float(ds.pinned_estimated_error.values[k]), float(ds.pinned_cpu_time.values[k])

    k_fem, fem_error, fem_seconds = finest("fem")
    k_film, film_error, film_seconds = finest("film n_cells")
    against = float(ds.pinned_error_against_fem.values[k_film])
    return (
        f"The pinned drop's profile at V = {ds.attrs['pinned_volume']:g} (cell means on "
        f"{ds.attrs['pinned_common_cells']} cells): estimated error, each series by its own refinement (Richardson on "
        "its last three levels; the last difference where the order is not trusted), against CPU time. "
        f"The finite-element reference (P2 mixed elements graded at the line, ESDIRK3(2), comparisons.fem) at "
        f"{int(ds.pinned_level.values[k_fem])} elements is estimated within {sci(fem_error)} ({fem_seconds:.2g} s); "
        f"the film at N = {int(ds.pinned_level.values[k_film])} within {sci(film_error)} ({film_seconds:.2g} s), and "
        f"it is {sci(against)} from the FE's extrapolation (hollow markers: the film against the FE, an external "
        "check of its own estimate; in rtol the film's estimate is its time error only, the FE sees its grid"
        " error too)."
    )


def _conclusion(ds: xr.Dataset) -> str:
    by_method = speeds(ds)
    ours = by_method[ds.attrs["ours"]][0]
    rivals = [t for m, (t, _) in by_method.items() if m != ds.attrs["ours"] and math.isfinite(t)]
    lead = (
        f"{times(min(rivals) / ours)} faster than the fastest scipy method that reaches it"
        if rivals
        else "and no scipy method reaches it"
    )
    return (
        f"For ring radii to {sci(ds.attrs['speed_accuracy'])} the reduced kernel is the cheapest method, {lead}; the "
        "thin film is the check, not the tool, and the analytic formulas are free but only as accurate as the table "
        "says."
    )


def html_cost(ds: xr.Dataset, figure_paths: dict) -> str:
    """Section 3 as HTML: both work-precision charts, the formulas' table and what follows."""
    formulas = [
        [str(f), fmt(float(e)), fmt(float(t))]
        for f, e, t in zip(ds.formula.values, ds.analytic_error.values, ds.analytic_wall_time.values)
    ]
    return "".join(
        [
            html.heading(TITLE, ANCHOR),
            html.figure(
                figure_paths["work_precision_reduced"],
                "Work-precision of the reduced model's integrators; stars: analytic formulas at zero cost. "
                + speed_sentence(ds),
            ),
            html.table(["formula", "error against simulation", "cost (s)"], formulas),
            ""
            if reduced_methods.PEER in speeds(ds)
            else html.note("The compiled peer was not run:", str(ds.attrs["peer"])),
            html.figure(figure_paths["work_precision_thinfilm"], _film_caption(ds)),
            html.figure(figure_paths["work_precision_estimated"], _estimate_caption(ds)),
            html.figure(figure_paths["work_precision_pinned"], _pinned_caption(ds)),
            html.conclusion(_conclusion(ds)),
        ]
    )


def findings_cost(ds: xr.Dataset) -> dict:
    """The conclusion section 3 adds to the page's opening list."""
    return {"speed": speed_sentence(ds) + " " + film_sentence(ds)}


def numbers_cost(ds: xr.Dataset) -> dict:
    """The report's numbers from section 3."""
    series = ds.pinned_series.values
    finest = {name: int(np.flatnonzero(series == name)[-1]) for name in PINNED_SERIES}
    return {
        "speed_at_accuracy": {m: t for m, (t, _) in speeds(ds).items()},
        "thinfilm_seconds": float(ds.thinfilm_seconds),
        # the pinned drop's h at V = 0.25: each series' finest level, its estimated error and CPU seconds
        "pinned_profile": {
            name: {
                "level": float(ds.pinned_level.values[k]),
                "estimated_error": float(ds.pinned_estimated_error.values[k]),
                "cpu_time": float(ds.pinned_cpu_time.values[k]),
            }
            for name, k in finest.items()
        },
    }
