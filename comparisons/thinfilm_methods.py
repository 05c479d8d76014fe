"""Thin-film numerics: cost against accuracy over grid size and tolerance; explicit stepping;
the solver against the thin film of an earlier git revision, side by side; the pinned drop
against the finite-element reference (`comparisons.fem`)."""

from __future__ import annotations

import math
import tempfile
import time
from pathlib import Path
from typing import NamedTuple

import numpy as np
import xarray as xr

import reduced
import thinfilm
from reduced import Scene
from thinfilm.convergence import estimate
from thinfilm.numerics import ThinFilmNumerics

from . import fem
from .agreement import COMPARISON_ANGLE
from .benchmarks import git, import_package, ring_error


def _profile_at(ds: xr.Dataset, volume: float, xi: np.ndarray) -> np.ndarray:
    """h(xi) (film height on the mapped grid) at the first output with V <= volume."""
    k = int(np.flatnonzero(ds.volume.values <= volume)[0])
    return np.interp(xi, ds.xi.values, ds.film_height.values[k])


def work_precision(
    scene: Scene | None = None,
    n_cells=(25, 50, 100, 200),
    rtols=(1e-4, 1e-5, 1e-6),
    reference_cells: int = 400,
    reference_rtol: float = 1e-7,
    angle: str = COMPARISON_ANGLE,
    progress=None,
) -> xr.Dataset:
    """Error of the ring radii and of the profile against a fine run, and the wall time.

    The profile error is the largest |h - h_ref| / H_ref at V = 0.5 on the reference's cells.
    """
    scene = Scene() if scene is None else scene
    start = time.perf_counter()
    ref = thinfilm.simulate(scene, n_cells=reference_cells, rtol=reference_rtol, angle=angle, progress=False)
    ref_seconds = time.perf_counter() - start
    ref_rings = reduced.ring_table(ref).radius_pin.values
    xi = ref.xi.values
    h_ref = _profile_at(ref, 0.5, xi)
    rows = []
    for n in n_cells:
        for rtol in rtols:
            start = time.perf_counter()
            try:
                ds = thinfilm.simulate(scene, n_cells=n, rtol=rtol, angle=angle, progress=False)
            except thinfilm.ThinFilmError:
                rows.append((n, rtol, math.inf, math.inf, time.perf_counter() - start))
                continue
            seconds = time.perf_counter() - start
            rings = reduced.ring_table(ds).radius_pin.values
            m = min(rings.size, ref_rings.size, 4)
            ring_err = ring_error(rings[:m], ref_rings[:m]) if m else math.inf
            prof_err = float(np.max(np.abs(_profile_at(ds, 0.5, xi) - h_ref)) / h_ref.max())
            rows.append((n, rtol, ring_err, prof_err, seconds))
            if progress is not None:
                progress.update()
    n, rtol, ring_err, prof_err, seconds = map(np.array, zip(*rows))
    point = ("point",)
    return xr.Dataset(
        {
            "ring_error": (point, ring_err, {"units": "1", "long_name": "largest relative error of the first 4 rings"}),
            "profile_error": (point, prof_err, {"units": "1", "long_name": "max |h - h_ref| / H_ref at V = 0.5"}),
            "wall_time": (point, seconds, {"units": "s", "long_name": "wall time of one run"}),
        },
        coords={"n_cells": (point, n), "rtol": (point, rtol)},
        attrs={
            **scene.as_attrs(),
            "reference_cells": reference_cells,
            "reference_rtol": reference_rtol,
            "reference_wall_time": ref_seconds,
            "angle": angle,
        },
    )


