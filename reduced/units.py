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


def to_si(name: str, value, kind: str, *, need_units: bool = False) -> float:
    """`value` in the SI unit of `kind`, or a ValueError naming `name`, the value and what is expected.

    A plain number is taken to be in SI units already, unless `need_units` (the command
    line: "--radius 1" would be ambiguous); a dimensionless angle needs no units.
    """
    dimension, unit, example = KINDS[kind]
    expected = f"{kind.replace('_', ' ')} such as {example}"
    if isinstance(value, numbers.Real) and not isinstance(value, bool):
        if need_units and dimension:
            raise ValueError(f"{name}={value!r} has no units; give a {expected}")
        number = float(value)
    elif isinstance(value, str) or hasattr(value, "dimensionality"):
        ureg = registry()
        try:
            quantity = ureg.Quantity(value) if isinstance(value, str) else value
        except Exception:  # noqa: BLE001 - pint raises several kinds for text it cannot read
            raise ValueError(f"{name}={value!r} is not a quantity pint can read; give a {expected}") from None
        if not hasattr(quantity, "dimensionality"):  # pint returns plain numbers for "0.4"
            quantity = ureg.Quantity(float(quantity))
        if quantity.dimensionality != ureg.Quantity(1, unit).dimensionality:
            got = str(quantity.dimensionality) if str(quantity.dimensionality) != "dimensionless" else "no units"
            raise ValueError(f"{name}={value!r} has {got}; give a {expected}")
        if dimension == "" and quantity.units != ureg.radian and not quantity.unitless:
            quantity = quantity.to("radian")
        number = float(quantity.to(unit).magnitude)
    else:
        raise ValueError(f"{name}={value!r} must be a number (SI units) or a quantity such as {example}")
    if math.isnan(number):
        raise ValueError(f"{name}={value!r} is NaN; give a {expected}")
    return number


def format_length(metres: float) -> str:
    """A length in the unit a person would read it in: mm, um or nm."""
    if not math.isfinite(metres):
        return "none"
    for unit, scale in (("m", 1.0), ("mm", 1e-3), ("um", 1e-6), ("nm", 1e-9)):
        if abs(metres) >= scale or unit == "nm":
            return f"{metres / scale:.4g} {unit}"
    return f"{metres:.3g} m"  # pragma: no cover


def format_time(seconds: float) -> str:
    """A time in s, or in min or h when long."""
    if not math.isfinite(seconds):
        return "none"
    if seconds >= 7200:
        return f"{seconds / 3600:.4g} h"
    if seconds >= 120:
        return f"{seconds / 60:.4g} min"
    return f"{seconds:.4g} s"
