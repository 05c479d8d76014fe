"""Section 2: the thin film's deviation from the parabola, and the reduced model's validity map."""

from __future__ import annotations

import math
import pathlib

import numpy as np
import xarray as xr
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

import reduced
from reduced import Scene, theory
from reduced.contract import Outcome
from reduced.plotting import pyplot

from .. import agreement
from . import html
from . import rings as rings_section
from .progress import stage
from .settings import RING_TOLERANCE, ReportSettings
from .text import pct, sci, span

TITLE = "2. The parabolic-profile check and the validity map"
ANCHOR = "profile"
#: where the validity map's Eq. 17 boundary is drawn: this many theta_R/theta_e across the map
BOUNDARY_POINTS = 200


def cell_edges(centres, log: bool = False) -> np.ndarray:
    """Edges of the cells around grid points (midpoints; geometric midpoints if `log`)."""
    x = np.log(np.asarray(centres, dtype=float)) if log else np.asarray(centres, dtype=float)
    if x.size == 1:
        edges = np.array([x[0] - 0.5, x[0] + 0.5])
    else:
        mid = 0.5 * (x[1:] + x[:-1])
        edges = np.concatenate([[2 * x[0] - mid[0]], mid, [2 * x[-1] - mid[-1]]])
    return np.exp(edges) if log else edges


# ----------------------------------------------------------------------------- compute
def error_store(map_store) -> pathlib.Path | None:
    """Where the validity map's coarser films go beside its store `map_store` (None: no store):
    ``map.nc`` -> ``map.coarser.nc``."""
    if map_store is None:
        return None
    path = pathlib.Path(map_store)
    return path.with_name(f"{path.stem}.coarser{path.suffix}")


def _deviation_series(settings: ReportSettings, progress, workers: int | None = None) -> dict:
    """The pinned film's deviation from the parabola against time, one curve per k_ev.

    The films run through the sweep engine (`agreement.PinnedSeriesModel`, one scene a k_ev)
    on `workers` local processes (default all cores); the curves are their output samples.
    """
    bar = stage(progress, "parabolic profile", len(settings.k_ev_series))
    scenes = [Scene(k_ev=k, alpha=math.inf, theta_r=0.0) for k in settings.k_ev_series]
    model = agreement.PinnedSeriesModel(n_cells=settings.n_cells)
    films = reduced.sweep(scenes=scenes, model=model, workers=workers, progress=False if bar is None else bar).load()
    failed = [str(m) for m, o in zip(films.outcome_message.values, films.outcome.values) if not Outcome(o).succeeded]
    if failed:
        raise RuntimeError(f"a pinned film of the parabolic-profile check failed: {failed[0]}")
    samples = max(int(np.isfinite(films.series_time.values).sum(axis=1).max()), 1)
    time = films.series_time.values[:, :samples]
    deviation = films.series_deviation.values[:, :samples]
    maxima = films.deviation_at_half_volume.values.astype(float)
    floors = films.deviation_floor.values
    floor = float(np.min(floors[np.isfinite(floors)])) if np.isfinite(floors).any() else math.inf
    dims = ("series_k_ev", "sample")
    return {
        "series_time": (dims, time, {"units": "tau_ev", "long_name": "time of the output (NaN: past the run's end)"}),
        "series_deviation": (dims, deviation, {"units": "1", "long_name": "largest |h - parabola| / H"}),
        "deviation_at_half_volume": (("series_k_ev",), np.array(maxima, dtype=float),
                                     {"units": "1", "long_name": "largest |h - parabola| / H at V = V0/2"}),
        "deviation_floor": ((), floor, {"units": "1", "long_name": "smallest deviation at t >= 0.02 tau_ev"}),
        "deviation_slope": ((), agreement.deviation_slope(settings.k_ev_series, maxima),
                            {"units": "1", "long_name": "exponent p of deviation ~ k_ev^p at V = V0/2"}),
    }  # fmt: skip


