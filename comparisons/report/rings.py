"""Section 1: where both models lay their rings, on the paper's Fig. 3 scenes and over k_ev."""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

import reduced
import thinfilm
from reduced import Scene
from reduced.contract import Outcome
from reduced.plotting import pyplot

from .. import agreement
from . import html
from .progress import stage
from .settings import RING_TOLERANCE, ReportSettings
from .text import fmt, pct, sci

TITLE = "1. Ring positions: reduced model against thin film"
ANCHOR = "rings"
#: the volume (V0) at which `withdrawn_liquid` looks, and the fraction of the line's radius
#: below which the film's liquid counts as withdrawn inside the line
WITHDRAWN_VOLUME = 0.1
WITHDRAWN = 0.9
#: the deposit profiles' bin edges (R0)
PROFILE_EDGES = np.linspace(0.0, 1.0, 101)
#: the facts of `theta_r_zero_facts`: name in the Dataset, key in the report's numbers, long_name
ZERO_FACTS = (
    ("zero_film_inside_half", "film_inside_half", "thin film's solute inside r = 0.5 R0"),
    ("zero_reduced_inside_half", "reduced_inside_half", "reduced model's solute inside r = 0.5 R0"),
    ("zero_edge_at_0p1", "edge_at_0.1", "end of the film's liquid at V = 0.1 V0"),
    ("zero_edge_at_0p01", "edge_at_0.01", "end of the film's liquid at V = 0.01 V0"),
    ("zero_line_radius", "line_radius", "thin film's contact radius at its end"),
    ("zero_film_left", "film_left", "solute the film held at its end"),
    ("zero_cutoff", "cutoff", "thin film's evaporation cut-off height"),
)
ZERO_UNITS = {"film_inside_half": "1", "reduced_inside_half": "1", "film_left": "1"}


def withdrawn_liquid(film) -> tuple[float, float]:
    """Where the film's liquid ends and where its line is (R0) at V = `WITHDRAWN_VOLUME`."""
    if not (film.volume.values <= WITHDRAWN_VOLUME).any():
        return math.nan, math.nan
    k = int(np.flatnonzero(film.volume.values <= WITHDRAWN_VOLUME)[0])
    return agreement.receding_film_edge(film, WITHDRAWN_VOLUME), float(film.contact_radius.values[k])


def theta_r_zero_facts(red, film) -> dict:
    """The numbers of why the models' deposits differ at theta_R = 0 (see `zero_note`)."""
    return {
        "film_inside_half": float(thinfilm.cumulative_deposit(film, np.array([0.5]))[0]),
        "reduced_inside_half": float(reduced.cumulative_deposit(red, np.array([0.5]))[0]),
        "edge_at_0.1": agreement.receding_film_edge(film, 0.1),
        "edge_at_0.01": agreement.receding_film_edge(film, 0.01),
        "line_radius": float(film.contact_radius.values[-1]),
        "film_left": 1.0 - float(film.deposited_fraction.values[-1]),
        "cutoff": float(film.attrs["film_cutoff_height"]),
    }


# ----------------------------------------------------------------------------- compute
def _edge_or_nan(film, volume: float) -> float:
    """`agreement.receding_film_edge` at `volume`, NaN where the film never got down to it."""
    return agreement.receding_film_edge(film, volume) if (film.volume.values <= volume).any() else math.nan


