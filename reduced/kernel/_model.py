"""The reduced model's vector field and switching functions, in the kernel's variables.

With s = ln(V/V0) and rho = ln(R/R0), Eqs. 2, 3 and 9 become (paper units)

    d rho / d s = (1/4 + B X) / (1 + k_cl),     X = theta^2 (theta_e^2 - theta^2) R,
    d t / d s   = -V / R,                       theta = theta_0 V / R^3,

with B = A / theta_0 and A = `Scene.capillary_speed`. The singular R dV/dt / 4V term of
Eq. 9 becomes the constant 1/4: the equations stay smooth down to V ~ 1e-25, where the last
1e-12 of the solute is deposited. The kernel integrates in sigma = -s (forward), and the
friction enters as the weight w = 1 / (1 + k_cl) of the line's state (`friction_weight`),
which the scene's friction law gives (`reduced.contract.friction`): for Eq. 10, 1 in slip
and 1 / (1 + alpha) in stick.

Since sign(d theta/dt) = sign(3 d rho/ds - 1), the switches of Eq. 10 are the zeros of

    ANGLE:       ln theta - ln theta_R                (stick -> slip as theta falls to theta_R)
    STICK_RATE:  3 (1/4 + B X) w_stick - 1            (stick -> slip as d theta/dt turns positive)
    SLIP_RATE:   3 (1/4 + B X) w_slip - 1             (slip -> stick as d theta/dt falls to 0)

The state variable is rho, or, where ``p[P_ANGULAR]`` is set (the slips of a slowly
drying drop, `_machine.angular_slips`), the angle's distance to theta_e,

    z = ln(theta_e / theta),   rho = (ln(theta_0 / theta_e) - sigma + z) / 3,
    d z / d sigma = 1 + 3 d rho / d sigma,   theta_e^2 - theta^2 = -theta_e^2 expm1(-2 z),

which near a pinning holds theta_e^2 - theta^2 to rounding where rho leaves it to the
difference of two squares. Every function here takes the state variable y of its ``p``;
`state_rho` and `state_variable` convert, and `second_derivative` gives d^2 rho / d sigma^2
in either.

One evaluation of the right-hand side, as the kernel counts them (``info[I_RHS_EVALS]``),
is one call of `rhs` or of `second_derivative`; the switching functions are not counted.
"""

from __future__ import annotations

import math

from ._layout import (
    ANGLE,
    P_ANGULAR,
    P_B,
    P_LOG_ANGLE_RATIO,
    P_LOG_THETA0,
    P_LOG_THETAR,
    P_THETA0,
    P_THETAE2,
    P_W_SLIP,
    P_W_STICK,
    P_WEIGHTS,
    STICK_RATE,
    kernel_jit,
)


@kernel_jit
def friction_weight(state, p):
    """w = 1 / (1 + k_cl) of the contact-line state `state` (0 for a pinned line)."""
    return p[P_WEIGHTS + state]


@kernel_jit
def state_rho(sigma, y, p):
    """rho = ln R of the state variable y: y itself, or from z = ln(theta_e / theta) where ``p[P_ANGULAR]``."""
    if p[P_ANGULAR] != 0.0:
        return (p[P_LOG_ANGLE_RATIO] - sigma + y) / 3.0
    return y


@kernel_jit
def state_variable(sigma, rho, p):
    """The state variable of rho = ln R in the coordinates of ``p`` (the inverse of `state_rho`)."""
    if p[P_ANGULAR] != 0.0:
        return 3.0 * rho + sigma - p[P_LOG_ANGLE_RATIO]
    return rho


@kernel_jit
def rho_slope(f, p):
    """d rho / d sigma from the state variable's slope f."""
    return (f - 1.0) / 3.0 if p[P_ANGULAR] != 0.0 else f


@kernel_jit
def log_theta_slope(f, p):
    """d ln theta / d sigma from the state variable's slope f: its sign is that of d theta/dt."""
    return -f if p[P_ANGULAR] != 0.0 else -1.0 - 3.0 * f


