"""The steps of the kernel: Dormand-Prince 8(5,3) (as scipy's DOP853) and, where stiff, Rodas4.

Each has its step-size control and dense output. DOP853 is explicit: where the relaxation
of rho towards its slow solution is fast (a creeping stick at small k_ev, where
|d f_rho / d rho| h would exceed DOP853's stability boundary, about 6, long before its
error does), its step is bounded by stability, not accuracy. The Rosenbrock method Rodas4
(L-stable, order 4 with an embedded order-3 estimate) is not: the kernel takes it there
(`_kernel`).

The state is (rho, t) over sigma; the right-hand side is `_model.rhs`. The stage arrays
``k_rho``, ``k_t`` (length `N_STAGES`, or `N_STAGES_EXTENDED` where the dense output is
built) are work space owned by the caller. ``evals`` is the caller's one-element counter of
right-hand-side evaluations (see `_model`).
"""

from __future__ import annotations

import math

import numpy as np

from . import _dop853
from ._layout import COMPLETED, NON_FINITE, P_ANGULAR, STEP_TOO_SMALL, kernel_jit, kernel_jit_inline
from ._model import rho_jacobian, rhs, state_rho

N_STAGES = 12
# the stages of a step, the derivative at its end and the dense output's three extra stages
N_STAGES_EXTENDED = 16
N_DENSE = 7  # coefficients of the dense output polynomial (degree 7)
_A = np.ascontiguousarray(_dop853.A, dtype=np.float64)
_B = np.ascontiguousarray(_dop853.B, dtype=np.float64)
_C = np.ascontiguousarray(_dop853.C, dtype=np.float64)
# The error estimates' weight of the derivative at the step's end (scipy's 13th stage) is
# zero, so a trial step is judged before that derivative is computed.
_E3 = np.ascontiguousarray(_dop853.E3[:N_STAGES], dtype=np.float64)
_E5 = np.ascontiguousarray(_dop853.E5[:N_STAGES], dtype=np.float64)
_A_EXTRA = np.ascontiguousarray(_dop853.A_EXTRA, dtype=np.float64)
_C_EXTRA = np.ascontiguousarray(_dop853.C_EXTRA, dtype=np.float64)
_D = np.ascontiguousarray(_dop853.D, dtype=np.float64)

SAFETY = 0.9
MIN_FACTOR = 0.2
MAX_FACTOR = 10.0
ERROR_EXPONENT = -1.0 / 8.0  # the error estimate is of order h^8


@kernel_jit
def dop853_step(sigma, rho, tt, f_rho, f_t, h, w, p, k_rho, k_t, evals):
    """One DOP853 step of length h from (sigma, rho, t) with derivative (f_rho, f_t) there.

    Fills the stages ``k_rho``, ``k_t`` (11 evaluations of the right-hand side) and returns
    the new (rho, t); the derivative at the new point is left to the caller.
    """
    k_rho[0] = f_rho
    k_t[0] = f_t
    for s in range(1, N_STAGES):
        d_rho = 0.0
        for j in range(s):
            d_rho += _A[s, j] * k_rho[j]
        k_rho[s], k_t[s] = rhs(sigma + _C[s] * h, rho + h * d_rho, w, p)
    evals[0] += N_STAGES - 1
    acc_rho = 0.0
    acc_t = 0.0
    for s in range(N_STAGES):
        acc_rho += _B[s] * k_rho[s]
        acc_t += _B[s] * k_t[s]
    return rho + h * acc_rho, tt + h * acc_t


@kernel_jit
def error_scales(sigma, h, y, new_y, tt, new_t, p, rtol, atol):
    """The error scales of the state variable and of t over a step: atol + rtol max(|start|, |end|).

    A step in the angular coordinates (``p[P_ANGULAR]``, z = ln(theta_e / theta)) is held to
    the accuracy it would have in rho: z's error at fixed sigma is 3 times rho's, so its
    scale is 3 (atol + rtol max |rho|).
    """
    sc_t = atol + rtol * max(abs(tt), abs(new_t))
    if p[P_ANGULAR] != 0.0:
        rho = state_rho(sigma, y, p)
        new_rho = state_rho(sigma + h, new_y, p)
        return 3.0 * (atol + rtol * max(abs(rho), abs(new_rho))), sc_t
    return atol + rtol * max(abs(y), abs(new_y)), sc_t


