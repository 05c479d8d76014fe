r"""An independent finite-element reference for the thin film's pinned drop.

The film (`thinfilm.film`) is a finite-volume scheme on cell means with a Rosenbrock
integrator; this module solves the same height equation for a pinned line (R = 1) with a
different discretisation in space and in time, so that the two agree only where both are
right (code verification by comparison; the film's own orders are in `thinfilm/README.md`).

Equations (units R0 = 1, tau_ev = 1, the pinned line at r = 1):

.. math::

    \partial_t h = -\frac{1}{r}\partial_r (r\, M h^3 \partial_r \kappa) - J(h) + S, \qquad
    \kappa = \frac{1}{r}\partial_r (r \partial_r h), \qquad
    J(h) = \frac{V_0}{2\pi} \frac{T(h / h_c)}{\int_0^1 T(h / h_c)\, r\, dr},

with M = gamma / (3 eta) = V0^(1/3) / (3 theta_e^3 k_ev) (as `thinfilm.ThinFilmPDE.mobility`),
V0 = pi theta_0 / 4 the initial volume, T the C^2 smooth step x^3 (10 - 15 x + 6 x^2) of the
film's taper (`thinfilm.model.ThinFilmModel.cutoff_height` h_c; T = 1 for h_c = 0), so that
the evaporation is rescaled to dV/dt = -R = -1 exactly, as in the film; S is a source for
manufactured solutions (0 for the drop). The drop starts as the film does, h = theta_0 / 2
(1 - r^2), and V(t) = 1 - t (in V0).

Boundary conditions, as the film imposes them: h = 0 at the line (the film's ghost cell -h
beyond it), strongly; no flux through the line: the film sets the line face's flux to 0;
here the weak form of the height equation is tested only with functions that vanish at
r = 1 (h is given there), and the flux r M h^3 kappa' through the line vanishes with h^3;
the boundary term of the curvature equation, r h'(1) psi(1), is kept with the slope of the
discrete h (no condition on the contact angle, as in the film). At the axis the weight r
makes both equations' boundary terms vanish (symmetry, natural).

Discretisation. Quadratic (P2) Lagrange elements for h and kappa (a mixed method) on the
mesh r_k = 1 - (1 - k/n)^g, graded towards the line (g = 2 by default: the elements at the
line are n times finer than at the axis, where the taper's band and the film's slope
change fastest), six-point Gauss quadrature with the weight r. The integral of T is a
third unknown (a scalar s with the algebraic equation s = int T r dr), which keeps the
Jacobian sparse: the semi-discrete system is the index-1 DAE

.. math::

    \mathsf{M} \dot h = F_h(h, \kappa, s), \qquad 0 = -\mathsf{K} h + b(h) - \mathsf{M}_\kappa \kappa, \qquad
    0 = \int_0^1 T(h/h_c)\, r\, dr - s,

integrated by the L-stable, stiffly accurate ESDIRK3(2) of Kvaerno (2004; four stages,
order 3, stage order 2, the embedded order-2 solution is its third stage), with a Newton
iteration on the exact sparse Jacobian (scipy's SuperLU), the embedded error filtered by
(M - h gamma J)^-1 M (Hairer and Wanner's estimate for stiff problems) and a standard step
size controller. The Jacobian is taken at the start of each step and again at the current
iterate when Newton contracts slower than 0.3 (on long steps the h^3 mobility changes across
the step: with the start's Jacobian only, 89 of 191 steps failed in Newton at rtol 1e-5, 100
elements; now 2 of 43); the stages start from the last step's slope. Steps end exactly at
the output times.

`pinned_drop(n_elements, rtol, volumes)` is the entry point; `PinnedFilmFE` is the
discretisation (for manufactured solutions, `manufactured_source`).

Which drop. `PINNED_SCENE` is the film's pinned drop with the line held (alpha = inf): the
scene ``Scene(theta_r=0, k_ev=1e-3)`` with its default alpha = 100 is in the stick state but
creeps (R = 0.971 at V = 0.25, film at N = 200), so it is not a pinned line. The cut-off is
the film's default 1e-3 (its band unresolved below N ~ 400, but the comparison is clean and
second order from N = 100 at V = 0.25 and 0.75, from N = 200 at V = 0.5); with the order
tests' 2e-2 the film is closer (3.9e-6 at N = 100, V = 0.25) and just as monotone.

Measured (``python -m comparisons.scripts.fem_reference``; CPU seconds, the 2-core machine
shared with other work):

- Code verification, the manufactured film (`manufactured_film`: k_ev = 0.1, cut-off 0.02):
  L2 error of h at t = 0.5 (rtol 1e-11) 1.7e-4, 1.4e-5, 1.8e-6, 2.2e-7, 2.8e-8 for 4 .. 64
  elements, orders 3.6, 2.99, 2.99, 3.00 (P2: 3); in time, fixed steps T/5 .. T/80 on 16
  elements against rtol 1e-12: orders 2.97, 2.97, 2.98, 2.98 (ESDIRK3(2): 3).
- The pinned drop (k_ev = 1e-3, cut-off 1e-3), max over r of |h_n - h_2n| at V = 0.75, 0.5,
  0.25, rtol 1e-9: 50 -> 100 -> .. -> 800 elements: at V = 0.25 5.6e-7, 6.7e-8, 7.7e-9,
  9.3e-10, orders 3.07, 3.13, 3.04 (monotone); at V = 0.5 3.29, 3.12, 3.06; at V = 0.75
  3.30, 3.15, then 0.60 where the time error (~1e-10) is reached. Richardson's estimate of
  the error at 800 elements: 1.3e-10 (V = 0.25); at 400 elements ~1e-9. In rtol (200
  elements), 1e-6 .. 1e-10: at V = 0.25 1.32e-8, 1.29e-9, 1.18e-10, 1.13e-11 (orders 1.01,
  1.04, 1.02 per decade), at V = 0.5 4.5e-9, 9.3e-10, 2.1e-10, 1.3e-11 (monotone, 0.65 ..
  1.2); at V = 0.75 the differences (1.0e-8, 4.5e-12, 3.4e-10, 2.2e-13) are not monotone: a
  time error of at most 1e-8 at rtol 1e-6, 3.4e-10 at 1e-8. Liquid volume |V_fe - (1 - t)|
  3.1e-8 (50 elements) .. 9.7e-13 (800), fourth order (the flux through the line vanishes
  with h^3, weakly).
- The film (rtol 1e-7) against the FE (400 elements, rtol 1e-9), max over the film's cells
  of |h_film - h_fem| (cell means), V = 0.75 / 0.5 / 0.25: N = 100 8.0e-6 / 5.3e-6 / 1.1e-4,
  200 1.8e-6 / 2.2e-6 / 2.9e-5, 400 4.3e-7 / 6.2e-7 / 7.1e-6, 800 1.1e-7 / 1.6e-7 / 1.7e-6,
  1600 2.7e-8 / 4.0e-8 / 4.0e-7; orders 2.11, 2.08, 1.97, 2.02 (V = 0.75), 1.30, 1.80, 1.96,
  2.00 (0.5), 1.93, 2.02, 2.03, 2.12 (0.25). The FE's own error (~1e-9) is below the film's
  by 25 or more (400 at V = 0.25), so this is the film's error; its own estimate by
  refinement (|h_N - h_N/2| / 3) is within 0.68 .. 1.12 of it at every N >= 200: the two
  references agree to within their errors. The film's fitted angle (r <= 0.6) converges to
  the FE's at second order (at V = 0.25: -2.5e-4, -6.4e-5, -1.5e-5, -3.6e-6, -7.3e-7 for
  N = 100 .. 1600).
- Cost to V = 0.25 at rtol 1e-7 (least of three, interleaved in one process): FE 1.63 s
  (200 elements), 2.29 s (400), the film 0.39 s (N = 200); at rtol 1e-9 the FE takes 7.0 s
  (200), 12.0 s (400), 20.3 s (800) to V = 0.25 with outputs at 0.75 and 0.5.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import splu

from reduced.contract import Scene, check_integer, check_range

#: Gauss-Legendre points and weights on [0, 1] (six points: exact to degree 11, enough for
#: h^3 kappa' phi' r, degree 9 on P2)
_GAUSS_X, _GAUSS_W = np.polynomial.legendre.leggauss(6)
GAUSS_POINTS = 0.5 * (_GAUSS_X + 1.0)
GAUSS_WEIGHTS = 0.5 * _GAUSS_W

#: Kvaerno's ESDIRK3(2): gamma, the Butcher matrix (stage 1 explicit, stiffly accurate:
#: the last row is b, the third row the embedded order-2 solution's)
ESDIRK_GAMMA = 0.4358665215084590
_g = ESDIRK_GAMMA
_a32 = (0.5 - _g) / (2.0 * _g)
_b2 = 1.0 / (12.0 * _g * (1.0 - 2.0 * _g))
_b3 = 0.5 - _g - 2.0 * _g * _b2
ESDIRK_A = np.array(
    [
        [0.0, 0.0, 0.0, 0.0],
        [_g, _g, 0.0, 0.0],
        [1.0 - _g - _a32, _a32, _g, 0.0],
        [1.0 - _b2 - _b3 - _g, _b2, _b3, _g],
    ]
)
ESDIRK_C = ESDIRK_A.sum(axis=1)
#: Newton stops when its remaining error is this fraction of the tolerance
NEWTON_TOLERANCE = 1e-5


def _basis(x):
    """P2 Lagrange basis on [0, 1] (nodes 0, 1/2, 1) and its derivative, at points x: (3, len(x))."""
    x = np.asarray(x, dtype=float)
    value = np.stack([2.0 * (x - 0.5) * (x - 1.0), -4.0 * x * (x - 1.0), 2.0 * x * (x - 0.5)])
    slope = np.stack([4.0 * x - 3.0, -8.0 * x + 4.0, 4.0 * x - 1.0])
    return value, slope


def taper(x):
    """The film's C^2 smooth step T(x) on [0, 1] (0 below, 1 above) and its derivative."""
    x = np.clip(x, 0.0, 1.0)
    return x**3 * (10.0 + x * (6.0 * x - 15.0)), 30.0 * x**2 * (1.0 - x) ** 2


