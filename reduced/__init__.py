"""The Wu-Man-Doi Onsager model of a drying drop with stick-slip contact-line friction.

>>> import reduced
>>> ds = reduced.simulate(reduced.Scene(theta_r=0.2))
>>> rings = reduced.ring_table(ds)
"""

from importlib import metadata as _metadata

from .dataset import STATE_CONSTANT, STATE_SLIP, STATE_STICK
from .physical import PhysicalDrop
from .rings import ring_table
from .scene import DEFAULT_C, Scene, check_range

try:
    __version__ = _metadata.version("multiring")
except _metadata.PackageNotFoundError:  # pragma: no cover - running from a source tree
    __version__ = "0.1.0+source"
