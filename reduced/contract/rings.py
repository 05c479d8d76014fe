"""The ring table: one entry per stick phase of a time series, of any model.

Every stick phase is a row; the rings a person would count are the *visible* ones
(`visible_rings`): a stick phase that carries at least `MIN_SOLUTE` of the solute, lies at
least `RESOLUTION` inside the previous visible ring, and is a band narrower than half its
distance to the next stick phase inwards (or to the centre), so that it stands out as a
ring, not as a smear. ``ring_count`` counts the visible rings; ``stick_phase_count`` every
stick phase.

The defaults fit an optical micrograph of a millimetre drop: `RESOLUTION` = 2e-3 R0 is
2 um, what a 10x objective resolves; `MIN_SOLUTE` = 1e-5 of the solute is, for a 1 mm drop
of 1 % solids (0.3 uL), 30 um^3 of solid: at r = 0.04 mm a line about 0.3 um wide and high,
at the limit of what such a micrograph shows. Accumulation micro-rings (closer than the
resolution), a stick phase with almost no solute, and a line that creeps across the drop
while "stuck" are therefore not counted.
"""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

from .build import make_dataset
from .schema import STATE_STICK
from .validation import check_range

#: smallest solute fraction of a visible ring (see the module docstring)
MIN_SOLUTE = 1e-5
#: smallest distance between visible rings, in R0 (2 um for a 1 mm drop)
RESOLUTION = 2e-3


def visible_rings(radius_pin, radius_depin, solute_fraction, *, min_solute=MIN_SOLUTE, resolution=RESOLUTION):
    """Which stick phases (outermost first) are rings a person would count.

    Parameters
    ----------
    radius_pin, radius_depin : array
        Radii (R0) where each stick phase began and ended.
    solute_fraction : array
        Solute deposited during each stick phase (fraction of the initial mass).
    min_solute : float
        Smallest solute fraction of a visible ring.
    resolution : float
        Smallest distance (R0) between the pinning radii of two visible rings; a stick
        phase closer to the previous visible ring merges into it.

    Returns
    -------
    numpy.ndarray of bool, one per stick phase.
    """
    min_solute = check_range("min_solute", min_solute, 0.0, 1.0)
    resolution = check_range("resolution", resolution, 0.0, 1.0)
    radius_pin = np.asarray(radius_pin, dtype=float)
    band = radius_pin - np.asarray(radius_depin, dtype=float)
    # the next stick phase inwards that the resolution separates from this one (closer ones
    # merge into it), or the centre
    inner = np.zeros(radius_pin.size)
    for i in range(radius_pin.size):
        apart = np.flatnonzero(radius_pin[i + 1 :] <= radius_pin[i] - resolution)
        inner[i] = radius_pin[i + 1 + apart[0]] if apart.size else 0.0
    stands_out = band <= 0.5 * (radius_pin - inner)
    visible = np.zeros(radius_pin.size, dtype=bool)
    last = math.inf
    for i in range(radius_pin.size):
        if solute_fraction[i] >= min_solute and stands_out[i] and last - radius_pin[i] >= resolution:
            visible[i] = True
            last = radius_pin[i]
    return visible


def innermost_ring(radius_pin, visible, accumulation_radius=math.nan) -> float:
    """R_S: where the rings end and the solid circle begins (R0); NaN without a visible ring.

    The limit of an accumulation of stick-slip cycles where the run found one, else the
    pinning radius of the innermost visible ring.
    """
    if not np.any(visible):
        return math.nan
    if not math.isnan(accumulation_radius):
        return float(accumulation_radius)
    return float(np.asarray(radius_pin)[np.flatnonzero(visible)[-1]])


def cutoff_length(C: float) -> float:
    """The molecular cut-off epsilon in units of R0 implied by C = ln(R0 / 2 epsilon) - 1."""
    return 0.5 * math.exp(-(C + 1.0))


