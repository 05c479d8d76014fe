r"""A linearly implicit (Rosenbrock) integrator for stiff semi-discrete PDEs.

The film operator is stiff: its largest eigenvalue grows like n^4 gamma/eta (about 1e10 at
n = 200 for k_ev = 1e-3). py-pde's explicit solvers need steps below 1e-10 there and its
implicit ones iterate to a fixed point, which diverges at any useful step; scipy's BDF with
a finite-difference Jacobian works but spends most of its time building that Jacobian.
This integrator uses the two-stage, L-stable, second-order Rosenbrock method ROS2
(Verwer, Spee, Blom & Hundsdorfer, SIAM J. Sci. Comput. 20, 1456, 1999),

.. math::

    (I - \gamma h J) k_1 = f(t_n, y_n), \quad
    (I - \gamma h J) k_2 = f(t_n + h, y_n + h k_1) - 2 k_1, \quad
    y_{n+1} = y_n + \tfrac32 h k_1 + \tfrac12 h k_2, \quad \gamma = 1 + 1/\sqrt{2},

no Newton iteration, a first-order embedded solution y_n + h k_1 for the error estimate,
and cubic Hermite interpolation between steps for output and event location. With
``method="ros34pw2"`` it takes the four-stage, third-order, L-stable W-method ROS34PW2
(Rang & Angermann, BIT 45, 761, 2005) with its second-order embedded solution instead. ROS2 keeps
its second order for any matrix J (it is a W-method), so J need only be a good
approximation of the Jacobian for stability: when the step-size controller would grow
the step by less than 25 %, the step size is kept instead, and with it J and the
factorisation of I - gamma h J, for up to 5 steps (most steps then need neither). A
right-hand side with explicit time dependence is evaluated at the stage times without the
f_t correction of a non-autonomous Rosenbrock method.

What the integrator needs of the equations is a `thinfilm.stiff.StiffSystem`: f, the
factorisation and solve of I - gamma h J, an error norm and an admissibility test. The
thin film's system (`thinfilm.film_system.FilmSystem`) brings its analytic banded Jacobian;
`thinfilm.stiff.FiniteDifferenceSystem` builds a sparse one for any py-pde PDE.
"""

from __future__ import annotations

import math

import numpy as np

GAMMA = 1.0 + 1.0 / math.sqrt(2.0)


def _transformed(gamma, alpha, gammas, b, b_hat):
    """A Rosenbrock(-W) method (I - h gamma J) k_i = f(y + h sum alpha_ij k_j) + h J sum
    gamma_ij k_j in the form without products with J (Hairer & Wanner IV.7): with
    kappa_i = sum_j Gamma_ij k_j, kappa_i = gamma (I - gamma h J)^-1 (f(y + h sum a_ij
    kappa_j) + sum c_ij kappa_j), y_new = y + h sum m_i kappa_i; returns a, c, m, m_hat."""
    big = np.array(gammas, dtype=float) + gamma * np.eye(len(b))
    inverse = np.linalg.inv(big)
    a = np.array(alpha, dtype=float) @ inverse
    c = np.diag(1.0 / np.diag(big)) - inverse
    return a, c, np.array(b) @ inverse, np.array(b_hat) @ inverse


#: ROS34PW2 (Rang & Angermann, BIT 45, 761, 2005): a W-method of order 3, L-stable and
#: stiffly accurate, with an embedded solution of order 2; four stages
ROS34PW2_GAMMA = 0.435866521508459
ROS34PW2 = _transformed(
    ROS34PW2_GAMMA,
    [[0, 0, 0, 0], [0.871733043016918, 0, 0, 0], [0.84457060015369423, -0.11299064236484185, 0, 0], [0, 0, 1, 0]],
    [
        [0, 0, 0, 0],
        [-0.871733043016918, 0, 0, 0],
        [-0.90338057013044082, 0.054180672388095326, 0, 0],
        [0.24212380706095346, -1.2232505839045147, 0.54526025533510214, 0],
    ],
    [0.24212380706095346, -1.2232505839045147, 1.54526025533510214, 0.435866521508459],
    [0.37810903145819369, -0.096042292212423178, 0.5, 0.2179332607542295],
)
ROS34PW2 = (np.tril(ROS34PW2[0], -1), np.tril(ROS34PW2[1], -1), ROS34PW2[2], ROS34PW2[3])
#: the methods by name
METHODS = ("ros2", "ros34pw2")
#: the largest step-size growth the controller gives up to keep the Jacobian and its
#: factorisation (the step size stays), and for how many steps at most
FREEZE_GROWTH = 1.25
JACOBIAN_AGE = 5


class StepFailure(RuntimeError):
    """The integrator could not make a step (the step size fell below its floor)."""


