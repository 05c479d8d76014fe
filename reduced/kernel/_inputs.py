"""The kernel's input vectors: a scene's terms and friction weights, and the integrator's settings."""

from __future__ import annotations

import math

import numpy as np

from ..contract.scene import capillary_speed
from ._layout import (
    N_NUMERICS,
    N_PARAMS,
    P_ANGULAR,
    P_B,
    P_FREE_RATE,
    P_LOG_ANGLE_RATIO,
    P_LOG_THETA0,
    P_LOG_THETAR,
    P_SWITCHES,
    P_THETA0,
    P_THETAE2,
    P_W_CONSTANT,
    P_W_SLIP,
    P_W_STICK,
    Q_ACC_RTOL,
    Q_ATOL,
    Q_CYCLE_RESOLUTION,
    Q_MAX_EVENTS,
    Q_MAX_STEP,
    Q_MAX_STEPS,
    Q_RTOL,
    Q_SIGMA_END,
    kernel_jit,
)


@kernel_jit
def free_line_rate(b, theta_e, w_free):
    """How fast ln R of a freely moving line relaxes to its quasi-static value, per unit of ln V, at R = R0.

    The relaxation rate |d f_rho / d rho| = B w R theta^2 |11 theta^2 - 5 theta_e^2|
    (`_model.rho_jacobian`) of a line with friction weight w (slip, or constant friction)
    is largest over 0 <= theta <= theta_e at theta_e, the angle a fast line keeps: 6 B w
    theta_e^4 R. An explicit step is stable only below about 6 / rate: where the rate is
    large, the line slips at a nearly constant angle (a quasi-static, stiff problem).
    """
    return 6.0 * b * w_free * theta_e**4


@kernel_jit
def fill_parameters(p, theta_0, theta_e, theta_r, k_ev, C, w_slip, w_stick, w_constant, switches):
    """Fill the parameter vector ``p`` of one scene (the one definition; the compiled sweep calls it too).

    ``w_*`` are the friction law's weights w = 1 / (1 + k_cl) of each state
    (`reduced.contract.FrictionLaw.weights`), ``switches`` 1.0 if the line follows the
    stick-slip rule, else 0.0.
    """
    p[P_THETA0] = theta_0
    p[P_THETAE2] = theta_e * theta_e
    p[P_LOG_THETA0] = math.log(theta_0)
    p[P_LOG_THETAR] = math.log(theta_r) if theta_r > 0 else -math.inf
    p[P_B] = capillary_speed(theta_0, theta_e, k_ev, C) / theta_0
    p[P_W_SLIP] = w_slip
    p[P_W_STICK] = w_stick
    p[P_W_CONSTANT] = w_constant
    p[P_SWITCHES] = switches
    p[P_FREE_RATE] = free_line_rate(p[P_B], theta_e, w_slip if switches != 0.0 else w_constant)
    p[P_LOG_ANGLE_RATIO] = p[P_LOG_THETA0] - math.log(theta_e)
    p[P_ANGULAR] = 0.0
    return p


def friction_inputs(law, alpha: float) -> tuple[float, float, float, float]:
    """A friction law's weights of slip, stick and constant friction at alpha, and 1.0 if the line switches."""
    w_slip, w_stick, w_constant = law.weights(alpha)
    return w_slip, w_stick, w_constant, 1.0 if law.switches(alpha) else 0.0


def parameters(scene) -> np.ndarray:
    """The parameter vector of a `reduced.Scene`."""
    p = np.empty(N_PARAMS)
    return fill_parameters(
        p,
        scene.theta_0,
        scene.theta_e,
        scene.theta_r,
        scene.k_ev,
        scene.C,
        *friction_inputs(scene.friction_law, scene.alpha),
    )


def numerics_vector(numerics) -> np.ndarray:
    """The numerics vector of a `reduced.Numerics`."""
    q = np.empty(N_NUMERICS)
    q[Q_RTOL] = numerics.rtol
    q[Q_ATOL] = numerics.atol
    q[Q_MAX_STEP] = numerics.max_step
    q[Q_SIGMA_END] = -math.log(numerics.final_volume)
    q[Q_ACC_RTOL] = numerics.accumulation_rtol
    q[Q_MAX_STEPS] = numerics.max_steps
    q[Q_MAX_EVENTS] = numerics.max_events
    q[Q_CYCLE_RESOLUTION] = numerics.cycle_resolution
    return q
