"""What every model's result holds: variable names and units, state codes, provenance.

Every model returns a time series over the dimension ``t`` with the variables of
`TIME_SERIES` (and ``state``, coded by `STATE_SLIP`, `STATE_STICK`, `STATE_CONSTANT`), so
that comparing two models is a subtraction. At each stick/slip switch the series holds two
samples at the same time: the last of the old state and the first of the new one, so
``time`` is not an index and ``ds.sel(time=...)`` does not work: select by position
(``ds.isel(t=...)``) or by time with `at_time` (``reduced.at_time(ds, 1.0)``).

The attributes of every result start with `provenance_attrs`: the model, the package
versions, the scene (``scene_*``) and where its C came from (``C_source``); each model adds
its settings under its own prefixes and the outcome (`reduced.contract.outcome_attrs`).
"""

from __future__ import annotations

import functools
import platform
from importlib import metadata

import numpy as np

from .friction import STATE_CONSTANT, STATE_SLIP, STATE_STICK
from .scene import DEFAULT_C

STATE_NAMES = {STATE_SLIP: "slip", STATE_STICK: "stick", STATE_CONSTANT: "constant friction"}
STATE_ATTRS = {
    "long_name": "contact-line state",
    "units": "1",
    "flag_values": np.array([STATE_SLIP, STATE_STICK, STATE_CONSTANT], dtype=np.int8),
    "flag_meanings": "slip stick constant_friction",
}

#: units and long names of the time-series variables shared by all models
TIME_SERIES = {
    "time": ("tau_ev", "time in units of tau_ev = V0/|dV/dt(0)|"),
    "contact_radius": ("R0", "contact-line radius R/R0"),
    "contact_angle": ("rad", "contact angle theta"),
    "volume": ("V0", "drop volume V/V0"),
    "height": ("R0", "height at the centre H/R0"),
    "deposited_fraction": ("1", "solute deposited on the substrate, fraction of the initial mass"),
}

UNITS_NOTE = "lengths in R0, volumes in V0, times in tau_ev = V0/|dV/dt(0)|"
C_ASSUMED = "assumed default (the paper gives no value)"
C_GIVEN = "given"


def at_time(ds, time: float):
    """The sample of a time series at or just before `time` (tau_ev); at a switch, the new state's.

    ``ds.sel(time=..., method="nearest")`` fails on the duplicated switch times; this picks
    by position: the last sample whose time is <= `time` (the first sample before t = 0).
    """
    times = np.asarray(ds["time"].values)
    if not np.isfinite(time):
        raise ValueError(f"time={time!r} must be finite (in units of tau_ev)")
    index = max(int(np.searchsorted(times, time, side="right")) - 1, 0)
    return ds.isel(t=index)


def series_attrs(name: str) -> dict:
    """The units and long name of a shared time-series variable."""
    units, long_name = TIME_SERIES[name]
    return {"units": units, "long_name": long_name}


def c_source(scene) -> str:
    """Whether the scene's C is the assumed default or was given."""
    return C_ASSUMED if scene.C == DEFAULT_C else C_GIVEN


@functools.cache
def package_version(name: str = "multiring") -> str:
    """The installed version of a distribution ("0.1.0+source" for this one run from a tree)."""
    try:
        return metadata.version(name)
    except metadata.PackageNotFoundError:
        return "0.1.0+source" if name == "multiring" else "not installed"


@functools.cache
def versions(packages: tuple[str, ...]) -> str:
    """``python=... numpy=... ...``: the versions a result was computed with, as one string."""
    parts = [f"python={platform.python_version()}"]
    parts += [f"{name}={package_version(name)}" for name in packages]
    return " ".join(parts)


def provenance_attrs(model: str, title: str, scene, packages: tuple[str, ...]) -> dict:
    """The attributes every result starts with: model, versions, scene, C's source, units."""
    return {
        "model": model,
        "title": title,
        "multiring_version": package_version("multiring"),
        "versions": versions(packages),
        **scene.as_attrs(),
        "C_source": c_source(scene),
        "units": UNITS_NOTE,
    }
