"""The fit as a Dataset: parameters with intervals, rings with residuals, the fitted model's rings."""

from __future__ import annotations

import math
import warnings

import numpy as np
import xarray as xr
from scipy.special import chdtrc

from ..contract import DEFAULT_C, Outcome, outcome_attrs, provenance_attrs, ring_table
from ..simulate import simulate
from ..theory import CreepWarning
from .estimate import Estimate
from .identifiability import identifiability
from .inputs import FitSettings, Measurement
from .problem import Problem
from .rings import model_rings

MODEL_NAME = "reduced"
FIT_TITLE = "ring radii fitted with the Wu-Man-Doi reduced model"
RECORDED_PACKAGES = ("numpy", "numba", "scipy", "xarray")
INTERVAL_METHOD = "profile likelihood"
INTERVAL_REASON = (
    "the radii are non-linear in the parameters and C k_ev can be unidentified on one side, so Wald intervals"
    " mislead; profile intervals follow the curved likelihood, are invariant under reparametrisation and cost"
    " a few hundred model runs, where a bootstrap needs hundreds of fits"
)
_OPEN_MEANING = "1: the profile stays below the threshold to the search limit ({} only)"


def fit_dataset(problem: Problem, measured: Measurement, settings: FitSettings, estimate: Estimate) -> xr.Dataset:
    """The Dataset `fit_rings` returns (see there), from the problem and its estimate."""
    table = _parameter_table(problem, settings, estimate)
    n = problem.radii.size
    dof = n - len(problem.parameters) - int(problem.fit_scale)
    p_value = float(chdtrc(dof, estimate.chi2_min)) if dof > 0 else math.nan
    best_scene = problem.scene(estimate.best)
    with warnings.catch_warnings():
        # a fitted alpha that creeps is a finding of the fit (said in `identifiability`), not a scene to correct
        warnings.simplefilter("ignore", CreepWarning)
        run = simulate(best_scene, problem.numerics.replace(throw=False))
    rings = ring_table(run)
    centroids = model_rings(best_scene, problem.numerics, rings.sizes["ring"], "centroid")[0]
    problem.runs += 2
    message = identifiability(
        [(name, row, units) for name, row, units in zip(table["names"], table["rows"], table["units"])],
        settings,
        estimate,
        rings=n,
        resolution=problem.resolution,
        model_count=rings.sizes["ring"],
        dof=dof,
        p_value=p_value,
        alpha_sentence=alpha_determination(problem, settings, estimate)[1],
    )
    ring_vars, scale = _ring_vars(problem, estimate, measured)
    data_vars = {**_parameter_vars(table, settings.level), **ring_vars}
    data_vars.update(_model_ring_vars(rings, centroids))
    coords = {
        "parameter": (("parameter",), np.array(table["names"]), {"long_name": "parameter"}),
        "ring": (("ring",), np.arange(n), {"long_name": "measured ring, 0 the outermost"}),
        "model_ring": (
            ("model_ring",),
            np.arange(rings.sizes["ring"]),
            {"long_name": "ring of the fitted model, 0 the outermost"},
        ),
    }
    if estimate.surface is not None:
        surface_vars, surface_coords = _surface_vars(estimate.surface, problem)
        data_vars.update(surface_vars)
        coords.update(surface_coords)
    attrs = {
        **provenance_attrs(MODEL_NAME, FIT_TITLE, best_scene, RECORDED_PACKAGES),
        **problem.numerics.as_attrs(),
        **outcome_attrs(Outcome(run.attrs["outcome"]), run.attrs["outcome_message"]),
        **_fit_attrs(problem, measured, settings, estimate, dof, p_value, scale),
        "identifiability": message,
        "drying_time": float(run.attrs["drying_time"]),
    }
    # indexed coordinates (ds.sel(parameter="theta_r")): the public constructor, not make_dataset
    return xr.Dataset(
        {k: xr.Variable(*v) for k, v in data_vars.items()},
        coords={k: xr.Variable(*v) for k, v in coords.items()},
        attrs=attrs,
    )