@kernel_jit
def error_norm(h, sc_rho, sc_t, k_rho, k_t):
    """scipy's DOP853 error norm of the step just taken (accept when below 1), at the scales `error_scales` gives."""
    e5r = 0.0
    e5t = 0.0
    e3r = 0.0
    e3t = 0.0
    for s in range(N_STAGES):
        e5r += _E5[s] * k_rho[s]
        e5t += _E5[s] * k_t[s]
        e3r += _E3[s] * k_rho[s]
        e3t += _E3[s] * k_t[s]
    e5 = (e5r / sc_rho) ** 2 + (e5t / sc_t) ** 2
    e3 = (e3r / sc_rho) ** 2 + (e3t / sc_t) ** 2
    if e5 == 0.0 and e3 == 0.0:
        return 0.0
    return abs(h) * e5 / math.sqrt((e5 + 0.01 * e3) * 2.0)


@kernel_jit
def dense_output(sigma, rho, tt, h, new_rho, new_t, new_f_rho, new_f_t, w, p, k_rho, k_t, dense_rho, dense_t, evals):
    """The 7th-order dense output of the step just accepted, from sigma to sigma + h.

    ``k_rho``, ``k_t`` (length `N_STAGES_EXTENDED`) hold the step's stages; the derivative at
    its end (new_f_rho, new_f_t) and three extra stages (three evaluations) are added, and
    the polynomial's coefficients of rho and t are written to ``dense_rho``, ``dense_t``
    (length `N_DENSE`), for `dense_value`. As scipy's `Dop853DenseOutput`.
    """
    k_rho[N_STAGES] = new_f_rho
    k_t[N_STAGES] = new_f_t
    for i in range(_A_EXTRA.shape[0]):
        s = N_STAGES + 1 + i
        d_rho = 0.0
        for j in range(s):
            d_rho += _A_EXTRA[i, j] * k_rho[j]
        k_rho[s], k_t[s] = rhs(sigma + _C_EXTRA[i] * h, rho + h * d_rho, w, p)
    evals[0] += _A_EXTRA.shape[0]
    delta_rho = new_rho - rho
    delta_t = new_t - tt
    dense_rho[0] = delta_rho
    dense_t[0] = delta_t
    dense_rho[1] = h * k_rho[0] - delta_rho
    dense_t[1] = h * k_t[0] - delta_t
    dense_rho[2] = 2.0 * delta_rho - h * (new_f_rho + k_rho[0])
    dense_t[2] = 2.0 * delta_t - h * (new_f_t + k_t[0])
    for i in range(_D.shape[0]):
        acc_rho = 0.0
        acc_t = 0.0
        for j in range(N_STAGES_EXTENDED):
            acc_rho += _D[i, j] * k_rho[j]
            acc_t += _D[i, j] * k_t[j]
        dense_rho[3 + i] = h * acc_rho
        dense_t[3 + i] = h * acc_t


@kernel_jit
def dense_value(u, y0, coefficients):
    """The dense output at sigma + u h (u in [0, 1]) from the step's start value y0 and its coefficients."""
    y = 0.0
    for i in range(N_DENSE - 1, -1, -1):
        y += coefficients[i]
        # the factors alternate u, 1 - u, u, ... from the lowest coefficient up
        y *= u if i % 2 == 0 else 1.0 - u
    return y0 + y