def graded_mesh(n_elements: int, grading: float = 2.0) -> np.ndarray:
    """Element ends r_k = 1 - (1 - k/n)^grading, k = 0..n: finer towards the line r = 1."""
    x = np.linspace(0.0, 1.0, n_elements + 1)
    r = 1.0 - (1.0 - x) ** grading
    r[0], r[-1] = 0.0, 1.0
    return r


class FEMError(RuntimeError):
    """The time integration could not go on: the step size collapsed or Newton failed.

    Carries the time reached (``.time``) and the state there (``.state``)."""

    def __init__(self, message: str, time: float, state: np.ndarray):
        super().__init__(message)
        self.time = time
        self.state = state


class PinnedFilmFE:
    r"""The P2 mixed finite-element discretisation of the pinned film (module docstring).

    Unknowns ``y = [h_0 .. h_{N-1}, kappa_0 .. kappa_N, s]`` on the nodes r_0 = 0 .. r_N = 1
    (N = 2 n_elements; h_N = 0 is not an unknown).

    Parameters
    ----------
    n_elements : int
        Number of elements, at least 2.
    mobility : float
        M = gamma / (3 eta) (R0 / tau_ev).
    cutoff : float
        The evaporation taper's height h_c (R0), 0 for none.
    volume_factor : float
        V0 (R0^3): the rescaled evaporation removes V0 per unit time.
    grading : float
        Exponent of the mesh map (`graded_mesh`), in [1, 4].
    source : callable, optional
        S(r, t) added to the height equation (manufactured solutions), vectorised in r.
    """

    def __init__(
        self,
        n_elements: int,
        mobility: float,
        cutoff: float,
        volume_factor: float,
        grading: float = 2.0,
        source: Callable | None = None,
    ):
        self.n_elements = ne = check_integer("n_elements", n_elements, 2, 100_000)
        self.mobility = check_range("mobility", mobility, 0.0, low_open=True)
        self.cutoff = check_range("cutoff", cutoff, 0.0, 0.1)
        self.volume_factor = check_range("volume_factor", volume_factor, 0.0, low_open=True)
        self.grading = check_range("grading", grading, 1.0, 4.0)
        self.source = source
        self.element_ends = graded_mesh(ne, self.grading)
        left, length = self.element_ends[:-1], np.diff(self.element_ends)
        self.nodes = np.empty(2 * ne + 1)
        self.nodes[0::2] = self.element_ends
        self.nodes[1::2] = left + 0.5 * length
        self.n_nodes = 2 * ne + 1
        self.n_free = 2 * ne  # h at every node but the line's
        self.connectivity = 2 * np.arange(ne)[:, None] + np.arange(3)[None, :]
        value, slope = _basis(GAUSS_POINTS)
        self.phi = value.T  # (q, 3)
        self.r_q = left[:, None] + length[:, None] * GAUSS_POINTS[None, :]  # (e, q)
        self.dphi = slope.T[None, :, :] / length[:, None, None]  # (e, q, 3) d phi / dr
        self.weight = GAUSS_WEIGHTS[None, :] * length[:, None] * self.r_q  # (e, q): dr with the weight r
        self.mass = self._assemble(np.einsum("eq,qa,qb->eab", self.weight, self.phi, self.phi))
        self.stiffness = self._assemble(np.einsum("eq,eqa,eqb->eab", self.weight, self.dphi, self.dphi))
        # the boundary term r h'(1) psi(1) of the curvature equation: h' of the last element at r = 1
        _, end_slope = _basis([1.0])
        boundary = sp.lil_matrix((self.n_nodes, self.n_nodes))
        boundary[self.n_nodes - 1, self.connectivity[-1]] = end_slope[:, 0] / length[-1]
        self.curvature_operator = (-self.stiffness + boundary.tocsr()).tocsr()[:, : self.n_free]
        nf, nn = self.n_free, self.n_nodes
        self.size = nf + nn + 1
        self.sl_h, self.sl_k, self.i_s = slice(0, nf), slice(nf, nf + nn), nf + nn
        self.mass_h = self.mass[:nf, :nf].tocsc()
        self.dae_mass = sp.block_diag([self.mass_h, sp.csc_matrix((nn + 1, nn + 1))], format="csc")
        rows = np.broadcast_to(self.connectivity[:, :, None], (ne, 3, 3))
        cols = np.broadcast_to(self.connectivity[:, None, :], (ne, 3, 3))
        self._rows, self._cols = rows.ravel(), cols.ravel()

    # ------------------------------------------------------------------ assembly
    def _assemble(self, local) -> sp.csr_matrix:
        ne = self.n_elements
        rows = np.broadcast_to(self.connectivity[:, :, None], (ne, 3, 3)).ravel()
        cols = np.broadcast_to(self.connectivity[:, None, :], (ne, 3, 3)).ravel()
        return sp.csr_matrix((np.ravel(local), (rows, cols)), shape=(self.n_nodes, self.n_nodes))

    def _scatter(self, local) -> np.ndarray:
        return np.bincount(self.connectivity.ravel(), weights=np.ravel(local), minlength=self.n_nodes)

    def nodal_height(self, y) -> np.ndarray:
        """h at every node (R0), the line's 0."""
        return np.concatenate([y[self.sl_h], [0.0]])

    def _fields(self, y):
        h_e = self.nodal_height(y)[self.connectivity]  # (e, 3)
        k_e = y[self.sl_k][self.connectivity]
        h_q = h_e @ self.phi.T  # (e, q)
        dk_q = np.einsum("ea,eqa->eq", k_e, self.dphi)
        if self.cutoff > 0.0:
            t_q, dt_q = taper(h_q / self.cutoff)
            dt_q = dt_q / self.cutoff
        else:
            t_q, dt_q = np.ones_like(h_q), np.zeros_like(h_q)
        return h_q, dk_q, t_q, dt_q

    def rhs(self, t, y) -> np.ndarray:
        """F(t, y) of the DAE M y' = F (module docstring)."""
        h_q, dk_q, t_q, _ = self._fields(y)
        s = y[self.i_s]
        c = self.volume_factor / (2.0 * math.pi)
        flux = self.weight * self.mobility * h_q**3 * dk_q  # r M h^3 kappa'
        local = np.einsum("eq,eqa->ea", flux, self.dphi)
        local -= np.einsum("eq,qa->ea", self.weight * c * t_q / s, self.phi)
        if self.source is not None:
            local += np.einsum("eq,qa->ea", self.weight * self.source(self.r_q, t), self.phi)
        f = np.empty(self.size)
        f[self.sl_h] = self._scatter(local)[: self.n_free]
        f[self.sl_k] = self.curvature_operator @ y[self.sl_h] - self.mass @ y[self.sl_k]
        f[self.i_s] = float(np.sum(self.weight * t_q)) - s
        return f

    def jacobian(self, t, y) -> sp.csc_matrix:
        """dF/dy, sparse (exact)."""
        h_q, dk_q, t_q, dt_q = self._fields(y)
        s = y[self.i_s]
        c = self.volume_factor / (2.0 * math.pi)
        nf, nn = self.n_free, self.n_nodes
        w = self.weight
        # d/dh_b of r M h^3 kappa' phi_a' and of -c T(h)/s phi_a
        dflux = np.einsum("eq,eqa,qb->eab", w * 3.0 * self.mobility * h_q**2 * dk_q, self.dphi, self.phi)
        dflux -= np.einsum("eq,qa,qb->eab", w * c * dt_q / s, self.phi, self.phi)
        dkappa = np.einsum("eq,eqa,eqb->eab", w * self.mobility * h_q**3, self.dphi, self.dphi)
        hh = sp.csr_matrix((dflux.ravel(), (self._rows, self._cols)), shape=(nn, nn))[:nf, :nf]
        hk = sp.csr_matrix((dkappa.ravel(), (self._rows, self._cols)), shape=(nn, nn))[:nf, :]
        hs = self._scatter(np.einsum("eq,qa->ea", w * c * t_q / s**2, self.phi))[:nf]
        sh = self._scatter(np.einsum("eq,qa->ea", w * dt_q, self.phi))[:nf]
        return sp.bmat(
            [
                [hh, hk, sp.csr_matrix(hs[:, None])],
                [self.curvature_operator, -self.mass, None],
                [sp.csr_matrix(sh[None, :]), None, sp.csr_matrix([[-1.0]])],
            ],
            format="csc",
        )

    def consistent_state(self, h_nodes) -> np.ndarray:
        """The state vector with heights `h_nodes` (all nodes; the line's is dropped) and the
        curvature and taper integral that satisfy the algebraic equations."""
        y = np.zeros(self.size)
        y[self.sl_h] = np.asarray(h_nodes, dtype=float)[: self.n_free]
        y[self.sl_k] = splu(self.mass.tocsc()).solve(self.curvature_operator @ y[self.sl_h])
        _, _, t_q, _ = self._fields(y)
        y[self.i_s] = float(np.sum(self.weight * t_q))
        return y

    # ------------------------------------------------------------------ functionals
    def height(self, y, r) -> np.ndarray:
        """h(r) of the finite-element solution at points r in [0, 1]."""
        r = np.asarray(r, dtype=float)
        e = np.clip(np.searchsorted(self.element_ends, r, side="right") - 1, 0, self.n_elements - 1)
        left = self.element_ends[e]
        x = (r - left) / (self.element_ends[e + 1] - left)
        value, _ = _basis(x)
        return np.sum(self.nodal_height(y)[self.connectivity[e]] * np.moveaxis(value, 0, -1), axis=-1)

    def slope_at_line(self, y) -> float:
        """-dh/dr at r = 1: the local contact angle of the discrete solution."""
        _, end_slope = _basis([1.0])
        h_e = self.nodal_height(y)[self.connectivity[-1]]
        return float(-(h_e @ end_slope[:, 0]) / (self.element_ends[-1] - self.element_ends[-2]))

    def volume(self, y) -> float:
        """The liquid volume int h 2 pi r dr / V0."""
        h_q = self.nodal_height(y)[self.connectivity] @ self.phi.T
        return float(2.0 * math.pi * np.sum(self.weight * h_q) / self.volume_factor)

    def interval_means(self, y, edges) -> np.ndarray:
        """The r-weighted mean of h over each interval [edges_i, edges_i+1] (the film's cell
        means, when `edges` are its faces), exact: integrated piecewise over the elements."""
        edges = np.asarray(edges, dtype=float)
        breaks = np.union1d(edges, self.element_ends[(self.element_ends > edges[0]) & (self.element_ends < edges[-1])])
        a, b = breaks[:-1], breaks[1:]
        x3, w3 = np.polynomial.legendre.leggauss(3)  # exact for the cubic h r on an element piece
        points = 0.5 * (a[:, None] + b[:, None]) + 0.5 * (b - a)[:, None] * x3[None, :]
        weights = 0.5 * (b - a)[:, None] * w3[None, :] * points
        piece = np.sum(weights * self.height(y, points), axis=1)
        cell = np.searchsorted(edges, 0.5 * (a + b), side="right") - 1
        total = np.bincount(cell, weights=piece, minlength=edges.size - 1)
        return total / (0.5 * (edges[1:] ** 2 - edges[:-1] ** 2))

    def fitted_angle(self, y, extent: float = 0.6) -> float:
        """The angle 2 sqrt(H c) at the root of the parabola H - c r^2 fitted to h over
        r <= extent (least squares with the weight r): the continuum form of the film's
        ``angle="fit"``."""
        x, w = np.polynomial.legendre.leggauss(40)
        r = 0.5 * extent * (x + 1.0)
        w = 0.5 * extent * w * r
        basis = np.stack([np.ones_like(r), -(r**2)], axis=1)
        top, curvature = np.linalg.solve(basis.T @ (w[:, None] * basis), basis.T @ (w * self.height(y, r)))
        return 2.0 * math.sqrt(top * curvature) if top > 0 and curvature > 0 else math.nan


