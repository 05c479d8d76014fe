"""`RosenbrockSolver`: the stiff ROS2 stepper as a py-pde solver, with events located in a step.

Registered under the name ``"rosenbrock"`` when this module is imported (``import
thinfilm`` does), so any py-pde PDE can be solved with it::

    import pde, thinfilm

    eq = pde.CahnHilliardPDE()
    state = pde.ScalarField.random_uniform(pde.CartesianGrid([[0, 32]], 64, periodic=True), -0.1, 0.1)
    result = eq.solve(state, t_range=10, solver="rosenbrock", rtol=1e-6, tracker=["progress"])

It follows py-pde's solver contract (`pde.solvers.SolverBase.make_stepper` returns
``stepper(state, t_start, t_end) -> t``), so py-pde's trackers, storages and controller work
with it. The equations it integrates come from the PDE's ``make_stiff_system(state)`` if it
has one (the thin film: `thinfilm.film.ThinFilmPDE`, with its contact line and an analytic
banded Jacobian), else from py-pde's right-hand side with a sparse finite-difference
Jacobian (`thinfilm.stiff.FiniteDifferenceSystem`).

The stepper does not shorten its steps to the controller's times: it steps past them and
hands back the interpolated state, keeping its own step (dense output); a tracker that
changes the state makes it start again from the changed state. Events of the system are
located to round-off on the step's interpolant; a terminal event ends the run: the stepper
hands back the state at the event, and raises py-pde's `FinishedSimulation` when called
again.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from pde.solvers.base import SolverBase
from pde.trackers.base import FinishedSimulation

from reduced.contract import Outcome, check_choice

from .integrator import METHODS, RosenbrockIntegrator, StepFailure
from .stiff import FiniteDifferenceSystem


class RosenbrockError(RuntimeError):
    """The solver could not go on.

    Attributes
    ----------
    outcome : reduced.contract.Outcome
        Why (MAX_STEPS, STEP_TOO_SMALL or NON_FINITE).
    time : float
        Where it stopped.
    state : ndarray
        The system's state vector there.
    """

    def __init__(self, message, *, outcome: Outcome, time: float, state: np.ndarray):
        super().__init__(message)
        self.outcome = Outcome(outcome)
        self.time = time
        self.state = state


class Snapshot(NamedTuple):
    """The system at a time the stepper handed back: state vector, its derivative, mode."""

    t: float
    y: np.ndarray
    ydot: np.ndarray
    mode: int


class EventRecord(NamedTuple):
    """An event the solver met: time, name, state there, derivative, mode before and after."""

    t: float
    name: str
    y: np.ndarray
    ydot: np.ndarray
    mode_before: int
    mode_after: int
    terminal: bool


def _event_time(func, t_low: float, t_high: float) -> float:
    """The root of `func` between two step ends, to round-off (an event's time)."""
    # imported here: scipy.optimize costs ~0.7 s at start-up, and only a run needs it
    from scipy.optimize import brentq

    return brentq(func, t_low, t_high, xtol=1e-14, rtol=4 * np.finfo(float).eps)


class RosenbrockSolver(SolverBase):
    """py-pde solver: the L-stable Rosenbrock method ROS2 with error control and events.

    Parameters
    ----------
    pde : pde.PDEBase
        The equation. If it has ``make_stiff_system(state)``, that system is integrated
        (its own Jacobian, unknowns beyond the field, events); otherwise py-pde's
        right-hand side with a finite-difference sparse Jacobian.
    backend : str
        py-pde backend of the right-hand side for the finite-difference path.
    rtol, atol : float
        Tolerances of the local error (the system's norm).
    max_steps : int
        Accepted steps after which the run fails (outcome MAX_STEPS).
    jac_sparsity : array_like, optional
        Sparsity pattern of the Jacobian for the finite-difference path (detected at the
        initial state if not given).
    first_step : float, optional
        Initial step (tau_ev); estimated from the right-hand side if not given.
    method : str
        ``"ros2"`` (default) or ``"ros34pw2"`` (`thinfilm.integrator`).

    After a run, ``solver.info`` holds ``steps``, ``rejected_steps``, ``events`` (name and
    time of each) and ``line`` (the system's own unknowns at the last time, e.g. the
    contact radius); ``solver.system`` is the integrated system, ``solver.event_log`` the
    states at the events and ``solver.snapshot`` the state vector at the last time.
    """

    name = "rosenbrock"

    def __init__(
        self,
        pde,
        *,
        backend: str = "auto",
        rtol: float = 1e-5,
        atol: float = 1e-9,
        max_steps: int = 1_000_000,
        jac_sparsity=None,
        first_step: float | None = None,
        method: str = "ros2",
    ):
        super().__init__(pde, backend=backend)
        self.rtol = float(rtol)
        self.atol = float(atol)
        self.max_steps = int(max_steps)
        self.jac_sparsity = jac_sparsity
        self.first_step = first_step
        self.method = check_choice("method", method, METHODS)
        self.system = None
        self.integrator: RosenbrockIntegrator | None = None
        self.snapshot: Snapshot | None = None
        self.event_log: list[EventRecord] = []
        self._pending = None
        self._written = None
        self._finished = None

    # ------------------------------------------------------------------------ py-pde contract
    def make_stepper(self, state, dt=None):
        """The function ``stepper(state, t_start, t_end) -> t`` py-pde's controller calls."""
        self.info.update(steps=0, rejected_steps=0, events=[], stochastic=False, dt_adaptive=True)
        if getattr(self.pde, "is_sde", False):
            raise RuntimeError("the Rosenbrock solver does not support stochastic equations")
        self.first_step = dt if dt is not None else self.first_step
        make_system = getattr(self.pde, "make_stiff_system", None)
        if make_system is not None:
            self.system = make_system(state)
            self.info["backend"] = "the PDE's own stiff system"
        else:
            self._select_backend(state)
            rhs = self.backend.make_pde_rhs(self.pde, state)
            self.system = FiniteDifferenceSystem(rhs, state.data.shape, state.data, 0.0, self.jac_sparsity)
            self.info["jacobian_groups"] = len(self.system.groups)
        self.integrator = None
        self.event_log = []
        self._pending = None
        self._finished = None

        def stepper(state, t_start: float, t_end: float) -> float:
            """Advance `state` from t_start to t_end (or to a terminal event)."""
            return self.advance(state, t_start, t_end)

        return stepper

    # ------------------------------------------------------------------------ the run
    def current(self, state, t: float) -> Snapshot:
        """The system at time `t`, where the stepper last handed back `state` (or started)."""
        if self.snapshot is None or self.snapshot.t != t:
            self._ensure_started(state.data, t)
        return self.snapshot

    def advance(self, state, t_start: float, t_end: float) -> float:
        """Step from t_start until t_end; the state at t_end is written into `state`."""
        data = state.data
        if self._finished is not None and self.snapshot.t == t_start:
            # the run ended at a terminal event, handed back by the previous call: tell the
            # controller now, so that its profiler books the last stretch to the solver
            raise FinishedSimulation(self._finished)
        self._ensure_started(data, t_start)
        integrator = self.integrator
        while True:
            if self._pending is not None:
                t_event, name = self._pending
                if t_event <= t_end:
                    self._pending = None
                    if self._fire(name, t_event):
                        self._hand_back(data, t_event)
                        self._finished = f"{name} at t={t_event:.6g}"
                        return t_event
                    integrator = self.integrator
                    continue
            elif integrator.t < t_end:
                self._step()
                continue
            self._hand_back(data, t_end)
            return t_end

    def _ensure_started(self, data, t: float) -> None:
        """Start the integrator at (t, data) unless it continues from what it handed back."""
        continues = (
            self.integrator is not None
            and self.snapshot is not None
            and self.snapshot.t == t
            and self._written is not None
            and np.array_equal(data, self._written)
        )
        if continues:
            return
        self._pending = None
        self._restart(t, self.system.pack(data), self.first_step)
        self._written = np.array(data, copy=True)

    def _restart(self, t: float, y: np.ndarray, first_step) -> None:
        system = self.system
        self.integrator = RosenbrockIntegrator(system, y, t, self.rtol, self.atol, first_step, self.method)
        integrator = self.integrator
        system.integrator_started(integrator)
        self._events = system.events()
        # the switching values at the start read f at the state (the new dynamics)
        self._g = [event.function(t, integrator.y, integrator.f) for event in self._events]
        system.record_until(integrator, t)
        self.snapshot = Snapshot(t, integrator.y.copy(), integrator.f.copy(), system.mode)

    def _step(self) -> None:
        """One accepted step, and the first event inside it (if any) as pending."""
        integrator, system = self.integrator, self.system
        if self.info["steps"] >= self.max_steps:
            self._fail(Outcome.MAX_STEPS, f"({self.max_steps} steps)", integrator.t, integrator.y)
        system.record_until(integrator, integrator.t)  # the previous step, to its end
        rejected = integrator.n_rejected
        try:
            integrator.step()
        except StepFailure as exc:
            self.info["rejected_steps"] += integrator.n_rejected - rejected
            self._fail(Outcome.STEP_TOO_SMALL, f"({exc})", integrator.t, integrator.y)
        self.info["rejected_steps"] += integrator.n_rejected - rejected
        self.info["steps"] += 1
        if not np.all(np.isfinite(integrator.y)):
            self._fail(Outcome.NON_FINITE, "", integrator.t, integrator.y)
        system.step_accepted(integrator)
        self._locate_events()

    def _locate_events(self) -> None:
        integrator, system = self.integrator, self.system
        if not self._events:
            return
        t_old, t_new = integrator.t_old, integrator.t
        rate = system.trajectory_rate(integrator, t_new)
        candidates = []
        for k, event in enumerate(self._events):
            g_old = self._g[k]
            g_new = event.function(t_new, integrator.y, rate)
            self._g[k] = g_new
            crossed = (g_old > 0.0 >= g_new) if event.direction < 0 else (g_old < 0.0 <= g_new)
            if crossed:

                def g(s, function=event.function):
                    return function(s, integrator.dense(s), system.trajectory_rate(integrator, s))

                g_start = g(t_old)
                if (g_start > 0.0) == (g_new > 0.0) and g_start != 0.0:
                    # the step's own rate (a secant, say) puts the crossing at its start
                    t_event = t_old
                else:
                    t_event = _event_time(g, t_old, t_new)
                candidates.append((t_event, event.name))
        if candidates:
            self._pending = min(candidates)  # the earliest; a tie goes to the name sorting first

    def _fire(self, name: str, t: float) -> bool:
        """Act on the event `name` at t; True if it ends the run."""
        integrator, system = self.integrator, self.system
        inside = t < integrator.t
        # a run that goes on starts from a step of the method to t (`stepped_state`); one
        # that ends does so where the event's function, on the interpolant, is zero
        y = integrator.stepped_state(t) if inside else integrator.y.copy()
        ydot = integrator.dense_derivative(t)
        mode_before = system.mode
        y_after, terminal = system.handle_event(name, t, y, ydot)
        if terminal and inside:
            y = integrator.dense(t)
        system.record_until(integrator, t, None if terminal else y)
        self.event_log.append(EventRecord(t, name, y, ydot, mode_before, system.mode, terminal))
        self.info["events"].append((name, float(t)))
        if terminal:
            self.snapshot = Snapshot(t, y, ydot, mode_before)
            return True
        self._restart(t, y_after, integrator.h)
        # the state is continuous through the event: keep the interpolant's derivative
        self.snapshot = Snapshot(t, y_after.copy(), ydot, system.mode)
        return False

    def _hand_back(self, data, t: float) -> None:
        """Write the state at t (interpolated inside the current step) into the field data."""
        integrator, system = self.integrator, self.system
        if self.snapshot is None or self.snapshot.t != t:
            if t < integrator.t:
                y, ydot = integrator.dense(t), integrator.dense_derivative(t)
            else:
                y, ydot = integrator.y.copy(), integrator.f.copy()
            system.record_until(integrator, t)
            self.snapshot = Snapshot(t, y, ydot, system.mode)
        system.unpack(self.snapshot.y, data)
        self._written = np.array(data, copy=True)
        self.info["line"] = system.line_info(self.snapshot.y)
        self.info["dt_last"] = integrator.t - integrator.t_old

    def _fail(self, outcome: Outcome, detail: str, t: float, y: np.ndarray):
        detail = f" {detail}" if detail else ""
        raise RosenbrockError(
            f"{outcome.message}{detail} at {self.system.describe(t, y)}", outcome=outcome, time=t, state=y.copy()
        )


__all__ = ["EventRecord", "RosenbrockError", "RosenbrockSolver", "Snapshot"]
