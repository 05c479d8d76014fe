"""The model protocol: what a model is, and what each checked quantity reads from its result.

A model is a callable ``model(scene) -> xarray.Dataset`` that takes a `reduced.Scene` and
returns a time series in the project's result schema (`reduced.contract.schema`): the
dimension ``t``, the coordinate ``time`` and the variables of
`reduced.contract.TIME_SERIES` with their units, plus ``state`` coded as
`reduced.contract.STATE_NAMES`. At a stick/slip switch the series holds two samples at the
same time (the last of the old state, the first of the new one), as the ring table reads
them. A model may take a keyword ``resolution`` (a refinement factor: 1 is its default,
2 twice as fine) for convergence studies; it must accept ``resolution=1``.

`QUANTITIES` says, for each quantity a case checks, what it is and which variables it
needs (``multiring verify --list`` prints them); a result that lacks them gives "not
provided" for that quantity, not a failure. The ring quantities are read through
`reduced.contract.ring_table`, so every model's rings are counted by the same rule
(`reduced.contract.visible_rings`); of the attributes it reads ``scene_C`` (the cut-off
length, from `reduced.contract.provenance_attrs`) and, if the model found one, the limit
``accumulation_radius`` of an accumulation of stick-slip cycles. F(r) reads a model's own
deposit (``deposit`` on bins ``r_deposit``, as the thin film gives it) where it has one.

A model may say which class of models it belongs to with an attribute ``model_class``
(``"cap"``: a spherical-cap model of the paper's Eqs. 2, 3, 9 and 10, the default;
``"film"``: a lubrication model that resolves the profile h(r, t)). A case holds
references for the classes it applies to.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import xarray as xr

import thinfilm
from reduced.contract import STATE_NAMES, TIME_SERIES, ring_table

MODEL_CLASSES = {
    "cap": "spherical-cap models of the paper's Eqs. 2, 3, 9 and 10 (R(t), theta(t), V(t))",
    "film": "lubrication models that resolve the film profile h(r, t)",
}

#: variables the ring table reads (`reduced.contract.ring_table`)
RING_VARIABLES = ("time", "state", "contact_radius", "volume", "deposited_fraction")
#: the volume (V0) at which the end time is read: every model of a drying drop reaches it
END_VOLUME = 0.01


@dataclasses.dataclass(frozen=True)
class Quantity:
    """A checked quantity: its meaning, unit, the variables it needs and how it is read."""

    name: str
    description: str
    units: str
    needs: tuple[str, ...]
    read: object  # (ds, **params) -> float | numpy.ndarray

    def missing(self, ds: xr.Dataset) -> list[str]:
        """The variables this quantity needs that `ds` lacks."""
        return [name for name in self.needs if name not in ds.variables]


def _visible_pins(ds) -> np.ndarray:
    rings = ring_table(ds)
    return rings["radius_pin"].values[rings["visible"].values == 1]


def ring_radii(ds, count: int) -> np.ndarray:
    """The pinning radii of the first `count` visible rings, outermost first (R0)."""
    pins = _visible_pins(ds)
    if pins.size < count:
        raise QuantityError(f"the run has {pins.size} visible rings, the case checks the first {count}")
    return pins[:count]


def ring_count(ds) -> float:
    """The number of visible rings."""
    return float(ring_table(ds)["ring_count"].values)


def ring_spacing(ds) -> float:
    """Delta L of the outermost ring: its pinning radius minus that of the next visible ring (R0)."""
    pins = _visible_pins(ds)
    if pins.size < 2:
        raise QuantityError(f"the run has {pins.size} visible rings; Delta L needs two")
    return float(pins[0] - pins[1])


def innermost_ring_radius(ds) -> float:
    """R_S, where the rings end and the solid circle begins (R0)."""
    value = float(ring_table(ds)["innermost_ring_radius"].values)
    if not math.isfinite(value):
        raise QuantityError("the run has no visible ring, so no R_S")
    return value


def first_depinning_radius(ds) -> float:
    """Where the line first depins (R0): radius_depin of the first stick phase; below R0 if it crept."""
    depins = ring_table(ds)["radius_depin"].values
    if depins.size == 0:
        raise QuantityError("the run has no stick phase")
    return float(depins[0])


def _by_volume(ds, name: str, volume: float) -> float:
    """A variable at a volume, linear in V between the samples that bracket it."""
    v = ds["volume"].values
    if not (v.min() <= volume <= v.max()):
        raise QuantityError(f"the run's volume spans [{v.min():.3g}, {v.max():.3g}], not V = {volume:g}")
    # V falls monotonically; the first sample at or below `volume` and the one before it
    k = max(int(np.argmax(v <= volume)), 1)
    w = (v[k - 1] - volume) / (v[k - 1] - v[k]) if v[k - 1] != v[k] else 1.0
    values = ds[name].values
    return float(values[k - 1] + w * (values[k] - values[k - 1]))


def angle_at_volume(ds, volume: float) -> float:
    """theta at the volume V (rad), linear in V between samples."""
    return _by_volume(ds, "contact_angle", volume)


def end_time(ds) -> float:
    """The time (tau_ev) at which the volume falls to `END_VOLUME`, linear in V between samples."""
    return _by_volume(ds, "time", END_VOLUME)


def cumulative_deposit(ds, radii) -> np.ndarray:
    """F(r): the fraction of the solute deposited inside each radius at the end of drying.

    From the model's own deposit (a density ``deposit`` on substrate bins ``r_deposit``, as
    the thin film gives it) where it has one; else from its time series by the paper's
    deposition rule (Eq. 12): the solute laid down inside r is what is deposited after the
    line first reaches r, ``1 - deposited_fraction`` there, linear between samples. The
    second way is only as accurate as the sampling of the line's slips.
    """
    radii = np.asarray(radii, dtype=float)
    if "deposit" in ds.variables and "r_deposit" in ds.variables:
        return thinfilm.cumulative_deposit(ds, radii)
    radius, deposited = ds["contact_radius"].values, ds["deposited_fraction"].values
    out = np.empty(radii.size)
    for i, r in enumerate(radii):
        reached = np.flatnonzero(radius <= r)
        if reached.size == 0:
            out[i] = 0.0
            continue
        k = int(reached[0])
        if k == 0:
            out[i] = 1.0 - deposited[0]
            continue
        w = (radius[k - 1] - r) / (radius[k - 1] - radius[k])
        out[i] = 1.0 - (deposited[k - 1] + w * (deposited[k] - deposited[k - 1]))
    return out


def height_profile(ds, volume: float, xi) -> np.ndarray:
    """h at r = xi R (R0) at the volume V, linear in V between samples and in r between cells."""
    v = ds["volume"].values
    if not (v.min() <= volume <= v.max()):
        raise QuantityError(f"the run's volume spans [{v.min():.3g}, {v.max():.3g}], not V = {volume:g}")
    k = max(int(np.argmax(v <= volume)), 1)
    w = (v[k - 1] - volume) / (v[k - 1] - v[k]) if v[k - 1] != v[k] else 1.0
    h, r, radius = ds["film_height"].values, ds["r"].values, ds["contact_radius"].values
    at = [np.interp(np.asarray(xi) * radius[j], r[j], h[j]) for j in (k - 1, k)]
    return (1.0 - w) * at[0] + w * at[1]


def describe() -> str:
    """The protocol's quantities as lines of text: name, units, the variables each needs, meaning."""
    width = max(len(name) for name in QUANTITIES)
    lines = [f"{'quantity'.ljust(width)}  units   needs  (meaning)"]
    for q in QUANTITIES.values():
        lines.append(f"{q.name.ljust(width)}  {q.units.ljust(6)}  {', '.join(q.needs)}  ({q.description})")
    return "\n".join(lines)


