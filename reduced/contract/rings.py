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

The table's columns are defined by `ring_columns_reference` (numpy and Python, any value
types); `ring_columns` computes the same values in one compiled pass over the samples, and
`ring_table` takes it for what the models store (int8 states, float64 values).
"""

from __future__ import annotations

import math

import numba
import numpy as np
import xarray as xr

from .build import dataset_values, make_dataset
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
    min_solute = _fraction_arg("min_solute", min_solute)
    resolution = _fraction_arg("resolution", resolution)
    radius_pin = np.asarray(radius_pin, dtype=float)
    bands = (radius_pin - np.asarray(radius_depin, dtype=float)).tolist()
    solute = np.asarray(solute_fraction).tolist()
    return np.array(_visible(radius_pin.tolist(), bands, solute, min_solute, resolution), dtype=bool)


def _visible(pins: list, bands: list, solute: list, min_solute: float, resolution: float) -> list:
    """`visible_rings` on Python floats: both loops are sequential and short, where numpy's per-call cost dominates."""
    # the next stick phase inwards that the resolution separates from this one (closer ones
    # merge into it), or the centre
    inner = _next_apart(pins, resolution)
    visible = [False] * len(pins)
    last = math.inf
    for i, pin in enumerate(pins):
        stands_out = bands[i] <= 0.5 * (pin - inner[i])
        if solute[i] >= min_solute and stands_out and last - pin >= resolution:
            visible[i] = True
            last = pin
    return visible


def _fraction_arg(name: str, value) -> float:
    """`check_range(name, value, 0, 1)`, without its cost for a float that is in range."""
    if type(value) is float and 0.0 <= value <= 1.0:
        return value
    return check_range(name, value, 0.0, 1.0)


def _next_apart(pins: list, resolution: float) -> list:
    """For each pinning radius, the first later one at least `resolution` inside it (else 0)."""
    n = len(pins)
    if all(a >= b for a, b in zip(pins, pins[1:])):
        # non-increasing radii (a receding line): the bound pins[i] - resolution falls with
        # i, so the first radius below it moves only forwards
        inner = [0.0] * n
        j = 1
        for i, pin in enumerate(pins):
            bound = pin - resolution
            j = max(j, i + 1)
            while j < n and not pins[j] <= bound:
                j += 1
            if j < n:
                inner[i] = pins[j]
        return inner
    radius_pin = np.array(pins)
    inner = []
    for i in range(n):
        apart = np.flatnonzero(radius_pin[i + 1 :] <= radius_pin[i] - resolution)
        inner.append(float(radius_pin[i + 1 + apart[0]]) if apart.size else 0.0)
    return inner


def innermost_ring(radius_pin, visible, accumulation_radius=math.nan, *, resolution=RESOLUTION) -> float:
    """R_S: where the rings end and the solid circle begins (R0); NaN without a visible ring.

    The limit of an accumulation of stick-slip cycles where the run found one, else the
    inner edge of the innermost visible ring: the last pin of the line within `resolution`
    inside it (`merged_inner`), the ring itself when there is none.
    """
    flags = visible if isinstance(visible, list) else np.asarray(visible).tolist()
    if not any(flags):
        return math.nan
    if not math.isnan(accumulation_radius):
        return float(accumulation_radius)
    innermost = len(flags) - 1 - [bool(f) for f in reversed(flags)].index(True)
    return float(radius_pin[merged_inner(radius_pin, innermost, resolution)])


def merged_inner(radius_pin, innermost: int, resolution: float) -> int:
    """The index of the last stick phase less than `resolution` inside the visible ring `innermost`.

    Such phases are part of that ring (`visible_rings` merges them into it), and the last of
    them is the ring's inner edge: where the line last pinned before the solid circle. For
    Eq. 20 the line's last pin is at g(theta_R), often within the resolution inside the ring
    before it, with almost no solute: at theta_R = 0.3, k_ev = 0.01 it lies 3e-5 R0 inside
    with 4e-10 of the solute; at theta_R = 0.32, k_ev = 1e-3, three micro-rings inside the
    last visible one end at g(theta_R) to 1e-10, where that ring is 5 % outside it.
    """
    ring = radius_pin[innermost]
    inner = innermost
    for k in range(innermost + 1, len(radius_pin)):
        if ring - resolution < radius_pin[k] <= ring:
            inner = k
    return inner


def cutoff_length(C: float) -> float:
    """The molecular cut-off epsilon in units of R0 implied by C = ln(R0 / 2 epsilon) - 1."""
    return 0.5 * math.exp(-(C + 1.0))


