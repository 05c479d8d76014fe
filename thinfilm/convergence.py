r"""`converge`: the film's own error bars, by solution verification (refinement).

A run is repeated on a sequence of levels, each finer than the last by a fixed ratio in
the grid (``n_cells`` times 2), in the tolerance (``rtol`` divided by 4) or in both at once,
and every quantity asked for is read off each level. From the last three levels,

.. math::

    p = \frac{\ln |f_{k-1} - f_{k-2}| / |f_k - f_{k-1}|}{\ln r}, \qquad
    f_\infty \approx f_k + \frac{f_k - f_{k-1}}{r^p - 1}, \qquad
    e_k = \frac{|f_k - f_{k-1}|}{r^p - 1},

the observed order p, Richardson's extrapolation and the estimated error of the finest
level (Roache's grid convergence index is 1.25 e_k); an observed order above the formal
one is taken as the formal one. With two levels only, or where the observed order is not
that of a converging sequence (not finite, or below half the formal order: the
differences do not shrink as they should), the order is not trusted:
the estimate is then the last difference itself, |f_k - f_{k-1}|, which bounds the error
of the finest level whenever the sequence converges with r^p >= 2 (e_{k-1} - e_k = e_k
(r^p - 1) >= e_k); the two differences must also have the same sign (a monotone
sequence) for the order to be trusted. The refinement stops when
every quantity's estimate, relative to its finest value or (``error="absolute"``) in its
own units, is at most ``target`` (components the finest run does
not have, a ring it did not lay or a volume it did not reach, are reported as not
measured and left out), when the next level would
overrun ``budget`` (CPU seconds; the cost of a level is predicted from the last one and
the growth of the two before), or after ``max_levels``; `ConvergenceResult.stop_reason`
says which.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Sequence

import numpy as np
import xarray as xr

from reduced.contract import check_choice, check_integer, check_range, ring_table

from .deposit import cumulative_deposit
from .model import ThinFilmModel
from .numerics import ThinFilmNumerics
from .settings import check_scene, resolve
from .solver import simulate

#: what can be refined, the ratio of one level to the next and the formal order in it
#: (second order in space; the integrator's error control makes the global error
#: proportional to rtol)
REFINEMENTS = {"n_cells": (2.0, 2.0), "rtol": (4.0, 1.0), "both": (2.0, 2.0)}
#: the volumes (V0), radii (R0) and rings at which the named quantities are read by default
DEFAULT_VOLUMES = (0.5, 0.25)
DEFAULT_RADII = (0.5, 0.9)
DEFAULT_RINGS = 4
#: why a refinement stopped
STOP_TARGET, STOP_BUDGET, STOP_LEVELS = "target", "budget", "levels"
#: what the target bounds: the estimate relative to the finest value, or the estimate itself
ERROR_KINDS = ("relative", "absolute")


def _interp_at_volume(ds: xr.Dataset, name: str, volumes) -> np.ndarray:
    volume = ds["volume"].values
    values = ds[name].values
    order = np.argsort(volume)
    out = np.interp(volumes, volume[order], values[order], left=math.nan, right=math.nan)
    return np.asarray(out, dtype=float)


def _rings(ds, rings):
    radii = ring_table(ds)["radius_pin"].values
    out = np.full(rings, math.nan)
    out[: min(rings, radii.size)] = radii[:rings]
    return out


def _spacing(ds, rings):
    radii = _rings(ds, rings + 1)
    return radii[:-1] - radii[1:]


#: the quantities `converge` knows by name: (reader(ds, volumes, radii, rings), label)
QUANTITIES: dict[str, tuple[Callable, str]] = {
    "ring_radius": (lambda ds, v, r, n: _rings(ds, n), "radius at pinning of ring k (R0)"),
    "ring_spacing": (lambda ds, v, r, n: _spacing(ds, n - 1), "Delta L between rings k and k+1 (R0)"),
    "innermost_ring_radius": (
        lambda ds, v, r, n: np.array([float(ring_table(ds)["innermost_ring_radius"])]),
        "R_S, radius of the innermost ring (R0)",
    ),
    "deposited_fraction": (
        lambda ds, v, r, n: _interp_at_volume(ds, "deposited_fraction", v),
        "solute deposited at fixed volume (1)",
    ),
    "cumulative_deposit": (lambda ds, v, r, n: cumulative_deposit(ds, np.asarray(r)), "deposit F(r) inside r (1)"),
    "contact_angle": (lambda ds, v, r, n: _interp_at_volume(ds, "contact_angle", v), "theta at fixed volume (rad)"),
}


@dataclasses.dataclass(frozen=True)
class QuantityEstimate:
    """One quantity over the levels of a refinement, and what they say of its error.

    ``values`` has one row per level (coarsest first) and one column per component (a
    ring, a volume, a radius); the other arrays have one entry per component.
    """

    name: str
    label: str
    values: np.ndarray
    finest: np.ndarray
    extrapolated: np.ndarray  #: Richardson's extrapolation (the finest value where the order is not trusted)
    error: np.ndarray  #: estimated error of the finest value
    order: np.ndarray  #: observed order (NaN with fewer than three levels)
    trusted: np.ndarray  #: whether the observed order was used (else the estimate is the last difference)

    @property
    def measured(self) -> np.ndarray:
        """Components with a value at the finest level (a ring the run laid, a volume it reached)."""
        return np.isfinite(self.finest)

    @property
    def relative_error(self) -> np.ndarray:
        """error / |finest| (inf where the finest value is 0 or missing)."""
        with np.errstate(divide="ignore", invalid="ignore"):
            rel = self.error / np.abs(self.finest)
        return np.where(np.isfinite(rel), rel, math.inf)

    def bounded_error(self, kind: str) -> np.ndarray:
        """The estimate `converge`'s target bounds: `relative_error` or (``"absolute"``) `error`."""
        return self.relative_error if kind == "relative" else np.where(np.isfinite(self.error), self.error, math.inf)