@dataclasses.dataclass
class IntegrationStats:
    """Counters of one `integrate` call."""

    steps: int = 0
    rejected: int = 0  #: steps rejected, by the error test or a failed Newton iteration
    newton_failures: int = 0  #: of those, the steps whose Newton iteration failed
    newton_iterations: int = 0
    factorizations: int = 0


def integrate(
    system: PinnedFilmFE,
    y0: np.ndarray,
    times,
    rtol: float,
    atol: float,
    fixed_step: float | None = None,
    first_step: float = 1e-6,
    max_steps: int = 1_000_000,
) -> tuple[np.ndarray, IntegrationStats]:
    """y at each of the increasing output `times` (from t = 0) by ESDIRK3(2) with error control.

    The error norm is the RMS of the filtered embedded error of h over atol + rtol |h|;
    with `fixed_step` every step has that size (no control; for order tests) and ends at the
    output times.
    """
    times = np.asarray(times, dtype=float)
    a, c, gamma = ESDIRK_A, ESDIRK_C, ESDIRK_GAMMA
    mass = system.dae_mass
    nf = system.n_free
    stats = IntegrationStats()
    out = np.empty((times.size, y0.size))
    t, y = 0.0, y0.copy()
    f_y = system.rhs(t, y)
    dt = fixed_step if fixed_step is not None else first_step
    slope = None  # (y_n - y_n-1) / dt_n-1 of the last accepted step: the stages' first guess
    grow = True  # no step larger than the last after a Newton failure, until one succeeds
    k = 0
    while k < times.size:
        if stats.steps + stats.rejected >= max_steps:
            raise FEMError(f"no end within max_steps={max_steps} at t={t:.6g}", t, y)
        step = min(dt, times[k] - t)
        lands = step >= times[k] - t - 1e-14 * max(1.0, abs(t))
        jac = system.jacobian(t, y)
        lu = splu((mass - step * gamma * jac).tocsc())
        stats.factorizations += 1
        scale = atol + rtol * np.abs(y)
        scale[nf:] = atol + rtol * np.abs(y[nf:]) + rtol * np.max(np.abs(y[system.sl_k]))
        stages, values = [f_y], [y]
        ok = True
        fresh = False  # whether the LU holds a Jacobian taken during this step's iterations
        for i in range(1, 4):
            known = mass @ y + step * sum(a[i, j] * stages[j] for j in range(i))
            z = values[-1].copy() if slope is None else y + c[i] * step * slope
            previous = math.inf
            for iteration in range(12):
                fz = system.rhs(t + c[i] * step, z)
                residual = mass @ z - known - step * gamma * fz
                delta = lu.solve(-residual)
                z += delta
                stats.newton_iterations += 1
                size = float(np.sqrt(np.mean((delta / scale) ** 2)))
                rate = size / previous  # 0 at the first iteration
                # converged (the error left, size rate / (1 - rate) for a contraction, is
                # below NEWTON_TOLERANCE), or down to round-off: stagnating with a fresh
                # Jacobian at 1 % of the tolerance (tight tolerances: the 4th-order operator's
                # condition number on the graded mesh puts the solves' round-off there)
                contracting = 0.0 < rate < 0.9 and size * rate / (1.0 - rate) < NEWTON_TOLERANCE
                at_round_off = fresh and rate > 0.5 and size < 1e-2
                if size < NEWTON_TOLERANCE or at_round_off or contracting:
                    break
                if rate > 2.0:
                    ok = False
                    break
                if iteration >= 1 and rate > 0.3 and not fresh:
                    # the Jacobian of the step's start is too far off on a long step:
                    # take it at the current iterate (the stages after use it too)
                    lu = splu((mass - step * gamma * system.jacobian(t + c[i] * step, z)).tocsc())
                    stats.factorizations += 1
                    fresh = True
                previous = size
            else:
                ok = False
            if not ok or not np.all(np.isfinite(z)):
                ok = False
                break
            values.append(z)
            stages.append(system.rhs(t + c[i] * step, z))
        if not ok:
            stats.rejected += 1
            stats.newton_failures += 1
            if fixed_step is not None:
                raise FEMError(f"Newton failed at t={t:.6g} with the fixed step {fixed_step:g}", t, y)
            dt = 0.25 * step
            grow = False
            if dt < 1e-14:
                raise FEMError(f"step size collapsed at t={t:.6g}: Newton does not converge", t, y)
            continue
        y_new = values[3]
        # the embedded solution is stage 3; filter the difference for stiff components
        error = lu.solve(mass @ (y_new - values[2]))[:nf]
        err = float(np.sqrt(np.mean((error / (atol + rtol * np.maximum(np.abs(y[:nf]), np.abs(y_new[:nf])))) ** 2)))
        if fixed_step is None and err > 1.0:
            stats.rejected += 1
            dt = step * max(0.2, 0.9 * err ** (-1.0 / 3.0))
            continue
        stats.steps += 1
        t = times[k] if lands else t + step
        slope = (y_new - y) / step
        y, f_y = y_new, stages[3]
        if lands:
            out[k] = y
            k += 1
        if fixed_step is None:
            factor = min(4.0 if grow else 1.0, max(0.2, 0.9 * err ** (-1.0 / 3.0)) if err > 0 else 4.0)
            grow = True
            # a step shortened to land on an output time does not shrink the next one
            dt = max(dt, step * factor) if step < dt else step * factor
    return out, stats