class RingSectionModel(agreement.ConvergedThinFilmSweepModel):
    """The thin film of section 1 as a model of the sweep engine: two levels and what the section reads.

    Each scene runs on n_cells and on the next level (2 n_cells, rtol / 4), as
    `thinfilm.converge` with two levels refines it; the store holds the finer run, with
    the estimated error of its first `rings` pinning radii (``ring_radius_error``, the
    difference of the two levels, which bounds the finer level's error when the sequence
    converges with ratio^order >= 2) and the facts the section draws: the deposit profile
    on `PROFILE_EDGES` (``deposit_thinfilm``), the solute left to dry in place, where the
    liquid ends at V = `WITHDRAWN_VOLUME` (`withdrawn_liquid`), and the film's side of
    `theta_r_zero_facts`.
    """

    name = "thinfilm-rings"
    extras = {
        **agreement.ConvergedThinFilmSweepModel.extras,
        "dried_in_place": ("1", "solute the thin film held at its end"),
        "liquid_edge": ("R0", f"end of the film's liquid at V = {WITHDRAWN_VOLUME:g} V0"),
        "line_radius": ("R0", f"thin film's contact radius at V = {WITHDRAWN_VOLUME:g} V0"),
        "film_inside_half": ("1", "thin film's solute inside r = 0.5 R0"),
        "edge_at_0p1": ("R0", "end of the film's liquid at V = 0.1 V0"),
        "edge_at_0p01": ("R0", "end of the film's liquid at V = 0.01 V0"),
        "final_line_radius": ("R0", "thin film's contact radius at its end"),
        "film_cutoff_height": ("R0", "thin film's evaporation cut-off height"),
    }
    curves = {
        **agreement.ConvergedThinFilmSweepModel.curves,
        "deposit_thinfilm": ("1/R0^2", "deposit density mu, thin film (annulus means)", "profile_radius"),
    }

    def __init__(self, n_cells: int, rings: int = 4):
        super().__init__(1e-12, n_cells, budget=math.inf, refine="both", rings=rings, max_levels=2)

    def summary(self, film: xr.Dataset, cpu: float) -> dict:
        out = super().summary(film, cpu)
        out["deposit_thinfilm"] = agreement.film_deposit_profile(film, PROFILE_EDGES)
        out["dried_in_place"] = 1.0 - float(film.deposited_fraction.values[-1])
        out["liquid_edge"], out["line_radius"] = withdrawn_liquid(film)
        out["film_inside_half"] = float(thinfilm.cumulative_deposit(film, np.array([0.5]))[0])
        out["edge_at_0p1"] = _edge_or_nan(film, 0.1)
        out["edge_at_0p01"] = _edge_or_nan(film, 0.01)
        out["final_line_radius"] = float(film.contact_radius.values[-1])
        out["film_cutoff_height"] = float(film.attrs["film_cutoff_height"])
        return out

    def samples(self) -> dict:
        centres = 0.5 * (PROFILE_EDGES[1:] + PROFILE_EDGES[:-1])
        return {**super().samples(), "profile_radius": (centres, {"units": "R0", "long_name": "bin centre"})}


def film_with_error(scene: Scene, n_cells: int, rings: int = 4):
    """The thin film of `scene` on n_cells and on the next level (2 n_cells, rtol / 4), and
    the estimated error of the finer one's first `rings` pinning radii (R0).

    The estimate is the difference of the two levels (`thinfilm.converge` with two levels:
    the last difference, which bounds the finer level's error when the sequence converges
    with ratio^order >= 2). Returns (reduced run, finer film or None, outcome message,
    error per ring, NaN where the film failed or laid no such ring). One scene in this
    process, as `RingSectionModel` runs each scene of the section on the sweep engine.
    """
    red = reduced.simulate(scene)
    try:
        result = thinfilm.converge(
            scene, ["ring_radius"], target=1e-12, budget=math.inf, refine="both", max_levels=2, rings=rings,
            n_cells=n_cells, angle=agreement.COMPARISON_ANGLE,
        )  # fmt: skip
    except (thinfilm.ThinFilmError, ValueError) as err:
        return red, None, str(err), np.full(rings, np.nan)
    film = result.dataset
    return red, film, film.attrs.get("outcome_message", ""), result.quantities["ring_radius"].error


def section_films(scenes: list[Scene], n_cells: int, progress=None, workers: int | None = None) -> xr.Dataset:
    """`RingSectionModel` over `scenes` through the sweep engine (`workers` local processes,
    default every core), in memory; `progress` as `reduced.sweep`'s."""
    model = RingSectionModel(n_cells)
    return reduced.sweep(scenes=scenes, model=model, workers=workers, progress=progress).load()


def _first(values: np.ndarray, count: int = 4) -> np.ndarray:
    """The first `count` entries of `values`, NaN-padded to `count`."""
    out = np.full(count, np.nan)
    out[: min(count, values.size)] = values[:count]
    return out


