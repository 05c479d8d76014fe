"""Checks of the thin film's right-hand side: Jacobian, conservation, stiffness, angle rates."""

from __future__ import annotations

import math

import numpy as np
import pytest

import reduced
import thinfilm
from reduced.contract import STATE_SLIP, STATE_STICK
from thinfilm import ThinFilmModel, ThinFilmNumerics
from thinfilm.film import ThinFilmPDE, friction_of
from thinfilm.film_system import SWITCH, FilmSystem
from thinfilm.integrator import RosenbrockIntegrator

PINNED = reduced.Scene(k_ev=1e-3, alpha=math.inf, theta_r=0.0)


@pytest.mark.parametrize(
    "angle, k_cl, cutoff",
    [
        ("volume", math.inf, 2e-2),
        ("volume", 0.0, 2e-2),
        ("volume", 100.0, 2e-2),
        ("fit", math.inf, 2e-2),
        ("fit", 0.0, 2e-2),  # a moving line reads every fitted cell through its angle
        ("local", 10.0, 2e-2),
        ("volume", 0.0, 6e-2),  # three cells partly dry: the deposit at three faces
        ("volume", math.inf, 6e-2),
    ],
)
def test_jacobian_matches_finite_differences(angle, k_cl, cutoff):
    """The analytic Jacobian against central differences of the right-hand side.

    Reference: central differences, relative error ~1e-10 of the largest entry. A moving
    line with a film-measured angle couples the line speed to the cells it reads
    (`ThinFilmPDE.speed_row`) and, through the grid motion, every cell back to them. The
    state is perturbed at random, so the limited slopes of the solute flux take both
    of their branches.
    """
    model = ThinFilmModel(cutoff_height=cutoff, peclet=50.0, angle=angle)
    film = ThinFilmPDE(reduced.Scene(k_ev=1e-3), model, ThinFilmNumerics(n_cells=24))
    y = film.initial_state()
    rng = np.random.default_rng(1)
    y[: film.nz] *= 1 + 0.1 * rng.standard_normal(film.nz)
    y[film.i_radius], y[film.i_volume] = 0.9, 0.8
    jac = film.dense_jacobian(y, k_cl)
    numeric = np.empty_like(jac)
    for j in range(film.size):
        step = 1e-6 * max(abs(y[j]), 1e-6)
        up, down = y.copy(), y.copy()
        up[j] += step
        down[j] -= step
        numeric[:, j] = (film.rhs(up, k_cl) - film.rhs(down, k_cl)) / (2 * step)
    assert np.max(np.abs(jac - numeric)) < 1e-8 * np.max(np.abs(numeric))
    # column sums over the cells vanish: each implicit stage conserves volume and solute
    volume_weights = np.zeros(film.size)
    volume_weights[film.sl_w] = 1.0
    volume_weights[film.i_evaporated] = 1.0
    solute_weights = np.zeros(film.size)
    solute_weights[film.sl_m] = 1.0
    solute_weights[film.i_deposit] = 1.0
    scale = np.max(np.abs(jac))
    assert np.max(np.abs(volume_weights @ jac)) < 1e-14 * scale
    assert np.max(np.abs(solute_weights @ jac)) < 1e-14 * scale


def test_stiffness_rules_out_explicit_steps():
    """The largest eigenvalue of the film operator grows like n^4 / k_ev.

    At n = 64 and k_ev = 1e-3 it is above 1e8, so an explicit (Euler or Runge-Kutta)
    step must stay below ~1e-8 tau_ev: 1e8 steps to dry the drop. Going from n = 32 to 64
    multiplies it by 2^4 = 16 within a factor 1.5.
    """
    largest = []
    for n in (32, 64):
        film = ThinFilmPDE(PINNED, numerics=ThinFilmNumerics(n_cells=n))
        y = film.initial_state()
        jac = film.dense_jacobian(y, math.inf)[: film.nz : 2, : film.nz : 2]
        largest.append(np.max(np.abs(np.linalg.eigvals(jac))))
    assert largest[1] > 1e8
    assert 16 / 1.5 < largest[1] / largest[0] < 16 * 1.5


def test_pypde_explicit_solver_fails_where_ours_succeeds():
    """py-pde's explicit Euler on the pinned film blows up at a step ten times 2/lambda_max."""
    model = ThinFilmPDE(PINNED, numerics=ThinFilmNumerics(n_cells=32))
    state = model.get_initial_state()
    lam = model.largest_rate()
    assert lam > 1e7  # measured 2.6e7 at n_cells = 32, k_ev = 1e-3
    try:
        with np.errstate(all="ignore"):
            result = model.solve(state, t_range=200 * 20.0 / lam, dt=20.0 / lam, solver="euler", tracker=None)
        blew_up = not np.all(np.isfinite(result.data)) or np.max(np.abs(result.data)) > 1e3 * np.max(state.data)
    except FloatingPointError:  # the film went negative and the kernel refused it
        blew_up = True
    assert blew_up
    # below the stability limit the same solver is fine, but covers only 1e-5 tau_ev in 200 steps
    stable = model.solve(state, t_range=200 * 0.5 / lam, dt=0.5 / lam, solver="euler", tracker=None)
    height, initial = stable[0], state[0]
    assert np.all(height.data > 0)
    assert abs(height.integral / initial.integral - 1.0) < 1e-3


