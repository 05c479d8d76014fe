"""Reduced model against thin film: ring radii, deposits and the parabolic-profile check."""

from __future__ import annotations

import html
import math

import numpy as np
import xarray as xr

import reduced
import thinfilm
from reduced import Scene
from reduced.contract import Outcome
from reduced.plotting import pyplot

from .html import table as table_html

#: the angle measure the comparisons use: a fitted parabola is measured from the film, so
#: the comparison can fail (the volume angle repeats the reduced model's Eq. 2 exactly)
COMPARISON_ANGLE = "fit"


def run_both(scene: Scene, n_cells: int = 100, angle: str = COMPARISON_ANGLE, **film_numerics):
    """Both models on one scene; the thin film's failure is returned, not raised."""
    red = reduced.simulate(scene)
    try:
        film = thinfilm.simulate(scene, n_cells=n_cells, angle=angle, progress=False, throw=False, **film_numerics)
    except (thinfilm.ThinFilmError, ValueError) as err:
        return red, None, str(err)
    return red, film, film.attrs.get("outcome_message", "")


def ring_difference(red: xr.Dataset, film: xr.Dataset | None, rings: int = 4) -> np.ndarray:
    """Relative difference of the first `rings` pinning radii (film/reduced - 1); NaN if missing."""
    out = np.full(rings, np.nan)
    if film is None:
        return out
    a = reduced.ring_table(red).radius_pin.values[:rings]
    b = reduced.ring_table(film).radius_pin.values[:rings]
    n = min(a.size, b.size)
    out[:n] = b[:n] / a[:n] - 1.0
    return out


def film_deposit_profile(film: xr.Dataset, edges: np.ndarray) -> np.ndarray:
    """The thin film's deposit as annulus means on `edges` (same normalisation as reduced)."""
    return thinfilm.deposit_profile(film, edges).values


def comparison_table(
    scenes: list[Scene], n_cells: int = 100, rings: int = 4, progress=None, **film_numerics
) -> xr.Dataset:
    """Ring radii of both models over a list of scenes, and their differences.

    `film_numerics` are fields of `thinfilm.ThinFilmNumerics` (``volume_end=0.05`` compares
    the rings laid down while V >= 0.05, at a third of the cost of a run to the end).
    """
    diffs = np.full((len(scenes), rings), np.nan)
    red_r = np.full((len(scenes), rings), np.nan)
    film_r = np.full((len(scenes), rings), np.nan)
    deviation = np.full(len(scenes), np.nan)
    messages = []
    for i, scene in enumerate(scenes):
        red, film, message = run_both(scene, n_cells=n_cells, **film_numerics)
        a = reduced.ring_table(red).radius_pin.values[:rings]
        red_r[i, : a.size] = a
        if film is not None:
            b = reduced.ring_table(film).radius_pin.values[:rings]
            film_r[i, : b.size] = b
            diffs[i] = ring_difference(red, film, rings)
            deviation[i] = worst_deviation(film)
        messages.append(message)
        if progress is not None:
            progress.update()
    dims = ("scene", "ring")
    return xr.Dataset(
        {
            "radius_reduced": (dims, red_r, {"units": "R0", "long_name": "pinning radius, reduced model"}),
            "radius_thinfilm": (dims, film_r, {"units": "R0", "long_name": "pinning radius, thin film"}),
            "relative_difference": (dims, diffs, {"units": "1", "long_name": "thin film / reduced - 1"}),
            "max_profile_deviation": (
                ("scene",),
                deviation,
                {"units": "1", "long_name": "largest |h - parabola| / H while V >= 0.1"},
            ),
            "theta_r": (("scene",), [s.theta_r for s in scenes], {"units": "rad"}),
            "k_ev": (("scene",), [s.k_ev for s in scenes], {"units": "1"}),
            "alpha": (("scene",), [s.alpha for s in scenes], {"units": "1"}),
            "film_outcome": (("scene",), messages),
        },
        attrs={"n_cells": n_cells, "angle": COMPARISON_ANGLE, **film_numerics},
    )