def estimated_work_precision(
    scene: Scene | None = None,
    n_cells=(50, 100, 200, 400),
    rtols=(1e-4, 1e-5, 1e-6, 1e-7),
    fixed_rtol: float = 1e-7,
    fixed_cells: int = 200,
    rings: int = 4,
    angle: str = COMPARISON_ANGLE,
    progress=None,
) -> xr.Dataset:
    """The film's own work-precision: each run's estimated ring error against its CPU time.

    Two refinements of the film of `scene`: the grid (`n_cells` at `fixed_rtol`) and the
    tolerance (`rtols` at `fixed_cells`). Each run's error is its largest relative
    distance over rings 2..`rings` from the refinement's own Richardson extrapolation
    (`thinfilm.convergence.estimate` on its last three levels; the finest value where the
    order is not trusted, then the finest run's error is its estimate, the last difference).
    No external reference: this is what the film says of itself.
    """
    scene = Scene() if scene is None else scene
    rows = []
    for refine, levels in (("n_cells", tuple(n_cells)), ("rtol", tuple(rtols))):
        radii, cpu = [], []
        for level in levels:
            n, rtol = (level, fixed_rtol) if refine == "n_cells" else (fixed_cells, level)
            start = time.process_time()
            row = np.full(rings - 1, np.nan)
            try:
                ds = thinfilm.simulate(scene, n_cells=n, rtol=rtol, angle=angle, output_interval=0.05, progress=False)
            except thinfilm.ThinFilmError:  # a failed level: no rings, its error unknown
                ds = None
            cpu.append(time.process_time() - start)
            if ds is not None:
                found = reduced.ring_table(ds).radius_pin.values[1:rings]
                row[: found.size] = found
            radii.append(row)
            if progress is not None:
                progress.update()
        values = np.array(radii)
        values = values[:, np.isfinite(values[-1])]  # the rings the finest run laid
        ratio = 2.0 if refine == "n_cells" else float(levels[0] / levels[1])
        formal = 2.0 if refine == "n_cells" else 1.0
        extrapolated, error, order, _ = estimate(values, ratio, formal)
        with np.errstate(invalid="ignore", divide="ignore"):
            distance = np.abs(values - extrapolated) / np.abs(extrapolated)
            last = error / np.abs(extrapolated)
        distance[~np.isfinite(distance)] = np.inf  # a level without a ring the finest has
        errors = np.max(distance, axis=1, initial=0.0)
        errors[-1] = float(np.max(np.where(np.isfinite(last), last, np.inf), initial=0.0))
        median_order = float(np.median(order[np.isfinite(order)])) if np.isfinite(order).any() else math.nan
        for k, level in enumerate(levels):
            rows.append((refine, float(level), cpu[k], errors[k], median_order))
    refine, level, cpu, errors, order = map(np.array, zip(*rows))
    point = ("estimate_point",)
    return xr.Dataset(
        {
            "estimated_error": (
                point,
                errors,
                {
                    "units": "1",
                    "long_name": (
                        f"largest relative distance of rings 2-{rings} from the refinement's Richardson extrapolation"
                    ),
                },
            ),
            "cpu_time": (point, cpu, {"units": "s", "long_name": "CPU time of one run"}),
            "observed_order": (point, order, {"units": "1", "long_name": "median observed order of the refinement"}),
        },
        coords={"refine": (point, refine.astype(str)), "level": (point, level)},
        attrs={**scene.as_attrs(), "fixed_rtol": fixed_rtol, "fixed_cells": fixed_cells, "angle": angle},
    )


