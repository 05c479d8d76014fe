"""The stick-slip state machine of the reduced model: `integrate`, one scene to the end of drying.

A run is a sequence of phases. A contact line that slips, sticks with finite friction, or
keeps one friction (a law that never switches) is integrated by the adaptive DOP853 stepper (`_stepper`) in sigma =
-ln V on (rho = ln R, t) with the vector field of `_model`. A stick phase where the line
creeps (small k_ev) is stiff: rho relaxes to its slow solution at a rate |d f_rho/d rho|
far above that of the evaporation, and DOP853's step would be bounded by its stability
(|d f_rho/d rho| h below about 6), not by its error. There the kernel takes Rodas4 steps
(`_stepper.rosenbrock_step`): from when the rate times the step exceeds `STIFF_ON` until
it falls below `STIFF_OFF` (the hysteresis keeps the choice from flickering). A line that
moves freely (slip, or a law that never switches) on a drop that dries slowly is stiff
too: it dries at a nearly constant angle (the quasi-static, constant-angle mode), and
DOP853 alone ended such runs after 200,000 steps at its stability boundary. A scene
whose free line relaxes faster than `STIFF_SCENE_RATE` per unit of ln V at R0
(`_inputs.free_line_rate`, `method_of`) takes Rodas4 in the other states as well, once
a phase has taken `STIFF_PHASE_STEPS` stiff DOP853 steps: the short slips between stick
phases keep DOP853, whose order-7 dense output locates the next pinning more accurately.
Where the scene's drop dries slowly (`angular_slips`), a slip's state variable is z =
ln(theta_e / theta) instead of rho (`_model`), converted at its switches; the table
holds rho.
``info[I_METHOD]`` records the scene's choice and ``info[I_STIFF_STEPS]`` the Rodas4
steps. A line whose theta_R is theta_e never pins (`pinning_possible`). After every
accepted step `_events.first_switch` locates the earliest switch of Eq. 10 inside it (on
the step's dense output), and the run goes on in the other state from there (`_next_state`),
with the friction weight the law gives that state (`_model.friction_weight`): the state
machine knows no law by name. A truly pinned line (stick weight 0, alpha = inf) keeps its
radius, and its stick phase is solved in closed form (`pinned_stick_phase`). When the
stick-slip cycles accumulate towards the innermost ring, their limit is extrapolated
(`accumulation`), or taken as the rings' end where the line depins next to it
(`rings_end`), and the line slips from there to the end. Where the scene's cycles
are finer than ``q[Q_CYCLE_RESOLUTION]`` R (Eq. 15, `cycles_fine`), the first full cycle
is resolved and the rest averaged: the line is held at theta_R in closed form
(`held_phase`) down to `held_end`, and slips from there without pinning again. A run
whose resolved cycles are about to reach ``q[Q_MAX_EVENTS]`` (`EVENT_RESERVE` events
left, at a depinning) averages the cycles beyond in the same way, instead of ending there.

Every sample is a table row (columns ``COL_*`` of `_layout`); at a switch two rows share
sigma, the old state's and the new one's.

Right-hand-side evaluations, as `_model` defines them and ``info[I_RHS_EVALS]`` counts
them: 11 per trial DOP853 step (5 per Rodas4 step, whose analytic Jacobian is not
counted) and one more when it is accepted (the derivative at its end, where the next step
starts); one per stored sample (its second derivative; none for a pinned line); one at
deposition, and at a switch one for each state's slope there (only the new state's when a
pinned line depins); and, in a step inside which a switch fires, three for the extra
stages of its dense output (none after a Rodas4 step), on which the switch is first
located, and 11 (5) for each trial length at which the step is re-taken to refine it
(`_events.locate_with`).
"""

from __future__ import annotations

import math

import numpy as np

