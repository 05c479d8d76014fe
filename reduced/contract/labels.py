"""The scene's symbols as figures print them (matplotlib mathtext), shared by every model's figures."""

from __future__ import annotations

#: the scene fields with the paper's symbols, in the order a title lists them
SCENE_SYMBOLS = {
    "theta_0": r"$\theta_0$",
    "theta_e": r"$\theta_e$",
    "theta_r": r"$\theta_R$",
    "k_ev": r"$k_\mathrm{ev}$",
    "C": "$C$",
    "alpha": r"$\alpha$",
}


def scene_title(attrs) -> str:
    """'theta_0 = 0.4, ..., alpha = 100' in symbols, from a result's ``scene_*`` attributes."""
    return ", ".join(f"{symbol} = {attrs['scene_' + name]:g}" for name, symbol in SCENE_SYMBOLS.items())