def explicit_stability(
    n_cells=(16, 32, 64), steps_per_limit=(0.5, 0.9, 1.5, 3.0), k_ev: float = 1e-3, n_steps: int = 400
) -> xr.Dataset:
    """py-pde's explicit Euler on the pinned film against the step size and N.

    For each N the largest eigenvalue lambda of the film operator gives the stability limit
    dt* = 2 / lambda (~ N^-4); Euler runs `n_steps` steps of dt = factor * dt* and is
    "stable" if the film stays finite and non-negative. The time it would need to dry the
    drop at dt* is reported as steps = 1 / dt*.
    """
    scene = Scene(k_ev=k_ev, theta_r=0.0, alpha=math.inf)
    stable = np.zeros((len(n_cells), len(steps_per_limit)), dtype=bool)
    lam = np.zeros(len(n_cells))
    for i, n in enumerate(n_cells):
        eq = thinfilm.ThinFilmPDE(scene, numerics=ThinFilmNumerics(n_cells=n))
        lam[i] = eq.largest_rate()
        for j, factor in enumerate(steps_per_limit):
            dt = factor * 2.0 / lam[i]
            field = eq.get_initial_state()
            try:
                with np.errstate(all="ignore"):
                    result = eq.solve(field, t_range=n_steps * dt, dt=dt, solver="euler", adaptive=False, tracker=None)
                data = result.data[0]  # the film height
                stable[i, j] = bool(np.all(np.isfinite(data)) and data.min() >= -1e-12 and data.max() < 10)
            except (FloatingPointError, RuntimeError, ValueError):
                stable[i, j] = False
    return xr.Dataset(
        {
            "stable": (("n_cells", "dt_factor"), stable, {"long_name": "Euler stayed finite and non-negative"}),
            "largest_rate": (("n_cells",), lam, {"units": "1/tau_ev", "long_name": "largest |eigenvalue|"}),
            "steps_to_dry": (
                ("n_cells",),
                lam / 2.0,
                {"units": "1", "long_name": "Euler steps to t = tau_ev at dt = 2/lambda"},
            ),
        },
        coords={"n_cells": list(n_cells), "dt_factor": list(steps_per_limit)},
        attrs={"k_ev": k_ev, "n_steps": n_steps},
    )


#: the revision of the previous release's thin film (its own solver, driver and deposit rule)
PREVIOUS_RELEASE = "b9de486"


def load_thinfilm_at(revision: str, directory: Path):
    """Import the thin-film package of git `revision` from `directory`, as a private package.

    Every ``thinfilm/*.py`` of that revision is extracted with ``git show`` into a package
    named after the commit; its relative imports stay inside it, and its imports of
    ``reduced.contract`` (the shared contract) use the working tree's. Returns the package.
    """
    root = Path(git("rev-parse", "--show-toplevel", cwd=Path(thinfilm.__file__).parent).strip())
    commit = git("rev-parse", "--verify", f"{revision}^{{commit}}", cwd=root).strip()
    files = [
        f for f in git("ls-tree", "-r", "--name-only", commit, "--", "thinfilm", cwd=root).split() if f.endswith(".py")
    ]
    if "thinfilm/__init__.py" not in files:
        raise ValueError(f"revision {revision!r} has no thinfilm package")
    package = f"_baseline_thinfilm_{commit[:10]}"
    target = directory / package
    target.mkdir(parents=True, exist_ok=True)
    for path in files:
        destination = target / Path(path).relative_to("thinfilm")  # sub-packages (kernels/) keep their place
        destination.parent.mkdir(parents=True, exist_ok=True)
        destination.write_text(git("show", f"{commit}:{path}", cwd=root))
    return import_package(package, target)


#: the scenes of the speed targets, as the previous release ran them: the pinned drop to
#: V = 0.01 (its default end) and the default stick-slip scene to V = 1e-3
SPEED_CASES = {
    "pinned": (Scene(k_ev=1e-3, theta_r=0.0, alpha=math.inf), {"volume_end": 0.01}),
    "stick-slip": (Scene(), {"volume_end": 1e-3}),
    "stick-slip, rtol 1e-6": (Scene(), {"volume_end": 1e-3, "rtol": 1e-6}),
}
#: the reference of the benchmark's ring errors: the working tree's film on the default
#: (Fig. 2) scene at this grid and tolerance (its estimated error ~3e-6, `thinfilm.converge`)
REFERENCE_NUMERICS = {"n_cells": 400, "rtol": 1e-7}