from ._events import DOP853, RODAS4, first_switch
from ._layout import (
    ACCUMULATED,
    AVERAGED_AT_EVENT_LIMIT,
    AVERAGED_FINE,
    COL_D2RHO,
    COL_DRHO,
    COL_RHO,
    COL_SIGMA,
    COL_STATE,
    COL_TIME,
    COMPLETED,
    CONSTANT,
    I_AVG_CAUSE,
    I_EVENTS,
    I_METHOD,
    I_OUTCOME,
    I_R_ACC,
    I_R_AVG,
    I_REFUSED,
    I_REJECTED,
    I_RETRIES,
    I_RHS_EVALS,
    I_RTOL_USED,
    I_STEPS,
    I_STIFF_STEPS,
    I_T_ACC,
    I_T_AVG,
    MAX_EVENTS,
    MAX_STEPS,
    N_COLS,
    N_INFO,
    P_ANGULAR,
    P_B,
    P_FREE_RATE,
    P_LOG_THETA0,
    P_LOG_THETAR,
    P_SWITCHES,
    P_THETAE2,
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
    RODAS4_IN_EVERY_STATE,
    RODAS4_IN_STICK,
    SLIP,
    STICK,
    STIFF_SCENE_RATE,
    kernel_jit,
    kernel_jit_inline,
)
from ._model import (
    angle_margin,
    friction_weight,
    log_theta_slope,
    rho_jacobian,
    rho_slope,
    rhs,
    second_derivative,
    state_rho,
    state_variable,
    stick_rate_margin,
)
from ._stepper import N_DENSE, N_STAGES_EXTENDED, adaptive_step

INITIAL_STEP = 1e-3
# |d f_rho / d rho| h at a step's start above which a stick phase takes Rodas4 steps, and
# below which it goes back to DOP853 (whose stability boundary on the negative real axis is
# near 6; a Rodas4 step costs half the evaluations of a DOP853 step)
STIFF_ON = 4.0
STIFF_OFF = 2.0
# stiff DOP853 steps after which a slipping (or constant-friction) line takes Rodas4 too
STIFF_PHASE_STEPS = 200
# ln(theta_e / theta_R), in units of rtol, below which a slip under theta_R takes Rodas4 at once
NARROW_SLIP = 1000.0
# switching events left of ``q[Q_MAX_EVENTS]`` at which a depinning begins the averaged cycles:
# pinnings and depinnings alternate, so one of the last two events before the limit depins
EVENT_RESERVE = 2
# a depinning within this many accumulation_rtol R of the rings' end ends the cycles (`rings_end`)
RINGS_END_NEAR = 10.0
# B theta_e^4 above which slips take the angular state variable (`angular_slips`)
ANGULAR_FROM = 1e4


@kernel_jit
def initial_state(p):
    """The state at deposition: slip if the angle is at or below theta_R or would rise in stick.

    A friction law that does not switch keeps the line in the constant-friction state.
    """
    if p[P_SWITCHES] == 0.0:
        return CONSTANT
    if p[P_LOG_THETAR] > -1e300 and angle_margin(0.0, 0.0, p) <= 0.0:
        return SLIP
    if stick_rate_margin(0.0, 0.0, p) > 0.0:
        return SLIP
    return STICK


@kernel_jit
def _room(table, n):
    """The table, doubled if it is full at `n` rows."""
    if n == table.shape[0]:
        bigger = np.empty((2 * table.shape[0], N_COLS))
        for i in range(n):  # element loops: a slice assignment here costs seconds of compiling
            for j in range(N_COLS):
                bigger[i, j] = table[i, j]
        table = bigger
    return table


@kernel_jit
def _record(table, n, sigma, y, tt, state, f_y, w, p, evals):
    """Append a sample at state variable y with slope f_y (growing the table when full); return the table and count.

    The table holds rho = ln R and its derivatives whatever the phase's coordinates
    (`_model.state_rho`). The second derivative costs one evaluation; a pinned line (w = 0)
    records zero slopes.
    """
    table = _room(table, n)
    table[n, COL_SIGMA] = sigma
    table[n, COL_RHO] = state_rho(sigma, y, p)
    table[n, COL_TIME] = tt
    table[n, COL_STATE] = state
    if w == 0.0:
        table[n, COL_DRHO] = 0.0
        table[n, COL_D2RHO] = 0.0
    else:
        table[n, COL_DRHO] = rho_slope(f_y, p)
        table[n, COL_D2RHO] = second_derivative(sigma, y, w, p)
        evals[0] += 1
    return table, n + 1


