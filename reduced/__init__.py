"""The Wu-Man-Doi Onsager model of a drying drop with stick-slip contact-line friction.

>>> import reduced
>>> ds = reduced.simulate(reduced.Scene(theta_r=0.2))
>>> rings = reduced.ring_table(ds)
>>> mu = reduced.deposit_profile(ds, edges=[0.0, 0.5, 1.0])

Layers, lowest first: `reduced.contract` (the scene, result schema, outcomes, ring table
and validation shared with every model); the model (`numerics`, the compiled kernel,
`simulate`, `deposit`, `theory`, `physical`); the analyses built on it (`sweeps`, `phase`);
and `plotting`, the only module that draws (not imported here: ``import reduced`` does not
load matplotlib).
"""

from . import contract, phase, sweeps, theory, units
from .contract import (
    DEFAULT_C,
    STATE_CONSTANT,
    STATE_SLIP,
    STATE_STICK,
    Outcome,
    Scene,
    at_time,
    check_range,
    package_version,
    ring_table,
)
from .deposit import cumulative_deposit, deposit_profile, track_particles
from .fit import fit_rings
from .image import rings_from_image
from .numerics import Numerics
from .physical import PhysicalDrop, to_physical
from .simulate import SimulationError, run_kernel, run_summary, simulate
from .sweeps import sweep

__version__ = package_version("multiring")

__all__ = [
    "DEFAULT_C",
    "STATE_CONSTANT",
    "STATE_SLIP",
    "STATE_STICK",
    "Numerics",
    "Outcome",
    "PhysicalDrop",
    "Scene",
    "SimulationError",
    "__version__",
    "at_time",
    "check_range",
    "contract",
    "cumulative_deposit",
    "deposit_profile",
    "fit_rings",
    "phase",
    "ring_table",
    "rings_from_image",
    "run_kernel",
    "run_summary",
    "simulate",
    "sweep",
    "sweeps",
    "theory",
    "to_physical",
    "track_particles",
    "units",
]