def stick_phases(state: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """First and last sample index of each contiguous run of stick samples."""
    stick = np.asarray(state) == STATE_STICK
    padded = np.zeros(stick.size + 2, dtype=bool)
    padded[1:-1] = stick
    changes = np.flatnonzero(padded[1:] != padded[:-1])  # alternately a run's start and end + 1
    return changes[0::2], changes[1::2] - 1


_NEEDED = ("state", "contact_radius", "time", "volume", "deposited_fraction")


def ring_table(ds: xr.Dataset, *, min_solute: float = MIN_SOLUTE, resolution: float = RESOLUTION) -> xr.Dataset:
    """One entry per stick phase: where and when the line pinned and depinned.

    Works on the time series of any model that has the shared variables ``state``,
    ``contact_radius``, ``volume``, ``deposited_fraction`` and the coordinate ``time``.

    Returns a Dataset over ``ring`` (index 0 is the outermost ring) with ``radius_pin``, ``radius_depin``,
    ``time_pin``, ``time_depin``, ``volume_pin``, ``volume_depin``, ``solute_fraction`` (the
    solute deposited during the stick phase, fraction of the initial mass) and ``spacing``
    (Delta L = radius_pin of this ring minus that of the next one, NaN for the innermost);
    ``creep`` (how far the line moved while stuck, relative to radius_pin), ``visible``
    (a ring a person would count: see `visible_rings` and the module docstring for
    `min_solute` and `resolution`) and ``below_continuum`` (a spacing below the molecular
    cut-off length, which the continuum model cannot resolve); and the scalars
    ``innermost_ring_radius`` (R_S, see `innermost_ring`), ``ring_count`` (visible rings)
    and ``stick_phase_count``.
    """
    if not isinstance(ds, xr.Dataset):
        raise TypeError(f"ds must be a model's time series (an xarray.Dataset), got {type(ds).__name__}")
    missing = [name for name in _NEEDED if name not in ds.variables]
    if missing:
        raise ValueError(f"ds must be a model's time series with {', '.join(_NEEDED)}; it lacks {', '.join(missing)}")
    var = ds.variables  # plain Variables: no DataArray is built per access
    first, last = stick_phases(var["state"].values)
    radius = var["contact_radius"].values
    time = var["time"].values
    volume = var["volume"].values
    deposited = var["deposited_fraction"].values
    radius_pin = radius[first]
    radius_depin = radius[last]
    solute = deposited[last] - deposited[first]
    spacing = np.full(radius_pin.shape, np.nan)
    spacing[:-1] = radius_pin[:-1] - radius_pin[1:]
    visible = visible_rings(radius_pin, radius_depin, solute, min_solute=min_solute, resolution=resolution)
    r_s = innermost_ring(radius_pin, visible, float(ds.attrs.get("accumulation_radius", math.nan)))
    epsilon = cutoff_length(float(ds.attrs["scene_C"])) if "scene_C" in ds.attrs else math.nan
    creep = (radius_pin - radius_depin) / radius_pin  # radii are positive: no division by zero

    def ring_var(values, units, long_name):
        return (("ring",), values, {"units": units, "long_name": long_name})

    data_vars = {
        "radius_pin": ring_var(radius_pin, "R0", "contact radius when the line pins"),
        "radius_depin": ring_var(radius_depin, "R0", "contact radius when the line depins"),
        "time_pin": ring_var(time[first], "tau_ev", "time of pinning"),
        "time_depin": ring_var(time[last], "tau_ev", "time of depinning"),
        "volume_pin": ring_var(volume[first], "V0", "drop volume at pinning"),
        "volume_depin": ring_var(volume[last], "V0", "drop volume at depinning"),
        "solute_fraction": ring_var(deposited[last] - deposited[first], "1", "solute deposited during the stick phase"),
        "spacing": ring_var(spacing, "R0", "inter-ring spacing Delta L to the next stick phase inwards"),
        "creep": ring_var(creep, "1", "(radius_pin - radius_depin) / radius_pin: how far the stuck line crept"),
        "visible": ring_var(visible.astype(np.int8), "1", "1 if a person would count this ring (see attrs)"),
        "below_continuum": ring_var(
            (spacing < epsilon).astype(np.int8), "1", "1 if the spacing is below the molecular cut-off length"
        ),
        "innermost_ring_radius": (
            (),
            r_s,
            {"units": "R0", "long_name": "innermost ring radius R_S (solid circle inside); NaN without rings"},
        ),
        "ring_count": ((), int(visible.sum()), {"units": "1", "long_name": "number of visible rings"}),
        "stick_phase_count": ((), first.size, {"units": "1", "long_name": "number of stick phases"}),
    }
    attrs = {
        **ds.attrs,
        "ring_min_solute": min_solute,
        "ring_resolution_R0": resolution,
        "cutoff_length_R0": epsilon,
        "innermost_ring_below_continuum": int(r_s < epsilon),
        "innermost_ring_below_resolution": int(r_s < resolution),
    }
    return make_dataset(data_vars, {}, attrs)