@kernel_jit
def pinned_stick_phase(sigma, rho, tt, sigma_end, p):
    """End of a pinned stick phase (stick weight 0, alpha = inf) in closed form.

    R stays fixed and theta = theta_0 V / R^3 falls with V until it reaches theta_R. Returns
    the phase's final (sigma, t) and whether the line depins (False: the drop dries pinned).
    """
    if p[P_LOG_THETAR] > -1e300:
        sigma_new = p[P_LOG_THETA0] - p[P_LOG_THETAR] - 3.0 * rho
    else:
        sigma_new = sigma_end
    depins = sigma_new < sigma_end
    if not depins:
        sigma_new = sigma_end
    # dt/dsigma = V / R with R fixed
    tt += math.exp(-rho) * (math.exp(-sigma) - math.exp(-sigma_new))
    return sigma_new, tt, depins


@kernel_jit
def accumulation(last_radii, count, radius, acc_rtol):
    """Note a depinning at `radius`; return the new depinning count and R_S, or NaN.

    Near the innermost ring the stick-slip cycles shrink geometrically towards an
    accumulation point R_S. Once a full cycle moves the line by less than acc_rtol R, R_S is
    extrapolated from the last three depinning radii by Aitken's delta-squared process.
    ``last_radii`` holds them, oldest first, and is updated in place.
    """
    last_radii[0] = last_radii[1]
    last_radii[1] = last_radii[2]
    last_radii[2] = radius
    count += 1
    if count < 3 or not last_radii[1] - last_radii[2] < acc_rtol * last_radii[2]:
        return count, math.nan
    d1 = last_radii[0] - last_radii[1]
    d2 = last_radii[1] - last_radii[2]
    if d1 > d2 > 0.0:
        return count, last_radii[2] - d2 * d2 / (d1 - d2)
    return count, last_radii[2]


@kernel_jit
def angular_slips(p):
    """Whether the scene's slips take the angular state variable z = ln(theta_e / theta): B theta_e^4 > `ANGULAR_FROM`.

    Near a pinning theta_e^2 - theta^2 is ~1 / (12 B theta_e^2 R), and the slip rate's
    margin, whose slope in ln R is ~B theta_e^4 R, inherits from rho the rounding of the
    difference of the squares: at k_ev = 1e-8 and 1e-10 (theta_R = theta_e / 2) the ring
    radii moved with the tolerance by up to 6e-6 without converging. In z the gap is
    -theta_e^2 expm1(-2 z), exact to rounding. Above ~k_ev = 1e-6 (B theta_e^4 < 1e4) rho
    is as accurate (at k_ev 1e-3 both gave the radii within 3.2e-9) and keeps the runs'
    bits there: the default and the paper's scenes.
    """
    return p[P_B] * p[P_THETAE2] * p[P_THETAE2] > ANGULAR_FROM


@kernel_jit
def rings_end(sigma, rho, radius, acc_rtol, p):
    """R_h = exp(`held_end`) where a depinning at theta_R lies within `RINGS_END_NEAR` acc_rtol R of it, else NaN.

    The cycles accumulate at R_h = exp(held_end), where a slip from theta_R stops raising
    the angle (Eq. 20's R_S; where the extrapolation of `accumulation` fires, it agrees with
    R_h to 13 digits). Closer than that, the next cycles move the line by less than the
    steps resolve: the next slip found no pinning, or one at rounding level, and whether the
    rule of `accumulation` fired depended on it (at k_ev 6e-9, theta_R = 0.94 theta_e, the
    last depinning lay 1.4e-7 R above R_h).
    """
    if not abs(angle_margin(sigma, rho, p)) < 1e-9:
        return math.nan
    end = held_end(rho, p)
    if not end < rho:
        return math.nan
    r_h = math.exp(end)
    return r_h if radius - r_h < RINGS_END_NEAR * acc_rtol * radius else math.nan


@kernel_jit
def pinning_possible(p):
    """Whether a slipping line can pin: not where theta_R is theta_e (to 1e-12).

    A pinning needs theta > theta_R while the angle never exceeds theta_e. At theta_R =
    theta_e a stiff slipping line keeps d theta/dt ~ 0 at theta ~ theta_e, and every
    crossing of the slip rate's zero would be located only to be refused.
    """
    return p[P_LOG_THETAR] < 0.5 * math.log(p[P_THETAE2]) - 1e-12


