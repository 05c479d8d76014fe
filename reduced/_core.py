"""Compiled kernel of the reduced model: an event-locating 8th-order Runge-Kutta integrator.

Variables. With s = ln(V/V0) and rho = ln(R/R0), Eqs. 2, 3 and 9 become (paper units)

    d rho / d s = (1/4 + B X) / (1 + k_cl),     X = theta^2 (theta_e^2 - theta^2) R,
    d t / d s   = -V / R,                       theta = theta_0 V / R^3,

with B = A / theta_0 and A = `Scene.capillary_speed`. The singular R dV/dt / 4V term of
Eq. 9 becomes the constant 1/4: the equations stay smooth down to V ~ 1e-25, where
the last 1e-12 of the solute is deposited. The kernel integrates in sigma = -s (forward).

Switching (Eq. 10) is located by root-finding on the switching function inside the step
that crosses it: the step is re-taken with trial lengths (Illinois regula falsi), so the
located state carries the integrator's own accuracy. The switching functions are

    stick -> slip:  ln theta - ln theta_R = 0                  (theta falls to theta_R)
                    3 (1/4 + B X) / (1 + alpha) - 1 = 0      (d theta/dt would turn positive)
    slip -> stick:  3 (1/4 + B X) - 1 = 0, falling, with theta > theta_R   (d theta/dt = 0)

since sign(d theta/dt) = sign(3 d rho/ds - 1). With alpha = inf the stick phase is solved in
closed form (R fixed, theta proportional to V).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from . import _dop853
from .contract.outcome import Outcome

_A = np.ascontiguousarray(_dop853.A, dtype=np.float64)
_B = np.ascontiguousarray(_dop853.B, dtype=np.float64)
_C = np.ascontiguousarray(_dop853.C, dtype=np.float64)
_E3 = np.ascontiguousarray(_dop853.E3, dtype=np.float64)
_E5 = np.ascontiguousarray(_dop853.E5, dtype=np.float64)
_N_STAGES = 12

SLIP, STICK, CONSTANT = 0, 1, 2

# outcome codes, as plain integers for the compiled code (`Outcome` is the vocabulary)
COMPLETED = int(Outcome.COMPLETED)
ACCUMULATED = int(Outcome.ACCUMULATED)
MAX_STEPS = int(Outcome.MAX_STEPS)
MAX_EVENTS = int(Outcome.MAX_EVENTS)
STEP_TOO_SMALL = int(Outcome.STEP_TOO_SMALL)
NON_FINITE = int(Outcome.NON_FINITE)

# layout of the parameter vector
P_THETA0, P_THETAE2, P_LOG_THETA0, P_LOG_THETAR, P_B, P_W_STICK, P_ALPHA_INF, P_FRICTION = range(8)
N_PARAMS = 8
# layout of the numerics vector
(Q_RTOL, Q_ATOL, Q_MAX_STEP, Q_SIGMA_END, Q_ACC_RTOL, Q_MAX_STEPS, Q_MAX_EVENTS) = range(7)
N_NUMERICS = 7
# layout of the info vector returned with the samples
I_OUTCOME, I_STEPS, I_EVENTS, I_REJECTED, I_R_ACC, I_T_ACC, I_RHS_EVALS = range(7)
N_INFO = 7

# columns of the sample table
COL_SIGMA, COL_RHO, COL_TIME, COL_STATE, COL_DRHO, COL_D2RHO = range(6)
N_COLS = 6

# error_model="numpy": a trial step that overshoots gives inf or NaN (and is rejected by the
# step-size control) instead of raising ZeroDivisionError inside the kernel.
_jit = numba.njit(cache=True, nogil=True, error_model="numpy")


@_jit
def _terms(sigma, rho, p):
    """theta, X and the partial derivatives of X (see the module docstring)."""
    theta = p[P_THETA0] * math.exp(-sigma - 3.0 * rho)
    big_r = math.exp(rho)
    t2 = theta * theta
    x = t2 * (p[P_THETAE2] - t2) * big_r
    x_sigma = big_r * t2 * (4.0 * t2 - 2.0 * p[P_THETAE2])
    x_rho = big_r * t2 * (11.0 * t2 - 5.0 * p[P_THETAE2])
    return theta, x, x_sigma, x_rho


@_jit
def _drho(sigma, rho, w, p):
    """d rho / d sigma for the friction factor w = 1 / (1 + k_cl)."""
    big_r = math.exp(rho)
    theta = p[P_THETA0] * math.exp(-sigma - rho) / (big_r * big_r)
    t2 = theta * theta
    return -(0.25 + p[P_B] * t2 * (p[P_THETAE2] - t2) * big_r) * w


@_jit
def _rhs(sigma, rho, w, p):
    """(d rho / d sigma, d t / d sigma) with two exponentials."""
    big_r = math.exp(rho)
    v_over_r = math.exp(-sigma - rho)
    theta = p[P_THETA0] * v_over_r / (big_r * big_r)
    t2 = theta * theta
    return -(0.25 + p[P_B] * t2 * (p[P_THETAE2] - t2) * big_r) * w, v_over_r


@_jit
def _rk_step(sigma, rho, tt, f_rho, f_t, h, w, p, k_rho, k_t):
    """One DOP853 step; fills the stage arrays and returns the new state and derivative."""
    k_rho[0] = f_rho
    k_t[0] = f_t
    for s in range(1, _N_STAGES):
        d_rho = 0.0
        d_t = 0.0
        for j in range(s):
            d_rho += _A[s, j] * k_rho[j]
            d_t += _A[s, j] * k_t[j]
        sg = sigma + _C[s] * h
        r = rho + h * d_rho
        k_rho[s], k_t[s] = _rhs(sg, r, w, p)
    acc_rho = 0.0
    acc_t = 0.0
    for s in range(_N_STAGES):
        acc_rho += _B[s] * k_rho[s]
        acc_t += _B[s] * k_t[s]
    new_rho = rho + h * acc_rho
    new_t = tt + h * acc_t
    new_f_rho, new_f_t = _rhs(sigma + h, new_rho, w, p)
    k_rho[_N_STAGES] = new_f_rho
    k_t[_N_STAGES] = new_f_t
    return new_rho, new_t, new_f_rho, new_f_t


@_jit
def _error_norm(h, rho, new_rho, tt, new_t, rtol, atol, k_rho, k_t):
    """scipy's DOP853 error norm."""
    sc_rho = atol + rtol * max(abs(rho), abs(new_rho))
    sc_t = atol + rtol * max(abs(tt), abs(new_t))
    e5r = 0.0
    e5t = 0.0
    e3r = 0.0
    e3t = 0.0
    for s in range(_N_STAGES + 1):
        e5r += _E5[s] * k_rho[s]
        e5t += _E5[s] * k_t[s]
        e3r += _E3[s] * k_rho[s]
        e3t += _E3[s] * k_t[s]
    e5 = (e5r / sc_rho) ** 2 + (e5t / sc_t) ** 2
    e3 = (e3r / sc_rho) ** 2 + (e3t / sc_t) ** 2
    if e5 == 0.0 and e3 == 0.0:
        return 0.0
    return abs(h) * e5 / math.sqrt((e5 + 0.01 * e3) * 2.0)


