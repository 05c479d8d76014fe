"""Switching events of Eq. 10: which switching function ends the current state, and where.

After each accepted step the switching functions the state watches (`watched_direction`) are
compared at the step's two ends. A sign change in the watched direction is located by
Illinois (modified regula falsi) iterations on the step's dense output
(`_stepper.dense_output` of order 7 for DOP853, `_stepper.rosenbrock_dense_output` of
order 3 for Rodas4), refined by secant steps on the step re-taken with trial lengths
(`locate`), so that the located state carries the integrator's own accuracy. The
same routine serves all three switches (`first_switch`).
"""

from __future__ import annotations

import math

import numpy as np

from ._layout import (
    ANGLE,
    N_SWITCHING,
    P_LOG_THETAR,
    SLIP,
    SLIP_RATE,
    STICK,
    STICK_RATE,
    kernel_jit,
    kernel_jit_inline,
)
from ._model import angle_margin, slow_angle_drift, switching
from ._stepper import dense_output, dense_value, dop853_step, rosenbrock_dense_output, rosenbrock_step

DOP853, RODAS4 = 0, 1  # the step a phase is integrated with (`_machine`)

FALLING, UNWATCHED, RISING = -1, 0, 1


@kernel_jit
def watched_direction(kind, state, has_theta_r, pin_allowed):
    """How switching function `kind` ends `state`: FALLING or RISING through zero, or UNWATCHED.

    A stick phase ends when the angle falls to theta_R (if there is one) or when its angle
    would start to rise; a slip phase ends when its angle stops rising, unless pinning is
    over (after an accumulation of switches). A constant-friction line never switches.
    """
    if state == STICK:
        if kind == ANGLE:
            return FALLING if has_theta_r else UNWATCHED
        if kind == STICK_RATE:
            return RISING
    elif state == SLIP and pin_allowed and kind == SLIP_RATE:
        return FALLING
    return UNWATCHED


@kernel_jit
def _illinois_step(lo, hi, g_lo, g_hi, tau, g, side):
    """Update of an Illinois (modified regula falsi) bracket with the new point (tau, g)."""
    if (g > 0.0) == (g_lo > 0.0):
        lo = tau
        g_lo = g
        if side == -1:
            g_hi *= 0.5
        side = -1
    else:
        hi = tau
        g_hi = g
        if side == 1:
            g_lo *= 0.5
        side = 1
    return lo, hi, g_lo, g_hi, side


@kernel_jit
def _secant_point(lo, hi, g_lo, g_hi):
    """The regula falsi point of a bracket, or its midpoint if that falls outside."""
    x = (lo * g_hi - hi * g_lo) / (g_hi - g_lo) if g_hi != g_lo else 0.5 * (lo + hi)
    return x if lo < x < hi else 0.5 * (lo + hi)


@kernel_jit
def _dense_root(kind, sigma, h, g_lo, g_hi, rho, offset, dense_rho, p):
    """u in (0, 1] at which switching function `kind` of the dense output plus `offset` vanishes.

    Illinois iterations on [0, 1] from the values g_lo, g_hi at its ends (of opposite
    signs) shrink the bracket to rounding; the end past the switch is returned.
    """
    lo = 0.0
    hi = 1.0
    side = np.int64(0)  # not a literal 0, which would compile a specialisation of its own
    tol = 2e-14 * max(1.0, sigma + h) / h
    for _ in range(100):
        if hi - lo <= tol:
            break
        u = _secant_point(lo, hi, g_lo, g_hi)
        g = switching(kind, sigma + u * h, dense_value(u, rho, dense_rho) + offset, p)
        if g == 0.0:
            return u
        lo, hi, g_lo, g_hi, side = _illinois_step(lo, hi, g_lo, g_hi, u, g, side)
    return hi


@kernel_jit
def _retake(method, sigma, rho, tt, f_rho, f_t, h, w, p, k_rho, k_t, evals):
    """(rho, t) at the end of the step of length h from sigma, taken again with `method`."""
    if method == DOP853:
        return dop853_step(sigma, rho, tt, f_rho, f_t, h, w, p, k_rho, k_t, evals)
    r, t, _err_rho, _err_t = rosenbrock_step(sigma, rho, tt, f_rho, f_t, h, w, p, k_rho, k_t, evals)
    return r, t


@kernel_jit
def locate(kind, sigma, rho, tt, f_rho, f_t, h, new_rho, new_t, g0, g1, w, p, k_rho, k_t, dense_rho, dense_t, evals):
    """`locate_with` of a DOP853 step."""
    return locate_with(
        DOP853, kind, sigma, rho, tt, f_rho, f_t, h, new_rho, new_t, g0, g1, w, p, k_rho, k_t, dense_rho, dense_t, evals
    )


