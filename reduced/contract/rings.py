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

Each rule is one compiled function (`stick_phase_bounds`, `visible_flags`, `inner_edge`,
`innermost_radius`), called by the ring table of any model (`ring_table`, through
`ring_columns`), by `reduced.run_summary` and by the compiled sweep, so that all of them
count the same rings.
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


_compiled = numba.njit(cache=True, nogil=True, error_model="numpy")


@_compiled
def visible_flags(radius_pin, radius_depin, solute, min_solute, resolution):
    """The visible-ring rule (see the module docstring), the one definition every model and sweep uses.

    Takes float64 arrays over the stick phases, outermost first. Returns the flags (int8,
    1 for a visible ring), their count and the index of the innermost visible ring (-1
    without any). The next stick phase inwards that the resolution separates from each
    (closer ones merge into it), or the centre, decides whether its band stands out; for
    non-increasing radii (a receding line) that search only moves forwards.
    """
    count = radius_pin.size
    monotone = True
    for k in range(count - 1):
        if not radius_pin[k] >= radius_pin[k + 1]:
            monotone = False
    flags = np.zeros(count, np.int8)
    visible_count = 0
    innermost = -1
    last_pin = np.inf
    j = 1
    for k in range(count):
        pin = radius_pin[k]
        bound = pin - resolution
        j = max(j, k + 1) if monotone else k + 1
        while j < count and not radius_pin[j] <= bound:
            j += 1
        inner = radius_pin[j] if j < count else 0.0
        stands_out = pin - radius_depin[k] <= 0.5 * (pin - inner)
        if solute[k] >= min_solute and stands_out and last_pin - pin >= resolution:
            flags[k] = 1
            visible_count += 1
            innermost = k
            last_pin = pin
    return flags, visible_count, innermost


@_compiled
def inner_edge(radius_pin, innermost, resolution):
    """The index of the last stick phase less than `resolution` inside the visible ring `innermost`.

    Such phases are part of that ring (`visible_flags` merges them into it), and the last of
    them is the ring's inner edge: where the line last pinned before the solid circle. For
    Eq. 20 the line's last pin is at g(theta_R), often within the resolution inside the ring
    before it, with almost no solute: at theta_R = 0.3, k_ev = 0.01 it lies 3e-5 R0 inside
    with 4e-10 of the solute; at theta_R = 0.32, k_ev = 1e-3, three micro-rings inside the
    last visible one end at g(theta_R) to 1e-10, where that ring is 5 % outside it.
    """
    ring = radius_pin[innermost]
    inner = innermost
    for k in range(innermost + 1, radius_pin.size):
        if ring - resolution < radius_pin[k] <= ring:
            inner = k
    return inner


@_compiled
def innermost_radius(radius_pin, innermost, accumulation_radius, resolution):
    """R_S from the index of the innermost visible ring (`innermost_ring`); NaN without one."""
    if innermost < 0:
        return math.nan
    if not math.isnan(accumulation_radius):
        return accumulation_radius
    return radius_pin[inner_edge(radius_pin, innermost, resolution)]


