"""The scene: the dimensionless physics of one drying drop, shared by every model.

Units throughout the project follow the paper: lengths in units of the initial contact
radius R0, volumes in units of the initial volume V0, times in units of the evaporation
time tau_ev = V0 / |dV/dt(0)|.
"""

from __future__ import annotations

import dataclasses
import math

import numba

from .attrs import dataclass_attrs
from .friction import FrictionLaw, friction_law, friction_laws
from .validation import check_range

#: the friction laws defined in `reduced.contract.friction` (more may be registered)
FRICTION_RULES = friction_laws()

#: The paper gives no value for C = ln(R / 2 epsilon) - 1; this default is an assumption
#: (R0 / epsilon ~ 1e5, a millimetre drop and a nanometre cut-off, gives C ~ 10).
DEFAULT_C = 10.0


@dataclasses.dataclass(frozen=True, kw_only=True)
class Scene:
    """Dimensionless parameters of a drying drop (Wu, Man & Doi, Eqs. 2, 3, 9, 10).

    Parameters
    ----------
    theta_0 : float
        Initial contact angle (rad), 0 < theta_0 <= theta_e. A drop that starts above its
        equilibrium angle would advance, and the two-state friction has no advancing angle.
    theta_e : float
        Equilibrium contact angle (rad), 0 < theta_e < 1 (the small-angle model).
    theta_r : float
        Receding contact angle (rad), 0 <= theta_r <= theta_e. theta_r = theta_e never pins
        (mountain). With theta_r = 0 the angle never reaches theta_R, so a line that truly
        sticks (alpha above the pinning threshold, `reduced.theory.line_creeps`) never
        depins: a coffee ring. A stick friction below the threshold lets the "stuck" line
        creep; it depins only if its angle stops falling (Eq. 10's second condition), which
        at theta_r = 0 it need not do: at alpha = 0.01, k_ev = 1e-6 the angle keeps falling
        to the end and the line creeps inwards without depinning (scipy's Radau agrees).
    k_ev : float
        Dimensionless evaporation rate tau_re / tau_ev with tau_re = eta V0^(1/3) /
        (gamma theta_e^3), k_ev > 0.
    C : float
        ln(R / 2 epsilon) - 1, the logarithmic factor of the hydrodynamic friction,
        C > 0. The paper leaves it open; the default 10 is an assumption.
    alpha : float
        Contact-line friction k_cl in the stick state, alpha >= 0; ``float("inf")`` is a
        truly pinned line.
    friction : str
        The name of the contact-line friction law (`reduced.contract.friction`):
        "two-state" is Eq. 10 (k_cl = alpha in stick, 0 in slip); "constant" keeps
        k_cl = alpha at all times (the earlier Man-Doi ring-to-mountain model).
    """

    theta_0: float = 0.4
    theta_e: float = 0.4
    theta_r: float = 0.2
    k_ev: float = 1e-3
    C: float = DEFAULT_C
    alpha: float = 100.0
    friction: str = "two-state"

    def __post_init__(self):
        set_ = object.__setattr__
        theta_e = check_range("theta_e", self.theta_e, 0.0, 1.0, low_open=True, high_open=True)
        set_(self, "theta_e", theta_e)
        theta_0 = check_range("theta_0", self.theta_0, 0.0, 1.0, low_open=True, high_open=True)
        if theta_0 > theta_e:
            raise ValueError(
                f"theta_0={self.theta_0!r} is outside the allowed range (0, theta_e={theta_e:g}]:"
                " a drop above its equilibrium angle advances, which the model does not describe"
            )
        set_(self, "theta_0", theta_0)
        set_(self, "theta_r", check_range("theta_r", self.theta_r, 0.0, theta_e))
        set_(self, "k_ev", check_range("k_ev", self.k_ev, 0.0, low_open=True))
        set_(self, "C", check_range("C", self.C, 0.0, low_open=True))
        set_(self, "alpha", friction_law(self.friction).check_alpha(self.alpha))
        # in-range extremes whose product under- or overflows (C = 5e-324, theta_e = 1e-108)
        product = self.C * self.theta_e**3 * self.k_ev
        if not 1e-300 < product < 1e300 or not self.theta_0 * self.theta_e**2 > 0:
            raise ValueError(
                f"C={self.C!r}, theta_e={self.theta_e!r}, k_ev={self.k_ev!r}: C theta_e^3 k_ev = {product!r} is"
                " outside (1e-300, 1e300), where the model's rates are not representable"
            )

    # derived quantities ------------------------------------------------------------------
    @property
    def volume_factor(self) -> float:
        """V0 / R0^3 = pi theta_0 / 4 (Eq. 2)."""
        return math.pi * self.theta_0 / 4.0

    @property
    def capillary_speed(self) -> float:
        """gamma tau_ev / (6 C eta R0): the factor of theta (theta^2 - theta_e^2) in Eq. 9.

        With tau_re = eta V0^(1/3) / (gamma theta_e^3) this is
        (V0/R0^3)^(1/3) / (6 C theta_e^3 k_ev).
        """
        return capillary_speed(self.theta_0, self.theta_e, self.k_ev, self.C)

    @property
    def friction_law(self) -> FrictionLaw:
        """The contact-line friction law named by `friction`."""
        return friction_law(self.friction)

    @property
    def theta_c(self) -> float:
        """The angle at which g(theta) of Eq. 19 is smallest, theta_e / sqrt(2)."""
        return self.theta_e / math.sqrt(2.0)

    def replace(self, **changes) -> Scene:
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)

    def as_attrs(self, prefix: str = "scene_") -> dict:
        """The scene as netCDF-safe attributes (a new dict each call)."""
        return dataclass_attrs(self, prefix)

    @classmethod
    def from_attrs(cls, attrs, prefix: str = "scene_") -> Scene:
        """Rebuild the scene recorded in a result's attributes."""
        names = [f.name for f in dataclasses.fields(cls)]
        return cls(**{n: attrs[prefix + n] for n in names if prefix + n in attrs})


@numba.njit(cache=True, nogil=True, error_model="numpy")
def capillary_speed(theta_0, theta_e, k_ev, C):
    """`Scene.capillary_speed` from the fields: the one definition, which compiled code calls too."""
    volume_factor = math.pi * theta_0 / 4.0
    return volume_factor ** (1.0 / 3.0) / (6.0 * C * theta_e**3 * k_ev)
