"""Reduced model against thin film: ring radii, deposits and the parabolic-profile check."""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np
import xarray as xr

import reduced
import thinfilm
from reduced import Scene
from reduced.contract import Outcome, check_choice, check_integer, check_range, succeeded
from reduced.sweeps import SweepModel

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


class ThinFilmSweepModel(SweepModel):
    """The thin film with its numerics as a model of the sweep engine (`reduced.sweep`'s ``model=``).

    Each scene runs `thinfilm.simulate` with ``throw=False``: a film that fails keeps its
    outcome and message, and the sweep goes on. Besides the ring table and outcome the store
    holds the extras below. `cost` is the reduced model's count of stick phases (each a
    slip and a re-pinning the film resolves in many steps; 0.2 ms to find), by which the
    costliest scenes are handed out first.

    Parameters
    ----------
    n_cells : int
        The film's cells (`thinfilm.ThinFilmNumerics.n_cells`).
    angle : str
        The angle measure of the contact line (`thinfilm.ThinFilmModel.angle`).
    **fields
        Other fields of `thinfilm.ThinFilmNumerics` or `thinfilm.ThinFilmModel` by name,
        e.g. ``volume_end=0.05``; checked here, before any run.
    """

    name = "thinfilm"
    title = "Sweep of the axisymmetric thin-film (lubrication) model of a drying drop"
    packages = ("numpy", "numba", "xarray", "py-pde")
    extras = {
        "max_profile_deviation": ("1", "largest |h - parabola| / H while V >= 0.1"),
        "steps": ("1", "time steps of the film's integrator"),
        "volume_error": ("1", "largest |volume - (1 - evaporated)| of the run, relative to V0"),
        "solute_error": ("1", "largest relative error of the solute balance of the run"),
        "wall_time": ("s", "wall-clock seconds of the film's run (differs run to run)"),
        "cpu_time": ("s", "CPU seconds of the film's run in its process (differs run to run)"),
    }

    def __init__(self, n_cells: int = 100, angle: str = COMPARISON_ANGLE, **fields):
        numerics_names = {f.name for f in dataclasses.fields(thinfilm.ThinFilmNumerics)}
        model_names = {f.name for f in dataclasses.fields(thinfilm.ThinFilmModel)}
        unknown = sorted(set(fields) - numerics_names - model_names)
        if unknown:
            raise ValueError(
                f"{unknown[0]}={fields[unknown[0]]!r} is not a field of thinfilm.ThinFilmNumerics or ThinFilmModel"
            )
        self.numerics = thinfilm.ThinFilmNumerics(
            n_cells=n_cells, **{k: v for k, v in fields.items() if k in numerics_names}
        )
        self.film_model = thinfilm.ThinFilmModel(angle=angle, **{k: v for k, v in fields.items() if k in model_names})
        self.settings = {"n_cells": n_cells, "angle": angle, **fields}

    def __call__(self, scene: Scene) -> dict:
        cpu = time.process_time()
        film = thinfilm.simulate(scene, model=self.film_model, numerics=self.numerics, progress=False, throw=False)
        return self.summary(film, time.process_time() - cpu)

    def summary(self, film: xr.Dataset, cpu: float) -> dict:
        """What the store holds of the run `film` (its CPU seconds `cpu`): the summary keys and the extras."""
        table = reduced.ring_table(film)
        keep = film.volume.values >= 0.1
        return {
            "outcome": int(film.attrs["outcome"]),
            "outcome_message": str(film.attrs.get("outcome_message", "")),
            "ring_count": int(table["ring_count"]),
            "stick_phase_count": int(table["stick_phase_count"]),
            "innermost_ring_radius": float(table["innermost_ring_radius"]),
            "drying_time": float(film.time.values[-1]),
            "radius_pin": table.radius_pin.values,
            "solute_fraction": table.solute_fraction.values,
            "visible": table.visible.values,
            "max_profile_deviation": worst_deviation(film) if keep.any() else math.nan,
            "steps": float(film.attrs.get("steps", math.nan)),
            "volume_error": float(np.abs(film.volume_error.values).max()),
            "solute_error": float(np.abs(film.solute_error.values).max()),
            "wall_time": float(film.attrs.get("wall_time", math.nan)),
            "cpu_time": cpu,
        }

    def attrs(self) -> dict:
        return {**self.numerics.as_attrs(), **{f"film_{k}": v for k, v in self.settings.items() if k != "n_cells"}}

    def cost(self, scene: Scene) -> float:
        return 1.0 + reduced.run_summary(scene)["stick_phase_count"]

    def warm_up(self) -> None:
        # the film's compiled functions and those of its summary (the ring table's), once in
        # the parent: forked workers start with them instead of each loading them again
        film = thinfilm.simulate(Scene(), model=self.film_model, n_cells=16, volume_end=0.9, progress=False,
                                 throw=False)  # fmt: skip
        ThinFilmSweepModel.summary(self, film, 0.0)


