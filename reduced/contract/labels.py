"""The scene's symbols as figures print them (matplotlib mathtext), shared by every model's figures."""

from __future__ import annotations

import math

from .fields import SCENE_FIELDS

#: the scene fields with the paper's symbols, in the order a title lists them
SCENE_SYMBOLS = {name: field.symbol for name, field in SCENE_FIELDS.items() if field.symbol}


def scene_title(attrs) -> str:
    """'theta_0 = 0.4, ..., alpha = 100' in symbols, from a result's ``scene_*`` attributes."""
    return ", ".join(f"{symbol} = {attrs['scene_' + name]:g}" for name, symbol in SCENE_SYMBOLS.items())


def format_length(metres: float, digits: int = 4) -> str:
    """A length in the unit a person would read it in (m, mm, um or nm), to `digits` significant digits."""
    if not math.isfinite(metres):
        return "none"
    for unit, scale in (("m", 1.0), ("mm", 1e-3), ("um", 1e-6), ("nm", 1e-9)):
        if abs(metres) >= scale or unit == "nm":
            return f"{metres / scale:.{digits}g} {unit}"
    return f"{metres:.{digits}g} m"  # pragma: no cover


def si_scales(attrs) -> dict:
    """Units a person reads a drop's figure in, from a result's ``scale_*`` attributes: lengths in
    mm or um, times in s or min, angles in degrees (each unit's name and its factor from the
    paper's units)."""
    r0, tau = float(attrs["scale_R0_m"]), float(attrs["scale_tau_ev_s"])
    length, per_metre = ("mm", 1e3) if r0 >= 1e-3 else ("um", 1e6)
    time, per_second = ("min", 1 / 60) if tau >= 120 else ("s", 1.0)
    return {
        "length": length,
        "R": r0 * per_metre,
        "time": time,
        "t": tau * per_second,
        "angle": "deg",
        "theta": 180 / math.pi,
    }


def si_scene_title(attrs) -> str:
    """A drop's scene for a figure's title: R0 in mm or um, the angles in degrees, k_ev, C, alpha."""
    angles = ", ".join(
        f"{symbol} = {math.degrees(attrs[f'scene_{name}']):.3g} deg"
        for name, symbol in (("theta_0", r"$\theta_0$"), ("theta_e", r"$\theta_e$"), ("theta_r", r"$\theta_R$"))
    )
    return (
        f"$R_0$ = {format_length(float(attrs['scale_R0_m']))}, {angles},"
        f" $k_\\mathrm{{ev}}$ = {attrs['scene_k_ev']:.3g}, $C$ = {attrs['scene_C']:.3g},"
        f" $\\alpha$ = {attrs['scene_alpha']:g}"
    )