def _film_row(films: xr.Dataset, i: int) -> dict:
    """Scene `i` of `section_films`: its variables' values by name."""
    return {name: films[name].values[i] for name in films.data_vars if "scene" in films[name].dims}


def _ring_columns(red: xr.Dataset, film: dict) -> dict:
    """The first four pinning radii of both models, their relative difference and the film's error
    relative to the reduced radius (as `agreement.ring_difference` and `film_with_error` give them)."""
    radius_reduced = _first(reduced.ring_table(red).radius_pin.values)
    radius_film = _first(np.asarray(film["radius_pin"], dtype=float))
    difference = np.full(4, np.nan)
    if int(film["outcome"]) != int(Outcome.RAISED):
        n = min(4, int(np.isfinite(radius_reduced).sum()), int(np.isfinite(radius_film).sum()))
        difference[:n] = radius_film[:n] / radius_reduced[:n] - 1.0
    error = _first(np.asarray(film["ring_radius_error"], dtype=float))
    return {"radius_reduced": radius_reduced, "radius_film": radius_film, "difference": difference,
            "error": error / radius_reduced}  # fmt: skip


def significant(difference: np.ndarray, error: np.ndarray) -> np.ndarray:
    """Where a film-vs-reduced ring difference is a model difference: larger than the film's
    own estimated error (both relative to the reduced radius); False where either is NaN."""
    with np.errstate(invalid="ignore"):
        return np.abs(difference) > error


def _outcome_text(film: dict) -> str:
    """How the film's run ended, without its time and state (a run that raised: its error)."""
    message = str(film["outcome_message"])
    if int(film["outcome"]) == int(Outcome.RAISED):
        message = message.partition(": ")[2] or message  # the engine's message leads with the error's type
    return message.split(" at t=")[0]


def _fig3_scene(scene: Scene, film: dict) -> dict:
    """Both models on one Fig. 3 scene: deposit profiles, ring differences with the film's
    error, what the film left; `film` is the scene's row of `section_films`."""
    red = reduced.simulate(scene)
    columns = _ring_columns(red, film)
    row = {
        "deposit_reduced": reduced.deposit_profile(red, PROFILE_EDGES),
        "deposit_thinfilm": np.full(PROFILE_EDGES.size - 1, np.nan),
        "ring_difference": columns["difference"],
        "ring_film_error": columns["error"],
        "dried_in_place": math.nan,
        "liquid_edge": math.nan,
        "line_radius": math.nan,
        "film_outcome": _outcome_text(film),
        "zero": None,
    }
    if int(film["outcome"]) != int(Outcome.RAISED):
        row["deposit_thinfilm"] = np.asarray(film["deposit_thinfilm"], dtype=float)
        row["dried_in_place"] = float(film["dried_in_place"])
        if scene.theta_r == 0.0:
            row["zero"] = {
                "film_inside_half": float(film["film_inside_half"]),
                "reduced_inside_half": float(reduced.cumulative_deposit(red, np.array([0.5]))[0]),
                "edge_at_0.1": float(film["edge_at_0p1"]),
                "edge_at_0.01": float(film["edge_at_0p01"]),
                "line_radius": float(film["final_line_radius"]),
                "film_left": float(film["dried_in_place"]),
                "cutoff": float(film["film_cutoff_height"]),
            }
        else:
            row["liquid_edge"], row["line_radius"] = float(film["liquid_edge"]), float(film["line_radius"])
    return row