class RosenbrockIntegrator:
    """ROS2 steps of a `StiffSystem` with error control and dense output.

    Parameters
    ----------
    system : thinfilm.stiff.StiffSystem
        The equations: f, the linear solves with I - gamma h J, the error norm.
    y0 : ndarray
        State at t0.
    t0 : float
        Start time.
    rtol, atol : float
        Tolerances of the local error (in the system's norm).
    first_step : float, optional
        Initial step; estimated from f if not given.
    """

    def __init__(self, system, y0, t0, rtol, atol, first_step=None, method="ros2"):
        if method not in METHODS:
            raise ValueError(f"method={method!r} must be one of {METHODS}")
        self.method = method
        self.gamma = GAMMA if method == "ros2" else ROS34PW2_GAMMA
        #: exponent of the step-size controller: 1 / (order of the embedded solution + 1)
        self.exponent = 0.5 if method == "ros2" else 1.0 / 3.0
        self.system = system
        self.rtol = rtol
        self.atol = atol
        self.t = float(t0)
        self.y = np.array(y0, dtype=float)
        self.f = system.evaluate(self.t, self.y, True)
        self._factored_h = None  # the step size I - gamma h J was last factorised for
        self._jacobian_age = 0  # accepted steps since the Jacobian was evaluated
        self.h = first_step if first_step is not None else self._initial_step()
        self.h_min = 1e-14 * max(1.0, abs(self.t))
        self.n_rejected = 0
        # last accepted step, for dense output
        self.t_old = self.t
        self.y_old = self.y.copy()
        self.f_old = self.f.copy()
        self.k1_old = self.f.copy()  # the first stage of the last step, for dense output

    def _initial_step(self):
        scale = self.atol + self.rtol * np.abs(self.y)
        rate = np.sqrt(np.mean((self.f / scale) ** 2))
        return min(1e-3, 0.01 / max(rate, 1e-300)) if rate > 0 else 1e-3

    def step(self) -> float:
        """One accepted step; returns the new time. Raises StepFailure."""
        system = self.system
        while True:
            h = self.h
            if h < self.h_min:
                raise StepFailure(f"step size {h:.3g} fell below {self.h_min:.3g}")
            if self._factored_h != h:
                if not system.factor(self.gamma * h):
                    self._reject(0.5)
                    continue
                self._factored_h = h
            if self.method == "ros2":
                stages = self._ros2_stages(h)
            else:
                stages = self._ros34pw2_stages(h)
            if stages is None:
                continue
            y_new, k1, err_norm = stages
            if not np.isfinite(err_norm):
                self._reject(0.25)
                continue
            if err_norm > 1.0:
                self._reject(max(0.2, 0.9 * err_norm**-self.exponent))  # err_norm is finite here
                continue
            if not system.admissible(y_new):
                # an accurate step that left the domain (a cell emptied): shorter, whatever
                # the error says. The error's factor alone is ~1 for err_norm just below 1,
                # and the step was tried again at the same size without end (measured: the
                # Fig. 2 scene at n_cells = 1600, V = 1.7e-5, 100,000 rejections at
                # h = 1.43e-6 and counting)
                self._reject(0.5)
                continue
            factor = min(4.0, max(0.2, 0.9 * max(err_norm, 1e-10) ** -self.exponent))
            # a step size that would grow by less than FREEZE_GROWTH is kept, and with it the
            # Jacobian and its factorisation (ROS2 keeps its order with any matrix), for up
            # to JACOBIAN_AGE steps: most steps then need neither
            freeze = 1.0 <= factor <= FREEZE_GROWTH and self._jacobian_age < JACOBIAN_AGE
            try:
                f_new = system.evaluate(self.t + h, y_new, not freeze)
            except FloatingPointError:
                self._reject(0.25)
                continue
            if freeze:
                self._jacobian_age += 1
            else:
                self._jacobian_age = 0
                self._factored_h = None
            self.t_old, self.y_old, self.f_old, self.k1_old = self.t, self.y, self.f, k1
            self.t = self.t + h
            self.y, self.f = y_new, f_new
            self.h = h if freeze else h * factor
            return self.t

    def _ros2_stages(self, h):
        """ROS2's stages: (y_new, k1, scaled error) or None after a rejection."""
        system = self.system
        k1 = system.solve(self.f)
        y1 = self.y + h * k1
        if not system.admissible(y1):
            self._reject(0.25)
            return None
        try:
            f1 = system.evaluate(self.t + h, y1, False)
        except FloatingPointError:
            self._reject(0.25)
            return None
        k2 = system.solve(f1 - 2.0 * k1)
        y_new = self.y + h * (1.5 * k1 + 0.5 * k2)
        return y_new, k1, system.error_norm(self.y, y_new, k1, k2, h, self.rtol, self.atol)

    def _ros34pw2_stages(self, h):
        """ROS34PW2's four stages in the transformed form; k1 = (I - gamma h J)^-1 f, the
        slope the dense output takes at the step's start."""
        system = self.system
        a, c, m, m_hat = ROS34PW2
        gamma = self.gamma
        kappa = []
        for i in range(4):
            if i == 0:
                rate = self.f
            else:
                stage = self.y + h * sum(a[i, j] * kappa[j] for j in range(i))
                if not system.admissible(stage):
                    self._reject(0.25)
                    return None
                try:
                    rate = system.evaluate(self.t + h * float(np.sum(a[i, :i])), stage, False)
                except FloatingPointError:
                    self._reject(0.25)
                    return None
                rate = rate + sum(c[i, j] * kappa[j] for j in range(i))
            kappa.append(gamma * system.solve(rate))
        y_new = self.y + h * sum(m[i] * kappa[i] for i in range(4))
        error = h * sum((m[i] - m_hat[i]) * kappa[i] for i in range(4))
        # the systems' norms take the error as 0.5 h (k1 + k2). The quantities only
        # piecewise smooth in time are left out: where a stage crosses a kink this
        # estimate, built for a third-order method, is unreliable. Measured, the film's
        # deposited share held in it (pinned drop, rtol 1e-7) rejected 55 %, 87 %, 114 %,
        # 136 % as many steps as it accepted at n_cells = 100 .. 800 (and 45 % on the
        # Fig. 2 scene at 800), against 1.6 .. 7 % with ROS2
        err_norm = system.error_norm(
            self.y, y_new, 2.0 * error / h, np.zeros_like(error), h, self.rtol, self.atol, kinked=False
        )
        return y_new, kappa[0] / gamma, err_norm

    def _reject(self, factor):
        self.n_rejected += 1
        self.h *= factor
        if self._jacobian_age:
            # a rejected step with an old Jacobian: take a fresh one at the step's start
            self.f = self.system.evaluate(self.t, self.y, True)
            self._jacobian_age = 0

    def dense(self, t, components=slice(None)):
        """The state at time t in the last step (t_old <= t <= t): y_old + s h k1 + s^2 (y - y_old - h k1).

        The quadratic through both ends with the first stage k1 = (I - gamma h J)^-1 f as
        its slope at the start: for the film's smooth modes k1 = f + O(h) and the
        interpolant is second order, like the step; its stiff modes k1 damps, where the
        cubic Hermite interpolant's end slopes h f carry the stiffest rates times the
        state's residual there (measured: a sign-alternating oscillation of the height,
        fourth difference 1.7e-7 in the inner fifth of the pinned drop at n_cells = 1600,
        6.5e-15 at the step's ends). Output samples and the states a run restarts from
        after a switch are taken from here. The system's `smooth_components` (the film's
        contact radius and volume), which have no stiff modes, take the cubic Hermite
        interpolant, third order: the quadratic's h^3 error in R at a switch put the
        ROS34PW2 steps' length into the ring radii.
        """
        h = self.t - self.t_old
        if h <= 0.0:
            return self.y[components].copy()
        s = (t - self.t_old) / h
        start = h * self.k1_old
        y = self.y_old + s * start + s * s * (self.y - self.y_old - start)
        smooth = self.system.smooth_components
        if smooth.stop > smooth.start:
            h00, h10 = (1.0 + 2.0 * s) * (1.0 - s) ** 2, s * (1.0 - s) ** 2
            h01, h11 = s * s * (3.0 - 2.0 * s), s * s * (s - 1.0)
            y[smooth] = h00 * self.y_old[smooth] + h10 * h * self.f_old[smooth]
            y[smooth] += h01 * self.y[smooth] + h11 * h * self.f[smooth]
        return y[components].copy()

    def stepped_state(self, t):
        """The state at time t in the last step (t_old < t <= t) by a step of the method
        from the step's start to t, with the Jacobian in hand (a W-method keeps its order
        with it): an error of the method's order, where `dense` has the quadratic's
        (measured: with ROS34PW2's long steps the states a run restarted from after a
        switch carried h^3, and the rings were not monotone in rtol). `dense` if the step
        fails."""
        h = t - self.t_old
        if not h > 0.0 or t >= self.t:
            return self.dense(t)
        saved = (self.t, self.y, self.f, self.n_rejected, self.h)
        self.t, self.y, self.f = self.t_old, self.y_old, self.f_old
        y_new = None
        if self.system.factor(self.gamma * h):
            stages = self._ros2_stages(h) if self.method == "ros2" else self._ros34pw2_stages(h)
            if stages is not None and np.all(np.isfinite(stages[0])) and self.system.admissible(stages[0]):
                y_new = stages[0]
        self.t, self.y, self.f, self.n_rejected, self.h = saved
        self._factored_h = None  # the factorisation is now that of this step
        return y_new if y_new is not None else self.dense(t)

    def dense_derivative(self, t, components=slice(None)):
        """Time derivative at t of the cubic Hermite interpolant of the step (f at its ends).

        The rate the switching rule reads (`thinfilm.film.ThinFilmPDE.angle_rate`):
        continuous across steps, equal to f at their ends; the angle measures it is
        contracted with are smooth in the cells, so the stiff residual in f, at the grid
        scale, hardly enters.
        """
        h = self.t - self.t_old
        if h <= 0.0 or t == self.t:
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
