"""The thin film on py-pde's framework: the film as a PDE, our stepper as a registered solver."""

from __future__ import annotations

import math

import numpy as np
import pde
import pytest

import reduced
import thinfilm
from thinfilm import RosenbrockSolver, ThinFilmNumerics, ThinFilmPDE

PINNED = reduced.Scene(k_ev=1e-3, alpha=math.inf, theta_r=0.0)


def test_the_solver_and_the_tracker_are_registered_with_pypde():
    from pde.trackers.base import TrackerBase
    from pde.trackers.trackers import ProgressTracker

    from thinfilm.trackers import DryingProgressTracker

    assert pde.solvers.registered_solvers()["rosenbrock"] is RosenbrockSolver
    assert TrackerBase._subclasses["drying_progress"] is DryingProgressTracker
    assert TrackerBase._subclasses["progress"] is ProgressTracker  # py-pde's own stays


def test_the_film_runs_with_pypde_trackers_and_storage():
    """``eq.solve(..., solver="rosenbrock", tracker=[storage])``: py-pde's storage samples the
    fields, the run stops at the end of drying (FinishedSimulation), and the fields are
    those of `thinfilm.simulate` to round-off (the stepper never shortens a step to an
    output time, so the output interval does not change the trajectory)."""
    numerics = ThinFilmNumerics(n_cells=48, volume_end=0.3)
    eq = ThinFilmPDE(reduced.Scene(k_ev=1e-3), numerics=numerics)
    storage = pde.MemoryStorage()
    final, info = eq.solve(
        eq.get_initial_state(),
        t_range=10.0,
        solver="rosenbrock",
        tracker=[storage.tracker(0.1), "drying_progress"],
        ret_info=True,
    )
    assert isinstance(final, pde.FieldCollection) and [f.label for f in final] == ["height", "solute"]
    assert info["controller"]["successful"] and info["controller"]["stop_reason"].startswith("end at t=")
    np.testing.assert_allclose(storage.times, np.arange(len(storage)) * 0.1, atol=1e-12)
    line = info["solver"]["line"]
    assert line["volume"] == pytest.approx(0.3, abs=1e-12)
    # the line depinned and pinned again on the way: two switches, and it receded
    assert [name for name, _ in info["solver"]["events"]] == ["switch", "switch", "end"]
    assert line["contact_radius"] < 0.9
    ds = thinfilm.simulate(eq.scene, numerics=numerics, progress=False)
    np.testing.assert_allclose(final[0].data, ds["film_height"].values[-1], rtol=1e-12, atol=1e-15)
    assert line["contact_radius"] == pytest.approx(float(ds["contact_radius"][-1]), rel=1e-13)
    # the storage's fields are the height and solute of the mapped grid, with py-pde's tools
    assert storage[0][0].integral == pytest.approx(eq.scene.volume_factor, rel=1e-12)  # V0 at R = R0


def test_scipy_backend_agrees_with_ours_on_the_pinned_film():
    """py-pde's ScipySolver (BDF, sparsity of `ThinFilmPDE.jacobian_sparsity`) on the film's
    `evolution_rate` is a second, independent integrator of the same equations: the
    height at t = 0.5 agrees with ours within 1e-6 of its maximum (measured 1.2e-9 at
    N = 200, 4e-10 at N = 64; solute 5e-8)."""
    eq = ThinFilmPDE(PINNED, numerics=ThinFilmNumerics(n_cells=64))
    tight = dict(rtol=1e-8, atol=1e-12, tracker=None)
    ours = eq.solve(eq.get_initial_state(), t_range=0.5, solver="rosenbrock", **tight)
    with np.errstate(under="ignore"):  # scipy's BDF takes nextafter(0) at the start
        theirs = eq.solve(
            eq.get_initial_state(), t_range=0.5, solver="scipy", method="BDF", jac_sparsity=eq.jacobian_sparsity(),
            **tight,
        )  # fmt: skip
    height, solute = ours.data, theirs.data
    assert np.max(np.abs(height[0] - solute[0])) < 1e-6 * height[0].max()
    assert np.max(np.abs(height[1] - solute[1])) < 1e-5 * height[1].max()
    # the film has dried by half (R = 1: V = 1 - t), evaporated volume in the height field
    assert ours[0].integral / eq.scene.volume_factor == pytest.approx(0.5, rel=1e-9)