def _fig3_variables(rows: list[dict]) -> dict:
    def column(name):
        return np.array([row[name] for row in rows])

    by_scene, in_bins = ("theta_r",), ("theta_r", "radius")
    out = {
        "deposit_reduced": (in_bins, np.array([r["deposit_reduced"].values for r in rows]),
                            {"units": "1/R0^2", "long_name": "deposit density mu, reduced (annulus means)"}),
        "deposit_thinfilm": (in_bins, column("deposit_thinfilm"),
                             {"units": "1/R0^2", "long_name": "deposit density mu, thin film (annulus means)"}),
        "ring_difference": (("theta_r", "ring"), column("ring_difference"),
                            {"units": "1", "long_name": "pinning radius, thin film / reduced - 1"}),
        "ring_film_error": (("theta_r", "ring"), column("ring_film_error"),
                            {"units": "1", "long_name": (
                                "thin film's estimated error of its pinning radius / reduced radius "
                                "(difference of its two levels)")}),
        "dried_in_place": (by_scene, column("dried_in_place"),
                           {"units": "1", "long_name": "solute the thin film held at its end"}),
        "liquid_edge": (by_scene, column("liquid_edge"),
                        {"units": "R0", "long_name": f"end of the film's liquid at V = {WITHDRAWN_VOLUME:g} V0"}),
        "line_radius": (by_scene, column("line_radius"),
                        {"units": "R0", "long_name": f"thin film's contact radius at V = {WITHDRAWN_VOLUME:g} V0"}),
        "film_outcome": (by_scene, column("film_outcome").astype(str), {"long_name": "how the thin film ended"}),
    }  # fmt: skip
    zero = next((r["zero"] for r in rows if r["zero"] is not None), None)
    for name, key, long_name in ZERO_FACTS if zero is not None else ():
        out[name] = ((), zero[key], {"units": ZERO_UNITS.get(key, "R0"), "long_name": f"theta_R = 0: {long_name}"})
    return out


def _series_variables(scenes: list[Scene], films: xr.Dataset, offset: int) -> dict:
    """The k_ev series from rows `offset`... of `section_films`: both models' rings, their
    differences and the film's estimated error of each ring (relative to the reduced radius)."""
    dims = ("k_ev", "ring")
    rows = [_film_row(films, offset + i) for i in range(len(scenes))]
    columns = [_ring_columns(reduced.simulate(scene), row) for scene, row in zip(scenes, rows)]

    def column(name):
        return np.array([c[name] for c in columns])

    diff = column("difference")
    return {
        "series_relative_difference": (dims, diff, {"units": "1", "long_name": "thin film / reduced - 1"}),
        "series_film_error": (dims, column("error"), {"units": "1", "long_name": (
            "thin film's estimated error of its pinning radius / reduced radius (difference of its two levels)")}),
        "series_radius_reduced": (dims, column("radius_reduced"),
                                  {"units": "R0", "long_name": "pinning radius, reduced model"}),
        "series_radius_thinfilm": (dims, column("radius_film"),
                                   {"units": "R0", "long_name": "pinning radius, thin film"}),
        "series_max_profile_deviation": (("k_ev",), np.array([float(r["max_profile_deviation"]) for r in rows]),
                                         {"units": "1", "long_name": "largest |h - parabola| / H while V >= 0.1"}),
        "series_worst": (("k_ev",), np.nanmax(np.abs(diff[:, 1:]), axis=1),
                         {"units": "1", "long_name": "largest |relative difference| of rings 2-4"}),
        "series_film_outcome": (("k_ev",), np.array([_outcome_text(r) for r in rows]).astype(str),
                                {"long_name": "how the thin film ended"}),
    }  # fmt: skip