def validity_map(k_evs, theta_rs, n_cells: int = 100, rings: int = 4, progress=None, **film_numerics) -> xr.Dataset:
    """Largest profile deviation and ring-radius difference over (k_ev, theta_R).

    The ring difference is the largest |film/reduced - 1| of rings 2 to `rings` that both
    models laid down (the first ring is at R0 in both); NaN where they share no second
    ring (a single ring, or a thin film stopped by ``volume_end`` before the second), with
    the radius of the worst ring beside it. `film_numerics` go to every thin-film run (see
    `comparison_table`).
    """
    scenes = [Scene(k_ev=k, theta_r=t) for k in k_evs for t in theta_rs]
    table = comparison_table(scenes, n_cells=n_cells, rings=rings, progress=progress, **film_numerics)
    shape = (len(k_evs), len(theta_rs))
    inner = np.abs(table.relative_difference.values[:, 1:])
    compared = np.isfinite(inner).any(axis=1)
    worst = np.full(len(scenes), np.nan)
    worst_radius = np.full(len(scenes), np.nan)
    if compared.any():
        k = np.nanargmax(np.where(np.isfinite(inner[compared]), inner[compared], -1.0), axis=1)
        worst[compared] = inner[compared][np.arange(k.size), k]
        worst_radius[compared] = table.radius_reduced.values[compared, 1:][np.arange(k.size), k]
    dims = ("k_ev", "theta_r")
    return xr.Dataset(
        {
            "max_profile_deviation": (
                dims,
                table.max_profile_deviation.values.reshape(shape),
                {"units": "1", "long_name": "largest |h - parabola| / H while V >= 0.1"},
            ),
            "ring_difference": (
                dims,
                worst.reshape(shape),
                {"units": "1", "long_name": f"largest |relative difference| of rings 2 to {rings}"},
            ),
            "worst_ring_radius": (
                dims,
                worst_radius.reshape(shape),
                {"units": "R0", "long_name": "reduced model's radius of the ring that differs most"},
            ),
        },
        coords={"k_ev": np.asarray(k_evs), "theta_r": np.asarray(theta_rs)},
        attrs={"n_cells": n_cells, "angle": COMPARISON_ANGLE, **film_numerics},
    )


def agreement_limit(vmap: xr.Dataset, tolerance: float = 0.02, min_theta_r: float = 0.0) -> float:
    """The largest k_ev of the map up to which the rings of every scene agree within `tolerance`.

    Only scenes with theta_R >= `min_theta_r` (rad) and a second ring to compare count;
    rows (k_ev ascending) are taken from the smallest while each stays below `tolerance`.
    NaN if the first row already fails.
    """
    columns = vmap.theta_r.values >= min_theta_r
    values = vmap.ring_difference.values[:, columns]
    limit = math.nan
    for i in np.argsort(vmap.k_ev.values):
        row = values[i][np.isfinite(values[i])]
        if (row >= tolerance).any():
            break
        limit = float(vmap.k_ev.values[i])
    return limit


def receding_film_edge(film: xr.Dataset, volume: float) -> float:
    """Where the film's liquid ends (R0) at the first output with V <= `volume`.

    The film counts as liquid where it is thicker than its evaporation cut-off; outside,
    up to the contact line, it is the dry edge that lays down the solute it overtakes.
    """
    k = int(np.flatnonzero(film.volume.values <= volume)[0])
    wet = film.film_height.values[k] > film.attrs["film_cutoff_height"]
    return float(film.r.values[k][wet].max()) if wet.any() else 0.0


def deviation_at(film: xr.Dataset, volume: float = 0.5) -> float:
    """Largest |h - parabola| / H of the film at the first output with V <= volume."""
    k = int(np.flatnonzero(film.volume.values <= volume)[0])
    return float(film["profile_deviation_max"].values[k])


def worst_deviation(film: xr.Dataset, min_volume: float = 0.1) -> float:
    """Largest |h - parabola| / H over the outputs with V >= min_volume.

    Late in drying (V -> 0) the drop is small and the effective k_ev ~ k_ev / R grows, so the
    deviation is reported over the part of the run that lays down most of the rings.
    """
    keep = film.volume.values >= min_volume
    return float(film["profile_deviation_max"].values[keep].max())


def deviation_slope(k_evs, deviations) -> float:
    """Exponent p of max deviation ~ k_ev^p, fitted in log-log."""
    k, d = np.log(np.asarray(k_evs)), np.log(np.asarray(deviations))
    good = np.isfinite(d)
    return float(np.polyfit(k[good], d[good], 1)[0]) if good.sum() >= 2 else math.nan