@_jit
def _switching(kind, sigma, rho, p):
    """Switching functions: 0 angle reaches theta_R, 1 stick rate turns, 2 slip rate turns."""
    if kind == 0:
        return p[P_LOG_THETA0] - sigma - 3.0 * rho - p[P_LOG_THETAR]
    theta = p[P_THETA0] * math.exp(-sigma - 3.0 * rho)
    t2 = theta * theta
    bx = p[P_B] * t2 * (p[P_THETAE2] - t2) * math.exp(rho)
    if kind == 1:
        return 3.0 * (0.25 + bx) * p[P_W_STICK] - 1.0
    return 3.0 * bx - 0.25


@_jit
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


@_jit
def _locate(kind, sigma, rho, tt, f_rho, f_t, h, w, p, k_rho, k_t, g0, g1, new_rho):
    """Step length tau in (0, h] at which switching function `kind` vanishes.

    A first guess comes from the quintic Hermite interpolant of rho over the step (no
    right-hand-side calls); it is then refined by Illinois iterations on the re-taken
    Runge-Kutta step inside a narrow bracket around the guess, widening to the whole
    step only if the guess does not bracket the root.
    """
    d0 = f_rho
    s0 = _second_derivative(sigma, rho, w, p)
    d1 = _drho(sigma + h, new_rho, w, p)
    s1 = _second_derivative(sigma + h, new_rho, w, p)
    lo = 0.0
    hi = 1.0
    g_lo = g0
    g_hi = g1
    side = kind - kind  # 0, typed int64 (see integrate)
    u = 1.0
    for _ in range(60):
        u = (lo * g_hi - hi * g_lo) / (g_hi - g_lo) if g_hi != g_lo else 0.5 * (lo + hi)
        if not (lo < u < hi):
            u = 0.5 * (lo + hi)
        value, _slope = _hermite5(u, h, rho, d0, s0, new_rho, d1, s1)
        g = _switching(kind, sigma + u * h, value, p)
        if g == 0.0 or hi - lo < 1e-12:
            break
        lo, hi, g_lo, g_hi, side = _illinois_step(lo, hi, g_lo, g_hi, u, g, side)
    guess = u * h
    # refine on the true step, starting from a bracket of +-1e-9 h around the guess
    r, _t, _fr, _ft = _rk_step(sigma, rho, tt, f_rho, f_t, guess, w, p, k_rho, k_t)
    g_guess = _switching(kind, sigma + guess, r, p)
    if g_guess == 0.0:
        return guess
    delta = 1e-9 * h
    other = guess + delta if (g_guess > 0.0) == (g0 > 0.0) else guess - delta
    other = min(max(other, 0.0), h)
    r, _t, _fr, _ft = _rk_step(sigma, rho, tt, f_rho, f_t, other, w, p, k_rho, k_t)
    g_other = _switching(kind, sigma + other, r, p)
    if (g_other > 0.0) != (g_guess > 0.0):
        if other > guess:
            lo, hi, g_lo, g_hi = guess, other, g_guess, g_other
        else:
            lo, hi, g_lo, g_hi = other, guess, g_other, g_guess
    else:
        lo, hi, g_lo, g_hi = 0.0, h, g0, g1
    side = kind - kind
    for _ in range(100):
        if hi - lo <= 2e-14 * max(1.0, sigma + hi):
            break
        tau = (lo * g_hi - hi * g_lo) / (g_hi - g_lo) if g_hi != g_lo else 0.5 * (lo + hi)
        if not (lo < tau < hi):
            tau = 0.5 * (lo + hi)
        r, _t, _fr, _ft = _rk_step(sigma, rho, tt, f_rho, f_t, tau, w, p, k_rho, k_t)
        g = _switching(kind, sigma + tau, r, p)
        if g == 0.0:
            return tau
        lo, hi, g_lo, g_hi, side = _illinois_step(lo, hi, g_lo, g_hi, tau, g, side)
    return hi