def compute_rings(settings: ReportSettings, progress=None, workers: int | None = None) -> xr.Dataset:
    """Both models on the Fig. 3 scenes (theta_r) and on the paper's scene over k_ev.

    Each Fig. 3 scene gives the deposit profiles of both models on 100 bins, the relative
    difference of the first four pinning radii with the film's estimated error of each,
    the solute the film left to dry in place and, at theta_R = 0, the facts of
    `theta_r_zero_facts` (``zero_*``); the ``series_*`` variables are the same over
    ``k_ev`` at theta_R = 0.2. Every thin film runs on two levels (`RingSectionModel`)
    through the sweep engine, on `workers` local processes (default every core); the
    reduced model runs here (ms a scene).
    """
    bar = stage(progress, "ring positions", len(settings.fig3_theta_r) + len(settings.k_ev_series))
    fig3 = [Scene(theta_r=theta_r) for theta_r in settings.fig3_theta_r]
    series = [Scene(k_ev=k) for k in settings.k_ev_series]
    films = section_films(fig3 + series, settings.n_cells, progress=False if bar is None else bar, workers=workers)
    rows = [_fig3_scene(scene, _film_row(films, i)) for i, scene in enumerate(fig3)]
    centres = rows[0]["deposit_reduced"].radius.values
    return xr.Dataset(
        {**_fig3_variables(rows), **_series_variables(series, films, len(fig3))},
        coords={
            "theta_r": ("theta_r", np.asarray(settings.fig3_theta_r, dtype=float), {"units": "rad"}),
            "radius": ("radius", centres, {"units": "R0", "long_name": "bin centre"}),
            "ring": ("ring", np.arange(1, 5), {"long_name": "ring number, outermost first"}),
            "k_ev": ("k_ev", np.asarray(settings.k_ev_series, dtype=float), {"units": "1"}),
        },
        attrs={
            "n_cells": 2 * settings.n_cells,
            "n_cells_coarse": settings.n_cells,
            "angle": agreement.COMPARISON_ANGLE,
            "scene_k_ev": Scene().k_ev,
            "series_theta_r": Scene().theta_r,
            "ring_tolerance": RING_TOLERANCE,
        },
    )


# ----------------------------------------------------------------------------- draw
def draw_rings_overlay(ds: xr.Dataset):
    """The deposit profiles of both models, one panel per Fig. 3 scene."""
    plt = pyplot()
    n = ds.sizes["theta_r"]
    cols = min(3, n)
    rows = math.ceil(n / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 3.4 * rows), constrained_layout=True, squeeze=False)
    radius = ds.radius.values
    for ax, theta_r in zip(axes.flat, ds.theta_r.values):
        scene = ds.sel(theta_r=theta_r)
        ax.step(radius, scene.deposit_reduced.values, where="mid", color="k", lw=1, label="reduced")
        if np.isfinite(scene.dried_in_place.values):  # the thin film ran
            ax.step(radius, scene.deposit_thinfilm.values, where="mid", color="C1", lw=1, label="thin film")
            if theta_r == 0.0:
                ax.text(
                    0.03,
                    0.5,
                    "stuck line: the film's liquid\nwithdraws inside it and its\ndry edge leaves solute behind",
                    transform=ax.transAxes,
                    fontsize=7,
                    color="C1",
                    va="center",
                )
        ax.set(
            yscale="log",
            xlabel=r"$r/R_0$",
            ylabel=r"deposit density $\mu$ (solute per $R_0^2$)",
            title=rf"$\theta_R$ = {theta_r:g}, $k_\mathrm{{ev}}$ = {ds.attrs['scene_k_ev']:g}",
        )
        ax.legend(fontsize=7, loc="upper center")
    for ax in list(axes.flat)[n:]:
        ax.set_visible(False)
    return fig