@dataclasses.dataclass(frozen=True)
class PinnedDropFE:
    """The finite-element pinned drop at the volumes asked for (`pinned_drop`)."""

    volumes: np.ndarray  #: V0, as asked (t = 1 - V)
    nodes: np.ndarray  #: r of the P2 nodes (R0)
    heights: np.ndarray  #: h at the nodes (R0), one row per volume
    liquid_volume: np.ndarray  #: int h 2 pi r dr / V0 of the solution (V asked, up to its error)
    angle_volume: np.ndarray  #: theta_0 V / R^3 with the solution's own volume (rad)
    angle_fit: np.ndarray  #: fitted parabola's angle over r <= 0.6 (`PinnedFilmFE.fitted_angle`)
    angle_local: np.ndarray  #: -dh/dr at the line (rad)
    cpu_time: float  #: CPU seconds of the integration (process time)
    n_elements: int
    rtol: float
    stats: IntegrationStats
    system: PinnedFilmFE
    states: np.ndarray  #: the DAE states (for `system`'s functionals)

    def height(self, r, k: int = 0) -> np.ndarray:
        """h(r) at the k-th volume."""
        return self.system.height(self.states[k], r)

    def interval_means(self, edges, k: int = 0) -> np.ndarray:
        """r-weighted means of h over the intervals of `edges` at the k-th volume (the film's cells)."""
        return self.system.interval_means(self.states[k], edges)