# ----------------------------------------------------------------------------- the whole deposit
#: radii (R0) on which the cumulative deposits of both models are compared
DEPOSIT_RADII = np.linspace(0.0, 1.0, 1001)


def deposit_distance(red: xr.Dataset, film: xr.Dataset, radii=DEPOSIT_RADII) -> float:
    """L1 distance of the two models' cumulative deposits, int_0^1 |F_film(r) - F_red(r)| dr.

    F(r) is the fraction of the solute deposited inside r (`reduced.cumulative_deposit`,
    `thinfilm.cumulative_deposit`); the distance is in units of R0, between 0 (the same
    deposit) and 1 (all the solute at the centre in one model, at R0 in the other). Moving
    all the solute by a distance d moves F by d in this measure.
    """
    difference = thinfilm.cumulative_deposit(film, radii) - reduced.cumulative_deposit(red, radii)
    return float(np.trapezoid(np.abs(difference), radii))


def deposit_comparison(k_evs, theta_rs, n_cells: int = 100, angle: str = COMPARISON_ANGLE, progress=None):
    """The whole deposits of both models over (k_ev, theta_R): distance, R_S, dried in place.

    Each thin-film run goes to its end of drying. Returns a Dataset over (k_ev, theta_r)
    with ``deposit_distance`` (`deposit_distance`, R0), ``innermost_ring_reduced`` and
    ``innermost_ring_thinfilm`` (R_S, NaN without a visible ring), ``rings_reduced`` and
    ``rings_thinfilm`` (visible rings), ``dried_in_place`` (the solute the film still held
    at its end), ``film_outcome``; and the cumulative deposits ``cumulative_reduced`` and
    ``cumulative_thinfilm`` on ``radius``.
    """
    shape = (len(k_evs), len(theta_rs))
    names = ("deposit_distance", "innermost_ring_reduced", "innermost_ring_thinfilm", "dried_in_place")
    values = {name: np.full(shape, np.nan) for name in names}
    rings = {name: np.zeros(shape, dtype=int) for name in ("rings_reduced", "rings_thinfilm")}
    outcome = np.full(shape, int(Outcome.RAISED), dtype=np.int8)
    cumulative = {name: np.full((*shape, DEPOSIT_RADII.size), np.nan) for name in ("reduced", "thinfilm")}
    for i, k_ev in enumerate(k_evs):
        for j, theta_r in enumerate(theta_rs):
            scene = Scene(k_ev=k_ev, theta_r=theta_r)
            red, film, _ = run_both(scene, n_cells=n_cells, angle=angle)
            table = reduced.ring_table(red)
            values["innermost_ring_reduced"][i, j] = float(table["innermost_ring_radius"])
            rings["rings_reduced"][i, j] = int(table["ring_count"])
            cumulative["reduced"][i, j] = reduced.cumulative_deposit(red, DEPOSIT_RADII)
            if film is not None:
                outcome[i, j] = film.attrs["outcome"]
                film_table = reduced.ring_table(film)
                values["innermost_ring_thinfilm"][i, j] = float(film_table["innermost_ring_radius"])
                rings["rings_thinfilm"][i, j] = int(film_table["ring_count"])
                if Outcome(film.attrs["outcome"]).succeeded:
                    values["deposit_distance"][i, j] = deposit_distance(red, film)
                    values["dried_in_place"][i, j] = 1.0 - float(film["deposited_fraction"][-1])
                    cumulative["thinfilm"][i, j] = thinfilm.cumulative_deposit(film, DEPOSIT_RADII)
            if progress is not None:
                progress.update()
    dims = ("k_ev", "theta_r")

    def var(name, data, units, long_name, extra_dims=()):
        return name, ((*dims, *extra_dims), data, {"units": units, "long_name": long_name})

    data_vars = dict(
        [
            var("deposit_distance", values["deposit_distance"], "R0", "int |F_film - F_red| dr"),
            var("innermost_ring_reduced", values["innermost_ring_reduced"], "R0", "R_S, reduced"),
            var("innermost_ring_thinfilm", values["innermost_ring_thinfilm"], "R0", "R_S, thin film"),
            var("rings_reduced", rings["rings_reduced"], "1", "visible rings, reduced"),
            var("rings_thinfilm", rings["rings_thinfilm"], "1", "visible rings, thin film"),
            var("dried_in_place", values["dried_in_place"], "1", "solute the film held at its end"),
            var("cumulative_reduced", cumulative["reduced"], "1", "F(r), reduced", ("radius",)),
            var("cumulative_thinfilm", cumulative["thinfilm"], "1", "F(r), thin film", ("radius",)),
        ]
    )
    data_vars["film_outcome"] = (dims, outcome, {"long_name": "thin-film outcome (reduced.contract.Outcome)"})
    coords = {"k_ev": np.asarray(k_evs, dtype=float), "theta_r": np.asarray(theta_rs, dtype=float)}
    coords["radius"] = DEPOSIT_RADII
    return xr.Dataset(data_vars, coords=coords, attrs={"n_cells": n_cells, "angle": angle})