@kernel_jit
def cycles_fine(p, resolution):
    """Whether the scene's stick-slip cycles move the line by less than `resolution` R (Eq. 15).

    A cycle moves a line that slips back to theta_e by Delta L = R (1 - (theta_R /
    theta_e)^(1/3)) (`reduced.theory.ring_spacing`).
    """
    if not pinning_possible(p) or p[P_LOG_THETAR] < -1e300:
        return False
    return -math.expm1((p[P_LOG_THETAR] - 0.5 * math.log(p[P_THETAE2])) / 3.0) < resolution


@kernel_jit
def slip_is_narrow(p, rtol):
    """Whether ln(theta_e / theta_R) is below `NARROW_SLIP` rtol, for a line that can pin.

    A stiff slip below theta_R that DOP853 takes at its stability boundary oscillates by
    about 50 rtol in ln theta (5e-3 at rtol 1e-4); where theta_R was within that of
    theta_e, theta rose above theta_e (INVARIANT_BROKEN: 4 of 400 random scenes at alpha
    below 0.04, rtol 1e-4, ln(theta_e / theta_R) 5 to 21 rtol). Such a slip takes Rodas4
    at once (`_method`); at the default rtol, 1e-10, no scene that can pin is this narrow.
    """
    if not pinning_possible(p) or p[P_LOG_THETAR] < -1e300:
        return False
    return 0.5 * math.log(p[P_THETAE2]) - p[P_LOG_THETAR] < NARROW_SLIP * rtol


@kernel_jit
def held_end(rho, p):
    """ln R where a line held at theta_R stops being held: there a free slip no longer raises theta.

    Held, the line recedes at d rho / d sigma = -1/3; it is held while a free slip at
    theta_R would recede faster (3 (1/4 + B X) w_slip > 1, X = theta_R^2 (theta_e^2 -
    theta_R^2) R), which holds down to R_h = (1 / (3 w_slip) - 1/4) / (B theta_R^2
    (theta_e^2 - theta_R^2)). Returns max(ln R_h, -inf) and never more than `rho`.
    """
    theta_r2 = math.exp(2.0 * p[P_LOG_THETAR])
    numerator = 1.0 / (3.0 * p[P_W_SLIP]) - 0.25
    denominator = p[P_B] * theta_r2 * (p[P_THETAE2] - theta_r2)
    if not numerator > 0.0 or not denominator > 0.0:
        return rho
    return min(rho, math.log(numerator / denominator))


@kernel_jit
def held_phase(table, n, sigma, rho, tt, sigma_end, p):
    """The cycle-averaged line held at theta_R from a depinning (sigma, rho, t), in closed form.

    Where the stick-slip cycles are finer than the resolution (`cycles_fine`), the line is
    averaged over them: it stays at the depinning angle theta_R, rho = rho_d - (sigma -
    sigma_d) / 3, with dt/dsigma = V / R, until `held_end` (or the end of drying). At every
    sigma the full staircase of cycles lies between this line (the depinnings, theta =
    theta_R) and the pinnings (theta at most theta_e), within one cycle's Delta L of it.
    Samples are stored as slip every 0.05 in sigma; returns the table, the count and the
    end (sigma, rho, t).
    """
    rho_h = held_end(rho, p)
    sigma_h = min(sigma + 3.0 * (rho - rho_h), sigma_end)
    pieces = max(1, int(math.ceil((sigma_h - sigma) / 0.05)))
    scale = 1.5 * math.exp(-rho - sigma)
    for i in range(pieces + 1):
        delta = (sigma_h - sigma) * i / pieces
        table = _room(table, n)
        table[n, COL_SIGMA] = sigma + delta
        table[n, COL_RHO] = rho - delta / 3.0
        table[n, COL_TIME] = tt - scale * math.expm1(-2.0 * delta / 3.0)
        table[n, COL_STATE] = SLIP
        table[n, COL_DRHO] = -1.0 / 3.0
        table[n, COL_D2RHO] = 0.0
        n += 1
    delta = sigma_h - sigma
    return table, n, sigma_h, rho - delta / 3.0, tt - scale * math.expm1(-2.0 * delta / 3.0)