def _parameter_table(problem: Problem, settings: FitSettings, estimate: Estimate) -> dict:
    """Names, rows (value, lower, upper, lower_open, upper_open), roles, units and long names.

    The fitted parameters in the Dataset's units, then the one derived from C k_ev: C when
    k_ev is given, else k_ev (for the given or the assumed C).
    """
    table = {"names": [], "rows": [], "roles": [], "units": [], "long_names": []}
    for j, par in enumerate(problem.parameters):
        lo, hi, lo_open, hi_open = estimate.intervals[j]
        value = estimate.best[j]
        row = (par.value(value), par.value(lo), par.value(hi), lo_open, hi_open)
        _append(table, par.name, row, "fitted", par.units, par.long_name)
    product = table["rows"][1]
    if settings.k_ev is not None:
        divisor, derived, text = settings.k_ev, "C", f"C = C k_ev / k_ev (k_ev = {settings.k_ev:g} given)"
    else:
        divisor = DEFAULT_C if settings.C is None else settings.C
        derived = "k_ev"
        text = f"k_ev = C k_ev / C (C = {divisor:g} {'assumed' if settings.C is None else 'given'})"
    row = (product[0] / divisor, product[1] / divisor, product[2] / divisor, product[3], product[4])
    _append(table, derived, row, "derived", "1", text)
    return table


def _append(table: dict, name: str, row: tuple, role: str, units: str, long_name: str) -> None:
    for key, value in zip(("names", "rows", "roles", "units", "long_names"), (name, row, role, units, long_name)):
        table[key].append(value)


def _parameter_vars(table: dict, level: float) -> dict:
    p, rows = ("parameter",), table["rows"]
    pct = f"{100 * level:g} %"
    return {
        "estimate": (p, np.array([row[0] for row in rows]), {"long_name": "best-fit value"}),
        "lower": (p, np.array([row[1] for row in rows]), {"long_name": f"lower end of the {pct} interval"}),
        "upper": (p, np.array([row[2] for row in rows]), {"long_name": f"upper end of the {pct} interval"}),
        "lower_open": (
            p,
            np.array([int(row[3]) for row in rows], dtype=np.int8),
            {"units": "1", "long_name": _OPEN_MEANING.format("upper bound")},
        ),
        "upper_open": (
            p,
            np.array([int(row[4]) for row in rows], dtype=np.int8),
            {"units": "1", "long_name": _OPEN_MEANING.format("lower bound")},
        ),
        "role": (p, np.array(table["roles"]), {"long_name": "fitted, or derived from the fitted C k_ev"}),
        "parameter_units": (p, np.array(table["units"]), {"long_name": "units of the parameter"}),
        "parameter_long_name": (p, np.array(table["long_names"]), {"long_name": "what the parameter is"}),
    }


def _ring_vars(problem: Problem, estimate: Estimate, measured: Measurement) -> tuple[dict, float]:
    """The measured rings against the model's (units of R0), R0 itself; and the scale s."""
    r = ("ring",)
    n = problem.radii.size
    model_radius = problem.positions(estimate.best)[0][:n]
    s = problem.scale(model_radius)  # R0 in working units: 1 unless R0 is fitted
    radius, sigma = problem.radii / s, problem.sigma / s
    model_long_name = f"the fitted model's ring ({problem.position}), outermost first"
    return {
        "measured_radius": (r, radius, {"units": "R0", "long_name": "measured ring radius"}),
        "sigma": (r, sigma, {"units": "R0", "long_name": "measurement uncertainty of the radius"}),
        "model_radius": (r, model_radius, {"units": "R0", "long_name": model_long_name}),
        "residual": (r, radius - model_radius, {"units": "R0", "long_name": "measured minus model radius"}),
        "normalized_residual": (
            r,
            (radius - model_radius) / sigma,
            {"units": "1", "long_name": "residual in units of sigma"},
        ),
        "R0": ((), s * measured.unit, {"units": measured.units, "long_name": "initial contact radius R0"}),
    }, s


