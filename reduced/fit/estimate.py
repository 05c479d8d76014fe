"""The computation of a fit: the best fit, its profile intervals and what goes with them."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from .inputs import FitSettings
from .problem import Problem
from .profile import chi2_surface, delta_chi2, far_from_quadratic, intervals, pinned_delta_chi2
from .search import global_fit, local_fit

#: a profile that finds a lower chi2 restarts the intervals from there, at most this often
MAX_RESTARTS = 3


@dataclasses.dataclass(frozen=True, eq=False)
class Estimate:
    """The best fit and its intervals, in the search's internal coordinates."""

    best: np.ndarray
    chi2_min: float
    delta: float  # the chi2 rise that bounds an interval
    intervals: list  # (low, high, low_open, high_open) per fitted parameter
    standard_errors: np.ndarray  # local (Wald), for the comparison with the profile
    pinned_delta: float  # chi2 rise at the largest alpha searched (NaN unless alpha is fitted)
    quadratic: list  # names of the parameters whose likelihood is far from quadratic
    surface: tuple | None  # see `profile.chi2_surface`


def estimate(problem: Problem, settings: FitSettings) -> Estimate:
    """Fit, then walk the profiles (restarting where one finds a lower chi2)."""
    best = global_fit(problem)
    delta = delta_chi2(settings.level)
    for _ in range(MAX_RESTARTS):
        chi2_min = problem.chi2(best)
        ends, better, se = intervals(problem, best, chi2_min, delta)
        if better is None:
            break
        best = local_fit(problem, better)
    else:  # still moving after the restarts: keep the last minimum, ignore lower points
        chi2_min = problem.chi2(best)
        ends, _, se = intervals(problem, best, chi2_min, delta, restart=False)
    pinned_delta = pinned_delta_chi2(problem, best, chi2_min) if settings.fit_alpha else math.nan
    surface = chi2_surface(problem, best, ends, settings.surface) if settings.surface else None
    return Estimate(
        best=best,
        chi2_min=chi2_min,
        delta=delta,
        intervals=ends,
        standard_errors=se,
        pinned_delta=pinned_delta,
        quadratic=far_from_quadratic(best, ends, se, delta, problem.parameters),
        surface=surface,
    )
