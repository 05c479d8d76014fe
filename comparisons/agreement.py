"""Reduced model against thin film: ring radii, deposits and the parabolic-profile check."""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

import reduced
import thinfilm
from reduced import Scene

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


def comparison_table(scenes: list[Scene], n_cells: int = 100, rings: int = 4, progress=None) -> xr.Dataset:
    """Ring radii of both models over a list of scenes, and their differences."""
    diffs = np.full((len(scenes), rings), np.nan)
    red_r = np.full((len(scenes), rings), np.nan)
    film_r = np.full((len(scenes), rings), np.nan)
    deviation = np.full(len(scenes), np.nan)
    messages = []
    for i, scene in enumerate(scenes):
        red, film, message = run_both(scene, n_cells=n_cells)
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
        attrs={"n_cells": n_cells, "angle": COMPARISON_ANGLE},
    )


def validity_map(k_evs, theta_rs, n_cells: int = 100, rings: int = 4, progress=None) -> xr.Dataset:
    """Largest profile deviation and ring-radius difference over (k_ev, theta_R)."""
    scenes = [Scene(k_ev=k, theta_r=t) for k in k_evs for t in theta_rs]
    table = comparison_table(scenes, n_cells=n_cells, rings=rings, progress=progress)
    shape = (len(k_evs), len(theta_rs))
    worst = np.nanmax(np.abs(table.relative_difference.values), axis=1, initial=-1.0)
    worst[worst < 0] = np.nan
    return xr.Dataset(
        {
            "max_profile_deviation": (
                ("k_ev", "theta_r"),
                table.max_profile_deviation.values.reshape(shape),
                {"units": "1", "long_name": "largest |h - parabola| / H"},
            ),
            "ring_difference": (
                ("k_ev", "theta_r"),
                worst.reshape(shape),
                {"units": "1", "long_name": f"largest |relative difference| of the first {rings} rings"},
            ),
        },
        coords={"k_ev": np.asarray(k_evs), "theta_r": np.asarray(theta_rs)},
        attrs={"n_cells": n_cells, "angle": COMPARISON_ANGLE},
    )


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