def benchmark_against_revision(against: str = PREVIOUS_RELEASE, repeats: int = 5, n_cells: int = 200) -> dict:
    """Wall times of `thinfilm.simulate` and of revision `against`'s, side by side, in this process.

    For each case of `SPEED_CASES` both run the same scene to the same end at
    ``n_cells``; the calls alternate (and which goes first alternates too), so that both
    see the same state of the machine. The working tree's run to its own end of drying
    (the default now) is timed in the same rounds. Returns the medians, their ratio
    new/old, the step counts and the largest difference of the ring radii.
    """
    with tempfile.TemporaryDirectory(prefix="multiring-thinfilm-") as tmp:
        old = load_thinfilm_at(against, Path(tmp))
        start = time.perf_counter()
        for package in (old, thinfilm):  # compiles (old) or loads (new) the kernels
            package.simulate(SPEED_CASES["pinned"][0], n_cells=32, volume_end=0.5, progress=False)
        compile_s = time.perf_counter() - start
        runs = {"old": old.simulate, "new": thinfilm.simulate}
        times = {(case, name): [] for case in SPEED_CASES for name in (*runs, "new to the end")}
        results = {}
        for i in range(repeats):
            for case, (scene, fields) in SPEED_CASES.items():
                order = ("old", "new") if i % 2 else ("new", "old")
                for name in (*order, "new to the end"):
                    simulate = runs["new" if name.startswith("new") else name]
                    kwargs = fields
                    if name == "new to the end":  # the case's tolerance, to its own end of drying
                        kwargs = {key: value for key, value in fields.items() if key != "volume_end"}
                    start = time.perf_counter()
                    ds = simulate(scene, n_cells=n_cells, progress=False, **kwargs)
                    times[(case, name)].append(time.perf_counter() - start)
                    results[(case, name)] = ds
    out = {"against": against, "against_module": old.__name__, "compile_s": compile_s, "n_cells": n_cells}
    out["repeats"] = repeats
    reference = reduced.ring_table(
        thinfilm.simulate(Scene(), volume_end=1e-3, progress=False, **REFERENCE_NUMERICS)
    ).radius_pin.values
    for case in SPEED_CASES:
        medians = {name: float(np.median(times[(case, name)])) for name in (*runs, "new to the end")}
        rings = {name: reduced.ring_table(results[(case, name)]).radius_pin.values for name in runs}
        m = min(rings["old"].size, rings["new"].size)
        out[case] = {
            "old_s": medians["old"],
            "new_s": medians["new"],
            "ratio": medians["new"] / medians["old"],
            "new_to_the_end_s": medians["new to the end"],
            "old_steps": int(results[(case, "old")].attrs["steps"]),
            "new_steps": int(results[(case, "new")].attrs["steps"]),
            "new_to_the_end_steps": int(results[(case, "new to the end")].attrs["steps"]),
            "ring_difference": float(np.max(np.abs(rings["new"][:m] - rings["old"][:m]))) if m else math.nan,
            "old_ring_error": _ring_error_against(rings["old"], reference) if case != "pinned" else math.nan,
            "new_ring_error": _ring_error_against(rings["new"], reference) if case != "pinned" else math.nan,
            "times_old": times[(case, "old")],
            "times_new": times[(case, "new")],
        }
    return out


#: the integrators compared by `benchmark_methods`: (label, method, rtol) on the Fig. 2 scene
METHOD_CASES = (
    ("ROS2, rtol 1e-5", "ros2", 1e-5),
    ("ROS2, rtol 1e-6", "ros2", 1e-6),
    ("ROS34PW2, rtol 1e-7", "ros34pw2", 1e-7),
    ("ROS34PW2, rtol 1e-8", "ros34pw2", 1e-8),
)


