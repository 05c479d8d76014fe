"""Benchmark: a sweep of the reduced model (or the thin film) into a store, locally and on a dask LocalCluster.

python -m comparisons.scripts.benchmark_sweep [--size 200] [--workers 2] [--dask] [--per-point]
python -m comparisons.scripts.benchmark_sweep --model thinfilm [--size 16] [--workers 2] [--no-dask]
    [--n-cells 32] [--repeat 1]

The grid is SIZE x SIZE over theta_R / theta_e in [0, 1] and k_ev in [1e-5, 1e-1] (the
paper's Fig. 5 map). Printed: points, wall time, workers, the mean kernel time per point
(`reduced.kernel.integrate` alone, CPU time over every point of the grid, run in as many
processes at once as the sweep has workers),
the overhead per point (wall time x workers / points minus the kernel time; and the same
from the CPU time of the whole process tree, which other load on the machine does not
inflate) and the peak memory of the process tree (the sum of the resident sizes of this
process and all its children, sampled every 50 ms). A tiny sweep into a store runs first, so
that the imports the first netCDF write of a process makes (~0.7 s) are not counted per point.
``--dask`` runs the same sweep on a `distributed.LocalCluster` with as many single-threaded
worker processes and prints the ratio of its wall time to the local one and whether the two stores hold the same bits.
``--per-point`` also runs the sweep through the per-point Python path (`run_summary` per
scene), in memory, and compares it with the local store.

``--model thinfilm`` times the thin film instead, over the report's validity map (SIZE x
SIZE scenes, k_ev in [1e-4, 1e-2], theta_R in [0.04, 0.36] rad, 32 cells to V = 0.05 as
its quick mode): the serial loop (`thinfilm.simulate` scene after scene, in this process,
as the comparisons ran before the engine), then the engine on `--workers` local processes
and on a LocalCluster (unless ``--no-dask``, or dask.distributed is not installed). Printed:
each wall time, the total CPU time of the scenes (from the serial loop), the ideal time
(CPU / workers) and the ratio to it, the speed-up over the serial loop, whether the stores
hold the same bits (every variable but the film's run time), and the extrapolation to N
cores from the measured per-scene cost; and what other jobs on the machine do not inflate:
the CPU time of the scenes in the workers against the serial loop's (what two busy cores
cost a scene), the worker processes' CPU beyond their scenes and this process's during the
sweep (the pool's start, the hand-out, the store's parts and final file).
``--repeat N`` runs it all N times in a row, each run printing the load average of the
machine before and after (on a shared machine the ratios measure the other jobs too);
``--n-cells`` sets the film's cells.
"""

from __future__ import annotations

import argparse
import concurrent.futures as cf
import contextlib
import importlib.util
import math
import multiprocessing as mp
import os
import resource
import tempfile
import threading
import time
import warnings
from pathlib import Path

import numpy as np
import psutil
import xarray as xr

import reduced
import thinfilm
from comparisons import agreement
from reduced import kernel
from reduced.simulate import kernel_inputs, run_summary
from reduced.sweeps import make_grid, results


def per_point_summary(scene, numerics):
    """`run_summary` under another name: the sweep then takes its per-point Python path."""
    return run_summary(scene, numerics)


class PeakMemory:
    """The largest sums of resident (RSS) and proportional (PSS) set sizes of this process and its descendants.

    RSS counts a page shared by forked processes once in each of them; PSS divides it among
    them. RSS is sampled every `interval` s; PSS, whose reading costs the kernel ~10 ms a
    process, every `pss_every` samples.
    """

    def __init__(self, interval: float = 0.1, pss_every: int = 20):
        self.interval, self.pss_every = interval, pss_every
        self.peak, self.peak_pss, self._stop = 0, 0, threading.Event()
        self._thread = threading.Thread(target=self._watch, daemon=True)

    def _watch(self):
        me = psutil.Process()
        count = 0
        while not self._stop.is_set():
            rss = pss = 0
            full = count % self.pss_every == 0
            for proc in [me, *me.children(recursive=True)]:
                try:
                    info = proc.memory_full_info() if full else proc.memory_info()
                except psutil.Error:
                    continue
                rss += info.rss
                pss += getattr(info, "pss", info.rss)
            self.peak = max(self.peak, rss)
            if full:
                self.peak_pss = max(self.peak_pss, pss)
            count += 1
            self._stop.wait(self.interval)

    def __enter__(self):
        self._thread.start()
        return self

    def __exit__(self, *exc):
        self._stop.set()
        self._thread.join()