#: the pinned drop of the film's order tests, with the line held (alpha = inf: with the default
#: alpha = 100 the stick state creeps, R = 0.971 at V = 0.25, measured at N = 200)
PINNED_SCENE = Scene(k_ev=1e-3, theta_r=0.0, alpha=math.inf)


def pinned_drop(
    n_elements: int = 200,
    rtol: float = 1e-7,
    volumes=(0.25,),
    scene: Scene | None = None,
    cutoff_height: float = 1e-3,
    grading: float = 2.0,
    atol: float | None = None,
) -> PinnedDropFE:
    """The pinned drop of `scene` (default `PINNED_SCENE`) by P2 finite elements, at `volumes`.

    Parameters
    ----------
    n_elements : int
        Elements of the graded mesh, in [2, 100000].
    rtol, atol : float
        Tolerances of the time integrator; atol (R0) defaults to rtol / 100.
    volumes : sequence of float
        Volumes (V0) in (0, 1) at which to return the solution (V = 1 - t).
    cutoff_height : float
        The evaporation taper (`thinfilm.ThinFilmModel.cutoff_height`), in [0, 0.1].
    grading : float
        Mesh grading exponent (`graded_mesh`), in [1, 4].
    """
    scene = PINNED_SCENE if scene is None else scene
    if not isinstance(scene, Scene):
        raise ValueError(f"scene={scene!r} must be a reduced.Scene")
    rtol = check_range("rtol", rtol, 1e-13, 1e-2)
    atol = rtol / 100.0 if atol is None else check_range("atol", atol, 0.0, 1e-2, low_open=True)
    volumes = np.atleast_1d(np.asarray(volumes, dtype=float))
    for v in volumes:
        check_range("volumes", float(v), 0.0, 1.0, low_open=True, high_open=True)
    order = np.argsort(-volumes)  # the integration runs in time, from the largest volume
    system = PinnedFilmFE(
        n_elements,
        mobility=scene.volume_factor ** (1.0 / 3.0) / (3.0 * scene.theta_e**3 * scene.k_ev),
        cutoff=cutoff_height,
        volume_factor=scene.volume_factor,
        grading=grading,
    )
    y0 = system.consistent_state(0.5 * scene.theta_0 * (1.0 - system.nodes**2))
    start = time.process_time()
    states, stats = integrate(system, y0, 1.0 - volumes[order], rtol, atol)
    cpu = time.process_time() - start
    states = states[np.argsort(order)]
    liquid = np.array([system.volume(y) for y in states])
    return PinnedDropFE(
        volumes=volumes,
        nodes=system.nodes.copy(),
        heights=np.array([system.nodal_height(y) for y in states]),
        liquid_volume=liquid,
        angle_volume=scene.theta_0 * liquid,
        angle_fit=np.array([system.fitted_angle(y) for y in states]),
        angle_local=np.array([system.slope_at_line(y) for y in states]),
        cpu_time=cpu,
        n_elements=int(n_elements),
        rtol=rtol,
        stats=stats,
        system=system,
        states=states,
    )


