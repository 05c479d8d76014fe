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


class _Equations:
    """Eqs. 3 and 9 in time for one scene, the switching events of Eq. 10, and the weights of its friction law."""

    def __init__(self, scene: Scene, final_volume: float, deadline: float):
        self.a_cap = scene.capillary_speed
        self.theta_0, self.theta_e2, self.theta_r = scene.theta_0, scene.theta_e**2, scene.theta_r
        law = scene.friction_law
        self.w_slip, self.w_stick, self.w_constant = law.weights(scene.alpha)  # w = 1 / (1 + k_cl) of each state
        self.switches = law.switches(scene.alpha)
        self.final_volume = final_volume
        self.deadline = deadline

    def drdt(self, v, r, w):
        theta = self.theta_0 * v / r**3
        return (-(r * r) / (4.0 * v) + self.a_cap * theta * (theta * theta - self.theta_e2)) * w

    def rhs(self, t, y, w):
        if _time.perf_counter() > self.deadline:
            raise _Timeout
        return [-y[1], self.drdt(y[0], y[1], w)]

    def dtheta_sign(self, y, w):
        # theta = theta_0 V / R^3: dtheta/dt ~ dV/dt / V - 3 dR/dt / R
        v, r = y
        return -r / v - 3.0 * self.drdt(v, r, w) / r

    def angle(self, y) -> float:
        return self.theta_0 * y[0] / y[1] ** 3

    def angle_reaches_theta_r(self, t, y, w):
        return self.angle(y) - self.theta_r

    def stick_rate_turns(self, t, y, w):
        return self.dtheta_sign(y, self.w_stick)

    def slip_rate_turns(self, t, y, w):
        return self.dtheta_sign(y, self.w_slip)

    def dried(self, t, y, w):
        return y[0] - self.final_volume

    def starts_stuck(self, y) -> bool:
        return self.switches and self.angle(y) > self.theta_r and self.dtheta_sign(y, self.w_stick) <= 0

    def phase(self, stick: bool) -> tuple[float, list]:
        """The friction weight and the watched events of a phase."""
        if not self.switches:
            w, events = self.w_constant, [self.dried]
        elif stick:
            w = self.w_stick
            events = [self.stick_rate_turns, self.dried] + ([self.angle_reaches_theta_r] if self.theta_r > 0 else [])
        else:
            w, events = self.w_slip, [self.slip_rate_turns, self.dried]
        return (1e-300 if w == 0.0 else w), events  # pinned: dR/dt = 0 (keeps the same code path)


# the events end the integration, each in its direction (solve_ivp reads these attributes)
for _event, _direction in (
    (_Equations.angle_reaches_theta_r, -1),
    (_Equations.stick_rate_turns, 1),
    (_Equations.slip_rate_turns, -1),
    (_Equations.dried, -1),
):
    _event.terminal = True
    _event.direction = _direction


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
    eq = _Equations(scene, final_volume, _time.perf_counter() + timeout)
    y = np.array([1.0, 1.0])
    t = 0.0
    stick = eq.starts_stuck(y)
    radius_pin = [1.0] if stick else []
    nfev = 0
    status = "completed"
    for _ in range(max_events):
        w, events = eq.phase(stick)
        try:
            with np.errstate(all="ignore"):
                sol = solve_ivp(eq.rhs, (t, math.inf), y, method=method, rtol=rtol, atol=atol, events=events, args=(w,))
        except _Timeout:
            status = "timeout"
            break
        except (ValueError, RuntimeError, ZeroDivisionError, FloatingPointError) as err:
            status = f"failed: {err}"
            break
        nfev += sol.nfev
        status, event, t, y = _first_event(sol, events, t, y)
        if status != "completed" or event == eq.dried:
            break
        if event == eq.slip_rate_turns:
            if eq.angle(y) > eq.theta_r:
                stick = True
                radius_pin.append(float(y[1]))
            else:
                # the angle turns below theta_R: the line keeps slipping; step past the root
                t, y = _nudge(eq.rhs, t, y, w)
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


def _first_event(sol, events, t, y):
    """(status, the event that ended the integration, and t, y there) of a `solve_ivp` solution."""
    if sol.status == -1:
        return f"failed: {sol.message}", None, t, y
    fired = [i for i, te in enumerate(sol.t_events) if te.size]
    if not fired:
        return "failed: integration ended without an event", None, t, y
    which = min(fired, key=lambda i: sol.t_events[i][0])
    return "completed", events[which], float(sol.t_events[which][0]), sol.y_events[which][0].copy()


class _Timeout(Exception):
    """Raised from the right-hand side when a run exceeds its wall-time budget."""


def _nudge(rhs, t, y, w):
    """A tiny explicit step past an event root that does not switch the state."""
    dt = 1e-9 * max(1.0, t)
    f = np.asarray(rhs(t, y, w))
    return t + dt, y + dt * f
