"""Code verification of the film's discretisation by manufactured solutions (Roache; Oberkampf & Roy).

A smooth height h(xi, t) = A(t) (1 - xi^2)(1 + b xi^2), a solute concentration c(xi, t) =
1 + g(t) xi^2 and a receding line R(t) = exp(-beta t) (the line speed -beta R replaces
Eq. 9) are chosen; the source terms they need are added to the film's semi-discrete
equations, and the computed cell volumes, solute masses and R are compared with the exact
cell integrals of the chosen fields.

- Space: the source is the continuum one, each cell's exact rate of change minus the exact
  fluxes through its faces (the moving-grid term included) plus its evaporation; the
  discrete solution then differs from the exact cell integrals by the discretisation
  error alone, second order in the cells (the scheme's formal order: centred fluxes on
  faces, van Leer's limited slope where the concentration is monotone).
- Time: the source is the discrete one, Y'(t) - f(Y(t)) for the exact cell integrals Y,
  so Y is the exact solution of the semi-discrete system and the error is the time
  stepping's alone; ROS2 at fixed steps is second order.

Uniform evaporation without cut-off (no dry edge, the evaporation of each cell is exact),
no diffusion, k_ev = 0.1 (stiff enough to need the implicit steps, quick to integrate).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import reduced
from thinfilm import ThinFilmModel, ThinFilmNumerics
from thinfilm.film import ThinFilmPDE
from thinfilm.film_system import FilmSystem
from thinfilm.integrator import RosenbrockIntegrator

SCENE = reduced.Scene(k_ev=0.1, theta_r=0.0)
MODEL = ThinFilmModel(cutoff_height=0.0, angle="volume")
BETA = 0.5  # R(t) = exp(-BETA t)
SHAPE_B = 0.4  # h ~ (1 - xi^2)(1 + b xi^2)
T_END = 0.1


def amplitude(t):
    """A(t): the film thins."""
    return 0.25 * (1.0 - 0.8 * t)


AMPLITUDE_RATE = -0.2


def solute_slope(t):
    """g(t) in c = 1 + g xi^2: the concentration rises towards the line."""
    return 0.2 + t


SOLUTE_SLOPE_RATE = 1.0


class ManufacturedFilm(ThinFilmPDE):
    """The film with the manufactured line speed dR/dt = -BETA R in place of Eq. 9, and
    the exact cell integrals and face fluxes of the manufactured fields on its grid."""

    def __init__(self, n_cells):
        super().__init__(SCENE, MODEL, ThinFilmNumerics(n_cells=n_cells))
        xi = np.polynomial.Polynomial([0.0, 1.0])
        shape = np.polynomial.Polynomial([1.0, 0.0, SHAPE_B - 1.0, 0.0, -SHAPE_B])  # (1 - xi^2)(1 + b xi^2)
        faces = self.xi_face
        self.cells_p = np.diff((shape * xi).integ()(faces))  # int shape xi dxi over each cell
        self.cells_q = np.diff((shape * xi**3).integ()(faces))  # int shape xi^3 dxi
        # K = R^2 kappa = (1/xi) d/dxi (xi dh/dxi), a polynomial (the shape is even)
        curvature = (xi * shape.deriv()).deriv() // xi
        self.face_shape = shape(faces)
        self.face_capillary = (shape**3 * curvature.deriv())(faces)  # q = mobility A^4 R^-3 this

    def line_speed(self, y, k_cl):
        return -BETA * y[self.i_radius], -BETA, 0.0

    def speed_row(self, y, k_cl):
        return np.zeros(self.nz)

    def exact(self, t: float) -> np.ndarray:
        """The exact state [z, R, V, E, D] of cell integrals at time t (E and D left 0)."""
        radius, a, g = math.exp(-BETA * t), amplitude(t), solute_slope(t)
        factor = 2.0 * math.pi * radius**2 / self.v0
        y = np.zeros(self.size)
        y[self.sl_w] = factor * a * self.cells_p
        y[self.sl_m] = (factor * a * (self.cells_p + g * self.cells_q))[:-1]
        y[self.i_radius] = radius
        y[self.i_volume] = factor * a * self.cells_p.sum()
        return y

    def exact_rate(self, t: float) -> np.ndarray:
        """d/dt of `exact` (E and D left 0)."""
        radius, a, g = math.exp(-BETA * t), amplitude(t), solute_slope(t)
        speed = -BETA * radius
        scale = 2.0 * math.pi / self.v0
        d_factor_a = scale * (2.0 * radius * speed * a + radius**2 * AMPLITUDE_RATE)  # d(R^2 A)/dt
        rate = np.zeros(self.size)
        rate[self.sl_w] = d_factor_a * self.cells_p
        rate[self.sl_m] = (
            d_factor_a * (self.cells_p + g * self.cells_q) + scale * radius**2 * a * SOLUTE_SLOPE_RATE * self.cells_q
        )[:-1]
        rate[self.i_radius] = speed
        rate[self.i_volume] = d_factor_a * self.cells_p.sum()
        return rate

    def exact_fluxes(self, t: float):
        """Volume and solute fluxes Phi, Psi of the exact fields through every face."""
        radius, a, g = math.exp(-BETA * t), amplitude(t), solute_slope(t)
        faces = self.xi_face
        q = self.mobility / radius**3 * a**4 * self.face_capillary
        phi = 2.0 * math.pi * radius * faces / self.v0 * (q + faces * BETA * radius * a * self.face_shape)
        return phi, phi * (1.0 + g * faces**2)

    def continuum_source(self, t: float) -> np.ndarray:
        """dY/dt - (exact flux differences - evaporation) for each cell, and V's source."""
        rate = self.exact_rate(t)
        phi, psi = self.exact_fluxes(t)
        radius = math.exp(-BETA * t)
        source = np.zeros(self.size)
        source[self.sl_w] = rate[self.sl_w] - (phi[:-1] - phi[1:]) + radius * self.flux_weight / self.flux_weight.sum()
        source[self.sl_m] = rate[self.sl_m] - (psi[:-2] - psi[1:-1])
        source[self.i_volume] = rate[self.i_volume] + radius  # dV/dt = -R + source
        return source