#: `ConvergedThinFilmSweepModel`'s codes of why a refinement stopped (``convergence_stop``)
STOP_CODES = {"target": 0, "budget": 1, "levels": 2}


class ConvergedThinFilmSweepModel(ThinFilmSweepModel):
    """The thin film refined to a convergence target (`thinfilm.converge`) at every scene of a sweep.

    Each scene is refined from the given numerics (the coarsest level) until the relative
    error estimates of its first `rings` ring radii reach `target`, or `budget` CPU seconds or
    `max_levels` run out. The store holds the finest level's run (as `ThinFilmSweepModel`),
    with the error estimates as extras: ``largest_relative_error``, the levels, the finest
    cells, why it stopped (`STOP_CODES`), and a curve over ``convergence_ring`` of each ring
    radius' estimated error (NaN where the finest run laid no such ring). ``cpu_time`` is
    that of all levels.
    """

    name = "thinfilm-converged"
    extras = {
        **ThinFilmSweepModel.extras,
        "largest_relative_error": ("1", "largest relative error estimate of the ring radii (refinement)"),
        "convergence_levels": ("1", "levels of the refinement"),
        "finest_n_cells": ("1", "cells of the finest level"),
        "convergence_stop": ("1", "why the refinement stopped: 0 target reached, 1 budget, 2 levels"),
    }
    curves = {
        "ring_radius_error": ("R0", "estimated error of the ring radius at the finest level", "convergence_ring"),
        "ring_radius_extrapolated": ("R0", "Richardson's extrapolation of the ring radius", "convergence_ring"),
    }

    def __init__(
        self,
        target: float = 1e-4,
        n_cells: int = 32,
        angle: str = COMPARISON_ANGLE,
        *,
        budget: float = 60.0,
        refine: str = "both",
        rings: int = 4,
        max_levels: int = 6,
        **fields,
    ):
        super().__init__(n_cells, angle, **fields)
        self.target = check_range("target", target, 0.0, 1.0, low_open=True, high_open=True)
        self.budget = check_range("budget", budget, 0.0, low_open=True, allow_inf=True)
        self.refine = check_choice("refine", refine, ("both", "n_cells", "rtol"))
        self.rings = check_integer("rings", rings, 1, 100)
        self.max_levels = check_integer("max_levels", max_levels, 2, 12)
        self.settings.update(target=self.target, budget=self.budget, refine=self.refine, rings=self.rings,
                             max_levels=self.max_levels)  # fmt: skip

    def __call__(self, scene: Scene) -> dict:
        cpu = time.process_time()
        result = thinfilm.converge(
            scene, ("ring_radius",), target=self.target, budget=self.budget, refine=self.refine, rings=self.rings,
            max_levels=self.max_levels, model=self.film_model, numerics=self.numerics,
        )  # fmt: skip
        out = self.summary(result.dataset, time.process_time() - cpu)
        radius = result.quantities["ring_radius"]
        # its own curves only: a subclass's curves come from its `summary`
        curves = {name: np.full(self.rings, np.nan) for name in ConvergedThinFilmSweepModel.curves}
        count = min(self.rings, radius.finest.size)
        curves["ring_radius_error"][:count] = np.where(radius.measured, radius.error, np.nan)[:count]
        curves["ring_radius_extrapolated"][:count] = np.where(radius.measured, radius.extrapolated, np.nan)[:count]
        return {
            **out,
            **curves,
            "largest_relative_error": result.largest_relative_error,
            "convergence_levels": float(len(result.n_cells)),
            "finest_n_cells": float(result.n_cells[-1]),
            "convergence_stop": float(STOP_CODES[result.stop_reason]),
        }

    def samples(self) -> dict:
        return {"convergence_ring": (np.arange(self.rings, dtype=float), {"long_name": "ring index, outermost first"})}


