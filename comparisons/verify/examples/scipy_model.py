"""An adapter example: the paper's model written from its equations with scipy's `solve_ivp`.

This is how an external solver joins the suite: compute with whatever you have, then
return the protocol's time series (`comparisons.verify.protocol`) built with the public
result builder `reduced.contract.make_dataset` and the public attributes
(`provenance_attrs`, `outcome_attrs`). It shares nothing with the reduced model's compiled
kernel: only the scene and the result schema.

In the paper's units (lengths R0, volumes V0, times tau_ev = V0/|dV/dt(0)|):

- Eq. 2:  V = (theta/theta_0) R^3, so theta = theta_0 V / R^3;
- Eq. 3:  dV/dt = -R;
- Eq. 9:  (1 + k_cl) dR/dt = R (dV/dt) / (4 V) + m theta (theta^2 - theta_e^2) / (6 C theta_e^3 k_ev),
  with m = V0^(1/3)/R0 = (pi theta_0 / 4)^(1/3) (tau_re = eta V0^(1/3)/(gamma theta_e^3) = k_ev tau_ev);
- Eq. 10: k_cl = alpha while theta > theta_R and dtheta/dt <= 0 (stick), else 0 (slip);
  alpha = inf holds R fixed in stick;
- the deposit (Eqs. 11, 12): solute from r0 reaches the line at V = r0^4, so the fraction
  deposited by volume V is 1 - (2 sqrt(V) - V).

The state (ln R, ln V) is integrated by LSODA (rtol 1e-11) phase by phase; a phase ends
at an event: theta = theta_R (stick to slip), dtheta/dt = 0 falling with theta > theta_R
(slip to stick), dtheta/dt = 0 rising in stick (stick to slip), or V = `END_VOLUME`.
``resolution`` tightens rtol as 1e-11 / resolution^4.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp

from reduced.contract import (
    STATE_ATTRS,
    STATE_SLIP,
    STATE_STICK,
    Outcome,
    make_dataset,
    outcome_attrs,
    provenance_attrs,
    series_attrs,
)

#: the run ends when V/V0 falls to this
END_VOLUME = 1e-12
#: a run with more stick/slip switches than this ends there (an accumulation of micro-rings)
MAX_SWITCHES = 400
SAMPLES_PER_PHASE = 80


def _rates(scene, radius, volume, stick):
    """dR/dt and dV/dt (Eqs. 3, 9) in the state `stick`."""
    theta = scene.theta_0 * volume / radius**3
    dvolume = -radius
    if stick and math.isinf(scene.alpha):
        return 0.0, dvolume, theta
    k_cl = scene.alpha if stick else 0.0
    mobility = (math.pi * scene.theta_0 / 4.0) ** (1.0 / 3.0) / (6.0 * scene.C * scene.theta_e**3 * scene.k_ev)
    dradius = (radius * dvolume / (4.0 * volume) + mobility * theta * (theta**2 - scene.theta_e**2)) / (1.0 + k_cl)
    return dradius, dvolume, theta


def _angle_rate(scene, radius, volume, stick):
    dradius, dvolume, theta = _rates(scene, radius, volume, stick)
    return theta * (dvolume / volume - 3.0 * dradius / radius)


def _phase(rhs, t, y, rtol, events, stick):
    """One phase by LSODA to its first event.

    An event function that starts a phase at zero (the slip after the last depinning at
    the corner theta = theta_R, R = g(theta_R), where dtheta/dt = 0) can defeat scipy's
    root bracketing; the phase then starts 1e-10 tau_ev later, integrated without events.
    """
    options = {"method": "LSODA", "rtol": rtol, "atol": 1e-14, "args": (stick,)}
    for _ in range(3):
        try:
            return solve_ivp(rhs, (t, 1e3), y, events=events, dense_output=True, **options)
        except ValueError:
            nudge = solve_ivp(rhs, (t, t + 1e-10), y, **options)
            t, y = nudge.t[-1], nudge.y[:, -1]
    raise RuntimeError(f"the events of the phase starting at t={t:.9g} cannot be bracketed")


def simulate(scene, resolution: float = 1.0):
    """The paper's model of a drying drop by scipy's LSODA: a time series in the project's schema."""
    if not resolution > 0:
        raise ValueError(f"resolution={resolution!r} must be > 0")
    rtol = max(1e-11 / resolution**4, 1e-13)

    def rhs(t, y, stick):
        dradius, dvolume, _ = _rates(scene, math.exp(y[0]), math.exp(y[1]), stick)
        return [dradius / math.exp(y[0]), dvolume / math.exp(y[1])]

    def angle(t, y, stick):
        return scene.theta_0 * math.exp(y[1] - 3.0 * y[0]) - scene.theta_r

    def peak(t, y, stick):
        return _angle_rate(scene, math.exp(y[0]), math.exp(y[1]), stick)

    def dried(t, y, stick):
        return y[1] - math.log(END_VOLUME)

    for event, direction in ((angle, -1.0), (dried, -1.0)):
        event.terminal, event.direction = True, direction
    peak.terminal = True

    y = np.array([0.0, 0.0])
    t = 0.0
    stick = scene.theta_0 > scene.theta_r and _angle_rate(scene, 1.0, 1.0, True) <= 0.0
    times, radii, volumes, states = [], [], [], []
    outcome = Outcome.COMPLETED
    for _ in range(MAX_SWITCHES):
        # in stick the phase ends at theta_R or at a rising angle; in slip at a falling angle's peak
        peak.direction = 1.0 if stick else -1.0
        events = (angle, peak, dried) if stick else (peak, dried)
        sol = _phase(rhs, t, y, rtol, events, stick)
        if sol.status < 0:
            raise RuntimeError(f"LSODA failed at t={sol.t[-1]:.6g}: {sol.message}")
        end = sol.t[-1]
        # the integrator's own steps (dense where the drop changes fast) and an even grid
        grid = np.union1d(sol.t, np.linspace(t, end, SAMPLES_PER_PHASE))
        states_y = sol.sol(grid)
        states_y[:, 0], states_y[:, -1] = y, sol.y[:, -1]
        times.append(grid)
        radii.append(np.exp(states_y[0]))
        volumes.append(np.exp(states_y[1]))
        states.append(np.full(grid.size, STATE_STICK if stick else STATE_SLIP, np.int8))
        t, y = end, sol.y[:, -1]
        if sol.status == 0 or sol.t_events[-1].size:  # dried (or ran past t = 1e3)
            break
        if not stick:
            theta = scene.theta_0 * math.exp(y[1] - 3.0 * y[0])
            if theta <= scene.theta_r:  # a peak below theta_R: the angle falls again, still slip
                y = y.copy()
                times[-1], radii[-1], volumes[-1], states[-1] = (
                    a[:-1] for a in (times[-1], radii[-1], volumes[-1], states[-1])
                )
                continue
        stick = not stick
    else:
        outcome = Outcome.MAX_EVENTS
    time, radius, volume = np.concatenate(times), np.concatenate(radii), np.concatenate(volumes)
    theta = scene.theta_0 * volume / radius**3
    deposited = np.clip(1.0 - (2.0 * np.sqrt(volume) - volume), 0.0, 1.0)
    if outcome is Outcome.COMPLETED:
        deposited[-1] = 1.0  # what is still in the drop at the end dries in place
    data = {
        "contact_radius": (("t",), radius, series_attrs("contact_radius")),
        "contact_angle": (("t",), theta, series_attrs("contact_angle")),
        "volume": (("t",), volume, series_attrs("volume")),
        "height": (("t",), 0.5 * theta * radius, series_attrs("height")),
        "state": (("t",), np.concatenate(states), STATE_ATTRS),
        "deposited_fraction": (("t",), deposited, series_attrs("deposited_fraction")),
    }
    attrs = provenance_attrs("scipy-example", "the paper's Eqs. 2, 3, 9, 10 by scipy LSODA", scene, ("numpy", "scipy"))
    attrs.update(outcome_attrs(outcome), numerics_rtol=rtol)
    return make_dataset(data, {"time": (("t",), time, series_attrs("time"))}, attrs)


simulate.model_class = "cap"
