"""`sweep`: the reduced model over a grid of scenes, in parallel, streamed to a resumable store.

A phase diagram of the multi-ring deposit is tens of thousands of runs of the reduced
model (~0.5 ms each). `sweep` runs them in batches on local processes or on a
dask.distributed cluster, saves finished batches to a netCDF store as they arrive (see
`reduced.store` for why it is made of atomic parts) and returns one Dataset over the axes.

Axes
----
Every `Scene` field is an axis, and two derived ones are given relative to theta_e, which
is how the paper draws its phase diagram (Fig. 5):

``theta_r_ratio``
    theta_R / theta_e; the point's theta_r is ratio * theta_e (in [0, 1]).
``theta_0_ratio``
    theta_0 / theta_e; the point's theta_0 is ratio * theta_e (in (0, 1]).

A derived axis replaces its field: ``theta_r`` and ``theta_r_ratio`` cannot both be axes.

Where Eq. 17 holds and where it does not
----------------------------------------
Eq. 17 assumes the line depins where it was deposited (R = R0), exact for alpha = inf:
then the simulated multi-ring region of the 200 x 200 map (theta_R/theta_e in [0, 1],
k_ev in [1e-5, 1e-1]) and Eq. 17 agree at every point. With the default alpha = 100 the
stuck line creeps inwards before it depins and some points next to the Eq. 17 boundary
dry with a single ring (never the reverse): 218 of 40 000, of which 118 lie beyond one
grid spacing, all at theta_R/theta_e <= 0.035 and k_ev <= 1.3e-4, where the creep is
largest. See `reduced.phase` for the mechanism and the measured shift of the boundary.
"""

from __future__ import annotations

import dataclasses
import math
import os
import signal
import sys
import time
from collections.abc import Callable, Sequence
from itertools import product

import numpy as np
import xarray as xr

from . import _core, theory
from .dataset import netcdf_safe
from .numerics import Numerics
from .scene import DEFAULT_C, Scene, check_range
from .simulate import run_summary
from .store import SweepStore, journal_path

#: outcome of a point whose run raised an exception (the message holds the exception)
RAISED = -1
OUTCOME_NAMES = {RAISED: "failed: the run raised an exception", **_core.OUTCOME_NAMES}

#: derived axes: name -> (scene field, factor field); field = value * factor
DERIVED_AXES = {"theta_r_ratio": ("theta_r", "theta_e"), "theta_0_ratio": ("theta_0", "theta_e")}

SCENE_FIELDS = tuple(f.name for f in dataclasses.fields(Scene))

#: units and long names of the axes
AXIS_ATTRS = {
    "theta_0": ("rad", "initial contact angle theta_0"),
    "theta_e": ("rad", "equilibrium contact angle theta_e"),
    "theta_r": ("rad", "receding contact angle theta_R"),
    "k_ev": ("1", "evaporation rate k_ev = tau_re / tau_ev"),
    "C": ("1", "friction logarithm C = ln(R / 2 epsilon) - 1"),
    "alpha": ("1", "stick-state contact-line friction alpha"),
    "friction": ("", "contact-line friction rule"),
    "theta_r_ratio": ("1", "receding over equilibrium angle theta_R / theta_e"),
    "theta_0_ratio": ("1", "initial over equilibrium angle theta_0 / theta_e"),
}

# Fields whose allowed values depend on one another (Scene.__post_init__): points are
# validated over the product of the axes within a group, each other axis on its own.
_COUPLED = (
    {"theta_0", "theta_e", "theta_r", "theta_r_ratio", "theta_0_ratio"},
    {"alpha", "friction"},
)

# s between saves: a crash loses at most this much finished work. Each save writes a
# netCDF part (~0.1 s of the main process, nearly all per-file overhead), so saving far
# more often would take CPU from the workers.
SAVE_INTERVAL = 2.0


# ------------------------------------------------------------------------------------------
# the grid
# ------------------------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class SweepGrid:
    """The points of a sweep: a base scene and the values of each axis (outer product)."""

    base: Scene
    names: tuple[str, ...]
    values: tuple[np.ndarray, ...]

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(v.size for v in self.values)

    @property
    def size(self) -> int:
        return math.prod(self.shape)

    def changes(self, index: Sequence[int]) -> dict:
        """The scene fields set at the point with multi-index `index`."""
        point = {n: _scalar(v[i]) for n, v, i in zip(self.names, self.values, index)}
        return resolve_derived(self.base, point)

    def scene(self, flat: int) -> Scene:
        """The scene at flat (C-order) index `flat`."""
        return self.base.replace(**self.changes(np.unravel_index(flat, self.shape)))


