"""What a run of the kernel returns, read by name: `KernelRun`, its outcome sentence and its invariant check."""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ..contract.outcome import Outcome
from ..contract.rings import stick_phase_bounds
from ._layout import (
    ACCUMULATED,
    AVERAGED_FINE,
    COL_D2RHO,
    COL_DRHO,
    COL_RHO,
    COL_SIGMA,
    COL_STATE,
    COL_TIME,
    COMPLETED,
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
    INVARIANT_BROKEN,
    Q_ATOL,
    Q_RTOL,
    RODAS4_IN_EVERY_STATE,
    RODAS4_IN_STICK,
    kernel_jit,
)
from ._machine import integrate

#: how many times, and by what factor, `integrate_checked` tightens rtol and atol where a
#: run breaks the invariants: from the loosest rtol `reduced.Numerics` allows, 1e-2, to 1e-4
RETRIES = 2
RETRY_FACTOR = 0.1

#: the name of each integration method (``info[I_METHOD]``, `_machine.method_of`), as results record it
METHOD_NAMES = {
    RODAS4_IN_STICK: "DOP853, Rodas4 in stiff stick phases",
    RODAS4_IN_EVERY_STATE: "DOP853, Rodas4 in stiff phases of every state (stiff free line)",
}

#: the members of `Outcome` by code: an enum call costs 1 us
_OUTCOMES = {int(member): member for member in Outcome}


def outcome_of(code) -> Outcome:
    """The `Outcome` member of a code."""
    code = int(code)
    return _OUTCOMES[code] if code in _OUTCOMES else Outcome(code)


def outcome_message(code, time, sigma, rho, accumulation_radius, accumulation_time, steps, events) -> str:
    """A sentence saying how a run ended, and where (the last sample's t, sigma = -ln V and rho = ln R)."""
    where = f"at t={time:.6g}, V={math.exp(-sigma):.3g}, R={math.exp(rho):.6g}"
    if code == COMPLETED:
        return f"completed: dried {where}"
    if code == ACCUMULATED:
        return (
            f"completed: stick-slip switches accumulated at R_S={accumulation_radius:.8g}"
            f" (t={accumulation_time:.6g}); the line slipped from there and dried {where}"
        )
    return f"{outcome_of(code).message} after {int(steps)} steps and {int(events)} switching events, {where}"


def averaging_message(radius, time, cause=AVERAGED_FINE) -> str:
    """The sentence saying that the stick-slip cycles inside R were averaged, and why, or "" if they were not."""
    if math.isnan(radius):
        return ""
    why = (
        "finer than the cycle resolution (Eq. 15)"
        if int(cause) == AVERAGED_FINE
        else "beyond the limit of switching events (Numerics.max_events)"
    )
    return (
        f"; the stick-slip cycles, {why}, were averaged from"
        f" R={radius:.8g} (t={time:.6g}): the line held at theta_R, no rings resolved inside"
    )


def retry_message(rtol_used, retries) -> str:
    """The sentence saying that a run was integrated again with tighter tolerances (`integrate_checked`), or ""."""
    if not retries > 0:
        return ""
    return (
        f"; its invariants broke at the given tolerances, so it was integrated again with"
        f" rtol and atol tightened {RETRY_FACTOR ** -int(retries):.0f} times (rtol={rtol_used:.3g})"
    )


def message_of(last: list, numbers: list) -> str:
    """`outcome_message` from a run's last sample row and info vector, both as Python lists."""
    return (
        outcome_message(
            int(numbers[I_OUTCOME]), last[COL_TIME], last[COL_SIGMA], last[COL_RHO],
            numbers[I_R_ACC], numbers[I_T_ACC], numbers[I_STEPS], numbers[I_EVENTS],
        )
        + averaging_message(numbers[I_R_AVG], numbers[I_T_AVG], numbers[I_AVG_CAUSE])
        + retry_message(numbers[I_RTOL_USED], numbers[I_RETRIES])
    )  # fmt: skip


class KernelRun(NamedTuple):
    """One run of the kernel: the sample table and the info vector, with named views of both.

    At each switch two samples share sigma: the old state's and the new one's.
    """

    table: np.ndarray
    info: np.ndarray

    @property
    def log_volume(self) -> np.ndarray:
        """ln(V / V0) of every sample."""
        return -self.table[:, COL_SIGMA]

    @property
    def log_radius(self) -> np.ndarray:
        """ln(R / R0) of every sample."""
        return self.table[:, COL_RHO]

    @property
    def time(self) -> np.ndarray:
        """t / tau_ev of every sample."""
        return self.table[:, COL_TIME]

    @property
    def state(self) -> np.ndarray:
        """The contact-line state code of every sample (float, as the table stores it)."""
        return self.table[:, COL_STATE]

    @property
    def slope(self) -> np.ndarray:
        """d ln R / d ln V of every sample, in its state."""
        return -self.table[:, COL_DRHO]

    @property
    def curvature(self) -> np.ndarray:
        """d2 ln R / d (ln V)2 of every sample, in its state."""
        return self.table[:, COL_D2RHO]

    @property
    def outcome(self) -> Outcome:
        return outcome_of(self.info[I_OUTCOME])

    @property
    def steps(self) -> int:
        return int(self.info[I_STEPS])

    @property
    def events(self) -> int:
        """Switches between stick and slip."""
        return int(self.info[I_EVENTS])

    @property
    def rejected_steps(self) -> int:
        return int(self.info[I_REJECTED])

    @property
    def rhs_evaluations(self) -> int:
        return int(self.info[I_RHS_EVALS])

    @property
    def method(self) -> str:
        """How the run was integrated: a name of `METHOD_NAMES`."""
        return METHOD_NAMES[int(self.info[I_METHOD])]

    @property
    def stiff_steps(self) -> int:
        """Steps taken with Rodas4 (the others with DOP853, or in closed form for a pinned line)."""
        return int(self.info[I_STIFF_STEPS])

    @property
    def refused_depinnings(self) -> int:
        """Depinnings by the stick rate refused in stiff stick phases, where the quasi-static line's angle fell.

        Nonzero where the stiff line lay on its quasi-static line, within its error of the
        stick rate's zero (a small alpha): the line stayed in stick there.
        """
        return int(self.info[I_REFUSED])

    @property
    def accumulation_radius(self) -> float:
        """R_S where the stick-slip switches accumulated, NaN if they did not."""
        return float(self.info[I_R_ACC])

    @property
    def accumulation_time(self) -> float:
        return float(self.info[I_T_ACC])

    @property
    def averaged_radius(self) -> float:
        """R from which the stick-slip cycles, finer than the cycle resolution, were averaged; NaN if not."""
        return float(self.info[I_R_AVG])

    @property
    def averaged_time(self) -> float:
        return float(self.info[I_T_AVG])

    @property
    def drying_time(self) -> float:
        return float(self.table[-1, COL_TIME])

    def message(self) -> str:
        """`outcome_message` of this run."""
        return message_of(self.table[-1].tolist(), self.info.tolist())  # Python floats format faster

    def stick_phases(self) -> tuple[np.ndarray, np.ndarray]:
        """First and last sample index of each stick phase."""
        return stick_phase_bounds(self.table[:, COL_STATE])