def benchmark_methods(repeats: int = 3, n_cells: int = 200) -> dict:
    """CPU seconds of the working tree's film on the Fig. 2 scene (to V = 1e-3) with each
    Rosenbrock method of `METHOD_CASES`, interleaved in one process (the shortest of
    `repeats` rounds), with the steps and the largest relative error of rings 2-4 against
    `REFERENCE_NUMERICS` (ROS2). Returns {label: {"cpu_s", "steps", "rejected", "ring_error"}}."""
    scene = Scene()
    thinfilm.simulate(scene, n_cells=32, volume_end=0.5, progress=False)  # loads the kernels
    reference = reduced.ring_table(
        thinfilm.simulate(scene, volume_end=1e-3, progress=False, **REFERENCE_NUMERICS)
    ).radius_pin.values
    times = {label: [] for label, *_ in METHOD_CASES}
    results = {}
    for i in range(repeats):
        cases = METHOD_CASES if i % 2 == 0 else METHOD_CASES[::-1]
        for label, method, rtol in cases:
            start = time.process_time()
            ds = thinfilm.simulate(scene, n_cells=n_cells, rtol=rtol, method=method, volume_end=1e-3, progress=False)
            times[label].append(time.process_time() - start)
            results[label] = ds
    return {
        label: {
            "cpu_s": min(times[label]),
            "steps": int(results[label].attrs["steps"]),
            "rejected": int(results[label].attrs["rejected_steps"]),
            "ring_error": _ring_error_against(reduced.ring_table(results[label]).radius_pin.values, reference),
        }
        for label, *_ in METHOD_CASES
    }


def format_method_benchmark(result: dict) -> str:
    """`benchmark_methods` as a few lines, each with its CPU time relative to the first case."""
    first = next(iter(result.values()))["cpu_s"]
    lines = [
        "Fig. 2 scene to V = 1e-3 by Rosenbrock method (CPU s, shortest of the rounds; ring error"
        f" against ROS2 at N = {REFERENCE_NUMERICS['n_cells']}, rtol = {REFERENCE_NUMERICS['rtol']:g})"
    ]
    for label, r in result.items():
        lines.append(
            f"  {label}: {r['cpu_s']:.2f} s ({r['cpu_s'] / first:.2f} of the first), {r['steps']} steps"
            f" ({r['rejected']} rejected), ring error {r['ring_error']:.1e}"
        )
    return "\n".join(lines)


def _ring_error_against(radii: np.ndarray, reference: np.ndarray, rings: int = 4) -> float:
    """Largest relative error of rings 2..`rings` against the reference run's."""
    m = min(radii.size, reference.size, rings)
    return float(np.max(np.abs(radii[1:m] / reference[1:m] - 1.0))) if m > 1 else math.nan


def format_revision_benchmark(result: dict) -> str:
    """The side-by-side benchmark as a few lines."""
    lines = [
        f"thin film of {result['against']} ({result['against_module']}) against the working tree,"
        f" n_cells = {result['n_cells']}, {result['repeats']} interleaved rounds (median wall time)"
    ]
    for case, (_, fields) in SPEED_CASES.items():
        r = result[case]
        lines.append(
            f"  {case} to V = {fields['volume_end']:g}: old {r['old_s']:.3f} s ({r['old_steps']} steps),"
            f" new {r['new_s']:.3f} s ({r['new_steps']} steps), new/old = {r['ratio']:.3f};"
            f" rings differ by {r['ring_difference']:.1e}; new to the end of drying {r['new_to_the_end_s']:.3f} s"
            f" ({r['new_to_the_end_steps']} steps)"
            + (
                f"; ring error against N = {REFERENCE_NUMERICS['n_cells']}, rtol = {REFERENCE_NUMERICS['rtol']:g}:"
                f" old {r['old_ring_error']:.1e}, new {r['new_ring_error']:.1e}"
                if math.isfinite(r["new_ring_error"])
                else ""
            )
        )
    return "\n".join(lines)


# ----------------------------------------------------------------------------- the film against the FE reference
#: the volumes (V0) at which the pinned drop's profiles are compared
PINNED_VOLUMES = (0.75, 0.5, 0.25)


class FilmProfiles(NamedTuple):
    """The film's pinned drop at some volumes (`film_pinned_profiles`)."""

    heights: np.ndarray  #: cell means of h (R0), one row per volume
    faces: np.ndarray  #: the cell faces (r = xi: the line is held at R0)
    cpu_time: float  #: CPU seconds of the run
    angle_fit: np.ndarray  #: the fitted angle (rad) at each volume