class QuantityError(Exception):
    """A result holds the variables of a quantity, but not the quantity (too few rings, say)."""


_SERIES = tuple(TIME_SERIES)
QUANTITIES = {
    q.name: q
    for q in (
        Quantity("ring_radii", "pinning radii of the first visible rings, outermost first", "R0", RING_VARIABLES,
                 ring_radii),
        Quantity("ring_count", "number of visible rings", "1", RING_VARIABLES, ring_count),
        Quantity("ring_spacing", "Delta L of the outermost ring (Eq. 15's quantity)", "R0", RING_VARIABLES,
                 ring_spacing),
        Quantity("innermost_ring_radius", "R_S, the inner edge of the innermost visible ring", "R0",
                 RING_VARIABLES, innermost_ring_radius),
        Quantity("first_depinning_radius", "radius where the line first depins (below R0 if it crept)", "R0",
                 RING_VARIABLES, first_depinning_radius),
        Quantity("angle_at_volume", "contact angle theta at a volume V", "rad", ("volume", "contact_angle"),
                 angle_at_volume),
        Quantity("end_time", f"time at which V falls to {END_VOLUME:g} V0", "tau_ev", ("time", "volume"),
                 end_time),
        Quantity("cumulative_deposit", "F(r), solute fraction deposited inside r at the end", "1",
                 ("contact_radius", "deposited_fraction"), cumulative_deposit),
        Quantity("height_profile", "film height h(r) at r = xi R at a volume V", "R0",
                 ("volume", "contact_radius", "film_height", "r"), height_profile),
    )
}  # fmt: skip


def schema_problems(ds) -> list[str]:
    """What keeps `ds` from being a result in the project's schema (empty if nothing)."""
    if not isinstance(ds, xr.Dataset):
        return [f"the model returned {type(ds).__name__}, not an xarray.Dataset"]
    problems = [f"no variable {name!r}" for name in (*_SERIES, "state") if name not in ds.variables]
    if problems:
        return problems
    if ds["time"].dims != ("t",):
        problems.append(f"time has dimensions {ds['time'].dims}, not ('t',)")
    if ds.sizes.get("t", 0) < 2:
        problems.append("the time series has fewer than two samples")
    for name in (*_SERIES, "state"):
        values = np.asarray(ds[name].values, dtype=float)
        if not np.all(np.isfinite(values)):
            problems.append(f"{name} holds {int(np.sum(~np.isfinite(values)))} NaN or infinite values")
    codes = set(np.unique(np.asarray(ds["state"].values)).tolist())
    if not codes <= set(STATE_NAMES):
        problems.append(f"state holds codes {sorted(codes - set(STATE_NAMES))}, not in {sorted(STATE_NAMES)}")
    volume = np.asarray(ds["volume"].values, dtype=float)
    if not problems and np.any(np.diff(volume) > 1e-9 * np.abs(volume[:-1])):
        problems.append("the volume grows somewhere: not a drying drop's time series")
    return problems


def read_quantity(ds, name: str, params: dict):
    """(value, problem): the quantity `name` of `ds` as a float array, or None and why not.

    The problem starts with "not provided" when the result lacks the quantity's variables
    (not a failure); any other problem (too few rings, a NaN) fails the quantity.
    """
    quantity = QUANTITIES[name]
    missing = quantity.missing(ds)
    if missing:
        return None, f"{NOT_PROVIDED}: the result has no {', '.join(missing)}"
    try:
        value = np.atleast_1d(np.asarray(quantity.read(ds, **params), dtype=float))
    except QuantityError as err:
        return None, str(err)
    if not np.all(np.isfinite(value)):
        return None, "the quantity is NaN"
    return value, ""


NOT_PROVIDED = "not provided"