@kernel_jit
def method_of(p):
    """How a scene is integrated (``info[I_METHOD]``): Rodas4 where stick phases are stiff, or where any phase is.

    A scene whose freely moving line relaxes faster than `STIFF_SCENE_RATE` per unit of
    ln V at R0 (`_inputs.free_line_rate`) takes the stiff method in every state: its
    slipping line dries at a nearly constant angle, and an explicit step would be bounded
    by stability over the whole run (for about rate / 2 steps).
    """
    return RODAS4_IN_EVERY_STATE if p[P_FREE_RATE] > STIFF_SCENE_RATE else RODAS4_IN_STICK


@kernel_jit_inline
def _method(family, state, narrow_slip, method, stiff_count, sigma, rho, f_rho, h, w, p):
    """The method a phase takes next, its count of stiff steps and the step: Rodas4 where it is stiff, else DOP853.

    A phase is stiff from when |d f_rho/d rho| h exceeds `STIFF_ON` until it falls below
    `STIFF_OFF`. A stick phase takes Rodas4 there at once; a phase of another state, in a
    scene of the family (`method_of`) that allows it, only after `STIFF_PHASE_STEPS` stiff
    DOP853 steps, so that the short slips between stick phases keep the more accurate
    DOP853 (and its order-7 dense output, on which the next pinning is located). In a
    scene with `narrow_slip` (`slip_is_narrow`), a slip that cannot pin now, its angle at
    or below theta_R and falling (d ln theta / d sigma = -1 - 3 f_rho < 0: past
    `held_end`, where the rings end), takes Rodas4 at once too.

    Returns the method, the count and the step length: a stiff DOP853 step (of a phase
    that may take Rodas4, before it does) is cut to
    `STIFF_ON` / |d f_rho/d rho|, inside DOP853's stability region. Near its boundary (6)
    the embedded error estimate misses a fast transient: from theta_0 = 0.988 theta_e on a
    free line (alpha = 0, k_ev = 1.4e-9, rate 1.7e7), a first step at |J| h = 5.3 was
    accepted at rtol 1e-4 overshooting ln R by 6.5e-4 (the angle 2e-3 above theta_e).
    """
    if state != STICK and family == RODAS4_IN_STICK:
        return DOP853, stiff_count, h
    rate = -rho_jacobian(sigma, rho, w, p)[0]
    stiffness = rate * h
    if method == RODAS4:
        return (RODAS4 if stiffness > STIFF_OFF else DOP853), stiff_count, h
    if stiffness <= STIFF_ON:
        return DOP853, stiff_count, h
    if state == STICK or stiff_count >= STIFF_PHASE_STEPS:
        return RODAS4, stiff_count, h
    if state == SLIP and narrow_slip and log_theta_slope(f_rho, p) < 0.0 and not angle_margin(sigma, rho, p) > 0.0:
        return RODAS4, stiff_count, h
    return DOP853, stiff_count + 1, STIFF_ON / rate


@kernel_jit_inline
def _step(method, sigma, rho, tt, f_rho, f_t, h, w, p, rtol, atol, k_rho, k_t, evals):
    """One accepted adaptive step of `method`: (status, h, h_next, rejected, rho, t, f_rho, f_t) at its end."""
    return adaptive_step(method == RODAS4, sigma, rho, tt, f_rho, f_t, h, w, p, rtol, atol, k_rho, k_t, evals)


