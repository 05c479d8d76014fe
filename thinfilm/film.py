r"""The right-hand side of the axisymmetric thin-film model on the mapped coordinate xi = r/R(t).

Physics (units R0 = 1, tau_ev = 1, volumes in V0 = pi theta_0 R0^3 / 4 where named so):

.. math::

    \partial_t h = -\frac{1}{r}\partial_r (r q) - J, \qquad
    q = \frac{\gamma}{3\eta} h^3 \partial_r \kappa, \qquad
    \kappa = \frac{1}{r}\partial_r (r \partial_r h),

on 0 <= r <= R(t) with h(R) = 0 and no flux through the line. The ratio gamma/eta follows
from the scene: k_ev = tau_re/tau_ev with tau_re = eta V0^(1/3) / (gamma theta_e^3), so
gamma/eta = V0^(1/3) / (theta_e^3 k_ev). The line moves by the force balance of Eq. 9,

.. math::

    (1 + k_{cl}) \dot R = \frac{R \dot V}{4 V} + \frac{\gamma}{6 C \eta} \theta (\theta^2 - \theta_e^2),

with theta measured on the film (`ThinFilmModel.angle`) and k_cl from the two-state rule
(Eq. 10). Eq. 9 already holds the hydrodynamic friction of the flow into the wedge at the
line, 3 C eta / theta with C = ln(R / 2 epsilon) - 1, which a no-slip film cannot resolve on a
grid (its own friction would grow like ln(R / dr) instead); so Eq. 9 is the contact-line law
and the film carries the volume and the solute inside the moving boundary.

Discretisation. The moving line is handled by the map xi = r / R(t) with R a true unknown:
the domain is fixed, the line is a grid face, and the grid motion is one more flux term.
The alternative, a precursor film on a fixed grid, puts a disjoining pressure in place of
Eq. 9 and would need a resolved precursor (cells far below the film height) near the line:
the map keeps Eq. 9 as the line law, which is what the comparison with the reduced model
asks for, and keeps every cell inside the drop. In conservative finite-volume form the
state is the liquid volume w_i of each cell (units V0) and its solute mass m_i (units of
the initial mass); the flux through the face at xi (volume per time, units V0) is

.. math::

    \Phi(\xi) = \frac{2\pi R \xi}{V_0} \left(q - \xi \dot R h\right),

written on the faces, so that the sum of the w_i changes only by evaporation, exactly.
The solute flux carries the upwind cell's concentration reconstructed at the face with
van Leer's limited slope: second order where the concentration is smooth.

Deposit. Film thinner than the evaporation cut-off is the drop's dry edge: solute carried
into it is left on the substrate where it enters, and solute it overtakes as the drop
thins is on the substrate where it is: a cell's share of its content in its dry fraction,
between the face heights, counts as deposited (`thinfilm.kernels.evaluate`,
`thinfilm.kernels.deposited_share`), so that the deposit follows the edge across a cell and
converges at second order with the grid; a cell dry throughout lays down what it still
holds at DRY_DEPOSIT_RATE times the rate at which such a film evaporates. The outermost
cell is always at the line: solute that enters it is deposited where its film crosses
the cut-off, and the solute it held initially, a fraction O(1/n_cells^2), is laid down at
R0 at t = 0. Where on the substrate the deposit lies follows the same account: each
step lays the growth of D + sum f_i m_i along the paths the dry edges swept in it
(`thinfilm.film_system.FilmSystem.record_until`), a cell's dry share where the edge
overtook it, not where the mapped cell has moved to by the time its solute reaches D.
A run ends when the film is nowhere thicker than twice the cut-off
(`thinfilm.film_system.DRY_HEIGHT`), or, with the line receding, thinner than that on
average (`THIN_HEIGHT`); what it still holds then dries in place
(`thinfilm.dataset.deposit_density`).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
import pde

from reduced.contract import Scene

from . import kernels
from .film_system import FilmSystem
from .model import ThinFilmModel
from .numerics import ThinFilmNumerics
from .settings import check_scene, resolve

#: the fields of the film's state on the mapped grid, in this order
FIELD_NAMES = ("height", "solute")
#: how many times faster than a film of the cut-off height evaporates a cell dry throughout
#: lays down the solute it still holds (`thinfilm.kernels.evaluate`): solute that counts as
#: deposited already and no longer flows, so this only moves it from the cell to D where
#: it is, and does not change the deposited fraction. At 100 times this rate the decay was
#: stiffer than ROS34PW2's long steps with a kept Jacobian could follow (the deposit of the
#: pinned drop's late sweep came out with bins of -2e3 R0^-2 at n_cells = 400)
DRY_DEPOSIT_RATE = 1.0


def friction_of(scene: Scene, state: int) -> float:
    """k_cl of a contact-line state, as the scene's friction law gives it (Eq. 10: 0 in slip, alpha in stick)."""
    return scene.friction_law.k_cl(state, scene.alpha)


