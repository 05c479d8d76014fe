"""One batch of sweep points run in a worker, and the results assembled over the grid."""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Mapping

import numpy as np
import xarray as xr

from .. import kernel, theory
from ..contract import MIN_SOLUTE, RESOLUTION, Outcome, netcdf_safe, provenance_attrs
from ..numerics import Numerics
from ..simulate import MODEL_NAME, RECORDED_PACKAGES, run_summary
from . import _batch
from .grid import AXIS_ATTRS, DERIVED_AXES, SCENE_DIM, SCENE_FIELDS, SweepGrid
from .journal import ENTRY_COUNT, PART_ENTRY, PART_POINT, padded
from .model import SweepModel, extra_vars, model_attrs

SWEEP_TITLE = "Sweep of the Wu-Man-Doi Onsager model of a drying drop"

#: the key under which a batch carries the CPU seconds of its compiled call (not stored)
COMPILED_CPU_KEY = "compiled_cpu_seconds"
_compiled_cpu = [0.0]


def compiled_cpu_seconds() -> float:
    """CPU seconds spent in compiled batches (kernel and summary) whose results this process has collected.

    Each worker times its own compiled calls and sends the time with the batch, so that a
    benchmark measures the kernel's share of a sweep in the same run.
    """
    return _compiled_cpu[0]


@dataclasses.dataclass(frozen=True)
class _Task:
    grid: SweepGrid
    numerics: Numerics
    runner: Callable
    max_rings: int | None
    points: np.ndarray  # flat indices
    model: SweepModel | None = None  # None: the reduced model through `runner`


def _run_task(task: _Task) -> dict:
    """Run the points of one batch; a run that raises is recorded, not propagated.

    Returns arrays over the points (``point``, `POINT_VARS`, ``ENTRY_COUNT``: how many ring
    table entries each point has) and the ring table (`RING_VARS`) flat, point after point.
    """
    if task.model is None and task.runner is run_summary:
        return _run_compiled(task)
    return _run_per_point(task)


def scene_fields(grid: SweepGrid, points: np.ndarray) -> dict[str, np.ndarray]:
    """Every `Scene` field at the flat indices `points`, as arrays (``friction`` as strings).

    The same values as ``grid.scene(point)`` field by field: a derived axis multiplies in
    float64 as `resolve_derived` does.
    """
    if grid.scenes is not None:
        scenes = [grid.scenes[i] for i in points.tolist()]
        return {
            name: np.array([getattr(s, name) for s in scenes], dtype=None if name == "friction" else float)
            for name in ("theta_0", "theta_e", "theta_r", "k_ev", "C", "alpha", "friction")
        }
    index = dict(zip(grid.names, np.unravel_index(points, grid.shape)))
    fields = {}
    for name in ("theta_0", "theta_e", "theta_r", "k_ev", "C", "alpha", "friction"):
        if name in index:
            fields[name] = grid.values[grid.names.index(name)][index[name]]
        else:
            fields[name] = np.full(points.size, getattr(grid.base, name), dtype=None if name == "friction" else float)
    for ratio, (field, _) in DERIVED_AXES.items():
        if ratio in index:
            fields[field] = grid.values[grid.names.index(ratio)][index[ratio]] * fields["theta_e"]
    return fields


def _run_compiled(task: _Task) -> dict:
    """`_run_per_point` with `run_summary` as the runner, in compiled code (`_batch`): the same values."""
    points = task.points.astype(np.int64)
    fields = scene_fields(task.grid, points)
    q = kernel.numerics_vector(task.numerics)
    as_float = {name: np.ascontiguousarray(fields[name], dtype=float) for name in fields if name != "friction"}
    friction, stick_friction = _batch.friction_columns(np.asarray(fields["friction"]), as_float["alpha"])
    start = time.process_time()
    floats, ints, offsets, *ends = _batch.run_points(
        as_float["theta_0"], as_float["theta_e"], as_float["theta_r"], as_float["k_ev"], as_float["C"],
        friction, stick_friction, q,
    )  # fmt: skip
    cpu = time.process_time() - start
    radius_pin, radius_depin, solute = kernel.ring_values(*ends)
    stick_phases = ints[:, _batch.K_STICK_PHASES]
    ring_count, innermost, visible = _batch.summarise_rings(
        radius_pin, radius_depin, solute, offsets, floats[:, _batch.F_R_ACC], MIN_SOLUTE, RESOLUTION
    )
    # the ring table keeps the max_rings outermost stick phases of each point
    entries = stick_phases if task.max_rings is None else np.minimum(stick_phases, task.max_rings)
    keep = np.arange(radius_pin.size) - np.repeat(offsets[:-1], stick_phases) < np.repeat(entries, stick_phases)
    outcome = ints[:, _batch.K_OUTCOME]
    return {
        "point": points,
        "outcome": outcome.astype(np.int8),
        "ring_count": ring_count.astype(np.int32),
        "stick_phase_count": stick_phases.astype(np.int32),
        "line_creeps": ints[:, _batch.K_CREEPS].astype(np.int8),
        "innermost_ring_radius": innermost,
        "drying_time": floats[:, _batch.F_DRYING_TIME].copy(),
        "innermost_ring_radius_theory": floats[:, _batch.F_RS_THEORY].copy(),
        "multiring_theory": ints[:, _batch.K_MULTIRING].astype(np.int8),
        "critical_k_ev": floats[:, _batch.F_CRITICAL_K_EV].copy(),
        "alpha_pinning_threshold": floats[:, _batch.F_ALPHA_THRESHOLD].copy(),
        "outcome_message": np.array(_batch.outcome_messages(outcome, floats), dtype=object),
        ENTRY_COUNT: entries.astype(np.int32),
        "radius_pin": radius_pin[keep],
        "solute_fraction": solute[keep],
        "visible": visible[keep],
        COMPILED_CPU_KEY: cpu,
    }