@pytest.mark.parametrize("measure", ["fit", "local"])
def test_angle_rate_is_the_derivative_along_the_flow(measure):
    """grad theta . f (analytic) against a central difference of theta along f.

    Reference: central differences theta(y +- d f), d small; relative error ~1e-6."""
    film = ThinFilmPDE(reduced.Scene(k_ev=1e-3), ThinFilmModel(angle=measure), ThinFilmNumerics(n_cells=32))
    y = film.initial_state()
    rng = np.random.default_rng(2)
    y[: film.nz : 2] *= 1 + 0.01 * rng.standard_normal(film.n)
    f = film.rhs(y, 0.0)
    delta = 1e-8
    numeric = (film.angle(y + delta * f) - film.angle(y - delta * f)) / (2 * delta)
    assert abs(film.angle_rate(y, 0.0) - numeric) < 1e-5 * max(1.0, abs(numeric))


def test_the_film_reads_its_choices_from_the_model():
    """The model object decides the angle, flux shape, cut-off and diffusion of the film."""
    model = ThinFilmModel(angle="volume", evaporation="diffusion-limited", cutoff_height=2e-2, peclet=50.0)
    film = ThinFilmPDE(reduced.Scene(k_ev=1e-3), model, ThinFilmNumerics(n_cells=32))
    y = film.initial_state()
    y[film.i_volume] = 0.5
    assert film.model is model
    assert film.angle(y) == film.angle_volume(y) == 0.4 * 0.5
    assert film.cutoff == 2e-2 and film.diffusion == 1.0 / 50.0
    # the diffusion-limited weights are int xi (1 - xi^2)^(-1/2) dxi per cell: 1 over the drop
    assert abs(film.flux_weight.sum() - 1.0) < 1e-14
    assert friction_of(film.scene, STATE_SLIP) == 0.0
    assert friction_of(film.scene, STATE_STICK) == 100.0


def test_the_film_refuses_arguments_of_the_wrong_kind():
    with pytest.raises(ValueError, match="model"):
        ThinFilmPDE(PINNED, ThinFilmNumerics(n_cells=32))
    with pytest.raises(ValueError, match="numerics"):
        ThinFilmPDE(PINNED, ThinFilmModel(), ThinFilmModel())
    with pytest.raises(ValueError, match="scene"):
        ThinFilmPDE({"k_ev": 1e-3})


@pytest.mark.parametrize("angle", ["fit", "local", "volume"])
def test_bordered_solve_is_the_dense_solve(angle):
    """The solver's structured solve of (I - gh J) x = r (banded cells, Sherman-Morrison for
    the evaporation, the line speed's row and the grid motion's reply) against numpy's dense
    solve with `dense_jacobian`, on a receding line: equal to the dense solve's round-off."""
    film = ThinFilmPDE(reduced.Scene(k_ev=1e-3, theta_r=0.2), ThinFilmModel(angle=angle), ThinFilmNumerics(n_cells=40))
    y = film.initial_state()
    rng = np.random.default_rng(2)
    y[: film.nz] *= 1 + 0.05 * rng.standard_normal(film.nz)
    y[film.i_radius], y[film.i_volume] = 0.9, 0.8
    system = FilmSystem(film, y)
    if system.mode != STATE_SLIP:
        system.handle_event(SWITCH, 0.0, y, None)  # stick -> slip
    assert system.mode == STATE_SLIP
    system.evaluate(0.0, y, True)
    jac = film.dense_jacobian(y, 0.0)
    for gh in (1e-6, 1e-3):
        assert system.factor(gh)
        r = rng.standard_normal(film.size)
        expected = np.linalg.solve(np.eye(film.size) - gh * jac, r)
        assert np.max(np.abs(system.solve(r) - expected)) < 1e-9 * np.max(np.abs(expected))
        # the liquid (cells, E) and the solute (cells, D) sums of r are kept to round-off
        x = system.solve(r)
        assert (
            abs(x[film.sl_w].sum() + x[film.i_evaporated] - r[film.sl_w].sum() - r[film.i_evaporated])
            < 1e-13 * np.abs(r).sum()
        )
        assert (
            abs(x[film.sl_m].sum() + x[film.i_deposit] - r[film.sl_m].sum() - r[film.i_deposit])
            < 1e-13 * np.abs(r).sum()
        )


