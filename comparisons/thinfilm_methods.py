"""Thin-film numerics: cost against accuracy over grid size and tolerance; explicit stepping."""

from __future__ import annotations

import math
import time

import numpy as np
import xarray as xr

import reduced
import thinfilm
from reduced import Scene
from thinfilm.numerics import ThinFilmNumerics
from thinfilm.pypde import PinnedFilmPDE

from .agreement import COMPARISON_ANGLE
from .benchmarks import ring_error


def _profile_at(ds: xr.Dataset, volume: float, xi: np.ndarray) -> np.ndarray:
    """h(xi) (film height on the mapped grid) at the first output with V <= volume."""
    k = int(np.flatnonzero(ds.volume.values <= volume)[0])
    return np.interp(xi, ds.xi.values, ds.film_height.values[k])


def work_precision(
    scene: Scene | None = None,
    n_cells=(25, 50, 100, 200),
    rtols=(1e-4, 1e-5, 1e-6),
    reference_cells: int = 400,
    reference_rtol: float = 1e-7,
    angle: str = COMPARISON_ANGLE,
    progress=None,
) -> xr.Dataset:
    """Error of the ring radii and of the profile against a fine run, and the wall time.

    The profile error is the largest |h - h_ref| / H_ref at V = 0.5 on the reference's cells.
    """
    scene = Scene() if scene is None else scene
    start = time.perf_counter()
    ref = thinfilm.simulate(scene, n_cells=reference_cells, rtol=reference_rtol, angle=angle, progress=False)
    ref_seconds = time.perf_counter() - start
    ref_rings = reduced.ring_table(ref).radius_pin.values
    xi = ref.xi.values
    h_ref = _profile_at(ref, 0.5, xi)
    rows = []
    for n in n_cells:
        for rtol in rtols:
            start = time.perf_counter()
            try:
                ds = thinfilm.simulate(scene, n_cells=n, rtol=rtol, angle=angle, progress=False)
            except thinfilm.ThinFilmError:
                rows.append((n, rtol, math.inf, math.inf, time.perf_counter() - start))
                continue
            seconds = time.perf_counter() - start
            rings = reduced.ring_table(ds).radius_pin.values
            m = min(rings.size, ref_rings.size, 4)
            ring_err = ring_error(rings[:m], ref_rings[:m]) if m else math.inf
            prof_err = float(np.max(np.abs(_profile_at(ds, 0.5, xi) - h_ref)) / h_ref.max())
            rows.append((n, rtol, ring_err, prof_err, seconds))
            if progress is not None:
                progress.update()
    n, rtol, ring_err, prof_err, seconds = map(np.array, zip(*rows))
    point = ("point",)
    return xr.Dataset(
        {
            "ring_error": (point, ring_err, {"units": "1", "long_name": "largest relative error of the first 4 rings"}),
            "profile_error": (point, prof_err, {"units": "1", "long_name": "max |h - h_ref| / H_ref at V = 0.5"}),
            "wall_time": (point, seconds, {"units": "s", "long_name": "wall time of one run"}),
        },
        coords={"n_cells": (point, n), "rtol": (point, rtol)},
        attrs={
            **scene.as_attrs(),
            "reference_cells": reference_cells,
            "reference_rtol": reference_rtol,
            "reference_wall_time": ref_seconds,
            "angle": angle,
        },
    )


def explicit_stability(
    n_cells=(16, 32, 64), steps_per_limit=(0.5, 0.9, 1.5, 3.0), k_ev: float = 1e-3, n_steps: int = 400
) -> xr.Dataset:
    """py-pde's explicit Euler on the pinned film against the step size and N.

    For each N the largest eigenvalue lambda of the film operator gives the stability limit
    dt* = 2 / lambda (~ N^-4); Euler runs `n_steps` steps of dt = factor * dt* and is
    "stable" if the film stays finite and non-negative. The time it would need to dry the
    drop at dt* is reported as steps = 1 / dt*.
    """
    scene = Scene(k_ev=k_ev, theta_r=0.0, alpha=math.inf)
    stable = np.zeros((len(n_cells), len(steps_per_limit)), dtype=bool)
    lam = np.zeros(len(n_cells))
    for i, n in enumerate(n_cells):
        eq = PinnedFilmPDE(scene, numerics=ThinFilmNumerics(n_cells=n))
        lam[i] = eq.largest_rate()
        for j, factor in enumerate(steps_per_limit):
            dt = factor * 2.0 / lam[i]
            field = eq.initial_field()
            try:
                with np.errstate(all="ignore"):
                    result = eq.solve(field, t_range=n_steps * dt, dt=dt, solver="euler", adaptive=False, tracker=None)
                data = result.data
                stable[i, j] = bool(np.all(np.isfinite(data)) and data.min() >= -1e-12 and data.max() < 10)
            except (FloatingPointError, RuntimeError, ValueError):
                stable[i, j] = False
    return xr.Dataset(
        {
            "stable": (("n_cells", "dt_factor"), stable, {"long_name": "Euler stayed finite and non-negative"}),
            "largest_rate": (("n_cells",), lam, {"units": "1/tau_ev", "long_name": "largest |eigenvalue|"}),
            "steps_to_dry": (
                ("n_cells",),
                lam / 2.0,
                {"units": "1", "long_name": "Euler steps to t = tau_ev at dt = 2/lambda"},
            ),
        },
        coords={"n_cells": list(n_cells), "dt_factor": list(steps_per_limit)},
        attrs={"k_ev": k_ev, "n_steps": n_steps},
    )