class SourcedSystem(FilmSystem):
    """The film's stiff system with a source added to its right-hand side (the Jacobian is the film's)."""

    def __init__(self, film, y0, source):
        super().__init__(film, y0)
        self.source = source

    def evaluate(self, t, y, want_jac):
        return super().evaluate(t, y, want_jac) + self.source(t)


def film_of(n_cells: int) -> ManufacturedFilm:
    return ManufacturedFilm(n_cells)


def cell_error(film: ThinFilmPDE, y: np.ndarray, t: float) -> float:
    """The larger L1 error of the cell volumes and of the solute masses, relative to the
    exact total of each, or the error of R if larger."""
    exact = film.exact(t)
    errors = [np.abs(y[part] - exact[part]).sum() / exact[part].sum() for part in (film.sl_w, film.sl_m)]
    errors.append(abs(y[film.i_radius] - exact[film.i_radius]))
    return max(errors)


def observed_orders(errors, ratio=2.0):
    errors = np.asarray(errors)
    return np.log(errors[:-1] / errors[1:]) / math.log(ratio)


def test_manufactured_flow_leaves_through_the_line_cell():
    """The exact fields carry solute outwards through the line cell's inner face, as the
    scheme's bookkeeping assumes (solute entering the line cell is deposited), over the run."""
    film = film_of(32)
    for t in (0.0, T_END):
        phi, psi = film.exact_fluxes(t)
        assert phi[-2] > 0.0 and psi[-2] > 0.0


def test_space_order_of_the_manufactured_solution():
    """Cell volumes, solute masses and R at t = 0.1 against the exact cell integrals:
    observed order 2 (1.8..2.2) from n_cells = 16 to 64 at rtol 1e-6 (measured: L1 errors
    6.2e-3, 1.5e-3, 3.9e-4 of the volumes; at rtol 1e-7 they move by 1 %: time error is
    not what is measured)."""
    errors = []
    for n in (16, 32, 64):
        film = film_of(n)
        system = SourcedSystem(film, film.exact(0.0), film.continuum_source)
        integrator = RosenbrockIntegrator(system, film.exact(0.0), 0.0, rtol=1e-6, atol=1e-12)
        while integrator.t < T_END:
            integrator.h = min(integrator.h, T_END - integrator.t)
            integrator.step()
        errors.append(cell_error(film, integrator.y, T_END))
    orders = observed_orders(errors)
    assert errors[0] > 1e-5  # the discretisation error is there to be measured
    assert np.all((orders > 1.8) & (orders < 2.2)), (errors, orders)


def test_time_order_of_rosenbrock_steps_on_the_manufactured_solution():
    """Fixed steps T/20 .. T/160 with the discrete source Y' - f(Y) (Y the exact cell
    integrals, so the semi-discrete solution is Y, and the line moves): the observed order
    rises towards ROS2's 2 as the step shrinks (measured 1.46, 1.58, 1.70). Below 2 at
    these steps is the order reduction of Rosenbrock methods on stiff parabolic problems
    (the stiff modes' share of the source's time derivative; the film without a source
    shows 1.65-1.71 at T/10 .. T/160 against its own finer steps); first order, or an
    error that does not fall, fails."""
    film = film_of(16)
    unsourced = FilmSystem(film, film.exact(0.0))

    def source(t):
        return film.exact_rate(t) - unsourced.evaluate(t, film.exact(t), False)

    errors = []
    for steps in (20, 40, 80, 160):
        system = SourcedSystem(film, film.exact(0.0), source)
        integrator = RosenbrockIntegrator(system, film.exact(0.0), 0.0, rtol=1e6, atol=1e6)
        for _ in range(steps):
            integrator.h = T_END / steps
            integrator.step()
        errors.append(cell_error(film, integrator.y, T_END))
    orders = observed_orders(errors)
    assert np.all(np.diff(orders) > 0.0), orders
    assert np.all((orders > 1.35) & (orders < 2.2)) and orders[-1] > 1.6, (errors, orders)


@pytest.mark.parametrize("n_cells", [24])
def test_manufactured_run_conserves_to_round_off(n_cells):
    """With the source, liquid and solute are no longer conserved, but the scheme's own
    bookkeeping is: the cells' change equals the integrated source and evaporation to
    round-off at every step (the flux form, the grid motion included)."""
    film = film_of(n_cells)
    y0 = film.exact(0.0)
    zero = np.zeros(film.size)
    system = SourcedSystem(film, y0, lambda t: zero)
    integrator = RosenbrockIntegrator(system, y0, 0.0, rtol=1e-6, atol=1e-10)
    while integrator.t < 0.05:
        integrator.step()
        y = integrator.y
        assert abs(y[film.sl_w].sum() + y[film.i_evaporated] - y0[film.sl_w].sum()) < 1e-14
        assert abs(y[film.sl_m].sum() + y[film.i_deposit] - y0[film.sl_m].sum()) < 1e-14