def visible_rings(radius_pin, radius_depin, solute_fraction, *, min_solute=MIN_SOLUTE, resolution=RESOLUTION):
    """Which stick phases (outermost first) are rings a person would count (`visible_flags`).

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
    flags, _, _ = visible_flags(
        _floats(radius_pin), _floats(radius_depin), _floats(solute_fraction), min_solute, resolution
    )
    return flags.astype(bool)


def _floats(values) -> np.ndarray:
    return np.ascontiguousarray(values, dtype=np.float64).ravel()


def _fraction_arg(name: str, value) -> float:
    """`check_range(name, value, 0, 1)`, without its cost for a float that is in range."""
    if type(value) is float and 0.0 <= value <= 1.0:
        return value
    return check_range(name, value, 0.0, 1.0)


def innermost_ring(radius_pin, visible, accumulation_radius=math.nan, *, resolution=RESOLUTION) -> float:
    """R_S: where the rings end and the solid circle begins (R0); NaN without a visible ring.

    The limit of an accumulation of stick-slip cycles where the run found one, else the
    inner edge of the innermost visible ring: the last pin of the line within `resolution`
    inside it (`inner_edge`), the ring itself when there is none.
    """
    flags = np.flatnonzero(np.asarray(visible, dtype=bool))
    innermost = int(flags[-1]) if flags.size else -1
    return float(innermost_radius(_floats(radius_pin), innermost, float(accumulation_radius), resolution))


def cutoff_length(C: float) -> float:
    """The molecular cut-off epsilon in units of R0 implied by C = ln(R0 / 2 epsilon) - 1."""
    return 0.5 * math.exp(-(C + 1.0))


@_compiled
def stick_phase_bounds(state):
    """First and last sample index of each contiguous run of stick samples (any numeric state array)."""
    n = state.size
    count = 0
    for i in range(n):  # a stick sample after a non-stick one (or at 0) opens a phase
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
    return first, last


def stick_phases(state: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """First and last sample index of each contiguous run of stick samples (`stick_phase_bounds`)."""
    return stick_phase_bounds(np.ascontiguousarray(state).ravel())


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
_PIN, _DEPIN, _TIME_PIN, _TIME_DEPIN, _VOLUME_PIN, _VOLUME_DEPIN, _SOLUTE, _SPACING, _CREEP = range(len(FLOAT_COLUMNS))
#: rows of the int8 block of `ring_columns`
FLAG_COLUMNS = ("visible", "below_continuum")
_VISIBLE, _BELOW_CONTINUUM = range(len(FLAG_COLUMNS))


@_compiled
def ring_columns(state, radius, time, volume, deposited, min_solute, resolution, epsilon, accumulation_radius):
    """The ring table's columns over the stick phases of a time series, in one compiled pass.

    Returns ``(floats, flags, ring_count, innermost, r_s)``: the rows of `FLOAT_COLUMNS`
    (float64) and of `FLAG_COLUMNS` (int8), the number of visible rings, the index of the
    innermost visible one (-1 without any) and R_S (`innermost_radius`).
    """
    first, last = stick_phase_bounds(state)
    count = first.size
    floats = np.empty((len(FLOAT_COLUMNS), count))
    flags = np.zeros((len(FLAG_COLUMNS), count), np.int8)
    for k in range(count):
        a = first[k]
        b = last[k]
        floats[_PIN, k] = radius[a]
        floats[_DEPIN, k] = radius[b]
        floats[_TIME_PIN, k] = time[a]
        floats[_TIME_DEPIN, k] = time[b]
        floats[_VOLUME_PIN, k] = volume[a]
        floats[_VOLUME_DEPIN, k] = volume[b]
        floats[_SOLUTE, k] = deposited[b] - deposited[a]
        floats[_CREEP, k] = (radius[a] - radius[b]) / radius[a]  # radii are positive
        floats[_SPACING, k] = radius[a] - radius[first[k + 1]] if k + 1 < count else np.nan
        if floats[_SPACING, k] < epsilon:
            flags[_BELOW_CONTINUUM, k] = 1
    visible, ring_count, innermost = visible_flags(
        floats[_PIN], floats[_DEPIN], floats[_SOLUTE], min_solute, resolution
    )
    flags[_VISIBLE] = visible
    r_s = innermost_radius(floats[_PIN], innermost, accumulation_radius, resolution)
    return floats, flags, ring_count, innermost, r_s


def _is_int8(state) -> bool:
    return type(state) is np.ndarray and state.dtype == _INT8 and state.ndim == 1


def _is_float64(values) -> bool:
    return type(values) is np.ndarray and values.dtype == _FLOAT64 and values.ndim == 1


_INT8 = np.dtype(np.int8)
_FLOAT64 = np.dtype(np.float64)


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
    state, *values = samples
    state = state if _is_int8(state) else np.asarray(state, dtype=np.int8)
    values = [v if _is_float64(v) else _floats(v) for v in values]
    accumulation_radius = float(source.get("accumulation_radius", math.nan))
    floats, flags, ring_count, _, r_s = ring_columns(state, *values, *limits, epsilon, accumulation_radius)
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
