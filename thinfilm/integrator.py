"""A linearly implicit (Rosenbrock) integrator for the stiff film equations.

The film operator is stiff: its largest eigenvalue grows like n^4 gamma/eta (about 1e10 at
n = 200 for k_ev = 1e-3). py-pde's explicit solvers need steps below 1e-10 there and its
implicit ones iterate to a fixed point, which diverges at any useful step; scipy's BDF with
a finite-difference Jacobian works but spends most of its time building that Jacobian.
This integrator uses the two-stage, L-stable, second-order Rosenbrock method ROS2
(Verwer, Spee, Blom & Hundsdorfer, SIAM J. Sci. Comput. 20, 1456, 1999),

.. math::

    (I - \\gamma h J) k_1 = f(y_n), \\quad
    (I - \\gamma h J) k_2 = f(y_n + h k_1) - 2 k_1, \\quad
    y_{n+1} = y_n + \\tfrac32 h k_1 + \\tfrac12 h k_2, \\quad \\gamma = 1 + 1/\\sqrt{2},

with the analytic Jacobian of `thinfilm.kernels`: one banded LU per step,
no Newton iteration, a first-order embedded solution y_n + h k_1 for the error estimate,
and cubic Hermite interpolation between steps for output and event location. Because the
Jacobian's column sums over the cells vanish to round-off, each stage conserves the
liquid volume and the solute mass exactly, as the equations do.

The linear system is bordered: the z block is banded (plus a rank-one term from the
rescaled evaporation, applied by Sherman-Morrison), R and V couple to every cell, and E and
D are passive integrals that nothing else reads.
"""

from __future__ import annotations

import math

import numpy as np

from . import kernels

GAMMA = 1.0 + 1.0 / math.sqrt(2.0)
#: R and V are held to a 10x tighter tolerance than the cells: the ring radii are the
#: results compared with the reduced model, and they integrate the line's error over
#: every step (measured: at rtol=1e-5 this weight takes their error from 5e-4 to 1.5e-4).
LINE_WEIGHT = 10.0


class StepFailure(RuntimeError):
    """The integrator could not make a step (the step size fell below its floor)."""


class _SmallPivot(Exception):
    """The unpivoted banded LU met a small pivot: the step is retried shorter."""


