"""`simulate`: one thin-film run of a scene, with the two-state contact line switched by events.

The run is a sequence of phases. Each phase integrates the film at one contact-line
friction k_cl (`thinfilm.film.friction_of` of the line's state) with a fresh
`RosenbrockIntegrator` until an event: the end of drying (V = volume_end) or a stick/slip
switch of Eq. 10, both located by root finding on the integrator's interpolant.
`ThinFilmDriver` runs the phases and fills a `RunRecord`; `thinfilm.dataset.build_dataset`
turns the record into the result.
"""

from __future__ import annotations

import time as _time
from typing import NamedTuple

import numpy as np

from reduced.contract import (
    STATE_CONSTANT,
    STATE_NAMES,
    STATE_SLIP,
    STATE_STICK,
    Outcome,
    check_integer,
    ring_table,
)

from . import kernels
from .dataset import build_dataset
from .film import ThinFilmPDE, friction_of
from .integrator import RosenbrockIntegrator, StepFailure
from .model import ThinFilmModel
from .numerics import ThinFilmNumerics
from .record import RunRecord
from .settings import check_scene, resolve

#: the events that end a phase; "end" sorts before "switch", so it wins a tie
END, SWITCH = "end", "switch"


class ThinFilmError(RuntimeError):
    """A run that could not go on.

    Attributes
    ----------
    outcome : reduced.contract.Outcome
        Why it stopped (MAX_STEPS, STEP_TOO_SMALL or NON_FINITE).
    time : float
        Where it stopped (tau_ev).
    state : ndarray
        The state vector of `ThinFilmPDE` there.
    dataset : xarray.Dataset or None
        What was computed up to `time` (set by `simulate`).
    """

    def __init__(self, message, *, outcome: Outcome, time, state, dataset=None):
        super().__init__(message)
        self.outcome = Outcome(outcome)
        self.time = time
        self.state = state
        self.dataset = dataset


class PhaseEnd(NamedTuple):
    """Where a phase stopped: the event's time, state, interpolant derivative and kind."""

    t: float
    y: np.ndarray
    ydot: np.ndarray
    kind: str
    next_step: float


def _event_time(func, t_low: float, t_high: float) -> float:
    """The root of `func` between two step ends, to round-off (an event's time)."""
    # imported here: scipy.optimize costs ~0.7 s at start-up, and only a run needs it
    from scipy.optimize import brentq

    return brentq(func, t_low, t_high, xtol=1e-14, rtol=4 * np.finfo(float).eps)


