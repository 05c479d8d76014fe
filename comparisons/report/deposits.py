"""Section 7: the whole deposits of both models, to the end of drying, over k_ev and theta_R."""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

from reduced.contract import Outcome
from reduced.plotting import pyplot

from .. import agreement
from . import html
from .progress import stage
from .settings import ReportSettings

TITLE = "7. The whole deposit: reduced model against thin film"
ANCHOR = "deposits"
#: the k_ev whose cumulative deposits are drawn: the scene's nearest to the paper's
DRAWN_K_EV = 1e-3


def deposit_steps(settings: ReportSettings) -> int:
    """The scenes `compute_deposits` runs (its share of the report's progress bar)."""
    return 2 * len(settings.deposit_k_ev) * len(settings.deposit_theta_r)  # the films and those one level coarser


def compute_deposits(settings: ReportSettings, progress=None) -> xr.Dataset:
    """`agreement.deposit_comparison` over the settings' (k_ev, theta_R), the thin film to its
    end of drying (through the sweep engine, on all cores), with the numbers the text reads
    (`read_deposits`)."""
    bar = stage(progress, "whole deposits", deposit_steps(settings))
    table = agreement.deposit_comparison(
        settings.deposit_k_ev,
        settings.deposit_theta_r,
        n_cells=settings.n_cells,
        progress=False if bar is None else bar,
        film_error=True,
    )
    return read_deposits(table)


def read_deposits(table: xr.Dataset) -> xr.Dataset:
    """A `agreement.deposit_comparison` table with what the text reads of it: the largest and
    median distance, where the largest is, the range of the solute the film left to dry in
    place, and the k_ev whose F(r) are drawn."""
    k_evs, theta_rs = table.k_ev.values, table.theta_r.values
    distances, left = table["deposit_distance"].values, table["dried_in_place"].values
    finite = np.isfinite(distances).any()
    far = np.unravel_index(np.nanargmax(distances), distances.shape) if finite else (None, None)
    left_range = (float(np.nanmin(left)), float(np.nanmax(left))) if np.isfinite(left).any() else (math.nan,) * 2
    nearest = int(np.argmin(np.abs(np.log(k_evs / DRAWN_K_EV))))

    def scalar(value, units, long_name):
        return (), value, {"units": units, "long_name": long_name}

    return table.assign(
        deposit_distance_max=scalar(float(np.nanmax(distances)) if finite else math.nan, "R0", "largest distance"),
        deposit_distance_median=scalar(float(np.nanmedian(distances)) if finite else math.nan, "R0",
                                       "median distance over the scenes whose thin film finished"),
        farthest_k_ev=scalar(float(k_evs[far[0]]) if finite else math.nan, "1", "k_ev of the largest distance"),
        farthest_theta_r=scalar(float(theta_rs[far[1]]) if finite else math.nan, "rad",
                                "theta_R of the largest distance"),
        dried_in_place_min=scalar(left_range[0], "1", "least solute the film left to dry in place"),
        dried_in_place_max=scalar(left_range[1], "1", "most solute the film left to dry in place"),
        drawn_k_ev=scalar(float(k_evs[nearest]), "1", "k_ev whose cumulative deposits are drawn"),
    )  # fmt: skip


# ----------------------------------------------------------------------------- draw
def draw_deposit_distance(ds: xr.Dataset):
    """The distance of both deposits against k_ev, and both F(r) at the drawn k_ev."""
    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(11, 4), constrained_layout=True)
    ax = axes[0]
    for j, theta_r in enumerate(ds.theta_r.values):
        ax.semilogx(ds.k_ev.values, ds.deposit_distance.values[:, j], "o-", label=rf"$\theta_R$={theta_r:.2g}")
    ax.set(
        xlabel=r"evaporation rate $k_\mathrm{ev}$ (1)",
        ylabel=r"$\int_0^1 |F_\mathrm{film} - F_\mathrm{red}|\,dr$ ($R_0$)",
        title="distance of the deposits",
    )
    ax.legend(fontsize=8)
    ax = axes[1]
    drawn = ds.sel(k_ev=float(ds.drawn_k_ev))
    for j, theta_r in enumerate(ds.theta_r.values):
        colour = f"C{j}"
        ax.plot(ds.radius, drawn.cumulative_reduced.values[j], color=colour, lw=1, ls="--")
        ax.plot(ds.radius, drawn.cumulative_thinfilm.values[j], color=colour, lw=1, label=rf"$\theta_R$={theta_r:.2g}")
    ax.set(
        xlabel=r"$r/R_0$",
        ylabel=r"$F(r)$: fraction of the solute deposited inside $r$ (1)",
        title=rf"$F(r)$ at $k_\mathrm{{ev}}$ = {float(ds.drawn_k_ev):g}",
    )
    handles = ax.get_legend_handles_labels()[0] + [
        plt.Line2D([], [], color="0.3", lw=1, label="thin film"),
        plt.Line2D([], [], color="0.3", lw=1, ls="--", label="reduced"),
    ]
    ax.legend(handles=handles, fontsize=8)
    return fig


def draw_deposits(ds: xr.Dataset) -> dict:
    """Figure name -> Figure of section 7."""
    return {"deposit_distance": draw_deposit_distance(ds)}


# ----------------------------------------------------------------------------- html
def _where_farthest(ds: xr.Dataset) -> str:
    return f"k_ev = {float(ds.farthest_k_ev):g}, theta_R = {float(ds.farthest_theta_r):.2g}"


def _left_range(ds: xr.Dataset) -> str:
    return f"{100 * float(ds.dried_in_place_min):.2g}-{100 * float(ds.dried_in_place_max):.2g} %"