def cpu_seconds() -> float:
    """CPU time of this process and of its children that have ended."""
    own = resource.getrusage(resource.RUSAGE_SELF)
    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


#: the grid of `kernel_time`, set before its worker processes are forked
_KERNEL_GRID = None


def _kernel_cpu(points: np.ndarray, numerics: reduced.Numerics) -> float:
    """CPU seconds of `kernel.integrate` alone over some points of `_KERNEL_GRID` (inputs made untimed)."""
    inputs = [kernel_inputs(_KERNEL_GRID.scene(int(i)), numerics) for i in points]
    start = time.process_time()
    for p, q in inputs:
        kernel.integrate(p, q)
    return time.process_time() - start


def kernel_time(axes: dict, numerics: reduced.Numerics, workers: int, sample: int | None = None, seed: int = 0):
    """Mean CPU seconds of `kernel.integrate` alone per point, with `workers` processes busy at once.

    Over every point of the grid (or a random `sample` of them), run the way the sweep runs
    them: in `workers` forked processes at the same time, so that they share the machine as
    the sweep's workers do. The kernel time of a point ranges over two decades, so a sample
    of 300 points misses the mean by up to 30 %; over all 160 000 points of a 400 x 400 grid
    two runs agree within 1 % (and runs in one process within 6 %).
    """
    global _KERNEL_GRID
    _KERNEL_GRID = make_grid(reduced.Scene(), axes)
    points = np.arange(_KERNEL_GRID.size)
    if sample is not None and sample < points.size:
        points = np.sort(np.random.default_rng(seed).choice(points, size=sample, replace=False))
    kernel.integrate(*kernel_inputs(_KERNEL_GRID.scene(0), numerics))  # compiled or loaded before the fork
    chunks = np.array_split(points, max(1, min(points.size, 64 * workers)))
    context = mp.get_context("fork")
    with cf.ProcessPoolExecutor(workers, mp_context=context) as pool:
        total = sum(pool.map(_kernel_cpu, chunks, [numerics] * len(chunks)))
    return total / points.size


class BatchTime:
    """CPU seconds the local workers spend in the compiled batch calls, summed over a sweep.

    Each worker times its compiled calls (the kernel of each point, the invariant check and
    the theory) and sends the time with its batch (`reduced.sweeps.results.compiled_cpu_seconds`):
    the kernel's share of the sweep measured in the same run, free of the run-to-run spread
    (3-5 %) of a separate pass.
    """

    def __enter__(self):
        self._start = results.compiled_cpu_seconds()
        self.seconds = 0.0
        return self

    def __exit__(self, *exc):
        self.seconds = results.compiled_cpu_seconds() - self._start


def timed(run):
    """(result, wall seconds, CPU seconds of the process tree, PeakMemory of the process tree) of run()."""
    cpu = cpu_seconds()
    with PeakMemory() as memory:
        start = time.perf_counter()
        result = run()
        wall = time.perf_counter() - start
    return result, wall, cpu_seconds() - cpu, memory


