"""The paper's analytic results as functions of a scene (lengths in units of R0).

All of them rest on the same step: Eq. 9 rewritten for the contact angle (Eq. 16),

    (1 + k_cl) tau_re dtheta/dt = -k_ev (1 + 4 k_cl) V0 / (pi R0 R^2)
                                  + V0^(1/3) theta^2 (theta_e^2 - theta^2) / (2 C theta_e^3 R),

whose slip-state (k_cl = 0) zero is the curve R = g(theta) (Eq. 19).

Each formula is written once, as a compiled function of the scene's fields (`critical_k_ev_of`,
`innermost_ring_radius_of`, `alpha_pinning_threshold_of`, ...): the functions of a scene
call them, and so does the compiled sweep (`reduced.sweeps`), which therefore gives the
same bits.
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from .contract import Scene, check_radii, check_range
from .kernel import kernel_jit

_SQRT_2PI = math.sqrt(2.0 * math.pi)
_SQRT_2 = math.sqrt(2.0)


#: alpha / alpha* below which the first stick phase creeps inwards further than one ring
#: spacing (Eq. 15): the simulated threshold of `comparisons.reduced_methods`
#: (`simulated_alpha_threshold`) is 1.53, 1.45 and 1.53 times Eq. 16's alpha* at
#: (k_ev, theta_R) = (1e-5, 0.2), (1e-6, 0.3) and (3.7e-7, 0.2), theta_e = theta_0 = 0.4
CREEP_FACTOR = 1.5


def check_tolerance(tolerance, name: str = "tolerance") -> float:
    """`tolerance` as a float, or a ValueError naming `name`, its value and the range (0, 1).

    A relative tolerance of 0 or below would make a search run for ever; 1 or more asks
    for no digit at all.
    """
    return check_range(name, tolerance, 0.0, 1.0, low_open=True, high_open=True)


def _scene(scene) -> Scene:
    if not isinstance(scene, Scene):
        raise TypeError(f"scene={scene!r} must be a reduced.Scene")
    return scene


def _angle(scene: Scene, theta) -> np.ndarray:
    """`theta` as a float array, or a ValueError unless it lies in [0, theta_e]."""
    _scene(scene)
    theta = np.asarray(theta, dtype=float)
    if theta.size and not (np.all(np.isfinite(theta)) and theta.min() >= 0.0 and theta.max() <= scene.theta_e):
        raise ValueError(f"theta={theta!r} must lie in [0, theta_e={scene.theta_e:g}] (rad)")
    return theta


def ring_spacing(scene: Scene, r):
    """Inter-ring spacing Delta L at ring radius r (Eq. 15): r (1 - (theta_R/theta_e)^(1/3)).

    Assumes the line jumps from theta_R to theta_e at fixed volume (slow evaporation).
    `r` (R0) must be finite and >= 0.
    """
    _scene(scene)
    return check_radii(r, "r") * (1.0 - (scene.theta_r / scene.theta_e) ** (1.0 / 3.0))


@kernel_jit
def g_prefactor_of(theta_0, theta_e, k_ev, C):
    """2 C theta_e^3 V0^(2/3) k_ev / (pi R0), the factor of Eq. 19, in units of R0 (V0/R0^3 = pi theta_0/4)."""
    return 2.0 * C * theta_e**3 * (math.pi * theta_0 / 4.0) ** (2.0 / 3.0) * k_ev / math.pi


@kernel_jit
def g_of(prefactor, theta, theta_e):
    """Eq. 19 at one angle: prefactor / (theta^2 (theta_e^2 - theta^2)); inf at 0 and theta_e."""
    return prefactor / (theta * theta * (theta_e * theta_e - theta * theta))


@kernel_jit
def _g_array(prefactor, theta, theta_e):
    out = np.empty(theta.size)
    for i in range(theta.size):
        out[i] = g_of(prefactor, theta[i], theta_e)
    return out


@kernel_jit
def critical_k_ev_of(theta_0, theta_e, theta_r, C):
    """`critical_k_ev` (Eq. 17) from the fields themselves."""
    tr2 = theta_r * theta_r
    return tr2 * (theta_e * theta_e - tr2) / (C * (theta_0 / _SQRT_2PI) ** (2.0 / 3.0) * theta_e**3)


@kernel_jit
def multiring_possible_of(theta_0, theta_e, theta_r, k_ev, C):
    """`multiring_possible` (Eq. 17) from the fields themselves."""
    return 0.0 < theta_r < theta_e and k_ev <= critical_k_ev_of(theta_0, theta_e, theta_r, C)


@kernel_jit
def innermost_ring_radius_of(theta_0, theta_e, theta_r, k_ev, C):
    """`innermost_ring_radius` (Eqs. 20, 21) from the fields themselves."""
    if not multiring_possible_of(theta_0, theta_e, theta_r, k_ev, C):
        return math.nan
    if theta_r > theta_e / _SQRT_2:
        return g_of(g_prefactor_of(theta_0, theta_e, k_ev, C), theta_r, theta_e)
    return 8.0 * C * (math.pi * theta_0 / 4.0) ** (2.0 / 3.0) * k_ev / (math.pi * theta_e)


@kernel_jit
def alpha_pinning_threshold_at(theta_0, theta_e, k_ev, C, theta):
    """`alpha_pinning_threshold` at the angle theta, from the fields themselves (Eq. 16)."""
    threshold = (1.0 / g_of(g_prefactor_of(theta_0, theta_e, k_ev, C), theta, theta_e) - 1.0) / 4.0
    return threshold if threshold > 0.0 else 0.0


@kernel_jit
def alpha_pinning_threshold_of(theta_0, theta_e, theta_r, k_ev, C):
    """`alpha_pinning_threshold` at the worst angle of a stick phase, from the fields themselves."""
    theta_c = theta_e / _SQRT_2
    return alpha_pinning_threshold_at(theta_0, theta_e, k_ev, C, theta_c if theta_r < theta_c else theta_r)


@kernel_jit
def line_creeps_of(stick_friction, threshold):
    """Whether a stick friction (NaN for a law without a stick state) is below `CREEP_FACTOR` x the threshold."""
    return stick_friction < CREEP_FACTOR * threshold


def g(scene: Scene, theta):
    """The slip-state boundary R = g(theta) where dtheta/dt = 0 (Eq. 19), in units of R0.

    Above it (R > g) a slipping line's angle grows, so the line pins again; below it the
    angle keeps falling. Infinite at theta = 0 and theta = theta_e; `theta` must lie in
    [0, theta_e].
    """
    theta = _angle(scene, theta)
    prefactor = g_prefactor_of(scene.theta_0, scene.theta_e, scene.k_ev, scene.C)
    if theta.ndim == 0:
        return np.float64(g_of(prefactor, float(theta), scene.theta_e))
    return _g_array(prefactor, theta.ravel(), scene.theta_e).reshape(theta.shape)


def critical_k_ev(scene: Scene) -> float:
    """The largest k_ev that still forms a second ring (Eq. 17 with equality).

    theta_R^2 (theta_e^2 - theta_R^2) = C (theta_0/sqrt(2 pi))^(2/3) theta_e^3 k_ev, from
    dtheta/dt >= 0 at the first depinning (R = R0, theta = theta_R, k_cl = 0). Zero for
    theta_R = 0 and theta_R = theta_e, which never form a second ring.
    """
    _scene(scene)
    return critical_k_ev_of(scene.theta_0, scene.theta_e, scene.theta_r, scene.C)


def multiring_possible(scene: Scene) -> bool:
    """Eq. 17: whether the line pins again after its first depinning (multi-ring)."""
    _scene(scene)
    return multiring_possible_of(scene.theta_0, scene.theta_e, scene.theta_r, scene.k_ev, scene.C)


def innermost_ring_radius(scene: Scene) -> float:
    """R_S, the radius where rings end and the solid circle begins (Eqs. 20, 21).

    For theta_R > theta_c the state leaves the oscillatory region through the corner
    (theta_R, g(theta_R)): R_S = g(theta_R) (Eq. 20). For theta_R <= theta_c the estimate is
    the minimum of g, R_S ~ g(theta_c) = 8 C V0^(2/3) k_ev / (pi R0 theta_e) (Eq. 21).
    NaN where Eq. 17 forbids a second ring.
    """
    _scene(scene)
    return innermost_ring_radius_of(scene.theta_0, scene.theta_e, scene.theta_r, scene.k_ev, scene.C)


def alpha_pinning_threshold(scene: Scene, theta=None) -> float:
    """Smallest alpha for which the stick state keeps dtheta/dt < 0 at R = R0 (from Eq. 16).

    In stick, dtheta/dt < 0 needs (1 + 4 alpha) k_ev V0/(pi R0^3) > V0^(1/3) theta^2
    (theta_e^2 - theta^2) / (2 C theta_e^3 R0), i.e. 1 + 4 alpha > R0 / g(theta). Below this
    the "stuck" line creeps and the rings smear out. `theta` defaults to the worst angle
    passed during a stick phase (theta_c if theta_R < theta_c, else theta_R).
    """
    _scene(scene)
    if theta is None:
        return alpha_pinning_threshold_of(scene.theta_0, scene.theta_e, scene.theta_r, scene.k_ev, scene.C)
    theta = float(_angle(scene, theta))
    return alpha_pinning_threshold_at(scene.theta_0, scene.theta_e, scene.k_ev, scene.C, theta)


class CreepWarning(UserWarning):
    """The stick friction alpha is too small to pin the line: the "stuck" line creeps.

    Below `CREEP_FACTOR` times the Eq. 16 threshold the first ring smears over more than a
    ring spacing, and the rings are not the sharp lines of a pinned contact line.
    """


def line_creeps(scene: Scene) -> bool:
    """Whether the scene's stick friction is below the pinning threshold (with `CREEP_FACTOR`)."""
    _scene(scene)
    return line_creeps_of(scene.friction_law.stick_friction(scene.alpha), alpha_pinning_threshold(scene))