def _run_per_point(task: _Task) -> dict:
    """Run the points of one batch one scene at a time, through `task.model` or else `task.runner`."""
    if task.model is not None:
        run, extras, label = task.model, extra_vars(task.model), f"model={task.model.name}"
    else:
        runner, extras = task.runner, {}
        label = f"runner={getattr(runner, '__qualname__', repr(runner))}"

        def run(scene):
            return runner(scene, task.numerics)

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
        **{name: np.full((n, *extras[name][3]), np.nan) for name in extras},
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
            summary = run(scene)
        except Exception as exc:  # noqa: BLE001 - any failure of one run is that point's outcome
            out["outcome"][i] = Outcome.RAISED
            out["outcome_message"][i] = f"{type(exc).__name__}: {exc}"
            rings.append((np.empty(0), np.empty(0), np.empty(0)))
            continue
        _check_summary(label, summary)
        for name, (_, _, dims, shape) in extras.items():
            out[name][i] = _extra_value(label, name, summary.get(name, np.nan), dims, shape)
        out["outcome"][i] = summary["outcome"]
        out["outcome_message"][i] = summary["outcome_message"]
        out["ring_count"][i] = summary["ring_count"]
        out["stick_phase_count"][i] = summary.get("stick_phase_count", summary["ring_count"])
        out["innermost_ring_radius"][i] = summary["innermost_ring_radius"]
        out["drying_time"][i] = summary["drying_time"]
        radius = np.asarray(summary["radius_pin"])
        visible = np.asarray(summary.get("visible", np.ones(radius.size, bool)), dtype=float)
        rings.append((radius, np.asarray(summary["solute_fraction"]), visible))
    limit = np.inf if task.max_rings is None else task.max_rings
    entries = [int(min(ring[0].size, limit)) for ring in rings]
    out[ENTRY_COUNT] = np.array(entries, dtype=np.int32)
    for column, name in enumerate(RING_VARS):
        kept = [np.asarray(ring[column][:k], dtype=float) for ring, k in zip(rings, entries)]
        out[name] = np.concatenate(kept) if kept else np.empty(0)
    return out


def _extra_value(label: str, name: str, value, dims: tuple, shape: tuple):
    """A model's extra `name` of one scene: a number, or a curve of `shape` (a ValueError naming the model if not)."""
    if not dims:
        return value
    curve = np.asarray(value, dtype=float)
    if curve.ndim == 0 and np.isnan(curve):  # not given: NaN over the curve
        return np.full(shape, np.nan)
    if curve.shape != shape:
        raise ValueError(
            f"{label} returned {name} of shape {curve.shape}; its curves over {dims[0]!r} must have shape {shape}"
        )
    return curve


#: the keys every runner's summary must have (those of `reduced.run_summary` that a sweep stores)
SUMMARY_KEYS = (
    "outcome", "outcome_message", "ring_count", "innermost_ring_radius", "drying_time", "radius_pin",
    "solute_fraction",
)  # fmt: skip


