"""py-pde trackers of a thin-film run: the run's record, and a progress bar in volume evaporated.

`thinfilm.simulate` runs the film with py-pde's controller and these two trackers; any
other py-pde tracker or storage can be added beside them (``eq.solve(..., tracker=[...])``).
Both read the line unknowns from the `RosenbrockSolver`: py-pde hands a tracker the
fields only, and the contact line is not a field.
"""

from __future__ import annotations

import math

from pde.trackers.base import TrackerBase
from pde.trackers.trackers import ProgressTracker

from .record import RunRecord
from .rosenbrock import RosenbrockSolver


class RunRecordTracker(TrackerBase):
    """Fills a `RunRecord` with samples at its interrupts and at every event of the solver.

    A sample is the time, the full state vector (fields and line), the line state and
    the derivative of the solver's interpolant there. A stick/slip switch adds two
    samples at the same time, before and after (as in the reduced model); the end of
    drying one, in the state the line was in.

    Parameters
    ----------
    solver : RosenbrockSolver
        The solver of the run, whose `snapshot` and `event_log` are read.
    record : RunRecord
        Filled in place.
    interrupts
        When to sample (py-pde's interrupt data; a number is an interval in tau_ev).
    """

    def __init__(self, solver: RosenbrockSolver, record: RunRecord, interrupts=1.0):
        super().__init__(interrupts=interrupts)
        self.solver = solver
        self.record = record
        self._events_seen = 0

    def handle(self, field, t: float) -> None:
        self.add_events(t)
        snapshot = self.solver.current(field, t)
        self.record.add_sample(t, snapshot.y, snapshot.mode, snapshot.ydot)

    def finalize(self, info=None) -> None:
        super().finalize(info)
        self.add_events(math.inf)

    def add_events(self, until: float) -> None:
        """Record the events of the solver up to time `until` not recorded yet."""
        log = self.solver.event_log
        while self._events_seen < len(log) and log[self._events_seen].t <= until:
            event = log[self._events_seen]
            self.record.add_sample(event.t, event.y, event.mode_before, event.ydot)
            if not event.terminal:
                # the film's lab-frame flux is continuous through a switch: same derivative
                self.record.add_sample(event.t, event.y, event.mode_after, event.ydot)
                self.record.switching_events += 1
            self._events_seen += 1


class DryingProgressTracker(ProgressTracker):
    """py-pde's progress bar, counting the per mille of the volume evaporated, not the time.

    Registered with py-pde as ``"drying_progress"``: ``eq.solve(..., tracker=["drying_progress"])``
    on a `thinfilm.ThinFilmPDE` solved by `thinfilm.RosenbrockSolver`, which reports the
    volume in its ``info["line"]``. The end time of a drying drop is not known in advance
    (the line's motion sets it); the volume is. Shown only for runs that last more than 2 s.
    """

    name = "drying_progress"  # a name of its own: "progress" stays py-pde's

    def __init__(self, interrupts=None):
        super().__init__(interrupts=interrupts, leave=False)
        self._solver_info: dict = {}

    def initialize(self, field, info=None) -> float:
        t_first = TrackerBase.initialize(self, field, info)
        # the solver's info, which the solver updates as it goes
        self._solver_info = {} if info is None else info.get("solver", {})
        # imported here: tqdm is needed only for an interactive run
        from tqdm.auto import tqdm

        # a terminal only (disable=None): a bar is noise in a log
        self.progress_bar = tqdm(
            total=1000, delay=2.0, desc="thinfilm: drying", unit="‰ evaporated", leave=False, disable=None
        )
        return t_first

    def handle(self, field, t: float) -> None:
        volume = self._solver_info.get("line", {}).get("volume", 1.0)
        done = min(1000, int(1000 * (1.0 - volume)))
        bar = self.progress_bar
        if done > bar.n:
            bar.update(done - bar.n)

    def finalize(self, info=None) -> None:
        self.progress_bar.close()
