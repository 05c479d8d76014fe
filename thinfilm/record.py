"""`RunRecord`: what a thin-film run hands to the dataset builder, as plain data."""

from __future__ import annotations

import dataclasses

import numpy as np

from reduced.contract import Outcome, Scene

from .model import ThinFilmModel
from .numerics import ThinFilmNumerics


@dataclasses.dataclass(kw_only=True, eq=False)
class RunRecord:
    """The output samples, counters, substrate deposit and outcome of one run.

    `thinfilm.solver.run` fills it (the samples through `thinfilm.trackers.RunRecordTracker`,
    the substrate deposit from the solver's `thinfilm.film_system.FilmSystem`);
    `thinfilm.dataset.build_dataset` reads it. Neither knows the other: this record is all
    they share.

    Attributes
    ----------
    scene, model, numerics
        What was run.
    t, y, state, ydot : list
        The output samples: time (tau_ev), state vector of `ThinFilmPDE`, contact-line
        state code, and the derivative of the integrator's interpolant there (for the
        diagnostics). A stick/slip switch adds two samples at the same time.
    steps, rejected_steps, switching_events : int
        Accepted and rejected integrator steps, and stick/slip switches.
    substrate_edges, substrate : ndarray
        Solute left on the substrate during the run (fraction of the initial mass) on
        ``n_cells`` bins of equal width over [0, R0], and the bins' edges (R0).
    outcome, message
        How the run ended (`reduced.contract.Outcome`) and a sentence saying where.
    wall_time : float
        Seconds the run took.
    """

    scene: Scene
    model: ThinFilmModel
    numerics: ThinFilmNumerics
    t: list[float] = dataclasses.field(default_factory=list)
    y: list[np.ndarray] = dataclasses.field(default_factory=list)
    state: list[int] = dataclasses.field(default_factory=list)
    ydot: list[np.ndarray] = dataclasses.field(default_factory=list)
    steps: int = 0
    rejected_steps: int = 0
    switching_events: int = 0
    substrate_edges: np.ndarray | None = None
    substrate: np.ndarray | None = None
    outcome: Outcome = Outcome.RAISED
    message: str = "the run did not finish"
    wall_time: float = 0.0

    def __post_init__(self):
        n = self.numerics.n_cells
        if self.substrate_edges is None:
            self.substrate_edges = np.linspace(0.0, 1.0, n + 1)
        if self.substrate is None:
            self.substrate = np.zeros(n)

    def add_sample(self, t: float, y: np.ndarray, state: int, ydot: np.ndarray) -> None:
        """Record an output sample (copies of the arrays: the integrator reuses its own)."""
        self.ydot.append(np.array(ydot))
        self.t.append(float(t))
        self.y.append(np.array(y))
        self.state.append(int(state))

    @property
    def succeeded(self) -> bool:
        """Whether the run reached its end of drying."""
        return self.outcome.succeeded