@kernel_jit
def _angular_shape(sigma, z, p):
    """(R, theta^2, theta_e^2 - theta^2) at z = ln(theta_e / theta), the last without cancellation."""
    big_r = math.exp((p[P_LOG_ANGLE_RATIO] - sigma + z) / 3.0)
    below = -math.expm1(-2.0 * z)  # 1 - theta^2 / theta_e^2
    return big_r, p[P_THETAE2] * (1.0 - below), p[P_THETAE2] * below


@kernel_jit
def rhs(sigma, y, w, p):
    """(d y / d sigma, d t / d sigma) at friction weight w, y = rho (two exponentials) or z (``p[P_ANGULAR]``).

    In the angular coordinates d z / d sigma = 1 + 3 d rho / d sigma = (1 - 3 w / 4) - 3 B X w,
    the negative of the slip rate's margin in the same operations (`slip_rate_margin`).
    The functions here keep rho's body as it was before the angular coordinates, so that
    runs in rho keep their bits, and call the angular one.
    """
    if p[P_ANGULAR] != 0.0:
        return _angular_rhs(sigma, y, w, p)
    big_r = math.exp(y)
    v_over_r = math.exp(-sigma - y)
    theta = p[P_THETA0] * v_over_r / (big_r * big_r)
    t2 = theta * theta
    return -(0.25 + p[P_B] * t2 * (p[P_THETAE2] - t2) * big_r) * w, v_over_r


@kernel_jit
def _angular_rhs(sigma, z, w, p):
    """`rhs` in the angular coordinates."""
    big_r, t2, gap = _angular_shape(sigma, z, p)
    # V / R = theta R^2 / theta_0
    return (1.0 - 0.75 * w) - 3.0 * p[P_B] * t2 * gap * big_r * w, math.sqrt(t2) * big_r * big_r / p[P_THETA0]


@kernel_jit
def _terms(sigma, y, p):
    """theta, X and the partial derivatives of X in sigma and rho at the state variable y."""
    if p[P_ANGULAR] != 0.0:
        return _angular_terms(sigma, y, p)
    theta = p[P_THETA0] * math.exp(-sigma - 3.0 * y)
    big_r = math.exp(y)
    t2 = theta * theta
    x = t2 * (p[P_THETAE2] - t2) * big_r
    x_sigma = big_r * t2 * (4.0 * t2 - 2.0 * p[P_THETAE2])
    x_rho = big_r * t2 * (11.0 * t2 - 5.0 * p[P_THETAE2])
    return theta, x, x_sigma, x_rho


@kernel_jit
def _angular_terms(sigma, z, p):
    """`_terms` in the angular coordinates."""
    big_r, t2, gap = _angular_shape(sigma, z, p)
    x_sigma = big_r * t2 * (4.0 * t2 - 2.0 * p[P_THETAE2])
    x_rho = big_r * t2 * (11.0 * t2 - 5.0 * p[P_THETAE2])
    return math.sqrt(t2), t2 * gap * big_r, x_sigma, x_rho


@kernel_jit
def second_derivative(sigma, y, w, p):
    """d^2 rho / d sigma^2 along the solution at friction weight w (at the state variable y, in either coordinates)."""
    _theta, x, x_sigma, x_rho = _terms(sigma, y, p)
    f = -(0.25 + p[P_B] * x) * w
    return -p[P_B] * w * (x_sigma + x_rho * f)


@kernel_jit
def angle_margin(sigma, y, p):
    """ln theta - ln theta_R at the state variable y: positive while the angle is above the receding angle."""
    if p[P_ANGULAR] != 0.0:
        return (p[P_LOG_THETA0] - p[P_LOG_ANGLE_RATIO] - p[P_LOG_THETAR]) - y
    return p[P_LOG_THETA0] - sigma - 3.0 * y - p[P_LOG_THETAR]