@dataclasses.dataclass(frozen=True)
class ConvergenceResult:
    """What `converge` measured: the levels, their cost, each quantity's estimate, and why it stopped."""

    refine: str
    ratio: float
    formal_order: float
    n_cells: tuple[int, ...]
    rtol: tuple[float, ...]
    cpu_time: tuple[float, ...]  #: CPU seconds of each level's run
    steps: tuple[int, ...]
    quantities: dict[str, QuantityEstimate]
    target: float
    budget: float
    stop_reason: str  #: STOP_TARGET, STOP_BUDGET or STOP_LEVELS
    dataset: xr.Dataset  #: the finest level's run, carrying the estimates (`with_estimates`)
    error_kind: str = "relative"  #: what the target bounds (`ERROR_KINDS`)

    @property
    def largest_relative_error(self) -> float:
        """The largest relative error estimate over the measured components of every quantity."""
        errors = [q.relative_error[q.measured] for q in self.quantities.values()]
        return max((float(np.max(e)) for e in errors if e.size), default=math.inf)

    def summary(self) -> str:
        """The levels, their cost and each quantity's estimate, as lines of text."""
        lines = [
            f"refinement in {self.refine} (ratio {self.ratio:g}, formal order {self.formal_order:g}):"
            f" stopped at the {self.stop_reason}"
            + {
                STOP_TARGET: f" (every {self.error_kind} estimate <= {self.target:g}; components not measured"
                " left out)",
                STOP_BUDGET: f" (the next level would exceed {self.budget:g} CPU s)",
                STOP_LEVELS: " (the largest number of levels)",
            }[self.stop_reason],
            "  level  n_cells  rtol      CPU s   steps",
        ]
        for k, (n, rtol, cpu, steps) in enumerate(zip(self.n_cells, self.rtol, self.cpu_time, self.steps)):
            lines.append(f"  {k:5d}  {n:7d}  {rtol:<8.1e} {cpu:7.2f}  {steps:6d}")
        lines.append("  quantity               finest        extrapolated  error est.  relative  order")
        for q in self.quantities.values():
            for j in range(q.finest.size):
                if not q.measured[j]:
                    lines.append(f"  {q.name + f'[{j}]':22s} not measured (no such ring, or the run ended before)")
                    continue
                order = f"{q.order[j]:5.2f}" if np.isfinite(q.order[j]) else "  -  "
                flag = "" if q.trusted[j] else " (last difference)"
                lines.append(
                    f"  {q.name + f'[{j}]':22s} {q.finest[j]:<13.7g} {q.extrapolated[j]:<13.7g}"
                    f" {q.error[j]:<10.2e}  {q.relative_error[j]:<8.1e}  {order}{flag}"
                )
        return "\n".join(lines)