def _map_summary(vmap: xr.Dataset, theta_e: float) -> dict:
    """The validity map's reading: where the rings agree and what differs where they do not."""
    ring_diff = vmap.ring_difference.values
    compared = np.isfinite(ring_diff)
    agree, miss = compared & (ring_diff < RING_TOLERANCE), compared & (ring_diff >= RING_TOLERANCE)
    deviation = vmap.max_profile_deviation.values

    def median(values, where):
        return float(np.median(values[where])) if where.any() else math.nan

    def scalar(value, units, long_name):
        return (), value, {"units": units, "long_name": long_name}

    tolerance = f"{100 * RING_TOLERANCE:g} %"
    return {
        "agreement_k_ev_limit": scalar(agreement.agreement_limit(vmap, RING_TOLERANCE), "1",
                                       f"largest k_ev up to which every scene's rings agree within {tolerance}"),
        "agreement_k_ev_limit_half": scalar(
            agreement.agreement_limit(vmap, RING_TOLERANCE, min_theta_r=0.5 * theta_e), "1",
            f"largest k_ev up to which the rings agree within {tolerance} at theta_R/theta_e >= 0.5"),
        "agreement_fraction": scalar(float(agree.sum() / compared.sum()) if compared.any() else math.nan, "1",
                                     f"fraction of the compared scenes whose rings agree within {tolerance}"),
        "miss_ring_radius": scalar(median(vmap.worst_ring_radius.values, miss), "R0",
                                   "median radius of the ring that differs most, where the rings differ"),
        "miss_deviation": scalar(median(deviation, miss), "1", "median deviation where the rings differ"),
        "agree_deviation": scalar(median(deviation, agree), "1", "median deviation where the rings agree"),
        "agree_count": scalar(int(agree.sum()), "1", f"scenes whose rings agree within {tolerance}"),
        "miss_count": scalar(int(miss.sum()), "1", f"scenes whose rings differ by {tolerance} or more"),
        **_error_summary(vmap, miss),
    }  # fmt: skip


def _error_summary(vmap: xr.Dataset, miss: np.ndarray) -> dict:
    """How the map's ring differences stand against the film's estimated error (``ring_film_error``)."""
    if "ring_film_error" not in vmap:
        return {}
    error, diff = vmap.ring_film_error.values, vmap.ring_difference.values
    measured = np.isfinite(diff) & np.isfinite(error)
    beyond = rings_section.significant(diff, error) & measured

    def scalar(value, long_name):
        return (), value, {"units": "1", "long_name": long_name}

    return {
        "error_measured_count": scalar(int(measured.sum()), "scenes with a ring difference and the film's error of it"),
        "beyond_error_count": scalar(int(beyond.sum()), "scenes whose ring difference exceeds the film's error"),
        "model_miss_count": scalar(int((beyond & miss).sum()),
                                   "scenes whose rings differ beyond the tolerance and beyond the film's error"),
        "median_film_error": scalar(float(np.median(error[measured])) if measured.any() else math.nan,
                                    "median of the film's estimated error of the ring that differs most"),
    }  # fmt: skip


def compute_profile(settings: ReportSettings, progress=None) -> xr.Dataset:
    """The pinned film's deviation from the parabola over k_ev, and the validity map.

    ``series_*`` hold the curves against time (``series_k_ev``), the other variables the
    map over (``k_ev``, ``theta_r``) of `agreement.validity_map`, its reading
    (`_map_summary`) and Eq. 17's single-ring boundary across it.
    """
    series = _deviation_series(settings, progress)
    # the map's films and those one level coarser, for the film's error
    bar = stage(progress, "validity map", 2 * len(settings.map_k_ev) * len(settings.map_theta_r))
    vmap = agreement.validity_map(
        settings.map_k_ev,
        settings.map_theta_r,
        n_cells=settings.map_cells,
        progress=bar,
        store=settings.map_store,
        volume_end=settings.map_volume_end,
        film_error=True,
        error_store=error_store(settings.map_store),
    )
    theta_e = Scene().theta_e
    x_edges = cell_edges(vmap.theta_r.values / theta_e)
    ratio = np.linspace(x_edges[0], x_edges[-1], BOUNDARY_POINTS)
    boundary = np.array([theory.critical_k_ev(Scene(theta_r=max(x, 1e-3) * theta_e)) for x in ratio])
    ds = vmap.assign(series).assign(_map_summary(vmap, theta_e))
    ds["boundary_k_ev"] = ("boundary_ratio", boundary, {"units": "1", "long_name": "Eq. 17 critical k_ev"})
    return ds.assign_coords(
        series_k_ev=("series_k_ev", np.asarray(settings.k_ev_series, dtype=float), {"units": "1"}),
        boundary_ratio=("boundary_ratio", ratio, {"units": "1", "long_name": "theta_R / theta_e"}),
    ).assign_attrs(
        theta_e=theta_e,
        ring_tolerance=RING_TOLERANCE,
        series_n_cells=settings.n_cells,
        map_volume_end=settings.map_volume_end,
    )