# ---------------------------------------------------------------------------- manufactured solutions
#: intervals of the quadrature of the manufactured film's evaporation integral
SOURCE_INTERVALS = 500


@dataclasses.dataclass(frozen=True)
class ManufacturedFilm:
    r"""A chosen smooth film h_m = A(t) (1 - r^2)(1 + b r^2), A = A_0 e^{-t} (1 + 0.3 sin 3t),
    and the source that makes it a solution of the pinned film's equation (module docstring):

    .. math::

        S = \partial_t h_m + \frac{1}{r}\partial_r (r M h_m^3 \partial_r \kappa_m) + J(h_m),
        \qquad \kappa_m = A (4 (b - 1) - 16 b r^2),

    so (1/r)(r M h^3 kappa')' = -32 A b M (2 h^3 + 3 r h^2 h'). It vanishes at the line with
    its flux (h^3 = 0 there) and is symmetric at the axis, as the drop's boundary conditions
    ask; the evaporation J(h_m) is the tapered, rescaled one, its integral by 6-point Gauss
    on `SOURCE_INTERVALS` intervals (its error, ~1e-13 by doubling them, is far below the
    discretisation's).
    """

    mobility: float
    cutoff: float
    volume_factor: float
    amplitude: float = 0.2
    shape: float = 0.5

    def amplitude_at(self, t):
        """A(t) and dA/dt."""
        a0 = self.amplitude
        value = a0 * np.exp(-t) * (1.0 + 0.3 * np.sin(3.0 * t))
        rate = -value + a0 * np.exp(-t) * 0.9 * np.cos(3.0 * t)
        return value, rate

    def height(self, r, t):
        """h_m(r, t) (R0)."""
        a, _ = self.amplitude_at(t)
        return a * (1.0 - r**2) * (1.0 + self.shape * r**2)

    def source(self, r, t):
        """S(r, t), vectorised in r."""
        a, rate = self.amplitude_at(t)
        b = self.shape
        h = a * (1.0 - r**2) * (1.0 + b * r**2)
        slope = a * (2.0 * (b - 1.0) * r - 4.0 * b * r**3)
        divergence = -32.0 * a * b * self.mobility * (2.0 * h**3 + 3.0 * r * h**2 * slope)
        c = self.volume_factor / (2.0 * math.pi)
        if self.cutoff > 0.0:
            ends = np.linspace(0.0, 1.0, SOURCE_INTERVALS + 1)
            rr = ends[:-1, None] + np.diff(ends)[:, None] * GAUSS_POINTS[None, :]
            ww = np.diff(ends)[:, None] * GAUSS_WEIGHTS[None, :] * rr
            total = float(np.sum(ww * taper(self.height(rr, t) / self.cutoff)[0]))
            evaporation = c * taper(h / self.cutoff)[0] / total
        else:
            evaporation = np.full_like(h, c / 0.5)
        return rate / a * h + divergence + evaporation

    def system(self, n_elements: int, grading: float = 2.0) -> PinnedFilmFE:
        """The discretisation with this source."""
        return PinnedFilmFE(
            n_elements, self.mobility, self.cutoff, self.volume_factor, grading=grading, source=self.source
        )

    def l2_error(self, system: PinnedFilmFE, y, t) -> float:
        """(int (h - h_m)^2 r dr)^(1/2) at time t, by the elements' quadrature."""
        h_q = system.nodal_height(y)[system.connectivity] @ system.phi.T
        return float(np.sqrt(np.sum(system.weight * (h_q - self.height(system.r_q, t)) ** 2)))