@kernel_jit_inline
def _advance(
    method,
    state,
    pin_allowed,
    sigma,
    rho,
    tt,
    f_rho,
    f_t,
    h,
    h_of_state,
    w,
    p,
    rtol,
    atol,
    k_rho,
    k_t,
    dense_rho,
    dense_t,
    evals,
    refused,
):
    """One accepted step of `state`, cut short at the first switch inside it.

    Returns (status, rejected trials, whether a switch fired, and sigma, rho, t, the slope
    (f_rho, f_t) of the old state and the next step length there). ``h_of_state`` keeps
    the accepted step of each state, to restart its next phase with.
    """
    status, h, h_next, step_rejected, new_rho, new_t, new_f_rho, new_f_t = _step(
        method, sigma, rho, tt, f_rho, f_t, h, w, p, rtol, atol, k_rho, k_t, evals
    )
    if status != COMPLETED:
        return status, step_rejected, False, sigma, rho, tt, f_rho, f_t, h
    h_of_state[state] = h
    kind, tau, rho_tau, t_tau = first_switch(
        method, state, pin_allowed, sigma, rho, tt, f_rho, f_t, h, new_rho, new_t, new_f_rho, new_f_t,
        w, p, k_rho, k_t, dense_rho, dense_t, evals, refused,
    )  # fmt: skip
    if kind < 0:
        return status, step_rejected, False, sigma + h, new_rho, new_t, new_f_rho, new_f_t, h_next
    sigma = sigma + tau
    f_rho, f_t = rhs(sigma, rho_tau, w, p)  # the old state's slope, for its last sample
    evals[0] += 1
    return status, step_rejected, True, sigma, rho_tau, t_tau, f_rho, f_t, h


@kernel_jit_inline
def _next_state(state, sigma, rho, tt, depinning_radii, depinnings, q, p, info):
    """The state after a switch out of `state`; a depinning is noted for the accumulation rules.

    The cycles have accumulated where `accumulation` extrapolates their limit, or where the
    line depins at theta_R within `RINGS_END_NEAR` accumulation_rtol of `held_end`, the
    radius below which a slip from theta_R no longer raises the angle: R_S is that radius.

    Returns the new state, the depinning count and whether the switches have accumulated
    (then R_S and its time are written into ``info``).
    """
    if state != STICK:
        return STICK, depinnings, False
    radius = math.exp(rho)
    depinnings, r_acc = accumulation(depinning_radii, depinnings, radius, q[Q_ACC_RTOL])
    if math.isnan(r_acc) and depinnings >= 2:
        r_acc = rings_end(sigma, rho, radius, q[Q_ACC_RTOL], p)
    if math.isnan(r_acc):
        return SLIP, depinnings, False
    info[I_R_ACC] = r_acc
    info[I_T_ACC] = tt
    return SLIP, depinnings, True


@kernel_jit_inline
def _work_space():
    """The stages of a step, its dense output's coefficients, and the evaluation counter."""
    stages = (np.empty(N_STAGES_EXTENDED), np.empty(N_STAGES_EXTENDED))
    return stages[0], stages[1], np.empty(N_DENSE), np.empty(N_DENSE), np.zeros(1, dtype=np.int64)


