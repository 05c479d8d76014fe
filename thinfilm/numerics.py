"""The numerical choices of a thin-film run: grid, tolerances and output.

What is solved (flux shape, cut-off, angle rule, solute) is `thinfilm.ThinFilmModel`.
"""

from __future__ import annotations

import dataclasses
import warnings

from reduced.contract import check_integer, check_range, dataclass_attrs

from .model import MODEL_FIELDS, ThinFilmModel


def _deprecated():
    # the model fields ThinFilmNumerics held before ThinFilmModel: accepted for one
    # release, with a DeprecationWarning, and passed on to the model of the run
    return dataclasses.field(default=None, repr=False)


@dataclasses.dataclass(frozen=True, kw_only=True)
class ThinFilmNumerics:
    """Grid, tolerances and output of a thin-film run.

    Parameters
    ----------
    n_cells : int
        Finite-volume cells on the mapped coordinate xi = r/R(t) in [0, 1], at least 16.
    rtol, atol : float
        Relative and absolute tolerances of the Rosenbrock (ROS2) integrator (atol in
        units of V0 per cell volume and of the initial solute mass per cell).
    volume_end : float
        The run stops when V/V0 reaches this value, in (0, 1), if it has not ended before.
        A run normally ends at the end of drying, when the film is thinner than the
        evaporation cut-off everywhere (`ThinFilmModel.cutoff_height`; V ~ 1e-3 for a
        pinned drop, ~1e-6 for one that recedes): the solute it still holds then dries in
        place. The default 1e-9 is reached before that only with no cut-off. (Until
        multiring 0.1.0 the default was 0.01, and every run stopped there.)
    output_interval : float
        Time between output samples (tau_ev); switching events add samples of their own.
    max_steps : int
        A run that needs more integrator steps is treated as diverging.

    The model choices ``cutoff_height``, ``evaporation``, ``angle``, ``fit_extent``,
    ``pin_margin`` and ``peclet`` belong to `ThinFilmModel`; given here they still work for
    this release, with a DeprecationWarning.
    """

    n_cells: int = 200
    rtol: float = 1e-5
    atol: float = 1e-9
    volume_end: float = 1e-9
    output_interval: float = 0.005
    max_steps: int = 200_000
    cutoff_height: float | None = _deprecated()
    evaporation: str | None = _deprecated()
    angle: str | None = _deprecated()
    fit_extent: float | None = _deprecated()
    pin_margin: float | None = _deprecated()
    peclet: float | None = _deprecated()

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
        legacy = self.legacy_model_fields()
        if legacy:
            warnings.warn(
                f"ThinFilmNumerics({', '.join(f'{k}=...' for k in legacy)}) is deprecated: these are model"
                " choices; give them to thinfilm.ThinFilmModel (or as keywords of thinfilm.simulate)",
                DeprecationWarning,
                stacklevel=3,
            )
            ThinFilmModel(**legacy)  # validated now, with the model's messages

    def legacy_model_fields(self) -> dict:
        """The deprecated model fields given to this object (empty for new code)."""
        return {name: getattr(self, name) for name in MODEL_FIELDS if getattr(self, name) is not None}

    def replace(self, **changes) -> ThinFilmNumerics:
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)

    def as_attrs(self, prefix: str = "numerics_") -> dict:
        """The numerics as netCDF-safe attributes."""
        return dataclass_attrs(self, prefix)

    @classmethod
    def from_attrs(cls, attrs, prefix: str = "numerics_") -> ThinFilmNumerics:
        """Rebuild the numerics recorded in a result's attributes."""
        names = [f.name for f in dataclasses.fields(cls) if f.repr]
        return cls(**{n: attrs[prefix + n] for n in names if prefix + n in attrs})