@_jit
def _second_derivative(sigma, rho, w, p):
    """d^2 rho / d sigma^2 along the solution."""
    _theta, x, x_sigma, x_rho = _terms(sigma, rho, p)
    f = -(0.25 + p[P_B] * x) * w
    return -p[P_B] * w * (x_sigma + x_rho * f)


@_jit
def _record(table, n, sigma, rho, tt, state, w, p):
    """Append a sample (growing the table when full) and return the table and new count."""
    if n == table.shape[0]:
        bigger = np.empty((2 * table.shape[0], N_COLS))
        for i in range(n):  # element loops: a slice assignment here costs seconds of compiling
            for j in range(N_COLS):
                bigger[i, j] = table[i, j]
        table = bigger
    table[n, COL_SIGMA] = sigma
    table[n, COL_RHO] = rho
    table[n, COL_TIME] = tt
    table[n, COL_STATE] = state
    if w == 0.0:
        table[n, COL_DRHO] = 0.0
        table[n, COL_D2RHO] = 0.0
    else:
        table[n, COL_DRHO] = _drho(sigma, rho, w, p)
        table[n, COL_D2RHO] = _second_derivative(sigma, rho, w, p)
    return table, n + 1


@_jit
def integrate(p, q):
    """Integrate one scene to the end of drying.

    Returns the sample table (rows: sigma, rho, t, state, drho/dsigma, d2rho/dsigma2) and
    the info vector (outcome, steps, events, rejected steps, accumulation radius and time,
    right-hand-side evaluations).
    """
    rtol = q[Q_RTOL]
    atol = q[Q_ATOL]
    max_step = q[Q_MAX_STEP]
    sigma_end = q[Q_SIGMA_END]
    acc_rtol = q[Q_ACC_RTOL]
    max_steps = int(q[Q_MAX_STEPS])
    max_events = int(q[Q_MAX_EVENTS])
    w_stick = p[P_W_STICK]
    alpha_inf = p[P_ALPHA_INF] != 0.0
    two_state = p[P_FRICTION] == 0.0
    has_theta_r = p[P_LOG_THETAR] > -1e300

    # Integer constants passed to jitted functions are typed as literals, and each literal
    # value compiles its own specialisation (three _locate's cost seconds): take the
    # switching kinds and the zero count from an array, which numba types as int64.
    kinds = np.arange(3)
    ANGLE, STICK_RATE, SLIP_RATE = kinds[0], kinds[1], kinds[2]
    info = np.zeros(N_INFO)
    info[I_R_ACC] = np.nan
    info[I_T_ACC] = np.nan
    table = np.empty((256, N_COLS))
    n = kinds[0]
    k_rho = np.empty(_N_STAGES + 1)
    k_t = np.empty(_N_STAGES + 1)

    sigma = 0.0
    rho = 0.0
    tt = 0.0
    if not two_state:
        state = CONSTANT
    elif has_theta_r and _switching(ANGLE, 0.0, 0.0, p) <= 0.0:
        state = SLIP
    elif _switching(STICK_RATE, 0.0, 0.0, p) > 0.0:
        state = SLIP
    else:
        state = STICK
    w = 1.0 if state == SLIP else w_stick
    table, n = _record(table, n, sigma, rho, tt, state, w, p)

    steps = 0
    events = 0
    rejected = 0
    evals = 0
    h = min(1e-3, max_step)
    h_of_state = np.full(3, h)  # last accepted step of each state, to restart a phase with
    pin_allowed = True
    depins = np.zeros(3)  # radii of the last three depinnings
    n_depins = 0
    outcome = COMPLETED

    while sigma < sigma_end:
        if steps >= max_steps:
            outcome = MAX_STEPS
            break
        if events >= max_events:
            outcome = MAX_EVENTS
            break
        if state == STICK and alpha_inf:
            # pinned: R fixed, theta = theta_0 V / R^3 falls to theta_R in closed form
            if has_theta_r:
                sigma_new = p[P_LOG_THETA0] - p[P_LOG_THETAR] - 3.0 * rho
            else:
                sigma_new = sigma_end
            terminal = sigma_new >= sigma_end
            if terminal:
                sigma_new = sigma_end
            tt += math.exp(-rho) * (math.exp(-sigma) - math.exp(-sigma_new))
            sigma = sigma_new
            steps += 1
            table, n = _record(table, n, sigma, rho, tt, state, 0.0, p)
            if terminal:
                break
            kinds_hit = 0
        else:
            f_rho = _drho(sigma, rho, w, p)
            f_t = math.exp(-sigma - rho)
            h = min(h, max_step, sigma_end - sigma)
            # one accepted step
            step_rejected = False
            while True:
                new_rho, new_t, _fr, _ft = _rk_step(sigma, rho, tt, f_rho, f_t, h, w, p, k_rho, k_t)
                evals += 12
                err = _error_norm(h, rho, new_rho, tt, new_t, rtol, atol, k_rho, k_t)
                if err < 1.0:
                    if err == 0.0:
                        factor = 10.0
                    else:
                        factor = min(10.0, 0.9 * err ** (-1.0 / 8.0))
                    if step_rejected:
                        factor = min(1.0, factor)
                    h_next = h * factor
                    h_of_state[state] = h
                    break
                rejected += 1
                step_rejected = True
                h *= max(0.2, 0.9 * err ** (-1.0 / 8.0)) if math.isfinite(err) else 0.2
                if h < 1e-14 * max(1.0, sigma):
                    break
            if err >= 1.0:
                outcome = STEP_TOO_SMALL
                break
            if not (math.isfinite(new_rho) and math.isfinite(new_t)):
                outcome = NON_FINITE
                break
            steps += 1
            # switching inside this step?
            tau_hit = 2.0 * h
            kind_hit = -1
            if state == STICK:
                if has_theta_r:
                    g0 = _switching(ANGLE, sigma, rho, p)
                    g1 = _switching(ANGLE, sigma + h, new_rho, p)
                    if g0 > 0.0 and g1 <= 0.0:
                        tau = _locate(ANGLE, sigma, rho, tt, f_rho, f_t, h, w, p, k_rho, k_t, g0, g1, new_rho)
                        if tau < tau_hit:
                            tau_hit = tau
                            kind_hit = 0
                g0 = _switching(STICK_RATE, sigma, rho, p)
                g1 = _switching(STICK_RATE, sigma + h, new_rho, p)
                if g0 <= 0.0 and g1 > 0.0:
                    tau = _locate(STICK_RATE, sigma, rho, tt, f_rho, f_t, h, w, p, k_rho, k_t, g0, g1, new_rho)
                    if tau < tau_hit:
                        tau_hit = tau
                        kind_hit = 1
            elif state == SLIP and pin_allowed:
                g0 = _switching(SLIP_RATE, sigma, rho, p)
                g1 = _switching(SLIP_RATE, sigma + h, new_rho, p)
                if g0 > 0.0 and g1 <= 0.0:
                    tau = _locate(SLIP_RATE, sigma, rho, tt, f_rho, f_t, h, w, p, k_rho, k_t, g0, g1, new_rho)
                    r_at, _t_at, _a, _b = _rk_step(sigma, rho, tt, f_rho, f_t, tau, w, p, k_rho, k_t)
                    if (not has_theta_r) or _switching(ANGLE, sigma + tau, r_at, p) > 0.0:
                        tau_hit = tau
                        kind_hit = 2
            if kind_hit >= 0:
                new_rho, new_t, _fr, _ft = _rk_step(
                    sigma, rho, tt, f_rho, f_t, tau_hit, w, p, k_rho, k_t
                )
                sigma = sigma + tau_hit
            else:
                sigma = sigma + h
                h = h_next
            rho = new_rho
            tt = new_t
            table, n = _record(table, n, sigma, rho, tt, state, w, p)
            kinds_hit = kind_hit + 1
        if kinds_hit == 0 and state == STICK and alpha_inf:
            kinds_hit = 1  # the closed-form stick phase always ends by depinning
        if kinds_hit > 0:
            events += 1
            if state == STICK:
                state = SLIP
                w = 1.0
                # radius change over the last cycle tells how close an accumulation is
                depins[0] = depins[1]
                depins[1] = depins[2]
                depins[2] = math.exp(rho)
                n_depins += 1
                if n_depins >= 3 and depins[1] - depins[2] < acc_rtol * depins[2]:
                    d1 = depins[0] - depins[1]
                    d2 = depins[1] - depins[2]
                    r_acc = depins[2]
                    if d1 > d2 > 0.0:
                        r_acc = depins[2] - d2 * d2 / (d1 - d2)
                    info[I_R_ACC] = r_acc
                    info[I_T_ACC] = tt
                    pin_allowed = False
                    outcome = ACCUMULATED
            else:
                state = STICK
                w = w_stick
            h = h_of_state[state]
            table, n = _record(table, n, sigma, rho, tt, state, w, p)

    info[I_OUTCOME] = outcome
    info[I_STEPS] = steps
    info[I_EVENTS] = events
    info[I_REJECTED] = rejected
    info[I_RHS_EVALS] = evals
    return table[:n], info


