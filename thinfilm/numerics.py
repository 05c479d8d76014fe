"""The numerical choices of a thin-film run, apart from its physics (the scene)."""

from __future__ import annotations

import dataclasses
import math

from reduced import check_range

EVAPORATION_PROFILES = ("uniform", "diffusion-limited")
ANGLE_MEASURES = ("volume", "fit", "local")


@dataclasses.dataclass(frozen=True, kw_only=True)
class ThinFilmNumerics:
    """Grid, evaporation cut-off, angle measure, tolerances and output of a thin-film run.

    Parameters
    ----------
    n_cells : int
        Finite-volume cells on the mapped coordinate xi = r/R(t) in [0, 1], at least 16.
    cutoff_height : float
        Film height (in units of R0) below which the evaporative flux is tapered smoothly
        to zero, so that the film at the line cannot empty; the flux is rescaled so that the
        total rate stays dV/dt = -R exactly. 0 applies the flux right up to the line.
    evaporation : {"uniform", "diffusion-limited"}
        Shape of the flux: the paper's uniform J (Eq. 4), or J ~ (1 - r^2/R^2)^(-1/2).
    angle : {"fit", "volume", "local"}
        The contact angle that drives the line through Eq. 9 and the switching rule
        (Eq. 10): "fit" (the default) the angle at the root of a parabola fitted to the
        interior xi <= fit_extent; "volume" the apparent angle theta_0 V / R^3 of the film's
        own volume and radius (Eq. 2); "local" the slope of the film at the line (grid
        dependent: the lubrication flow near a moving line is singular). With "volume" the
        line obeys exactly the reduced model's equations and the ring radii agree with it
        by construction (measured 2e-4 at n_cells = 200); "fit" measures the angle on the
        film, so the comparison can fail (measured: 0.9 % on the first four rings at
        k_ev = 1e-3 and 1e-4, 20 % at 1e-2), at about twice the cost.
    fit_extent : float
        Outer end (in xi) of the interior region fitted by angle="fit", in (0, 1].
    pin_margin : float
        A slip phase ends at a maximum of the angle (Eq. 10) only when the angle is more
        than this (rad) above theta_R, in [0, 0.1]. The film-measured angles wiggle by
        ~1e-4 rad just after depinning; the reduced model's maxima are near theta_e.
    peclet : float
        Peclet number R0^2 / (D tau_ev) of the solute; ``inf`` (the default) is no diffusion.
    rtol, atol : float
        Relative and absolute tolerances of the Rosenbrock (ROS2) integrator (atol in
        units of V0 per cell volume and of the initial solute mass per cell).
    volume_end : float
        The run stops when V/V0 reaches this value, in (0, 1).
    output_interval : float
        Time between output samples (tau_ev); switching events add samples of their own.
    max_steps : int
        A run that needs more integrator steps is treated as diverging.
    """

    n_cells: int = 200
    cutoff_height: float = 1e-3
    evaporation: str = "uniform"
    angle: str = "fit"
    fit_extent: float = 0.6
    pin_margin: float = 1e-3
    peclet: float = math.inf
    rtol: float = 1e-5
    atol: float = 1e-9
    volume_end: float = 0.01
    output_interval: float = 0.005
    max_steps: int = 200_000

    def __post_init__(self):
        set_ = object.__setattr__
        if isinstance(self.n_cells, bool) or int(check_range("n_cells", self.n_cells, 16)) != self.n_cells:
            raise ValueError(f"n_cells={self.n_cells!r} must be an integer >= 16")
        set_(self, "n_cells", int(self.n_cells))
        set_(self, "cutoff_height", check_range("cutoff_height", self.cutoff_height, 0.0, 0.1))
        if self.evaporation not in EVAPORATION_PROFILES:
            raise ValueError(f"evaporation={self.evaporation!r} must be one of {EVAPORATION_PROFILES}")
        if self.angle not in ANGLE_MEASURES:
            raise ValueError(f"angle={self.angle!r} must be one of {ANGLE_MEASURES}")
        set_(self, "fit_extent", check_range("fit_extent", self.fit_extent, 0.0, 1.0, low_open=True))
        set_(self, "pin_margin", check_range("pin_margin", self.pin_margin, 0.0, 0.1))
        set_(self, "peclet", check_range("peclet", self.peclet, 0.0, low_open=True, allow_inf=True))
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
            check_range("output_interval", self.output_interval, 0.0, 1.0, low_open=True),
        )
        if isinstance(self.max_steps, bool) or int(check_range("max_steps", self.max_steps, 1)) != self.max_steps:
            raise ValueError(f"max_steps={self.max_steps!r} must be an integer >= 1")
        set_(self, "max_steps", int(self.max_steps))

    def replace(self, **changes) -> "ThinFilmNumerics":
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)

    def as_attrs(self, prefix: str = "numerics_") -> dict:
        """The numerics as netCDF-safe attributes."""
        return {prefix + f.name: getattr(self, f.name) for f in dataclasses.fields(self)}

    @classmethod
    def from_attrs(cls, attrs, prefix: str = "numerics_") -> "ThinFilmNumerics":
        """Rebuild the numerics recorded in a result's attributes."""
        names = [f.name for f in dataclasses.fields(cls)]
        return cls(**{n: attrs[prefix + n] for n in names if prefix + n in attrs})