def _scalar(value):
    """A numpy scalar as a Python one (strings of an object array pass through)."""
    return value.item() if hasattr(value, "item") else value


def resolve_derived(base: Scene, point: dict) -> dict:
    """Scene-field changes for axis values that may include derived (ratio) axes."""
    changes = {n: v for n, v in point.items() if n not in DERIVED_AXES}
    theta_e = changes.get("theta_e", base.theta_e)
    for name, value in point.items():
        if name in DERIVED_AXES:
            field, _ = DERIVED_AXES[name]
            changes[field] = value * theta_e
    return changes


def _axis_values(name: str, values) -> np.ndarray:
    if name not in SCENE_FIELDS and name not in DERIVED_AXES:
        raise ValueError(
            f"unknown sweep axis {name!r}; axes are the Scene fields {', '.join(SCENE_FIELDS)}"
            f" and the derived {', '.join(DERIVED_AXES)}"
        )
    if isinstance(values, (str, bytes)) or np.ndim(values) != 1:
        raise ValueError(f"axis {name}={values!r} must be a one-dimensional sequence of values")
    if name == "friction":
        arr = np.asarray([str(v) for v in values], dtype=str)  # as netCDF reads strings back
    else:
        try:
            arr = np.asarray(values, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f"axis {name}={values!r} must hold numbers") from None
    if arr.size == 0:
        raise ValueError(f"axis {name!r} is empty; give at least one value")
    if len(set(arr.tolist())) != arr.size:
        raise ValueError(f"axis {name!r} repeats values; each point of a sweep must be distinct")
    if name in DERIVED_AXES:
        low_open = name == "theta_0_ratio"
        for v in arr:
            if not (v > 0.0 if low_open else v >= 0.0) or not v <= 1.0:
                bracket = "(0, 1]" if low_open else "[0, 1]"
                raise ValueError(f"axis {name} holds {v!r}, outside the allowed range {bracket}")
    return arr


def make_grid(base_scene: Scene | None, axes: dict) -> SweepGrid:
    """Check the axes and every point they make; raise ValueError before any run."""
    base = Scene() if base_scene is None else base_scene
    if not isinstance(base, Scene):
        raise ValueError(f"base_scene={base!r} must be a reduced.Scene")
    if not axes:
        raise ValueError("a sweep needs at least one axis, e.g. sweep(scene, k_ev=[1e-4, 1e-3])")
    for name, (field, _) in DERIVED_AXES.items():
        if name in axes and field in axes:
            raise ValueError(f"axes {field!r} and {name!r} both set {field}; give one of them")
    names = tuple(axes)
    values = tuple(_axis_values(n, axes[n]) for n in names)
    grid = SweepGrid(base, names, values)
    # Coupled fields are checked over their product, the others one value at a time; that
    # is every point, since Scene's checks never mix fields of different groups.
    groups = [[n for n in names if n in group] for group in _COUPLED]
    groups += [[n] for n in names if not any(n in g for g in _COUPLED)]
    for group in filter(None, groups):
        columns = [values[names.index(n)] for n in group]
        for combo in product(*columns):
            point = dict(zip(group, map(_scalar, combo)))
            try:
                base.replace(**resolve_derived(base, point))
            except ValueError as exc:
                where = ", ".join(f"{k}={v!r}" for k, v in point.items())
                raise ValueError(f"sweep point {where} is not a valid scene: {exc}") from None
    return grid


# ------------------------------------------------------------------------------------------
# the work: one batch of points, run in a worker
# ------------------------------------------------------------------------------------------
class WorkerDiedError(RuntimeError):
    """A worker process ended abruptly (killed, out of memory, a crash in compiled code)."""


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
        try:
            summary = task.runner(scene, task.numerics)
        except Exception as exc:  # noqa: BLE001 - any failure of one run is that point's outcome
            out["outcome"][i] = RAISED
            out["outcome_message"][i] = f"{type(exc).__name__}: {exc}"
            rings.append((np.empty(0), np.empty(0)))
            continue
        out["outcome"][i] = summary["outcome"]
        out["outcome_message"][i] = summary["outcome_message"]
        out["ring_count"][i] = summary["ring_count"]
        out["innermost_ring_radius"][i] = summary["innermost_ring_radius"]
        out["drying_time"][i] = summary["drying_time"]
        rings.append((np.asarray(summary["radius_pin"]), np.asarray(summary["solute_fraction"])))
    width = max((r.size for r, _ in rings), default=0)
    if task.max_rings is not None:
        width = min(width, task.max_rings)
    out["radius_pin"] = np.full((n, width), np.nan)
    out["solute_fraction"] = np.full((n, width), np.nan)
    for i, (radius, fraction) in enumerate(rings):
        k = min(radius.size, width)
        out["radius_pin"][i, :k] = radius[:k]
        out["solute_fraction"][i, :k] = fraction[:k]
    return out