class DepositSweepModel(ThinFilmSweepModel):
    """`ThinFilmSweepModel` that also stores the film's whole deposit: its cumulative deposit F(r) on
    `DEPOSIT_RADII` (a curve over ``radius``) and the solute it held at its end (``dried_in_place``),
    both NaN unless the run succeeded, as `deposit_comparison` reads them."""

    name = "thinfilm-deposit"
    extras = {**ThinFilmSweepModel.extras, "dried_in_place": ("1", "solute the film held at its end")}
    curves = {"cumulative_thinfilm": ("1", "F(r), thin film", "radius")}

    def summary(self, film: xr.Dataset, cpu: float) -> dict:
        out = super().summary(film, cpu)
        if Outcome(film.attrs["outcome"]).succeeded:
            out["dried_in_place"] = 1.0 - float(film["deposited_fraction"][-1])
            out["cumulative_thinfilm"] = thinfilm.cumulative_deposit(film, DEPOSIT_RADII)
        return out

    def samples(self) -> dict:
        return {"radius": (DEPOSIT_RADII, {"units": "R0", "long_name": "radius of F(r)"})}


class PinnedSeriesModel(ThinFilmSweepModel):
    """`ThinFilmSweepModel` that also stores the film's deviation from the parabola against time.

    The curves ``series_time`` and ``series_deviation`` are the run's own output samples
    (`thinfilm.ThinFilmNumerics.output_interval` apart, plus those of its events), NaN past
    its end, on ``sample`` of `samples` entries: a run with more outputs is recorded as
    failed (its message says so) and the rest go on. With them ``deviation_at_half_volume``
    (`deviation_at`) and ``deviation_floor`` (the smallest deviation at t >= `FLOOR_TIME`).
    """

    name = "thinfilm-series"
    #: tau_ev after which the deviation's floor is taken (the initial cap is exact)
    FLOOR_TIME = 0.02
    extras = {
        **ThinFilmSweepModel.extras,
        "deviation_at_half_volume": ("1", "largest |h - parabola| / H at V = V0/2"),
        "deviation_floor": ("1", "smallest largest |h - parabola| / H at t >= 0.02 tau_ev"),
    }
    curves = {
        "series_time": ("tau_ev", "time of the output (NaN: past the run's end)", "sample"),
        "series_deviation": ("1", "largest |h - parabola| / H", "sample"),
    }

    def __init__(self, n_cells: int = 100, angle: str | None = None, samples: int = 2048, **fields):
        super().__init__(n_cells, thinfilm.ThinFilmModel().angle if angle is None else angle, **fields)
        self.length = check_integer("samples", samples, 1, 10**6)
        self.settings["samples"] = self.length

    def summary(self, film: xr.Dataset, cpu: float) -> dict:
        out = super().summary(film, cpu)
        times, deviation = film.time.values, film.profile_deviation_max.values
        if times.size > self.length:
            raise ValueError(f"the run has {times.size} outputs, more than samples={self.length}")
        out["series_time"] = np.concatenate([times, np.full(self.length - times.size, np.nan)])
        out["series_deviation"] = np.concatenate([deviation, np.full(self.length - times.size, np.nan)])
        if (film.volume.values <= 0.5).any():
            out["deviation_at_half_volume"] = deviation_at(film, 0.5)
        late = times >= self.FLOOR_TIME
        if late.any():
            out["deviation_floor"] = float(deviation[late].min())
        return out

    def samples(self) -> dict:
        return {"sample": (np.arange(self.length, dtype=float), {"long_name": "output sample of the run"})}


