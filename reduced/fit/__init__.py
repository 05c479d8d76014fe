"""`fit_rings`: from the ring radii of a dried deposit back to the drop.

The reduced model maps a scene to ring radii; this package inverts that map for one
deposit. Given the radii (outermost first) and their measurement uncertainty, it
estimates the receding angle theta_R, the product C k_ev and (unless given) the stick
friction alpha with the rest of the scene given, by least squares on

    chi2(p) = sum_i ((r_i - s m_i(p)) / sigma_i)^2,

where m_i(p) is the model's i-th ring from the outside and s is R0 (1 when the radii are
in units of R0; profiled in closed form when R0 is unknown).

C and k_ev enter the reduced equations only through `Scene.capillary_speed`, i.e. as the
product C k_ev: rings determine C k_ev, and k_ev = C k_ev / C follows when C is known (from
R0 and the cut-off length, `PhysicalDrop`), or C when k_ev is.

Intervals are profile-likelihood intervals: the set of values of one parameter where the
chi2 minimised over the others stays within chi2.ppf(level, 1) of the best fit. Why not a
bootstrap: the ring radii are strongly non-linear in the parameters (C k_ev is
unidentified towards slow evaporation, theta_R near theta_e), so Wald intervals fail;
profile intervals follow the curved likelihood, are invariant under reparametrisation
(the interval of k_ev is that of C k_ev divided by C), report one-sided bounds honestly
when a profile never rises, and cost a few hundred model runs where a bootstrap costs
hundreds of fits (each a few hundred runs).

The modules, in the order `fit_rings` (`core`) uses them: `inputs` checks the arguments;
`rings` is the forward model (`model_rings`) and `problem` the likelihood on it; `search`
finds the minimum, `profile` the intervals, `estimate` combines the two; `identifiability`
and `dataset` report.
"""

from .core import AlphaUndeterminedWarning, fit_rings
from .dataset import FIT_TITLE, INTERVAL_METHOD, MODEL_NAME
from .inputs import DEFAULT_SIGMA
from .problem import C_K_EV_FLOOR, LOG10_ALPHA_RANGE, MAX_FIT_STEPS, c_k_ev_ceiling
from .profile import delta_chi2
from .rings import RING_POSITIONS, model_rings

__all__ = [
    "AlphaUndeterminedWarning",
    "C_K_EV_FLOOR",
    "DEFAULT_SIGMA",
    "FIT_TITLE",
    "INTERVAL_METHOD",
    "LOG10_ALPHA_RANGE",
    "MAX_FIT_STEPS",
    "MODEL_NAME",
    "RING_POSITIONS",
    "c_k_ev_ceiling",
    "delta_chi2",
    "fit_rings",
    "model_rings",
]