class RosenbrockIntegrator:
    """ROS2 steps of a `ThinFilmPDE` at fixed contact-line friction k_cl.

    Parameters
    ----------
    film : ThinFilmPDE
        The right-hand side.
    y0 : ndarray
        State at t0.
    t0 : float
        Start time (tau_ev).
    k_cl : float
        Contact-line friction of this stretch (inf: pinned).
    rtol, atol : float
        Tolerances of the local error (scaled RMS norm).
    first_step : float, optional
        Initial step; estimated from the first stage if not given.
    """

    def __init__(self, film, y0, t0, k_cl, rtol, atol, first_step=None):
        self.film = film
        self.k_cl = k_cl
        self._pinned = math.isinf(k_cl)
        self.rtol = rtol
        self.atol = atol
        self.t = float(t0)
        self.y = np.array(y0, dtype=float)
        self.work = film.workspace()
        self._lu_film = np.zeros((5, film.n))
        self._lu_solute = np.zeros((3, film.n - 1))
        self.f, self.extras = self._evaluate(self.y, True)
        #: deposition rates at the faces (`ThinFilmPDE.deposition_rates`) at t and t_old
        self.deposit_rates = self.work[8].copy()
        self.deposit_rates_old = self.deposit_rates
        self.h = first_step if first_step is not None else self._initial_step()
        self.h_min = 1e-14 * max(1.0, abs(self.t))
        self.n_rejected = 0
        # last accepted step, for dense output
        self.t_old = self.t
        self.y_old = self.y.copy()
        self.f_old = self.f.copy()

    def _evaluate(self, y, want_jac):
        f, extras = self.film.evaluate(y, self.k_cl, want_jac, self.work)
        return f.copy(), extras

    def _initial_step(self):
        scale = self.atol + self.rtol * np.abs(self.y)
        rate = np.sqrt(np.mean((self.f / scale) ** 2))
        return min(1e-3, 0.01 / max(rate, 1e-300)) if rate > 0 else 1e-3

    # --------------------------------------------------------------- the linear solve
    def _factor(self, h):
        _, band, col_r, col_v, u, v, row_d, _, _ = self.work
        gh = GAMMA * h
        if not kernels.factor(band, gh, self._lu_film, self._lu_solute):
            raise _SmallPivot
        _, ds_dr, ds_dv, dep_dr, dep_dv = self.extras
        self._gh = gh
        self._band = band
        self._bu = self._apply_b_inverse(gh * u)
        # a pinned line (k_cl = inf) has dR/dt = 0 identically: the stages' R and V parts
        # do not feed back into the cells through R, and V enters only through the speed
        self._b_r = None if self._pinned else self._apply_b_inverse(col_r)
        self._b_v = None if self._pinned else self._apply_b_inverse(col_v)
        self._sm_denominator = 1.0 - v @ self._bu
        # 2x2 block of R and V:  [[1 - gh dR'/dR, -gh dR'/dV], [gh, 1]]
        self._rv = (1.0 - gh * ds_dr, -gh * ds_dv, gh)
        self._v = v
        self._row_d = row_d
        self._dep = (dep_dr, dep_dv)

    def _apply_b_inverse(self, r):
        out = np.empty(self.film.nz)
        kernels.solve(self._band, self._gh, self._lu_film, self._lu_solute, r, out)
        return out

    def _solve(self, r):
        film = self.film
        nz = film.nz
        gh = self._gh
        a, b, c = self._rv
        r_r, r_v = r[nz], r[nz + 1]
        d_r = (r_r - b * r_v) / (a - b * c)
        d_v = r_v - c * d_r
        # B^-1 of (r_z + gh (dfz/dR dR + dfz/dV dV)), then Sherman-Morrison for -gh u v^T
        x = self._apply_b_inverse(r[:nz])
        if not self._pinned:
            x += gh * (d_r * self._b_r + d_v * self._b_v)
        x += self._bu * ((self._v @ x) / self._sm_denominator)
        k = np.empty_like(r)
        k[:nz] = x
        k[nz] = d_r
        k[nz + 1] = d_v
        k[nz + 2] = r[nz + 2] + gh * d_r
        dep_dr, dep_dv = self._dep
        k[nz + 3] = r[nz + 3] + gh * (self._row_d @ x + dep_dr * d_r + dep_dv * d_v)
        return k

    # --------------------------------------------------------------- stepping
    def step(self):
        """One accepted step; returns the new time. Raises StepFailure."""
        film = self.film
        while True:
            h = self.h
            if h < self.h_min:
                raise StepFailure(f"step size {h:.3g} fell below {self.h_min:.3g}")
            try:
                self._factor(h)
            except _SmallPivot:
                self._reject(0.5)
                continue
            k1 = self._solve(self.f)
            y1 = self.y + h * k1
            if not self._admissible(y1):
                self._reject(0.25)
                continue
            try:
                f1, _ = self._evaluate(y1, False)
            except FloatingPointError:
                self._reject(0.25)
                continue
            k2 = self._solve(f1 - 2.0 * k1)
            y_new = self.y + h * (1.5 * k1 + 0.5 * k2)
            # RMS over the cells, but R and V each on their own: diluted among the cells the
            # line position would be far less accurate than asked
            err_norm = kernels.error_norm(self.y, y_new, k1, k2, h, self.rtol, self.atol, film.nz, LINE_WEIGHT)
            if not np.isfinite(err_norm):
                self._reject(0.25)
                continue
            if err_norm > 1.0 or not self._admissible(y_new):
                self._reject(max(0.2, 0.9 / math.sqrt(err_norm)))  # err_norm is finite here
                continue
            try:
                f_new, extras = self._evaluate(y_new, True)
            except FloatingPointError:
                self._reject(0.25)
                continue
            self.t_old, self.y_old, self.f_old = self.t, self.y, self.f
            self.deposit_rates_old, self.deposit_rates = self.deposit_rates, self.work[8].copy()
            self.t = self.t + h
            self.y, self.f, self.extras = y_new, f_new, extras
            factor = 0.9 / math.sqrt(max(err_norm, 1e-10))
            self.h = h * min(4.0, max(0.2, factor))
            return self.t

    def _admissible(self, y):
        film = self.film
        return bool(y[film.sl_w].min() > 0.0 and y[film.i_radius] > 0.0 and y[film.i_volume] > 0.0)

    def _reject(self, factor):
        self.n_rejected += 1
        self.h *= factor

    def dense(self, t, components=slice(None)):
        """Cubic Hermite interpolant of the last step at time t (t_old <= t <= t)."""
        h = self.t - self.t_old
        if h <= 0.0:
            return self.y[components].copy()
        s = (t - self.t_old) / h
        h00 = (1.0 + 2.0 * s) * (1.0 - s) ** 2
        h10 = s * (1.0 - s) ** 2
        h01 = s * s * (3.0 - 2.0 * s)
        h11 = s * s * (s - 1.0)
        return (
            h00 * self.y_old[components]
            + h * h10 * self.f_old[components]
            + h01 * self.y[components]
            + h * h11 * self.f[components]
        )

    def dense_derivative(self, t, components=slice(None)):
        """Time derivative of the cubic Hermite interpolant at t (equals f at the step ends)."""
        h = self.t - self.t_old
        if h <= 0.0:
            return self.f[components].copy()
        s = (t - self.t_old) / h
        d00 = 6.0 * s * (s - 1.0) / h
        d10 = (1.0 - s) * (1.0 - 3.0 * s)
        d01 = -d00
        d11 = s * (3.0 * s - 2.0)
        return (
            d00 * self.y_old[components]
            + d10 * self.f_old[components]
            + d01 * self.y[components]
            + d11 * self.f[components]
        )
