"""Contact-line friction laws: the friction k_cl of the line in each of its states.

A law is one small object (like diffrax's step-size controllers, or py-pde's registered
solvers): its parameter, its validation, the friction it gives each contact-line state,
whether the line switches between states at all, and the name results record it under
(``scene_friction``). A `Scene` names its law (``friction="two-state"``) and carries its
parameter (``alpha``); every model asks the law, never the name:

- the reduced model's compiled kernel reads the law's friction weights
  w = 1 / (1 + k_cl), one per state (`FrictionLaw.weights`), from its parameter vector, so
  that one compiled kernel serves every law (a compiled callback per law would compile the
  whole kernel once per law);
- the thin film and the baselines ask `FrictionLaw.k_cl` of a state.

A law that switches uses Eq. 10's rule: the line sticks (state `STATE_STICK`) until its
angle falls to theta_R or would rise, then slips (`STATE_SLIP`) until its angle stops
rising. A law that does not switch keeps the line in `STATE_CONSTANT`. Adding a law is a
subclass with a ``name``; the state machine knows no law by name.
"""

from __future__ import annotations

import math
from typing import ClassVar

from .validation import check_choice, check_range

#: the contact line's states, as results code them (``state``): slipping, stuck, and a
#: line under a law that never switches
STATE_SLIP = 0
STATE_STICK = 1
STATE_CONSTANT = 2

_LAWS: dict[str, FrictionLaw] = {}


class FrictionLaw:
    """The friction k_cl of the contact line in each state, as a function of the scene's alpha.

    Subclasses set `name` (by ``class MyLaw(FrictionLaw, name="my-law")``, which registers
    them), `description` and `pinnable`, and define `k_cl`; `switches` says whether the line
    follows Eq. 10's stick-slip rule or stays in `STATE_CONSTANT`.
    """

    name: ClassVar[str]
    #: one sentence for results and help texts
    description: ClassVar[str] = ""
    #: whether alpha = inf (a truly pinned line) is allowed
    pinnable: ClassVar[bool] = False
    #: whether the law has a stick state, whose friction may be too small to pin the line
    #: (`reduced.theory.line_creeps`)
    sticks: ClassVar[bool] = False

    def __init_subclass__(cls, *, name: str, **kwargs):
        super().__init_subclass__(**kwargs)
        cls.name = name
        _LAWS[name] = cls()

    def check_alpha(self, alpha) -> float:
        """alpha as a float, or a `ValueError` naming it and its allowed range."""
        return check_range("alpha", alpha, 0.0, allow_inf=self.pinnable)

    def switches(self, alpha: float) -> bool:
        """Whether the line switches between stick and slip (Eq. 10) at this alpha."""
        return False

    def k_cl(self, state: int, alpha: float) -> float:
        """The contact-line friction in `state` (``STATE_*``); inf for a pinned line."""
        raise NotImplementedError

    def stick_friction(self, alpha: float) -> float:
        """k_cl of the stick state, NaN for a law without one (the input of the creep test)."""
        return self.k_cl(STATE_STICK, alpha) if self.sticks else math.nan

    def weights(self, alpha: float) -> tuple[float, float, float]:
        """w = 1 / (1 + k_cl) in slip, stick and constant friction (0 for a pinned line)."""
        return tuple(_weight(self.k_cl(state, alpha)) for state in (STATE_SLIP, STATE_STICK, STATE_CONSTANT))

    def __repr__(self) -> str:
        return f"friction_law({self.name!r})"


def _weight(k_cl: float) -> float:
    return 0.0 if math.isinf(k_cl) else 1.0 / (1.0 + k_cl)


class TwoStateFriction(FrictionLaw, name="two-state"):
    """Eq. 10: k_cl = alpha while the line sticks, 0 while it slips.

    At alpha = 0 stick and slip obey the same law (k_cl = 0), so the line never sticks;
    switching on the angle's turning points would only chatter (thousands of zero-friction
    "stick phases" at small k_ev), so the line is kept in `STATE_CONSTANT` with k_cl = 0.
    """

    description = "Eq. 10: k_cl = alpha in stick, 0 in slip"
    pinnable = True
    sticks = True

    def switches(self, alpha: float) -> bool:
        return alpha > 0.0

    def k_cl(self, state: int, alpha: float) -> float:
        return 0.0 if state == STATE_SLIP else alpha


class ConstantFriction(FrictionLaw, name="constant"):
    """k_cl = alpha at all times (the earlier Man-Doi ring-to-mountain model): the line never switches."""

    description = "k_cl = alpha at all times"

    def k_cl(self, state: int, alpha: float) -> float:
        return alpha


def friction_law(name: str) -> FrictionLaw:
    """The registered law called `name`, or a `ValueError` listing the laws."""
    check_choice("friction", name, tuple(_LAWS))
    return _LAWS[name]


def friction_laws() -> tuple[str, ...]:
    """The names of the registered laws, in the order they were defined."""
    return tuple(_LAWS)
