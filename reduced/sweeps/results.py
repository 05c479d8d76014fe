"""One batch of sweep points run in a worker, and the results assembled over the grid."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np
import xarray as xr

from .. import theory
from ..contract import Outcome, netcdf_safe, provenance_attrs
from ..numerics import Numerics
from ..simulate import MODEL_NAME, RECORDED_PACKAGES
from .grid import AXIS_ATTRS, DERIVED_AXES, SweepGrid

SWEEP_TITLE = "Sweep of the Wu-Man-Doi Onsager model of a drying drop"


@dataclasses.dataclass(frozen=True)
class _Task:
    grid: SweepGrid
    numerics: Numerics
    runner: Callable
    max_rings: int | None
    points: np.ndarray  # flat indices


def _run_task(task: _Task) -> dict:
    """Run the points of one batch; a run that raises is recorded, not propagated."""
    n = task.points.size
    out = {
        "point": task.points.astype(np.int64),
        "outcome": np.empty(n, np.int8),
        "ring_count": np.full(n, -1, np.int32),
        "stick_phase_count": np.full(n, -1, np.int32),
        "line_creeps": np.empty(n, np.int8),
        "innermost_ring_radius": np.full(n, np.nan),
        "drying_time": np.full(n, np.nan),
        "innermost_ring_radius_theory": np.empty(n),
        "multiring_theory": np.empty(n, np.int8),
        "critical_k_ev": np.empty(n),
        "alpha_pinning_threshold": np.empty(n),
        "outcome_message": np.empty(n, dtype=object),
    }
    rings = []
    for i, flat in enumerate(task.points):
        scene = task.grid.scene(int(flat))
        out["innermost_ring_radius_theory"][i] = theory.innermost_ring_radius(scene)
        out["multiring_theory"][i] = theory.multiring_possible(scene)
        out["critical_k_ev"][i] = theory.critical_k_ev(scene)
        out["alpha_pinning_threshold"][i] = theory.alpha_pinning_threshold(scene)
        out["line_creeps"][i] = theory.line_creeps(scene)
        try:
            summary = task.runner(scene, task.numerics)
        except Exception as exc:  # noqa: BLE001 - any failure of one run is that point's outcome
            out["outcome"][i] = Outcome.RAISED
            out["outcome_message"][i] = f"{type(exc).__name__}: {exc}"
            rings.append((np.empty(0), np.empty(0), np.empty(0)))
            continue
        out["outcome"][i] = summary["outcome"]
        out["outcome_message"][i] = summary["outcome_message"]
        out["ring_count"][i] = summary["ring_count"]
        out["stick_phase_count"][i] = summary.get("stick_phase_count", summary["ring_count"])
        out["innermost_ring_radius"][i] = summary["innermost_ring_radius"]
        out["drying_time"][i] = summary["drying_time"]
        radius = np.asarray(summary["radius_pin"])
        visible = np.asarray(summary.get("visible", np.ones(radius.size, bool)), dtype=float)
        rings.append((radius, np.asarray(summary["solute_fraction"]), visible))
    width = max((r[0].size for r in rings), default=0)
    if task.max_rings is not None:
        width = min(width, task.max_rings)
    for name in RING_VARS:
        out[name] = np.full((n, width), np.nan)
    for i, ring in enumerate(rings):
        k = min(ring[0].size, width)
        for name, values in zip(RING_VARS, ring):
            out[name][i, :k] = values[:k]
    return out


POINT_VARS = {
    "ring_count": (
        "1",
        "number of visible rings in the simulation (see reduced.contract.rings); -1 where the run raised",
    ),
    "stick_phase_count": ("1", "number of stick phases in the simulation (visible or not); -1 where the run raised"),
    "line_creeps": ("1", "1 where alpha is below the pinning threshold (reduced.theory.line_creeps)"),
    "innermost_ring_radius": ("R0", "innermost ring radius R_S from the simulation"),
    "innermost_ring_radius_theory": (
        "R0",
        "innermost ring radius R_S of Eqs. 20, 21 (NaN where Eq. 17 forbids a second ring)",
    ),
    "multiring_theory": ("1", "Eq. 17 multi-ring condition (1 multi-ring possible, 0 not)"),
    "critical_k_ev": ("1", "largest k_ev with a second ring by Eq. 17"),
    "alpha_pinning_threshold": ("1", "alpha below which a stuck line at R0 would turn its angle round (Eq. 16)"),
    "drying_time": ("tau_ev", "total drying time"),
    "outcome": ("1", "how the run ended"),
    "outcome_message": ("", "how the run ended, in words"),
}
RING_VARS = {
    "radius_pin": ("R0", "contact radius when the line pins, ring by ring (outermost first)"),
    "solute_fraction": ("1", "solute deposited in the ring, fraction of the initial mass"),
    "visible": ("1", "1 if a person would count the ring, 0 if not (NaN: padding)"),
}


def _var_attrs(name: str) -> dict:
    units, long_name = {**POINT_VARS, **RING_VARS}[name]
    attrs = {"long_name": long_name}
    if units:
        attrs["units"] = units
    if name == "outcome":
        attrs.update(Outcome.flag_attrs())
    return attrs


def _grid_dataset(grid: SweepGrid, numerics: Numerics, runner: Callable, max_rings) -> xr.Dataset:
    """Coordinates and attrs of a sweep: what identifies it in a store."""
    coords = {}
    for name, values in zip(grid.names, grid.values):
        units, long_name = AXIS_ATTRS[name]
        attrs = {"long_name": long_name, **({"units": units} if units else {})}
        coords[name] = ((name,), values, attrs)
    attrs = {
        **provenance_attrs(MODEL_NAME, SWEEP_TITLE, grid.base, RECORDED_PACKAGES),
        **numerics.as_attrs(),
        "sweep_axes": " ".join(grid.names),
        "sweep_base_scene_note": "scene_* attrs are the base scene; each axis overrides its field",
        "sweep_max_rings": -1 if max_rings is None else int(max_rings),
        "sweep_runner": f"{runner.__module__}.{runner.__qualname__}",
    }
    return xr.Dataset(coords={k: xr.Variable(*v) for k, v in coords.items()}, attrs=netcdf_safe(attrs))


class _Results:
    """The sweep's results over flat point indices, filled as batches arrive."""

    def __init__(self, size: int):
        self.size = size
        self.done = np.zeros(size, bool)
        self.data = {
            "outcome": np.zeros(size, np.int8),
            "ring_count": np.full(size, -1, np.int32),
            "stick_phase_count": np.full(size, -1, np.int32),
            "line_creeps": np.zeros(size, np.int8),
            "innermost_ring_radius": np.full(size, np.nan),
            "innermost_ring_radius_theory": np.full(size, np.nan),
            "multiring_theory": np.zeros(size, np.int8),
            "critical_k_ev": np.full(size, np.nan),
            "alpha_pinning_threshold": np.full(size, np.nan),
            "drying_time": np.full(size, np.nan),
            "outcome_message": np.full(size, "", dtype=object),
        }
        self.rings = {name: np.full((size, 0), np.nan) for name in RING_VARS}

    def add(self, batch: dict) -> None:
        points = np.asarray(batch["point"], dtype=np.int64)
        if self.done[points].any():
            raise RuntimeError(f"points {points[self.done[points]][:5]} were run twice")
        for name, values in self.data.items():
            values[points] = batch[name]
        width = batch["radius_pin"].shape[1]
        if width > self.rings["radius_pin"].shape[1]:
            for name, values in self.rings.items():
                grown = np.full((self.size, width), np.nan)
                grown[:, : values.shape[1]] = values
                self.rings[name] = grown
        for name in RING_VARS:
            self.rings[name][points, :width] = batch[name]
        self.done[points] = True