def draw_rings_vs_kev(ds: xr.Dataset):
    """The ring-radius difference of rings 2-4 against k_ev (filled), with the film's own estimated
    error of each ring (its error bar, open, dashed) and the tolerance."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.5, 4.2), constrained_layout=True)
    for ring in range(1, 4):
        ax.loglog(ds.k_ev, np.abs(ds.series_relative_difference[:, ring]), "o-", color=f"C{ring - 1}",
                  label=f"ring {ring + 1}: |difference|")  # fmt: skip
    tolerance = ds.attrs["ring_tolerance"]
    ax.axhline(tolerance, color="C3", ls="--", lw=1, label=f"{100 * tolerance:g} % tolerance")
    for ring in range(1, 4):
        ax.loglog(ds.k_ev, np.clip(ds.series_film_error[:, ring], 1e-12, None), "v--", mfc="none", lw=0.8,
                  color=f"C{ring - 1}", label=f"ring {ring + 1}: film's error")  # fmt: skip
    ax.set(
        xlabel=r"evaporation rate $k_\mathrm{ev}$ (1)",
        ylabel=r"$|R_\mathrm{pin}^\mathrm{film}/R_\mathrm{pin}^\mathrm{red} - 1|$ (1)",
        title=rf"$\theta_R$ = 0.2, $\theta_0=\theta_e$ = 0.4; film N = {ds.attrs['n_cells']}",
    )
    ax.legend(fontsize=7, ncols=2)
    return fig


def draw_rings_error_bars(ds: xr.Dataset):
    """Each Fig. 3 scene's |ring difference| (film / reduced - 1, filled) against the film's
    own estimated error of that ring (its error bar, open), rings 2-4 on a log scale."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.8, 4.2), constrained_layout=True)
    rings = ds.ring.values[1:]
    n = ds.sizes["theta_r"]
    for i, theta_r in enumerate(ds.theta_r.values):
        diff, err = np.abs(ds.ring_difference.values[i, 1:]), ds.ring_film_error.values[i, 1:]
        if not np.isfinite(diff).any():
            continue
        x = rings + 0.1 * (i - (n - 1) / 2)
        ax.semilogy(x, diff, "o", color=f"C{i}", label=rf"$\theta_R$ = {theta_r:g}: |difference|")
        ax.semilogy(x, np.clip(err, 1e-12, None), "v", mfc="none", color=f"C{i}", label="film's error")
        ax.vlines(x, np.clip(err, 1e-12, None), diff, color=f"C{i}", lw=0.6, alpha=0.6)
    ax.set(
        xticks=rings,
        xlabel="ring (outermost first; ring 1 is R0 in both)",
        ylabel=r"$|R_\mathrm{pin}^\mathrm{film}/R_\mathrm{pin}^\mathrm{red} - 1|$ (1)",
        title=f"film (N = {ds.attrs['n_cells']}) against reduced, and the film's own error",
    )
    ax.legend(fontsize=7, ncols=2)
    return fig


def draw_rings(ds: xr.Dataset) -> dict:
    """Figure name -> Figure of section 1."""
    return {
        "rings_overlay": draw_rings_overlay(ds),
        "rings_error_bars": draw_rings_error_bars(ds),
        "rings_vs_kev": draw_rings_vs_kev(ds),
    }


# ----------------------------------------------------------------------------- html
def zero_facts(ds: xr.Dataset) -> dict | None:
    """The theta_R = 0 facts under their names in the report's numbers, or None."""
    if ZERO_FACTS[0][0] not in ds:
        return None
    return {key: float(ds[name]) for name, key, _ in ZERO_FACTS}


def zero_note(facts: dict) -> str:
    """Why the models' deposits differ at theta_R = 0, with the numbers of this run.

    The line never depins (theta falls to 0 while stuck): the reduced model's drop stays a
    cap whose outward flow carries every particle to the stuck line; the thin film's
    uniform evaporation empties the film near the line faster than capillary flow refills
    it once the drop is flat, so the liquid withdraws inside the stuck line and the dry edge
    lays down the solute it passes where it is.
    """
    return (
        "At theta_R = 0 the line never depins in either model. The reduced model keeps the drop a spherical cap "
        "to the end of drying, and its outward flow carries every particle to the stuck line: "
        f"{facts['reduced_inside_half']:.1e} of the solute ends inside r = 0.5 R0. The thin film's line stays "
        f"stuck too (at R = {facts['line_radius']:.3f} R0), but under uniform evaporation the film near the line "
        "of a flattening drop empties faster than capillary flow refills it (the film relaxes ever more slowly as "
        f"the angle falls): it thins below the cut-off height {facts['cutoff']:g} R0 and the liquid withdraws "
        f"inside the stuck line, to r = {facts['edge_at_0.1']:.2f} R0 at V = 0.1 V0 and "
        f"{facts['edge_at_0.01']:.2f} R0 at V = 0.01 V0. The dry edge lays down the solute it passes where it is: "
        f"{pct(facts['film_inside_half'])} of the solute ends inside r = 0.5 R0 (and the last "
        f"{pct(facts['film_left'])} dries in place at the end). The floor of the film's profile is this receding "
        "film, a limit of the reduced model's cap assumption at vanishing angle, not a numerical artefact."
    )


