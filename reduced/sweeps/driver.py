"""`sweep`: a model (the reduced one by default) over a grid of scenes, in parallel, streamed to a resumable store.

A phase diagram of the multi-ring deposit is tens of thousands of runs of the reduced
model (~0.5 ms each). `sweep` runs them in batches on local processes or on a
dask.distributed cluster, saves finished batches to a netCDF store as they arrive (see
`reduced.sweeps.store` for why it is made of atomic parts) and returns one Dataset over the axes.
Any other model of the result contract (`reduced.sweeps.model`: the thin film, whose scenes
take seconds and differ in cost) runs through the same engine, one scene a task, the
costliest first, with the same store, resume and progress.

Every `Scene` field is an axis, and so are ``theta_r_ratio`` and ``theta_0_ratio``
(relative to theta_e, as the paper's Fig. 5): see `reduced.sweeps.grid`.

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

import contextlib
import dataclasses
import math
import sys
import time
import warnings
from collections.abc import Callable

import numpy as np
import xarray as xr
from tqdm.auto import tqdm

from ..contract import Scene, check_integer, check_range, netcdf_safe
from ..numerics import Numerics
from ..simulate import MODEL_NAME, run_summary
from ..theory import CreepWarning
from . import _batch
from .executors import _dask, _local_pool, _serial, connect
from .grid import make_grid, scene_list
from .model import SweepModel, as_model, extra_vars
from .results import _assemble, _encoding, _grid_dataset, _part_dataset, _Results, _Task, _template
from .store import CHECKSUM_ATTR, StoreError, StoreWriteError, SweepStore, data_checksum, journal_path, usable_cores

# s between saves: a crash loses at most this much finished work. Each save writes a
# netCDF part (~0.1 s of the main process for the reduced model, nearly all per-file
# overhead, whatever the number of points), so saving more often would take CPU from the
# workers: every 10 s it is 1 % of one core.
SAVE_INTERVAL = 10.0
#: CPU seconds of a save that `SAVE_INTERVAL` is set for: a save that costs more (a model
#: with many extras and curves writes more variables a part; the thin film's 20-odd take
#: 0.10 to 0.12 s) stretches the interval in proportion, so the saves keep to 1 % of one
#: core (on 2 cores with 2 workers the main process's CPU is taken from the workers)
SAVE_COST = 0.1

#: bytes a sweep's results may take in memory unless the caller allows more
MEMORY_LIMIT = 4 * 2**30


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
    memory_limit: float = MEMORY_LIMIT,
    attrs: dict | None = None,
    model=None,
    scenes=None,
    **axes,
) -> xr.Dataset:
    """Run a model (the reduced one by default) at every point of a grid of scenes.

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
        (``<store>.parts/``) at most ~10 s after they finish; a sweep run again with the same
        store, axes and settings loads them and runs only the missing points, so an
        interrupted sweep (Ctrl-C, a killed process, a crash) resumes and never runs a saved
        point again. When every point is done the results are written to `store` and the
        journal removed, one part at a time (the results are never all in memory: the
        returned Dataset reads them from the file when used); asking again for a finished
        sweep just reads it. A store holding a different sweep raises
        `reduced.sweeps.StoreMismatchError` (a ValueError). Why netCDF in atomic parts
        rather than zarr or one growing file: see `reduced.sweeps.store`.
    workers : int, optional
        Local processes; default all cores this process may use. 1 runs in this process.
        Ignored when `scheduler` is given.
    scheduler : str or distributed.Client, optional
        Run on a dask.distributed cluster instead: a scheduler address or a Client (dask is
        an optional extra; the workers need this package installed).
    progress : bool or bar, optional
        Show a progress bar (rate and time remaining) on stderr. Default: only when stderr
        is a terminal. An object with ``update(n)`` (a tqdm of the caller's) is told the
        scenes run as they finish instead.
    max_rings : int or None
        Size limit of the ``ring`` dimension (outermost rings kept). ``ring_count`` is
        always the full count. Near theta_R = theta_e and small k_ev a run has hundreds of
        rings; a 200 x 200 map without the limit holds ~0.5 GB of padding. None: no limit.
    batch_size : int, optional
        Points per task; default a few hundred, enough tasks to balance the workers.
    timeout : float
        Seconds to wait for a dask scheduler to answer before `ConnectionError`.
    attrs : dict, optional
        More attributes to record with the sweep (netCDF-safe), such as a drop's SI scales
        (`reduced.PhysicalDrop.as_attrs`); they are part of its identity in a store.
    memory_limit : float
        Bytes the results may take in memory (default 4 GiB); a larger sweep is refused
        before anything is allocated, with the estimate (`memory_estimate`). With a store
        the results stream to disk and only which points are done is held.
    model : SweepModel or callable, optional
        The model to run instead of the reduced one: a `reduced.sweeps.SweepModel` (a
        name, a run of one scene returning the keys of `reduced.run_summary` and its own
        extra numbers, which the store holds as variables over the points; see
        `reduced.sweeps.model`) or a module-level function ``f(scene) -> dict`` of those
        keys. Its scenes are run one a task by default, the costliest first by the model's
        `SweepModel.cost`, each handed to the next free worker. The store, resume and
        progress are the same as for the reduced model; `numerics` and `runner` are the
        reduced model's and cannot be given with it.
    scenes : sequence of Scene, optional
        Run these scenes (dim ``scene``, each field a coordinate over it) instead of the
        grid of `**axes`.
    runner : callable
        ``runner(scene, numerics) -> dict`` with the keys of `reduced.run_summary` (the
        default). It must be a module-level function (it is pickled to the workers). With
        the default, each batch runs in compiled code (`reduced.sweeps._batch`), with the
        same results as `run_summary` point by point but without Python per point.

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
        has its failed `Outcome` (`Outcome.RAISED` if the runner raised) and message, and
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
    >>> ds = reduced.sweep(reduced.Scene(), theta_r_ratio=np.linspace(0, 1, 5),
    ...            k_ev=np.geomspace(1e-4, 1e-2, 3), workers=1, progress=False)
    >>> ds["ring_count"].sel(theta_r_ratio=0.5, k_ev=1e-3).item()
    8
    """
    if max_rings is not None:
        max_rings = check_integer("max_rings", max_rings, 0, 10**6)
    settings = _checked_settings(numerics, runner, max_rings, workers, batch_size, timeout, model)
    # a model's curves: 8 bytes a sample a point, in memory unless streamed
    curve_bytes = 8.0 * sum(math.prod(shape) for *_, shape in extra_vars(settings.model).values())
    if scenes is not None:
        if axes:
            raise ValueError(f"give scenes= or axes ({', '.join(axes)}), not both")
        grid = scene_list(scenes)
        _check_memory({"scene": grid.scenes}, max_rings, memory_limit, store is not None, curve_bytes)
    else:
        _check_memory(axes, max_rings, memory_limit, store is not None, curve_bytes)
        grid = make_grid(base_scene, axes)
    progress = check_progress(progress)
    grid_ds = _grid_dataset(grid, settings.numerics, settings.runner, settings.max_rings, settings.model)
    if attrs:
        grid_ds.attrs.update(netcdf_safe(dict(attrs)))
    sink = None
    extras = extra_vars(settings.model)
    if store is None:
        results = _Results(grid.size, extras=extras)
    else:
        sink, finished = _open_store(store, grid_ds)
        if finished is not None:
            return finished
        # Streamed: the results go to the journal as they arrive and reach memory only a
        # part at a time, when the final file is written.
        results = _Results(grid.size, keep=False, extras=extras)
        results.mark(sink.open())
    _run(grid, settings, results, sink, scheduler, progress)
    ds = _final_dataset(grid_ds, grid, results, sink, progress)
    _warn_if_creeping(ds, grid.size)
    return ds


@dataclasses.dataclass(frozen=True)
class _Settings:
    """How a sweep's points run: the checked options of `sweep`."""

    numerics: Numerics
    runner: Callable
    max_rings: int | None
    workers: int
    batch_size: int | None
    timeout: float
    model: SweepModel | None = None  # None: the reduced model

    @property
    def model_name(self) -> str:
        return MODEL_NAME if self.model is None else self.model.name


def _checked_settings(numerics, runner, max_rings, workers, batch_size, timeout, model=None) -> _Settings:
    """The options of `sweep` with their defaults, or a ValueError naming the bad one."""
    if model is not None:
        model = as_model(model)
        if numerics is not None or runner is not run_summary:
            raise ValueError(
                f"model={model.name}: numerics= and runner= are the reduced model's; give the model's"
                " settings to the model instead"
            )
    numerics = Numerics() if numerics is None else numerics
    if not isinstance(numerics, Numerics):
        raise ValueError(f"numerics={numerics!r} must be a reduced.Numerics")
    if workers is None:
        workers = usable_cores()
    workers = check_integer("workers", workers, 1, 4096)
    if batch_size is not None:
        batch_size = check_integer("batch_size", batch_size, 1, 10**9)
    timeout = check_range("timeout", timeout, 0.0, low_open=True)
    if not callable(runner):
        raise ValueError(f"runner={runner!r} must be callable")
    return _Settings(numerics, runner, max_rings, workers, batch_size, timeout, model)


def check_progress(progress):
    """`progress` if it is True, False, None (a terminal decides) or a bar of the caller's, else a TypeError."""
    if progress is None or isinstance(progress, (bool, np.bool_)):
        return None if progress is None else bool(progress)
    if callable(getattr(progress, "update", None)) and not isinstance(progress, (str, bytes)):
        return progress
    raise TypeError(
        f"progress={progress!r} must be True, False, None (a bar only on a terminal) or a bar with update(n)"
    )


def _check_memory(axes: dict, max_rings: int | None, memory_limit: float, streamed: bool, curve_bytes=0.0) -> None:
    """Refuse a sweep whose results would take more than `memory_limit` bytes, before anything is allocated."""
    memory_limit = check_range("memory_limit", memory_limit, 0.0, low_open=True)
    estimate = memory_estimate(axes, max_rings, streamed=streamed, curve_bytes=curve_bytes)
    if estimate > memory_limit:
        raise ValueError(
            f"this sweep would hold about {estimate / 2**30:.3g} GiB of results; the limit is"
            f" {memory_limit / 2**30:.3g} GiB (memory_limit=, or --memory-limit on the command line)"
        )


def memory_estimate(axes: dict, max_rings: int | None, streamed: bool = False, curve_bytes: float = 0.0) -> float:
    """Bytes a sweep's results take in memory.

    In memory: points x (scalars, message, ring table, a model's curves: `curve_bytes` a
    point), twice (results and Dataset).
    Streamed to a store: a byte or two a point (which points are done); the results are
    held a part at a time.
    """
    points = 1
    for name, values in axes.items():
        try:
            points *= len(values)
        except TypeError:
            raise ValueError(f"axis {name}={values!r} must be a one-dimensional sequence of values") from None
    if streamed:
        return 2.0 * points
    width = 1024 if max_rings is None else max(int(max_rings), 0)
    per_point = 12 * 8 + 120 + 3 * 8 * width + curve_bytes
    return 2.0 * points * per_point


def _open_store(store, grid_ds: xr.Dataset) -> tuple[SweepStore, xr.Dataset | None]:
    """The store of the sweep `grid_ds`, and the finished sweep if the store holds it (else None)."""
    sink = SweepStore(store, grid_ds)
    finished = sink.complete()
    if finished is not None and journal_path(store).exists():  # left by a crash after the final write
        sink.open()
        sink.remove_journal()
    return sink, finished


def _run(grid, settings: _Settings, results: _Results, sink, scheduler, progress) -> None:
    """Run the points not yet done, locally or on dask, into `results` and the store's journal."""
    client = owned = None
    if scheduler is not None:
        client, owned = connect(scheduler, settings.timeout)  # fail before any run
    finished = False
    try:
        todo = np.flatnonzero(~results.done)
        if todo.size:
            n_workers = (len(client.scheduler_info()["workers"]) or 1) if client is not None else settings.workers
            tasks = _tasks(grid, settings, todo, n_workers)
            bar = _progress_bar(grid.size, int(results.done.sum()), progress, settings.model_name)
            _collect(_batches(tasks, client, settings), results, sink, bar, results.extras)
        finished = True
    finally:
        if owned:
            client.close()
        # the lock is released unless the final file follows: also when every point ran but
        # their last part could not be saved (a full disk), so that a rerun can resume
        if sink is not None and not (finished and results.done.all()):
            sink.close()


def _tasks(grid, settings: _Settings, todo: np.ndarray, n_workers: int) -> list[_Task]:
    """The points `todo` in batches of consecutive points, smaller towards the end.

    A model's scenes (`SweepModel`) go one a task by default, the costliest first by its
    `SweepModel.cost`: a pool hands each task to the next free worker, so the workers
    finish within about one cheap scene of each other (longest-processing-time-first).
    """
    batch_size = settings.batch_size
    if settings.model is not None:
        batch_size = settings.model.batch_size if batch_size is None else batch_size
        costs = np.array([float(settings.model.cost(grid.scene(int(p)))) for p in todo])
        todo = todo[np.argsort(-costs, kind="stable")]
    if batch_size is None:
        # ~0.3 s of work per task at 0.3 ms a run, and at least 8 tasks per worker
        batch_size = int(np.clip(todo.size // (8 * n_workers), 1, 1024))
    # Costly points (many rings) cluster in the grid, but with many small batches the
    # slowest few cost a worker little at the end; the last batches shrink (to an eighth)
    # so that the workers finish close together.
    tasks = []
    start = 0
    while start < todo.size:
        size = batch_size
        while size > max(1, batch_size // 8) and todo.size - start < 2 * n_workers * size:
            size //= 2
        points = todo[start : start + size]
        tasks.append(_Task(grid, settings.numerics, settings.runner, settings.max_rings, points, settings.model))
        start += size
    return tasks


def _batches(tasks: list[_Task], client, settings: _Settings):
    """The finished batches of `tasks`, as they finish: on dask, in this process or on local workers."""
    if client is not None:
        return _dask(tasks, client)
    if settings.workers == 1 or len(tasks) == 1:
        return _serial(tasks)
    if settings.model is not None:
        settings.model.warm_up()  # once here, not in every forked worker
    elif settings.runner is run_summary:
        _batch.warm_up()
    return _local_pool(tasks, min(settings.workers, len(tasks)))


class _PartSaver:
    """Saves finished batches to the store's journal as one part every `SAVE_INTERVAL` seconds,
    or less often where a save costs more than `SAVE_COST` CPU seconds (in proportion)."""

    def __init__(self, sink: SweepStore, extras: dict | None = None):
        self.sink = sink
        self.extras = extras
        self.pending: list[dict] = []
        self.last_save = time.monotonic()
        self.interval = SAVE_INTERVAL

    def add(self, batch: dict) -> None:
        self.pending.append(batch)
        if time.monotonic() - self.last_save >= self.interval:
            cpu = time.thread_time()
            self.save()
            self.interval = SAVE_INTERVAL * max(1.0, (time.thread_time() - cpu) / SAVE_COST)

    def save(self) -> None:
        """Save the pending batches as one part; if it does not fit, as many as fit one batch a part.

        On a nearly full disk every finished batch that fits is kept: the error is raised
        after the first batch that does not, the batches not saved staying pending.
        """
        if self.pending:
            try:
                self.sink.append(_part_dataset(self.pending, self.extras))
            except StoreWriteError:
                if len(self.pending) == 1:
                    raise
                while self.pending:
                    self.sink.append(_part_dataset(self.pending[:1], self.extras))
                    del self.pending[0]
        self.pending.clear()
        self.last_save = time.monotonic()


class _CallersBar:
    """A bar the caller owns (a tqdm, say): told the scenes done, closed by its owner."""

    def __init__(self, bar):
        self.bar = bar

    def update(self, n: int) -> None:
        self.bar.update(n)

    def close(self) -> None:
        pass


def _progress_bar(total: int, done: int, progress, model: str):
    """A bar of the scenes done (rate and time left) on stderr, named by the model; by default only on a terminal.

    A bar of the caller's (`progress` with ``update``) is told the scenes run instead.
    """
    if progress is not None and not isinstance(progress, bool):
        return _CallersBar(progress)
    return tqdm(
        total=total,
        initial=done,
        desc=f"{model} sweep",
        unit="scene",
        disable=None if progress is None else not progress,
        file=sys.stderr,
        smoothing=0.1,
        dynamic_ncols=True,
    )


def _collect(batches, results: _Results, sink, bar, extras) -> None:
    """Gather batches as they finish into `results`, saving them to the store every SAVE_INTERVAL seconds."""
    saver = None if sink is None else _PartSaver(sink, extras)
    try:
        for batch in batches:
            results.add(batch)
            bar.update(batch["point"].size)
            if saver is not None:
                saver.add(batch)
        if saver is not None:
            saver.save()
    except BaseException:
        # Ctrl-C, a dead worker, a failed write: keep what finished, then report the first error
        if saver is not None:
            with contextlib.suppress(StoreError):
                saver.save()
        raise
    finally:
        bar.close()
        if hasattr(batches, "close"):
            batches.close()  # stops the workers' remaining tasks


def _final_dataset(grid_ds, grid, results: _Results, sink, progress) -> xr.Dataset:
    """The sweep's Dataset: assembled in memory, or the store's final file written from its parts and opened."""
    if sink is None:
        ds = _assemble(grid_ds, grid, results)
        ds.attrs[CHECKSUM_ATTR] = data_checksum(ds)  # as the store records it
        return ds
    template = _template(grid_ds, grid, sink.ring_width, results.extras)
    return sink.finish_streamed(template, grid.names, _encoding(template), progress)


def _warn_if_creeping(ds: xr.Dataset, size: int) -> None:
    creeping = int(ds["line_creeps"].sum())
    if creeping:
        warnings.warn(
            f"at {creeping} of {size} points alpha is below the pinning threshold (1.5 x Eq. 16): the"
            " 'stuck' line creeps there (variable line_creeps); alpha=inf pins it",
            CreepWarning,
            stacklevel=3,
        )
