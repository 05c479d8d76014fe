"""Axisymmetric thin-film (lubrication) check of the reduced model.

>>> import reduced, thinfilm
>>> ds = thinfilm.simulate(reduced.Scene(theta_r=0.2), n_cells=200)
>>> rings = thinfilm.ring_table(ds)   # the reduced model's ring table, same form

`simulate` solves the lubrication equation of a drying drop on the mapped coordinate
r/R(t) with a two-state (stick/slip) contact line driven by Eq. 9 of Wu, Man & Doi; see
`thinfilm.film` for the model and `thinfilm.integrator` for the time stepping.
"""

from reduced import ring_table

from .deposit import cumulative_deposit, deposit_profile
from .numerics import ThinFilmNumerics
from .solver import ThinFilmError, ring_radii, simulate

__all__ = [
    "ThinFilmNumerics",
    "ThinFilmError",
    "simulate",
    "ring_table",
    "ring_radii",
    "deposit_profile",
    "cumulative_deposit",
]