def comparison_table(
    scenes: list[Scene],
    n_cells: int = 100,
    rings: int = 4,
    progress=None,
    *,
    store=None,
    workers: int | None = None,
    scheduler=None,
    **film_numerics,
) -> xr.Dataset:
    """Ring radii of both models over a list of scenes, and their differences.

    `film_numerics` are fields of `thinfilm.ThinFilmNumerics` (``volume_end=0.05`` compares
    the rings laid down while V >= 0.05, at a third of the cost of a run to the end). The
    thin films run through the sweep engine (`reduced.sweep` with `ThinFilmSweepModel`) on
    `workers` local processes (default all cores) or a dask `scheduler`, into `store` if
    given: a finished store is read, not run again, and an interrupted one resumes. The
    reduced model runs over the same scenes in memory (0.2 ms a scene). `progress`: a bar
    of the film's scenes (True, False, None: on a terminal), or an object with
    ``update(n)`` told the scenes as they finish.
    """
    film, red = _film_and_reduced(dict(scenes=scenes), n_cells, progress, store, workers, scheduler, film_numerics)
    return _comparison(film, red, scenes, rings, n_cells, film_numerics)


def _film_and_reduced(grid: dict, n_cells, progress, store, workers, scheduler, film_numerics):
    """The thin film's sweep (through the engine, into `store`) and the reduced model's (in memory) of `grid`.

    `grid` is ``scenes=[...]`` or the axes. The film's store keeps the engine's default
    ring limit, so that a store of ``multiring sweep --model thinfilm`` over the same axes
    and settings is the same sweep.
    """
    model = ThinFilmSweepModel(n_cells=n_cells, angle=COMPARISON_ANGLE, **film_numerics)
    film = reduced.sweep(model=model, store=store, workers=workers, scheduler=scheduler, progress=progress, **grid)
    red = reduced.sweep(workers=1, progress=False, **grid)
    return film, red


def _comparison(film: xr.Dataset, red: xr.Dataset, scenes: list[Scene], rings: int, n_cells, film_numerics):
    """`comparison_table`'s Dataset from the two models' sweeps over `scenes` (in C order of their grid)."""
    red_r = _first_rings(red.radius_pin.values, rings)
    film_r = _first_rings(film.radius_pin.values, rings)
    diffs = film_r / red_r - 1.0
    deviation = film.max_profile_deviation.values.reshape(-1)
    messages = film.outcome_message.values.astype(str).reshape(-1)
    film.close()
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


def _first_rings(radius_pin: np.ndarray, rings: int) -> np.ndarray:
    """The first `rings` rings of a sweep's ring table (its points flat in C order), NaN-padded to `rings`."""
    table = radius_pin.reshape(-1, radius_pin.shape[-1])
    out = np.full((table.shape[0], rings), np.nan)
    width = min(rings, table.shape[1])
    out[:, :width] = table[:, :width]
    return out


