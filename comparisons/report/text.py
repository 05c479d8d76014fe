"""Numbers as the report's sentences write them: short, with NaN and infinity spelled out."""

from __future__ import annotations

import math

import numpy as np


def fmt(x, spec=".3g") -> str:
    """`x` formatted by `spec`; NaN as "-", infinity as "inf"."""
    if isinstance(x, (float, np.floating)) and not math.isfinite(x):
        return "-" if math.isnan(x) else "inf"
    return format(x, spec)


def pct(x: float) -> str:
    """A fraction as a percentage with two significant digits ("1.3 %")."""
    return "-" if not math.isfinite(x) else f"{100 * x:.2g} %"


def sci(x: float) -> str:
    """A number in short scientific notation: 1e-08 -> "1e-8", 2.7e-03 -> "2.7e-3", 0.5 -> "0.5"."""
    if x == 0 or not math.isfinite(x) or 1e-2 <= abs(x) < 1e3:
        return f"{x:.2g}"
    mantissa, exponent = f"{x:.1e}".split("e")
    mantissa = mantissa.rstrip("0").rstrip(".")
    return f"{mantissa}e{int(exponent)}"


def span(values, form=sci) -> str:
    """The span of `values`: "0.1 to 0.9", or the one value."""
    values = sorted(float(v) for v in values)
    if not values:
        return "none"
    return form(values[0]) if len(values) == 1 else f"{form(values[0])} to {form(values[-1])}"


def times(ratio: float) -> str:
    """A speed ratio: "94 times", "2,346 times"."""
    return f"{ratio:,.0f} times" if ratio >= 10 else f"{ratio:.2g} times"
