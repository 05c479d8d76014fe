"""The Dormand-Prince 8(5,3) step of the kernel, its step-size control and dense output (as scipy's DOP853).

The state is (rho, t) over sigma; the right-hand side is `_model.rhs`. The stage arrays
``k_rho``, ``k_t`` (length `N_STAGES`, or `N_STAGES_EXTENDED` where the dense output is
built) are work space owned by the caller. ``evals`` is the caller's one-element counter of
right-hand-side evaluations (see `_model`).
"""

from __future__ import annotations

import math

import numpy as np

from . import _dop853
from ._layout import COMPLETED, NON_FINITE, STEP_TOO_SMALL, kernel_jit, kernel_jit_inline
from ._model import rhs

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
def error_norm(h, rho, new_rho, tt, new_t, rtol, atol, k_rho, k_t):
    """scipy's DOP853 error norm of the step just taken (accept when below 1)."""
    sc_rho = atol + rtol * max(abs(rho), abs(new_rho))
    sc_t = atol + rtol * max(abs(tt), abs(new_t))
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


@kernel_jit_inline
def adaptive_step(sigma, rho, tt, f_rho, f_t, h, w, p, rtol, atol, k_rho, k_t, evals):
    """One accepted step from sigma: try h, shrink it until the error norm is below 1.

    Returns ``(outcome, h, h_next, rejected, rho, t, f_rho, f_t)``: COMPLETED with the
    accepted step length, the proposed next one, the number of rejected trials, and the new
    state and its derivative (first same as last: the next step starts from it); or
    STEP_TOO_SMALL / NON_FINITE if no step could be accepted (the state is then unusable).
    """
    rejected = 0
    while True:
        new_rho, new_t = dop853_step(sigma, rho, tt, f_rho, f_t, h, w, p, k_rho, k_t, evals)
        err = error_norm(h, rho, new_rho, tt, new_t, rtol, atol, k_rho, k_t)
        if err < 1.0:
            break
        rejected += 1
        h *= max(MIN_FACTOR, SAFETY * err**ERROR_EXPONENT) if math.isfinite(err) else MIN_FACTOR
        if h < 1e-14 * max(1.0, sigma):
            # err is NaN when the trial state was not finite
            outcome = STEP_TOO_SMALL if err >= 1.0 else NON_FINITE
            return outcome, h, h, rejected, new_rho, new_t, math.nan, math.nan
    if not (math.isfinite(new_rho) and math.isfinite(new_t)):
        return NON_FINITE, h, h, rejected, new_rho, new_t, math.nan, math.nan
    factor = MAX_FACTOR if err == 0.0 else min(MAX_FACTOR, SAFETY * err**ERROR_EXPONENT)
    if rejected > 0:
        factor = min(1.0, factor)
    new_f_rho, new_f_t = rhs(sigma + h, new_rho, w, p)
    evals[0] += 1
    return COMPLETED, h, h * factor, rejected, new_rho, new_t, new_f_rho, new_f_t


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