def film_pinned_profiles(
    n_cells: int, rtol: float, volumes=PINNED_VOLUMES, cutoff_height: float = 1e-3, **fields
) -> FilmProfiles:
    """The film's pinned drop (`fem.PINNED_SCENE`) at `volumes`. The run samples every 0.05
    in time, so that V = 1 - t lands on the volumes asked (checked to 1e-9)."""
    start = time.process_time()
    ds = thinfilm.simulate(
        fem.PINNED_SCENE, n_cells=n_cells, rtol=rtol, cutoff_height=cutoff_height,
        volume_end=min(volumes), output_interval=0.05, progress=False, **fields,
    )  # fmt: skip
    cpu = time.process_time() - start
    index = []
    for v in volumes:
        k = int(np.argmin(np.abs(ds.volume.values - v)))
        if abs(float(ds.volume.values[k]) - v) > 1e-9:
            raise ValueError(f"volumes={v!r}: the film's samples miss it (nearest {float(ds.volume.values[k])!r})")
        index.append(k)
    return FilmProfiles(
        ds.film_height.values[index], np.linspace(0.0, 1.0, n_cells + 1), cpu, ds.contact_angle_fit.values[index]
    )


def film_against_fem(
    n_cells=(100, 200, 400, 800, 1600),
    film_rtol: float = 1e-7,
    reference: fem.PinnedDropFE | None = None,
    volumes=PINNED_VOLUMES,
    cutoff_height: float = 1e-3,
    fem_elements: int = 400,
    fem_rtol: float = 1e-9,
) -> xr.Dataset:
    """The film's pinned drop against the finite-element solution: max |h_film - h_fem| over
    the film's cells at each volume, the FE's cell means over the same cells (both are means
    with the weight r, so the difference is the film's error plus the FE's), for each N of
    `n_cells`; the observed order from each pair of grids; and the CPU times."""
    volumes = tuple(float(v) for v in volumes)
    film_pinned_profiles(32, 1e-5, (0.5,))  # loads the film's kernels before any run is timed
    if reference is None:
        reference = fem.pinned_drop(fem_elements, fem_rtol, volumes=volumes, cutoff_height=cutoff_height)
    if not np.allclose(reference.volumes, volumes):
        raise ValueError(f"reference volumes {reference.volumes.tolist()} differ from volumes={list(volumes)}")
    difference = np.zeros((len(n_cells), len(volumes)))
    own = np.full((len(n_cells), len(volumes)), math.nan)
    angles = np.zeros((len(n_cells), len(volumes)))
    cpu = np.zeros(len(n_cells))
    coarser = None
    for i, n in enumerate(n_cells):
        heights, faces, cpu[i], angles[i] = film_pinned_profiles(n, film_rtol, volumes, cutoff_height)
        for k in range(len(volumes)):
            difference[i, k] = float(np.max(np.abs(heights[k] - reference.interval_means(faces, k))))
        if coarser is not None and n == 2 * coarser.shape[1]:
            # the film's own estimate: its cells merged in pairs (means with the weight r)
            # against the coarser grid, |difference| / (2^2 - 1) at its formal order
            merged = np.array([_merged_means(h, faces, coarser.shape[1]) for h in heights])
            own[i] = np.max(np.abs(merged - coarser), axis=1) / 3.0
        coarser = heights
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.array(n_cells[1:], dtype=float) / np.array(n_cells[:-1], dtype=float)
        order = np.log(difference[:-1] / difference[1:]) / np.log(ratio)[:, None]
    return xr.Dataset(
        {
            "max_difference": (("n_cells", "volume"), difference, {
                "units": "R0", "long_name": "max over the film's cells of |h_film - h_fem| (cell means)"}),
            "observed_order": (("n_pair", "volume"), order, {
                "units": "1", "long_name": "log(difference ratio) / log(N ratio) of successive N"}),
            "film_estimate": (("n_cells", "volume"), own, {
                "units": "R0", "long_name": "the film's own estimate: max |h_N - h_N/2| / 3 over the cells of N/2"}),
            "angle_difference": (("n_cells", "volume"), angles - reference.angle_fit[None, :], {
                "units": "rad", "long_name": "film's fitted angle minus the FE's (the same fit, continuous)"}),
            "film_cpu_time": (("n_cells",), cpu, {"units": "s", "long_name": "CPU time of the film's run"}),
        },
        coords={"n_cells": list(n_cells), "volume": list(volumes), "n_pair": list(n_cells[1:])},
        attrs={
            **fem.PINNED_SCENE.as_attrs(), "film_rtol": film_rtol, "cutoff_height": cutoff_height,
            "fem_elements": reference.n_elements, "fem_rtol": reference.rtol, "fem_cpu_time": reference.cpu_time,
        },
    )  # fmt: skip


