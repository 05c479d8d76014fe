"""The Dormand-Prince 8(5,3) step of the kernel and its step-size control (as scipy's DOP853).

The state is (rho, t) over sigma; the right-hand side is `_model.rhs`. The stage arrays
``k_rho``, ``k_t`` (length `N_STAGES`) are work space owned by the caller. ``evals`` is the
caller's one-element counter of right-hand-side evaluations (see `_model`).
"""

from __future__ import annotations

import math

import numpy as np

from . import _dop853
from ._layout import COMPLETED, NON_FINITE, STEP_TOO_SMALL, kernel_jit, kernel_jit_inline
from ._model import rhs

N_STAGES = 12
_A = np.ascontiguousarray(_dop853.A, dtype=np.float64)
_B = np.ascontiguousarray(_dop853.B, dtype=np.float64)
_C = np.ascontiguousarray(_dop853.C, dtype=np.float64)
# The error estimates' weight of the derivative at the step's end (scipy's 13th stage) is
# zero, so a trial step is judged before that derivative is computed.
_E3 = np.ascontiguousarray(_dop853.E3[:N_STAGES], dtype=np.float64)
_E5 = np.ascontiguousarray(_dop853.E5[:N_STAGES], dtype=np.float64)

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
