"""Profile-likelihood intervals: where chi2, minimised over the other parameters, rises by delta.

A one-parameter interval at level L is the set of values where the profile chi2 stays
within delta = chi2.ppf(L, 1) of the minimum. Each end is found by walking out from the
best fit with doubling steps (each point re-fitted from the last) until the profile
crosses the threshold, then by root finding on sqrt(chi2 rise), which is close to linear
near an end. An end is open when the profile stays below the threshold to the search
limit, or to where the model runs fail (then nothing beyond is excluded).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from scipy.optimize import brentq
from scipy.special import chdtri

from .problem import Problem, bounds
from .search import local_fit

#: the tolerance of the fits along a profile: chi2 to ~1e-6, far below the delta of 1-7 an end is set by
PROFILE_TOL = 1e-6


def delta_chi2(level: float) -> float:
    """The chi2 rise that bounds a one-parameter profile interval at `level`."""
    return float(chdtri(1, 1.0 - level))


def standard_errors(problem: Problem, best: np.ndarray) -> np.ndarray:
    """Local (Wald) standard errors from the Jacobian of the residuals: only a step size."""
    h = np.array([1e-5 * max(1.0, abs(p.step)) for p in problem.parameters])
    r0 = problem.residuals(best)
    jac = np.empty((r0.size, best.size))
    low, high = bounds(problem.parameters)
    for j in range(best.size):
        x = best.copy()
        step = h[j] if best[j] + h[j] <= high[j] else -h[j]
        x[j] += step
        jac[:, j] = (problem.residuals(x) - r0) / step
    with np.errstate(all="ignore"):
        cov = np.linalg.pinv(jac.T @ jac)
    se = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    return np.where(np.isfinite(se) & (se > 0), se, np.inf)


def intervals(problem: Problem, best: np.ndarray, chi2_min: float, delta: float, restart: bool = True):
    """Profile-likelihood interval of each fitted parameter (internal coordinates).

    Returns ([(low, high, low_open, high_open), ...], a better point if a profile found one,
    the local standard errors). With `restart`, the first point found more than 1e-6
    (relative) below `chi2_min` ends the search and is returned as the better point.
    """
    se = standard_errors(problem, best)
    low, high = bounds(problem.parameters)
    out = []
    tol = 1e-6 * max(1.0, chi2_min) if restart else math.inf
    for j, par in enumerate(problem.parameters):
        ends = []
        for direction in (-1.0, 1.0):
            limit = low[j] if direction < 0 else high[j]
            end, is_open, better = walk(problem, best, j, direction, limit, se[j], par.step, chi2_min, delta, tol)
            if better is not None:
                return out, better, se
            ends.append((end, is_open))
        out.append((ends[0][0], ends[1][0], ends[0][1], ends[1][1]))
    return out, None, se


@dataclasses.dataclass(frozen=True)
class _Bracket:
    """Two values of parameter j with the threshold between them, and the fit at the inner one."""

    inside: float
    inside_x: np.ndarray
    outside: float


def walk(problem, best, j, direction, limit, se, fallback, chi2_min, delta, tol):
    """From the best fit along parameter j to where the profile rises by delta, or to the limit.

    `se` is the local standard error (sets the first step), `fallback` the parameter's
    scale when that is infinite. Returns (end, open, better): better is a point more than
    `tol` below `chi2_min` if one was met on the way (else None).
    """
    if abs(limit - best[j]) < 1e-12:
        return limit, True, None
    step = se * math.sqrt(delta) if math.isfinite(se) else fallback
    step = min(max(step, 1e-4 * fallback), abs(limit - best[j]))
    found = _step_out(problem, best, j, direction, limit, step, chi2_min, delta, tol)
    if not isinstance(found, _Bracket):
        return found
    scale = se if math.isfinite(se) else fallback
    return _crossing(problem, found, j, chi2_min, delta, tol, xtol=max(1e-2 * scale, 1e-10))


def _step_out(problem, best, j, direction, limit, step, chi2_min, delta, tol):
    """Doubling steps from the best fit until the profile passes the threshold: a `_Bracket`.

    Or the end itself, (end, open, better), when the walk reaches the limit, a failed run
    or a point below the minimum first.
    """
    previous_v, previous_x = best[j], best
    v = best[j] + direction * step
    while True:
        at_limit = direction * (v - limit) >= 0
        if at_limit:
            v = limit
        x = local_fit(problem, previous_x, {j: v}, tol=PROFILE_TOL)
        if not problem.usable(x):
            return previous_v, True, None
        value = problem.chi2(x)
        if value < chi2_min - tol:
            return v, False, x
        if value - chi2_min >= delta:
            return _Bracket(previous_v, previous_x, v)
        if at_limit:
            return limit, True, None
        previous_v, previous_x = v, x
        step *= 2.0
        v = previous_v + direction * step


def _crossing(problem, bracket: _Bracket, j, chi2_min, delta, tol, xtol):
    """Where the profile crosses the threshold inside the bracket: (end, False, better)."""
    lowest = {"chi2": chi2_min - tol, "x": None}

    def signed_root(u):
        # sqrt(chi2 rise) is close to linear in u near the ends: few root-finding steps
        y = local_fit(problem, bracket.inside_x, {j: u}, tol=PROFILE_TOL)
        value = problem.chi2(y)
        if value < lowest["chi2"]:  # the valley dips below the fit: report it, restart there
            lowest.update(chi2=value, x=y)
        return math.sqrt(max(value - chi2_min, 0.0)) - math.sqrt(delta)

    end = brentq(signed_root, bracket.inside, bracket.outside, xtol=xtol, rtol=1e-10)
    return end, False, lowest["x"]


def pinned_delta_chi2(problem: Problem, best: np.ndarray, chi2_min: float) -> float:
    """chi2 rise when alpha is set to its search maximum (a pinned line for the search range)."""
    j = next(i for i, p in enumerate(problem.parameters) if p.name == "alpha")
    x = local_fit(problem, best, {j: problem.parameters[j].high})
    return max(0.0, problem.chi2(x) - chi2_min)


def far_from_quadratic(best, intervals, se, delta, parameters) -> list[str]:
    """The fitted parameters whose profile interval is far (2x) from the local curvature's."""
    far = []
    for j, par in enumerate(parameters):
        lo, hi, lo_open, hi_open = intervals[j]
        wald = se[j] * math.sqrt(delta)
        if lo_open or hi_open or not math.isfinite(wald):
            continue  # one-sided: said so already
        ratios = ((best[j] - lo) / wald, (hi - best[j]) / wald) if wald > 0 else (math.inf, math.inf)
        if min(ratios) < 0.5 or max(ratios) > 2.0:
            far.append(par.name)
    return far