def estimate(values, ratio: float, formal_order: float):
    """Observed order, Richardson's extrapolation and error estimate of the last row of `values`.

    `values` is (levels, components), coarsest first, the levels refined by `ratio`.
    Returns (extrapolated, error, order, trusted), one entry per component (module docstring).
    """
    values = np.atleast_2d(np.asarray(values, dtype=float))
    finest = values[-1]
    if values.shape[0] < 2:
        nan = np.full(finest.shape, math.nan)
        return finest.copy(), np.full(finest.shape, math.inf), nan, np.zeros(finest.shape, bool)
    last = finest - values[-2]
    order = np.full(finest.shape, math.nan)
    if values.shape[0] >= 3:
        before = values[-2] - values[-3]
        with np.errstate(divide="ignore", invalid="ignore"):
            order = np.log(np.abs(before) / np.abs(last)) / math.log(ratio)
        # both differences zero: converged to round-off
        order = np.where((before == 0.0) & (last == 0.0), formal_order, order)
        monotone = np.sign(last) * np.sign(before) >= 0.0
    else:
        monotone = np.zeros(finest.shape, bool)
    trusted = np.isfinite(order) & (order >= 0.5 * formal_order) & monotone
    # an order above the formal one is taken as the formal one: the faster fall of the
    # differences may be a coincidence of two levels, and the estimate stays conservative
    used = np.where(trusted, np.minimum(order, formal_order), formal_order)
    richardson = np.abs(last) / (ratio**used - 1.0)
    error = np.where(trusted, richardson, np.abs(last))
    extrapolated = np.where(trusted, finest + np.sign(last) * richardson, finest)
    error = np.where(np.isfinite(finest), error, math.inf)
    return extrapolated, error, order, trusted


def with_estimates(ds: xr.Dataset, result_quantities: dict, attrs: dict) -> xr.Dataset:
    """`ds` with each quantity's estimate as variables ``<name>_estimate`` (value, Richardson,
    error, order on a ``estimate`` dimension of its own) and the refinement in attributes."""
    out = ds.copy()
    for q in result_quantities.values():
        dim = f"{q.name}_component"
        out[f"{q.name}_finest"] = (dim, q.finest, {"units": "", "long_name": f"{q.label}, finest level"})
        out[f"{q.name}_extrapolated"] = (dim, q.extrapolated, {"units": "", "long_name": f"{q.label}, Richardson"})
        out[f"{q.name}_error"] = (
            dim,
            q.error,
            {"units": "", "long_name": f"estimated error of {q.label} at the finest level (refinement)"},
        )
        out[f"{q.name}_order"] = (dim, q.order, {"units": "1", "long_name": f"observed order of {q.label}"})
    out.attrs.update(attrs)
    return out