def manufactured_film(k_ev: float = 0.1, cutoff: float = 0.02, scene: Scene | None = None) -> ManufacturedFilm:
    """The manufactured film of `ManufacturedFilm` with the mobility of `scene` at `k_ev`."""
    scene = Scene(k_ev=k_ev) if scene is None else scene.replace(k_ev=k_ev)
    return ManufacturedFilm(
        mobility=scene.volume_factor ** (1.0 / 3.0) / (3.0 * scene.theta_e**3 * scene.k_ev),
        cutoff=cutoff,
        volume_factor=scene.volume_factor,
    )


# ---------------------------------------------------------------------------- solution verification
def refinement(
    n_elements=(50, 100, 200, 400, 800),
    rtols=(1e-6, 1e-7, 1e-8, 1e-9, 1e-10),
    volumes=(0.75, 0.5, 0.25),
    fixed_rtol: float = 1e-9,
    fixed_elements: int = 200,
    points: int = 4001,
    **options,
) -> dict:
    """The FE pinned drop refined in elements (at `fixed_rtol`) and in rtol (at `fixed_elements`).

    For each series: the largest pointwise |h_k - h_(k-1)| over `points` equally spaced r at
    each volume (rows: levels 2.., columns: volumes), the observed orders of successive
    differences (per doubling of the elements; per decade of rtol), the Richardson
    estimate of the finest level's error (|last difference| / (ratio^p - 1) at the formal
    order p, 3 in space and 1 per decade in rtol), the CPU seconds and steps of each level,
    and the fitted and local angles. `options` go to `pinned_drop` (cut-off, grading).
    """
    r = np.linspace(0.0, 1.0, points)
    out = {}
    for name, levels, ratio, formal in (
        ("n_elements", tuple(n_elements), 2.0, 3.0),
        ("rtol", tuple(rtols), 10.0, 1.0),
    ):
        runs = [
            pinned_drop(level, fixed_rtol, volumes, **options)
            if name == "n_elements"
            else pinned_drop(fixed_elements, level, volumes, **options)
            for level in levels
        ]
        profiles = np.array([[run.height(r, k) for k in range(len(volumes))] for run in runs])
        differences = np.max(np.abs(np.diff(profiles, axis=0)), axis=2)
        with np.errstate(divide="ignore", invalid="ignore"):
            orders = np.log(differences[:-1] / differences[1:]) / math.log(ratio)
        out[name] = {
            "levels": levels,
            "differences": differences,
            "orders": orders,
            "richardson": differences[-1] / (ratio**formal - 1.0),
            "cpu_time": np.array([run.cpu_time for run in runs]),
            "steps": np.array([run.stats.steps for run in runs]),
            "rejected": np.array([run.stats.rejected for run in runs]),
            "angle_fit": np.array([run.angle_fit for run in runs]),
            "angle_local": np.array([run.angle_local for run in runs]),
            "volume_error": np.array([np.max(np.abs(run.liquid_volume - run.volumes)) for run in runs]),
        }
    out["volumes"] = tuple(volumes)
    return out


