"""The pinned film as a py-pde PDE, to run py-pde's own solvers on it (and see them fail).

The field is the cell volume w_i (units V0) on a `pde.PolarSymGrid` of xi = r/R0 with the
line pinned at R = R0; `evolution_rate` is the film part of `ThinFilmPDE.rhs`.
"""

from __future__ import annotations

import math

import numpy as np
import pde

from reduced.contract import Scene

from .film import ThinFilmPDE
from .model import ThinFilmModel
from .numerics import ThinFilmNumerics
from .settings import resolve


class PinnedFilmPDE(pde.PDEBase):
    """d w_i / dt of a film pinned at R = R0 (alpha = inf), in py-pde's form.

    Parameters
    ----------
    scene : reduced.contract.Scene
        The physics; the line is pinned whatever its alpha.
    numerics : ThinFilmNumerics, optional
        Its grid (``n_cells``) is the py-pde grid. Second, before the model, because this
        class is a numerical study (py-pde's solvers on the stiff film).
    model : ThinFilmModel, optional
        Flux shape, cut-off and solute of the film (the angle rule does not enter: the
        line does not move).
    """

    def __init__(self, scene: Scene, model: ThinFilmModel | None = None, numerics: ThinFilmNumerics | None = None):
        super().__init__()
        model, numerics = resolve(model, numerics, caller="PinnedFilmPDE")
        self.film = ThinFilmPDE(scene, model, numerics)
        self.grid = pde.PolarSymGrid(1.0, numerics.n_cells)
        self._y = self.film.initial_state()

    def initial_field(self) -> pde.ScalarField:
        """The parabolic cap of the scene as a field of cell volumes."""
        return pde.ScalarField(self.grid, self._y[self.film.sl_w].copy(), label="w")

    def _state_vector(self, w):
        y = self._y.copy()
        y[self.film.sl_w] = w
        y[self.film.i_volume] = float(np.sum(w))
        return y

    def evolution_rate(self, state, t=0):
        y = self._state_vector(state.data)
        rate = self.film.rhs(y, math.inf)[self.film.sl_w]
        return pde.ScalarField(self.grid, rate, label="dw/dt")

    def largest_rate(self) -> float:
        """Largest |eigenvalue| (1/tau_ev) of the film operator at the initial state."""
        jac = self.film.dense_jacobian(self._y, math.inf)[self.film.sl_w, self.film.sl_w]
        return float(np.max(np.abs(np.linalg.eigvals(jac))))
