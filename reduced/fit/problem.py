"""The likelihood of the fit: what is searched, and chi2 of a point of the search.

    chi2(p) = sum_i ((r_i - s m_i(p)) / sigma_i)^2 (+ a resolution penalty),

with m_i(p) the model's i-th ring from the outside (`model_rings`) and s the scale: 1 when
R0 is known, the closed-form best scale when it is fitted.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..contract import DEFAULT_C, Scene
from .inputs import FitSettings, Measurement
from .rings import model_rings

#: where the parameter search stops: C k_ev below this gives the slow-evaporation rings of Eq. 15
C_K_EV_FLOOR = 1e-8
#: log10 alpha searched when alpha is fitted; above 1e8 a line is pinned for every C k_ev searched
LOG10_ALPHA_RANGE = (-1.0, 8.0)
#: integrator steps of one run of the fit (a typical run takes 100-300)
MAX_FIT_STEPS = 3000


def c_k_ev_ceiling(theta_0: float, theta_e: float) -> float:
    """The largest C k_ev with a second ring at any theta_R (Eq. 17 at theta_R = theta_c)."""
    return theta_e / (4.0 * (theta_0 / math.sqrt(2.0 * math.pi)) ** (2.0 / 3.0))


@dataclasses.dataclass(frozen=True)
class Parameter:
    """One fitted parameter: its name in the Dataset and how the optimiser moves it."""

    name: str
    internal: str  # what the optimiser moves: "value" or "log10"
    low: float  # search range, internal coordinate
    high: float
    step: float  # a typical scale, internal coordinate: the optimiser's x_scale and the profile walk's fallback step
    units: str
    long_name: str

    def value(self, x: float) -> float:
        return 10.0**x if self.internal == "log10" else x


def fit_parameters(theta_0: float, theta_e: float, fit_alpha: bool) -> list[Parameter]:
    """theta_R, log10 C k_ev and (when fitted) log10 alpha, with their search ranges."""
    parameters = [
        Parameter("theta_r", "value", 1e-3 * theta_0, (1.0 - 1e-3) * theta_0, 0.02 * theta_e, "rad", "receding angle"),
        Parameter(
            "c_k_ev",
            "log10",
            math.log10(C_K_EV_FLOOR),
            math.log10(2.0 * c_k_ev_ceiling(theta_0, theta_e)),
            0.25,
            "1",
            "C k_ev, the product the rings determine",
        ),
    ]
    if fit_alpha:
        parameters.append(Parameter("alpha", "log10", *LOG10_ALPHA_RANGE, 0.5, "1", "stick friction alpha"))
    return parameters


def bounds(parameters) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper ends of the search, internal coordinates."""
    return np.array([p.low for p in parameters]), np.array([p.high for p in parameters])


class Problem:
    """The measured rings, the fixed part of the scene and a counted, cached model.

    Parameters
    ----------
    radii, sigma : numpy.ndarray
        The measured rings, outermost first, and their uncertainties, in working units
        (R0, or the input's unit when R0 is fitted).
    base : Scene
        The given part of the scene; the fitted parameters replace its fields.
    numerics : Numerics
        The caller's numerics; the fit's runs cap its events and steps (`fit_numerics`).
    position : {"centroid", "pin"}
    fit_scale : bool
        Whether R0 is unknown (then profiled in closed form).
    resolution : float or None
        The smallest resolved ring spacing (working units).
    parameters : list of Parameter
    k_ev_given : bool
        Whether C k_ev is carried by C (k_ev given) or by k_ev (C given or assumed).
    """

    def __init__(self, radii, sigma, base, numerics, position, fit_scale, resolution, parameters, k_ev_given):
        self.radii = radii
        self.sigma = sigma
        self.base = base
        self.numerics = numerics
        # the measured rings, one more (the resolution check) and a margin: see model_rings
        self.fit_numerics = numerics.replace(
            max_events=min(numerics.max_events, 2 * radii.size + 8),
            # a stiff creeping line (small alpha and C k_ev) costs 1e4 steps a run; past this
            # many the run counts as failed and the search stops there (see profile.walk)
            max_steps=min(numerics.max_steps, MAX_FIT_STEPS),
            throw=False,
        )
        self.position = position
        self.fit_scale = fit_scale
        self.resolution = resolution
        self.parameters = parameters
        self.k_ev_given = k_ev_given
        self.runs = 0
        self._cache: dict = {}

    def scene(self, x) -> Scene:
        """The scene at a point x of the search (internal coordinates)."""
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
        """`model_rings` at x for the measured rings and one more, run once per point."""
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
        """(measured - s model) / sigma per ring, and the resolution penalty last (0 without)."""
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


def make_problem(measured: Measurement, settings: FitSettings) -> Problem:
    """The problem of a checked measurement and settings; the search starts at theta_R = theta_0 / 2."""
    base = Scene(
        theta_0=settings.theta_0,
        theta_e=settings.theta_e,
        theta_r=0.5 * settings.theta_0,
        k_ev=1e-3 if settings.k_ev is None else settings.k_ev,
        C=DEFAULT_C if settings.C is None else settings.C,
        alpha=100.0 if settings.fit_alpha else settings.alpha,
        friction=settings.friction,
    )
    return Problem(
        measured.radii,
        measured.sigma,
        base,
        settings.numerics,
        settings.ring_position,
        measured.fit_scale,
        measured.resolution,
        fit_parameters(settings.theta_0, settings.theta_e, settings.fit_alpha),
        k_ev_given=settings.k_ev is not None,
    )