@kernel_jit
def _python_max3(a, b, c):
    """``max(a, b, c)`` as Python computes it (the first of equals; NaN only where Python keeps it)."""
    m = a
    if b > m:
        m = b
    if c > m:
        m = c
    return m


@kernel_jit
def invariant_error(table, log_theta_0, log_theta_e):
    """How far a solution breaks the model's invariants: 0 for an exact one.

    With theta_0 <= theta_e the line only recedes (both terms of Eq. 9 are negative while
    theta < theta_e) and the angle never rises above theta_e (at theta = theta_e it falls).
    Returns the larger of the largest rise of ln R and of theta / theta_e - 1 beyond
    round-off (measured: 0 at every rtol <= 1e-6 over 150 random scenes; at rtol = 1e-2,
    rises of 0.2 in ln R broke 11 of 600, see `integrate_checked`); NaN if a sample is NaN.
    """
    rise = 0.0
    for j in range(1, table.shape[0]):
        d = table[j, COL_RHO] - table[j - 1, COL_RHO]
        if math.isnan(d) or math.isnan(rise):
            rise = math.nan
        elif d > rise:
            rise = d
    top = -math.inf
    for j in range(table.shape[0]):
        value = log_theta_0 - table[j, COL_SIGMA] - 3.0 * table[j, COL_RHO]
        if math.isnan(value) or math.isnan(top):
            top = math.nan
        elif value > top:
            top = value
    return _python_max3(rise, math.expm1(top - log_theta_e) - 1e-12, 0.0)


@kernel_jit
def check_invariants(table, info, log_theta_0, log_theta_e, rtol):
    """Mark a run that completed but breaks the invariants by more than 10 rtol as INVARIANT_BROKEN."""
    outcome = info[I_OUTCOME]
    if outcome == COMPLETED or outcome == ACCUMULATED:
        if invariant_error(table, log_theta_0, log_theta_e) > 10.0 * rtol:
            info[I_OUTCOME] = INVARIANT_BROKEN


@kernel_jit
def integrate_checked(p, q, log_theta_0, log_theta_e):
    """`integrate` with `check_invariants`; where the invariants break, again with tighter tolerances.

    A run that breaks them (the line advances, the angle rises above theta_e, by more
    than 10 rtol) is run again with rtol and atol tightened by `RETRY_FACTOR`, at most
    `RETRIES` times; ``info[I_RTOL_USED]`` records the rtol of the result. Only loose
    tolerances need it: at rtol 1e-2, 11 of 600 random scenes (k_ev down to 1e-10) broke
    them, in slips late in drying where a step of that error moves ln R by 0.2; every one
    held at 1e-3. A run that still breaks them ends as INVARIANT_BROKEN.
    """
    table, info = integrate(p, q)
    check_invariants(table, info, log_theta_0, log_theta_e, q[Q_RTOL])
    if info[I_OUTCOME] != INVARIANT_BROKEN:
        return table, info
    tighter = q.copy()
    for retry in range(1, RETRIES + 1):
        if info[I_OUTCOME] != INVARIANT_BROKEN:
            break
        tighter[Q_RTOL] *= RETRY_FACTOR
        tighter[Q_ATOL] *= RETRY_FACTOR
        table, info = integrate(p, tighter)
        check_invariants(table, info, log_theta_0, log_theta_e, tighter[Q_RTOL])
        info[I_RETRIES] = retry
    return table, info


def ring_values(log_radius_pin, log_radius_depin, sigma_pin, sigma_depin):
    """Pinning and depinning radius and solute fraction of stick phases, from ln R and sigma at their ends.

    The deposited fraction at volume V is (1 - sqrt V)^2 (Eq. 13 integrated); NumPy takes
    the exponentials, for every caller alike.
    """
    radius_pin = np.exp(log_radius_pin)
    radius_depin = np.exp(log_radius_depin)
    solute = (1.0 - np.exp(-0.5 * sigma_depin)) ** 2 - (1.0 - np.exp(-0.5 * sigma_pin)) ** 2
    return radius_pin, radius_depin, solute