@_jit
def _hermite5(u, h, y0, d0, s0, y1, d1, s1):
    """Quintic Hermite interpolant on [0, 1] and its derivative in u."""
    u2 = u * u
    u3 = u2 * u
    u4 = u3 * u
    u5 = u4 * u
    h00 = 1 - 10 * u3 + 15 * u4 - 6 * u5
    h10 = u - 6 * u3 + 8 * u4 - 3 * u5
    h20 = 0.5 * u2 - 1.5 * u3 + 1.5 * u4 - 0.5 * u5
    h01 = 10 * u3 - 15 * u4 + 6 * u5
    h11 = -4 * u3 + 7 * u4 - 3 * u5
    h21 = 0.5 * u3 - u4 + 0.5 * u5
    g00 = -30 * u2 + 60 * u3 - 30 * u4
    g10 = 1 - 18 * u2 + 32 * u3 - 15 * u4
    g20 = u - 4.5 * u2 + 6 * u3 - 2.5 * u4
    g01 = 30 * u2 - 60 * u3 + 30 * u4
    g11 = -12 * u2 + 28 * u3 - 15 * u4
    g21 = 1.5 * u2 - 4 * u3 + 2.5 * u4
    hh = h * h
    value = h00 * y0 + h10 * h * d0 + h20 * hh * s0 + h01 * y1 + h11 * h * d1 + h21 * hh * s1
    slope = g00 * y0 + g10 * h * d0 + g20 * hh * s0 + g01 * y1 + g11 * h * d1 + g21 * hh * s1
    return value, slope