@kernel_jit
def locate_with(
    method, kind, sigma, rho, tt, f_rho, f_t, h, new_rho, new_t, g0, g1, w, p, k_rho, k_t, dense_rho, dense_t, evals
):
    """Step length tau in (0, h] at which switching function `kind` vanishes, and (rho, t) there.

    The step from sigma has length h, derivative (f_rho, f_t) at its start, end state
    (new_rho, new_t) and dense output ``dense_rho``, ``dense_t`` (`_stepper.dense_output`);
    g0 and g1 are the switching function at its two ends (of opposite signs).

    The switch is first located on the dense output. Its error (order h^8 for DOP853, h^4
    for Rodas4, above the step's own) would shift the switch and every state after it, and where the switching
    function crosses zero at a shallow angle (the angle's flat maximum at a pinning) even
    a small one moves the switch far; so the switch is refined on the step re-taken with
    trial lengths with the step's `method` (11 evaluations each for DOP853, 5 for
    Rodas4), the integrator's own solution. The first trial is the dense output's root,
    the second the root of the dense output shifted onto the first trial's state (the
    interpolant's error is nearly constant near the switch), then secant steps, kept
    inside the bracket (else its Illinois point). Once a trial no longer moves, the next
    one closes the bracket from the other side; the end past the switch is returned, so
    that the located state has crossed.
    """
    tol = 2e-14 * max(1.0, sigma + h) / h  # of the bracket, as a fraction of the step
    lo = 0.0
    hi = 1.0
    g_lo = g0
    g_hi = g1
    r_hi = new_rho
    t_hi = new_t
    side = np.int64(0)  # not a literal 0, which would compile a specialisation of its own
    u = _dense_root(kind, sigma, h, g0, g1, rho, 0.0, dense_rho, p)
    u_prev = math.nan
    g_prev = math.nan
    for i in range(100):
        if not lo < u < hi:
            break
        r, t = _retake(method, sigma, rho, tt, f_rho, f_t, u * h, w, p, k_rho, k_t, evals)
        g = switching(kind, sigma + u * h, r, p)
        if g == 0.0:
            return u * h, r, t
        lo, hi, g_lo, g_hi, side = _illinois_step(lo, hi, g_lo, g_hi, u, g, side)
        if hi == u:
            r_hi = r
            t_hi = t
        if hi - lo <= tol:
            break
        if i == 0:
            u_next = _dense_root(kind, sigma, h, g0, g1, rho, r - dense_value(u, rho, dense_rho), dense_rho, p)
        else:
            u_next = u - g * (u - u_prev) / (g - g_prev) if g != g_prev else math.nan
        if abs(u_next - u) < tol:
            u_next = u + tol if u == lo else u - tol
        if not lo < u_next < hi:
            u_next = _secant_point(lo, hi, g_lo, g_hi)
        u_prev = u
        g_prev = g
        u = u_next
    return hi * h, r_hi, t_hi


@kernel_jit_inline
def first_switch(
    method,
    state,
    pin_allowed,
    sigma,
    rho,
    tt,
    f_rho,
    f_t,
    h,
    new_rho,
    new_t,
    new_f_rho,
    new_f_t,
    w,
    p,
    k_rho,
    k_t,
    dense_rho,
    dense_t,
    evals,
    refused,
):
    """The earliest switch of `state` inside the accepted step from sigma to sigma + h.

    Returns ``(kind, tau, rho, t)``: the switching function that fires first, the step
    length at which it does and the state there; kind is -1 (tau inf) if none fires. A
    pinning (SLIP_RATE) counts only while theta > theta_R, else the line would depin at
    once. A depinning by the stick rate (STICK_RATE) in a Rodas4 (stiff) step counts only
    where the quasi-static line's angle rises (`_model.slow_angle_drift`): a stiff line
    lies on its quasi-static line, where the stick rate is within 1 / |d f_rho/d rho| of
    zero, far inside the error of rho times |d (stick rate) / d rho| ~ |d f_rho/d rho|;
    its crossings there are that error, not the physics (at alpha below ~0.04 they
    switched the line nearly every step). ``refused[0]`` counts the crossings refused. A
    stick rate still positive at both ends of a later step depins the line at the step's
    end where the step is DOP853 (no longer stiff) or the quasi-static angle rises.
    The step's dense output is built (three evaluations for DOP853, none for Rodas4)
    only if a switch fires.
    """
    has_theta_r = p[P_LOG_THETAR] > -1e300
    first_kind = -1
    first_tau = math.inf
    first_rho = math.nan
    first_t = math.nan
    dense_built = False
    for kind in range(N_SWITCHING):
        direction = watched_direction(kind, state, has_theta_r, pin_allowed)
        if direction == UNWATCHED:
            continue
        g0 = switching(kind, sigma, rho, p)
        g1 = switching(kind, sigma + h, new_rho, p)
        if kind == STICK_RATE and g0 > 0.0 and g1 > 0.0:
            # past a refused crossing: the line depins at the step's end once that is no
            # longer the error of a stiff line on its quasi-static line
            if (method == DOP853 or slow_angle_drift(sigma + h, new_rho, p) > 0.0) and h < first_tau:
                first_kind = kind
                first_tau = h
                first_rho = new_rho
                first_t = new_t
            continue
        crossed = (g0 <= 0.0 and g1 > 0.0) if direction == RISING else (g0 > 0.0 and g1 <= 0.0)
        if not crossed:
            continue
        if not dense_built:
            if method == DOP853:
                dense_output(
                    sigma, rho, tt, h, new_rho, new_t, new_f_rho, new_f_t, w, p, k_rho, k_t, dense_rho, dense_t, evals
                )
            else:
                rosenbrock_dense_output(rho, tt, new_rho, new_t, k_rho, k_t, dense_rho, dense_t)
            dense_built = True
        tau, r, t = locate_with(
            method,
            kind,
            sigma,
            rho,
            tt,
            f_rho,
            f_t,
            h,
            new_rho,
            new_t,
            g0,
            g1,
            w,
            p,
            k_rho,
            k_t,
            dense_rho,
            dense_t,
            evals,
        )
        if kind == SLIP_RATE and has_theta_r and not angle_margin(sigma + tau, r, p) > 0.0:
            continue
        if kind == STICK_RATE and method == RODAS4 and not slow_angle_drift(sigma + tau, r, p) > 0.0:
            refused[0] += 1
            continue
        if tau < first_tau:
            first_kind = kind
            first_tau = tau
            first_rho = r
            first_t = t
    return first_kind, first_tau, first_rho, first_t