@kernel_jit
def _capillary_term(sigma, rho, p):
    """B X of the module docstring, in rho."""
    theta = p[P_THETA0] * math.exp(-sigma - 3.0 * rho)
    t2 = theta * theta
    return p[P_B] * t2 * (p[P_THETAE2] - t2) * math.exp(rho)


@kernel_jit
def stick_rate_margin(sigma, rho, p):
    """3 d rho/ds - 1 in stick (in rho, a stick phase's state): negative while the sticking angle falls."""
    return 3.0 * (0.25 + _capillary_term(sigma, rho, p)) * p[P_W_STICK] - 1.0


@kernel_jit
def slip_rate_margin(sigma, y, p):
    """3 d rho/ds - 1 in slip at the state variable y: positive while the slipping angle rises.

    Written as 3 B X w - (1 - 3 w / 4), which for a frictionless slip (w = 1) is 3 B X - 1/4
    in the same operations: the difference of two numbers near 1/4, not near 1, keeps two
    more bits where the switch is located.
    """
    w = p[P_W_SLIP]
    if p[P_ANGULAR] != 0.0:
        big_r, t2, gap = _angular_shape(sigma, y, p)
        return 3.0 * p[P_B] * t2 * gap * big_r * w - (1.0 - 0.75 * w)
    return 3.0 * _capillary_term(sigma, y, p) * w - (1.0 - 0.75 * w)


@kernel_jit
def slow_angle_drift(sigma, rho, p):
    """d ln theta / d sigma along the quasi-static line through (sigma, rho): its sign is that of d theta/dt.

    Where the line relaxes fast (stiff), it follows the curve on which its own slope keeps
    the angle constant, 3 (1/4 + B X) w = 1, whatever its weight w: along it d rho / d sigma
    = -X_sigma / X_rho, so d ln theta / d sigma = -1 + 3 X_sigma / X_rho (the reduced
    problem of the singular perturbation). NaN where X_rho = 0.
    """
    _theta, _x, x_sigma, x_rho = _terms(sigma, rho, p)
    return -1.0 + 3.0 * x_sigma / x_rho if x_rho != 0.0 else math.nan


@kernel_jit
def switching(kind, sigma, rho, p):
    """The switching function `kind` (ANGLE, STICK_RATE or SLIP_RATE) at (sigma, y); STICK_RATE in rho only."""
    if kind == ANGLE:
        return angle_margin(sigma, rho, p)
    if kind == STICK_RATE:
        return stick_rate_margin(sigma, rho, p)
    return slip_rate_margin(sigma, rho, p)


@kernel_jit
def rho_jacobian(sigma, y, w, p):
    """(d f_y / d y, d f_y / d sigma, V / R) of `rhs`: the Jacobian the Rosenbrock step needs.

    In rho, f_t = V / R has d f_t / d rho = d f_t / d sigma = -V / R; in the angular
    coordinates (f_z = 1 + 3 f_rho, rho = (ln(theta_0 / theta_e) - sigma + z) / 3) d f_z / d z
    is d f_rho / d rho, d f_z / d sigma = 3 d f_rho / d sigma - d f_rho / d rho, and f_t has
    -V / 3R and -2 V / 3R (`_stepper.rosenbrock_step`). Not counted as an evaluation (like
    the switching functions): it shares no work with `rhs`, but costs less than one.
    """
    if p[P_ANGULAR] != 0.0:
        return _angular_rho_jacobian(sigma, y, w, p)
    _theta, _x, x_sigma, x_rho = _terms(sigma, y, p)
    return -p[P_B] * w * x_rho, -p[P_B] * w * x_sigma, math.exp(-sigma - y)


@kernel_jit
def _angular_rho_jacobian(sigma, z, w, p):
    """`rho_jacobian` in the angular coordinates."""
    theta, _x, x_sigma, x_rho = _angular_terms(sigma, z, p)
    big_r = math.exp(state_rho(sigma, z, p))
    return -p[P_B] * w * x_rho, p[P_B] * w * (x_rho - 3.0 * x_sigma), theta * big_r * big_r / p[P_THETA0]
