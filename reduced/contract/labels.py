"""The scene's symbols as figures print them (matplotlib mathtext), shared by every model's figures."""

from __future__ import annotations

from .fields import SCENE_FIELDS

#: the scene fields with the paper's symbols, in the order a title lists them
SCENE_SYMBOLS = {name: field.symbol for name, field in SCENE_FIELDS.items() if field.symbol}


def scene_title(attrs) -> str:
    """'theta_0 = 0.4, ..., alpha = 100' in symbols, from a result's ``scene_*`` attributes."""
    return ", ".join(f"{symbol} = {attrs['scene_' + name]:g}" for name, symbol in SCENE_SYMBOLS.items())
