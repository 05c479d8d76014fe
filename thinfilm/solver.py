"""`simulate`: one thin-film run of a scene, with the two-state contact line switched by events."""

from __future__ import annotations

import math
import time as _time

import numpy as np

from reduced import STATE_CONSTANT, STATE_SLIP, STATE_STICK, Scene

from . import kernels
from .film import ThinFilmPDE
from .integrator import RosenbrockIntegrator, StepFailure
from .numerics import ThinFilmNumerics


class ThinFilmError(RuntimeError):
    """A run that could not go on; `dataset` holds what was computed up to `time`."""

    def __init__(self, message, *, time, state, dataset=None):
        super().__init__(message)
        self.time = time
        self.state = state
        self.dataset = dataset


def friction_of(scene: Scene, state: int) -> float:
    """k_cl of a contact-line state (Eq. 10)."""
    if state == STATE_SLIP:
        return 0.0
    return scene.alpha


class Run:
    """Bookkeeping of one run: output samples, step records and the switching rule."""

    def __init__(self, scene: Scene, numerics: ThinFilmNumerics):
        self.scene = scene
        self.numerics = numerics
        self.film = ThinFilmPDE(scene, numerics)
        self.samples_t: list[float] = []
        self.samples_y: list[np.ndarray] = []
        self.samples_state: list[int] = []
        self.samples_ydot: list[np.ndarray] = []
        self.track_t: list[float] = []
        self.track_radius: list[float] = []
        self.track_deposit: list[float] = []
        self.n_steps = 0
        self.n_rejected = 0
        self.n_switches = 0
        #: solute left on the substrate, on n_cells bins of equal width over [0, R0]
        self.substrate_edges = np.linspace(0.0, 1.0, numerics.n_cells + 1)
        self.substrate = np.zeros(numerics.n_cells)

    def deposit_step(self, y_old, y_new, rates_old, rates_new):
        """Lay the solute deposited during one step where it was left.

        The step's deposit (the exact increment of D) is shared among the faces in
        proportion to the trapezoidal mean of their deposition rates at the two ends,
        and laid over the radii each face swept, xi_j R, during the step.
        """
        film = self.film
        weights = 0.5 * (rates_old + rates_new)
        kernels.lay_faces(
            self.substrate, film.xi_face, weights, y_new[film.i_deposit] - y_old[film.i_deposit],
            y_old[film.i_radius], y_new[film.i_radius],
        )  # fmt: skip

    def switch_function(self, y, state: int, ydot=None) -> float:
        """min(theta - theta_R, -dtheta/dt): positive exactly where Eq. 10 says stick.

        The rate is that of the current state's dynamics (``ydot``, by default f(y)); a
        stick phase ends when this crosses zero downwards, a slip phase when it crosses
        zero upwards. theta is the measured angle (`ThinFilmNumerics.angle`) throughout,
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
        ends only at a maximum above theta_R + pin_margin (`ThinFilmNumerics`); the
        reduced model's maxima lie near theta_e, far above, and are not moved.
        """
        film = self.film
        k_cl = friction_of(self.scene, state)
        theta = film.angle(y)
        if state == STATE_STICK:
            measure = "volume" if film.numerics.angle != "volume" else None
            return min(theta - self.scene.theta_r, -film.angle_rate(y, k_cl, ydot, measure=measure))
        # a slip phase ends at a maximum of the angle at least pin_margin above theta_R
        margin = film.numerics.pin_margin
        return min(theta - self.scene.theta_r - margin, -film.angle_rate(y, k_cl, ydot))

    def trajectory_rate(self, integrator, t):
        """dy/dt of the computed trajectory in the last step, for the switching rule.

        The interpolant's derivative (f at the step ends) for the fitted and apparent
        angles; the secant of the step for the local angle: it reads the line cell, the
        stiffest, where f at a computed state is biased by the stiff residual (measured:
        grad theta . f = +0.23 rad/tau_ev while the local angle was flat, so a slip phase
        never met its maximum).
        """
        if self.numerics.angle == "local" and integrator.t > integrator.t_old:
            return (integrator.y - integrator.y_old) / (integrator.t - integrator.t_old)
        return integrator.dense_derivative(t)

    def sample(self, t, y, state, ydot):
        """Record an output sample; ydot is the interpolant's derivative there (diagnostics)."""
        self.samples_ydot.append(np.array(ydot))
        self.samples_t.append(float(t))
        self.samples_y.append(np.array(y))
        self.samples_state.append(int(state))

    def track(self, t, y):
        """Record a step's end (radius and deposit, for the record only)."""
        film = self.film
        self.track_t.append(float(t))
        self.track_radius.append(float(y[film.i_radius]))
        self.track_deposit.append(float(y[film.i_deposit]))

    def initial_state_code(self, y) -> int:
        if self.scene.friction == "constant":
            return STATE_CONSTANT
        return STATE_STICK if self.switch_function(y, STATE_STICK) > 0.0 else STATE_SLIP

    def describe(self, t, y, state) -> str:
        film = self.film
        names = {STATE_SLIP: "slip", STATE_STICK: "stick", STATE_CONSTANT: "constant friction"}
        return (
            f"t={t:.6g} tau_ev, R={y[film.i_radius]:.6g} R0, V={y[film.i_volume]:.6g} V0,"
            f" theta={film.angle(y):.6g} rad, state {names[state]}"
        )

    def run(self, progress_bar=None):
        """Integrate to volume_end; raises ThinFilmError (with .dataset unset) on failure."""
        from scipy.optimize import brentq  # here: importing scipy.optimize costs ~0.7 s
        film, numerics = self.film, self.numerics
        y = film.initial_state()
        t = 0.0
        state = self.initial_state_code(y)
        self.sample(t, y, state, film.rhs(y, friction_of(self.scene, state)))
        self.track(t, y)
        self.substrate[-1] += y[film.i_deposit]  # the line cell's initial solute, at R0
        next_output = numerics.output_interval
        volume_end = numerics.volume_end
        first_step = None
        while True:
            integrator = RosenbrockIntegrator(
                film, y, t, friction_of(self.scene, state), numerics.rtol, numerics.atol, first_step
            )
            switching = state != STATE_CONSTANT
            g_old = self.switch_function(y, state) if switching else 0.0
            event = None
            while event is None:
                if self.n_steps >= numerics.max_steps:
                    raise ThinFilmError(
                        f"no end after max_steps={numerics.max_steps} steps at "
                        + self.describe(integrator.t, integrator.y, state),
                        time=integrator.t,
                        state=integrator.y,
                    )
                try:
                    t_new = integrator.step()
                except StepFailure as exc:
                    self.n_rejected += integrator.n_rejected
                    raise ThinFilmError(
                        f"the integrator failed ({exc}) at " + self.describe(integrator.t, integrator.y, state),
                        time=integrator.t,
                        state=integrator.y,
                    ) from None
                self.n_steps += 1
                y_new = integrator.y
                if not np.all(np.isfinite(y_new)):
                    raise ThinFilmError(
                        "the state is not finite at " + self.describe(t_new, y_new, state),
                        time=t_new,
                        state=y_new,
                    )
                candidates = []
                if y_new[film.i_volume] <= volume_end:
                    t_end = brentq(
                        lambda s: integrator.dense(s, film.i_volume) - volume_end, integrator.t_old, t_new,
                        xtol=1e-14, rtol=4 * np.finfo(float).eps,
                    )  # fmt: skip
                    candidates.append((t_end, "end"))
                if switching:
                    g_new = self.switch_function(y_new, state, self.trajectory_rate(integrator, t_new))
                    crossed = (g_old > 0.0 >= g_new) if state == STATE_STICK else (g_old < 0.0 <= g_new)
                    if crossed:
                        t_switch = brentq(
                            lambda s: self.switch_function(integrator.dense(s), state, self.trajectory_rate(integrator, s)),
                            integrator.t_old, t_new, xtol=1e-14, rtol=4 * np.finfo(float).eps,
                        )  # fmt: skip
                        candidates.append((t_switch, "switch"))
                    g_old = g_new
                t_stop = t_new
                if candidates:
                    t_stop, kind = min(candidates)
                    event = kind
                while next_output < t_stop or (event is None and next_output == t_stop):
                    self.sample(
                        next_output, integrator.dense(next_output), state, integrator.dense_derivative(next_output)
                    )
                    next_output += numerics.output_interval
                if event is None:
                    self.deposit_step(integrator.y_old, y_new, integrator.deposit_rates_old, integrator.deposit_rates)
                    self.track(t_new, y_new)
                    if progress_bar is not None:
                        done = int(1000 * (1.0 - y_new[film.i_volume]) / (1.0 - volume_end))
                        if done > progress_bar.n:
                            progress_bar.update(done - progress_bar.n)
            y_event = integrator.dense(t_stop) if t_stop < integrator.t else integrator.y.copy()
            self.n_rejected += integrator.n_rejected
            first_step = integrator.h
            self.deposit_step(integrator.y_old, y_event, integrator.deposit_rates_old, integrator.deposit_rates)
            self.track(t_stop, y_event)
            ydot_event = integrator.dense_derivative(t_stop)
            self.sample(t_stop, y_event, state, ydot_event)
            t, y = t_stop, y_event
            if event == "end":
                return
            state = STATE_SLIP if state == STATE_STICK else STATE_STICK
            self.n_switches += 1
            # the film's lab-frame flux is continuous through a switch: same derivative
            self.sample(t, y, state, ydot_event)