def _merged_means(heights: np.ndarray, faces: np.ndarray, coarse: int) -> np.ndarray:
    """Cell means (weight r) of `heights` on `faces` merged onto `coarse` equal cells."""
    n = heights.size
    if n % coarse:
        raise ValueError(f"n_cells={n} is not a multiple of the common grid's {coarse}")
    area = 0.5 * (faces[1:] ** 2 - faces[:-1] ** 2)
    return (heights * area).reshape(coarse, -1).sum(axis=1) / area.reshape(coarse, -1).sum(axis=1)


def _series_errors(values: np.ndarray, ratio: float, formal: float):
    """Each level's max distance from the series' own Richardson extrapolation (per cell), the
    finest's the estimate itself; the median observed order; and the extrapolation."""
    extrapolated, error, order, _ = estimate(values, ratio, formal)
    errors = np.max(np.abs(values - extrapolated), axis=1)
    errors[-1] = float(np.max(error))
    finite = order[np.isfinite(order)]
    return errors, float(np.median(finite)) if finite.size else math.nan, extrapolated


def pinned_work_precision(
    n_cells=(25, 50, 100, 200),
    rtols=(1e-4, 1e-5, 1e-6, 1e-7),
    fixed_rtol: float = 1e-7,
    fixed_cells: int = 100,
    fem_elements=(50, 100, 200),
    fem_rtol: float = 1e-9,
    volume: float = 0.25,
    progress=None,
) -> xr.Dataset:
    """The pinned drop's work-precision: h at `volume`, estimated error against CPU time, for
    the film refining N (at `fixed_rtol`), refining rtol (at `fixed_cells`), and the
    finite-element reference refining its elements (at `fem_rtol`).

    Every profile is compared as cell means (weight r) on the coarsest grid of `n_cells`;
    each series' error is its max distance from its own Richardson extrapolation (formal
    orders 2 in N, 1 in rtol, 3 for the P2 elements), the finest level's the estimate. The
    film's runs are also measured against the FE's extrapolation (``error_against_fem``):
    an external check of the film's estimates.
    """
    film_pinned_profiles(32, 1e-5, (0.5,))  # loads the film's kernels before any run is timed
    common = int(n_cells[0])
    faces_common = np.linspace(0.0, 1.0, common + 1)
    rows = []
    fe_values, fe_cpu = [], []
    for n in fem_elements:
        run = fem.pinned_drop(n, fem_rtol, volumes=(volume,))
        fe_values.append(run.interval_means(faces_common))
        fe_cpu.append(run.cpu_time)
        if progress is not None:
            progress.update()
    fe_errors, fe_order, fe_reference = _series_errors(np.array(fe_values), 2.0, 3.0)
    for k, n in enumerate(fem_elements):
        rows.append(("fem", float(n), fe_cpu[k], fe_errors[k], fe_order, math.nan))
    for refine, levels in (("n_cells", tuple(n_cells)), ("rtol", tuple(rtols))):
        values, cpu = [], []
        for level in levels:
            n, rtol = (int(level), fixed_rtol) if refine == "n_cells" else (fixed_cells, float(level))
            heights, faces, seconds, _ = film_pinned_profiles(n, rtol, (volume,))
            values.append(_merged_means(heights[0], faces, common))
            cpu.append(seconds)
            if progress is not None:
                progress.update()
        values = np.array(values)
        ratio = 2.0 if refine == "n_cells" else float(levels[0] / levels[1])
        errors, order, _ = _series_errors(values, ratio, 2.0 if refine == "n_cells" else 1.0)
        against = np.max(np.abs(values - fe_reference), axis=1)
        for k, level in enumerate(levels):
            rows.append((f"film {refine}", float(level), cpu[k], errors[k], order, against[k]))
    series, level, cpu, errors, order, against = map(np.array, zip(*rows))
    point = ("pinned_point",)
    return xr.Dataset(
        {
            "estimated_error": (point, errors, {"units": "R0", "long_name": (
                f"max |h - h_extrapolated| of the cell means at V = {volume:g}, by the series' own refinement")}),
            "error_against_fem": (point, against, {"units": "R0", "long_name": (
                "max |h_film - h_fem| of the cell means, against the FE's extrapolation")}),
            "cpu_time": (point, cpu, {"units": "s", "long_name": "CPU time of one run"}),
            "observed_order": (point, order, {"units": "1", "long_name": "median observed order of the series"}),
        },
        coords={"series": (point, series.astype(str)), "level": (point, level)},
        attrs={
            **fem.PINNED_SCENE.as_attrs(), "volume": volume, "common_cells": common, "fixed_rtol": fixed_rtol,
            "fixed_cells": fixed_cells, "fem_rtol": fem_rtol,
        },
    )  # fmt: skip


