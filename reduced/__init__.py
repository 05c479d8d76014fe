"""The Wu-Man-Doi Onsager model of a drying drop with stick-slip contact-line friction.

>>> import reduced
>>> ds = reduced.simulate(reduced.Scene(theta_r=0.2))
>>> rings = reduced.ring_table(ds)
>>> mu = reduced.deposit_profile(ds, edges=[0.0, 0.5, 1.0])
"""

from importlib import metadata as _metadata

try:
    __version__ = _metadata.version("multiring")
except _metadata.PackageNotFoundError:  # pragma: no cover - running from a source tree
    __version__ = "0.1.0+source"

from . import phase, theory
from .dataset import STATE_CONSTANT, STATE_SLIP, STATE_STICK
from .deposit import cumulative_deposit, deposit_profile, track_particles
from .numerics import Numerics
from .physical import PhysicalDrop
from .rings import ring_table
from .scene import DEFAULT_C, Scene, check_range
from .simulate import SimulationError, run_kernel, run_summary, simulate
from .sweep import sweep

__all__ = [
    "DEFAULT_C",
    "Numerics",
    "PhysicalDrop",
    "STATE_CONSTANT",
    "STATE_SLIP",
    "STATE_STICK",
    "Scene",
    "SimulationError",
    "check_range",
    "cumulative_deposit",
    "deposit_profile",
    "ring_table",
    "run_kernel",
    "run_summary",
    "phase",
    "simulate",
    "sweep",
    "theory",
    "track_particles",
]
