"""`simulate`: one thin-film run of a scene, on py-pde's controller with our stiff solver.

The run is `thinfilm.film.ThinFilmPDE` solved by `thinfilm.rosenbrock.RosenbrockSolver`
under py-pde's `Controller`, with two trackers (`thinfilm.trackers`): the run's record
(samples at every output time and at every event) and a progress bar. The solver
integrates each phase at one contact-line friction k_cl and locates the events that end
it, the end of drying and the stick/slip switches of Eq. 10, by root finding on its
interpolant; `thinfilm.dataset.build_dataset` turns the record into the result.
"""

from __future__ import annotations

import time as _time

import numpy as np
from pde.solvers.controller import Controller

from reduced.contract import Outcome, check_integer, ring_table

from .dataset import build_dataset
from .film import ThinFilmPDE
from .film_system import DRY, DRY_HEIGHT, THIN, THIN_HEIGHT
from .model import ThinFilmModel
from .numerics import ThinFilmNumerics
from .record import RunRecord
from .rosenbrock import RosenbrockError, RosenbrockSolver
from .settings import check_scene, resolve
from .trackers import DryingProgressTracker, RunRecordTracker

#: the controller's end time (tau_ev): far beyond any drying time, which the run's end of
#: drying event reaches first (a pinned drop dries at t = 1, a receding one later)
TIME_LIMIT = 1e3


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


def run(film: ThinFilmPDE, record: RunRecord, progress: bool = True) -> RosenbrockSolver:
    """Solve `film` on py-pde's controller, filling `record`; raises ThinFilmError on failure.

    Returns the solver (its ``system`` holds the substrate deposit).
    """
    numerics = record.numerics
    solver = RosenbrockSolver(
        film, rtol=numerics.rtol, atol=numerics.atol, max_steps=numerics.max_steps, method=numerics.method
    )
    recorder = RunRecordTracker(solver, record, numerics.output_interval)
    trackers = [recorder]
    if progress:
        trackers.append(DryingProgressTracker())
    controller = Controller(solver, t_range=(0.0, TIME_LIMIT), tracker=trackers)
    failure = None
    try:
        controller.run(film.get_initial_state())
    except RosenbrockError as exc:
        failure = exc
        recorder.add_events(exc.time)
        for tracker in trackers[1:]:  # py-pde's controller finalizes its trackers only on success
            tracker.finalize()
    record.steps, record.rejected_steps = solver.info["steps"], solver.info["rejected_steps"]
    record.substrate = solver.system.substrate
    if failure is not None:
        raise ThinFilmError(str(failure), outcome=failure.outcome, time=failure.time, state=failure.state)
    if controller.info.get("stop_reason") == "User interrupted simulation":
        raise KeyboardInterrupt
    end = solver.snapshot
    if not solver.event_log or not solver.event_log[-1].terminal:
        raise ThinFilmError(
            f"{Outcome.MAX_STEPS.message} (no end of drying by t = {TIME_LIMIT:g})",
            outcome=Outcome.MAX_STEPS,
            time=end.t,
            state=end.y,
        )
    record.outcome = Outcome.COMPLETED
    where = f"at t={end.t:.6g}, R={end.y[film.i_radius]:.6g}, V={end.y[film.i_volume]:.3g}"
    name = solver.event_log[-1].name
    if name in (DRY, THIN):
        what = (
            f"the film is nowhere thicker than {DRY_HEIGHT:g} cut-off heights"
            if name == DRY
            else f"the receding line's film is on average thinner than {THIN_HEIGHT:g} cut-off heights"
        )
        record.message = f"{Outcome.COMPLETED.message}: {what} {where}; the solute still in it dries in place"
    else:
        record.message = f"{Outcome.COMPLETED.message} to V = volume_end = {numerics.volume_end:g} {where}"
    return solver


def simulate(
    scene,
    *,
    model: ThinFilmModel | None = None,
    numerics: ThinFilmNumerics | None = None,
    progress: bool = True,
    throw: bool = True,
    **fields,
):
    """Run the thin-film model of `scene` to the end of drying (or V/V0 = `volume_end`).

    The run ends when the film is nowhere thicker than two cut-off heights, or, with the
    line receding, that thin on average (`thinfilm.film_system`); what it still holds then
    dries in place. It is `ThinFilmPDE` on py-pde's controller with `RosenbrockSolver`.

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
    start = _time.perf_counter()
    failure = None
    try:
        run(film, record, progress)
    except ThinFilmError as exc:
        failure = exc
        record.outcome, record.message = exc.outcome, str(exc)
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
