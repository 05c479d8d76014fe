"""Axisymmetric thin-film (lubrication) check of the reduced model.

>>> import reduced, thinfilm
>>> ds = thinfilm.simulate(reduced.Scene(theta_r=0.2), n_cells=200, angle="fit")
>>> rings = thinfilm.ring_table(ds)   # the reduced model's ring table, same form

`simulate` solves the lubrication equation of a drying drop on the mapped coordinate
r/R(t) with a two-state (stick/slip) contact line driven by Eq. 9 of Wu, Man & Doi. What
is solved beyond the scene is a `ThinFilmModel` (flux shape, cut-off, angle rule,
solute), how well a `ThinFilmNumerics` (grid, tolerances, output); keywords of
`simulate` set fields of either. See `thinfilm.film` for the equations and
`thinfilm.integrator` for the time stepping. `converge` refines a run and returns each
quantity's value with its estimated error, observed order and cost.

The film is a py-pde PDE (`ThinFilmPDE`) and its stiff stepper a py-pde solver
(`RosenbrockSolver`, registered as ``"rosenbrock"`` by this import), so
``ThinFilmPDE(scene).solve(state, t_range, solver="rosenbrock", tracker=[...])`` runs the
film with py-pde's trackers and storages, and any py-pde PDE can use the stepper.
"""

from reduced.contract import ring_table

from .convergence import ConvergenceResult, QuantityEstimate, converge
from .deposit import cumulative_deposit, deposit_profile
from .film import ThinFilmPDE
from .model import ThinFilmModel
from .numerics import ThinFilmNumerics
from .rosenbrock import RosenbrockError, RosenbrockSolver
from .solver import ThinFilmError, ring_radii, simulate

__all__ = [
    "RosenbrockError",
    "RosenbrockSolver",
    "ConvergenceResult",
    "QuantityEstimate",
    "ThinFilmError",
    "ThinFilmModel",
    "ThinFilmNumerics",
    "ThinFilmPDE",
    "converge",
    "cumulative_deposit",
    "deposit_profile",
    "ring_radii",
    "ring_table",
    "simulate",
]
