"""Physical quantities with units, read by pint: "1mm", "1 mPa*s", "72mN/m", "10min", "23deg".

Python callers may give plain numbers, which are taken to be in SI units; strings and pint
quantities are converted, and a quantity of the wrong kind ("5 kg" for a radius) is a
ValueError naming the field. pint is the units library of the scientific Python
ecosystem (xarray's pint-xarray builds on it); it is imported on first use only, since it
costs ~0.5 s of start-up that the dimensionless model never needs.
"""

from __future__ import annotations

import functools
import math
import numbers
import re

from .contract.labels import format_length  # noqa: F401 (re-exported: the contract formats lengths for every model)

#: what each kind of quantity is, in pint's dimensions, its SI unit and an example
KINDS = {
    "length": ("[length]", "m", "1mm"),
    "time": ("[time]", "s", "10min"),
    "viscosity": ("[mass] / [length] / [time]", "Pa*s", "1mPa.s"),
    "surface_tension": ("[mass] / [time] ** 2", "N/m", "72mN/m"),
    "volume_rate": ("[length] ** 3 / [time]", "m**3/s", "0.5nL/s"),
    "density": ("[mass] / [length] ** 3", "kg/m**3", "1000kg/m^3"),
    "angle": ("", "rad", "0.4 or 23deg"),
}


@functools.lru_cache(maxsize=1)
def registry():
    """The pint unit registry of the project (built once: ~0.2 s)."""
    import pint  # imported here: see the module docstring

    return pint.UnitRegistry()


#: text that starts with a number: a quantity must give one ("mm" alone is a unit, not a length)
_NUMBER_FIRST = re.compile(r"^\s*[+-]?(\d|\.\d|inf\b|nan\b)", re.IGNORECASE)


def _allowed(low: float, high: float, unit: str) -> str:
    unit = f" {unit}" if unit else ""
    return f"({low:g}, {high:g}]{unit}" if low == 0.0 else f"[{low:g}, {high:g}]{unit}"


def to_si(
    name: str, value, kind: str, *, need_units: bool = False, low: float | None = None, high: float | None = None
) -> float:
    """`value` in the SI unit of `kind`, or a ValueError naming `name`, the value and what is expected.

    A plain number is taken to be in SI units already, unless `need_units` (the command
    line: "--radius 1" would be ambiguous); a dimensionless angle needs no units. A bool is a
    TypeError; a string must start with its number ("mm" alone is refused). With `low` and
    `high` (in the SI unit), a value outside ``[low, high]`` (``(0, high]`` for ``low = 0``),
    also one that overflows in the conversion, is a ValueError that states the range.
    """
    dimension, unit, example = KINDS[kind]
    expected = f"{kind.replace('_', ' ')} such as {example}"
    expected = ("an " if expected[0] in "aeiou" else "a ") + expected
    if isinstance(value, bool) or isinstance(value, (bytes, bytearray)):
        raise TypeError(f"{name}={value!r} must be a number (SI units) or a quantity such as {example}")
    if isinstance(value, numbers.Real):
        if need_units and dimension:
            raise ValueError(f"{name}={value!r} has no units; give {expected}")
        number = float(value)
    elif isinstance(value, str) or hasattr(value, "dimensionality"):
        if isinstance(value, str) and not _NUMBER_FIRST.match(value):
            raise ValueError(f"{name}={value!r} has no number; give {expected}")
        number = _plain_number(value)
        if number is None:
            number = _convert(name, value, kind, expected)
        elif dimension:  # what pint would say of a number without units
            raise ValueError(f"{name}={value!r} has no units; give {expected}")
    else:
        raise TypeError(f"{name}={value!r} must be a number (SI units) or a quantity such as {example}")
    if math.isnan(number):
        raise ValueError(f"{name}={value!r} is NaN; give {expected}")
    if low is not None and high is not None:
        too_low = number <= low if low == 0.0 else number < low
        if too_low or not number <= high:  # an infinite number (an overflowed conversion) is above any range
            shown = f"{number:.4g} {unit}" if unit and not isinstance(value, numbers.Real) else None
            got = f" (= {shown})" if shown else ""
            raise ValueError(f"{name}={value!r}{got} is outside the allowed range {_allowed(low, high, unit)}")
    return number


def _plain_number(value) -> float | None:
    """The number a string without units holds ("0.4", "1e-3"), or None: read without pint,
    whose import and registry cost ~0.5-1 s that an angle given in radians should not wait for."""
    if not isinstance(value, str):
        return None
    try:
        return float(value)
    except ValueError:
        return None