def _check_summary(label: str, summary) -> None:
    """A TypeError or ValueError naming the runner or model (`label`) unless `summary` has `SUMMARY_KEYS`.

    A run that raises is that point's outcome; one that returns something else is a bug of
    the runner or model, which stops the sweep.
    """
    if not isinstance(summary, Mapping):
        raise TypeError(
            f"{label} returned {type(summary).__name__}; it must return a dict with the keys of reduced.run_summary"
        )
    missing = [key for key in SUMMARY_KEYS if key not in summary]
    if missing:
        raise ValueError(
            f"{label} returned a dict without {', '.join(map(repr, missing))}; it must return the keys"
            f" {', '.join(SUMMARY_KEYS)} (those of reduced.run_summary)"
        )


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


def _var_attrs(name: str, extras: dict | None = None) -> dict:
    extra = {key: value[:2] for key, value in (extras or {}).items()}
    units, long_name = {**POINT_VARS, **RING_VARS, **extra}[name]
    attrs = {"long_name": long_name}
    if units:
        attrs["units"] = units
    if name == "outcome":
        attrs.update(Outcome.flag_attrs())
    return attrs


def _grid_dataset(
    grid: SweepGrid, numerics: Numerics, runner: Callable, max_rings, model: SweepModel | None = None
) -> xr.Dataset:
    """Coordinates and attrs of a sweep: what identifies it in a store."""
    coords = {}
    for name, values in zip(grid.names, grid.values):
        units, long_name = AXIS_ATTRS[name]
        attrs = {"long_name": long_name, **({"units": units} if units else {})}
        coords[name] = ((name,), values, attrs)
    if grid.scenes is not None:  # a list of scenes: each field is a coordinate over them
        for name in SCENE_FIELDS:
            units, long_name = AXIS_ATTRS[name]
            values = np.array([getattr(s, name) for s in grid.scenes], dtype=str if name == "friction" else float)
            coords[name] = ((SCENE_DIM,), values, {"long_name": long_name, **({"units": units} if units else {})})
    if model is None:
        identity = {
            **provenance_attrs(MODEL_NAME, SWEEP_TITLE, grid.base, RECORDED_PACKAGES),
            **numerics.as_attrs(),
            "sweep_runner": f"{runner.__module__}.{runner.__qualname__}",
        }
    else:
        identity = {**provenance_attrs(model.name, model.title, grid.base, model.packages), **model_attrs(model)}
        if model.curves:  # the sample grids of the model's curves: coordinates of their own
            for dim, (values, attrs) in model.samples().items():
                coords[dim] = ((dim,), np.asarray(values, dtype=float), dict(attrs))
    note = "scene_* attrs are the base scene; each axis overrides its field"
    if grid.scenes is not None:
        note = "scene_* attrs are the first scene; the scenes' fields are coordinates over dim scene"
    attrs = {
        **identity,
        "sweep_axes": " ".join(grid.names),
        "sweep_base_scene_note": note,
        "sweep_max_rings": -1 if max_rings is None else int(max_rings),
    }
    return xr.Dataset(coords={k: xr.Variable(*v) for k, v in coords.items()}, attrs=netcdf_safe(attrs))


class _Results:
    """The sweep's results over flat point indices, filled as batches arrive.

    With ``keep=False`` only which points are done is kept (the results stream to a store).
    """

    def __init__(self, size: int, keep: bool = True, extras: dict | None = None):
        self.size = size
        self.keep = keep
        #: the model's extra variables: name -> (units, long name, extra dims, extra shape)
        self.extras = dict(extras or {})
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
            **{name: np.full((size, *shape), np.nan) for name, (*_, shape) in self.extras.items()},
        }
        if not keep:
            self.data = {name: values[:0] for name, values in self.data.items()}
        self.rings = {name: np.full((size if keep else 0, 0), np.nan) for name in RING_VARS}

    def mark(self, points: np.ndarray) -> None:
        """Note points as done (saved in a store)."""
        points = np.asarray(points, dtype=np.int64)
        if self.done[points].any():
            raise RuntimeError(f"points {points[self.done[points]][:5]} were run twice")
        self.done[points] = True

    def add(self, batch: dict) -> None:
        _compiled_cpu[0] += batch.get(COMPILED_CPU_KEY, 0.0)
        points = np.asarray(batch["point"], dtype=np.int64)
        if not self.keep:
            self.mark(points)
            return
        if self.done[points].any():
            raise RuntimeError(f"points {points[self.done[points]][:5]} were run twice")
        for name, values in self.data.items():
            values[points] = batch[name]
        counts = batch[ENTRY_COUNT]
        width = int(counts.max(initial=0))
        if width > self.rings["radius_pin"].shape[1]:
            for name, values in self.rings.items():
                grown = np.full((self.size, width), np.nan)
                grown[:, : values.shape[1]] = values
                self.rings[name] = grown
        for name in RING_VARS:
            self.rings[name][points, :width] = padded(batch[name], counts, width)
        self.done[points] = True