def stick_phases(state: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """First and last sample index of each contiguous run of stick samples."""
    state = np.asarray(state)
    padded = np.zeros(state.size + 2, dtype=bool)
    np.equal(state.ravel(), STATE_STICK, out=padded[1:-1])
    changes = (padded[1:] != padded[:-1]).nonzero()[0]  # alternately a run's start and end + 1
    return changes[0::2], changes[1::2] - 1


_NEEDED = ("state", "contact_radius", "time", "volume", "deposited_fraction")
#: rows of the float block of `ring_columns`, in the ring table's order
FLOAT_COLUMNS = (
    "radius_pin",
    "radius_depin",
    "time_pin",
    "time_depin",
    "volume_pin",
    "volume_depin",
    "solute_fraction",
    "spacing",
    "creep",
)
#: rows of the int8 block of `ring_columns`
FLAG_COLUMNS = ("visible", "below_continuum")


def ring_columns_reference(state, radius, time, volume, deposited, min_solute, resolution, epsilon):
    """The ring table's columns by their definitions, in numpy and Python: the reference of `ring_columns`.

    Returns ``(floats, flags, ring_count, innermost)``: the arrays of `FLOAT_COLUMNS` (of the
    samples' types) and of `FLAG_COLUMNS` (int8) over the stick phases, the number of visible
    rings and the index of the innermost visible one (-1 without any).
    """
    first, last = stick_phases(state)
    radius_pin = radius[first]
    radius_depin = radius[last]
    solute = deposited[last] - deposited[first]
    band = radius_pin - radius_depin
    spacing = np.empty(radius_pin.shape)
    spacing[:-1] = radius_pin[:-1] - radius_pin[1:]
    spacing[-1:] = np.nan
    visible = _visible(radius_pin.tolist(), band.tolist(), solute.tolist(), min_solute, resolution)
    creep = band / radius_pin  # radii are positive: no division by zero
    floats = [radius_pin, radius_depin, time[first], time[last], volume[first], volume[last], solute, spacing, creep]
    flags = [np.array(visible, dtype=np.int8), (spacing < epsilon).astype(np.int8)]
    innermost = len(visible) - 1 - visible[::-1].index(True) if any(visible) else -1
    return floats, flags, sum(visible), innermost


@numba.njit(cache=True, nogil=True, error_model="numpy")
def ring_columns(state, radius, time, volume, deposited, min_solute, resolution, epsilon):
    """`ring_columns_reference` in one compiled pass over the samples (the same operations, so the same values)."""
    n = state.size
    count = 0
    for i in range(n):  # stick phases: a stick sample after a non-stick one (or at 0) opens one
        if state[i] == STATE_STICK and (i == 0 or state[i - 1] != STATE_STICK):
            count += 1
    first = np.empty(count, np.int64)
    last = np.empty(count, np.int64)
    k = 0
    for i in range(n):
        if state[i] == STATE_STICK:
            if i == 0 or state[i - 1] != STATE_STICK:
                first[k] = i
            if i == n - 1 or state[i + 1] != STATE_STICK:
                last[k] = i
                k += 1
    floats = np.empty((9, count))
    flags = np.zeros((2, count), np.int8)
    for k in range(count):
        a = first[k]
        b = last[k]
        pin = radius[a]
        floats[0, k] = pin
        floats[1, k] = radius[b]
        floats[2, k] = time[a]
        floats[3, k] = time[b]
        floats[4, k] = volume[a]
        floats[5, k] = volume[b]
        floats[6, k] = deposited[b] - deposited[a]
        floats[8, k] = (pin - radius[b]) / pin
    monotone = True
    for k in range(count):
        if k + 1 < count:
            spacing = floats[0, k] - floats[0, k + 1]
            if not floats[0, k] >= floats[0, k + 1]:
                monotone = False
        else:
            spacing = np.nan
        floats[7, k] = spacing
        if spacing < epsilon:
            flags[1, k] = 1
    # `_visible`: the next stick phase inwards that the resolution separates from each
    # (`_next_apart`), then one walk outside in
    visible_count = 0
    innermost = -1
    last_pin = np.inf
    j = 1
    for k in range(count):
        pin = floats[0, k]
        bound = pin - resolution
        if monotone:
            j = max(j, k + 1)
        else:
            j = k + 1
        while j < count and not floats[0, j] <= bound:
            j += 1
        inner = floats[0, j] if j < count else 0.0
        band = pin - floats[1, k]
        stands_out = band <= 0.5 * (pin - inner)
        if floats[6, k] >= min_solute and stands_out and last_pin - pin >= resolution:
            flags[0, k] = 1
            visible_count += 1
            innermost = k
            last_pin = pin
    return floats, flags, visible_count, innermost


def _fast_columns(state, radius, time, volume, deposited) -> bool:
    """Whether `ring_columns` takes these samples: what the models store (int8 states, float64 values)."""
    f64 = _FLOAT64
    return (
        type(state) is np.ndarray
        and state.dtype == _INT8
        and state.ndim == 1
        and type(radius) is type(time) is type(volume) is type(deposited) is np.ndarray
        and radius.dtype == f64
        and time.dtype == f64
        and volume.dtype == f64
        and deposited.dtype == f64
        and radius.shape == time.shape == volume.shape == deposited.shape == state.shape
    )


_FLOAT64 = np.dtype(np.float64)
_INT8 = np.dtype(np.int8)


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
    try:
        samples = dataset_values(ds, _NEEDED)
    except KeyError:
        missing = [name for name in _NEEDED if name not in ds.variables]
        raise ValueError(
            f"ds must be a model's time series with {', '.join(_NEEDED)}; it lacks {', '.join(missing)}"
        ) from None
    source = ds.attrs
    epsilon = cutoff_length(float(source["scene_C"])) if "scene_C" in source else math.nan
    limits = _fraction_arg("min_solute", min_solute), _fraction_arg("resolution", resolution)
    columns = ring_columns if _fast_columns(*samples) else ring_columns_reference
    floats, flags, ring_count, innermost = columns(*samples, *limits, epsilon)
    accumulation_radius = float(source.get("accumulation_radius", math.nan))
    if innermost < 0:  # `innermost_ring`
        r_s = math.nan
    elif not math.isnan(accumulation_radius):
        r_s = accumulation_radius
    else:
        r_s = float(floats[0][merged_inner(floats[0], innermost, limits[1])])
    ring = _RING
    a = _RING_ATTRS
    radius_pin, radius_depin, time_pin, time_depin, volume_pin, volume_depin, solute, spacing, creep = floats
    visible, below_continuum = flags
    data_vars = {
        "radius_pin": (ring, radius_pin, a["radius_pin"]),
        "radius_depin": (ring, radius_depin, a["radius_depin"]),
        "time_pin": (ring, time_pin, a["time_pin"]),
        "time_depin": (ring, time_depin, a["time_depin"]),
        "volume_pin": (ring, volume_pin, a["volume_pin"]),
        "volume_depin": (ring, volume_depin, a["volume_depin"]),
        "solute_fraction": (ring, solute, a["solute_fraction"]),
        "spacing": (ring, spacing, a["spacing"]),
        "creep": (ring, creep, a["creep"]),
        "visible": (ring, visible, a["visible"]),
        "below_continuum": (ring, below_continuum, a["below_continuum"]),
        "innermost_ring_radius": ((), r_s, a["innermost_ring_radius"]),
        "ring_count": ((), int(ring_count), a["ring_count"]),
        "stick_phase_count": ((), len(radius_pin), a["stick_phase_count"]),
    }
    attrs = source.copy()
    attrs["ring_min_solute"] = min_solute
    attrs["ring_resolution_R0"] = resolution
    attrs["cutoff_length_R0"] = epsilon
    attrs["innermost_ring_below_continuum"] = int(r_s < epsilon)
    attrs["innermost_ring_below_resolution"] = int(r_s < resolution)
    return make_dataset(data_vars, {}, attrs)


_RING = ("ring",)
#: units and long names of the ring table's variables (each Variable copies its own)
_RING_ATTRS = {
    name: {"units": units, "long_name": long_name}
    for name, units, long_name in (
        ("radius_pin", "R0", "contact radius when the line pins"),
        ("radius_depin", "R0", "contact radius when the line depins"),
        ("time_pin", "tau_ev", "time of pinning"),
        ("time_depin", "tau_ev", "time of depinning"),
        ("volume_pin", "V0", "drop volume at pinning"),
        ("volume_depin", "V0", "drop volume at depinning"),
        ("solute_fraction", "1", "solute deposited during the stick phase"),
        ("spacing", "R0", "inter-ring spacing Delta L to the next stick phase inwards"),
        ("creep", "1", "(radius_pin - radius_depin) / radius_pin: how far the stuck line crept"),
        ("visible", "1", "1 if a person would count this ring (see attrs)"),
        ("below_continuum", "1", "1 if the spacing is below the molecular cut-off length"),
        ("innermost_ring_radius", "R0", "innermost ring radius R_S (solid circle inside); NaN without rings"),
        ("ring_count", "1", "number of visible rings"),
        ("stick_phase_count", "1", "number of stick phases"),
    )
}