def _introduction(ds: xr.Dataset) -> str:
    return (
        f"<p>Both models to the end of drying (thin film at N = {ds.attrs['n_cells']}, angle "
        f"<code>'{html.escape(ds.attrs['angle'])}'</code>). Distance of the deposits: the L1 distance of the "
        "cumulative deposits, &int;<sub>0</sub><sup>1</sup> |F<sub>film</sub>(r) - F<sub>reduced</sub>(r)| dr in "
        f"R0 (moving all the solute by d moves it by d). Largest over the scenes: "
        f"{float(ds.deposit_distance_max):.3g} R0."
        + (
            " After each '\u00b1' in the table the thin film's estimated error of that number: its difference from "
            f"the film at N = {ds.attrs['n_cells'] // 2} and four times the tolerance."
            if "innermost_ring_film_error" in ds
            else ""
        )
        + "</p>"
        "<p class='note'><strong>Liquid left at the end of a thin-film run.</strong> The thin film is a continuum "
        "film down to its evaporation cut-off height: it ends when the film is nowhere thicker than two cut-off "
        "heights (or, with the line receding, is that thin on average), and the solute it still holds then dries "
        f"in place, spread over each cell's annulus: here {_left_range(ds)} of "
        "the solute ('dried in place' below). The reduced model has no cut-off and runs to V ~ 1e-25, when all "
        "but 1e-12 of the solute is deposited, so this part of the film's deposit has no counterpart in it and "
        "adds to the distance of the two deposits.</p>"
    )


def _caption(ds: xr.Dataset) -> str:
    farthest = (
        f"The deposits are furthest apart ({float(ds.deposit_distance_max):.2g} R0) at {_where_farthest(ds)}; "
        "elsewhere the two F(r) nearly coincide."
        if math.isfinite(float(ds.deposit_distance_max))
        else "No thin-film run finished."
    )
    return (
        "Left: distance of the two models' whole deposits against k_ev for theta_R from 0 to theta_e. "
        "Right: the cumulative deposits of both models at the middle k_ev. " + farthest
    )


def _r_s(value: float) -> str:
    """R_S as the table writes it: without a visible ring there is none (not NaN)."""
    return f"{value:.4g}" if math.isfinite(value) else "none (no ring)"


def _with_error(text: str, ds: xr.Dataset, name: str, i: int, j: int) -> str:
    """`text` with the film's estimated error `name` of scene (i, j) after a '\u00b1', where there is one."""
    if name not in ds or not math.isfinite(ds[name].values[i, j]):
        return text
    return f"{text} \u00b1 {ds[name].values[i, j]:.1g}"


def _table(ds: xr.Dataset) -> str:
    rows = [
        [
            f"{k_ev:g}",
            f"{theta_r:.2g}",
            _with_error(f"{ds['deposit_distance'].values[i, j]:.3g}", ds, "deposit_distance_film_error", i, j),
            _r_s(ds["innermost_ring_reduced"].values[i, j]),
            _with_error(_r_s(ds["innermost_ring_thinfilm"].values[i, j]), ds, "innermost_ring_film_error", i, j),
            f"{ds['rings_reduced'].values[i, j]} / {ds['rings_thinfilm'].values[i, j]}",
            f"{ds['dried_in_place'].values[i, j]:.2g}",
            Outcome(int(ds["film_outcome"].values[i, j])).label,
        ]
        for i, k_ev in enumerate(ds.k_ev.values)
        for j, theta_r in enumerate(ds.theta_r.values)
    ]
    header = ("k_ev", "theta_R", "distance (R0)", "R_S reduced", "R_S thin film", "rings red / film", "dried in place",
              "thin-film outcome")  # fmt: skip
    return html.table(header, rows)


def _conclusion(ds: xr.Dataset) -> str:
    sentence = (
        f"Beyond the ring radii the two deposits agree to a typical {float(ds.deposit_distance_median):.2g} R0 in "
        "the L1 distance of F(r)"
    )
    if not math.isfinite(float(ds.deposit_distance_max)):
        return sentence + "."
    theta_r = float(ds.farthest_theta_r)
    return sentence + (
        f"; the largest difference, at theta_R = {theta_r:.2g}, "
        + (
            "comes from the scene: the thin film's liquid withdraws inside the stuck line (section 1)."
            if theta_r == 0.0
            else f"is at k_ev = {float(ds.farthest_k_ev):g}."
        )
    )


def html_deposits(ds: xr.Dataset, figure_paths: dict) -> str:
    """Section 7 as HTML: the distances, both F(r), the table of every scene and what follows."""
    return "".join(
        [
            html.heading(TITLE, ANCHOR),
            _introduction(ds),
            html.figure(figure_paths["deposit_distance"], _caption(ds)),
            _table(ds),
            html.conclusion(_conclusion(ds)),
        ]
    )


def findings_deposits(ds: xr.Dataset) -> dict:
    """The conclusion section 7 adds to the page's opening list."""
    worst = float(ds.deposit_distance_max)
    return {
        "deposits": f"Whole deposits: the cumulative deposits of the two models are "
        f"{float(ds.deposit_distance_median):.2g} R0 apart (L1, median over "
        f"{np.isfinite(ds.deposit_distance.values).sum()} scenes) and at most {worst:.2g} R0"
        + (f" ({_where_farthest(ds)})" if math.isfinite(worst) else "")
        + f"; the thin film leaves {_left_range(ds)} of the solute to dry in place at its end."
    }


def numbers_deposits(ds: xr.Dataset) -> dict:
    """The report's numbers from section 7."""
    return {
        "deposit_distance_max": float(ds.deposit_distance_max),
        "dried_in_place_range": (float(ds.dried_in_place_min), float(ds.dried_in_place_max)),
    }
