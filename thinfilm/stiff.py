"""What `RosenbrockSolver` needs of a PDE: a stiff ODE system, its events, and a generic one.

A py-pde PDE supplies its right-hand side only. The Rosenbrock solver
(`thinfilm.rosenbrock.RosenbrockSolver`) integrates the semi-discrete system y' = f(t, y)
behind it, and needs a little more: the factorisation of I - gamma h J and solves with it,
an error norm, and optionally unknowns that are not part of the field (the thin film's
contact line), events located inside a step and what happens at them. `StiffSystem` is
that contract. A PDE offers its own by a method ``make_stiff_system(state)`` (the thin
film does: an analytic banded Jacobian, `thinfilm.film_system.FilmSystem`); for any other
PDE the solver builds a `FiniteDifferenceSystem` from py-pde's right-hand side, with a
sparse Jacobian by grouped finite differences.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import numpy as np


class Event(NamedTuple):
    """A zero crossing of ``function(t, y, ydot)`` that the solver locates inside a step.

    ``direction`` is -1 for a crossing from positive to zero or below, +1 for one from
    negative to zero or above. The solver calls `StiffSystem.handle_event` at the event.
    """

    name: str
    function: Callable[[float, np.ndarray, np.ndarray], float]
    direction: int


class StiffSystem:
    """A stiff ODE system y' = f(t, y) as `RosenbrockIntegrator` and `RosenbrockSolver` use it.

    Subclasses implement `evaluate`, `factor`, `solve`; the rest has defaults. The vector y
    may hold more than the field's data (`pack`, `unpack`): unknowns that py-pde's field
    collections cannot hold, such as a moving contact line, are kept by the system, which
    the solver owns.
    """

    #: length of the state vector y
    size: int = 0
    #: components with no stiff modes, interpolated inside a step by the cubic Hermite
    #: interpolant (third order) instead of the quadratic (`RosenbrockIntegrator.dense`)
    smooth_components: slice = slice(0, 0)

    # ------------------------------------------------------------------ state
    def pack(self, data: np.ndarray) -> np.ndarray:
        """The state vector for the field data `data` (and the unknowns the system holds)."""
        return np.array(data, dtype=float).ravel()

    def unpack(self, y: np.ndarray, data: np.ndarray) -> None:
        """Write the field part of `y` into the field data `data` (in place)."""
        data[...] = y.reshape(data.shape)

    # ------------------------------------------------------------------ equations
    def evaluate(self, t: float, y: np.ndarray, want_jac: bool) -> np.ndarray:
        """f(t, y) as a new array; with `want_jac`, also prepare the Jacobian at (t, y).

        The Jacobian prepared last is the one `factor` uses, and a factorisation stays in
        use until the next `factor`: an evaluation without `want_jac` must leave both
        unchanged. Raise FloatingPointError for a state where f
        is not defined (the step is then retried shorter).
        """
        raise NotImplementedError

    def factor(self, gh: float) -> bool:
        """Factorise I - gh J; False if that failed (the step is retried shorter)."""
        raise NotImplementedError

    def solve(self, r: np.ndarray) -> np.ndarray:
        """(I - gh J)^-1 r with the last factorisation, as a new array."""
        raise NotImplementedError

    def error_norm(self, y, y_new, k1, k2, h, rtol, atol, kinked=True) -> float:
        """Scaled RMS norm of a ROS2 step's error estimate h (k1 + k2) / 2.

        `kinked` says whether to hold the quantities that are only piecewise smooth in
        time, as the system defines them (none here): a method whose estimate assumes
        more smoothness leaves them out (`thinfilm.integrator.RosenbrockIntegrator`)."""
        scale = atol + rtol * np.maximum(np.abs(y), np.abs(y_new))
        error = 0.5 * h * (k1 + k2) / scale
        norm = float(np.sqrt(np.mean(error * error)))
        return norm if np.isfinite(norm) else np.inf

    def admissible(self, y: np.ndarray) -> bool:
        """Whether a stage or step may be accepted at `y` (default: finite)."""
        return bool(np.all(np.isfinite(y)))

    # ------------------------------------------------------------------ events and bookkeeping
    def events(self) -> tuple[Event, ...]:
        """The events to locate from now on (they may change at an event)."""
        return ()

    def handle_event(self, name: str, t: float, y: np.ndarray, ydot: np.ndarray) -> tuple[np.ndarray, bool]:
        """Act on the event `name` at (t, y): the state to go on from, and whether to stop."""
        return y, True

    def trajectory_rate(self, integrator, t: float) -> np.ndarray:
        """dy/dt of the computed trajectory inside the last step, for the event functions."""
        return integrator.dense_derivative(t)

    def integrator_started(self, integrator) -> None:
        """Called when the solver (re)starts its integrator (after its first evaluation)."""

    def step_accepted(self, integrator) -> None:
        """Called after every accepted step (its last evaluation was at the step's end)."""

    def record_until(self, integrator, t: float, y=None) -> None:
        """Called with times that only increase: account for the trajectory up to `t`
        (`y`: the state there where the caller has it, else the integrator's interpolant)."""

    @property
    def mode(self) -> int:
        """A discrete state the system carries (the thin film's contact-line state); 0 here."""
        return 0

    def describe(self, t: float, y: np.ndarray) -> str:
        """Where the run is, in words (for error messages)."""
        return f"t={t:.6g}"

    def line_info(self, y: np.ndarray) -> dict:
        """Plain numbers about the unknowns the system holds, for the solver's ``info``."""
        return {}


def detect_sparsity(rhs, y: np.ndarray, t: float, shape) -> np.ndarray:
    """The sparsity pattern of df/dy at (t, y) by perturbing one component at a time.

    Returns a boolean (size, size) array, with the diagonal always set. A pattern entry
    that happens to vanish at this state is missed: give the pattern explicitly then.
    """
    size = y.size
    f0 = np.array(rhs(y.reshape(shape), t), dtype=float).ravel()
    pattern = np.eye(size, dtype=bool)
    for j in range(size):
        step = 1e-4 * max(1.0, abs(y[j]))
        probe = y.copy()
        probe[j] += step
        pattern[:, j] |= np.array(rhs(probe.reshape(shape), t), dtype=float).ravel() != f0
    return pattern


def column_groups(pattern) -> list[np.ndarray]:
    """Columns that share no row, greedily grouped (Curtis, Powell & Reid): one
    finite difference per group gives every column of the group."""
    from scipy import sparse

    csc = sparse.csc_matrix(pattern, dtype=bool)
    conflicts = (csc.T @ csc).tolil()  # columns that share a row
    colour = np.full(csc.shape[1], -1)
    for j in range(csc.shape[1]):
        used = {colour[k] for k in conflicts.rows[j] if colour[k] >= 0}
        c = 0
        while c in used:
            c += 1
        colour[j] = c
    return [np.flatnonzero(colour == c) for c in range(colour.max() + 1)]


class FiniteDifferenceSystem(StiffSystem):
    """A py-pde right-hand side with a sparse Jacobian by grouped finite differences.

    Parameters
    ----------
    rhs : callable
        py-pde's right-hand side, ``rhs(data, t) -> rate`` on the field's data array.
    shape : tuple
        Shape of the field's data.
    y0 : ndarray
        A state at which to detect the sparsity pattern when none is given.
    t0 : float
        Its time.
    sparsity : array_like, optional
        The (size, size) pattern of the Jacobian (anything scipy.sparse accepts); detected
        at y0 component by component if not given.

    The Jacobian is rebuilt at the start of every step from one evaluation per column
    group (about 2 bandwidths for a 1D stencil), and I - gh J is factorised by SuperLU.
    """

    def __init__(self, rhs, shape, y0, t0=0.0, sparsity=None):
        from scipy import sparse

        self.rhs = rhs
        self.shape = tuple(shape)
        self.size = int(np.prod(self.shape))
        y0 = np.asarray(y0, dtype=float).ravel()
        if sparsity is None:
            sparsity = detect_sparsity(rhs, y0, t0, self.shape)
        pattern = sparse.csc_matrix(sparsity, dtype=bool)
        if pattern.shape != (self.size, self.size):
            raise ValueError(f"jac_sparsity has shape {pattern.shape}; the state has {self.size} values")
        pattern = (pattern + sparse.eye(self.size, dtype=bool, format="csc")).tocsc()
        pattern.sort_indices()
        self.pattern = pattern
        self.groups = column_groups(pattern)
        self._identity = sparse.identity(self.size, format="csc")
        self.jacobian = None
        self.evaluations = 0

    def _rate(self, t, y):
        self.evaluations += 1
        return np.array(self.rhs(y.reshape(self.shape), t), dtype=float).ravel()

    def evaluate(self, t, y, want_jac):
        f = self._rate(t, y)
        if want_jac:
            self.jacobian = self._jacobian(t, y, f)
        return f

    def _jacobian(self, t, y, f):
        from scipy import sparse

        indptr, indices = self.pattern.indptr, self.pattern.indices
        data = np.zeros(indices.size)
        for group in self.groups:
            steps = 1.4901161193847656e-08 * np.maximum(1.0, np.abs(y[group]))  # sqrt(eps)
            probe = y.copy()
            probe[group] += steps
            difference = self._rate(t, probe) - f
            for j, step in zip(group, steps):
                rows = slice(indptr[j], indptr[j + 1])
                data[rows] = difference[indices[rows]] / step
        return sparse.csc_matrix((data, indices, indptr), shape=self.pattern.shape)

    def factor(self, gh):
        from scipy.sparse.linalg import splu

        try:
            self._lu = splu((self._identity - gh * self.jacobian).tocsc())
        except RuntimeError:  # exactly singular
            return False
        return True

    def solve(self, r):
        return self._lu.solve(np.asarray(r, dtype=float))
