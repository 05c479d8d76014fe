"""Validation of user input: one helper per kind of value, one wording for every error.

Every scene, numerics object and entry point of the project validates through these, so a
bad value is always reported as ``name=value`` with the allowed range.
"""

from __future__ import annotations

import math
import numbers

import numpy as np


def check_range(
    name: str,
    value,
    low: float = -math.inf,
    high: float = math.inf,
    *,
    low_open: bool = False,
    high_open: bool = False,
    allow_inf: bool = False,
) -> float:
    """Return `value` as a float, or raise a ValueError naming `name`, the value and the range."""
    left = "(" if low_open else "["
    right = ")" if high_open or (high == math.inf and not allow_inf) else "]"
    allowed = f"{left}{low:g}, {high:g}{right}"
    if isinstance(value, bool) or not isinstance(value, numbers.Real):  # no strings, arrays, complex
        raise ValueError(f"{name}={value!r} must be a number in {allowed}")
    number = float(value)
    if math.isnan(number):
        raise ValueError(f"{name}={value!r} is NaN; allowed range is {allowed}")
    if math.isinf(number) and not (allow_inf and number == high == math.inf):
        raise ValueError(f"{name}={value!r} is not finite; allowed range is {allowed}")
    too_low = number <= low if low_open else number < low
    too_high = number >= high if high_open else number > high
    if too_low or too_high:
        raise ValueError(f"{name}={value!r} is outside the allowed range {allowed}")
    return number


def check_integer(name: str, value, low: int = -(2**62), high: int = 2**62) -> int:
    """Return `value` as an int, or raise a ValueError naming `name`, the value and the range."""
    allowed = f"[{low}, {high}]"
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ValueError(f"{name}={value!r} must be an integer in {allowed}")
    if not math.isfinite(value) or int(value) != value:
        raise ValueError(f"{name}={value!r} must be an integer in {allowed}")
    if not low <= value <= high:
        raise ValueError(f"{name}={value!r} is outside the allowed range {allowed}")
    return int(value)


def check_choice(name: str, value, choices: tuple) -> str:
    """Return `value` if it is one of `choices`, else raise a ValueError naming them."""
    if not isinstance(value, str) or value not in choices:
        raise ValueError(f"{name}={value!r} must be one of {choices}")
    return value


def check_radii(radii, name: str = "radii") -> np.ndarray:
    """`radii` as a float array, or a ValueError if any is negative, infinite or NaN."""
    radii = np.asarray(radii, dtype=float)
    if radii.size and not (np.isfinite(radii.max()) and radii.min() >= 0):  # NaN fails too
        raise ValueError(f"{name} must be finite and >= 0 (in units of R0)")
    return radii