def _withdrawn_sentences(ds: xr.Dataset) -> str:
    """The other scenes whose liquid withdrew inside the line at V = `WITHDRAWN_VOLUME`."""
    edge, line = ds.liquid_edge.values, ds.line_radius.values
    return "".join(
        f" The same withdrawal shapes the thin film's deposit at theta_R = {t:g}: at V = {WITHDRAWN_VOLUME:g} V0 "
        f"its liquid ends at r = {e:.2f} R0 inside the line at {r:.2f} R0."
        for t, e, r in zip(ds.theta_r.values, edge, line)
        if e < WITHDRAWN * r
    )


def _ring_cell(difference: float, error: float) -> str:
    """A ring difference with the film's error; marked where it is within that error."""
    if not math.isfinite(difference):
        return fmt(difference, ".2e")
    if difference == 0.0 and error == 0.0:  # the first ring: both models pin at R0
        return "0 (both at R0)"
    text = f"{fmt(difference, '.2e')} \u00b1 {fmt(error, '.1e')}"
    return text if significant(np.array(difference), np.array(error)) else text + " (within the film's error)"


def _fig3_table(ds: xr.Dataset) -> str:
    rows = [
        [float(t), ds.attrs["scene_k_ev"]]
        + [_ring_cell(d, e) for d, e in zip(ds.ring_difference.values[i], ds.ring_film_error.values[i])]
        + [fmt(float(np.nanmax(ds.ring_film_error.values[i])) if np.isfinite(ds.ring_film_error.values[i]).any()
               else math.nan, ".1e")]
        + [pct(float(ds.dried_in_place.values[i])), str(ds.film_outcome.values[i])]
        for i, t in enumerate(ds.theta_r.values)
    ]  # fmt: skip
    header = ["theta_R", "k_ev", "ring 1", "ring 2", "ring 3", "ring 4", "film's estimated error (largest)",
              "left to dry in place", "thin-film outcome"]  # fmt: skip
    return html.table(header, rows)


def model_differences(ds: xr.Dataset, prefix: str = "") -> tuple[int, int]:
    """How many ring differences (rings 2-4: the first is R0 in both) exceed the film's error,
    of how many measured: of the Fig. 3 scenes, or with ``prefix="series"`` of the k_ev series."""
    if prefix:
        diff, err = ds[f"{prefix}_relative_difference"].values[:, 1:], ds[f"{prefix}_film_error"].values[:, 1:]
    else:
        diff, err = ds.ring_difference.values[:, 1:], ds.ring_film_error.values[:, 1:]
    measured = np.isfinite(diff) & np.isfinite(err)
    return int(np.count_nonzero(significant(diff, err) & measured)), int(np.count_nonzero(measured))


def _series_table(ds: xr.Dataset) -> str:
    rows = [
        [fmt(float(k))]
        + [_ring_cell(d, e) for d, e in zip(ds.series_relative_difference.values[i, 1:],
                                            ds.series_film_error.values[i, 1:])]
        + [fmt(float(ds.series_max_profile_deviation[i])), str(ds.series_film_outcome.values[i])]
        for i, k in enumerate(ds.k_ev.values)
    ]  # fmt: skip
    header = ["k_ev", "ring 2", "ring 3", "ring 4", "max deviation from parabola", "thin-film outcome"]
    return html.table(header, rows)


def _error_bar_caption(ds: xr.Dataset) -> str:
    model, measured = model_differences(ds)
    return (
        "Ring differences of the Fig. 3 scenes (filled) and the thin film's estimated error of each ring (open): "
        f"{model} of the {measured} measured differences of rings 2-4 exceed the film's error and are differences "
        "of the models; the others are within what the film can resolve."
    )


def _fig3_worst(ds: xr.Dataset) -> list[float]:
    """The largest ring difference of each Fig. 3 scene whose line slips (theta_R > 0)."""
    diff = ds.ring_difference.values
    return [
        float(np.nanmax(np.abs(diff[i])))
        for i, t in enumerate(ds.theta_r.values)
        if t > 0 and np.isfinite(diff[i]).any()
    ]