def _convert(name: str, value, kind: str, expected: str) -> float:
    """A string or pint quantity in the SI unit of `kind` (an overflow gives inf, for the range check)."""
    dimension, unit, example = KINDS[kind]
    ureg = registry()
    try:
        quantity = ureg.Quantity(value) if isinstance(value, str) else value
    except Exception:  # noqa: BLE001 - pint raises several kinds for text it cannot read
        raise ValueError(f"{name}={value!r} is not a quantity pint can read; give {expected}") from None
    if not hasattr(quantity, "dimensionality"):  # pint returns plain numbers for "0.4"
        quantity = ureg.Quantity(float(quantity))
    if quantity.dimensionality != ureg.Quantity(1, unit).dimensionality:
        got = str(quantity.dimensionality) if str(quantity.dimensionality) != "dimensionless" else "no units"
        raise ValueError(f"{name}={value!r} has {got}; give {expected}")
    try:
        if dimension == "" and quantity.units != ureg.radian and not quantity.unitless:
            quantity = quantity.to("radian")
        return float(quantity.to(unit).magnitude)
    except OverflowError:
        return math.inf
    except (TypeError, ValueError) as exc:  # a magnitude that is not a real number ("1j m")
        raise ValueError(f"{name}={value!r} is not a real quantity ({exc}); give {expected}") from None


def to_fraction(name: str, value) -> float:
    """A fraction in [0, 1]: a number, or a string with "%" (or "wt%", a mass fraction: the caller
    decides what it is a fraction of)."""
    if isinstance(value, bool):
        raise TypeError(f"{name}={value!r} must be a fraction: a number in [0, 1] or a percentage such as 50%")
    if isinstance(value, str):
        text, scale = value.strip().lower().replace(" ", ""), 1.0
        for suffix in ("wt%", "vol%", "%"):
            if text.endswith(suffix):
                text, scale = text[: -len(suffix)], 0.01
                break
        try:
            number = float(text) * scale
        except ValueError:
            raise ValueError(f"{name}={value!r} is not a fraction; give a number in [0, 1] or e.g. 50%") from None
    elif isinstance(value, numbers.Real):
        number = float(value)
    else:
        raise TypeError(f"{name}={value!r} must be a fraction: a number in [0, 1] or a percentage such as 50%")
    if not 0.0 <= number <= 1.0:  # NaN fails too
        raise ValueError(f"{name}={value!r} is outside the allowed range [0, 1] (0 to 100 %)")
    return number


#: temperature units a person writes: the unit -> (scale, offset) to kelvin
_TEMPERATURE_UNITS = {
    "k": (1.0, 0.0),
    "c": (1.0, 273.15),
    "degc": (1.0, 273.15),
    "°c": (1.0, 273.15),
    "celsius": (1.0, 273.15),
    "f": (5.0 / 9.0, 273.15 - 32.0 * 5.0 / 9.0),
    "degf": (5.0 / 9.0, 273.15 - 32.0 * 5.0 / 9.0),
}
_TEMPERATURE = re.compile(r"^\s*(?P<number>[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?)\s*(?P<unit>[a-zA-Z°]+)\s*$")


def to_kelvin(name: str, value, *, need_units: bool = False) -> float:
    """A temperature in K: a number (K, unless `need_units`), or a string "25C", "25degC", "298.15K", "77F".

    pint reads "25C" as 25 coulomb and refuses arithmetic on degrees Celsius, so a
    temperature is read here; at or below absolute zero is a ValueError.
    """
    if isinstance(value, bool):
        raise TypeError(f"{name}={value!r} must be a temperature such as 25C or 298.15K")
    if isinstance(value, numbers.Real):
        if need_units:
            raise ValueError(f"{name}={value!r} has no units; give a temperature such as 25C or 298.15K")
        kelvin = float(value)
    elif isinstance(value, str):
        try:
            float(value)
        except ValueError:
            pass
        else:
            raise ValueError(f"{name}={value!r} has no units; give a temperature such as 25C or 298.15K")
        match = _TEMPERATURE.match(value)
        unit = match["unit"].lower() if match else ""
        if unit not in _TEMPERATURE_UNITS:
            raise ValueError(f"{name}={value!r} is not a temperature; give one such as 25C, 25degC or 298.15K")
        scale, offset = _TEMPERATURE_UNITS[unit]
        kelvin = float(match["number"]) * scale + offset
    else:
        raise TypeError(f"{name}={value!r} must be a temperature such as 25C or 298.15K")
    if not 0.0 < kelvin < 1e4:  # NaN fails too
        raise ValueError(f"{name}={value!r} is outside the allowed range (0, 1e4) K")
    return kelvin


def format_time(seconds: float) -> str:
    """A time in s, or in min or h when long."""
    if not math.isfinite(seconds):
        return "none"
    if seconds >= 7200:
        return f"{seconds / 3600:.4g} h"
    if seconds >= 120:
        return f"{seconds / 60:.4g} min"
    return f"{seconds:.4g} s"
