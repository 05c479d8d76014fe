"""The obvious implementation of the reduced model: `scipy.integrate.solve_ivp` in time.

State (V, R) over t with Eq. 3 and Eq. 9, k_cl from Eq. 10, and the switches as
`solve_ivp` events (terminal, with direction), restarting the integration in the new
state after each one. This is the baseline the compiled kernel of `reduced` is measured
against; it stops at `final_volume` (the R dV/dt / 4V term makes time integration
singular as V -> 0), after the last ring has formed in every scene used here.
"""

from __future__ import annotations

import math
import time as _time

import numpy as np
from scipy.integrate import solve_ivp

from reduced import Scene


def solve_ivp_rings(
    scene: Scene,
    method: str = "LSODA",
    rtol: float = 1e-8,
    atol: float = 1e-12,
    final_volume: float = 1e-8,
    max_events: int = 10_000,
    timeout: float = 60.0,
) -> dict:
    """Pinning radii of one run of the model integrated with `solve_ivp` events.

    Returns a dict with ``radius_pin`` (array, outermost first), ``ring_count``, ``nfev``
    (right-hand-side calls), ``status`` ("completed", "failed: <message>" or "timeout").
    """
    a_cap = scene.capillary_speed
    theta_0, theta_e2, theta_r = scene.theta_0, scene.theta_e**2, scene.theta_r
    law = scene.friction_law
    w_slip, w_stick, w_constant = law.weights(scene.alpha)  # w = 1 / (1 + k_cl) of each state

    def drdt(v, r, w):
        theta = theta_0 * v / r**3
        return (-(r * r) / (4.0 * v) + a_cap * theta * (theta * theta - theta_e2)) * w

    deadline = _time.perf_counter() + timeout

    def rhs(t, y, w):
        if _time.perf_counter() > deadline:
            raise _Timeout
        return [-y[1], drdt(y[0], y[1], w)]

    def dtheta_sign(y, w):
        # theta = theta_0 V / R^3: dtheta/dt ~ dV/dt / V - 3 dR/dt / R
        v, r = y
        return -r / v - 3.0 * drdt(v, r, w) / r

    def angle_reaches_theta_r(t, y, w):
        return theta_0 * y[0] / y[1] ** 3 - theta_r

    def stick_rate_turns(t, y, w):
        return dtheta_sign(y, w_stick)

    def slip_rate_turns(t, y, w):
        return dtheta_sign(y, w_slip)

    def dried(t, y, w):
        return y[0] - final_volume

    for event, direction in (
        (angle_reaches_theta_r, -1),
        (stick_rate_turns, 1),
        (slip_rate_turns, -1),
        (dried, -1),
    ):
        event.terminal = True
        event.direction = direction

    two_state = law.switches(scene.alpha)
    y = np.array([1.0, 1.0])
    t = 0.0
    theta = scene.theta_0
    if not two_state:
        stick = False
    else:
        stick = theta > theta_r and dtheta_sign(y, w_stick) <= 0
    radius_pin = [1.0] if stick else []
    nfev = 0
    status = "completed"
    for _ in range(max_events):
        if not two_state:
            w, events = w_constant, [dried]
        elif stick:
            w = w_stick
            events = [stick_rate_turns, dried] + ([angle_reaches_theta_r] if theta_r > 0 else [])
        else:
            w, events = w_slip, [slip_rate_turns, dried]
        if w == 0.0:
            w = 1e-300  # pinned: dR/dt = 0 (keeps the same code path)
        try:
            with np.errstate(all="ignore"):
                sol = solve_ivp(rhs, (t, math.inf), y, method=method, rtol=rtol, atol=atol, events=events, args=(w,))
        except _Timeout:
            status = "timeout"
            break
        except (ValueError, RuntimeError, ZeroDivisionError, FloatingPointError) as err:
            status = f"failed: {err}"
            break
        nfev += sol.nfev
        if sol.status == -1:
            status = f"failed: {sol.message}"
            break
        fired = [i for i, te in enumerate(sol.t_events) if te.size]
        if not fired:
            status = "failed: integration ended without an event"
            break
        which = min(fired, key=lambda i: sol.t_events[i][0])
        event = events[which]
        t = float(sol.t_events[which][0])
        y = sol.y_events[which][0].copy()
        if event is dried:
            break
        if event is slip_rate_turns:
            if theta_0 * y[0] / y[1] ** 3 > theta_r:
                stick = True
                radius_pin.append(float(y[1]))
            else:
                # the angle turns below theta_R: the line keeps slipping; step past the root
                t, y = _nudge(rhs, t, y, w)
        else:
            stick = False
    else:
        status = "failed: max_events reached"
    return {
        "radius_pin": np.array(radius_pin),
        "ring_count": len(radius_pin),
        "nfev": nfev,
        "status": status,
        "method": method,
    }


class _Timeout(Exception):
    """Raised from the right-hand side when a run exceeds its wall-time budget."""


def _nudge(rhs, t, y, w):
    """A tiny explicit step past an event root that does not switch the state."""
    dt = 1e-9 * max(1.0, t)
    f = np.asarray(rhs(t, y, w))
    return t + dt, y + dt * f