def _ignore_sigint() -> None:
    # Ctrl-C reaches the whole process group; the parent saves and stops the workers.
    signal.signal(signal.SIGINT, signal.SIG_IGN)


# ------------------------------------------------------------------------------------------
# results: names, units, assembly
# ------------------------------------------------------------------------------------------
POINT_VARS = {
    "ring_count": ("1", "number of rings (stick phases) in the simulation; -1 where the run raised"),
    "innermost_ring_radius": ("R0", "innermost ring radius R_S from the simulation"),
    "innermost_ring_radius_theory": ("R0", "innermost ring radius R_S of Eqs. 20, 21 (NaN where Eq. 17 forbids a second ring)"),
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
}


def _var_attrs(name: str) -> dict:
    units, long_name = {**POINT_VARS, **RING_VARS}[name]
    attrs = {"long_name": long_name}
    if units:
        attrs["units"] = units
    if name == "outcome":
        codes = sorted(OUTCOME_NAMES)
        attrs["flag_values"] = np.array(codes, dtype=np.int8)
        attrs["flag_meanings"] = " ".join(
            OUTCOME_NAMES[c].replace(":", "").replace(" ", "_") for c in codes
        )
    return attrs


def _grid_dataset(grid: SweepGrid, numerics: Numerics, runner: Callable, max_rings) -> xr.Dataset:
    """Coordinates and attrs of a sweep: what identifies it in a store."""
    from . import __version__

    coords = {}
    for name, values in zip(grid.names, grid.values):
        units, long_name = AXIS_ATTRS[name]
        attrs = {"long_name": long_name, **({"units": units} if units else {})}
        coords[name] = ((name,), values, attrs)
    attrs = {
        "model": "reduced",
        "title": "Sweep of the Wu-Man-Doi Onsager model of a drying drop",
        "multiring_version": __version__,
        **grid.base.as_attrs(),
        "C_source": "assumed default (the paper gives no value)" if grid.base.C == DEFAULT_C else "given",
        **numerics.as_attrs(),
        "sweep_axes": " ".join(grid.names),
        "sweep_base_scene_note": "scene_* attrs are the base scene; each axis overrides its field",
        "sweep_max_rings": -1 if max_rings is None else int(max_rings),
        "sweep_runner": f"{runner.__module__}.{runner.__qualname__}",
        "units": "lengths in R0, volumes in V0, times in tau_ev = V0/|dV/dt(0)|",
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


# ------------------------------------------------------------------------------------------
# executors
# ------------------------------------------------------------------------------------------
def default_workers() -> int:
    """The number of cores this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not on Linux
        return os.cpu_count() or 1


def _serial(tasks):
    for task in tasks:
        yield _run_task(task)


def _local_pool(tasks, workers: int):
    import concurrent.futures as cf
    import multiprocessing as mp

    # On Linux the workers are forked: they start at once with the package already imported,
    # and unlike spawn or forkserver they do not run the caller's __main__ again, so a
    # script without an ``if __name__ == "__main__"`` guard works. The kernel holds no
    # threads or locks, which is what makes forking safe. Elsewhere fork is unsafe or absent.
    ctx = mp.get_context("fork" if sys.platform.startswith("linux") else "spawn")
    with cf.ProcessPoolExecutor(workers, mp_context=ctx, initializer=_ignore_sigint) as pool:
        futures = [pool.submit(_run_task, t) for t in tasks]
        try:
            for future in cf.as_completed(futures):
                try:
                    batch = future.result()
                except cf.process.BrokenProcessPool:
                    raise WorkerDiedError(
                        "a worker process ended abruptly (killed, or out of memory); the points"
                        " finished before it are kept in the store, if one was given: run the"
                        " same sweep again to resume"
                    ) from None
                yield batch
        finally:
            for future in futures:
                future.cancel()


def connect(scheduler, timeout: float):
    """A dask.distributed Client for `scheduler` (an address or a Client) and whether we own it."""
    try:
        import distributed
    except ImportError:
        raise ImportError(
            "running a sweep on a dask cluster needs dask.distributed; install it with"
            " `pip install 'multiring[dask]'`"
        ) from None
    if isinstance(scheduler, distributed.Client):
        return scheduler, False
    if not isinstance(scheduler, str):
        raise ValueError(f"scheduler={scheduler!r} must be an address like 'tcp://host:8786' or a distributed.Client")
    try:
        client = distributed.Client(scheduler, timeout=timeout, set_as_default=False)
    except (OSError, TimeoutError) as exc:
        raise ConnectionError(
            f"no dask scheduler answered at {scheduler!r} within {timeout:g} s ({exc})"
        ) from None
    return client, True


def _dask(tasks, client):
    import distributed

    futures = client.map(_run_task, tasks, pure=False)
    try:
        for future in distributed.as_completed(futures, loop=client.loop):
            yield future.result()
    finally:
        client.cancel(futures)


# ------------------------------------------------------------------------------------------
# the entry point
# ------------------------------------------------------------------------------------------
def sweep(
    base_scene: Scene | None = None,
    *,
    numerics: Numerics | None = None,
    store=None,
    workers: int | None = None,
    scheduler=None,
    progress: bool | None = None,
    max_rings: int | None = 128,
    batch_size: int | None = None,
    timeout: float = 10.0,
    runner: Callable = run_summary,
    **axes,
) -> xr.Dataset:
    """Run the reduced model at every point of a grid of scenes.

    Parameters
    ----------
    base_scene : Scene, optional
        The fields not swept; the default is `Scene()`.
    **axes : sequence
        One axis per keyword: a `Scene` field or a derived axis (``theta_r_ratio``,
        ``theta_0_ratio``; see the module docstring) with its values, e.g.
        ``theta_r_ratio=np.linspace(0, 1, 200), k_ev=np.geomspace(1e-5, 1e-1, 200)``.
        The grid is their outer product, dims in the order given.
    numerics : Numerics, optional
        Integrator settings of every run.
    store : str or Path, optional
        A netCDF file to stream results to. Finished batches are saved to a journal
        (``<store>.parts/``) at most ~2 s after they finish; a sweep run again with the same
        store, axes and settings loads them and runs only the missing points, so an
        interrupted sweep (Ctrl-C, a killed process, a crash) resumes and never runs a saved
        point again. When every point is done the results are written to `store` and the
        journal removed; asking again for a finished sweep just reads it. A store holding a
        different sweep raises `reduced.store.StoreMismatchError` (a ValueError). Why
        netCDF in atomic parts rather than zarr or one growing file: see `reduced.store`.
    workers : int, optional
        Local processes; default all cores this process may use. 1 runs in this process.
        Ignored when `scheduler` is given.
    scheduler : str or distributed.Client, optional
        Run on a dask.distributed cluster instead: a scheduler address or a Client (dask is
        an optional extra; the workers need this package installed).
    progress : bool, optional
        Show a progress bar (rate and time remaining) on stderr. Default: only when stderr
        is a terminal.
    max_rings : int or None
        Size limit of the ``ring`` dimension (outermost rings kept). ``ring_count`` is
        always the full count. Near theta_R = theta_e and small k_ev a run has hundreds of
        rings; a 200 x 200 map without the limit holds ~0.5 GB of padding. None: no limit.
    batch_size : int, optional
        Points per task; default a few hundred, enough tasks to balance the workers.
    timeout : float
        Seconds to wait for a dask scheduler to answer before `ConnectionError`.
    runner : callable
        ``runner(scene, numerics) -> dict`` with the keys of `reduced.run_summary` (the
        default). It must be a module-level function (it is pickled to the workers).

    Returns
    -------
    xarray.Dataset
        Over the axes (coordinates with units; a derived axis adds its field as a
        coordinate): ``ring_count``, ``innermost_ring_radius`` (simulation),
        ``innermost_ring_radius_theory`` (Eqs. 20, 21), ``multiring_theory`` (Eq. 17),
        ``critical_k_ev`` (Eq. 17), ``alpha_pinning_threshold``, ``drying_time``,
        ``outcome`` and ``outcome_message``; over the axes and ``ring`` (NaN-padded):
        ``radius_pin`` and ``solute_fraction``. Attrs: the base scene, the numerics, the
        package version, the C assumption and the sweep settings. A point whose run failed
        has its outcome code (>= 2, or -1 `RAISED` if the runner raised) and message, and
        does not stop the sweep.

    Raises
    ------
    ValueError
        For an unknown axis, an empty axis, a value outside a field's range or a point
        that is not a valid scene; all checked before any run.
    ConnectionError
        If no dask scheduler answers at the address within `timeout`.
    WorkerDiedError
        If a local worker process ends abruptly; what finished is saved, and running the
        same sweep again resumes. (On dask the scheduler reruns a lost worker's tasks.)
    KeyboardInterrupt
        Ctrl-C: what finished is saved first.

    Examples
    --------
    >>> import numpy as np, reduced
    >>> from reduced.sweep import sweep
    >>> ds = sweep(reduced.Scene(), theta_r_ratio=np.linspace(0, 1, 5),
    ...            k_ev=np.geomspace(1e-4, 1e-2, 3), workers=1, progress=False)
    >>> ds["ring_count"].sel(theta_r_ratio=0.5, k_ev=1e-3).item()
    8
    """
    grid = make_grid(base_scene, axes)
    numerics = Numerics() if numerics is None else numerics
    if not isinstance(numerics, Numerics):
        raise ValueError(f"numerics={numerics!r} must be a reduced.Numerics")
    if max_rings is not None and (isinstance(max_rings, bool) or int(max_rings) != max_rings or max_rings < 0):
        raise ValueError(f"max_rings={max_rings!r} must be None or an integer >= 0")
    if workers is None:
        workers = default_workers()
    if isinstance(workers, bool) or int(workers) != workers or workers < 1:
        raise ValueError(f"workers={workers!r} must be an integer >= 1")
    if batch_size is not None and (isinstance(batch_size, bool) or int(batch_size) != batch_size or batch_size < 1):
        raise ValueError(f"batch_size={batch_size!r} must be an integer >= 1")
    timeout = check_range("timeout", timeout, 0.0, low_open=True)
    if not callable(runner):
        raise ValueError(f"runner={runner!r} must be callable")
    grid_ds = _grid_dataset(grid, numerics, runner, max_rings)

    results = _Results(grid.size)
    sink = None
    if store is not None:
        sink = SweepStore(store, grid_ds)
        finished = sink.complete()
        if finished is not None:
            if journal_path(store).exists():  # left by a crash after the final write
                sink.open()
                sink.finish(finished)
            return finished
        for part in sink.open():
            results.add(_batch_of_part(part))

    client = owned = None
    if scheduler is not None:
        client, owned = connect(scheduler, timeout)  # fail before any run
    try:
        todo = np.flatnonzero(~results.done)
        if todo.size:
            n_workers = (len(client.scheduler_info()["workers"]) or 1) if client is not None else workers
            tasks = _tasks(grid, numerics, runner, max_rings, todo, n_workers, batch_size)
            if client is not None:
                batches = _dask(tasks, client)
            elif workers == 1 or len(tasks) == 1:
                batches = _serial(tasks)
            else:
                batches = _local_pool(tasks, min(workers, len(tasks)))
            _collect(batches, results, sink, progress, grid.size)
    finally:
        if owned:
            client.close()
        if sink is not None and not results.done.all():
            sink.close()
    ds = _assemble(grid_ds, grid, results)
    if sink is not None:
        sink.finish(ds, _encoding(ds))
    return ds


def _tasks(grid, numerics, runner, max_rings, todo, n_workers, batch_size) -> list[_Task]:
    if batch_size is None:
        # ~0.1 s of work per task at 0.5 ms a run, and at least 8 tasks per worker
        batch_size = int(np.clip(todo.size // (8 * n_workers), 1, 256))
    n_tasks = -(-todo.size // batch_size)
    # Strided batches: costly points (many rings) cluster in the grid, so every batch takes
    # a sample of the whole grid, and the last batches are not all the slow ones.
    return [_Task(grid, numerics, runner, max_rings, todo[i::n_tasks]) for i in range(n_tasks)]


def _collect(batches, results: _Results, sink, progress, total: int) -> None:
    """Gather batches as they finish, saving them to the store every SAVE_INTERVAL seconds."""
    from tqdm.auto import tqdm

    pending: list[dict] = []
    last_save = time.monotonic()

    def save():
        nonlocal last_save
        if sink is not None and pending:
            sink.append(_part_dataset(pending))
        pending.clear()
        last_save = time.monotonic()

    done = int(results.done.sum())
    bar = tqdm(
        total=total,
        initial=done,
        unit="run",
        disable=None if progress is None else not progress,
        file=sys.stderr,
        smoothing=0.1,
        dynamic_ncols=True,
    )
    try:
        for batch in batches:
            results.add(batch)
            pending.append(batch)
            bar.update(batch["point"].size)
            if time.monotonic() - last_save >= SAVE_INTERVAL:
                save()
    finally:
        save()  # also on Ctrl-C or a failure: what finished is kept
        bar.close()
        if hasattr(batches, "close"):
            batches.close()  # stops the workers' remaining tasks
