"""The numerical choices of a thin-film run: grid, tolerances and output.

What is solved (flux shape, cut-off, angle rule, solute) is `thinfilm.ThinFilmModel`.
"""

from __future__ import annotations

import dataclasses

from reduced.contract import check_choice, check_integer, check_range, dataclass_attrs

from .integrator import METHODS


@dataclasses.dataclass(frozen=True, kw_only=True)
class ThinFilmNumerics:
    """Grid, tolerances and output of a thin-film run.

    Parameters
    ----------
    n_cells : int
        Finite-volume cells on the mapped coordinate xi = r/R(t) in [0, 1], at least 16.
    rtol, atol : float
        Relative and absolute tolerances of the Rosenbrock integrator (atol in units of
        V0 per cell volume and of the initial solute mass per cell).
    method : str
        The Rosenbrock method: ``"ros2"`` (two stages, second order, the default) or
        ``"ros34pw2"`` (four stages, third order, L-stable W-method; far fewer steps at a
        tight tolerance, see the package README for what it does to the rings).
    volume_end : float
        The run stops when V/V0 reaches this value, in (0, 1), if it has not ended before.
        A run normally ends at the end of drying, when the film is thinner than the
        evaporation cut-off everywhere (`ThinFilmModel.cutoff_height`; V ~ 1e-3 for a
        pinned drop, ~1e-6 for one that recedes): the solute it still holds then dries in
        place. The default 1e-9 is reached before that only with no cut-off.
    output_interval : float
        Time between output samples (tau_ev); switching events add samples of their own.
    max_steps : int
        A run that needs more integrator steps is treated as diverging.
    """

    n_cells: int = 200
    rtol: float = 1e-5
    atol: float = 1e-9
    volume_end: float = 1e-9
    output_interval: float = 0.005
    max_steps: int = 200_000
    method: str = "ros2"

    def __post_init__(self):
        set_ = object.__setattr__
        set_(self, "n_cells", check_integer("n_cells", self.n_cells, 16, 10**6))
        set_(self, "rtol", check_range("rtol", self.rtol, 1e-13, 1e-2))
        set_(self, "atol", check_range("atol", self.atol, 0.0, 1e-2, low_open=True))
        set_(
            self,
            "volume_end",
            check_range("volume_end", self.volume_end, 0.0, 1.0, low_open=True, high_open=True),
        )
        set_(
            self,
            "output_interval",
            # at least 1e-6: a run keeps every output sample of every cell in memory (1e6
            # samples of a 200-cell film are ~3 GB)
            check_range("output_interval", self.output_interval, 1e-6, 1.0),
        )
        set_(self, "max_steps", check_integer("max_steps", self.max_steps, 1, 10**9))
        set_(self, "method", check_choice("method", self.method, METHODS))

    def replace(self, **changes) -> ThinFilmNumerics:
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)

    def as_attrs(self, prefix: str = "numerics_") -> dict:
        """The numerics as netCDF-safe attributes."""
        return dataclass_attrs(self, prefix)

    @classmethod
    def from_attrs(cls, attrs, prefix: str = "numerics_") -> ThinFilmNumerics:
        """Rebuild the numerics recorded in a result's attributes."""
        names = [f.name for f in dataclasses.fields(cls)]
        return cls(**{n: attrs[prefix + n] for n in names if prefix + n in attrs})
