"""The thin film's physics and model choices, apart from its numerics.

A change here is a change of model (what is solved); a change of `ThinFilmNumerics` is a
change of accuracy (how well it is solved). Results record the two under their own
attribute prefixes, ``film_*`` and ``numerics_*``.
"""

from __future__ import annotations

import dataclasses
import math

from reduced.contract import check_choice, check_range, dataclass_attrs

EVAPORATION_PROFILES = ("uniform", "diffusion-limited")
ANGLE_MEASURES = ("volume", "fit", "local")


@dataclasses.dataclass(frozen=True, kw_only=True)
class ThinFilmModel:
    """What the thin film solves beyond the scene: flux shape, cut-off, angle rule, solute.

    Parameters
    ----------
    cutoff_height : float
        Film height (in units of R0) below which the evaporative flux is tapered smoothly
        to zero, so that the film at the line cannot empty; the flux is rescaled so that the
        total rate stays dV/dt = -R exactly. 0 applies the flux right up to the line. Film
        thinner than this is the drop's dry edge: solute carried into it, or overtaken by
        it as the drop thins, is laid on the substrate there (`thinfilm.kernels.evaluate`),
        and the run ends when the film is nowhere thicker than twice this height.
    evaporation : {"uniform", "diffusion-limited"}
        Shape of the flux: the paper's uniform J (Eq. 4), or J ~ (1 - r^2/R^2)^(-1/2).
    angle : {"fit", "volume", "local"}
        The contact angle that drives the line through Eq. 9 and the switching rule
        (Eq. 10): "fit" (the default) the angle at the root of a parabola fitted to the
        interior xi <= fit_extent; "volume" the apparent angle theta_0 V / R^3 of the film's
        own volume and radius (Eq. 2); "local" the slope of the film at the line, from the
        line cell: resolution-limited (the flow near a moving line is singular, and the
        line cell lies in the tapered band): on the pinned drop at k_ev = 1e-3 and V = 0.25
        it is 19 % below its converged value at n_cells = 200, 8.4 % at 400, 3.4 % at 800,
        1.4 % at 1600, 0.55 % at 3200 (order 1.3, against a Richardson extrapolation), so
        within 1 % only from n_cells ~ 2000; the other two measures converge at
        n_cells = 200 already. With "volume" the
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
    """

    cutoff_height: float = 1e-3
    evaporation: str = "uniform"
    angle: str = "fit"
    fit_extent: float = 0.6
    pin_margin: float = 1e-3
    peclet: float = math.inf

    def __post_init__(self):
        set_ = object.__setattr__
        set_(self, "cutoff_height", check_range("cutoff_height", self.cutoff_height, 0.0, 0.1))
        check_choice("evaporation", self.evaporation, EVAPORATION_PROFILES)
        check_choice("angle", self.angle, ANGLE_MEASURES)
        set_(self, "fit_extent", check_range("fit_extent", self.fit_extent, 0.0, 1.0, low_open=True))
        set_(self, "pin_margin", check_range("pin_margin", self.pin_margin, 0.0, 0.1))
        set_(self, "peclet", check_range("peclet", self.peclet, 0.0, low_open=True, allow_inf=True))

    def replace(self, **changes) -> ThinFilmModel:
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)

    def as_attrs(self, prefix: str = "film_") -> dict:
        """The model choices as netCDF-safe attributes."""
        return dataclass_attrs(self, prefix)

    @classmethod
    def from_attrs(cls, attrs, prefix: str = "film_") -> ThinFilmModel:
        """Rebuild the model choices recorded in a result's attributes."""
        names = [f.name for f in dataclasses.fields(cls)]
        return cls(**{n: attrs[prefix + n] for n in names if prefix + n in attrs})


#: the keywords that set a field of `ThinFilmModel`
MODEL_FIELDS = tuple(f.name for f in dataclasses.fields(ThinFilmModel))