def _part_dataset(batches: list[dict]) -> xr.Dataset:
    """Several batches as one part of the store (over dim ``point``)."""
    width = max(b["radius_pin"].shape[1] for b in batches)
    data = {}
    for name in ("point", *POINT_VARS):
        data[name] = (("point",), np.concatenate([b[name] for b in batches]))
    for name in RING_VARS:
        padded = [np.pad(b[name], ((0, 0), (0, width - b[name].shape[1])), constant_values=np.nan) for b in batches]
        data[name] = (("point", "ring"), np.concatenate(padded))
    return xr.Dataset(data)


def _batch_of_part(part: xr.Dataset) -> dict:
    batch = {name: part[name].values for name in part.variables}
    batch["outcome_message"] = batch["outcome_message"].astype(object)
    return batch


def _assemble(grid_ds: xr.Dataset, grid: SweepGrid, results: _Results) -> xr.Dataset:
    dims = grid.names
    data_vars = {}
    for name, values in results.data.items():
        data_vars[name] = (dims, values.reshape(grid.shape), _var_attrs(name))
    width = results.rings["radius_pin"].shape[1]
    for name in RING_VARS:
        data_vars[name] = ((*dims, "ring"), results.rings[name].reshape(*grid.shape, width), _var_attrs(name))
    coords = {name: (grid_ds[name].dims, grid_ds[name].values, grid_ds[name].attrs) for name in grid_ds.coords}
    coords["ring"] = (("ring",), np.arange(width), {"long_name": "ring index, outermost first"})
    for name, (field, factor) in DERIVED_AXES.items():
        if name in dims:
            factor_values = grid_ds[factor] if factor in dims else getattr(grid.base, factor)
            derived = grid_ds[name] * factor_values
            coords[field] = (derived.dims, derived.values, {"units": "rad", "long_name": AXIS_ATTRS[field][1]})
    # The public constructor, not make_dataset: the axes need indexes (for .sel), and its
    # ~1 ms is nothing against a sweep.
    ds = xr.Dataset(
        {k: xr.Variable(*v) for k, v in data_vars.items()},
        coords={k: xr.Variable(*v) for k, v in coords.items()},
        attrs=dict(grid_ds.attrs),
    )
    # Fixed-width strings, as netCDF strings read back: a loaded store equals the result.
    ds["outcome_message"] = ds["outcome_message"].astype(str)
    return ds


def _encoding(ds: xr.Dataset) -> dict:
    # The NaN padding of the ring variables compresses to almost nothing.
    return {name: {"zlib": True, "complevel": 4} for name in RING_VARS if ds[name].size}
