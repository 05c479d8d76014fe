"""Switching events of Eq. 10: which switching function ends the current state, and where.

After each accepted step the switching functions the state watches (`_direction`) are
compared at the step's two ends. A sign change in the watched direction is located by
root-finding inside the step: a first guess from the quintic Hermite interpolant of rho,
then Illinois (modified regula falsi) iterations on the step re-taken with trial lengths,
so that the located state carries the integrator's own accuracy. The same routine serves
all three switches (`first_switch`).
"""

from __future__ import annotations

import math

import numpy as np

from ._inversion import hermite5
from ._layout import ANGLE, N_SWITCHING, P_LOG_THETAR, SLIP, SLIP_RATE, STICK, STICK_RATE, kernel_jit, kernel_jit_inline
from ._model import angle_margin, second_derivative, switching
from ._stepper import dop853_step

FALLING, UNWATCHED, RISING = -1, 0, 1


@kernel_jit
def _direction(kind, state, has_theta_r, pin_allowed):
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
def _hermite_guess(kind, sigma, rho, f_rho, h, new_rho, new_f_rho, w, p, g0, g1, evals):
    """First guess of the switch's step length from the quintic Hermite interpolant of rho.

    Costs two evaluations (the second derivatives at the step's ends), no re-taken step.
    """
    s0 = second_derivative(sigma, rho, w, p)
    s1 = second_derivative(sigma + h, new_rho, w, p)
    evals[0] += 2
    lo = 0.0
    hi = 1.0
    g_lo = g0
    g_hi = g1
    side = np.int64(0)  # not a literal 0, which would compile a specialisation of its own
    u = 1.0
    for _ in range(60):
        u = _secant_point(lo, hi, g_lo, g_hi)
        value, _slope = hermite5(u, h, rho, f_rho, s0, new_rho, new_f_rho, s1)
        g = switching(kind, sigma + u * h, value, p)
        if g == 0.0 or hi - lo < 1e-12:
            break
        lo, hi, g_lo, g_hi, side = _illinois_step(lo, hi, g_lo, g_hi, u, g, side)
    return u * h


@kernel_jit
def locate(kind, sigma, rho, tt, f_rho, f_t, h, new_rho, new_t, new_f_rho, w, p, k_rho, k_t, g0, g1, evals):
    """Step length tau in (0, h] at which switching function `kind` vanishes, and (rho, t) there.

    The step from sigma has length h and ends at (new_rho, new_t) with d rho/d sigma =
    new_f_rho; g0 and g1 are the switching function at its two ends (of opposite signs).
    The Hermite guess is refined by Illinois iterations on the re-taken step inside a
    bracket of +-1e-9 h around it, widening to the whole step only if that does not bracket
    the root.
    """
    guess = _hermite_guess(kind, sigma, rho, f_rho, h, new_rho, new_f_rho, w, p, g0, g1, evals)
    r_guess, t_guess = dop853_step(sigma, rho, tt, f_rho, f_t, guess, w, p, k_rho, k_t, evals)
    g_guess = switching(kind, sigma + guess, r_guess, p)
    if g_guess == 0.0:
        return guess, r_guess, t_guess
    delta = 1e-9 * h
    other = guess + delta if (g_guess > 0.0) == (g0 > 0.0) else guess - delta
    other = min(max(other, 0.0), h)
    r_other, t_other = dop853_step(sigma, rho, tt, f_rho, f_t, other, w, p, k_rho, k_t, evals)
    g_other = switching(kind, sigma + other, r_other, p)
    # the bracket [lo, hi] and the state at hi, the end that is returned
    if (g_other > 0.0) == (g_guess > 0.0):
        lo, hi, g_lo, g_hi, r_hi, t_hi = 0.0, h, g0, g1, new_rho, new_t
    elif other > guess:
        lo, hi, g_lo, g_hi, r_hi, t_hi = guess, other, g_guess, g_other, r_other, t_other
    else:
        lo, hi, g_lo, g_hi, r_hi, t_hi = other, guess, g_other, g_guess, r_guess, t_guess
    side = np.int64(0)
    for _ in range(100):
        if hi - lo <= 2e-14 * max(1.0, sigma + hi):
            break
        tau = _secant_point(lo, hi, g_lo, g_hi)
        r, t = dop853_step(sigma, rho, tt, f_rho, f_t, tau, w, p, k_rho, k_t, evals)
        g = switching(kind, sigma + tau, r, p)
        if g == 0.0:
            return tau, r, t
        lo, hi, g_lo, g_hi, side = _illinois_step(lo, hi, g_lo, g_hi, tau, g, side)
        if hi == tau:
            r_hi = r
            t_hi = t
    return hi, r_hi, t_hi


@kernel_jit_inline
def first_switch(state, pin_allowed, sigma, rho, tt, f_rho, f_t, h, new_rho, new_t, new_f_rho, w, p, k_rho, k_t, evals):
    """The earliest switch of `state` inside the accepted step from sigma to sigma + h.

    Returns ``(kind, tau, rho, t)``: the switching function that fires first, the step
    length at which it does and the state there; kind is -1 (tau inf) if none fires. A
    pinning (SLIP_RATE) counts only while theta > theta_R, else the line would depin at
    once.
    """
    has_theta_r = p[P_LOG_THETAR] > -1e300
    first_kind = -1
    first_tau = math.inf
    first_rho = math.nan
    first_t = math.nan
    for kind in range(N_SWITCHING):
        direction = _direction(kind, state, has_theta_r, pin_allowed)
        if direction == UNWATCHED:
            continue
        g0 = switching(kind, sigma, rho, p)
        g1 = switching(kind, sigma + h, new_rho, p)
        crossed = (g0 <= 0.0 and g1 > 0.0) if direction == RISING else (g0 > 0.0 and g1 <= 0.0)
        if not crossed:
            continue
        tau, r, t = locate(
            kind, sigma, rho, tt, f_rho, f_t, h, new_rho, new_t, new_f_rho, w, p, k_rho, k_t, g0, g1, evals
        )
        if kind == SLIP_RATE and has_theta_r and not angle_margin(sigma + tau, r, p) > 0.0:
            continue
        if tau < first_tau:
            first_kind = kind
            first_tau = tau
            first_rho = r
            first_t = t
    return first_kind, first_tau, first_rho, first_t
