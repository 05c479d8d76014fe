"""`FilmSystem`: the thin film as the stiff system the Rosenbrock solver integrates.

It holds what a py-pde field collection cannot: the contact line (R, its state stick or
slip and the friction k_cl of that state), the drop's volume V, the evaporated volume E
and the deposited solute D, and the solute laid on the substrate so far. It supplies the
analytic banded Jacobian of `thinfilm.kernels` with its bordered linear algebra, the
error norm that holds R and V to a tighter tolerance than the cells, and the events of a
run: the end of drying and the stick/slip switches of Eq. 10. `thinfilm.film.ThinFilmPDE`
makes it (``make_stiff_system``) for `thinfilm.rosenbrock.RosenbrockSolver`.
"""

from __future__ import annotations

import math

import numpy as np

from reduced.contract import STATE_CONSTANT, STATE_NAMES, STATE_SLIP, STATE_STICK

from . import kernels
from .stiff import Event, StiffSystem

#: R and V are held to a 10x tighter tolerance than the cells: the ring radii are the
#: results compared with the reduced model, and they integrate the line's error over
#: every step (measured: at rtol=1e-5 this weight takes their error from 5e-4 to 1.5e-4).
LINE_WEIGHT = 10.0

#: entries of each cell's ledger of what it laid where (`thinfilm.kernels.lay_step`): a
#: share taken back is taken from the last ones first. Measured, with the entries that
#: continue one another joined: at most 175 (theta_R = 0.08, n_cells = 200), 342 (Fig. 2
#: scene, 200), 155 (pinned, 400); with 32 and the oldest joined the late-depinning
#: scene's deposit had a bin of -2e-4 R0^-2 between rings. 256 floats x 3 a cell: 20 MB at
#: n_cells = 3200
LEDGER_ENTRIES = 256

#: the events of a run: the end of drying (the film nowhere thicker than DRY_HEIGHT cut-off
#: heights), V = volume_end, a stick/slip switch; the names sort in this order, which
#: decides a tie
DRY, END, SWITCH, THIN = "dry", "end", "switch", "thin"
#: the end of drying, in cut-off heights: a film this thin is at the scale where the
#: continuum model stops (most of it no longer evaporates, its angle is no longer that of
#: a cap); what it still holds dries in place (measured: 0.8 % of the solute for the pinned
#: drop at k_ev = 1e-3, n_cells = 200). At one cut-off height a receding line sped up
#: without bound on the flattened film and the step size collapsed (alpha = inf, angle fit).
DRY_HEIGHT = 2.0
#: the end of drying of a receding line: its film is on average this many cut-off heights
#: thin (THIN). There the film-measured angle no longer belongs to a cap (a flattened film,
#: a dimpled one at k_ev = 1e-2), Eq. 9 drives the line inwards unchecked and the step
#: size collapsed (measured: k_ev = 1e-2, theta_R = 0.32, mean height 1.7 cut-offs)
THIN_HEIGHT = 2.0


