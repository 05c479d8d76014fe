"""The public contract shared by every model of the project.

What a model promises, and what the sweeps, the comparisons and the command line rely on:

- `Scene`: the dimensionless physics of a drop (the paper's parameters), validated;
- `FrictionLaw`: the contact-line friction in each state, one registered object per law
  (`friction_law` by name);
- `schema`: the names and units of the result variables, the contact-line state codes and
  the provenance attributes every result starts with;
- `Outcome`: how a run ended, one vocabulary with a sentence per member;
- `ring_table`: one entry per stick phase of any model's time series, and which of them
  are visible rings (`visible_rings`);
- `profile_from_cumulative`: the annulus-mean deposit profile from any model's F(r);
- `check_range` and its siblings: the one wording of every bad-input error;
- `make_dataset`, `make_dataarray`: the result builders (a checked fast path);
- `write_netcdf`: a result written as a netCDF file, as ``to_netcdf`` writes it but faster.

It imports nothing else of the project: the reduced model, the thin film and the
application layer all build on it.
"""

from .attrs import dataclass_attrs, netcdf_safe
from .build import make_dataarray, make_dataset
from .friction import FrictionLaw, friction_law, friction_laws
from .netcdf import write_netcdf
from .outcome import Outcome, outcome_attrs, succeeded
from .profile import profile_from_cumulative
from .rings import MIN_SOLUTE, RESOLUTION, cutoff_length, innermost_ring, ring_table, stick_phases, visible_rings
from .scene import DEFAULT_C, FRICTION_RULES, Scene
from .schema import (
    STATE_ATTRS,
    STATE_CONSTANT,
    STATE_NAMES,
    STATE_SLIP,
    STATE_STICK,
    TIME_SERIES,
    UNITS_NOTE,
    at_time,
    c_source,
    package_version,
    provenance_attrs,
    series_attrs,
)
from .validation import check_choice, check_integer, check_radii, check_range

__all__ = [
    "DEFAULT_C",
    "FRICTION_RULES",
    "MIN_SOLUTE",
    "RESOLUTION",
    "STATE_ATTRS",
    "STATE_CONSTANT",
    "STATE_NAMES",
    "STATE_SLIP",
    "STATE_STICK",
    "TIME_SERIES",
    "UNITS_NOTE",
    "FrictionLaw",
    "Outcome",
    "Scene",
    "at_time",
    "c_source",
    "cutoff_length",
    "check_choice",
    "check_integer",
    "check_radii",
    "check_range",
    "dataclass_attrs",
    "friction_law",
    "friction_laws",
    "innermost_ring",
    "make_dataarray",
    "make_dataset",
    "netcdf_safe",
    "outcome_attrs",
    "package_version",
    "profile_from_cumulative",
    "provenance_attrs",
    "ring_table",
    "series_attrs",
    "stick_phases",
    "succeeded",
    "visible_rings",
    "write_netcdf",
]