def creep_message(scene: Scene) -> str:
    """One sentence saying that, and how far, the scene's stick friction is below the threshold."""
    needed = CREEP_FACTOR * alpha_pinning_threshold(scene)
    return (
        f"alpha={scene.alpha:g} is below the pinning threshold {needed:.3g} (1.5 x Eq. 16) at k_ev={scene.k_ev:.3g}:"
        " the 'stuck' line creeps and the rings smear; give alpha=inf for a truly pinned line"
    )


def warn_if_creeping(scene: Scene, stacklevel: int = 3) -> bool:
    """Warn (`CreepWarning`) if the scene's line creeps in stick; return whether it does."""
    creeps = line_creeps(scene)
    if creeps:
        warnings.warn(creep_message(scene), CreepWarning, stacklevel=stacklevel)
    return creeps


def predictions(scene: Scene) -> dict:
    """All analytic predictions for a scene, by name."""
    _scene(scene)
    return {
        "ring_spacing_at_R0": float(ring_spacing(scene, 1.0)),
        "critical_k_ev": critical_k_ev(scene),
        "multiring_possible": multiring_possible(scene),
        "theta_c": scene.theta_c,
        "g_at_theta_r": float(g(scene, scene.theta_r)),
        "innermost_ring_radius": innermost_ring_radius(scene),
        "alpha_pinning_threshold": alpha_pinning_threshold(scene),
        "line_creeps": line_creeps(scene),
    }
