"""What a person reads about each scene field: its units, long name, symbol and help text, in one table.

Results (a sweep's axes), figure titles and the command line's options all take their words
from `SCENE_FIELDS`; the allowed ranges themselves are checked by `Scene` (its
``__post_init__``), whose errors name the same ranges.
"""

from __future__ import annotations

import dataclasses


@dataclasses.dataclass(frozen=True)
class FieldInfo:
    """The words of one scene field."""

    units: str
    long_name: str
    #: the paper's symbol in matplotlib mathtext ('' for a field figures do not title)
    symbol: str
    #: the command line's help: units and allowed range
    help: str


#: the scene fields, in `Scene`'s order
SCENE_FIELDS = {
    "theta_0": FieldInfo(
        "rad", "initial contact angle theta_0", r"$\theta_0$", "initial contact angle (rad), 0 < theta_0 <= theta_e"
    ),
    "theta_e": FieldInfo(
        "rad", "equilibrium contact angle theta_e", r"$\theta_e$", "equilibrium contact angle (rad), 0 < theta_e < 1"
    ),
    "theta_r": FieldInfo(
        "rad", "receding contact angle theta_R", r"$\theta_R$", "receding contact angle (rad), 0 <= theta_r <= theta_e"
    ),
    "k_ev": FieldInfo(
        "1",
        "evaporation rate k_ev = tau_re / tau_ev",
        r"$k_\mathrm{ev}$",
        "evaporation rate tau_re/tau_ev (dimensionless), > 0",
    ),
    "C": FieldInfo(
        "1",
        "friction logarithm C = ln(R / 2 epsilon) - 1",
        "$C$",
        "ln(R/2 epsilon) - 1 (dimensionless), > 0; the paper gives no value: 10 is an assumption",
    ),
    "alpha": FieldInfo(
        "1",
        "stick-state contact-line friction alpha",
        r"$\alpha$",
        "contact-line friction k_cl in stick (dimensionless), >= 0; 'inf' pins the line",
    ),
    "friction": FieldInfo(
        "",
        "contact-line friction rule",
        "",
        "'two-state' (Eq. 10, stick-slip) or 'constant' (k_cl = alpha throughout)",
    ),
}