def format_film_against_fem(ds: xr.Dataset) -> str:
    """`film_against_fem` as lines of text."""
    volumes = ", ".join(f"{v:g}" for v in ds.volume.values)
    lines = [
        f"film (rtol {ds.attrs['film_rtol']:g}, cut-off {ds.attrs['cutoff_height']:g}) against the FE"
        f" ({ds.attrs['fem_elements']} elements, rtol {ds.attrs['fem_rtol']:g}, {ds.attrs['fem_cpu_time']:.2f} s CPU),"
        f" max |h_film - h_fem| over the cells at V = {volumes}; the film's own estimate; order"
    ]
    for i, n in enumerate(ds.n_cells.values):
        diffs = ", ".join(f"{d:.3e}" for d in ds.max_difference.values[i])
        own = ", ".join(f"{d:.2e}" for d in ds.film_estimate.values[i])
        order = "" if i == 0 else "; order " + ", ".join(f"{p:.2f}" for p in ds.observed_order.values[i - 1])
        angle = ", ".join(f"{d:+.1e}" for d in ds.angle_difference.values[i])
        lines.append(
            f"  N = {n}: {diffs}; own estimate {own}{order}; fitted angle - FE's {angle}; "
            f"{ds.film_cpu_time.values[i]:.2f} s CPU"
        )
    return "\n".join(lines)


def fem_against_film_cost(n_elements=(200, 400), n_cells: int = 200, rtol: float = 1e-7, repeats: int = 3) -> dict:
    """CPU seconds of the FE pinned drop to V = 0.25 at `n_elements` and of the film at
    `n_cells`, both at `rtol`, interleaved in one process (the least of `repeats`)."""
    film_pinned_profiles(32, 1e-5, (0.5,))  # loads the film's kernels
    times = {("fem", n): [] for n in n_elements} | {("film", n_cells): []}
    for _ in range(repeats):
        for n in n_elements:
            times[("fem", n)].append(fem.pinned_drop(n, rtol, volumes=(0.25,)).cpu_time)
        times[("film", n_cells)].append(film_pinned_profiles(n_cells, rtol, (0.25,)).cpu_time)
    return {key: min(value) for key, value in times.items()}