def deposit_scenes(settings) -> tuple[tuple, tuple]:
    """The (k_ev, theta_R) grid of the report's deposit section: theta_R from 0 to theta_e.

    The quick report leaves out k_ev = 1e-4, whose receding films take tens of thousands
    of steps with the fitted angle (its coupling to the cells is not in the Jacobian).
    """
    theta_e = Scene().theta_e
    quick = settings.n_cells < 100
    k_evs = (1e-3, 1e-2) if quick else (1e-4, 1e-3, 1e-2)
    theta_rs = (0.0, 0.5 * theta_e, theta_e) if quick else tuple(np.linspace(0.0, theta_e, 5))
    return k_evs, theta_rs


def deposit_scene_count(settings) -> int:
    """How many scenes `section_deposits` runs (for the report's progress bar)."""
    k_evs, theta_rs = deposit_scenes(settings)
    return len(k_evs) * len(theta_rs)


def section_deposits(rep, settings, progress) -> None:
    """The report's comparison of the whole deposits: distance, R_S of both, F(r) drawn.

    `rep` is a `comparisons.report.Report`, `settings` its `ReportSettings`; both models run
    every scene of `deposit_scenes`, the thin film to its end of drying at settings.n_cells.
    """
    plt = pyplot()
    k_evs, theta_rs = deposit_scenes(settings)
    table = deposit_comparison(k_evs, theta_rs, n_cells=settings.n_cells, progress=progress)
    rep.numbers["deposit_comparison"] = table
    worst = (
        float(np.nanmax(table["deposit_distance"].values)) if np.isfinite(table["deposit_distance"]).any() else math.nan
    )
    rep.numbers["deposit_distance_max"] = worst
    left = table["dried_in_place"].values
    left_range = (float(np.nanmin(left)), float(np.nanmax(left))) if np.isfinite(left).any() else (math.nan,) * 2
    rep.numbers["dried_in_place_range"] = left_range
    rep.section("7. The whole deposit: reduced model against thin film", "deposits")
    rep.text(
        f"<p>Both models to the end of drying (thin film at N = {settings.n_cells}, angle "
        f"<code>'{html.escape(COMPARISON_ANGLE)}'</code>). Distance of the deposits: the L1 distance of the "
        "cumulative deposits, &int;<sub>0</sub><sup>1</sup> |F<sub>film</sub>(r) - F<sub>reduced</sub>(r)| dr in "
        f"R0 (moving all the solute by d moves it by d). Largest over the scenes: {worst:.3g} R0.</p>"
        "<p class='note'><strong>Liquid left at the end of a thin-film run.</strong> The thin film is a continuum "
        "film down to its evaporation cut-off height: it ends when the film is nowhere thicker than two cut-off "
        "heights (or, with the line receding, is that thin on average), and the solute it still holds then dries "
        f"in place, spread over each cell's annulus: here {100 * left_range[0]:.2g}-{100 * left_range[1]:.2g} % of "
        "the solute ('dried in place' below). The reduced model has no cut-off and runs to V ~ 1e-25, when all "
        "but 1e-12 of the solute is deposited, so this part of the film's deposit has no counterpart in it and "
        "adds to the distance of the two deposits.</p>"
    )
    fig, axes = plt.subplots(1, 2, figsize=(11, 4), constrained_layout=True)
    ax = axes[0]
    for j, theta_r in enumerate(theta_rs):
        ax.semilogx(k_evs, table["deposit_distance"].values[:, j], "o-", label=rf"$\theta_R$={theta_r:.2g}")
    ax.set(
        xlabel=r"evaporation rate $k_\mathrm{ev}$ (1)",
        ylabel=r"$\int_0^1 |F_\mathrm{film} - F_\mathrm{red}|\,dr$ ($R_0$)",
        title="distance of the deposits",
    )
    ax.legend(fontsize=8)
    ax = axes[1]
    i = int(np.argmin(np.abs(np.log(np.asarray(k_evs) / 1e-3))))  # the k_ev nearest the paper's 1e-3
    middle = k_evs[i]
    for j, theta_r in enumerate(theta_rs):
        colour = f"C{j}"
        ax.plot(DEPOSIT_RADII, table["cumulative_reduced"].values[i, j], color=colour, lw=1, ls="--")
        ax.plot(
            DEPOSIT_RADII,
            table["cumulative_thinfilm"].values[i, j],
            color=colour,
            lw=1,
            label=rf"$\theta_R$={theta_r:.2g}",
        )
    ax.set(
        xlabel=r"$r/R_0$",
        ylabel=r"$F(r)$: fraction of the solute deposited inside $r$ (1)",
        title=rf"$F(r)$ at $k_\mathrm{{ev}}$ = {middle:g}",
    )
    handles = ax.get_legend_handles_labels()[0] + [
        plt.Line2D([], [], color="0.3", lw=1, label="thin film"),
        plt.Line2D([], [], color="0.3", lw=1, ls="--", label="reduced"),
    ]
    ax.legend(handles=handles, fontsize=8)
    distances = table["deposit_distance"].values
    far = np.unravel_index(np.nanargmax(distances), distances.shape) if np.isfinite(worst) else None
    rep.figure(
        fig,
        "deposit_distance.png",
        "Left: distance of the two models' whole deposits against k_ev for theta_R from 0 to theta_e. "
        "Right: the cumulative deposits of both models at the middle k_ev. "
        + (
            f"The deposits are furthest apart ({worst:.2g} R0) at k_ev = {k_evs[far[0]]:g}, "
            f"theta_R = {theta_rs[far[1]]:.2g}; elsewhere the two F(r) nearly coincide."
            if far is not None
            else "No thin-film run finished."
        ),
    )  # fmt: skip
    rows = []
    for i, k_ev in enumerate(k_evs):
        for j, theta_r in enumerate(theta_rs):
            rows.append(
                [
                    f"{k_ev:g}",
                    f"{theta_r:.2g}",
                    f"{table['deposit_distance'].values[i, j]:.3g}",
                    f"{table['innermost_ring_reduced'].values[i, j]:.4g}",
                    f"{table['innermost_ring_thinfilm'].values[i, j]:.4g}",
                    f"{table['rings_reduced'].values[i, j]} / {table['rings_thinfilm'].values[i, j]}",
                    f"{table['dried_in_place'].values[i, j]:.2g}",
                    Outcome(int(table["film_outcome"].values[i, j])).label,
                ]
            )
    header = ("k_ev", "theta_R", "distance (R0)", "R_S reduced", "R_S thin film", "rings red / film", "dried in place",
              "thin-film outcome")  # fmt: skip
    rep.text(table_html(header, rows))
    typical = float(np.nanmedian(distances)) if np.isfinite(distances).any() else math.nan
    rep.findings["deposits"] = (
        f"Whole deposits: the cumulative deposits of the two models are {typical:.2g} R0 apart (L1, median over "
        f"{np.isfinite(distances).sum()} scenes) and at most {worst:.2g} R0"
        + (f" (k_ev = {k_evs[far[0]]:g}, theta_R = {theta_rs[far[1]]:.2g})" if far is not None else "")
        + f"; the thin film leaves {100 * left_range[0]:.2g}-{100 * left_range[1]:.2g} % of the solute to dry in "
        "place at its end."
    )
    rep.conclusion(
        f"Beyond the ring radii the two deposits agree to a typical {typical:.2g} R0 in the L1 distance of F(r)"
        + (
            f"; the largest difference, at theta_R = {theta_rs[far[1]]:.2g}, "
            + (
                "comes from the scene: the thin film's liquid withdraws inside the stuck line (section 1)."
                if theta_rs[far[1]] == 0.0
                else f"is at k_ev = {k_evs[far[0]]:g}."
            )
            if far is not None
            else "."
        )
    )