class PeriodicCahnHilliardPDE(pde.PDEBase):
    r"""Cahn-Hilliard in 1D, periodic, by numpy finite differences (fast to evaluate).

    .. math:: \partial_t c = \nabla^2 (c^3 - c - \gamma \nabla^2 c)
    """

    def __init__(self, interface_width: float = 1.0):
        super().__init__()
        self.interface_width = interface_width

    def evolution_rate(self, state, t=0):
        dx2 = state.grid.discretization[0] ** 2

        def laplace(u):
            return (np.roll(u, 1) - 2.0 * u + np.roll(u, -1)) / dx2

        c = state.data
        return pde.ScalarField(state.grid, laplace(c**3 - c - self.interface_width * laplace(c)))


def cahn_hilliard_errors(eq, state, t_range, rtols, reference_rtol=1e-10):
    """Largest |c - c_Radau| of our stepper at each rtol."""
    with np.errstate(under="ignore"):  # scipy takes nextafter(0) at the start
        reference = eq.solve(
            state, t_range=t_range, solver="scipy", method="Radau", rtol=reference_rtol,
            atol=1e-2 * reference_rtol, tracker=None,
        )  # fmt: skip
    errors = []
    for rtol in rtols:
        ours = eq.solve(state, t_range=t_range, solver="rosenbrock", rtol=rtol, atol=1e-2 * rtol, tracker=None)
        errors.append(float(np.max(np.abs(ours.data - reference.data))))
    return np.array(errors)


def test_the_stepper_solves_a_stiff_pde_that_is_not_ours():
    """A Cahn-Hilliard equation (fourth order: stiffness ~ N^4, 5e3 here) written as a plain
    py-pde PDE, with our stepper (finite-difference sparse Jacobian, 7 column groups)
    against scipy's Radau at tight tolerance: the error falls with rtol (measured 4.8e-5,
    4.6e-6 at rtol = 1e-3, 1e-4), where py-pde's implicit Euler does not converge at
    dt = 1e-2."""
    grid = pde.CartesianGrid([[0, 8]], 32, periodic=True)
    state = pde.ScalarField.random_uniform(grid, -0.1, 0.1, rng=np.random.default_rng(0))
    eq = PeriodicCahnHilliardPDE()
    errors = cahn_hilliard_errors(eq, state, 5.0, (1e-3, 1e-4), reference_rtol=1e-9)
    assert errors[1] < 1e-5 and errors[1] < errors[0] / 5
    with pytest.raises(pde.solvers.base.ConvergenceError), np.errstate(all="ignore"):
        eq.solve(state, t_range=1, solver="implicit", dt=1e-2, tracker=None)


@pytest.mark.slow
def test_the_stepper_solves_pypde_cahn_hilliard():
    """py-pde's own CahnHilliardPDE (numba backend; compiling it takes ~10 s): our stepper
    against scipy's Radau, measured 2.4e-4, 2.3e-6 at rtol = 1e-3, 1e-5 (64 cells, t = 10)."""
    grid = pde.CartesianGrid([[0, 16]], 64, periodic=True)
    state = pde.ScalarField.random_uniform(grid, -0.1, 0.1, rng=np.random.default_rng(0))
    errors = cahn_hilliard_errors(pde.CahnHilliardPDE(), state, 10.0, (1e-3, 1e-5))
    assert errors[1] < 1e-5 and errors[1] < errors[0] / 30


def test_the_stepper_solves_diffusion_with_a_given_sparsity():
    """py-pde's DiffusionPDE: our stepper against scipy's BDF on the same grid (measured
    2.9e-6 at rtol = 1e-5), with the sparsity pattern given (``jac_sparsity``) or detected."""
    grid = pde.CartesianGrid([[0, 2 * math.pi]], 40, periodic=True)
    state = pde.ScalarField.from_expression(grid, "sin(x)")
    eq = pde.DiffusionPDE(diffusivity=1.0)
    with np.errstate(under="ignore"):  # scipy's BDF takes nextafter(0) at the start
        reference = eq.solve(
            state, t_range=0.5, solver="scipy", method="BDF", rtol=1e-10, atol=1e-12, tracker=None, backend="numpy"
        )
    n = grid.num_cells
    band = np.abs(np.subtract.outer(np.arange(n), np.arange(n)))
    pattern = (band <= 1) | (band == n - 1)  # periodic three-point stencil
    for sparsity in (pattern, None):
        ours = eq.solve(
            state, t_range=0.5, solver="rosenbrock", rtol=1e-5, atol=1e-7, tracker=None, jac_sparsity=sparsity,
            backend="numpy",
        )  # fmt: skip
        assert np.max(np.abs(ours.data - reference.data)) < 1e-5
    # and the continuum: exp(-t) sin(x), to the grid's second-order error
    assert np.max(np.abs(ours.data - math.exp(-0.5) * np.sin(grid.axes_coords[0]))) < 2e-3