# Rodas4: the method RODAS of Hairer & Wanner (Solving Ordinary Differential Equations II,
# 2nd ed., Springer 1996) with the coefficients of their code rodas.f (subroutine ROCOE,
# METH = 1), in rodas.f's variables:
# stage increments k_i solve (I / (gamma h) - J) k_i = f(sigma + c_i h, rho + sum_j a_ij k_j)
# + sum_j C_ij k_j / h + h d_i df/dsigma; the fifth stage is the order-4 solution's last
# increment, the sixth the error estimate, and the solution is y + sum_j a_5j k_j + k_5 + k_6.
ROS_GAMMA = 0.25
_ROS_C = np.array([0.0, 0.386, 0.21, 0.63, 1.0, 1.0])
_ROS_D = np.array([0.25, -0.1043, 0.1035, -0.0362, 0.0, 0.0])
_ROS_A = np.array(
    [
        [0.0, 0.0, 0.0, 0.0, 0.0],
        [1.544, 0.0, 0.0, 0.0, 0.0],
        [0.9466785280815826, 0.2557011698983284, 0.0, 0.0, 0.0],
        [3.314825187068521, 2.896124015972201, 0.9986419139977817, 0.0, 0.0],
        [1.221224509226641, 6.019134481288629, 12.53708332932087, -0.687886036105895, 0.0],
        [1.221224509226641, 6.019134481288629, 12.53708332932087, -0.687886036105895, 1.0],
    ]
)
_ROS_CC = np.array(
    [
        [0.0, 0.0, 0.0, 0.0, 0.0],
        [-5.6688, 0.0, 0.0, 0.0, 0.0],
        [-2.430093356833875, -0.2063599157091915, 0.0, 0.0, 0.0],
        [-0.1073529058151375, -9.594562251023355, -20.47028614809616, 0.0, 0.0],
        [7.496443313967647, -10.24680431464352, -33.99990352819905, 11.7089089320616, 0.0],
        [8.083246795921522, -7.981132988064893, -31.52159432874371, 16.31930543123136, -6.058818238834054],
    ]
)
# the dense output y(u) = y + u (y_new - y + (1 - u) (sum_j H1_j k_j + u sum_j H2_j k_j)), order 3
_ROS_H = np.array(
    [
        [10.12623508344586, -7.487995877610167, -34.80091861555747, -7.992771707568823, 1.025137723295662],
        [-0.6762803392801253, 6.087714651680015, 16.43084320892478, 24.76722511418386, -6.594389125716872],
    ]
)
N_ROS_STAGES = 6
ROS_MIN_FACTOR = 0.2
ROS_MAX_FACTOR = 6.0
ROS_ERROR_EXPONENT = -1.0 / 4.0  # the error estimate is of order h^4


@kernel_jit
def rosenbrock_step(sigma, rho, tt, f_rho, f_t, h, w, p, k_rho, k_t, evals):
    """One Rodas4 step of length h from (sigma, rho, t) with derivative (f_rho, f_t) there.

    Fills the stage increments ``k_rho``, ``k_t`` (the first `N_ROS_STAGES`; five
    evaluations of the right-hand side and the Jacobian at the start) and returns the new
    (rho, t) and the error estimate of each. The Jacobian of (f_y, f_t) in (y, t) is
    [[a, 0], [t_y, 0]] (t_y = -V/R in rho, -V/3R in z), so each stage's linear system is
    solved in closed form.
    """
    a, a_sigma, v_over_r = rho_jacobian(sigma, rho, w, p)
    # d f_t / d y and d f_t / d sigma (`_model.rho_jacobian`)
    if p[P_ANGULAR] != 0.0:
        t_y = -v_over_r / 3.0
        t_sigma = -2.0 * v_over_r / 3.0
    else:
        t_y = -v_over_r
        t_sigma = -v_over_r
    fac = 1.0 / (ROS_GAMMA * h)
    e_rho = fac - a
    g_rho = f_rho
    g_t = f_t
    for s in range(N_ROS_STAGES):
        if s > 0:
            y_rho = rho
            y_t = tt
            c_rho = 0.0
            c_t = 0.0
            for j in range(s):
                y_rho += _ROS_A[s, j] * k_rho[j]
                y_t += _ROS_A[s, j] * k_t[j]
                c_rho += _ROS_CC[s, j] * k_rho[j]
                c_t += _ROS_CC[s, j] * k_t[j]
            g_rho, g_t = rhs(sigma + _ROS_C[s] * h, y_rho, w, p)
            g_rho += c_rho / h
            g_t += c_t / h
        hd = h * _ROS_D[s]
        g_rho += hd * a_sigma
        g_t += hd * t_sigma
        k_rho[s] = g_rho / e_rho
        k_t[s] = (g_t + t_y * k_rho[s]) / fac
    evals[0] += N_ROS_STAGES - 1
    new_rho = rho
    new_t = tt
    for j in range(N_ROS_STAGES - 1):
        new_rho += _ROS_A[N_ROS_STAGES - 1, j] * k_rho[j]
        new_t += _ROS_A[N_ROS_STAGES - 1, j] * k_t[j]
    return (
        new_rho + k_rho[N_ROS_STAGES - 1],
        new_t + k_t[N_ROS_STAGES - 1],
        k_rho[N_ROS_STAGES - 1],
        k_t[N_ROS_STAGES - 1],
    )


