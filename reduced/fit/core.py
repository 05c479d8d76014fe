"""`fit_rings`: checks its arguments, fits, and reports; each step is a module of its own.

`inputs` validates everything before the first model run, `estimate` (with `search` and
`profile`) computes the best fit and its intervals, `dataset` and `identifiability` say
what was found. None of them looks inside the others' records.
"""

from __future__ import annotations

import time
import warnings

import xarray as xr

from ..numerics import Numerics
from .dataset import alpha_determination, fit_dataset
from .estimate import estimate
from .inputs import check_settings, measure, read_radii
from .problem import make_problem


class AlphaUndeterminedWarning(UserWarning):
    """The rings do not determine the stick friction alpha: its interval is open at an end."""


def fit_rings(
    radii,
    *,
    theta_e: float,
    theta_0: float | None = None,
    sigma=None,
    R0=None,
    alpha="fit",
    C: float | None = None,
    k_ev: float | None = None,
    friction: str = "two-state",
    ring_position: str = "centroid",
    resolution: float | None = None,
    level: float = 0.95,
    surface: int = 0,
    units: str | None = None,
    numerics: Numerics | None = None,
) -> xr.Dataset:
    """Estimate theta_R and C k_ev (optionally alpha) from measured ring radii.

    Parameters
    ----------
    radii : array_like or xarray.Dataset
        Ring radii, outermost first (the outermost is the drop's edge, at R0). In units of
        R0 when `R0` is None, else in the units of `R0`. A `rings_from_image` Dataset gives
        radii and their uncertainties (and R0 defaults to "fit"). Rings missing at the
        inside (below the optical resolution) are fine: the measured rings are matched to
        the model's outermost ones.
    theta_e, theta_0 : float
        Equilibrium and initial contact angle (rad); theta_0 defaults to theta_e.
    sigma : float or array_like, optional
        Measurement uncertainty (standard deviation) of each radius or of all, in the
        units of `radii`. Default: the image's per-ring uncertainty, else 0.01 R0 (an
        assumption, recorded in ``sigma_source``).
    R0 : float or "fit", optional
        The initial contact radius in the units of `radii`; "fit" estimates it from the
        rings (in closed form, no extra runs).
    alpha : "fit", float or "pinned"
        Stick friction. Default "fit": alpha is unknown and fitted (log10 alpha in [-1, 8],
        from a creeping to a pinned line), and the intervals of the other parameters are
        profiled over it, so they include its uncertainty. When the rings do not determine
        alpha (its interval open at an end: an open upper end means "as good as pinned"),
        an `AlphaUndeterminedWarning` says so and ``alpha_determined`` records it. A value
        (such as the paper's 100) or "pinned" (inf) takes alpha as known.
    C, k_ev : float, optional
        At most one of them: the other follows from the fitted C k_ev. Neither: k_ev is
        reported for the assumed C = 10.
    friction : {"two-state", "constant"}
    ring_position : {"centroid", "pin"}
        Which model radius a measured ring is: the mean radius of the ring's solute
        ("centroid", what a photograph shows) or the radius where the line pinned ("pin").
    resolution : float, optional
        The smallest ring spacing the measurement resolves (units of `radii`). When given,
        a model whose next ring inwards is spaced wider (so it would have been seen) is
        penalised; when None, unseen inner rings are not used.
    level : float
        Confidence level of the intervals, in (0, 1).
    units : str, optional
        The name of the unit of `radii`, `sigma` and `R0` when they are not in R0 (such as
        "m"), for the record; a `rings_from_image` Dataset brings its own.
    surface : int
        Points per axis of the chi2 surface over (theta_R, C k_ev) stored for the figure,
        with the profile of theta_R along it (0: none; 41 costs about 2000 runs, 0.6 s).
    numerics : Numerics, optional

    Returns
    -------
    xarray.Dataset
        Over ``parameter`` (theta_r, c_k_ev, alpha if fitted, and k_ev or C derived from
        c_k_ev): ``estimate``, ``lower``, ``upper`` (the profile-likelihood interval),
        ``lower_open``/``upper_open`` (1 where the profile stays below the threshold up to
        the search limit: only a bound), ``role``; over ``ring`` (the measured rings):
        ``measured_radius``, ``sigma``, ``model_radius``, ``residual``,
        ``normalized_residual``; over ``model_ring``: the fitted model's ring table
        (``model_*``); ``R0``; optionally ``chi2_surface``. Attributes: the best-fit scene
        (``scene_*``), ``identifiability`` (what is and is not determined), the interval
        method and why, ``chi2_min``, ``degrees_of_freedom``, ``goodness_of_fit_p``,
        ``model_runs``, ``fit_seconds``, ``alpha_determined`` ("given", "yes",
        "lower bound only", "upper bound only" or "no") and provenance.

    Raises
    ------
    ValueError
        For radii the model cannot produce (not decreasing, spacings growing inwards, more
        than one ring outside R0) and for invalid settings.
    """
    start = time.perf_counter()
    radii, sigma, R0, input_units = read_radii(radii, sigma, R0)
    units = input_units if units is None else str(units)
    settings = check_settings(
        theta_e=theta_e,
        theta_0=theta_0,
        friction=friction,
        ring_position=ring_position,
        level=level,
        surface=surface,
        numerics=numerics,
        C=C,
        k_ev=k_ev,
        alpha=alpha,
    )
    measured = measure(radii, sigma, R0, units, resolution)
    problem = make_problem(measured, settings)
    found = estimate(problem, settings)
    ds = fit_dataset(problem, measured, settings, found)
    state, sentence = alpha_determination(problem, settings, found)
    if state not in ("given", "yes"):
        warnings.warn(sentence, AlphaUndeterminedWarning, stacklevel=2)
    ds.attrs["fit_seconds"] = time.perf_counter() - start
    return ds