def _part_dataset(batches: list[dict], extras: dict | None = None) -> xr.Dataset:
    """Several batches as one part of the store: over dim ``point``, the ring table over ``entry``."""
    data = {}
    extras = extras or {}
    for name in ("point", *POINT_VARS, *extras, ENTRY_COUNT):
        dims = (PART_POINT, *extras[name][2]) if name in extras else (PART_POINT,)
        data[name] = (dims, np.concatenate([b[name] for b in batches]))
    for name in RING_VARS:
        data[name] = ((PART_ENTRY,), np.concatenate([b[name] for b in batches]))
    return xr.Dataset(data)


def _coords(grid_ds: xr.Dataset, grid: SweepGrid, width: int) -> dict:
    """The coordinates of a sweep's results: its axes, the fields of derived axes and ``ring``."""
    dims = grid.names
    coords = {name: (grid_ds[name].dims, grid_ds[name].values, grid_ds[name].attrs) for name in grid_ds.coords}
    coords["ring"] = (("ring",), np.arange(width), {"long_name": "ring index, outermost first"})
    for name, (field, factor) in DERIVED_AXES.items():
        if name in dims:
            factor_values = grid_ds[factor] if factor in dims else getattr(grid.base, factor)
            derived = grid_ds[name] * factor_values
            coords[field] = (derived.dims, derived.values, {"units": "rad", "long_name": AXIS_ATTRS[field][1]})
    return {k: xr.Variable(*v) for k, v in coords.items()}


def _assemble(grid_ds: xr.Dataset, grid: SweepGrid, results: _Results) -> xr.Dataset:
    dims = grid.names
    data_vars = {}
    for name, values in results.data.items():
        _, _, more, shape = results.extras.get(name, (None, None, (), ()))
        data_vars[name] = ((*dims, *more), values.reshape(*grid.shape, *shape), _var_attrs(name, results.extras))
    width = results.rings["radius_pin"].shape[1]
    for name in RING_VARS:
        data_vars[name] = ((*dims, "ring"), results.rings[name].reshape(*grid.shape, width), _var_attrs(name))
    # The public constructor, not make_dataset: the axes need indexes (for .sel), and its
    # ~1 ms is nothing against a sweep.
    ds = xr.Dataset(
        {k: xr.Variable(*v) for k, v in data_vars.items()},
        coords=_coords(grid_ds, grid, width),
        attrs=dict(grid_ds.attrs),
    )
    # Fixed-width strings, as netCDF strings read back: a loaded store equals the result.
    ds["outcome_message"] = ds["outcome_message"].astype(str)
    return ds


def _template(grid_ds: xr.Dataset, grid: SweepGrid, width: int, extras: dict | None = None) -> xr.Dataset:
    """The sweep's result Dataset without its values (each variable a read-only broadcast of one value).

    What `SweepStore.finish_streamed` needs to create the final file: dims, dtypes and attrs.
    """
    extras = extras or {}
    example = {name: np.zeros((), dtype=values.dtype) for name, values in _Results(0, extras=extras).data.items()}
    example["outcome_message"] = np.array("", dtype=str)
    data_vars = {}
    for name, value in example.items():
        _, _, more, shape = extras.get(name, (None, None, (), ()))
        data_vars[name] = xr.Variable(
            (*grid.names, *more), np.broadcast_to(value, (*grid.shape, *shape)), _var_attrs(name, extras)
        )
    for name in RING_VARS:
        data_vars[name] = xr.Variable(
            (*grid.names, "ring"), np.broadcast_to(np.nan, (*grid.shape, width)), _var_attrs(name)
        )
    return xr.Dataset(data_vars, coords=_coords(grid_ds, grid, width), attrs=dict(grid_ds.attrs))


#: points along the last axis in one HDF5 chunk of a ring-table variable, and rings
RING_CHUNK = (128, 16)
#: deflate level of the ring tables: level 1 compresses their chunks 1.2-1.7 times faster
#: than level 4, to a file 2 % larger (radii and fractions 2.9 times smaller than raw)
COMPLEVEL = 1


def _encoding(ds: xr.Dataset) -> dict:
    # The NaN padding of the ring variables compresses to almost nothing; with chunks of 16
    # rings most of it is never written at all.
    encoding = {}
    for name in RING_VARS:
        shape = ds[name].shape
        if ds[name].size:
            chunks = (*(1 for _ in shape[:-2]), min(shape[-2], RING_CHUNK[0]), min(shape[-1], RING_CHUNK[1]))
            encoding[name] = {"zlib": True, "complevel": COMPLEVEL, "chunksizes": chunks}
    return encoding