@_jit
def _sigma_at(table, target, hint):
    """Smallest sigma = -ln V at which ln R <= target (ln R is non-increasing in sigma).

    Between stored samples ln R is the quintic Hermite interpolant of the samples' values
    and first two derivatives, inverted by bracketed Newton iterations.
    """
    n = table.shape[0]
    if target >= table[0, COL_RHO]:
        return 0.0, n - 1
    if target < table[n - 1, COL_RHO]:
        return np.inf, n - 1
    # first index hi with rho[hi] <= target; `hint` (the answer for a smaller radius) is an
    # upper bound when queries come in increasing order, and a few steps back find it
    hi = hint if 0 < hint < n and table[hint, COL_RHO] <= target else n - 1
    steps = 0
    while hi > 1 and table[hi - 1, COL_RHO] <= target and steps < 8:
        hi -= 1
        steps += 1
    if hi > 1 and table[hi - 1, COL_RHO] <= target:
        lo = 0
        while hi - lo > 1:  # bisection for the rest
            mid = (lo + hi) // 2
            if table[mid, COL_RHO] <= target:
                hi = mid
            else:
                lo = mid
    a = hi - 1
    s0 = table[a, COL_SIGMA]
    y0 = table[a, COL_RHO]
    y1 = table[hi, COL_RHO]
    h = table[hi, COL_SIGMA] - s0
    if h <= 0.0 or y0 == y1:
        return (table[hi, COL_SIGMA] if y1 <= target else s0), hi
    d0 = table[a, COL_DRHO]
    dd0 = table[a, COL_D2RHO]
    d1 = table[hi, COL_DRHO]
    dd1 = table[hi, COL_D2RHO]
    u_lo = 0.0
    u_hi = 1.0
    u = (y0 - target) / (y0 - y1)
    for _ in range(60):
        value, slope = _hermite5(u, h, y0, d0, dd0, y1, d1, dd1)
        res = value - target
        if res > 0.0:
            u_lo = u
        else:
            u_hi = u
        u_new = u - res / slope if slope < 0.0 else 0.5 * (u_lo + u_hi)
        if not (u_lo <= u_new <= u_hi):
            u_new = 0.5 * (u_lo + u_hi)
        if abs(u_new - u) < 1e-12 or u_hi - u_lo < 1e-12:
            u = u_new
            break
        u = u_new
    return s0 + u * h, hi


@_jit
def fraction_inside(table, radii):
    """Solute fraction deposited inside each radius: F(r) = 2 sqrt(V*) - V* (see deposit.py).

    Radii below the final wetted radius get the undeposited remainder spread uniformly over
    the final disc, so F(0) = 0.
    """
    n = table.shape[0]
    r_end = math.exp(table[n - 1, COL_RHO])
    v_end = math.exp(-table[n - 1, COL_SIGMA])
    rest = 2.0 * math.sqrt(v_end) - v_end
    out = np.empty(radii.size)
    hint = n - 1
    for i in range(radii.size):
        r = radii[i]
        if r < r_end:
            out[i] = rest * (r / r_end) ** 2
            continue
        sigma, hint = _sigma_at(table, math.log(r), hint)
        v_star = math.exp(-sigma)
        out[i] = 2.0 * math.sqrt(v_star) - v_star
    return out