def _conclusion(ds: xr.Dataset) -> str:
    worst, k_ev = ds.series_worst.values, ds.k_ev.values
    tolerance = ds.attrs["ring_tolerance"]
    agree = [float(k) for k, w in zip(k_ev, worst) if w < tolerance]
    return (
        f"The reduced model places the rings where the thin film does, within {100 * tolerance:g} %, for "
        + (f"k_ev <= {sci(max(agree))}" if agree else "none of these k_ev")
        + f" (theta_R = 0.2); at k_ev = {sci(float(k_ev[-1]))} its rings are {pct(float(worst[-1]))} off"
        + (
            ", and at theta_R = 0, where the angle falls to zero with the line stuck, the two deposits differ in kind."
            if zero_facts(ds) is not None
            else "."
        )
    )


def html_rings(ds: xr.Dataset, figure_paths: dict) -> str:
    """Section 1 as HTML: its figures, the two tables, the theta_R = 0 note and the conclusion."""
    fig3_worst = _fig3_worst(ds)
    worst, k_ev = ds.series_worst.values, ds.k_ev.values
    parts = [
        html.heading(TITLE, ANCHOR),
        f"<p>Thin film at N = {ds.attrs['n_cells']} cells, angle measured by a parabola fitted to the film "
        f"(<code>angle='{ds.attrs['angle']}'</code>), run to its end of drying. "
        "Relative differences of the first four pinning radii, each with the film's own estimated error (the "
        f"difference from its run at N = {ds.attrs['n_cells_coarse']} and four times the tolerance); a difference "
        "counts as a model difference only where it exceeds that error. 'Left to dry in place' is the solute the "
        "thin film still held when it ended (nowhere thicker than two cut-off heights), which it lays down where "
        "it is.</p>",
        html.figure(
            figure_paths["rings_overlay"],
            "Deposit profiles (annulus means, 100 bins) of the paper's Fig. 3 scenes: where the line slips the rings "
            "of both models nearly coincide"
            + (f" (first four rings within {pct(max(fig3_worst))})" if fig3_worst else "")
            + "; at theta_R = 0 the thin film's floor across the spot comes from its receding film (below).",
        ),
        html.figure(figure_paths["rings_error_bars"], _error_bar_caption(ds)),
        _fig3_table(ds),
    ]
    facts = zero_facts(ds)
    if facts is not None:
        parts.append(html.note("Why theta_R = 0 differs.", zero_note(facts) + _withdrawn_sentences(ds)))
    parts += [
        html.figure(
            figure_paths["rings_vs_kev"],
            "Ring-radius difference between the models against the evaporation rate: the largest of rings 2-4 "
            f"{'grows' if worst[-1] > worst[0] else 'falls'} from {pct(float(worst[0]))} at k_ev = "
            f"{sci(float(k_ev[0]))} to {pct(float(worst[-1]))} at k_ev = {sci(float(k_ev[-1]))}; the dashed lines "
            "are the thin film's estimated error of each ring (the difference of its two levels): "
            + "{} of the {} measured differences exceed it.".format(*model_differences(ds, "series")),
        ),
        _series_table(ds),
        html.conclusion(_conclusion(ds)),
    ]
    return "".join(parts)


def findings_rings(ds: xr.Dataset) -> dict:
    """The conclusions section 1 adds to the page's opening list."""
    worst, k_ev = ds.series_worst.values, ds.k_ev.values
    out = {
        "rings": "Ring agreement: on the paper's scene (theta_R = 0.2) the thin film lays rings 2-4 within "
        + ", ".join(f"{pct(w)} (k_ev = {sci(k)})" for w, k in zip(worst, k_ev))
        + " of the reduced model's."
    }
    facts = zero_facts(ds)
    if facts is not None:
        out["theta_r_zero"] = (
            "At theta_R = 0 the deposits differ in kind, from the scene: the reduced model carries all but "
            f"{facts['reduced_inside_half']:.0e} of the solute to the stuck line, while the thin film leaves "
            f"{pct(facts['film_inside_half'])} inside r = 0.5 R0, because its liquid withdraws inside the stuck "
            "line of the flattening drop (section 1)."
        )
    return out


def numbers_rings(ds: xr.Dataset) -> dict:
    """The report's numbers from section 1."""
    facts = zero_facts(ds)
    return {} if facts is None else {"theta_r_zero": facts}