def chi2_surface(problem: Problem, best, intervals, n: int):
    """chi2 on an n x n grid over theta_R and log10 C k_ev (other parameters at the best fit).

    Returns (theta_R axis, C k_ev axis, chi2 values, the valley's floor: C k_ev of the
    profile of theta_R at each theta_R, and that profile's chi2).
    """
    axes = []
    for j in (0, 1):
        par = problem.parameters[j]
        lo, hi = intervals[j][0], intervals[j][1]
        margin = max(1.5 * (hi - lo), 0.05 * par.step)  # the interval and as much again on each side
        axes.append(np.linspace(max(par.low, lo - margin), min(par.high, hi + margin), n))
    values = np.empty((n, n))
    for a, u in enumerate(axes[0]):
        for b, w in enumerate(axes[1]):
            x = best.copy()
            x[0], x[1] = u, w
            values[a, b] = problem.chi2(x)
    # the profile over theta_R (C k_ev and alpha re-fitted at each point), walked out from
    # the best fit both ways so that each fit starts next to the last
    floor = np.empty((n, len(best)))
    start = int(np.argmin(np.abs(axes[0] - best[0])))
    for indices in (range(start, n), range(start - 1, -1, -1)):
        x = best
        for a in indices:
            x = local_fit(problem, x, {0: axes[0][a]})
            floor[a] = x
    profile = np.array([problem.chi2(x) for x in floor])
    return axes[0], 10.0 ** axes[1], values, 10.0 ** floor[:, 1], profile
