"""`fit_rings`: from the ring radii of a dried deposit back to the drop.

The reduced model maps a scene to ring radii; this module inverts that map for one
deposit. Given the radii (outermost first) and their measurement uncertainty, it
estimates the receding angle theta_R and the product C k_ev (optionally the stick
friction alpha) with the rest of the scene given, by least squares on

    chi2(p) = sum_i ((r_i - s m_i(p)) / sigma_i)^2,

where m_i(p) is the model's i-th ring from the outside and s is R0 (1 when the radii are
in units of R0; profiled in closed form when R0 is unknown).

C and k_ev enter the reduced equations only through `Scene.capillary_speed`, i.e. as the
product C k_ev: rings determine C k_ev, and k_ev = C k_ev / C follows when C is known (from
R0 and the cut-off length, `PhysicalDrop`), or C when k_ev is.

Intervals are profile-likelihood intervals: the set of values of one parameter where the
chi2 minimised over the others stays within chi2.ppf(level, 1) of the best fit. Why not a
bootstrap: the ring radii are strongly non-linear in the parameters (C k_ev is
unidentified towards slow evaporation, theta_R near theta_e), so Wald intervals fail;
profile intervals follow the curved likelihood, are invariant under reparametrisation
(the interval of k_ev is that of C k_ev divided by C), report one-sided bounds honestly
when a profile never rises, and cost a few hundred model runs where a bootstrap costs
hundreds of fits (each a few hundred runs).
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np
import xarray as xr
from scipy.optimize import brentq, least_squares
from scipy.special import chdtrc, chdtri

from . import kernel
from .contract import (
    DEFAULT_C,
    FRICTION_RULES,
    Outcome,
    Scene,
    check_choice,
    check_integer,
    check_range,
    outcome_attrs,
    provenance_attrs,
    ring_table,
    stick_phases,
)
from .numerics import Numerics
from .simulate import run_kernel, simulate

MODEL_NAME = "reduced"
FIT_TITLE = "ring radii fitted with the Wu-Man-Doi reduced model"
RECORDED_PACKAGES = ("numpy", "numba", "scipy", "xarray")
INTERVAL_METHOD = "profile likelihood"
INTERVAL_REASON = (
    "the radii are non-linear in the parameters and C k_ev can be unidentified on one side, so Wald intervals"
    " mislead; profile intervals follow the curved likelihood, are invariant under reparametrisation and cost"
    " a few hundred model runs, where a bootstrap needs hundreds of fits"
)

#: the radius uncertainty assumed when none is given (units of R0)
DEFAULT_SIGMA = 0.01
#: where the parameter search stops: C k_ev below this gives the slow-evaporation rings of Eq. 15
C_K_EV_FLOOR = 1e-8
#: log10 alpha searched when alpha is fitted; above 1e8 a line is pinned for every C k_ev searched
LOG10_ALPHA_RANGE = (-1.0, 8.0)
RING_POSITIONS = ("centroid", "pin")
#: integrator steps of one run of the fit (a typical run takes 100-300)
MAX_FIT_STEPS = 3000
#: residual of a ring when the model run failed (as if the model ring sat at r = 0)
_FAILED_RING = 0.0
_GAUSS_NODES, _GAUSS_WEIGHTS = np.polynomial.legendre.leggauss(8)


def c_k_ev_ceiling(theta_0: float, theta_e: float) -> float:
    """The largest C k_ev with a second ring at any theta_R (Eq. 17 at theta_R = theta_c)."""
    return theta_e / (4.0 * (theta_0 / math.sqrt(2.0 * math.pi)) ** (2.0 / 3.0))


def model_rings(scene: Scene, numerics: Numerics, rings: int, position: str = "centroid") -> tuple:
    """(positions, count, R_S, outcome, usable): the outermost `rings` rings of a run (R0).

    `position` "pin" is where the line pinned (the ring's outer edge); "centroid" is the
    mean radius of the solute laid down during the stick phase, between the depinning and
    the pinning radius (the same as "pin" for a pinned line). A model with fewer rings is
    padded with R_S (so a vanishing ring moves continuously onto the solid circle). A run
    stopped by ``numerics.max_events`` is used if its first `rings` stick phases are
    complete: the fit caps the events so that it never integrates the rings it does not
    need (near theta_e a drop has thousands). A failed run is not usable and gives radii 0.
    """
    table, info = run_kernel(scene, numerics)
    outcome = Outcome(int(info[kernel.I_OUTCOME]))
    first, last = stick_phases(table[:, kernel.COL_STATE])
    complete = first.size - int(outcome is Outcome.MAX_EVENTS)  # the last may be cut short
    positions = np.full(rings, _FAILED_RING)
    if not (outcome.succeeded or (outcome is Outcome.MAX_EVENTS and complete >= rings)):
        return positions, complete, math.nan, outcome, False
    r_pin = np.exp(table[first[:complete], kernel.COL_RHO])
    # the padding: the accumulation limit where the run found one, else the innermost ring
    r_s = float(info[kernel.I_R_ACC])
    if math.isnan(r_s):
        r_s = float(r_pin[-1]) if r_pin.size else _FAILED_RING
    used = min(rings, r_pin.size)
    positions[:] = r_s
    positions[:used] = r_pin[:used]
    if position == "centroid" and used:
        r_depin = np.exp(table[last[:used], kernel.COL_RHO])
        width = r_pin[:used] - r_depin
        wide = np.flatnonzero(width > 1e-12 * r_pin[:used])
        if wide.size:
            # mean radius = R_pin - int_{R_depin}^{R_pin} (F(r) - F(R_depin)) / (F(R_pin) - F(R_depin)) dr
            half = 0.5 * width[wide, None]
            nodes = r_depin[wide, None] + half * (1.0 + _GAUSS_NODES[None, :])
            ends = np.concatenate([nodes, r_depin[wide, None], r_pin[wide, None]], axis=1)
            order = np.argsort(ends, axis=None)  # the inversion is fastest on increasing radii
            flat = np.empty(ends.size)
            flat[order] = kernel.fraction_inside(table, ends.ravel()[order])
            values = flat.reshape(ends.shape)
            inside = (values[:, :-2] - values[:, -2:-1]) / (values[:, -1:] - values[:, -2:-1])
            positions[wide] = r_pin[wide] - half[:, 0] * (inside @ _GAUSS_WEIGHTS)
    return positions, complete, r_s, outcome, True


@dataclasses.dataclass(frozen=True)
class _Parameter:
    name: str  # in the Dataset
    internal: str  # what the optimiser moves: the value or its log10
    low: float  # search range, internal coordinate
    high: float
    step: float  # a fallback step for the profile walk, internal coordinate
    units: str
    long_name: str

    def value(self, x: float) -> float:
        return 10.0**x if self.internal == "log10" else x


class _Problem:
    """The measured rings, the fixed part of the scene and a counted, cached model."""

    def __init__(self, radii, sigma, base, numerics, position, fit_scale, resolution, parameters, k_ev_given):
        self.radii = radii
        self.sigma = sigma
        self.base = base
        self.numerics = numerics
        # the measured rings, one more (the resolution check) and a margin: see model_rings
        self.fit_numerics = numerics.replace(
            max_events=min(numerics.max_events, 2 * radii.size + 8),
            # a stiff creeping line (small alpha and C k_ev) costs 1e4 steps a run; past this
            # many the run counts as failed and the search stops there (see _walk)
            max_steps=min(numerics.max_steps, MAX_FIT_STEPS),
            throw=False,
        )
        self.position = position
        self.fit_scale = fit_scale
        self.resolution = resolution
        self.parameters = parameters
        # the product C k_ev is carried by C when k_ev is given, else by k_ev (C given or assumed)
        self.k_ev_given = k_ev_given
        self.runs = 0
        self._cache: dict = {}

    def scene(self, x) -> Scene:
        fields = {}
        for par, xi in zip(self.parameters, x):
            value = par.value(float(xi))
            if par.name != "c_k_ev":
                fields[par.name] = value
            elif self.k_ev_given:
                fields["C"] = value / self.base.k_ev
            else:
                fields["k_ev"] = value / self.base.C
        return self.base.replace(**fields)

    def positions(self, x) -> tuple:
        key = tuple(float(v) for v in x)
        if key not in self._cache:
            self.runs += 1
            self._cache[key] = model_rings(self.scene(x), self.fit_numerics, self.radii.size + 1, self.position)
        return self._cache[key]

    def usable(self, x) -> bool:
        """Whether the model run at x gave the rings (not a failure such as MAX_STEPS)."""
        return self.positions(x)[4]

    def scale(self, model: np.ndarray) -> float:
        """R0 in units of the radii: 1, or the closed-form best scale when R0 is unknown."""
        if not self.fit_scale:
            return 1.0
        w = model / self.sigma**2
        denominator = float(w @ model)
        return float(w @ self.radii) / denominator if denominator > 0 else 1.0

    def residuals(self, x) -> np.ndarray:
        positions, count = self.positions(x)[:2]
        n = self.radii.size
        model = positions[:n]
        s = self.scale(model)
        res = np.empty(n + 1)
        res[:n] = (self.radii - s * model) / self.sigma
        res[n] = 0.0
        if self.resolution is not None and count > n:
            # the model's next ring inwards would have been seen if spaced wider than the
            # resolution: a soft penalty, in units of the innermost ring's uncertainty
            spacing = s * (positions[n - 1] - positions[n])
            if spacing > self.resolution and s * positions[n] > self.resolution:
                res[n] = (spacing - self.resolution) / self.sigma[-1]
        return res

    def chi2(self, x) -> float:
        res = self.residuals(x)
        return float(res @ res)


def _validate_radii(radii, sigma, r0_known: bool) -> None:
    """Refuse a set of radii the model cannot produce, saying which rings and why."""
    steps = np.diff(radii)
    if (steps >= 0).any():
        i = int(np.flatnonzero(steps >= 0)[0])
        raise ValueError(
            f"radii must decrease strictly, outermost first: radii[{i + 1}]={radii[i + 1]:.6g} >= "
            f"radii[{i}]={radii[i]:.6g} (the model's rings shrink inwards)"
        )
    if r0_known:
        outside = np.flatnonzero(radii > 1.0 + 3.0 * sigma)
        if outside.size > 1:
            raise ValueError(
                f"{outside.size} rings lie outside R0 (radii/R0 = "
                f"{', '.join(f'{r:.4g}' for r in radii[outside])}); the model has one ring at R0 and all others"
                " inside it (is R0 right?)"
            )
    if radii.size >= 3:
        # Delta L shrinks inwards in the model; allow growth within 3 sigma of the noise
        growth = 2.0 * radii[1:-1] - radii[:-2] - radii[2:]
        noise = np.sqrt(sigma[:-2] ** 2 + 4.0 * sigma[1:-1] ** 2 + sigma[2:] ** 2)
        bad = np.flatnonzero(growth > 3.0 * noise)
        if bad.size:
            i = int(bad[0])
            raise ValueError(
                f"the ring spacing grows inwards: radii[{i}]-radii[{i + 1}]={radii[i] - radii[i + 1]:.4g} < "
                f"radii[{i + 1}]-radii[{i + 2}]={radii[i + 1] - radii[i + 2]:.4g} (beyond 3 sigma); the model's "
                "spacings shrink inwards (a ring missing between them?)"
            )


def _parse_alpha(alpha):
    """(fixed alpha or None when fitted, label)."""
    if isinstance(alpha, str):
        choice = check_choice("alpha", alpha, ("pinned", "fit"))
        return (math.inf, "pinned") if choice == "pinned" else (None, "fit")
    value = check_range("alpha", alpha, 0.0, allow_inf=True)
    return value, f"{value:g}"


def _as_input(radii, sigma, R0):
    """Radii, sigma and R0 from an array or a `rings_from_image` Dataset; units of the input."""
    units, found = "R0", ""
    if isinstance(radii, xr.Dataset):
        found = f" (the image: {radii.attrs['message']})" if "message" in radii.attrs else ""
        if "radius" not in radii:
            raise ValueError("radii is a Dataset without a 'radius' variable; pass rings_from_image's result")
        units = str(radii["radius"].attrs.get("units", "px"))
        if sigma is None and "radius_uncertainty" in radii:
            sigma = radii["radius_uncertainty"].values
        if R0 is None:
            R0 = "fit"
        radii = radii["radius"].values
    radii = np.asarray(radii, dtype=float)
    if radii.ndim != 1:
        raise ValueError(f"radii must be one-dimensional, got shape {radii.shape}")
    if radii.size < 2:
        raise ValueError(
            f"radii has {radii.size} ring(s); a fit needs at least 2 (the outermost ring sits at R0 whatever the"
            f" drop){found}"
        )
    if not np.isfinite(radii).all() or (radii <= 0).any():
        raise ValueError("radii must be finite and > 0")
    return radii, sigma, R0, units


def fit_rings(
    radii,
    *,
    theta_e: float,
    theta_0: float | None = None,
    sigma=None,
    R0=None,
    alpha=100.0,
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
    alpha : float, "pinned" or "fit"
        Stick friction: given (default the paper's 100), a pinned line (inf), or fitted
        (log10 alpha in [-1, 8]; an open upper end means "as good as pinned").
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
        ``model_runs``, ``fit_seconds`` and provenance.

    Raises
    ------
    ValueError
        For radii the model cannot produce (not decreasing, spacings growing inwards, more
        than one ring outside R0) and for invalid settings.
    """
    start = time.perf_counter()
    radii, sigma, R0, input_units = _as_input(radii, sigma, R0)
    units = input_units if units is None else str(units)
    theta_e = check_range("theta_e", theta_e, 0.0, 1.0, low_open=True, high_open=True)
    theta_0 = theta_e if theta_0 is None else check_range("theta_0", theta_0, 0.0, theta_e, low_open=True)
    check_choice("friction", friction, FRICTION_RULES)
    check_choice("ring_position", ring_position, RING_POSITIONS)
    level = check_range("level", level, 0.0, 1.0, low_open=True, high_open=True)
    surface = check_integer("surface", surface, 0, 401)
    numerics = Numerics() if numerics is None else numerics
    if not isinstance(numerics, Numerics):
        raise ValueError(f"numerics={numerics!r} must be a reduced.Numerics")
    if C is not None and k_ev is not None:
        raise ValueError(
            f"C={C!r} and k_ev={k_ev!r} are both given: rings determine only their product C k_ev; give one of them"
        )
    C = None if C is None else check_range("C", C, 0.0, low_open=True)
    k_ev = None if k_ev is None else check_range("k_ev", k_ev, 0.0, low_open=True)
    alpha_fixed, alpha_label = _parse_alpha(alpha)
    if friction == "constant" and alpha_fixed is not None and math.isinf(alpha_fixed):
        raise ValueError("alpha='pinned' needs friction='two-state' (a constant friction cannot be infinite)")

    # the working unit: R0 when it is known; the input's unit when R0 is fitted (as a scale)
    if isinstance(R0, str):
        check_choice("R0", R0, ("fit",))
        unit, fit_scale, r0_source = 1.0, True, "fitted (closed form, from the rings)"
        r0_guess = radii[0]
    elif R0 is None:
        unit, fit_scale, r0_source = 1.0, False, "radii given in units of R0"
        r0_guess = 1.0
    else:
        unit = check_range("R0", R0, 0.0, low_open=True)
        fit_scale, r0_source, r0_guess = False, "given", unit
    if sigma is None:
        sigma_in = np.full(radii.size, DEFAULT_SIGMA * r0_guess)
        sigma_source = f"assumed default ({DEFAULT_SIGMA:g} R0; none was given)"
    else:
        sigma_in = np.asarray(sigma, dtype=float)
        if sigma_in.ndim == 0:
            sigma_in = np.full(radii.size, float(sigma_in))
        if sigma_in.shape != radii.shape:
            raise ValueError(f"sigma has {sigma_in.size} values for {radii.size} radii; give one or one per ring")
        if not np.isfinite(sigma_in).all() or (sigma_in <= 0).any():
            raise ValueError("sigma must be finite and > 0")
        sigma_source = "given"
    if resolution is not None:
        resolution = check_range("resolution", resolution, 0.0, low_open=True) / unit
    radii_w, sigma_w = radii / unit, sigma_in / unit
    _validate_radii(radii_w, sigma_w, r0_known=not fit_scale)

    base = Scene(
        theta_0=theta_0,
        theta_e=theta_e,
        theta_r=0.5 * theta_0,
        k_ev=1e-3 if k_ev is None else k_ev,
        C=DEFAULT_C if C is None else C,
        alpha=100.0 if alpha_fixed is None else alpha_fixed,
        friction=friction,
    )
    parameters = [
        _Parameter("theta_r", "value", 1e-3 * theta_0, (1.0 - 1e-3) * theta_0, 0.02 * theta_e, "rad", "receding angle"),
        _Parameter(
            "c_k_ev",
            "log10",
            math.log10(C_K_EV_FLOOR),
            math.log10(2.0 * c_k_ev_ceiling(theta_0, theta_e)),
            0.25,
            "1",
            "C k_ev, the product the rings determine",
        ),
    ]
    if alpha_fixed is None:
        parameters.append(_Parameter("alpha", "log10", *LOG10_ALPHA_RANGE, 0.5, "1", "stick friction alpha"))
    problem = _Problem(
        radii_w, sigma_w, base, numerics, ring_position, fit_scale, resolution, parameters, k_ev_given=k_ev is not None
    )

    best = _global_fit(problem)
    delta = _delta(level)
    for _ in range(3):  # a profile that finds a lower chi2 restarts from there
        chi2_min = problem.chi2(best)
        intervals, better, se = _intervals(problem, best, chi2_min, delta)
        if better is None:
            break
        best = _local_fit(problem, better)
    else:  # still moving after three restarts: keep the last minimum, ignore lower points
        chi2_min = problem.chi2(best)
        intervals, _, se = _intervals(problem, best, chi2_min, delta, restart=False)
    pinned_delta = _pinned_delta_chi2(problem, best, chi2_min) if alpha_fixed is None else math.nan
    chi2_grid = _surface(problem, best, intervals, surface) if surface else None
    ds = _dataset(
        problem=problem,
        best=best,
        intervals=intervals,
        chi2_min=chi2_min,
        delta=delta,
        level=level,
        chi2_grid=chi2_grid,
        info={
            "units": units,
            "unit": unit,
            "r0_source": r0_source,
            "sigma_source": sigma_source,
            "alpha_label": alpha_label,
            "C": C,
            "k_ev": k_ev,
            "pinned_delta": pinned_delta,
            "quadratic": _quadratic(best, intervals, se, delta, problem.parameters),
        },
    )
    ds.attrs["fit_seconds"] = time.perf_counter() - start
    return ds


def _bounds(parameters) -> tuple[np.ndarray, np.ndarray]:
    return np.array([p.low for p in parameters]), np.array([p.high for p in parameters])


def _local_fit(problem: _Problem, x0, fixed: dict | None = None, max_nfev: int = 200) -> np.ndarray:
    """Least squares from x0; parameters in `fixed` (index: value) are held."""
    fixed = fixed or {}
    free = [i for i in range(len(problem.parameters)) if i not in fixed]
    low, high = _bounds(problem.parameters)
    x = np.asarray(x0, dtype=float).copy()
    for i, v in fixed.items():
        x[i] = v
    if not free:
        return x

    def residuals(y):
        full = x.copy()
        full[free] = y
        return problem.residuals(full)

    y0 = np.clip(x[free], low[free] + 1e-12, high[free] - 1e-12)
    # finite-difference steps well above the kernel's noise (radii reproducible to ~1e-12)
    result = least_squares(
        residuals,
        y0,
        bounds=(low[free], high[free]),
        method="trf",
        x_scale=np.array([problem.parameters[i].step for i in free]),
        diff_step=1e-6,
        # chi2 to ~1e-8 relative: far below the 1e-3 that moves an interval's end visibly
        xtol=1e-8,
        ftol=1e-8,
        gtol=1e-8,
        max_nfev=max_nfev,
    )
    x[free] = result.x
    return x


def _global_fit(problem: _Problem) -> np.ndarray:
    """Least squares from the best of a scan along C k_ev (theta_R fitted at each point).

    The chi2 valley is long, curved and narrow (theta_R and C k_ev trade off), so a grid
    over both misses it; fitting theta_R on a scan of C k_ev (and alpha) follows its floor.
    theta_R starts from Eq. 15 with the outermost spacing: r_2 / r_1 = (theta_R/theta_e)^(1/3).
    """
    pars = problem.parameters
    ratio = problem.radii[1] / problem.radii[0]
    theta_r = problem.base.theta_e * min(max(ratio, 0.05), 0.99) ** 3
    theta_r = min(max(theta_r, pars[0].low), pars[0].high)
    scans = [np.linspace(pars[1].low, pars[1].high, 17)]
    if len(pars) > 2:
        scans.append(np.linspace(pars[2].low, pars[2].high, 4))
    grid = np.stack(np.meshgrid(*scans, indexing="ij"), axis=-1).reshape(-1, len(scans))
    candidates = []
    for point in grid:
        x = np.concatenate([[theta_r], point])
        fixed = {j + 1: v for j, v in enumerate(point)}
        candidates.append(_local_fit(problem, x, fixed, max_nfev=30))
        theta_r = candidates[-1][0]  # the valley's floor moves smoothly along the scan
    candidates.sort(key=problem.chi2)
    fits = [_local_fit(problem, x) for x in candidates[:3]]
    return min(fits, key=problem.chi2)


def _standard_errors(problem: _Problem, best: np.ndarray) -> np.ndarray:
    """Local (Wald) standard errors from the Jacobian of the residuals: only a step size."""
    h = np.array([1e-5 * max(1.0, abs(p.step)) for p in problem.parameters])
    r0 = problem.residuals(best)
    jac = np.empty((r0.size, best.size))
    low, high = _bounds(problem.parameters)
    for j in range(best.size):
        x = best.copy()
        step = h[j] if best[j] + h[j] <= high[j] else -h[j]
        x[j] += step
        jac[:, j] = (problem.residuals(x) - r0) / step
    with np.errstate(all="ignore"):
        cov = np.linalg.pinv(jac.T @ jac)
    se = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    return np.where(np.isfinite(se) & (se > 0), se, np.inf)


def _intervals(problem: _Problem, best: np.ndarray, chi2_min: float, delta: float, restart: bool = True):
    """Profile-likelihood interval of each fitted parameter (internal coordinates).

    Returns ([(low, high, low_open, high_open), ...], a better point if a profile found one,
    the local standard errors).
    """
    se = _standard_errors(problem, best)
    low, high = _bounds(problem.parameters)
    out = []
    # a lower chi2 by more than this: the fit was not the minimum (restart from there)
    tol = 1e-6 * max(1.0, chi2_min) if restart else math.inf
    for j, par in enumerate(problem.parameters):
        ends = []
        for direction in (-1.0, 1.0):
            limit = low[j] if direction < 0 else high[j]
            end, is_open, better = _walk(problem, best, j, direction, limit, se[j], par.step, chi2_min, delta, tol)
            if better is not None:
                return out, better, se
            ends.append((end, is_open))
        out.append((ends[0][0], ends[1][0], ends[0][1], ends[1][1]))
    return out, None, se


def _walk(problem, best, j, direction, limit, se, fallback, chi2_min, delta, tol):
    """From the best fit along parameter j to where the profile rises by delta, or to the limit.

    Returns (end, open, better): open when the profile stays below the threshold up to the
    search limit, or up to where the model runs fail (then nothing beyond is excluded).
    """
    if abs(limit - best[j]) < 1e-12:
        return limit, True, None
    step = se * math.sqrt(delta) if math.isfinite(se) else fallback
    step = min(max(step, 1e-4 * fallback), abs(limit - best[j]))
    previous_v, previous_x = best[j], best
    v = best[j] + direction * step
    while True:
        at_limit = direction * (v - limit) >= 0
        if at_limit:
            v = limit
        x = _local_fit(problem, previous_x, {j: v})
        if not problem.usable(x):
            return previous_v, True, None
        value = problem.chi2(x)
        if value < chi2_min - tol:
            return v, False, x
        if value - chi2_min >= delta:
            break
        if at_limit:
            return limit, True, None
        previous_v, previous_x = v, x
        step *= 2.0
        v = previous_v + direction * step

    lowest = {"chi2": chi2_min - tol, "x": None}

    def signed_root(u):
        # sqrt(chi2 rise) is close to linear in u near the ends: few root-finding steps
        y = _local_fit(problem, previous_x, {j: u})
        value = problem.chi2(y)
        if value < lowest["chi2"]:  # the valley dips below the fit: report it, restart there
            lowest.update(chi2=value, x=y)
        return math.sqrt(max(value - chi2_min, 0.0)) - math.sqrt(delta)

    scale = se if math.isfinite(se) else fallback
    end = brentq(signed_root, previous_v, v, xtol=max(1e-2 * scale, 1e-10), rtol=1e-10)
    return end, False, lowest["x"]


def _pinned_delta_chi2(problem: _Problem, best: np.ndarray, chi2_min: float) -> float:
    """chi2 rise when alpha is set to its search maximum (a pinned line for the search range)."""
    j = next(i for i, p in enumerate(problem.parameters) if p.name == "alpha")
    x = _local_fit(problem, best, {j: problem.parameters[j].high})
    return max(0.0, problem.chi2(x) - chi2_min)


def _surface(problem: _Problem, best, intervals, n: int):
    """chi2 on an n x n grid over theta_R and log10 C k_ev (other parameters at the best fit)."""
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
    # the valley's floor: the profile over theta_R (C k_ev and alpha re-fitted at each point),
    # walked out from the best fit both ways so that each fit starts next to the last
    floor = np.empty((n, len(best)))
    start = int(np.argmin(np.abs(axes[0] - best[0])))
    for indices in (range(start, n), range(start - 1, -1, -1)):
        x = best
        for a in indices:
            x = _local_fit(problem, x, {0: axes[0][a]})
            floor[a] = x
    profile = np.array([problem.chi2(x) for x in floor])
    return axes[0], 10.0 ** axes[1], values, 10.0 ** floor[:, 1], profile


def _quadratic(best, intervals, se, delta, parameters) -> list[str]:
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


def _delta(level: float) -> float:
    """The chi2 rise that bounds a one-parameter profile interval at `level`."""
    return float(chdtri(1, 1.0 - level))


def _identifiability(problem, rows, level, info, chi2_min, dof, p_value, model_count) -> str:
    """What the rings determine and what they do not, in sentences."""
    pct = f"{100 * level:g} %"
    lines = []
    for name, (value, lo, hi, lo_open, hi_open), units in rows:
        unit = f" {units}" if units != "1" else ""
        if lo_open and hi_open:
            lines.append(f"{name} is not determined: every value searched fits within the {pct} threshold.")
        elif lo_open:
            why = ""
            if name in ("c_k_ev", "k_ev", "C"):
                why = ": smaller values give the slow-evaporation rings of Eq. 15, which do not depend on it"
            lines.append(f"{name} <= {hi:.4g}{unit} ({pct}; only an upper bound{why}); best fit {value:.4g}.")
        elif hi_open:
            why = ": as good as a pinned line" if name == "alpha" else ""
            lines.append(f"{name} >= {lo:.4g}{unit} ({pct}; only a lower bound{why}); best fit {value:.4g}.")
        else:
            lines.append(f"{name} = {value:.4g} in [{lo:.4g}, {hi:.4g}]{unit} ({pct} profile-likelihood interval).")
    if info["k_ev"] is not None:
        lines.append(f"C and k_ev enter only as C k_ev: C = C k_ev / k_ev with k_ev = {info['k_ev']:g} given.")
    elif info["C"] is not None:
        lines.append(f"C and k_ev enter only as C k_ev: k_ev = C k_ev / C with C = {info['C']:g} given.")
    else:
        lines.append(
            "C and k_ev enter only as C k_ev, which the rings determine; k_ev is quoted for the assumed"
            f" C = {DEFAULT_C:g} (the paper gives none) and scales as 1/C."
        )
    given = "theta_e, theta_0, friction" + ("" if info["alpha_label"] == "fit" else f", alpha = {info['alpha_label']}")
    lines.append(f"Given, not fitted: {given}.")
    if info["alpha_label"] == "fit":
        pinned = info["pinned_delta"] < _delta(level)
        lines.append(
            f"A pinned line (alpha = 1e{LOG10_ALPHA_RANGE[1]:g}) fits worse by delta chi2 = {info['pinned_delta']:.3g}:"
            f" {'consistent with a pinned line' if pinned else 'the line was not pinned'} at {pct}."
        )
    if info["quadratic"]:
        lines.append(
            f"The likelihood is far from quadratic in {', '.join(info['quadratic'])} (the profile interval differs"
            " from the local curvature's by more than 2x, a curved or split valley): the intervals are honest"
            " profile intervals but hold their nominal coverage only approximately; more rings or a smaller"
            " sigma make them reliable (see the chi2 surface)."
        )
    n = problem.radii.size
    if model_count > n:
        unresolved = (
            f"spaced below the resolution {problem.resolution:.3g} R0"
            if problem.resolution is not None
            else "not used; give the resolution to use their absence"
        )
        inner = model_count - n
        lines.append(
            f"The fitted model has {model_count} rings: the {n} measured are its outermost, the inner {inner}"
            f" {'is' if inner == 1 else 'are'} taken as unresolved ({unresolved})."
        )
    elif model_count < n:
        lines.append(f"The fitted model has only {model_count} rings for the {n} measured: it cannot produce them all.")
    if dof > 0:
        verdict = (
            "the residuals are consistent with sigma"
            if p_value >= 1e-3
            else "the residuals are larger than sigma allows: the model with what is given does not describe"
            " these rings, or sigma is too small"
            + ("; fitting alpha too may help" if info["alpha_label"] != "fit" else "")
        )
        lines.append(f"chi2 = {chi2_min:.3g} for {dof} degrees of freedom (p = {p_value:.3g}): {verdict}.")
    else:
        lines.append(
            f"{n} rings for {n - dof} fitted quantities: no degree of freedom is left to test the model on these rings."
        )
    return "\n".join(lines)


def _dataset(*, problem, best, intervals, chi2_min, delta, level, chi2_grid, info) -> xr.Dataset:
    """The fit as a Dataset: parameters with intervals, rings with residuals, the model's rings."""
    pars = problem.parameters
    names, rows, roles, units, long_names = [], [], [], [], []
    for j, par in enumerate(pars):
        lo, hi, lo_open, hi_open = intervals[j]
        names.append(par.name)
        rows.append((par.value(best[j]), par.value(lo), par.value(hi), lo_open, hi_open))
        roles.append("fitted")
        units.append(par.units)
        long_names.append(par.long_name)
    product = rows[1]
    if info["k_ev"] is not None:
        divisor, derived, text = info["k_ev"], "C", f"C = C k_ev / k_ev (k_ev = {info['k_ev']:g} given)"
    else:
        divisor = DEFAULT_C if info["C"] is None else info["C"]
        derived = "k_ev"
        text = f"k_ev = C k_ev / C (C = {divisor:g} {'assumed' if info['C'] is None else 'given'})"
    names.append(derived)
    rows.append((product[0] / divisor, product[1] / divisor, product[2] / divisor, product[3], product[4]))
    roles.append("derived")
    units.append("1")
    long_names.append(text)

    positions = problem.positions(best)[0]
    n = problem.radii.size
    s = problem.scale(positions[:n])  # R0 in working units: 1 unless R0 is fitted
    measured, sigma = problem.radii / s, problem.sigma / s
    model_radius = positions[:n]
    dof = n - len(pars) - int(problem.fit_scale)
    p_value = float(chdtrc(dof, chi2_min)) if dof > 0 else math.nan

    best_scene = problem.scene(best)
    run = simulate(best_scene, problem.numerics.replace(throw=False))
    table = ring_table(run)
    centroids = model_rings(best_scene, problem.numerics, table.sizes["ring"], "centroid")[0]
    problem.runs += 2
    model_count = table.sizes["ring"]
    message = _identifiability(problem, list(zip(names, rows, units)), level, info, chi2_min, dof, p_value, model_count)

    p, r, m = ("parameter",), ("ring",), ("model_ring",)
    pct = f"{100 * level:g} %"
    data_vars = {
        "estimate": (p, np.array([row[0] for row in rows]), {"long_name": "best-fit value"}),
        "lower": (p, np.array([row[1] for row in rows]), {"long_name": f"lower end of the {pct} interval"}),
        "upper": (p, np.array([row[2] for row in rows]), {"long_name": f"upper end of the {pct} interval"}),
        "lower_open": (
            p,
            np.array([int(row[3]) for row in rows], dtype=np.int8),
            {
                "units": "1",
                "long_name": "1: the profile stays below the threshold to the search limit (upper bound only)",
            },
        ),
        "upper_open": (
            p,
            np.array([int(row[4]) for row in rows], dtype=np.int8),
            {
                "units": "1",
                "long_name": "1: the profile stays below the threshold to the search limit (lower bound only)",
            },
        ),
        "role": (p, np.array(roles), {"long_name": "fitted, or derived from the fitted C k_ev"}),
        "parameter_units": (p, np.array(units), {"long_name": "units of the parameter"}),
        "parameter_long_name": (p, np.array(long_names), {"long_name": "what the parameter is"}),
        "measured_radius": (r, measured, {"units": "R0", "long_name": "measured ring radius"}),
        "sigma": (r, sigma, {"units": "R0", "long_name": "measurement uncertainty of the radius"}),
        "model_radius": (
            r,
            model_radius,
            {"units": "R0", "long_name": f"the fitted model's ring ({problem.position}), outermost first"},
        ),
        "residual": (r, measured - model_radius, {"units": "R0", "long_name": "measured minus model radius"}),
        "normalized_residual": (
            r,
            (measured - model_radius) / sigma,
            {"units": "1", "long_name": "residual in units of sigma"},
        ),
        "R0": ((), s * info["unit"], {"units": info["units"], "long_name": "initial contact radius R0"}),
    }
    for name in table.data_vars:
        var = table[name]
        dims = tuple("model_ring" if d == "ring" else d for d in var.dims)
        data_vars[f"model_{name}"] = (dims, var.values, dict(var.attrs))
    data_vars["model_radius_centroid"] = (
        m,
        centroids,
        {"units": "R0", "long_name": "mean radius of the ring's solute (its stick phase)"},
    )
    coords = {
        "parameter": (p, np.array(names), {"long_name": "parameter"}),
        "ring": (r, np.arange(n), {"long_name": "measured ring, 0 the outermost"}),
        "model_ring": (m, np.arange(table.sizes["ring"]), {"long_name": "ring of the fitted model, 0 the outermost"}),
    }
    if chi2_grid is not None:
        tr, ck, values, floor, profile = chi2_grid
        data_vars["chi2_surface"] = (
            ("surface_theta_r", "surface_c_k_ev"),
            values,
            {
                "units": "1",
                "long_name": "chi2 over theta_R and C k_ev"
                + (", alpha at its best fit" if len(pars) > 2 else "")
                + (", R0 profiled" if problem.fit_scale else ""),
            },
        )
        data_vars["profile_c_k_ev"] = (
            ("surface_theta_r",),
            floor,
            {"units": "1", "long_name": "C k_ev minimising chi2 at each theta_R (the valley's floor)"},
        )
        data_vars["profile_chi2"] = (
            ("surface_theta_r",),
            profile,
            {"units": "1", "long_name": "profile chi2 of theta_R (minimised over the other parameters)"},
        )
        coords["surface_theta_r"] = (("surface_theta_r",), tr, {"units": "rad", "long_name": "theta_R"})
        coords["surface_c_k_ev"] = (("surface_c_k_ev",), ck, {"units": "1", "long_name": "C k_ev"})
    attrs = {
        **provenance_attrs(MODEL_NAME, FIT_TITLE, best_scene, RECORDED_PACKAGES),
        **problem.numerics.as_attrs(),
        **outcome_attrs(Outcome(run.attrs["outcome"]), run.attrs["outcome_message"]),
        "fit_parameters": " ".join(par.name for par in pars),
        "interval_method": INTERVAL_METHOD,
        "interval_method_reason": INTERVAL_REASON,
        "confidence_level": level,
        "delta_chi2": delta,
        "chi2_min": chi2_min,
        "degrees_of_freedom": dof,
        "goodness_of_fit_p": p_value,
        "model_runs": problem.runs,
        "ring_position": problem.position,
        "sigma_source": info["sigma_source"],
        "R0_source": info["r0_source"],
        "radius_input_units": info["units"],
        "alpha_setting": info["alpha_label"],
        "resolution": math.nan if problem.resolution is None else problem.resolution / s,
        "pinned_delta_chi2": info["pinned_delta"],
        "identifiability": message,
        "drying_time": float(run.attrs["drying_time"]),
    }
    # indexed coordinates (ds.sel(parameter="theta_r")): the public constructor, not make_dataset
    return xr.Dataset(
        {k: xr.Variable(*v) for k, v in data_vars.items()},
        coords={k: xr.Variable(*v) for k, v in coords.items()},
        attrs=attrs,
    )