class ThinFilmDriver:
    """Runs the phases of one run and records them: samples, counters, deposit, outcome.

    Parameters
    ----------
    film : ThinFilmPDE
        The right-hand side (with its scene and model).
    record : RunRecord
        Filled in place; its numerics set the tolerances, output and step limit.
    progress_bar : tqdm-like, optional
        Advanced to the per mille of the volume evaporated, from 1000 at volume_end.
    """

    def __init__(self, film: ThinFilmPDE, record: RunRecord, progress_bar=None):
        self.film = film
        self.record = record
        self.scene = film.scene
        self.model = film.model
        self.numerics = record.numerics
        self.progress_bar = progress_bar
        self.next_output = self.numerics.output_interval

    # ------------------------------------------------------------------------ the run
    def run(self) -> None:
        """Integrate to volume_end; raises ThinFilmError (with .dataset unset) on failure."""
        film, record = self.film, self.record
        y = film.initial_state()
        t = 0.0
        state = self.initial_state_code(y)
        record.add_sample(t, y, state, film.rhs(y, friction_of(self.scene, state)))
        record.substrate[-1] += y[film.i_deposit]  # the line cell's initial solute, at R0
        first_step = None
        while True:
            end = self.phase(t, y, state, first_step)
            t, y, first_step = end.t, end.y, end.next_step
            if end.kind == END:
                record.outcome = Outcome.COMPLETED
                record.message = (
                    f"{Outcome.COMPLETED.message} to V = volume_end = {self.numerics.volume_end:g}"
                    f" at t={t:.6g}, R={y[film.i_radius]:.6g}"
                )
                return
            state = STATE_SLIP if state == STATE_STICK else STATE_STICK
            record.switching_events += 1
            # the film's lab-frame flux is continuous through a switch: same derivative
            record.add_sample(t, y, state, end.ydot)

    def phase(self, t: float, y: np.ndarray, state: int, first_step: float | None) -> PhaseEnd:
        """Integrate from (t, y) at the friction of `state` until the next event.

        Records the samples and the deposit up to the event, and the sample at the event
        in the old state (the caller adds the new state's).
        """
        integrator = RosenbrockIntegrator(
            self.film, y, t, friction_of(self.scene, state), self.numerics.rtol, self.numerics.atol, first_step
        )
        try:
            t_stop, kind = self.integrate_to_event(integrator, y, state)
        finally:
            self.record.rejected_steps += integrator.n_rejected
        y_event = integrator.dense(t_stop) if t_stop < integrator.t else integrator.y.copy()
        self.deposit_step(integrator, y_event)
        ydot_event = integrator.dense_derivative(t_stop)
        self.record.add_sample(t_stop, y_event, state, ydot_event)
        return PhaseEnd(t_stop, y_event, ydot_event, kind, integrator.h)

    def integrate_to_event(self, integrator: RosenbrockIntegrator, y: np.ndarray, state: int) -> tuple[float, str]:
        """Step until a step holds an event; returns its time and kind (END or SWITCH).

        Every step without an event is sampled, laid on the substrate and reported; the
        step holding the event is sampled up to the event only and left to `phase`.
        """
        switching = state != STATE_CONSTANT
        g_old = self.switch_function(y, state) if switching else 0.0
        while True:
            self.step(integrator, state)
            event, g_old = self.locate_event(integrator, state, g_old)
            self.sample_step(integrator, state, integrator.t if event is None else event[0], event is None)
            if event is not None:
                return event
            self.deposit_step(integrator, integrator.y)
            self.report_progress(integrator.y)

    def step(self, integrator: RosenbrockIntegrator, state: int) -> None:
        """One accepted integrator step, or a ThinFilmError with the shared outcome."""
        numerics = self.numerics
        if self.record.steps >= numerics.max_steps:
            raise self.failure(Outcome.MAX_STEPS, f"({numerics.max_steps} steps)", integrator.t, integrator.y, state)
        try:
            integrator.step()
        except StepFailure as exc:
            raise self.failure(Outcome.STEP_TOO_SMALL, f"({exc})", integrator.t, integrator.y, state) from None
        self.record.steps += 1
        if not np.all(np.isfinite(integrator.y)):
            raise self.failure(Outcome.NON_FINITE, "", integrator.t, integrator.y, state)

    def failure(self, outcome: Outcome, detail: str, t: float, y: np.ndarray, state: int) -> ThinFilmError:
        """The error of a run that cannot go on, with the outcome's sentence and the place."""
        detail = f" {detail}" if detail else ""
        return ThinFilmError(
            f"{outcome.message}{detail} at {self.describe(t, y, state)}", outcome=outcome, time=t, state=y
        )

    # ------------------------------------------------------------------------ events
    def locate_event(
        self, integrator: RosenbrockIntegrator, state: int, g_old: float
    ) -> tuple[tuple[float, str] | None, float]:
        """The first event inside the last step, if any, and the switch function at its end.

        Two events: the end of drying (V = volume_end) and, unless the friction is
        constant, a zero crossing of `switch_function` in the direction that leaves
        `state` (downwards in stick, upwards in slip). Both are located to round-off on
        the step's interpolant.
        """
        film, volume_end = self.film, self.numerics.volume_end
        t_old, t_new, y_new = integrator.t_old, integrator.t, integrator.y
        candidates = []
        if y_new[film.i_volume] <= volume_end:
            t_end = _event_time(lambda s: integrator.dense(s, film.i_volume) - volume_end, t_old, t_new)
            candidates.append((t_end, END))
        g_new = g_old
        if state != STATE_CONSTANT:
            g_new = self.switch_function(y_new, state, self.trajectory_rate(integrator, t_new))
            crossed = (g_old > 0.0 >= g_new) if state == STATE_STICK else (g_old < 0.0 <= g_new)
            if crossed:
                t_switch = _event_time(
                    lambda s: self.switch_function(integrator.dense(s), state, self.trajectory_rate(integrator, s)),
                    t_old,
                    t_new,
                )
                candidates.append((t_switch, SWITCH))
        return (min(candidates) if candidates else None), g_new

    def switch_function(self, y, state: int, ydot=None) -> float:
        """min(theta - theta_R, -dtheta/dt): positive exactly where Eq. 10 says stick.

        The rate is that of the current state's dynamics (``ydot``, by default f(y)); a
        stick phase ends when this crosses zero downwards, a slip phase when it crosses
        zero upwards. theta is the measured angle (`ThinFilmModel.angle`) throughout,
        except in the rising-angle branch of the stick state, which reads the apparent
        angle theta_0 V / R^3. That branch stands for a line that creeps inwards faster
        than the drop drains; the apparent angle sees exactly that. The film-measured
        angles also carry the film's capillary relaxation after every change of state
        and after the start, a damped oscillation of relative size ~1e-5 about their
        trend: read by that branch, it unpinned the line just after every pinning
        (measured with angle="fit": bursts of rings 6e-5 R0 apart, and one at t = 1e-4).
        Right after depinning the fitted angle also dips: at k_ev = 1e-4 it first rises
        4e-5 rad above theta_R, falls and only then recovers, and that first maximum
        pinned the line 3e-3 R0 inside the ring it had just left. A slip phase therefore
        ends only at a maximum above theta_R + pin_margin (`ThinFilmModel`); the
        reduced model's maxima lie near theta_e, far above, and are not moved.
        """
        film = self.film
        k_cl = friction_of(self.scene, state)
        theta = film.angle(y)
        if state == STATE_STICK:
            measure = "volume" if self.model.angle != "volume" else None
            return min(theta - self.scene.theta_r, -film.angle_rate(y, k_cl, ydot, measure=measure))
        # a slip phase ends at a maximum of the angle at least pin_margin above theta_R
        margin = self.model.pin_margin
        return min(theta - self.scene.theta_r - margin, -film.angle_rate(y, k_cl, ydot))

    def trajectory_rate(self, integrator: RosenbrockIntegrator, t: float) -> np.ndarray:
        """dy/dt of the computed trajectory in the last step, for the switching rule.

        The interpolant's derivative (f at the step ends) for the fitted and apparent
        angles; the secant of the step for the local angle: it reads the line cell, the
        stiffest, where f at a computed state is biased by the stiff residual (measured:
        grad theta . f = +0.23 rad/tau_ev while the local angle was flat, so a slip phase
        never met its maximum).
        """
        if self.model.angle == "local" and integrator.t > integrator.t_old:
            return (integrator.y - integrator.y_old) / (integrator.t - integrator.t_old)
        return integrator.dense_derivative(t)

    def initial_state_code(self, y) -> int:
        """The contact-line state at deposition: stick unless Eq. 10 says slip already."""
        if self.scene.friction == "constant":
            return STATE_CONSTANT
        return STATE_STICK if self.switch_function(y, STATE_STICK) > 0.0 else STATE_SLIP

    # ------------------------------------------------------------------------ bookkeeping
    def sample_step(self, integrator: RosenbrockIntegrator, state: int, t_stop: float, inclusive: bool) -> None:
        """Record the output samples of the last step up to `t_stop`, from its interpolant.

        A sample due exactly at `t_stop` is taken here only if `inclusive` (no event
        there): an event's own samples are recorded by `phase` and `run`.
        """
        record, interval = self.record, self.numerics.output_interval
        while self.next_output < t_stop or (inclusive and self.next_output == t_stop):
            t = self.next_output
            record.add_sample(t, integrator.dense(t), state, integrator.dense_derivative(t))
            self.next_output += interval

    def deposit_step(self, integrator: RosenbrockIntegrator, y_new: np.ndarray) -> None:
        """Lay the solute deposited during the last step, up to `y_new`, where it was left.

        The step's deposit (the exact increment of D) is shared among the faces in
        proportion to the trapezoidal mean of their deposition rates at the two ends,
        and laid over the radii each face swept, xi_j R, during the step.
        """
        film, y_old = self.film, integrator.y_old
        weights = 0.5 * (integrator.deposit_rates_old + integrator.deposit_rates)
        kernels.lay_faces(
            self.record.substrate, film.xi_face, weights, y_new[film.i_deposit] - y_old[film.i_deposit],
            y_old[film.i_radius], y_new[film.i_radius],
        )  # fmt: skip

    def report_progress(self, y: np.ndarray) -> None:
        """Advance the progress bar to the per mille of the volume evaporated so far."""
        bar = self.progress_bar
        if bar is None:
            return
        done = int(1000 * (1.0 - y[self.film.i_volume]) / (1.0 - self.numerics.volume_end))
        if done > bar.n:
            bar.update(done - bar.n)

    def describe(self, t, y, state) -> str:
        """Where the run is, in words: time, radius, volume, angle and line state."""
        film = self.film
        return (
            f"t={t:.6g} tau_ev, R={y[film.i_radius]:.6g} R0, V={y[film.i_volume]:.6g} V0,"
            f" theta={film.angle(y):.6g} rad, state {STATE_NAMES[state]}"
        )