class FilmWorkspace(NamedTuple):
    """The arrays `kernels.evaluate` fills, by name (it unpacks in this order)."""

    f: np.ndarray  #: dy/dt of the film's fields
    band: np.ndarray  #: the banded part of the Jacobian
    col_r: np.ndarray  #: d f_z / d R
    col_v: np.ndarray  #: d f_z / d V
    u: np.ndarray  #: the rank-one part u v^T of the Jacobian
    v: np.ndarray
    row_d: np.ndarray  #: d D' / d z
    phi: np.ndarray  #: the volume flux Phi at the faces
    deposit: np.ndarray  #: the deposition rates at each face and in each cell
    deposit_at: np.ndarray  #: where each face's deposit is left (xi; the cells' entries unused)
    dry: np.ndarray  #: the cells' dry fractions


class ThinFilmPDE(pde.PDEBase):
    r"""The drying film, its solute and its contact line, as a py-pde PDE.

    .. math::

        \partial_t h = -\frac{1}{r}\partial_r (r q) - J, \qquad
        q = \frac{\gamma}{3\eta} h^3 \partial_r \frac{1}{r}\partial_r (r \partial_r h),
        \qquad \partial_t (h c) = -\frac{1}{r}\partial_r (r q c) - \sigma,

    on the mapped coordinate xi = r / R(t) in [0, 1], with the contact line at R(t) moving
    by Eq. 9 (module docstring). The py-pde state is a `pde.FieldCollection` on a
    `pde.PolarSymGrid` of radius 1 (the mapped coordinate) with two fields: ``height`` h
    (R0) and ``solute``, the solute in the liquid per unit substrate area (initial mass per
    R0^2; the line cell's is always 0: solute entering it is deposited). The contact radius,
    the volume, the evaporated volume and the deposited solute are not fields: the solver
    holds them (`make_stiff_system`, for `thinfilm.rosenbrock.RosenbrockSolver`, registered
    as ``"rosenbrock"``)::

        eq = ThinFilmPDE(scene)
        final = eq.solve(eq.get_initial_state(), t_range=2.0, solver="rosenbrock", tracker=["progress"])

    ends at the end of drying (py-pde's FinishedSimulation) with the line where Eq. 9 and
    Eq. 10 took it. `evolution_rate`, what py-pde's own solvers integrate, is the film with
    its line held at `held_radius` (R0 by default): the pinned film, exactly so for a scene
    with ``alpha = inf`` until the angle reaches theta_R.

    The semi-discrete system behind it is a plain vector too, ``[z, R, V, E, D]`` with
    ``z = [w_0, m_0, ..., m_{n-2}, w_{n-1}]``: cell volumes (V0) interleaved with the solute
    masses of all but the line cell (initial mass), then the contact radius (R0), the volume
    (V0, carried separately so that the line law sees it without reading every cell; the
    sum of the w_i equals it to round-off), the evaporated volume E (V0) and the deposited
    solute D (initial mass). `rhs`, `dense_jacobian` and the angle measures work on it; the
    right-hand side depends on the time only through the state.

    Parameters
    ----------
    scene : reduced.contract.Scene
        The physics shared with the reduced model.
    model : ThinFilmModel, optional
        What the film solves beyond the scene (flux shape, cut-off, angle rule, solute).
    numerics : ThinFilmNumerics, optional
        Its grid (``n_cells``) and ``volume_end`` (the end-of-drying event) are read here;
        the tolerances belong to the solver.
    """

    def __init__(self, scene: Scene, model: ThinFilmModel | None = None, numerics: ThinFilmNumerics | None = None):
        super().__init__()
        self.scene = check_scene(scene)
        model, numerics = resolve(model, numerics, caller="ThinFilmPDE")
        self.model = model
        self.volume_end = numerics.volume_end
        n = self.n = numerics.n_cells
        self.grid = pde.PolarSymGrid(1.0, n)
        self.held_radius = 1.0
        self.dxi = 1.0 / n
        self.xi_face = np.linspace(0.0, 1.0, n + 1)
        self.xi = 0.5 * (self.xi_face[:-1] + self.xi_face[1:])
        self.area = 0.5 * (self.xi_face[1:] ** 2 - self.xi_face[:-1] ** 2)  # int xi dxi per cell
        self.v0 = scene.volume_factor
        self.cell_factor = self.v0 / (2.0 * math.pi * self.area)  # h_i = w_i cell_factor_i / R^2
        # gamma / (3 eta) in units R0/tau_ev, from k_ev = tau_re / tau_ev
        self.mobility = self.v0 ** (1.0 / 3.0) / (3.0 * scene.theta_e**3 * scene.k_ev)
        self.capillary_speed = scene.capillary_speed  # gamma / (6 C eta)
        if model.evaporation == "uniform":
            self.flux_weight = self.area.copy()
        else:  # int xi (1 - xi^2)^(-1/2) dxi over each cell, exactly
            self.flux_weight = np.sqrt(1.0 - self.xi_face[:-1] ** 2) - np.sqrt(1.0 - self.xi_face[1:] ** 2)
        self.cutoff = model.cutoff_height
        # solute in film thinner than the cut-off is laid down DRY_DEPOSIT_RATE times faster
        # than such a film evaporates: at the rate DRY_DEPOSIT_RATE J / cutoff, J = v0/(pi R)
        self.dry_rate_factor = DRY_DEPOSIT_RATE * self.v0 / (math.pi * self.cutoff) if self.cutoff > 0 else 0.0
        #: where each deposition rate of the kernel (`workspace`) lays its solute, from and to
        #: (xi): faces at the face, then cells over the cell (its content is spread evenly)
        self.deposit_from = np.concatenate([self.xi_face, self.xi_face[:-1]])
        self.deposit_to = np.concatenate([self.xi_face, self.xi_face[1:]])
        self.diffusion = 0.0 if math.isinf(model.peclet) else 1.0 / model.peclet
        # the parabola h = H (1 - xi^2) averaged over each cell with weight xi
        self.parabola_shape = 1.0 - 0.5 * (self.xi_face[:-1] ** 2 + self.xi_face[1:] ** 2)
        # weighted least squares h ~ H - c xi^2 over the interior cells, a 2 x n_fit operator
        self.n_fit = max(3, int(np.count_nonzero(self.xi <= model.fit_extent)))
        basis = np.stack([np.ones(self.n_fit), -(self.xi[: self.n_fit] ** 2)], axis=1)
        weight = self.area[: self.n_fit]
        self.fit_operator = np.linalg.solve(basis.T @ (weight[:, None] * basis), basis.T * weight)
        nz = self.nz = 2 * n - 1
        self.sl_w = slice(0, nz, 2)
        self.sl_m = slice(1, nz, 2)
        self.i_radius, self.i_volume, self.i_evaporated, self.i_deposit = nz, nz + 1, nz + 2, nz + 3
        self.size = nz + 4

    def friction(self, state: int) -> float:
        """k_cl of a contact-line state (`friction_of` of the scene)."""
        return friction_of(self.scene, state)

    # ---------------------------------------------------------------------------- py-pde
    def get_initial_state(self) -> pde.FieldCollection:
        """The parabolic cap of the scene as py-pde fields (height, solute)."""
        return self.state_field(self.initial_state())

    def state_field(self, y) -> pde.FieldCollection:
        """The fields (height, solute) of a state vector."""
        collection = pde.FieldCollection(
            [pde.ScalarField(self.grid, label=name) for name in FIELD_NAMES], copy_fields=False
        )
        self.vector_to_field(y, collection.data)
        return collection

    def vector_to_field(self, y, data) -> None:
        """Write the fields of the state vector `y` into field data `data` (shape (2, n))."""
        radius2 = y[self.i_radius] ** 2
        data[0] = y[self.sl_w] * self.cell_factor / radius2
        data[1, :-1] = y[self.sl_m] * self.cell_factor[:-1] / (self.v0 * radius2)
        data[1, -1] = 0.0

    def field_to_vector(self, data, held) -> np.ndarray:
        """The state vector of field data [h, s], with R, E and D taken from `held`.

        V is the sum of the cell volumes; the solute of the line cell, if any, is
        left out (it is deposited as it arrives).
        """
        y = np.array(held, dtype=float, copy=True)
        radius2 = y[self.i_radius] ** 2
        y[self.sl_w] = data[0] * radius2 / self.cell_factor
        y[self.sl_m] = data[1, :-1] * self.v0 * radius2 / self.cell_factor[:-1]
        y[self.i_volume] = float(np.sum(y[self.sl_w]))
        return y

    def _held_state(self) -> np.ndarray:
        y = self.initial_state()
        y[self.i_radius] = self.held_radius
        return y

    def make_stiff_system(self, state):
        """The system `RosenbrockSolver` integrates: fields plus line unknowns, Jacobian, events."""
        held = self.initial_state()
        y = self.field_to_vector(state.data, held)
        # the solute and volume not in the fields count as deposited and evaporated
        y[self.i_evaporated] = 1.0 - y[self.i_volume]
        y[self.i_deposit] = 1.0 - float(np.sum(y[self.sl_m]))
        return FilmSystem(self, y)

    def evolution_rate(self, state, t=0):
        """d(height, solute)/dt with the line held at `held_radius` (k_cl = inf)."""
        y = self.field_to_vector(state.data, self._held_state())
        f = self.rhs(y, math.inf)
        rate = state.copy(label="evolution rate")
        radius2 = y[self.i_radius] ** 2
        rate.data[0] = f[self.sl_w] * self.cell_factor / radius2
        rate.data[1, :-1] = f[self.sl_m] * self.cell_factor[:-1] / (self.v0 * radius2)
        rate.data[1, -1] = 0.0
        return rate

    def jacobian_sparsity(self, state=None) -> np.ndarray:
        """Sparsity pattern of d rate / d state of `evolution_rate`, for py-pde's ScipySolver.

        For the flattened field data [h_0..h_{n-1}, s_0..s_{n-1}] (``jac_sparsity`` of
        `scipy.integrate.solve_ivp`): the band of the fourth-order film and the solute's
        stencil, and the columns of the cells in the evaporation taper (h < cutoff) at
        `state` (default: the initial state), through which the rescaled evaporation
        couples every cell. The taper widens as the drop thins; an entry missing from the
        pattern only slows scipy's Newton iterations.
        """
        n = self.n
        y = self._held_state() if state is None else self.field_to_vector(state.data, self._held_state())
        jac = self.dense_jacobian(y, math.inf)[: self.nz, : self.nz]
        order = np.empty(self.nz, dtype=int)  # z index -> index in the flattened field data
        order[0::2] = np.arange(n)
        order[1::2] = n + np.arange(n - 1)
        pattern = np.zeros((2 * n, 2 * n), dtype=bool)
        pattern[np.ix_(order, order)] = jac != 0.0
        band = np.abs(np.arange(n)[:, None] - np.arange(n)[None, :]) <= 3
        for rows in (slice(0, n), slice(n, 2 * n)):
            for cols in (slice(0, n), slice(n, 2 * n)):
                pattern[rows, cols] |= band
        pattern[:, 2 * n - 1] = False
        pattern[2 * n - 1, :] = False
        return pattern

    def largest_rate(self) -> float:
        """Largest |eigenvalue| (1/tau_ev) of the film operator at the initial state, line held."""
        jac = self.dense_jacobian(self._held_state(), math.inf)[self.sl_w, self.sl_w]
        return float(np.max(np.abs(np.linalg.eigvals(jac))))

    # ---------------------------------------------------------------------------- state
    def initial_state(self) -> np.ndarray:
        """The parabolic cap of the scene: R = 1, V = 1, uniform concentration."""
        y = np.zeros(self.size)
        height = 0.5 * self.scene.theta_0  # H0 = theta_0 R0 / 2
        w = 2.0 * math.pi * height * self.parabola_shape * self.area / self.v0
        w /= w.sum()  # exact up to round-off already; make the sum 1 to the last bit
        y[self.sl_w] = w
        y[self.sl_m] = w[:-1]
        y[self.i_radius] = 1.0
        y[self.i_volume] = 1.0
        y[self.i_deposit] = w[-1]
        return y

    def heights(self, y) -> np.ndarray:
        """Cell-mean film height h_i (R0)."""
        radius = y[self.i_radius]
        return y[self.sl_w] * self.cell_factor / (radius * radius)

    def deposited(self, y) -> float:
        """The solute on the substrate (initial mass): D and the share of each cell's
        content in its dry fraction (`kernels.deposited_share`)."""
        return float(kernels.deposited_share(y, self.cell_factor, self.xi_face, self.cutoff, self.nz))

    def mean_height(self, y) -> float:
        """The film's mean height over the wetted disc (R0), V V0 / (pi R^2)."""
        return y[self.i_volume] * self.v0 / (math.pi * y[self.i_radius] ** 2)

    def thickest_face(self, y) -> float:
        """The largest face height (R0), the centre's being the centre cell's: once it is
        below the cut-off, every cell is dry (`thinfilm.kernels.evaluate`)."""
        return kernels.thickest_face(y, self.cell_factor, y[self.i_radius])

    # ---------------------------------------------------------------------------- angles
    def angle_volume(self, y) -> float:
        """theta = theta_0 V / R^3: the parabola of the same volume and radius (Eq. 2)."""
        return self.scene.theta_0 * y[self.i_volume] / y[self.i_radius] ** 3

    def angle_fit(self, y) -> float:
        """Slope at its root of the parabola h = H - c r^2 fitted to the interior film."""
        radius = y[self.i_radius]
        h = y[0 : 2 * self.n_fit : 2] * self.cell_factor[: self.n_fit] / (radius * radius)
        top, curvature = self.fit_operator @ h
        if top <= 0.0 or curvature <= 0.0:
            return math.nan
        return 2.0 * math.sqrt(top * curvature) / radius

    def angle_local(self, y) -> float:
        """Slope of the film at the line, from the line cell (h = 0 at the line).

        Resolution-limited: 19 % low at n_cells = 200, within 1 % only from n_cells ~ 2000
        (pinned drop, k_ev = 1e-3, V = 0.25; `ThinFilmModel.angle`)."""
        radius = y[self.i_radius]
        h_last = y[self.nz - 1] * self.cell_factor[-1] / (radius * radius)
        return 2.0 * h_last / (radius * self.dxi)

    def angle(self, y) -> float:
        """The contact angle that drives the line (`ThinFilmModel.angle`)."""
        measure = self.model.angle
        if measure == "volume":
            return self.angle_volume(y)
        if measure == "fit":
            return self.angle_fit(y)
        return self.angle_local(y)

    # ---------------------------------------------------------------------------- line
    def line_speed(self, y, k_cl: float) -> tuple[float, float, float]:
        """dR/dt from Eq. 9 with dV/dt = -R (Eq. 3), and its derivatives in R and V.

        The film-measured angles depend on the cells too: that row of the Jacobian is
        `speed_row`.
        """
        if math.isinf(k_cl):
            return 0.0, 0.0, 0.0
        radius, volume = y[self.i_radius], y[self.i_volume]
        theta = self.angle(y)
        theta_e = self.scene.theta_e
        a = self.capillary_speed
        friction = 1.0 + k_cl
        speed = (-radius * radius / (4.0 * volume) + a * theta * (theta * theta - theta_e**2)) / friction
        dspeed_dtheta = a * (3.0 * theta * theta - theta_e**2) / friction
        # every measure scales as theta ~ R^-3 at fixed cell volumes
        dspeed_dradius = -radius / (2.0 * volume) / friction - 3.0 * theta / radius * dspeed_dtheta
        dspeed_dvolume = radius * radius / (4.0 * volume * volume) / friction
        if self.model.angle == "volume":
            dspeed_dvolume += dspeed_dtheta * theta / volume
        return speed, dspeed_dradius, dspeed_dvolume

    def speed_row(self, y, k_cl: float) -> np.ndarray:
        """d(dR/dt)/dz at fixed R and V: the line speed's dependence on the cells through the
        measured angle (`line_speed` holds its R and V parts), for the Jacobian.

        Without it the loop line - angle - film is integrated explicitly, and a receding
        line takes steps at its stability limit (measured on theta_R = 0.2, k_ev = 1e-3:
        12,500 steps at rtol = 1e-5 whatever n_cells).
        """
        row = np.zeros(self.nz)
        measure = self.model.angle
        if math.isinf(k_cl) or measure == "volume":
            return row
        theta = self.angle(y)
        if not math.isfinite(theta):
            return row
        dspeed_dtheta = self.capillary_speed * (3.0 * theta * theta - self.scene.theta_e**2) / (1.0 + k_cl)
        if measure == "local":
            row[self.nz - 1] = dspeed_dtheta * theta / y[self.nz - 1]
            return row
        # theta = 2 sqrt(top c) / R with (top, c) = F h over the fitted cells, h_i = w_i s_i
        radius = y[self.i_radius]
        scale = self.cell_factor[: self.n_fit] / (radius * radius)
        top, curvature = self.fit_operator @ (y[0 : 2 * self.n_fit : 2] * scale)
        dtheta_dh = 0.5 * theta * (self.fit_operator[0] / top + self.fit_operator[1] / curvature)
        row[0 : 2 * self.n_fit : 2] = dspeed_dtheta * dtheta_dh * scale
        return row

    def angle_rate(self, y, k_cl: float, ydot=None, measure=None) -> float:
        """d theta / dt along the semi-discrete solution, grad theta(y) . dy/dt (Eq. 10's rule).

        ``ydot`` is the state's time derivative; by default f(y; k_cl). Between integrator
        steps the solver passes the derivative of its interpolant instead: f evaluated at an
        interpolated state carries the interpolation error times the film's stiffest rates
        (~1e10), which makes this rate wrong by tens of per cent (measured at n_cells = 100);
        the interpolant's derivative equals f at the step ends and is smooth between.
        ``measure`` overrides `ThinFilmModel.angle`.
        """
        if ydot is None:
            ydot = self.rhs(y, k_cl)
        radius = y[self.i_radius]
        measure = measure or self.model.angle
        theta = {"volume": self.angle_volume, "fit": self.angle_fit, "local": self.angle_local}[measure](y)
        # every measure scales as R^-3 at fixed cell volumes (h_i = w_i c_i / R^2)
        rate = -3.0 * theta / radius * ydot[self.i_radius]
        if measure == "volume":
            return rate + theta / y[self.i_volume] * ydot[self.i_volume]
        if measure == "local":
            w_last = y[self.nz - 1]
            return rate + theta / w_last * ydot[self.nz - 1]
        # theta = 2 sqrt(top c) / R with (top, c) = F h over the fitted cells
        scale = self.cell_factor[: self.n_fit] / (radius * radius)
        h = y[0 : 2 * self.n_fit : 2] * scale
        hdot = ydot[0 : 2 * self.n_fit : 2] * scale
        top, curvature = self.fit_operator @ h
        top_dot, curvature_dot = self.fit_operator @ hdot
        return rate + 0.5 * theta * (top_dot / top + curvature_dot / curvature)

    # ---------------------------------------------------------------------------- rhs
    def evaluate(self, y, k_cl: float, want_jac: bool, work=None):
        """f(y) and, if asked, the Jacobian pieces (see `kernels.evaluate`)."""
        speed, ds_dr, ds_dv = self.line_speed(y, k_cl)
        if work is None:
            work = self.workspace()
        f, band, col_r, col_v, u, v, row_d, phi, deposit, deposit_at, dry = work
        ok, dep_dr, dep_dv = kernels.evaluate(
            y[: self.nz], y[self.i_radius], speed, ds_dr, ds_dv,
            self.xi, self.xi_face, self.dxi, self.cell_factor, self.mobility, self.v0,
            self.flux_weight, self.cutoff, self.diffusion, self.dry_rate_factor / y[self.i_radius],
            want_jac, f, band, col_r, col_v, u, v, row_d, phi, deposit, deposit_at, dry,
        )  # fmt: skip
        if not ok:
            raise FloatingPointError("the whole film is thinner than the evaporation cut-off")
        return f, (speed, ds_dr, ds_dv, dep_dr, dep_dv)

    def workspace(self) -> FilmWorkspace:
        """The arrays the kernel fills (`FilmWorkspace`)."""
        nz = self.nz
        return FilmWorkspace(
            np.zeros(self.size), np.zeros((kernels.BAND_ROWS, nz)), np.zeros(nz), np.zeros(nz),
            np.zeros(nz), np.zeros(nz), np.zeros(nz), np.zeros(self.n + 1), np.zeros(2 * self.n + 1),
            self.deposit_from.copy(), np.zeros(self.n),
        )  # fmt: skip

    def rhs(self, y, k_cl: float) -> np.ndarray:
        """dy/dt."""
        return self.evaluate(y, k_cl, False)[0].copy()

    def dense_jacobian(self, y, k_cl: float) -> np.ndarray:
        """The Jacobian the integrator uses, as a dense matrix (for tests and checks)."""
        work = self.workspace()
        _, (_, ds_dr, ds_dv, dep_dr, dep_dv) = self.evaluate(y, k_cl, True, work)
        _, band, col_r, col_v, u, v, row_d, _, _, _, _ = work
        nz, size = self.nz, self.size
        jac = np.zeros((size, size))
        ku = kernels.KU
        for j in range(nz):
            for i in range(max(0, j - ku), min(nz, j + kernels.KL + 1)):
                jac[i, j] = band[ku + i - j, j]
        jac[:nz, :nz] += np.outer(u, v)
        speed_row = self.speed_row(y, k_cl)
        if ds_dv != 0.0:  # the cells read the speed through the grid motion: dfz/dS = dfz/dV / dS/dV
            jac[:nz, :nz] += np.outer(col_v / ds_dv, speed_row)
        jac[:nz, self.i_radius] = col_r
        jac[:nz, self.i_volume] = col_v
        jac[self.i_radius, :nz] = speed_row
        jac[self.i_radius, self.i_radius] = ds_dr
        jac[self.i_radius, self.i_volume] = ds_dv
        jac[self.i_volume, self.i_radius] = -1.0
        jac[self.i_evaporated, self.i_radius] = 1.0
        jac[self.i_deposit, :nz] = row_d
        if ds_dv != 0.0:
            jac[self.i_deposit, :nz] += dep_dv / ds_dv * speed_row
        jac[self.i_deposit, self.i_radius] = dep_dr
        jac[self.i_deposit, self.i_volume] = dep_dv
        return jac

    def film_velocity(self, y, k_cl: float, ydot=None) -> np.ndarray:
        """Depth-averaged velocity q/h of the film on the interior faces (R0/tau_ev, lab frame).

        With ``ydot`` (the solver's interpolant derivative at an output time) the face fluxes
        are recovered from the cell balances, Phi_j = -sum_{i<j} (dw_i/dt + e_i), with the
        evaporation e_i of the state: at an interpolated state the fluxes evaluated directly
        carry the interpolation error times the film's stiffest rates (measured: errors 50
        times Eq. 11's velocity at k_ev = 1e-5), the balances do not.
        """
        work = self.workspace()
        f, (speed, *_) = self.evaluate(y, k_cl, False, work)
        phi_all = work.phi
        radius = y[self.i_radius]
        if ydot is not None:
            # e_i = Phi_i - Phi_{i+1} - f_w,i of the evaluation, a smooth function of h
            evaporation = phi_all[:-1] - phi_all[1:] - f[self.sl_w]
            phi_all = np.concatenate([[0.0], -np.cumsum(ydot[self.sl_w] + evaporation)])
            speed = ydot[self.i_radius]
        phi = phi_all[1 : self.n]
        xf = self.xi_face[1 : self.n]
        h = self.heights(y)
        h_face = 0.5 * (h[1:] + h[:-1])
        q = phi * self.v0 / (2.0 * math.pi * radius * xf) + xf * speed * h_face
        return q / h_face