class _VanDerPol:
    """y'' = mu (1 - y^2) y' - y, mu = 5, as a `thinfilm.stiff.StiffSystem` with its exact Jacobian."""

    def evaluate(self, t, y, want_jacobian):
        if want_jacobian:
            self.jacobian = np.array([[0.0, 1.0], [-10.0 * y[0] * y[1] - 1.0, 5.0 * (1.0 - y[0] ** 2)]])
        return np.array([y[1], 5.0 * (1.0 - y[0] ** 2) * y[1] - y[0]])

    def factor(self, gamma_h):
        self.matrix = np.eye(2) - gamma_h * self.jacobian
        return True

    def solve(self, rhs):
        return np.linalg.solve(self.matrix, rhs)

    def admissible(self, y):
        return True

    def error_norm(self, y, y_new, k1, k2, h, rtol, atol, kinked=True):
        return 0.0


class _Decay(_VanDerPol):
    """y' = -y, admissible only while y > 0.6, its every step's error 0.81 of the tolerance:
    a step that leaves the domain with an error the controller would keep the size for."""

    def evaluate(self, t, y, want_jacobian):
        self.jacobian = -np.eye(1)
        return -y

    def factor(self, gamma_h):
        self.matrix = np.eye(1) - gamma_h * self.jacobian
        return True

    calls = 0

    def admissible(self, y):
        self.calls += 1
        if self.calls > 100:  # the same step tried again and again
            raise RuntimeError("the step was retried at the same size")
        return bool(y[0] > 0.6)

    def error_norm(self, y, y_new, k1, k2, h, rtol, atol, kinked=True):
        return 0.81


def test_a_step_that_leaves_the_domain_is_retried_shorter():
    """A step outside the domain (`admissible` False) is halved, whatever its error: the
    error's factor 0.9 * 0.81^-1/2 = 1 had the Fig. 2 scene at n_cells = 1600 retry the
    same step without end late in drying. ROS2 from y = 1 at h = 1: its stage
    1 - h / (1 + gamma h) = 0.63 is admissible, its step (0.47) is not; at h = 1/2 both are
    (0.73, 0.64)."""
    integrator = RosenbrockIntegrator(_Decay(), np.array([1.0]), 0.0, 1e-3, 1e-6, 1.0, "ros2")
    integrator.step()
    assert integrator.n_rejected == 1 and integrator.t == 0.5


@pytest.mark.parametrize(("method", "low", "high"), [("ros2", 1.4, 2.2), ("ros34pw2", 2.6, 3.3)])
def test_rosenbrock_methods_reach_their_order(method, low, high):
    """Fixed steps 1/50 .. 1/400 to t = 1 on van der Pol (mu = 5): observed order of y(1)
    from successive differences, measured 1.57, 1.71 (ROS2, approaching 2) and 2.83, 2.91
    (ROS34PW2, third order); a wrong coefficient of ROS34PW2 drops it to 2 or below."""
    ends = []
    for steps in (50, 100, 200, 400):
        integrator = RosenbrockIntegrator(_VanDerPol(), np.array([2.0, 0.0]), 0.0, 1.0, 1.0, 1.0 / steps, method)
        for _ in range(steps):
            integrator.h = 1.0 / steps  # a zero error norm grows the step by 4: a fresh Jacobian each step
            integrator.step()
        ends.append(integrator.y[0])
    differences = np.diff(ends)
    orders = np.log2(np.abs(differences[:-1] / differences[1:]))
    assert np.all((orders > low) & (orders < high)), orders


def test_third_order_method_keeps_the_film_clean_and_agrees_with_ros2():
    """The pinned drop (k_ev = 1e-3, n_cells = 100) to V = 0.2 with ROS34PW2 at rtol 1e-8:
    liquid and solute conserved to 1e-12, at most 20 % of the steps rejected, the solute
    inside r = 0.5 and 0.9 within 1e-6 of ROS2's at rtol 1e-7 (measured: 1.0e-7, 3.2e-7 in
    295 steps against 3677; ROS2 at 1e-6 is 1.1e-7, 2.4e-7 from it; twice the cells move
    them by 4e-4)."""
    scene = reduced.Scene(k_ev=1e-3, theta_r=0.0)
    radii = np.array([0.5, 0.9])
    runs = {}
    for method, rtol in (("ros2", 1e-7), ("ros34pw2", 1e-8)):
        ds = thinfilm.simulate(scene, n_cells=100, rtol=rtol, volume_end=0.2, progress=False, method=method)
        runs[method] = thinfilm.cumulative_deposit(ds, radii)
        assert ds.attrs["max_volume_error"] < 1e-12 and ds.attrs["max_solute_error"] < 1e-12
        assert ds.attrs["rejected_steps"] <= 0.2 * ds.attrs["steps"]
        assert ds.attrs["numerics_method"] == method
    assert np.max(np.abs(runs["ros34pw2"] - runs["ros2"])) < 1e-6