class FilmSystem(StiffSystem):
    """The film's cells, solute and contact line as y' = f(y; k_cl), with its events.

    Parameters
    ----------
    film : thinfilm.film.ThinFilmPDE
        The equations (scene, model, grid, volume_end).
    y0 : ndarray
        The full state vector ``[z, R, V, E, D]`` to start from (`ThinFilmPDE.initial_state`).
    """

    def __init__(self, film, y0):
        self.film = film
        self.scene = film.scene
        self.model = film.model
        self.size = film.size
        # R and V follow Eq. 9 and dV/dt = -R: smooth, read at every switch (the rings)
        self.smooth_components = slice(film.i_radius, film.i_volume + 1)
        self.volume_end = film.volume_end
        self.work = film.workspace()
        n, nz = film.n, film.nz
        self._lu_film = np.zeros((5, n))
        self._lu_solute = np.zeros((5, n - 1))
        self._buffers = (np.empty(n), np.empty(n - 1))
        self._bu, self._b_r, self._b_v = np.empty(nz), np.empty(nz), np.empty(nz)
        self._extras = (0.0, 0.0, 0.0, 0.0, 0.0)
        self._speed_row = np.zeros(nz)  # dR'/dz through the measured angle
        self._speed_scaled, self._speed_reply = self._speed_row, np.zeros(3)
        self._y = np.array(y0, dtype=float)  # the unknowns beyond the field, as last packed
        self.line_state = self.initial_line_state(self._y)
        self.k_cl = film.friction(self.line_state)
        self._pinned = math.isinf(self.k_cl)
        #: solute left on the substrate (fraction of the initial mass) on n bins over [0, R0]
        self.substrate = np.zeros(n)
        self.substrate[-1] += self._y[film.i_deposit]  # the line cell's initial solute, at R0
        # deposition rates at the faces at the last evaluation, and at the two ends of the
        # last step
        self._rates_latest = np.zeros(2 * n + 1)
        self._rates_old = self._rates_new = self._rates_latest
        # where the faces' deposits are left (xi), likewise: the dry edge inside a cell moves
        self._at_latest = film.deposit_from[: n + 1].copy()
        self._at_old = self._at_new = self._at_latest
        self._laid = None  # (t, state) up to which the substrate is laid
        #: what each cell laid where, for taking a share back (`kernels.lay_step`)
        self._ledger = np.zeros((n, LEDGER_ENTRIES, 3))
        self._ledger_depth = np.zeros(n, dtype=np.int64)
        #: (t, theta) of the measured angle at the last accepted step ends of this phase,
        #: for the slip phase's rate (`angle_trend_rate`)
        self._angle_history: list[tuple[float, float]] = []
        #: how many step ends the trend reads: a polynomial of the method's order
        self._trend_points = 3

    # ------------------------------------------------------------------------ state
    def pack(self, data):
        """The state vector of the field data [h, s], with the line unknowns held here."""
        return self.film.field_to_vector(data, self._y)

    def unpack(self, y, data):
        self._y = np.array(y, copy=True)
        self.film.vector_to_field(y, data)

    @property
    def mode(self) -> int:
        """The contact-line state code (`reduced.contract.STATE_STICK`, ...)."""
        return self.line_state

    def initial_line_state(self, y) -> int:
        """The contact-line state at deposition: stick unless Eq. 10 says slip already."""
        if not self.scene.friction_law.switches(self.scene.alpha):
            return STATE_CONSTANT
        return STATE_STICK if self.switch_function(y, STATE_STICK) > 0.0 else STATE_SLIP

    # ------------------------------------------------------------------------ equations
    def evaluate(self, t, y, want_jac):
        film = self.film
        f, extras = film.evaluate(y, self.k_cl, want_jac, self.work)
        if want_jac:
            self._extras = extras
            self._speed_row = film.speed_row(y, self.k_cl)
        self._rates_latest = self.work.deposit.copy()
        self._at_latest = self.work.deposit_at[: film.n + 1].copy()
        return f.copy()

    def factor(self, gh):
        _, band, col_r, col_v, u, v, _, _, _, _, _ = self.work
        # a pinned line (k_cl = inf) has dR/dt = 0 identically: the stages' R and V parts
        # do not feed back into the cells through R, and V enters only through the speed
        ok, self._sm_denominator = kernels.factor_bordered(
            band, gh, self._lu_film, self._lu_solute, u, v, col_r, col_v, self._pinned,
            self._bu, self._b_r, self._b_v, *self._buffers,
        )  # fmt: skip
        if not ok:
            return False
        _, ds_dr, ds_dv, _, _ = self._extras
        self._gh = gh
        # 2x2 block of R and V:  [[1 - gh dR'/dR, -gh dR'/dV], [gh, 1]], its R row reduced
        # by the cells' reply through the measured angle (`kernels.bordered_solve`)
        a, b = 1.0 - gh * ds_dr, -gh * ds_dv
        self._speed_scaled = self._speed_row
        self._speed_reply = np.zeros(3)
        if not self._pinned and ds_dv != 0.0 and np.any(self._speed_row):
            g = self._speed_row
            beta_r, beta_v = float(g @ self._b_r), float(g @ self._b_v)
            kappa = 1.0 / (1.0 - gh * beta_v / ds_dv)
            a -= gh * gh * kappa * beta_r
            b -= gh * gh * kappa * beta_v
            self._speed_scaled = kappa * g
            self._speed_reply = np.array([kappa * beta_r, kappa * beta_v, 1.0 / ds_dv])
        self._rv = (a, b, gh)
        return True

    def solve(self, r):
        _, band, _, _, _, v, row_d, _, _, _, _ = self.work
        _, _, _, dep_dr, dep_dv = self._extras
        a, b, c = self._rv
        out = np.empty(self.size)
        w, m = self._buffers
        kernels.bordered_solve(
            band, self._gh, self._lu_film, self._lu_solute, r, self._bu, self._b_r, self._b_v, v,
            self._sm_denominator, a, b, c, self._speed_scaled, self._speed_reply, row_d, dep_dr, dep_dv,
            self._pinned, out, w, m,
        )  # fmt: skip
        return out

    def error_norm(self, y, y_new, k1, k2, h, rtol, atol, kinked=True):
        # RMS over the cells, but R, V and (if kinked) the deposited share each on their
        # own: diluted among the cells the line position would be far less accurate than
        # asked. The deposited share has a kink wherever the dry edge enters a cell
        film = self.film
        return kernels.error_norm(
            y, y_new, k1, k2, h, rtol, atol, film.nz, LINE_WEIGHT, self.work.dry,
            film.cell_factor, film.xi_face, film.cutoff if kinked else 0.0,
        )  # fmt: skip

    def admissible(self, y):
        return kernels.admissible(y, self.film.nz)

    # ------------------------------------------------------------------------ events
    def events(self):
        """The end of drying (dry, for a receding line thin, or V = volume_end), and the
        switch out of the current line state (none at constant friction)."""
        film, volume_end = self.film, self.volume_end
        events = [Event(END, lambda t, y, ydot: y[film.i_volume] - volume_end, -1)]
        state = self.line_state
        if film.cutoff > 0.0:
            dry = DRY_HEIGHT * film.cutoff
            events.append(Event(DRY, lambda t, y, ydot: film.thickest_face(y) - dry, -1))
            if state == STATE_SLIP:
                thin = THIN_HEIGHT * film.cutoff
                events.append(Event(THIN, lambda t, y, ydot: film.mean_height(y) - thin, -1))
        if state != STATE_CONSTANT:
            direction = -1 if state == STATE_STICK else +1
            events.append(Event(SWITCH, lambda t, y, ydot: self.switch_function(y, state, ydot, t), direction))
        return tuple(events)

    def handle_event(self, name, t, y, ydot):
        if name in (END, DRY, THIN):
            return y, True
        self.line_state = STATE_SLIP if self.line_state == STATE_STICK else STATE_STICK
        self.k_cl = self.film.friction(self.line_state)
        self._pinned = math.isinf(self.k_cl)
        return y, False

    def switch_function(self, y, state: int, ydot=None, t=None) -> float:
        """min(theta - theta_R, -dtheta/dt): positive exactly where Eq. 10 says stick.

        The rate is that of the current state's dynamics (``ydot``, by default f(y)); a
        stick phase ends when this crosses zero downwards, a slip phase when it crosses
        zero upwards. theta is the measured angle (`ThinFilmModel.angle`) throughout,
        except in the rising-angle branch of the stick state, which reads the apparent
        angle theta_0 V / R^3. That branch stands for a line that creeps inwards faster
        than the drop drains; the apparent angle sees exactly that. The film-measured
        angles also carry the film's capillary relaxation after every change of state
        and after the start, a damped oscillation of relative size ~1e-5 about their
        trend: read by that branch, it unpinned the line just after every pinning
        (measured with angle="fit": bursts of rings 6e-5 R0 apart, and one at t = 1e-4).
        Right after depinning the fitted angle also dips: at k_ev = 1e-4 it first rises
        4e-5 rad above theta_R, falls and only then recovers, and that first maximum
        pinned the line 3e-3 R0 inside the ring it had just left. A slip phase therefore
        ends only at a maximum above theta_R + pin_margin (`ThinFilmModel`); the
        reduced model's maxima lie near theta_e, far above, and are not moved.

        The slip phase's rate (at time ``t`` of the current phase, once it has taken a
        step) is that of the measured angle's own values at the step ends
        (`angle_trend_rate`), not grad theta . dy/dt: the maximum ends a slow approach to
        the quasi-static angle, where the rate is ~1e-5 rad/tau_ev and falls by ~0.16 per
        tau_ev, and grad theta . f carried the line-angle loop's residual of each step
        (integrated explicitly: the fitted angle's dependence on the cells is not in the
        Jacobian), ~3e-4 rad/tau_ev: ring 2 of theta_R = 0.2, k_ev = 1e-3 moved by 9.6e-4
        R0 from rtol 1e-5 to 1e-6.
        """
        film = self.film
        k_cl = film.friction(state)
        theta = film.angle(y)
        if state == STATE_STICK:
            measure = "volume" if self.model.angle != "volume" else None
            return min(theta - self.scene.theta_r, -film.angle_rate(y, k_cl, ydot, measure=measure))
        # a slip phase ends at a maximum of the angle at least pin_margin above theta_R
        margin = self.model.pin_margin
        rate = self.angle_trend_rate(t) if t is not None and len(self._angle_history) >= 2 else None
        if rate is None:
            rate = film.angle_rate(y, k_cl, ydot)
        return min(theta - self.scene.theta_r - margin, -rate)

    def angle_trend_rate(self, t: float) -> float:
        """d theta / dt at t of the polynomial through the measured angle at the last step
        ends of this phase: three (a parabola) with ROS2, four (a cubic) with the
        third-order ROS34PW2, fewer after its first steps (a line through two).

        The accepted states carry the step's local error, not the stiff rates times it,
        so the angle's values there are smooth in time; the polynomial's slope is of the
        method's order in the step (a parabola's, second order, moved ROS34PW2's rings by
        its long steps' h^2: ring 2 of the Fig. 2 scene was not monotone in rtol)."""
        points = self._angle_history[-self._trend_points :]
        rate = 0.0
        for k, (t_k, a_k) in enumerate(points):
            # derivative at t of the Lagrange basis polynomial of node k
            others = [t_m for m, (t_m, _) in enumerate(points) if m != k]
            denominator = 1.0
            for t_m in others:
                denominator *= t_k - t_m
            numerator = 0.0
            for skip in range(len(others)):
                term = 1.0
                for m, t_m in enumerate(others):
                    if m != skip:
                        term *= t - t_m
                numerator += term
            rate += a_k * numerator / denominator
        return rate

    def trajectory_rate(self, integrator, t):
        """dy/dt of the computed trajectory in the last step, for the switching rule.

        The interpolant's derivative (f at the step ends) for the fitted and apparent
        angles; the secant of the step for the local angle: it reads the line cell, the
        stiffest, where f at a computed state is biased by the stiff residual (measured:
        grad theta . f = +0.23 rad/tau_ev while the local angle was flat, so a slip phase
        never met its maximum).
        """
        if self.model.angle == "local" and integrator.t > integrator.t_old:
            return (integrator.y - integrator.y_old) / (integrator.t - integrator.t_old)
        return integrator.dense_derivative(t)

    # ------------------------------------------------------------------------ the substrate
    def integrator_started(self, integrator):
        # the last evaluation was at the start
        self._rates_new = self._rates_latest
        self._at_new = self._at_latest
        self._angle_history = [(integrator.t, self.film.angle(integrator.y))]
        self._trend_points = 3 if integrator.method == "ros2" else 4

    def step_accepted(self, integrator):
        # the last evaluation was at the end of the step
        self._rates_old, self._rates_new = self._rates_new, self._rates_latest
        self._at_old, self._at_new = self._at_new, self._at_latest
        self._angle_history.append((integrator.t, self.film.angle(integrator.y)))
        del self._angle_history[: -self._trend_points]

    def record_until(self, integrator, t, y=None):
        """Lay the solute deposited since the last call, up to t inside the current step
        (where the state is `y`, if given: a run goes on from it after an event).

        What is laid is the growth of the deposited solute, D and each cell's share in its
        dry fraction (`ThinFilmPDE.deposited`), between the two states, along the paths of
        the dry edges that laid it (`thinfilm.kernels.lay_step`): each cell's share
        exactly, over the radii its edge swept; the solute the faces left, by the
        trapezoid of their deposition rates at the step's ends, over the radii of where
        they left it. The start lays the cells' shares in their dry parts where they are.
        """
        film = self.film
        if y is None:
            y = integrator.dense(t) if t < integrator.t else integrator.y
        if self._laid is None:  # the start: the solute in film thinner than the cut-off is laid
            kernels.lay_in_place(
                self.substrate, y[: film.nz], film.cell_factor, film.xi_face, y[film.i_radius], film.cutoff, False,
                self._ledger, self._ledger_depth,
            )  # fmt: skip
            self._laid = (t, y.copy())
            return
        if t < self._laid[0]:  # a restart before what is laid (not met in a run): from here
            self._laid = (t, np.array(y, copy=True))
            return
        if t == self._laid[0]:
            return
        t_laid, y_laid = self._laid
        kernels.lay_step(
            self.substrate, self._rates_old, self._rates_new, self._at_old, self._at_new,
            y_laid[: film.nz], y[: film.nz], y_laid[film.i_deposit], y[film.i_deposit],
            film.cell_factor, film.xi_face, film.cutoff, y_laid[film.i_radius], y[film.i_radius],
            self._ledger, self._ledger_depth,
        )  # fmt: skip
        self._laid = (t, np.array(y, copy=True))

    # ------------------------------------------------------------------------ words and numbers
    def describe(self, t, y) -> str:
        """Where the run is, in words: time, radius, volume, angle and line state."""
        film = self.film
        return (
            f"t={t:.6g} tau_ev, R={y[film.i_radius]:.6g} R0, V={y[film.i_volume]:.6g} V0,"
            f" theta={film.angle(y):.6g} rad, state {STATE_NAMES[self.line_state]}"
        )

    def line_info(self, y) -> dict:
        film = self.film
        return {
            "contact_radius": float(y[film.i_radius]),
            "volume": float(y[film.i_volume]),
            "evaporated": float(y[film.i_evaporated]),
            "deposited": film.deposited(y),
            "contact_angle": float(film.angle(y)),
            "line_state": STATE_NAMES[self.line_state],
        }