def validity_map(
    k_evs,
    theta_rs,
    n_cells: int = 100,
    rings: int = 4,
    progress=None,
    *,
    store=None,
    workers: int | None = None,
    scheduler=None,
    film_error: bool = False,
    error_store=None,
    **film_numerics,
) -> xr.Dataset:
    """Largest profile deviation and ring-radius difference over (k_ev, theta_R).

    The ring difference is the largest |film/reduced - 1| of rings 2 to `rings` that both
    models laid down (the first ring is at R0 in both); NaN where they share no second
    ring (a single ring, or a thin film stopped by ``volume_end`` before the second), with
    the radius of the worst ring beside it. `film_numerics` go to every thin-film run, and
    `store`, `workers` and `scheduler` to the sweep engine (see `comparison_table`): its
    films are a sweep over the axes ``k_ev`` and ``theta_r`` (in this order), so a store of
    ``multiring sweep --model thinfilm --axis k_ev=... --axis theta_r=... --angle fit``
    with the same values and settings is read as it is.

    With `film_error` the map also holds the thin film's estimated error of that ring,
    relative to the reduced radius (``ring_film_error``): the difference from the film one
    level coarser (`coarser_level`: half the cells, four times rtol; `thinfilm.converge`'s
    "both" refinement, of which the map's film is the finer level), a second sweep of the
    same axes, into `error_store` if given. NaN where the coarser film laid no such ring.
    """
    if film_error:
        coarse = coarser_level(n_cells, film_numerics)  # checked before any run
    scenes = [Scene(k_ev=k, theta_r=t) for k in k_evs for t in theta_rs]
    axes = {"k_ev": np.asarray(k_evs, dtype=float), "theta_r": np.asarray(theta_rs, dtype=float)}
    film, red = _film_and_reduced(axes, n_cells, progress, store, workers, scheduler, film_numerics)
    table = _comparison(film, red, scenes, rings, n_cells, film_numerics)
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
    extra = {}
    if film_error:
        coarse_film, _ = _film_and_reduced(axes, coarse.pop("n_cells"), progress, error_store, workers, scheduler,
                                           coarse)  # fmt: skip
        coarse_r = _first_rings(coarse_film.radius_pin.values, rings)
        coarse_film.close()
        error = np.abs(table.radius_thinfilm.values - coarse_r) / table.radius_reduced.values
        worst_error = np.full(len(scenes), np.nan)
        if compared.any():
            worst_error[compared] = error[compared, 1:][np.arange(k.size), k]
        extra["ring_film_error"] = (dims, worst_error.reshape(shape), {"units": "1", "long_name": (
            "thin film's estimated error of the ring that differs most / reduced radius (difference from the "
            "film at half the cells and four times rtol)")})  # fmt: skip
    return xr.Dataset(
        {
            **extra,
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
        attrs={
            "n_cells": n_cells,
            "angle": COMPARISON_ANGLE,
            **film_numerics,
            **({"film_error_n_cells": n_cells // 2} if film_error else {}),
        },  # fmt: skip
    )


def coarser_level(n_cells: int, film_numerics: dict) -> dict:
    """The film's numerics one level coarser than (`n_cells`, `film_numerics`): half the cells
    and four times rtol, the level `thinfilm.converge` (refine="both") refines to these.

    A ValueError names `n_cells` if it is odd or its half below the film's 16 cells.
    """
    if n_cells % 2 or n_cells // 2 < 16:
        raise ValueError(f"n_cells={n_cells!r} must be even and at least 32 for the film's error estimate")
    rtol = film_numerics.get("rtol", thinfilm.ThinFilmNumerics().rtol)
    return {**film_numerics, "n_cells": n_cells // 2, "rtol": 4.0 * rtol}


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


def deposit_comparison(
    k_evs,
    theta_rs,
    n_cells: int = 100,
    angle: str = COMPARISON_ANGLE,
    progress=None,
    *,
    store=None,
    workers: int | None = None,
    scheduler=None,
    film_error: bool = False,
    error_store=None,
):
    """The whole deposits of both models over (k_ev, theta_R): distance, R_S, dried in place.

    Each thin-film run goes to its end of drying. Returns a Dataset over (k_ev, theta_r)
    with ``deposit_distance`` (`deposit_distance`, R0), ``innermost_ring_reduced`` and
    ``innermost_ring_thinfilm`` (R_S, NaN without a visible ring), ``rings_reduced`` and
    ``rings_thinfilm`` (visible rings), ``dried_in_place`` (the solute the film still held
    at its end), ``film_outcome``; and the cumulative deposits ``cumulative_reduced`` and
    ``cumulative_thinfilm`` on ``radius``. The films run through the sweep engine
    (`DepositSweepModel` over the axes ``k_ev``, ``theta_r``) on `workers` local processes
    or a dask `scheduler`, into `store` if given (see `comparison_table`); the reduced
    model runs here (a few ms a scene). The values are those of both models run scene
    after scene (`run_both`, `deposit_distance`).

    With `film_error` the films also run one level coarser (`coarser_level`), into
    `error_store` if given, and the table holds the film's estimated errors: of its R_S
    (``innermost_ring_film_error``, R0) and of the distance (``deposit_distance_film_error``),
    each the difference from the coarser film's; NaN where either film lacks it.
    """
    if film_error:
        coarse = coarser_level(n_cells, {})  # checked before any run
    shape = (len(k_evs), len(theta_rs))
    axes = {"k_ev": np.asarray(k_evs, dtype=float), "theta_r": np.asarray(theta_rs, dtype=float)}
    model = DepositSweepModel(n_cells=n_cells, angle=angle)
    film = reduced.sweep(model=model, store=store, workers=workers, scheduler=scheduler, progress=progress, **axes)
    values = {
        "innermost_ring_thinfilm": film.innermost_ring_radius.values.astype(float),
        "dried_in_place": film.dried_in_place.values.astype(float),
        "innermost_ring_reduced": np.full(shape, np.nan),
        "deposit_distance": np.full(shape, np.nan),
    }
    outcome = film.outcome.values.astype(np.int8)
    rings = {
        "rings_reduced": np.zeros(shape, dtype=int),
        "rings_thinfilm": np.maximum(film.ring_count.values, 0).astype(int),  # -1 where the film raised: no ring
    }
    cumulative = {"reduced": np.full((*shape, DEPOSIT_RADII.size), np.nan), "thinfilm": film.cumulative_thinfilm.values}
    film.close()
    for i, k_ev in enumerate(k_evs):
        for j, theta_r in enumerate(theta_rs):
            red = reduced.simulate(Scene(k_ev=k_ev, theta_r=theta_r))
            table = reduced.ring_table(red)
            values["innermost_ring_reduced"][i, j] = float(table["innermost_ring_radius"])
            rings["rings_reduced"][i, j] = int(table["ring_count"])
            cumulative["reduced"][i, j] = reduced.cumulative_deposit(red, DEPOSIT_RADII)
            if Outcome(int(outcome[i, j])).succeeded:  # as `deposit_distance` computes it
                difference = cumulative["thinfilm"][i, j] - cumulative["reduced"][i, j]
                values["deposit_distance"][i, j] = float(np.trapezoid(np.abs(difference), DEPOSIT_RADII))
    dims = ("k_ev", "theta_r")
    errors = {}
    if film_error:
        model = DepositSweepModel(n_cells=coarse["n_cells"], angle=angle, rtol=coarse["rtol"])
        coarser = reduced.sweep(model=model, store=error_store, workers=workers, scheduler=scheduler,
                                progress=progress, **axes)  # fmt: skip
        coarse_r_s = coarser.innermost_ring_radius.values.astype(float)
        difference = np.abs(coarser.cumulative_thinfilm.values - cumulative["reduced"])
        coarse_distance = np.where(succeeded(coarser.outcome.values), np.trapezoid(difference, DEPOSIT_RADII, axis=-1),
                                   np.nan)  # fmt: skip
        coarser.close()
        errors["innermost_ring_film_error"] = np.abs(values["innermost_ring_thinfilm"] - coarse_r_s)
        errors["deposit_distance_film_error"] = np.abs(values["deposit_distance"] - coarse_distance)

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
    coarser_text = "difference from the film at half the cells and four times rtol"
    if errors:
        data_vars.update([
            var("innermost_ring_film_error", errors["innermost_ring_film_error"], "R0",
                f"thin film's estimated error of R_S ({coarser_text})"),
            var("deposit_distance_film_error", errors["deposit_distance_film_error"], "R0",
                f"thin film's estimated error of the distance ({coarser_text})"),
        ])  # fmt: skip
    coords = {"k_ev": np.asarray(k_evs, dtype=float), "theta_r": np.asarray(theta_rs, dtype=float)}
    coords["radius"] = DEPOSIT_RADII
    return xr.Dataset(data_vars, coords=coords, attrs={"n_cells": n_cells, "angle": angle})