@kernel_jit_inline
def _trial(rosenbrock, sigma, rho, tt, f_rho, f_t, h, w, p, rtol, atol, k_rho, k_t, evals):
    """A trial step of length h and its error norm (accept when below 1): (rho, t, err) at its end.

    DOP853's norm is scipy's (`error_norm`); Rodas4's the root mean square of its error
    estimates scaled by atol + rtol max(|y|, |y_new|), as rodas.f.
    """
    if not rosenbrock:
        new_rho, new_t = dop853_step(sigma, rho, tt, f_rho, f_t, h, w, p, k_rho, k_t, evals)
        sc_rho, sc_t = error_scales(sigma, h, rho, new_rho, tt, new_t, p, rtol, atol)
        return new_rho, new_t, error_norm(h, sc_rho, sc_t, k_rho, k_t)
    new_rho, new_t, err_rho, err_t = rosenbrock_step(sigma, rho, tt, f_rho, f_t, h, w, p, k_rho, k_t, evals)
    sc_rho, sc_t = error_scales(sigma, h, rho, new_rho, tt, new_t, p, rtol, atol)
    return new_rho, new_t, math.sqrt(0.5 * ((err_rho / sc_rho) ** 2 + (err_t / sc_t) ** 2))


@kernel_jit_inline
def adaptive_step(rosenbrock, sigma, rho, tt, f_rho, f_t, h, w, p, rtol, atol, k_rho, k_t, evals):
    """One accepted step from sigma, of DOP853 or (``rosenbrock``) Rodas4: try h, shrink it until accepted.

    Returns ``(outcome, h, h_next, rejected, rho, t, f_rho, f_t)``: COMPLETED with the
    accepted step length, the proposed next one, the number of rejected trials, and the new
    state and its derivative (first same as last: the next step starts from it); or
    STEP_TOO_SMALL / NON_FINITE if no step could be accepted (the state is then unusable).
    Each method has its own step-size factors (scipy's for DOP853, rodas.f's for Rodas4).
    """
    if rosenbrock:
        min_factor, max_factor, exponent = ROS_MIN_FACTOR, ROS_MAX_FACTOR, ROS_ERROR_EXPONENT
    else:
        min_factor, max_factor, exponent = MIN_FACTOR, MAX_FACTOR, ERROR_EXPONENT
    rejected = 0
    while True:
        new_rho, new_t, err = _trial(rosenbrock, sigma, rho, tt, f_rho, f_t, h, w, p, rtol, atol, k_rho, k_t, evals)
        if err < 1.0:
            break
        rejected += 1
        h *= max(min_factor, SAFETY * err**exponent) if math.isfinite(err) else min_factor
        if not h >= 1e-14 * max(1.0, sigma):  # NaN too: every trial loop ends
            # err is NaN when the trial state was not finite
            outcome = STEP_TOO_SMALL if err >= 1.0 else NON_FINITE
            return outcome, h, h, rejected, new_rho, new_t, math.nan, math.nan
    if not (math.isfinite(new_rho) and math.isfinite(new_t)):
        return NON_FINITE, h, h, rejected, new_rho, new_t, math.nan, math.nan
    factor = max_factor if err == 0.0 else min(max_factor, SAFETY * err**exponent)
    if rejected > 0:
        factor = min(1.0, factor)
    new_f_rho, new_f_t = rhs(sigma + h, new_rho, w, p)
    evals[0] += 1
    return COMPLETED, h, h * factor, rejected, new_rho, new_t, new_f_rho, new_f_t


@kernel_jit
def rosenbrock_dense_output(rho, tt, new_rho, new_t, k_rho, k_t, dense_rho, dense_t):
    """The 3rd-order dense output of the Rodas4 step just accepted, in the form `dense_value` reads.

    ``k_rho``, ``k_t`` hold the step's stage increments; no evaluation is needed.
    """
    dense_rho[0] = new_rho - rho
    dense_t[0] = new_t - tt
    for i in range(2):
        acc_rho = 0.0
        acc_t = 0.0
        for j in range(N_ROS_STAGES - 1):
            acc_rho += _ROS_H[i, j] * k_rho[j]
            acc_t += _ROS_H[i, j] * k_t[j]
        dense_rho[1 + i] = acc_rho
        dense_t[1 + i] = acc_t
    for i in range(3, N_DENSE):
        dense_rho[i] = 0.0
        dense_t[i] = 0.0