@kernel_jit
def integrate(p, q):
    """Integrate one scene to the end of drying.

    ``p`` and ``q`` are the parameter and numerics vectors (``P_*``, ``Q_*`` of `_layout`).
    Returns the sample table (rows: sigma, rho, t, state, drho/dsigma, d2rho/dsigma2) and
    the info vector (outcome, steps, events, rejected steps, accumulation radius and time,
    right-hand-side evaluations).
    """
    rtol = q[Q_RTOL]
    atol = q[Q_ATOL]
    max_step = q[Q_MAX_STEP]
    sigma_end = q[Q_SIGMA_END]
    max_steps = int(q[Q_MAX_STEPS])
    max_events = int(q[Q_MAX_EVENTS])
    pinned_stick = p[P_W_STICK] == 0.0

    info = np.zeros(N_INFO)
    info[I_R_ACC] = np.nan
    info[I_T_ACC] = np.nan
    info[I_R_AVG] = np.nan
    info[I_T_AVG] = np.nan
    table = np.empty((256, N_COLS))
    # Counters and flags passed to compiled functions start as np.int64 / np.bool_: numba
    # types a literal 0 or True by its value and compiles a specialisation for it.
    n = np.int64(0)
    k_rho, k_t, dense_rho, dense_t, evals = _work_space()
    refused = np.zeros(1, dtype=np.int64)  # depinnings refused on the quasi-static line (`first_switch`)

    # a slip phase takes the angular state variable z = ln(theta_e / theta) (`_model.state_rho`):
    # near a pinning theta_e^2 - theta^2 is ~1 / (B R), and rho would hold it only to its
    # rounding times ~B
    p_slip = p.copy()
    p_slip[P_ANGULAR] = 1.0 if angular_slips(p) else 0.0
    sigma = 0.0
    tt = 0.0
    state = initial_state(p)
    pp = p_slip if state == SLIP else p
    y = state_variable(sigma, 0.0, pp)  # the state variable: rho, or z in slip
    w = friction_weight(state, p)
    f_rho, f_t = rhs(sigma, y, w, pp)
    evals[0] += 1
    table, n = _record(table, n, sigma, y, tt, state, f_rho, w, pp, evals)

    steps = 0
    events = 0
    rejected = 0
    h = min(INITIAL_STEP, max_step)
    h_of_state = np.full(3, h)  # last accepted step of each state, to restart a phase with
    pin_allowed = np.bool_(pinning_possible(p))
    fine = np.bool_(cycles_fine(p, q[Q_CYCLE_RESOLUTION]))
    narrow_slip = np.bool_(slip_is_narrow(p, rtol))
    depinning_radii = np.zeros(3)
    depinnings = np.int64(0)
    method = DOP853
    family = method_of(p)
    stiff_steps = 0
    stiff_count = 0
    outcome = COMPLETED

    while sigma < sigma_end:
        if steps >= max_steps:
            outcome = MAX_STEPS
            break
        if events >= max_events:
            outcome = MAX_EVENTS
            break
        if state == STICK and pinned_stick:
            sigma, tt, switched = pinned_stick_phase(sigma, y, tt, sigma_end, p)
            steps += 1
            table, n = _record(table, n, sigma, y, tt, state, 0.0, 0.0, p, evals)
            if not switched:
                break
        else:
            h = min(h, max_step, sigma_end - sigma)
            method, stiff_count, h = _method(family, state, narrow_slip, method, stiff_count, sigma, y, f_rho, h, w, pp)
            status, step_rejected, switched, sigma, y, tt, f_rho, f_t, h = _advance(
                method, state, pin_allowed, sigma, y, tt, f_rho, f_t, h, h_of_state, w, pp, rtol, atol,
                k_rho, k_t, dense_rho, dense_t, evals, refused,
            )  # fmt: skip
            rejected += step_rejected
            if status != COMPLETED:
                outcome = status
                break
            steps += 1
            stiff_steps += method == RODAS4
            table, n = _record(table, n, sigma, y, tt, state, f_rho, w, pp, evals)
        if switched:
            events += 1
            rho = state_rho(sigma, y, pp)
            state, depinnings, accumulated = _next_state(state, sigma, rho, tt, depinning_radii, depinnings, q, p, info)
            if accumulated:
                pin_allowed = False
                outcome = ACCUMULATED
            stiff_count = 0
            # after one full cycle, if the cycles are fine or the run would reach its event limit
            at_limit = events >= max_events - EVENT_RESERVE
            if not accumulated and state == SLIP and (fine or at_limit) and depinnings >= 2:
                info[I_R_AVG] = math.exp(rho)
                info[I_T_AVG] = tt
                info[I_AVG_CAUSE] = AVERAGED_FINE if fine else AVERAGED_AT_EVENT_LIMIT
                table, n, sigma, rho, tt = held_phase(table, n, sigma, rho, tt, sigma_end, p)
                pin_allowed = False
                # the line leaves the quasi-static held line: where its slip is stiff, Rodas4 at once
                stiff_count = STIFF_PHASE_STEPS
            pp = p_slip if state == SLIP else p
            y = state_variable(sigma, rho, pp)
            w = friction_weight(state, p)
            h = h_of_state[state]
            method = DOP853
            f_rho, f_t = rhs(sigma, y, w, pp)
            evals[0] += 1
            # the new state's first sample keeps rho itself: a round trip through z could
            # move it by its rounding, above the old state's last sample
            table, n = _record(table, n, sigma, rho, tt, state, rho_slope(f_rho, pp), w, p, evals)

    info[I_OUTCOME] = outcome
    info[I_STEPS] = steps
    info[I_EVENTS] = events
    info[I_REJECTED] = rejected
    info[I_RHS_EVALS] = evals[0]
    info[I_METHOD] = family
    info[I_STIFF_STEPS] = stiff_steps
    info[I_REFUSED] = refused[0]
    info[I_RTOL_USED] = rtol
    info[I_RETRIES] = 0.0
    return table[:n], info