def same_bits(a: Path, b: Path) -> bool:
    """Whether two stores hold the same variables with the same bits, compared a slab at a time."""
    with xr.open_dataset(a, engine="h5netcdf") as x, xr.open_dataset(b, engine="h5netcdf") as y:
        if set(x.variables) != set(y.variables):
            return False
        for name in x.variables:
            u, v = x.variables[name], y.variables[name]
            if u.shape != v.shape or u.dtype != v.dtype or u.attrs.keys() != v.attrs.keys():
                return False
            step = max(1, 2**24 // max(1, u.size // max(u.shape[0], 1) * 8)) if u.ndim else 1
            for i in range(0, u.shape[0] if u.ndim else 1, step):
                s = slice(i, i + step) if u.ndim else ()
                p, q = np.asarray(u[s].values), np.asarray(v[s].values)
                same = p.tobytes() == q.tobytes() if p.dtype.kind in "fiu" else np.array_equal(p, q)
                if not same:
                    return False
    return True


def report(
    label: str,
    points: int,
    workers: int,
    wall: float,
    cpu: float,
    memory: PeakMemory,
    kernel: float,
    batch: float | None = None,
):
    wall_overhead = (wall * workers / points - kernel) * 1e6
    cpu_overhead = (cpu / points - kernel) * 1e6
    print(
        f"{label}: {points} points in {wall:.2f} s on {workers} workers; kernel {kernel * 1e6:.1f} us/point"
        f" ({kernel * points / workers / wall:.0%} of the wall time, {kernel * points / cpu:.0%} of the CPU time);"
        f" overhead {wall_overhead:.1f} us/point (wall x workers), {cpu_overhead:.1f} us/point (CPU);"
        f" peak memory {memory.peak / 2**20:.0f} MiB RSS, {memory.peak_pss / 2**20:.0f} MiB PSS"
    )
    if batch is not None:
        print(
            f"{label}: the compiled batches in the same run {batch * 1e6:.1f} us/point (kernel and summary);"
            f" overhead beyond them {(wall * workers / points - batch) * 1e6:.1f} us/point (wall x workers),"
            f" {(cpu / points - batch) * 1e6:.1f} us/point (CPU)"
        )


def same_film_bits(a: xr.Dataset, b: xr.Dataset) -> bool:
    """Whether two film sweeps hold the same bits in every variable but the run times (which differ run to run)."""
    timings = {"wall_time", "cpu_time"}
    names = [n for n in a.variables if n not in timings]
    if sorted(names) != sorted(n for n in b.variables if n not in timings):
        return False
    for name in names:
        p, q = np.asarray(a[name].values), np.asarray(b[name].values)
        if p.shape != q.shape or (p.tobytes() != q.tobytes() if p.dtype.kind in "fiu" else not np.array_equal(p, q)):
            return False
    return True


def lpt_makespan(ds: xr.Dataset, model, scenes: list, workers: int) -> float:
    """The makespan of the engine's hand-out (costliest first by `model.cost`, to the next free worker).

    Replayed with each scene's measured CPU time (``cpu_time``), as if the workers had the
    machine to themselves: what the schedule costs, without the other load of the machine.
    """
    costs = ds["cpu_time"].values.reshape(-1)
    order = np.argsort(-np.array([model.cost(s) for s in scenes]), kind="stable")
    free = np.zeros(workers)
    for i in order:
        free[np.argmin(free)] += costs[i]
    return float(free.max())


@contextlib.contextmanager
def local_cluster(distributed, workers: int):
    """A client of a dask `LocalCluster` of `workers` single-threaded worker processes, once they are up."""
    with (
        distributed.LocalCluster(
            n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        client.wait_for_workers(workers)
        yield client


def load_average() -> str:
    """The machine's 1, 5 and 15 minute load averages, as text."""
    return " ".join(f"{x:.2f}" for x in os.getloadavg())


class Stolen:
    """The share of the CPUs' time the hypervisor gave to other machines while the block ran (steal).

    On a virtual machine the steal time (``/proc/stat``) is time a busy CPU did not run:
    wall times of the same work differ by it. NaN where ``/proc/stat`` has no steal column.
    """

    def __enter__(self):
        self.start = self._ticks()
        return self

    def __exit__(self, *exc):
        end = self._ticks()
        total = end[0] - self.start[0]
        self.share = (end[1] - self.start[1]) / total if total > 0 else math.nan

    @staticmethod
    def _ticks() -> tuple[int, int]:
        """All CPU ticks and the steal ticks so far."""
        try:
            fields = [int(x) for x in Path("/proc/stat").read_text().split("\n", 1)[0].split()[1:]]
        except (OSError, ValueError):
            return 0, 0
        return sum(fields[:8]), fields[7] if len(fields) > 7 else 0


def film_main(args) -> None:
    """The thin film over the validity map, `args.repeat` times (see the module docstring)."""
    for run in range(args.repeat):
        print(f"--- run {run + 1} of {args.repeat}: load average {load_average()} (1, 5, 15 min)")
        film_run(args)
        print(f"--- end of run {run + 1}: load average {load_average()}")


def rusage_cpu(who) -> float:
    """CPU seconds (user and system) of `who` (resource.RUSAGE_SELF or RUSAGE_CHILDREN) so far."""
    usage = resource.getrusage(who)
    return usage.ru_utime + usage.ru_stime


def film_engine(scenes, model, store: Path, **where) -> dict:
    """The engine over `scenes` into `store`: its Dataset, wall time and the CPU seconds of this
    process (``main``) and of its worker processes (``workers``, counted once they have ended)."""
    own, children = rusage_cpu(resource.RUSAGE_SELF), rusage_cpu(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    ds = reduced.sweep(scenes=scenes, model=model, store=store, progress=False, **where)
    wall = time.perf_counter() - start
    return {
        "ds": ds,
        "wall": wall,
        "main": rusage_cpu(resource.RUSAGE_SELF) - own,
        "workers": rusage_cpu(resource.RUSAGE_CHILDREN) - children,
    }


def film_run(args) -> None:
    """The thin film over the validity map: serial loop, local workers, LocalCluster (see the module docstring)."""
    warnings.simplefilter("ignore")
    model = agreement.ThinFilmSweepModel(n_cells=args.n_cells, volume_end=0.05)
    k_evs, theta_rs = np.geomspace(1e-4, 1e-2, args.size), np.linspace(0.04, 0.36, args.size)
    scenes = [reduced.Scene(k_ev=k, theta_r=t) for k in k_evs for t in theta_rs]
    model.warm_up()  # compiled before any timing
    start, costs = time.perf_counter(), []
    with Stolen() as serial_stolen:
        for scene in scenes:
            cpu = time.process_time()
            thinfilm.simulate(scene, model=model.film_model, numerics=model.numerics, progress=False, throw=False)
            costs.append(time.process_time() - cpu)
    serial = time.perf_counter() - start
    costs = np.array(costs)
    total = costs.sum()
    ideal = total / args.workers
    print(f"thin film, {len(scenes)} scenes ({args.size} x {args.size}), {args.n_cells} cells to V = 0.05")
    print(f"serial loop: {serial:.1f} s wall, {total:.1f} s CPU; per scene {costs.min():.2f} to {costs.max():.2f} s"
          f" (x{costs.max() / costs.min():.0f}), mean {costs.mean():.3f} s")  # fmt: skip
    dask_wall = same = None
    with tempfile.TemporaryDirectory(dir=args.folder) as folder:
        with Stolen() as local_stolen:
            run = film_engine(scenes, model, Path(folder) / "local.nc", workers=args.workers)
        local, wall = run["ds"], run["wall"]
        scene_cpu = local.cpu_time.values.reshape(-1)
        busy = float(local.wall_time.sum()) / args.workers
        print(f"  the workers' own wall time per scene summed / {args.workers} = {busy:.1f} s: the schedule's"
              f" makespan is {wall / busy:.3f} x the workers' mean load (other load included)")  # fmt: skip
        print(f"  the engine's order replayed with each scene's measured CPU time on {args.workers} idle workers:"
              f" {lpt_makespan(local, model, scenes, args.workers) / (scene_cpu.sum() / args.workers):.3f}"
              " x their summed CPU time / workers")  # fmt: skip
        ratio = scene_cpu / costs
        print(f"  CPU time (waiting for a core does not count, sharing caches with other jobs does): the scenes in"
              f" the workers {scene_cpu.sum():.1f} s,"
              f" {scene_cpu.sum() / total:.3f} x the serial loop's (per scene median {np.median(ratio):.3f},"
              f" quartiles {np.quantile(ratio, 0.25):.3f} to {np.quantile(ratio, 0.75):.3f}); the worker"
              f" processes beyond their scenes {run['workers'] - scene_cpu.sum():.2f} s; this process during the"
              f" sweep {run['main']:.2f} s (hand-out, store, final file); engine CPU / serial CPU"
              f" {(run['workers'] + run['main']) / total:.3f}")  # fmt: skip
        if args.dask:
            import distributed

            with local_cluster(distributed, args.workers) as client:
                on_dask = film_engine(scenes, model, Path(folder) / "dask.nc", scheduler=client)
            dask_wall, same = on_dask["wall"], same_film_bits(local, on_dask["ds"])
            on_dask["ds"].close()
        local.close()
    print(f"--- the issue's numbers ({len(scenes)} scenes, {args.workers} workers; load average {load_average()}):")
    print(f"serial loop {serial:.1f} s wall | {args.workers} local workers {wall:.1f} s wall:"
          f" {serial / wall:.2f} x faster (need >= 1.8) | total CPU / {args.workers} = {ideal:.1f} s:"
          f" the workers' wall is {wall / ideal:.3f} x it (need <= 1.15)")  # fmt: skip
    print(f"  steal (CPU time the hypervisor gave to other machines): {serial_stolen.share:.1%} of the CPUs'"
          f" time in the serial loop (one of {os.cpu_count()} CPUs busy), {local_stolen.share:.1%} with the"
          " workers")  # fmt: skip
    if dask_wall is not None:
        print(f"LocalCluster of {args.workers} single-threaded workers {dask_wall:.1f} s wall:"
              f" {serial / dask_wall:.2f} x faster, {dask_wall / ideal:.3f} x total CPU / {args.workers};"
              f" same bits as local: {same}")  # fmt: skip
    for cores in (8, 64, 512):
        # the LPT bound: no worse than the mean load plus the costliest scene
        print(f"extrapolated to {cores} cores: {total / cores:.1f} s of work each, at most"
              f" {total / cores + costs.max():.1f} s with the costliest scene last")  # fmt: skip


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model", choices=("reduced", "thinfilm"), default="reduced", help="the model swept")
    parser.add_argument("--size", type=int, default=None, help="points along each of the two axes (200; film 16)")
    parser.add_argument("--workers", type=int, default=2, help="worker processes")
    parser.add_argument(
        "--sample", type=int, default=None, help="points of the grid the kernel is timed on (default: all)"
    )
    parser.add_argument(
        "--dask",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="also run it on a dask LocalCluster (default: the thin film does, the reduced model does not)",
    )
    parser.add_argument("--per-point", action="store_true", help="also run the per-point Python path (in memory)")
    parser.add_argument("--n-cells", type=int, default=32, help="thin film: cells (default: %(default)s)")
    parser.add_argument("--repeat", type=int, default=1, help="thin film: runs of it all, one after another")
    parser.add_argument("--folder", type=Path, default=None, help="where the stores go (default: a temporary folder)")
    args = parser.parse_args(argv)
    if args.model == "thinfilm":
        args.size = args.size or 16
        args.dask = args.dask is not False and importlib.util.find_spec("distributed") is not None
        return film_main(args)
    args.size = args.size or 200
    warnings.simplefilter("ignore", reduced.theory.CreepWarning)
    axes = dict(theta_r_ratio=np.linspace(0.0, 1.0, args.size), k_ev=np.geomspace(1e-5, 1e-1, args.size))
    points = args.size**2
    numerics = reduced.Numerics()
    kernel_s = kernel_time(axes, numerics, args.workers, args.sample)
    tiny = dict(theta_r_ratio=[0.5, 0.6], k_ev=[1e-3, 1e-2])  # compiled or loaded from the cache before timing
    reduced.sweep(reduced.Scene(), workers=1, progress=False, **tiny)
    reduced.sweep(reduced.Scene(), workers=1, progress=False, runner=per_point_summary, **tiny)
    with tempfile.TemporaryDirectory(dir=args.folder) as folder:
        # The first netCDF file a process writes imports dask.array and dask.distributed through
        # xarray (when dask is installed): a cost once a process, not a point, timed apart.
        start = time.process_time()
        reduced.sweep(reduced.Scene(), store=Path(folder) / "warm.nc", workers=1, progress=False, **tiny).close()
        print(f"first store of the process: {time.process_time() - start:.2f} s CPU (imports), not counted below")
        local_store = Path(folder) / "local.nc"

        def local():
            return reduced.sweep(reduced.Scene(), store=local_store, workers=args.workers, progress=False, **axes)

        with BatchTime() as batch:
            ds, wall, cpu, peak = timed(local)
        ds.close()
        report("local", points, args.workers, wall, cpu, peak, kernel_s, batch.seconds / points)
        if args.per_point:

            def per_point():
                return reduced.sweep(
                    reduced.Scene(), workers=args.workers, progress=False, runner=per_point_summary, **axes
                )

            old, old_wall, old_cpu, old_peak = timed(per_point)
            report("per-point path", points, args.workers, old_wall, old_cpu, old_peak, kernel_s)
            with xr.open_dataset(local_store, engine="h5netcdf") as new:
                same = all(
                    np.asarray(new[n].values).tobytes() == np.asarray(old[n].values).tobytes()
                    if old[n].dtype.kind in "fiu"
                    else np.array_equal(new[n].values, old[n].values)
                    for n in old.data_vars
                )
            print(f"per-point path: wall time {old_wall / wall:.2f} x the local one; same values: {same}")
        if args.dask:
            import distributed

            dask_store = Path(folder) / "dask.nc"

            def on_dask():
                with local_cluster(distributed, args.workers) as client:
                    start = time.perf_counter()
                    reduced.sweep(reduced.Scene(), store=dask_store, scheduler=client, progress=False, **axes).close()
                    return time.perf_counter() - start

            sweep_wall, wall_all, cpu_d, peak_d = timed(on_dask)
            report("dask", points, args.workers, sweep_wall, cpu_d, peak_d, kernel_s)
            print(
                f"dask: wall time {sweep_wall / wall:.2f} x the local one (cluster start and stop excluded;"
                f" {wall_all / wall:.2f} x with them); same bits as local: {same_bits(local_store, dask_store)}"
            )


if __name__ == "__main__":
    main()