# ----------------------------------------------------------------------------- draw
def draw_deviation_vs_time(ds: xr.Dataset):
    """The pinned film's deviation from the parabola against time, one line per k_ev."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.5, 4.2), constrained_layout=True)
    for i, k in enumerate(ds.series_k_ev.values):
        ran = np.isfinite(ds.series_time.values[i])
        ax.semilogy(
            ds.series_time.values[i, ran], ds.series_deviation.values[i, ran], label=rf"$k_\mathrm{{ev}}$ = {k:g}"
        )
    floor = float(ds.deviation_floor)
    if math.isfinite(floor) and floor > 0:
        ax.set_ylim(bottom=0.3 * floor)
    ax.set(
        xlabel=r"time $t/\tau_\mathrm{ev}$",
        ylabel=r"max $|h-h_\mathrm{parabola}|/H$ (1)",
        title=r"pinned drop ($\alpha=\infty$), to the end of drying",
    )
    ax.legend(fontsize=8)
    return fig


def _map_panel(fig, ax, ds: xr.Dataset, name: str, label: str) -> list:
    """One panel of the validity map; returns its legend handles."""
    tolerance = ds.attrs["ring_tolerance"]
    ratio = ds.theta_r.values / ds.attrs["theta_e"]
    x_edges, y_edges = cell_edges(ratio), cell_edges(ds.k_ev, log=True)
    ring_diff = ds.ring_difference.values
    values = ds[name].values
    shown = np.log10(np.where(values > 0, values, np.nan))  # NaN: nothing to compare, the grey background
    ax.set_facecolor("0.85")
    mesh = ax.pcolormesh(x_edges, y_edges, shown, cmap="viridis")
    fig.colorbar(mesh, ax=ax, label=label)
    handles = []
    crosses = (ring_diff < tolerance).any() and (ring_diff > tolerance).any()
    if np.isfinite(ring_diff).sum() >= 4 and crosses:
        filled = np.where(np.isfinite(ring_diff), ring_diff, 0.0)  # no second ring: nothing disagrees
        ax.contour(ratio, ds.k_ev, filled, levels=[tolerance], colors="C3", linewidths=2)
        handles.append(Line2D([], [], color="C3", lw=2, label=f"{100 * tolerance:g} % ring difference"))
    # Eq. 17's multi-ring boundary: above it the drop lays a single ring, and there is no second ring to compare
    ax.plot(ds.boundary_ratio, ds.boundary_k_ev, color="w", ls="--", lw=1.5)
    handles.append(Line2D([], [], color="k", ls="--", lw=1.5, label="Eq. 17: a single ring above"))  # black on the page
    if name == "ring_difference" and np.isnan(ring_diff).any():
        handles.append(Patch(color="0.85", label="no second ring to compare"))
    if name == "ring_difference" and "ring_film_error" in ds:
        # where the difference is no larger than the film's own error it is not a model difference
        within = np.isfinite(ring_diff) & ~rings_section.significant(ring_diff, ds.ring_film_error.values)
        k, t = np.nonzero(within)
        ax.scatter(ratio[t], ds.k_ev.values[k], marker="x", s=18, color="w", lw=1)
        handles.append(Line2D([], [], color="k", marker="x", ls="none", label="within the film's error"))
    ax.set(
        yscale="log",
        ylim=(y_edges[0], y_edges[-1]),
        xlabel=r"$\theta_R/\theta_e$",
        ylabel=r"evaporation rate $k_\mathrm{ev}$ (1)",
    )
    return handles


def draw_validity_map(ds: xr.Dataset):
    """The deviation from the parabola and the ring difference over (theta_R/theta_e, k_ev)."""
    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(11.5, 4.6), constrained_layout=True)
    panels = (
        ("max_profile_deviation", r"$\log_{10}$ max $|h-h_\mathrm{parabola}|/H$ while $V \geq 0.1$"),
        ("ring_difference", r"$\log_{10}$ largest ring difference"),
    )
    for ax, (name, label) in zip(axes, panels):
        handles = _map_panel(fig, ax, ds, name, label)
    fig.legend(handles=handles, loc="outside lower center", ncol=len(handles), fontsize=8, frameon=False)
    axes[0].set_title("thin film's deviation from the parabola", fontsize="medium")
    axes[1].set_title("ring-radius difference, thin film against reduced", fontsize="medium")
    return fig


def draw_profile(ds: xr.Dataset) -> dict:
    """Figure name -> Figure of section 2."""
    return {"deviation_vs_time": draw_deviation_vs_time(ds), "validity_map": draw_validity_map(ds)}


# ----------------------------------------------------------------------------- html
def _region(ds: xr.Dataset) -> str:
    def upto(k):
        return f"k_ev <= {sci(k)}" if math.isfinite(k) else "no k_ev of the map"

    ratio = ds.theta_r.values / ds.attrs["theta_e"]
    return (
        f"{upto(float(ds.agreement_k_ev_limit))} at every theta_R/theta_e of {span(ratio)} and "
        f"{upto(float(ds.agreement_k_ev_limit_half))} at theta_R/theta_e >= 0.5"
    )


def _misses(ds: xr.Dataset) -> str:
    if not (int(ds.miss_count) and int(ds.agree_count)):
        return "no mapped scene differs by more"
    return (
        f"where they differ by more, the ring that differs most lies at a median radius of "
        f"{float(ds.miss_ring_radius):.2g} R0 and the film deviates from the parabola by a median "
        f"{pct(float(ds.miss_deviation))}, against {pct(float(ds.agree_deviation))} where they agree"
    )


def _error_sentence(ds: xr.Dataset) -> str:
    """The map's differences against the film's estimated error, as a sentence ("" without it)."""
    if "error_measured_count" not in ds:
        return ""
    return (
        f" The film's estimated error of the ring that differs most (its difference from the film at "
        f"N = {ds.attrs['film_error_n_cells']} and four times rtol; median {float(ds.median_film_error):.1e} of the "
        f"radius) is below the difference in {int(ds.beyond_error_count)} of {int(ds.error_measured_count)} scenes; "
        f"white crosses mark those where it is not, differences the film cannot resolve. "
        f"{int(ds.model_miss_count)} of the {int(ds.miss_count)} scenes beyond {100 * ds.attrs['ring_tolerance']:g} % "
        "exceed the film's error too: differences of the models."
    )


def html_profile(ds: xr.Dataset, figure_paths: dict) -> str:
    """Section 2 as HTML: the deviation against time, the validity map and what follows."""
    slope, maxima = float(ds.deviation_slope), ds.deviation_at_half_volume.values
    tolerance = ds.attrs["ring_tolerance"]
    return "".join(
        [
            html.heading(TITLE, ANCHOR),
            "<p>The reduced model assumes the drop is a spherical cap (a parabola in the small-angle limit). Largest "
            "|h - parabola| / H of the same volume and radius over the thin film, against time and over "
            "(k_ev, theta_R).</p>",
            html.figure(
                figure_paths["deviation_vs_time"],
                f"Deviation of the thin film from the parabola during drying, pinned line: it scales as "
                f"k_ev^{slope:.2f} and grows late in drying, when the flat drop relaxes ever more slowly.",
            ),
            f"<p>Pinned drop at V = V0/2: the deviation scales as k_ev^{slope:.2f} "
            f"({', '.join(f'{m:.2g}' for m in maxima)} at k_ev = "
            f"{', '.join(f'{k:g}' for k in ds.series_k_ev.values)}).</p>",
            html.figure(
                figure_paths["validity_map"],
                f"Validity map of the reduced model ({ds.sizes['k_ev']} x {ds.sizes['theta_r']} scenes, thin film "
                f"at N = {ds.attrs['n_cells']}, rings 2-4 laid down while V >= {ds.attrs['map_volume_end']:g}): "
                f"inside the red contour the rings differ by more than {100 * tolerance:g} %. They agree in "
                f"{pct(float(ds.agreement_fraction))} of the compared scenes, for {_region(ds)}." + _error_sentence(ds),
            ),
            html.conclusion(f"The reduced model is valid for {_region(ds)}; {_misses(ds)}."),
        ]
    )


def findings_profile(ds: xr.Dataset) -> dict:
    """The conclusion section 2 adds to the page's opening list."""
    tolerance = ds.attrs["ring_tolerance"]
    return {
        "validity": f"Validity of the reduced model: its rings lie within {100 * tolerance:g} % of the thin film's "
        f"in {pct(float(ds.agreement_fraction))} of the mapped (k_ev, theta_R) scenes, for {_region(ds)}; "
        f"{_misses(ds)}. The pinned film's deviation from the parabola grows as k_ev^{float(ds.deviation_slope):.2f}."
    }


def numbers_profile(ds: xr.Dataset) -> dict:
    """The report's numbers from section 2."""
    out = {name: float(ds[name]) for name in ("deviation_slope",)}
    out["deviation_at_half_volume"] = tuple(float(m) for m in ds.deviation_at_half_volume.values)
    for name in ("agreement_k_ev_limit", "agreement_k_ev_limit_half", "agreement_fraction"):
        out[name] = float(ds[name])
    return out


def validity_map(ds: xr.Dataset) -> xr.Dataset:
    """The validity map alone (`agreement.validity_map`'s variables) from section 2's Dataset."""
    names = ["max_profile_deviation", "ring_difference", "worst_ring_radius", "ring_film_error"]
    return ds[[name for name in names if name in ds]]
