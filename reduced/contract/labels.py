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


def figure_units(attrs, units: str) -> tuple[bool, dict, dict]:
    """The units of a result's figure: whether SI, the factors from the paper's units, and the axis labels.

    `units` "paper" draws R/R0, t/tau_ev and radians; "si" (for a drop's run, which records
    its scales ``scale_*``) lengths in mm or um, times in s or min and angles in degrees
    (`si_scales`). The labels, by quantity: t, R, theta, r, h (film height), mu (deposit
    density), x and y (a top view).
    """
    if units not in ("paper", "si"):
        raise ValueError(f"units={units!r} must be 'paper' or 'si'")
    si = units == "si"
    if si and "scale_R0_m" not in attrs:
        raise ValueError("units='si' needs a drop's run (its scales scale_R0_m, scale_tau_ev_s in the attributes)")
    if not si:
        return si, {"R": 1.0, "t": 1.0, "theta": 1.0}, {
            "t": r"time $t/\tau_\mathrm{ev}$",
            "R": r"contact radius $R/R_0$",
            "theta": r"contact angle $\theta$ (rad)",
            "r": r"radius $r/R_0$",
            "h": r"film height $h/R_0$",
            "mu": r"deposit density $\mu$ (solute mass / $R_0^2$)",
            "x": r"$x/R_0$",
            "y": r"$y/R_0$",
        }  # fmt: skip
    k = si_scales(attrs)
    length = f"({k['length']})"
    return si, k, {
        "t": f"time $t$ ({k['time']})",
        "R": f"contact radius $R$ {length}",
        "theta": r"contact angle $\theta$ (deg)",
        "r": f"radius $r$ {length}",
        "h": f"film height $h$ {length}",
        "mu": f"deposit density $\\mu$ (solute fraction / {k['length']}$^2$)",
        "x": f"$x$ {length}",
        "y": f"$y$ {length}",
    }  # fmt: skip


def r_s_label(rings, attrs, si: bool, model: str = "") -> str:
    """The legend's R_S of a ring table: in R0, or in SI (below the particle size said as such).

    `model` names whose R_S it is ("thin film's "), or "" for the figure's own model.
    """
    r_s = float(rings["innermost_ring_radius"])
    if not si:
        return f"{model}$R_S$ = {r_s:.4g} $R_0$"
    if rings.attrs.get("innermost_ring_below_particle_size"):
        return f"{model}$R_S$ below the particle size ({format_length(float(rings.attrs['particle_size_m']))})"
    return f"{model}$R_S$ = {format_length(r_s * float(attrs['scale_R0_m']))}"