def _model_ring_vars(rings: xr.Dataset, centroids: np.ndarray) -> dict:
    """The fitted model's ring table (``model_*``) over ``model_ring``, with the centroids."""
    data_vars = {}
    for name in rings.data_vars:
        var = rings[name]
        dims = tuple("model_ring" if d == "ring" else d for d in var.dims)
        data_vars[f"model_{name}"] = (dims, var.values, dict(var.attrs))
    data_vars["model_radius_centroid"] = (
        ("model_ring",),
        centroids,
        {"units": "R0", "long_name": "mean radius of the ring's solute (its stick phase)"},
    )
    return data_vars


def _surface_vars(surface: tuple, problem: Problem) -> tuple[dict, dict]:
    """chi2 over (theta_R, C k_ev) and the valley's floor, with their coordinates."""
    tr, ck, values, floor, profile = surface
    long_name = (
        "chi2 over theta_R and C k_ev"
        + (", alpha at its best fit" if len(problem.parameters) > 2 else "")
        + (", R0 profiled" if problem.fit_scale else "")
    )
    along = ("surface_theta_r",)
    data_vars = {
        "chi2_surface": (("surface_theta_r", "surface_c_k_ev"), values, {"units": "1", "long_name": long_name}),
        "profile_c_k_ev": (
            along,
            floor,
            {"units": "1", "long_name": "C k_ev minimising chi2 at each theta_R (the valley's floor)"},
        ),
        "profile_chi2": (
            along,
            profile,
            {"units": "1", "long_name": "profile chi2 of theta_R (minimised over the other parameters)"},
        ),
    }
    coords = {
        "surface_theta_r": (along, tr, {"units": "rad", "long_name": "theta_R"}),
        "surface_c_k_ev": (("surface_c_k_ev",), ck, {"units": "1", "long_name": "C k_ev"}),
    }
    return data_vars, coords


def _fit_attrs(problem, measured, settings, estimate, dof, p_value, scale) -> dict:
    """How the fit was made: parameters, interval method, chi2 and where the inputs came from."""
    return {
        "fit_parameters": " ".join(par.name for par in problem.parameters),
        "interval_method": INTERVAL_METHOD,
        "interval_method_reason": INTERVAL_REASON,
        "confidence_level": settings.level,
        "delta_chi2": estimate.delta,
        "chi2_min": estimate.chi2_min,
        "degrees_of_freedom": dof,
        "goodness_of_fit_p": p_value,
        "model_runs": problem.runs,
        "ring_position": problem.position,
        "sigma_source": measured.sigma_source,
        "R0_source": measured.r0_source,
        "radius_input_units": measured.units,
        "alpha_setting": settings.alpha_label,
        "resolution": math.nan if problem.resolution is None else problem.resolution / scale,
        "pinned_delta_chi2": estimate.pinned_delta,
        "alpha_determined": alpha_determination(problem, settings, estimate)[0],
    }


def alpha_determination(problem: Problem, settings: FitSettings, estimate: Estimate) -> tuple[str, str]:
    """("given", "yes", "lower bound only", "upper bound only" or "no"; a sentence saying what it means)."""
    if not settings.fit_alpha:
        return "given", ""
    j = next(i for i, p in enumerate(problem.parameters) if p.name == "alpha")
    low, high, low_open, high_open = estimate.intervals[j]
    pct = f"{100 * settings.level:g} %"
    if not (low_open or high_open):
        return "yes", ""
    if low_open and high_open:
        state, what = "no", "every alpha from creeping (0.1) to pinned fits"
    elif high_open:
        state, what = (
            "lower bound only",
            (f"alpha >= {10.0**low:.3g} at {pct}: the rings cannot tell a line stuck that firmly from a pinned one"),
        )
    else:
        state, what = "upper bound only", f"alpha <= {10.0**high:.3g} at {pct}: a creeping line fits as well"
    return state, (
        f"The rings do not determine alpha ({what}); the intervals of theta_R and C k_ev are profiled over every"
        " alpha allowed, so they include that uncertainty."
    )