def _progress_bar():
    # imported here: tqdm is needed only for an interactive run
    from tqdm.auto import tqdm

    return tqdm(total=1000, delay=2.0, desc="thinfilm", unit="‰ evaporated", leave=False)


def simulate(
    scene,
    *,
    model: ThinFilmModel | None = None,
    numerics: ThinFilmNumerics | None = None,
    progress: bool = True,
    throw: bool = True,
    **fields,
):
    """Run the thin-film model of `scene` until V/V0 reaches `volume_end`.

    Parameters
    ----------
    scene : reduced.contract.Scene
        The physics, shared with the reduced model.
    model : ThinFilmModel, optional
        What the film solves beyond the scene (flux shape, cut-off, angle rule, solute).
    numerics : ThinFilmNumerics, optional
        Grid, tolerances and output.
    progress : bool
        Show a progress bar (in volume evaporated) for runs that last more than 2 s.
    throw : bool
        On failure, raise `ThinFilmError` (its ``dataset`` holds the run so far) if True;
        else return that partial dataset, its outcome in the attributes.
    **fields
        Fields of either object by name, over the objects given:
        ``simulate(scene, n_cells=100, angle="volume")``.

    Returns
    -------
    xarray.Dataset
        See `thinfilm.dataset.build_dataset`; ``attrs["outcome"]`` is an
        `reduced.contract.Outcome` code (COMPLETED, or MAX_STEPS, STEP_TOO_SMALL,
        NON_FINITE for a failed run).
    """
    scene = check_scene(scene)
    model, numerics = resolve(model, numerics, fields, caller="thinfilm.simulate")
    film = ThinFilmPDE(scene, model, numerics)
    record = RunRecord(scene=scene, model=model, numerics=numerics)
    bar = _progress_bar() if progress else None
    start = _time.perf_counter()
    failure = None
    try:
        ThinFilmDriver(film, record, bar).run()
    except ThinFilmError as exc:
        failure = exc
        record.outcome, record.message = exc.outcome, str(exc)
    finally:
        if bar is not None:
            bar.close()
    record.wall_time = _time.perf_counter() - start
    ds = build_dataset(record, film)
    if failure is not None:
        failure.dataset = ds
        if throw:
            raise failure
    return ds


def ring_radii(
    scene,
    *,
    rings: int = 4,
    model: ThinFilmModel | None = None,
    numerics: ThinFilmNumerics | None = None,
    **fields,
):
    """Pinning radii (R0) of the first `rings` rings of a thin-film run, NaN where missing.

    A cheap call for comparisons: no progress bar, and a failed run returns the rings it
    reached. Without a `numerics` object the grid is coarser than `simulate`'s
    (``n_cells=100``) and so is the output (``output_interval=0.05``: the switching events
    are located exactly whatever the output interval); keyword `fields` are those of
    `simulate`. Returns (radii, outcome_message).
    """
    rings = check_integer("rings", rings, 1)
    if numerics is None:
        fields.setdefault("n_cells", 100)
        fields.setdefault("output_interval", 0.05)
    ds = simulate(scene, model=model, numerics=numerics, progress=False, throw=False, **fields)
    found = ring_table(ds)["radius_pin"].values[:rings]
    radii = np.full(rings, np.nan)
    radii[: found.size] = found
    return radii, ds.attrs["outcome_message"]