def format_refinement(result: dict) -> str:
    """`refinement` as lines of text."""
    volumes = ", ".join(f"{v:g}" for v in result["volumes"])
    lines = [f"finite-element pinned drop, max |h_k - h_(k-1)| over r at V = {volumes}"]
    for name, what in (("n_elements", "elements"), ("rtol", "rtol")):
        series = result[name]
        lines.append(f"  refining {what}: {', '.join(f'{x:g}' for x in series['levels'])}")
        for k, level in enumerate(series["levels"][1:]):
            diffs = ", ".join(f"{d:.3e}" for d in series["differences"][k])
            order = "" if k == 0 else "  order " + ", ".join(f"{p:.2f}" for p in series["orders"][k - 1])
            lines.append(f"    {level:g}: {diffs}{order}")
        lines.append("    Richardson estimate of the finest: " + ", ".join(f"{e:.1e}" for e in series["richardson"]))
        lines.append(
            "    CPU s: " + ", ".join(f"{t:.2f}" for t in series["cpu_time"])
            + "; steps (rejected): " + ", ".join(f"{s} ({j})" for s, j in zip(series["steps"], series["rejected"]))
        )  # fmt: skip
        lines.append("    largest volume error: " + ", ".join(f"{e:.1e}" for e in series["volume_error"]))
        lines.append("    fitted angle at the finest: " + ", ".join(f"{a:.9f}" for a in series["angle_fit"][-1]))
    return "\n".join(lines)
