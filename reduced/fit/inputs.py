"""The arguments of `fit_rings`, checked before any model run.

Two frozen records leave here: `FitSettings` (the given part of the scene and how to fit)
and `Measurement` (the rings in working units, with where sigma and R0 came from). Each
refused value raises a `ValueError` naming the argument, the value and what is allowed.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import xarray as xr

from ..contract import check_choice, check_integer, check_range, friction_law, friction_laws
from ..numerics import Numerics
from .rings import RING_POSITIONS

#: the radius uncertainty assumed when none is given (units of R0)
DEFAULT_SIGMA = 0.01
#: the uncertainties allowed (units of R0): below, chi2 overflows; above, no ring would be seen
SIGMA_RANGE = (1e-9, 1.0)
#: the smallest contact angle fitted (rad, 0.06 degrees): below it the search's ranges (fractions of theta_0) vanish
MIN_ANGLE = 1e-3
#: where the outermost ring may lie (units of R0): the model's outermost ring is the drop's edge, at R0
OUTER_RING_RANGE = (0.5, 1.5)


def _numbers(name: str, value) -> np.ndarray:
    """`value` as a float array; booleans and strings are refused (a TypeError naming `name`)."""
    if isinstance(value, (bool, np.bool_, str, bytes)):
        raise TypeError(f"{name}={value!r} must be a number or an array of numbers")
    array = np.asarray(value)
    if array.dtype.kind not in "iuf":
        raise TypeError(f"{name}={value!r} must be a number or an array of numbers, not of {array.dtype}")
    return array.astype(float)


@dataclasses.dataclass(frozen=True)
class FitSettings:
    """What is given of the scene, and how the fit is made and reported."""

    theta_e: float  # rad
    theta_0: float  # rad
    friction: str
    ring_position: str
    level: float  # confidence level of the intervals
    surface: int  # points per axis of the stored chi2 surface (0: none)
    numerics: Numerics
    C: float | None  # given, or None
    k_ev: float | None  # given, or None
    alpha: float | None  # given (inf: pinned), or None when fitted
    alpha_label: str  # "fit", "pinned" or the given value

    @property
    def fit_alpha(self) -> bool:
        return self.alpha is None


@dataclasses.dataclass(frozen=True, eq=False)
class Measurement:
    """The measured rings in working units: R0 when it is known, else the input's unit."""

    radii: np.ndarray
    sigma: np.ndarray
    resolution: float | None
    unit: float  # the working unit in the input's units (R0, or 1 when R0 is fitted)
    fit_scale: bool  # R0 unknown: fitted as a scale
    units: str  # the name of the input's unit
    r0_source: str
    sigma_source: str


def read_radii(radii, sigma, R0):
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
    radii = _numbers("radii", radii)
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


def check_settings(*, theta_e, theta_0, friction, ring_position, level, surface, numerics, C, k_ev, alpha):
    """The scene's given fields and the fit's options, validated (see `fit_rings`)."""
    theta_e = check_range("theta_e", theta_e, MIN_ANGLE, 1.0, high_open=True)
    theta_0 = theta_e if theta_0 is None else check_range("theta_0", theta_0, MIN_ANGLE, theta_e)
    check_choice("friction", friction, friction_laws())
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
    alpha_fixed, alpha_label = parse_alpha(alpha)
    if not friction_law(friction).pinnable and alpha_fixed is not None and math.isinf(alpha_fixed):
        raise ValueError(f"alpha='pinned' needs a law that can pin the line; friction={friction!r} cannot be infinite")
    return FitSettings(
        theta_e=theta_e,
        theta_0=theta_0,
        friction=friction,
        ring_position=ring_position,
        level=level,
        surface=surface,
        numerics=numerics,
        C=C,
        k_ev=k_ev,
        alpha=alpha_fixed,
        alpha_label=alpha_label,
    )


def parse_alpha(alpha):
    """(fixed alpha or None when fitted, label)."""
    if isinstance(alpha, str):
        choice = check_choice("alpha", alpha, ("pinned", "fit"))
        return (math.inf, "pinned") if choice == "pinned" else (None, "fit")
    value = check_range("alpha", alpha, 0.0, allow_inf=True)
    return value, f"{value:g}"


def measure(radii, sigma, R0, units: str, resolution) -> Measurement:
    """The rings in working units, sigma and the resolution with them; the radii checked."""
    if isinstance(R0, str):
        check_choice("R0", R0, ("fit",))
        # working unit: the outermost ring (so that neither tiny nor huge radii overflow chi2)
        unit, fit_scale, r0_source = float(radii[0]), True, "fitted (closed form, from the rings)"
        r0_guess = radii[0]
    elif R0 is None:
        unit, fit_scale, r0_source = 1.0, False, "radii given in units of R0"
        r0_guess = 1.0
    else:
        unit = check_range("R0", R0, 0.0, low_open=True)
        fit_scale, r0_source, r0_guess = False, "given", unit
    if not fit_scale:
        log_outer = math.log(radii[0]) - math.log(unit)  # no overflow for R0 = 5e-324 or 1e308
        if not math.log(OUTER_RING_RANGE[0]) <= log_outer <= math.log(OUTER_RING_RANGE[1]):
            outer = f"{math.exp(log_outer):.4g}" if abs(log_outer) < 700 else f"1e{log_outer / math.log(10):+.0f}"
            given = "radii are in units of R0" if R0 is None else f"R0={R0!r}"
            raise ValueError(
                f"{given} puts the outermost ring at radii[0]/R0 = {outer}; the model's outermost ring is the"
                f" drop's edge, at R0 (allowed {OUTER_RING_RANGE[0]:g} to {OUTER_RING_RANGE[1]:g}; is R0 right?)"
            )
    sigma_in, sigma_source = _sigma(sigma, radii, r0_guess)
    if resolution is not None:
        resolution = check_range("resolution", resolution, 0.0, low_open=True) / unit
    radii_w, sigma_w = radii / unit, sigma_in / unit
    low, high = SIGMA_RANGE
    if (sigma_w < low).any() or (sigma_w > high).any():
        raise ValueError(
            f"sigma={sigma!r} is {sigma_w.min():.3g} to {sigma_w.max():.3g} R0; allowed {low:g} to {high:g} R0"
            " (below, chi2 overflows; above, the rings would not be seen)"
        )
    check_radii(radii_w, sigma_w, r0_known=not fit_scale)
    return Measurement(
        radii=radii_w,
        sigma=sigma_w,
        resolution=resolution,
        unit=unit,
        fit_scale=fit_scale,
        units=units,
        r0_source=r0_source,
        sigma_source=sigma_source,
    )


def _sigma(sigma, radii: np.ndarray, r0_guess: float) -> tuple[np.ndarray, str]:
    """One uncertainty per ring (units of the radii), and where it came from."""
    if sigma is None:
        return np.full(radii.size, DEFAULT_SIGMA * r0_guess), f"assumed default ({DEFAULT_SIGMA:g} R0; none was given)"
    sigma_in = _numbers("sigma", sigma)
    if sigma_in.ndim == 0:
        sigma_in = np.full(radii.size, float(sigma_in))
    if sigma_in.shape != radii.shape:
        raise ValueError(f"sigma has {sigma_in.size} values for {radii.size} radii; give one or one per ring")
    if not np.isfinite(sigma_in).all() or (sigma_in <= 0).any():
        raise ValueError("sigma must be finite and > 0")
    return sigma_in, "given"


def check_radii(radii, sigma, r0_known: bool) -> None:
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