def simulate(
    scene: Scene,
    *,
    numerics: ThinFilmNumerics | None = None,
    progress: bool = True,
    throw: bool = True,
    **numerics_fields,
):
    """Run the thin-film model of `scene` until V/V0 reaches `volume_end`.

    Parameters
    ----------
    scene : reduced.Scene
        The physics, shared with the reduced model.
    numerics : ThinFilmNumerics, optional
        The numerical choices; or give its fields as keywords (``n_cells=100, ...``).
    progress : bool
        Show a progress bar (in volume evaporated) for runs that last more than 2 s.
    throw : bool
        On failure, raise `ThinFilmError` (its ``dataset`` holds the run so far) if True;
        else return that partial dataset with ``attrs["outcome_name"] = "failed"``.

    Returns
    -------
    xarray.Dataset
        See `thinfilm.dataset.build_dataset`.
    """
    from .dataset import build_dataset

    if not isinstance(scene, Scene):
        raise ValueError(f"scene={scene!r} must be a reduced.Scene")
    if numerics is None:
        numerics = ThinFilmNumerics(**numerics_fields)
    elif numerics_fields:
        numerics = numerics.replace(**numerics_fields)
    run = Run(scene, numerics)
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=1000, delay=2.0, desc="thinfilm", unit="‰ evaporated", leave=False)
    start = _time.perf_counter()
    failure = None
    try:
        run.run(bar)
    except ThinFilmError as exc:
        failure = exc
    finally:
        if bar is not None:
            bar.close()
    wall = _time.perf_counter() - start
    ds = build_dataset(run, wall_time=wall, failure=failure)
    if failure is not None:
        failure.dataset = ds
        if throw:
            raise failure
    return ds


def ring_radii(scene: Scene, *, rings: int = 4, n_cells: int = 100, angle: str = "fit", **numerics_fields):
    """Pinning radii (R0) of the first `rings` rings of a thin-film run, NaN where missing.

    A cheap call for comparisons: no progress bar, coarse output (the switching events
    are located exactly whatever the output interval), and a failed run returns the rings
    it reached. Returns (radii, outcome_message).
    """
    from reduced import ring_table

    numerics_fields.setdefault("output_interval", 0.05)
    ds = simulate(scene, n_cells=n_cells, angle=angle, progress=False, throw=False, **numerics_fields)
    found = ring_table(ds)["radius_pin"].values[:rings]
    radii = np.full(rings, np.nan)
    radii[: found.size] = found
    return radii, ds.attrs["outcome_message"]
