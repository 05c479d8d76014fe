"""The Wu-Man-Doi Onsager model of a drying drop with stick-slip contact-line friction.

>>> import reduced
>>> ds = reduced.simulate(reduced.Scene(theta_r=0.2))
>>> rings = reduced.ring_table(ds)
>>> mu = reduced.deposit_profile(ds, edges=[0.0, 0.5, 1.0])

Layers, lowest first: `reduced.contract` (the scene, friction laws, result schema,
outcomes, ring table and validation shared with every model); the model (`numerics`, the
compiled kernel `reduced.kernel` behind its public surface, `simulate`, `deposit`,
`theory`, `physical`); the analyses built on it (`sweeps`, `phase`);
and `plotting`, the only module that draws (not imported here: ``import reduced`` does not
load matplotlib). `fit_rings` and `rings_from_image` are imported on first use: they pull
in scipy.optimize and scipy.ndimage (~0.3 s), which a run of the model does not need.
"""

from . import contract, kernel, phase, sweeps, theory, units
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
    "kernel",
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


def __getattr__(name: str):
    """`fit_rings` and `rings_from_image`, imported on first use (PEP 562): see the module docstring."""
    if name == "fit_rings":
        from .fit import fit_rings as value
    elif name == "rings_from_image":
        from .image import rings_from_image as value
    else:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    globals()[name] = value  # later lookups find it without calling this function
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