def converge(
    scene,
    quantities: Sequence[str] = ("ring_radius",),
    *,
    target: float = 1e-4,
    budget: float = 60.0,
    refine: str = "both",
    volumes: Sequence[float] = DEFAULT_VOLUMES,
    radii: Sequence[float] = DEFAULT_RADII,
    rings: int = DEFAULT_RINGS,
    max_levels: int = 6,
    error: str = "relative",
    model: ThinFilmModel | None = None,
    numerics: ThinFilmNumerics | None = None,
    **fields,
) -> ConvergenceResult:
    """Refine the film of `scene` until its quantities' estimated errors reach `target`.

    Parameters
    ----------
    scene : reduced.contract.Scene
    quantities : sequence of str
        Names in `QUANTITIES`: ``ring_radius`` (the first `rings`), ``ring_spacing``,
        ``innermost_ring_radius``, ``deposited_fraction`` and ``contact_angle`` (at each of
        `volumes`), ``cumulative_deposit`` (at each of `radii`).
    target : float
        Error estimate at which to stop, in (0, 1): relative to each finest value, or in
        the quantity's own units with ``error="absolute"``.
    budget : float
        CPU seconds the levels may take together, > 0.
    refine : {"both", "n_cells", "rtol"}
        What each level refines (`REFINEMENTS`): the grid by 2, the tolerance by 4, or
        both at once (the grid by 2 and the tolerance by 4, so that the space and time
        errors, second order in the cells and first in rtol, shrink alike).
    max_levels : int
        At most this many levels (2 to 12).
    error : {"relative", "absolute"}
        What `target` bounds. "absolute" suits the quantities that are fractions of the
        solute (``cumulative_deposit``, ``deposited_fraction``): an error of 1e-5 there is
        1e-5 of the solute on the wrong side of r (or not yet laid) whatever the value,
        where a relative bound would ask four times more of F(0.5) ~ 0.23 than of F(1) = 1.
    model, numerics, **fields
        As for `simulate`; the numerics are the coarsest level.
    """
    scene = check_scene(scene)
    check_choice("refine", refine, tuple(REFINEMENTS))
    check_choice("error", error, ERROR_KINDS)
    target = check_range("target", target, 0.0, 1.0, low_open=True, high_open=True)
    budget = check_range("budget", budget, 0.0, low_open=True, allow_inf=True)
    max_levels = check_integer("max_levels", max_levels, 2, 12)
    rings = check_integer("rings", rings, 1, 100)
    names = [quantities] if isinstance(quantities, str) else list(quantities)
    if not names:
        raise ValueError("quantities must name at least one of " + ", ".join(QUANTITIES))
    for name in names:
        check_choice("quantities", name, tuple(QUANTITIES))
    volumes = np.atleast_1d(np.asarray(volumes, dtype=float))
    radii = np.atleast_1d(np.asarray(radii, dtype=float))
    if np.any(~(volumes > 0.0) | ~(volumes < 1.0)):
        raise ValueError(f"volumes must lie in (0, 1) (V0), got {volumes.tolist()}")
    if np.any(~(radii >= 0.0) | ~(radii <= 1.0)):
        raise ValueError(f"radii must lie in [0, 1] (R0), got {radii.tolist()}")
    fields.setdefault("output_interval", 0.01)
    model, numerics = resolve(model, numerics, fields, caller="thinfilm.converge")
    ratio, formal = REFINEMENTS[refine]

    # the film's compiled functions are compiled (or loaded from numba's cache) by a short
    # coarse run first, so that the levels' CPU times, and the budget, count the solves only:
    # without a cache the first level took ~20 s CPU more and the budget stopped the refinement
    simulate(scene, model=model, numerics=numerics.replace(n_cells=16, volume_end=0.9), progress=False, throw=False)
    levels, cpu, steps, values = [], [], [], {name: [] for name in names}
    ds = None
    stop = STOP_LEVELS
    current = {name: None for name in names}
    for level in range(max_levels):
        if level:
            n_cells, rtol = numerics.n_cells, numerics.rtol
            if refine in ("n_cells", "both"):
                n_cells = int(round(n_cells * 2))
            if refine in ("rtol", "both"):
                rtol = rtol / 4.0
            numerics = numerics.replace(n_cells=n_cells, rtol=max(rtol, 1e-13))
        start = time.process_time()
        ds = simulate(scene, model=model, numerics=numerics, progress=False)
        cpu.append(time.process_time() - start)
        steps.append(int(ds.attrs["steps"]))
        levels.append((numerics.n_cells, numerics.rtol))
        for name in names:
            values[name].append(np.atleast_1d(QUANTITIES[name][0](ds, volumes, radii, rings)).astype(float))
        current = {name: _quantity(name, values[name], ratio, formal) for name in names}
        reached = [np.all(current[n].bounded_error(error)[current[n].measured] <= target) for n in names]
        if level >= 1 and all(reached) and any(np.any(current[n].measured) for n in names):
            stop = STOP_TARGET
            break
        if level + 1 < max_levels and sum(cpu) + _next_cost(cpu) > budget:
            stop = STOP_BUDGET
            break
    attrs = {
        "convergence_refine": refine,
        "convergence_ratio": ratio,
        "convergence_levels": len(levels),
        "convergence_n_cells": np.array([n for n, _ in levels]),
        "convergence_rtol": np.array([r for _, r in levels]),
        "convergence_cpu_time": np.array(cpu),
        "convergence_target": target,
        "convergence_budget": budget,
        "convergence_stop_reason": stop,
        "convergence_error": error,
    }
    return ConvergenceResult(
        refine=refine,
        ratio=ratio,
        formal_order=formal,
        n_cells=tuple(n for n, _ in levels),
        rtol=tuple(r for _, r in levels),
        cpu_time=tuple(cpu),
        steps=tuple(steps),
        quantities=current,
        target=target,
        budget=budget,
        stop_reason=stop,
        dataset=with_estimates(ds, current, attrs),
        error_kind=error,
    )


def _quantity(name, rows, ratio, formal) -> QuantityEstimate:
    width = max(row.size for row in rows)
    table = np.full((len(rows), width), math.nan)
    for k, row in enumerate(rows):
        table[k, : row.size] = row
    extrapolated, error, order, trusted = estimate(table, ratio, formal)
    return QuantityEstimate(name, QUANTITIES[name][1], table, table[-1].copy(), extrapolated, error, order, trusted)


def _next_cost(cpu) -> float:
    """The next level's CPU time, from the last one and the growth over the two before (x4 with one)."""
    if len(cpu) < 2 or cpu[-2] <= 0.0:
        return 4.0 * cpu[-1]
    return cpu[-1] * max(1.0, cpu[-1] / cpu[-2])
