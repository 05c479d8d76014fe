"""The ring table: one entry per stick phase of a time series, of any model."""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

from .build import make_dataset
from .schema import STATE_STICK


def stick_phases(state: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """First and last sample index of each contiguous run of stick samples."""
    stick = np.asarray(state) == STATE_STICK
    padded = np.zeros(stick.size + 2, dtype=bool)
    padded[1:-1] = stick
    changes = np.flatnonzero(padded[1:] != padded[:-1])  # alternately a run's start and end + 1
    return changes[0::2], changes[1::2] - 1


_NEEDED = ("state", "contact_radius", "time", "volume", "deposited_fraction")


def ring_table(ds: xr.Dataset) -> xr.Dataset:
    """One entry per stick phase: where and when the line pinned and depinned.

    Works on the time series of any model that has the shared variables ``state``,
    ``contact_radius``, ``volume``, ``deposited_fraction`` and the coordinate ``time``.

    Returns a Dataset over ``ring`` (index 0 is the outermost ring) with ``radius_pin``, ``radius_depin``,
    ``time_pin``, ``time_depin``, ``volume_pin``, ``volume_depin``, ``solute_fraction`` (the
    solute deposited during the stick phase, fraction of the initial mass) and ``spacing``
    (Delta L = radius_pin of this ring minus that of the next one, NaN for the innermost);
    and the scalars ``innermost_ring_radius`` (R_S, where the rings end and the solid circle
    begins: the limit of an accumulation of switching events when the run found one, else
    the innermost ring's pinning radius) and ``ring_count``.
    """
    if not isinstance(ds, xr.Dataset) or any(name not in ds.variables for name in _NEEDED):
        raise ValueError(
            f"ds must be a model's time series (an xarray.Dataset with {', '.join(_NEEDED)}), got {type(ds).__name__}"
        )
    var = ds.variables  # plain Variables: no DataArray is built per access
    first, last = stick_phases(var["state"].values)
    radius = var["contact_radius"].values
    time = var["time"].values
    volume = var["volume"].values
    deposited = var["deposited_fraction"].values
    radius_pin = radius[first]
    spacing = np.full(radius_pin.shape, np.nan)
    spacing[:-1] = radius_pin[:-1] - radius_pin[1:]

    r_s = float(ds.attrs.get("accumulation_radius", math.nan))
    if math.isnan(r_s) and first.size:
        r_s = float(radius_pin[-1])

    def ring_var(values, units, long_name):
        return (("ring",), values, {"units": units, "long_name": long_name})

    data_vars = {
        "radius_pin": ring_var(radius_pin, "R0", "contact radius when the line pins"),
        "radius_depin": ring_var(radius[last], "R0", "contact radius when the line depins"),
        "time_pin": ring_var(time[first], "tau_ev", "time of pinning"),
        "time_depin": ring_var(time[last], "tau_ev", "time of depinning"),
        "volume_pin": ring_var(volume[first], "V0", "drop volume at pinning"),
        "volume_depin": ring_var(volume[last], "V0", "drop volume at depinning"),
        "solute_fraction": ring_var(deposited[last] - deposited[first], "1", "solute deposited during the stick phase"),
        "spacing": ring_var(spacing, "R0", "inter-ring spacing Delta L to the next ring inwards"),
        "innermost_ring_radius": (
            (),
            r_s,
            {"units": "R0", "long_name": "innermost ring radius R_S (solid circle inside)"},
        ),
        "ring_count": ((), first.size, {"units": "1", "long_name": "number of stick phases"}),
    }
    return make_dataset(data_vars, {}, dict(ds.attrs))
