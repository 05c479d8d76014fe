"""Tests of `reduced.sweep`: results per point, bad input, failures, resume, dask."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest
import threadpoolctl
import xarray as xr

import reduced
import reduced.sweeps.driver as sweep_driver
from reduced import Outcome, sweep
from reduced.contract import MIN_SOLUTE, RESOLUTION, innermost_ring, visible_rings
from reduced.sweeps import StoreMismatchError, SweepModel, WorkerDiedError, journal_path

# the grids span the creeping region of the paper's alpha = 100 on purpose: its CreepWarning
# is part of these scenes, not of what the tests check
pytestmark = pytest.mark.filterwarnings("ignore::reduced.theory.CreepWarning")

RATIOS = np.linspace(0.0, 1.0, 6)
K_EV = np.geomspace(1e-5, 1e-1, 5)
LOG_ENV = "MULTIRING_TEST_SWEEP_LOG"


# Runners are module-level so that worker processes can unpickle them. They log each point
# they run to the file named by $MULTIRING_TEST_SWEEP_LOG (inherited by forked workers).
def _log(scene):
    path = os.environ.get(LOG_ENV)
    if path:
        with open(path, "a") as f:
            f.write(f"{scene.theta_r!r} {scene.k_ev!r}\n")


def counting_runner(scene, numerics):
    _log(scene)
    return reduced.run_summary(scene, numerics)


def raising_runner(scene, numerics):
    """Raises where theta_r / theta_e = 0.4, i.e. on a whole row of the grid."""
    if abs(scene.theta_r / scene.theta_e - 0.4) < 1e-12:
        raise ArithmeticError(f"refusing theta_r={scene.theta_r!r}")
    return reduced.run_summary(scene, numerics)


class Interrupt:
    after = 10


def interrupting_runner(scene, numerics):
    """Acts like Ctrl-C on its `Interrupt.after`-th call."""
    Interrupt.after -= 1
    if Interrupt.after < 0:
        raise KeyboardInterrupt
    return counting_runner(scene, numerics)


def slow_runner(scene, numerics):
    time.sleep(0.003)
    return counting_runner(scene, numerics)


def logged_points(path) -> list[tuple[float, float]]:
    if not Path(path).exists():
        return []
    return [tuple(float(x) for x in line.split()) for line in Path(path).read_text().splitlines()]


def grid_points(ds) -> set[tuple[float, float]]:
    theta_r = ds["theta_r"].values
    return {(float(tr), float(k)) for tr in theta_r for k in ds["k_ev"].values}


def assert_bitwise_equal(a: xr.Dataset, b: xr.Dataset):
    assert a.identical(b)
    for name in a.variables:
        assert a[name].dtype == b[name].dtype, name
        if a[name].dtype.kind in "fiu":
            assert a[name].values.tobytes() == b[name].values.tobytes(), name


@pytest.fixture
def run_log(tmp_path, monkeypatch):
    path = tmp_path / "runs.log"
    monkeypatch.setenv(LOG_ENV, str(path))
    return path


@pytest.fixture(scope="module")
def reference():
    """The test grid run in this process, point by point."""
    return sweep(reduced.Scene(), theta_r_ratio=RATIOS, k_ev=K_EV, workers=1, progress=False)


# -- results --------------------------------------------------------------------------------
def test_points_equal_single_runs(reference):
    """Every point holds exactly what run_summary and the theory give for its scene."""
    ds = reference
    assert ds["ring_count"].dims == ("theta_r_ratio", "k_ev")
    for i, ratio in enumerate(RATIOS):
        for j, k_ev in enumerate(K_EV):
            scene = reduced.Scene(theta_r=ratio * 0.4, k_ev=k_ev)
            point = ds.isel(theta_r_ratio=i, k_ev=j)
            run = reduced.run_summary(scene)
            assert point["outcome"] == run["outcome"]
            assert point["ring_count"] == run["ring_count"]
            assert point["stick_phase_count"] == run["stick_phase_count"]
            assert str(point["outcome_message"].values) == run["outcome_message"]
            np.testing.assert_array_equal(point["drying_time"], run["drying_time"])
            np.testing.assert_array_equal(point["innermost_ring_radius"], run["innermost_ring_radius"])
            n = min(run["stick_phase_count"], ds.sizes["ring"])
            np.testing.assert_array_equal(point["radius_pin"][:n], run["radius_pin"][:n])
            np.testing.assert_array_equal(point["solute_fraction"][:n], run["solute_fraction"][:n])
            np.testing.assert_array_equal(point["visible"][:n], run["visible"][:n])
            assert np.isnan(point["radius_pin"][n:]).all()
            assert point["multiring_theory"] == reduced.theory.multiring_possible(scene)
            np.testing.assert_array_equal(
                point["innermost_ring_radius_theory"], reduced.theory.innermost_ring_radius(scene)
            )
            assert point["critical_k_ev"] == reduced.theory.critical_k_ev(scene)
    np.testing.assert_array_equal(ds["theta_r"], RATIOS * 0.4)
    assert ds.attrs["scene_C"] == reduced.DEFAULT_C
    assert "assumed" in ds.attrs["C_source"]
    assert ds.attrs["multiring_version"] == reduced.__version__
    assert ds.attrs["numerics_rtol"] == reduced.Numerics().rtol
    # the axes are indexed: a point can be selected by value
    assert int(ds["ring_count"].sel(theta_r_ratio=0.4, k_ev=1e-3)) == ds["ring_count"].values[2, 2]


def test_parallel_equals_serial(reference):
    ds = sweep(reduced.Scene(), theta_r_ratio=RATIOS, k_ev=K_EV, workers=2, batch_size=4, progress=False)
    assert_bitwise_equal(ds, reference)


def test_max_rings_truncates_the_ring_table_only():
    ds = sweep(reduced.Scene(), theta_r_ratio=[0.9], k_ev=[1e-5], max_rings=5, workers=1)
    full = reduced.run_summary(reduced.Scene(theta_r=0.9 * 0.4, k_ev=1e-5))
    assert ds.sizes["ring"] == 5
    assert ds["ring_count"].item() == full["ring_count"] > 5
    np.testing.assert_array_equal(ds["radius_pin"].values.ravel(), full["radius_pin"][:5])


def test_progress_bar_shows_rate_and_time_left(capsys):
    sweep(reduced.Scene(), k_ev=K_EV, workers=1, progress=True, batch_size=1)
    err = capsys.readouterr().err
    assert "reduced sweep" in err  # names the model
    assert "scene/s" in err and "5/5" in err and "<" in err  # counts scenes: "[elapsed<remaining, rate]"
    sweep(reduced.Scene(), k_ev=K_EV, workers=1, progress=False)
    assert capsys.readouterr().err == ""


# -- bad input: rejected before any run ---------------------------------------------------------
@pytest.mark.parametrize(
    "axes, words",
    [
        ({"theta_x": [0.1]}, "unknown sweep axis 'theta_x'"),
        ({"k_ev": []}, "axis 'k_ev' is empty"),
        ({"k_ev": 1e-3}, "one-dimensional sequence"),
        ({"k_ev": [1e-3, -1e-3]}, "k_ev=-0.001 is outside"),
        ({"theta_r_ratio": [0.5, 1.5]}, "outside the allowed range [0, 1]"),
        ({"theta_e": [0.3, 0.5]}, "theta_0=0.4 is outside"),  # theta_0 > theta_e at 0.3
        ({"theta_r": [0.1], "theta_r_ratio": [0.5]}, "give one of them"),
        ({"k_ev": [1e-3, 1e-3]}, "repeats values"),
        ({"alpha": [1.0, float("inf")], "friction": ["two-state", "constant"]}, "alpha=inf"),
        ({}, "at least one axis"),
    ],
)
def test_bad_axes_fail_before_any_run(axes, words, run_log, tmp_path):
    store = tmp_path / "bad.nc"
    with pytest.raises(ValueError) as info:
        sweep(reduced.Scene(), store=store, runner=counting_runner, **axes)
    assert words in str(info.value)
    assert logged_points(run_log) == []
    assert not store.exists() and not journal_path(store).exists()


def test_bad_options_fail_before_any_run(run_log):
    bad = [
        {"workers": 0},
        {"max_rings": -1},
        {"batch_size": 0},
        {"scheduler": 8786},
        {"timeout": 0.0},
        {"memory_limit": -1.0},
        {"numerics": "fast"},
        {"runner": "run_summary"},
    ]
    for options in bad:
        ((name, value),) = options.items()
        with pytest.raises(ValueError, match=f"^{re.escape(f'{name}={value!r}')}"):  # names the option and value
            sweep(reduced.Scene(), k_ev=K_EV, **{"runner": counting_runner, **options})
    assert logged_points(run_log) == []


def empty_runner(scene, numerics):
    return {}


def test_a_progress_that_is_not_a_switch_and_a_runner_breaking_the_contract_name_the_argument(run_log):
    with pytest.raises(TypeError, match=r"^progress='x' must be True, False, None"):
        sweep(reduced.Scene(), k_ev=K_EV, runner=counting_runner, progress="x")
    assert logged_points(run_log) == []  # refused before any run
    with pytest.raises(ValueError, match=r"^runner=empty_runner returned a dict without 'outcome', 'outcome_message'"):
        sweep(reduced.Scene(), k_ev=K_EV, workers=1, runner=empty_runner, progress=False)
    with pytest.raises(TypeError, match=r"^runner=.*<lambda> returned int; it must return a dict"):
        sweep(reduced.Scene(), k_ev=K_EV, workers=1, runner=lambda scene, numerics: 3, progress=False)


def _children(pid: int) -> set[int]:
    """The pids of the child processes of `pid` (Linux)."""
    try:
        return {int(c) for c in Path(f"/proc/{pid}/task/{pid}/children").read_text().split()}
    except FileNotFoundError:
        return set()


@pytest.mark.skipif(not Path("/proc/self/task").exists(), reason="finds the workers through Linux's /proc")
def test_the_workers_end_with_their_parent_also_on_sigkill():
    """The parent of a parallel sweep killed with SIGKILL (it cannot stop its workers): they end too, within seconds."""
    script = textwrap.dedent(
        f"""
        import numpy as np, reduced, sys
        sys.path.insert(0, {str(Path(__file__).parent)!r})
        from test_sweep import slow_runner
        reduced.sweep(reduced.Scene(), workers=2, batch_size=4, runner=slow_runner, progress=False,
                      theta_r_ratio=np.linspace(0, 1, 100), k_ev=np.geomspace(1e-5, 1e-1, 100))
        """
    )
    root = Path(__file__).parents[2]
    env = {**os.environ, "PYTHONPATH": str(root), LOG_ENV: os.devnull}
    proc = subprocess.Popen([sys.executable, "-c", script], cwd=root, env=env)
    deadline = time.monotonic() + 60
    while len(workers := _children(proc.pid)) < 2:
        assert proc.poll() is None, "the sweep ended before it could be killed"
        assert time.monotonic() < deadline, "no workers started"
        time.sleep(0.05)
    time.sleep(0.5)  # the workers are running batches
    proc.kill()
    proc.wait()
    deadline = time.monotonic() + 5
    while alive := {w for w in workers if Path(f"/proc/{w}").exists() and _state(w) != "Z"}:
        assert time.monotonic() < deadline, f"workers {sorted(alive)} outlived their parent by 5 s"
        time.sleep(0.05)


def _state(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (FileNotFoundError, IndexError):
        return "gone"


# -- failing points ----------------------------------------------------------------------------
def test_a_raising_run_is_recorded_and_the_sweep_goes_on(reference):
    ds = sweep(reduced.Scene(), theta_r_ratio=RATIOS, k_ev=K_EV, workers=2, batch_size=3, runner=raising_runner)
    bad = ds.sel(theta_r_ratio=0.4)
    assert (bad["outcome"] == Outcome.RAISED).all()
    assert all(str(m).startswith("ArithmeticError: refusing theta_r=") for m in bad["outcome_message"].values)
    assert (bad["ring_count"] == -1).all() and bad["drying_time"].isnull().all()
    # the Eq. 17 columns do not depend on the run
    xr.testing.assert_equal(bad["critical_k_ev"], reference["critical_k_ev"].sel(theta_r_ratio=0.4))
    good = RATIOS[np.abs(RATIOS - 0.4) > 1e-12]
    for name in ("ring_count", "drying_time", "radius_pin", "outcome_message"):
        xr.testing.assert_equal(ds[name].sel(theta_r_ratio=good), reference[name].sel(theta_r_ratio=good))


# -- the store: resume and reuse -----------------------------------------------------------------
def test_resume_after_interrupt_runs_only_the_missing_points(tmp_path, run_log, monkeypatch):
    monkeypatch.setattr(sweep_driver, "SAVE_INTERVAL", 0.0)  # save every batch
    store = tmp_path / "map.nc"
    axes = dict(theta_r_ratio=RATIOS, k_ev=K_EV)
    Interrupt.after = 17
    with pytest.raises(KeyboardInterrupt):
        sweep(reduced.Scene(), store=store, workers=1, batch_size=4, runner=interrupting_runner, **axes)
    assert not store.exists()
    parts = sorted(journal_path(store).glob("part-*.nc"))
    saved = set()
    for part in parts:
        with xr.open_dataset(part) as p:
            saved |= set(p["point"].values.tolist())
    assert len(saved) == 16  # four whole batches; the fifth was cut short
    first_run = logged_points(run_log)
    assert len(first_run) == 17  # the 18th call was the interrupt
    run_log.unlink()

    Interrupt.after = 10**9
    ds = sweep(reduced.Scene(), store=store, workers=2, batch_size=4, runner=interrupting_runner, **axes)
    second_run = logged_points(run_log)
    shape = (RATIOS.size, K_EV.size)
    saved_points = {(float(RATIOS[i] * 0.4), float(K_EV[j])) for i, j in (np.unravel_index(p, shape) for p in saved)}
    assert len(second_run) == len(set(second_run)) == RATIOS.size * K_EV.size - len(saved)
    assert saved_points.isdisjoint(second_run)
    assert saved_points | set(second_run) == grid_points(ds)
    assert store.exists() and not journal_path(store).exists()

    uninterrupted = sweep(reduced.Scene(), workers=1, runner=interrupting_runner, **axes)
    assert_bitwise_equal(ds, uninterrupted)
    # a finished store is read, not run again
    run_log.unlink()
    again = sweep(reduced.Scene(), store=store, runner=interrupting_runner, **axes)
    assert logged_points(run_log) == []
    assert_bitwise_equal(again, uninterrupted)


def test_resume_after_the_process_is_killed(tmp_path, run_log):
    """SIGKILL of a parallel sweep (parent and workers) in the middle; then resume."""
    store = tmp_path / "killed.nc"
    script = textwrap.dedent(
        f"""
        import numpy as np, reduced, sys
        sys.path.insert(0, {str(Path(__file__).parent)!r})
        from test_sweep import slow_runner
        import reduced.sweeps.driver as m
        m.SAVE_INTERVAL = 0.2
        m.sweep(reduced.Scene(), store={str(store)!r}, workers=2, batch_size=8, runner=slow_runner,
                theta_r_ratio=np.linspace(0, 1, 20), k_ev=np.geomspace(1e-5, 1e-1, 20))
        """
    )
    root = Path(__file__).parents[2]
    proc = subprocess.Popen(
        [sys.executable, "-c", script],
        cwd=root,
        start_new_session=True,
        env={**os.environ, "PYTHONPATH": str(root)},
    )
    deadline = time.monotonic() + 60
    while len(list(journal_path(store).glob("part-*.nc"))) < 2:
        assert proc.poll() is None, "the sweep ended before it could be killed"
        assert time.monotonic() < deadline
        time.sleep(0.02)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    assert not store.exists()
    saved = set()
    for part in journal_path(store).glob("part-*.nc"):
        with xr.open_dataset(part) as p:
            saved |= set(p["point"].values.tolist())
    assert 0 < len(saved) < 400
    run_log.unlink()

    axes = dict(theta_r_ratio=np.linspace(0, 1, 20), k_ev=np.geomspace(1e-5, 1e-1, 20))
    ds = sweep(reduced.Scene(), store=store, workers=2, runner=slow_runner, **axes)
    second_run = logged_points(run_log)
    assert len(second_run) == len(set(second_run)) == 400 - len(saved)
    theta_r, k_ev = ds["theta_r"].values, ds["k_ev"].values
    saved_points = {(float(theta_r[i]), float(k_ev[j])) for i, j in (divmod(p, 20) for p in saved)}
    assert saved_points.isdisjoint(second_run)
    assert_bitwise_equal(ds, sweep(reduced.Scene(), workers=1, runner=slow_runner, **axes))


def test_a_store_of_another_sweep_is_refused(tmp_path):
    store = tmp_path / "map.nc"
    sweep(reduced.Scene(), store=store, k_ev=K_EV, workers=1)
    with pytest.raises(StoreMismatchError, match="other values of axis 'k_ev'"):
        sweep(reduced.Scene(), store=store, k_ev=K_EV[:3], workers=1)
    with pytest.raises(StoreMismatchError, match="scene_alpha"):
        sweep(reduced.Scene(alpha=10.0), store=store, k_ev=K_EV, workers=1)


# -- dask ---------------------------------------------------------------------------------------
def test_dask_cluster_gives_bitwise_the_local_result(reference):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0") as cluster:
        with distributed.Client(cluster) as client:
            by_client = sweep(reduced.Scene(), theta_r_ratio=RATIOS, k_ev=K_EV, scheduler=client, batch_size=4)
        by_address = sweep(reduced.Scene(), theta_r_ratio=RATIOS, k_ev=K_EV, scheduler=cluster.scheduler_address)
    assert_bitwise_equal(by_client, reference)
    assert_bitwise_equal(by_address, reference)


def test_unreachable_scheduler_fails_within_the_timeout(run_log):
    pytest.importorskip("distributed")
    start = time.monotonic()
    with pytest.raises(ConnectionError, match=r"no dask scheduler answered at 'tcp://127.0.0.1:9' within 2 s"):
        sweep(reduced.Scene(), k_ev=K_EV, scheduler="tcp://127.0.0.1:9", timeout=2.0, runner=counting_runner)
    assert time.monotonic() - start < 2.0 + 5.0
    assert logged_points(run_log) == []


def dying_runner(scene, numerics):
    """Ends its process abruptly at theta_r = 0.16 while $MULTIRING_TEST_SWEEP_DIE is set."""
    if os.environ.get("MULTIRING_TEST_SWEEP_DIE") and scene.theta_r == 0.4 * 0.4:
        os._exit(9)
    return counting_runner(scene, numerics)


def test_a_worker_that_dies_stops_the_sweep_and_it_resumes(tmp_path, run_log, monkeypatch):
    monkeypatch.setattr(sweep_driver, "SAVE_INTERVAL", 0.0)
    store = tmp_path / "map.nc"
    axes = dict(theta_r_ratio=RATIOS, k_ev=K_EV)
    monkeypatch.setenv("MULTIRING_TEST_SWEEP_DIE", "1")
    with pytest.raises(WorkerDiedError, match="run the same sweep again"):
        sweep(reduced.Scene(), store=store, workers=2, batch_size=2, runner=dying_runner, **axes)
    monkeypatch.delenv("MULTIRING_TEST_SWEEP_DIE")
    saved = set()
    for part in journal_path(store).glob("part-*.nc"):
        with xr.open_dataset(part) as p:
            saved |= set(p["point"].values.tolist())
    assert len(saved) < RATIOS.size * K_EV.size
    run_log.unlink()
    ds = sweep(reduced.Scene(), store=store, workers=2, runner=dying_runner, **axes)
    assert len(logged_points(run_log)) == RATIOS.size * K_EV.size - len(saved)
    for name in ("ring_count", "radius_pin", "drying_time", "outcome_message"):
        xr.testing.assert_equal(ds[name], sweep(reduced.Scene(), workers=1, **axes)[name])


def _busy_cpu_seconds() -> float:
    """CPU seconds all processes of the machine have used (Linux), else 0."""
    try:
        fields = [int(x) for x in Path("/proc/stat").read_text().split("\n")[0].split()[1:]]
    except OSError:
        return 0.0
    return (sum(fields) - fields[3] - fields[4]) / os.sysconf("SC_CLK_TCK")


def _own_cpu_seconds() -> float:
    import resource

    own = resource.getrusage(resource.RUSAGE_SELF)
    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


@pytest.mark.slow
def test_the_200_by_200_map_in_30_s_and_bitwise_on_dask():
    """The issue's target map: under 30 s on two local processes; dask gives the same bits.

    The wall-clock bound is asserted when the machine is otherwise idle; when other
    processes take CPU meanwhile, the bound is on the work instead: its CPU time over the
    two cores.
    """
    distributed = pytest.importorskip("distributed")
    axes = dict(theta_r_ratio=np.linspace(0, 1, 200), k_ev=np.geomspace(1e-5, 1e-1, 200))
    busy, own, start = _busy_cpu_seconds(), _own_cpu_seconds(), time.perf_counter()
    local = sweep(reduced.Scene(), workers=2, **axes)
    elapsed = time.perf_counter() - start
    work = _own_cpu_seconds() - own
    others = max(0.0, (_busy_cpu_seconds() - busy) - work) / elapsed  # cores used by others
    assert work / 2 < 30.0
    if others < 0.2:
        assert elapsed < 30.0
    assert reduced.contract.succeeded(local["outcome"]).all()  # every run completed
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0") as cluster:
        with distributed.Client(cluster) as client:
            on_dask = sweep(reduced.Scene(), scheduler=client, **axes)
    assert_bitwise_equal(on_dask, local)


def test_derived_and_string_axes_round_trip_through_the_store(tmp_path):
    """theta_e swept with theta_0 = theta_e (theta_0_ratio = 1) and both friction rules."""
    store = tmp_path / "axes.nc"
    axes = dict(theta_e=[0.2, 0.3], theta_0_ratio=[1.0], theta_r_ratio=[0.5], friction=["two-state", "constant"])
    ds = sweep(reduced.Scene(), store=store, workers=1, **axes)
    assert ds["ring_count"].dims == ("theta_e", "theta_0_ratio", "theta_r_ratio", "friction")
    np.testing.assert_array_equal(ds["theta_0"].values.ravel(), [0.2, 0.3])
    for theta_e in (0.2, 0.3):
        for friction in ("two-state", "constant"):
            scene = reduced.Scene(theta_e=theta_e, theta_0=theta_e, theta_r=0.5 * theta_e, friction=friction)
            point = ds.sel(theta_e=theta_e, friction=friction).squeeze()
            run = reduced.run_summary(scene)
            assert point["ring_count"] == run["ring_count"]
            assert point["stick_phase_count"] == run["stick_phase_count"]
            assert point["drying_time"] == run["drying_time"]
    with xr.open_dataset(store) as stored:
        assert_bitwise_equal(stored.load(), ds)


def test_without_dask_a_scheduler_asks_for_the_extra(monkeypatch, run_log):
    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed -> ImportError
    with pytest.raises(ImportError, match=r"pip install 'multiring\[dask\]'"):
        sweep(reduced.Scene(), k_ev=K_EV, scheduler="tcp://127.0.0.1:8786", runner=counting_runner)
    assert logged_points(run_log) == []


# -- the compiled batch path ----------------------------------------------------------------------
def per_point_summary(scene, numerics):
    """`run_summary` under another name: the sweep takes its per-point Python path."""
    return reduced.run_summary(scene, numerics)


# Edge cases: alpha = 0 (no stick state), creeping lines (alpha = 1 at small k_ev), truly
# pinned lines (alpha = inf), theta_R = 0 and theta_R at and next to theta_e, accumulation
# to R_S, constant friction, theta_0 below theta_e; and numerics under which runs fail.
EDGE_GRIDS = [
    (
        reduced.Scene(),
        dict(
            theta_r_ratio=[0.0, 0.2, 0.5, 0.9, 0.999999, 1.0], k_ev=[1e-6, 1e-4, 1e-2], alpha=[0.0, 1.0, 100.0, np.inf]
        ),
        reduced.Numerics(),
    ),
    (
        reduced.Scene(theta_0=0.3),
        dict(theta_e=[0.3, 0.6], theta_r_ratio=[0.3, 0.8], friction=["two-state", "constant"], alpha=[0.0, 5.0]),
        reduced.Numerics(),
    ),
    (reduced.Scene(), dict(theta_r_ratio=[0.0, 0.3, 0.9, 1.0], k_ev=[1e-5, 1e-3]), reduced.Numerics(max_steps=200)),
    # five events: the cycles beyond the limit averaged; two: the limit reached before one full cycle
    (reduced.Scene(), dict(theta_r_ratio=[0.3, 0.9], k_ev=[1e-5, 1e-3]), reduced.Numerics(max_events=5)),
    (reduced.Scene(), dict(theta_r_ratio=[0.3, 0.9], k_ev=[1e-5, 1e-3]), reduced.Numerics(max_events=2)),
    (reduced.Scene(), dict(theta_r_ratio=[0.0, 0.3, 0.9], k_ev=[1e-5, 1e-1]), reduced.Numerics(rtol=1e-2, atol=1e-2)),
    # at rtol 1e-2 the pinning line's late slips (k_ev = 4.6e-8) broke the invariants:
    # integrated again at rtol 1e-3 (`reduced.kernel.integrate_checked`)
    (
        reduced.Scene(theta_0=0.4247201027513601, theta_e=0.7741336752176455, theta_r=0.43534247795626246),
        dict(k_ev=[4.58445186671272e-08, 1e-3], alpha=[np.inf]),
        reduced.Numerics(rtol=1e-2, atol=1e-4),
    ),
]


def _batch_of(grid, numerics, max_rings):
    from reduced.sweeps.results import _Task

    return _Task(grid, numerics, reduced.run_summary, max_rings, np.arange(grid.size))


@pytest.mark.parametrize("base, axes, numerics", EDGE_GRIDS)
def test_compiled_batches_equal_run_summary_per_point(base, axes, numerics):
    """Every variable of a batch, bit for bit, from compiled code and from run_summary and the theory."""
    from reduced.sweeps.results import COMPILED_CPU_KEY, _run_compiled, _run_per_point

    grid = reduced.sweeps.make_grid(base, axes)
    for max_rings in (None, 3):
        task = _batch_of(grid, numerics, max_rings)
        compiled, per_point = _run_compiled(task), _run_per_point(task)
        assert compiled.pop(COMPILED_CPU_KEY) >= 0.0  # the batch's own timing, not a result
        assert compiled.keys() == per_point.keys()
        for name, values in per_point.items():
            assert compiled[name].dtype == values.dtype, name
            assert compiled[name].shape == values.shape, name
            if values.dtype.kind == "O":
                assert list(compiled[name]) == list(values), name
            else:
                assert compiled[name].tobytes() == values.tobytes(), name


def test_the_edge_grids_reach_every_outcome_and_creep():
    """The grids above do hold what they are for (so the equality covers it)."""
    from reduced.sweeps.results import _run_compiled

    outcomes, creeping, no_rings, accumulated, at_limit, retried = set(), 0, 0, 0, 0, 0
    for base, axes, numerics in EDGE_GRIDS:
        batch = _run_compiled(_batch_of(reduced.sweeps.make_grid(base, axes), numerics, None))
        outcomes |= set(batch["outcome"].tolist())
        at_limit += sum("beyond the limit of switching events" in m for m in batch["outcome_message"])
        retried += sum("integrated again with rtol and atol tightened" in m for m in batch["outcome_message"])
        creeping += int(batch["line_creeps"].sum())
        no_rings += int((batch["ring_count"] == 0).sum())
        accumulated += int(np.isfinite(batch["innermost_ring_radius"]).sum())
    expected = {Outcome.COMPLETED, Outcome.ACCUMULATED, Outcome.MAX_STEPS, Outcome.MAX_EVENTS}
    assert expected <= outcomes
    assert creeping > 0 and no_rings > 0 and accumulated > 0 and at_limit > 0 and retried > 0


def test_compiled_visible_rings_per_point_are_those_of_each_points_stick_phases():
    """`_batch.summarise_rings` on many points' stick phases, flat, against `visible_rings` of each point alone.

    The rule itself is checked against its definition in `tests/reduced/test_contract.py`.
    """
    from reduced.sweeps import _batch

    rng = np.random.default_rng(3)
    pins, depins, solutes, counts, r_acc = [], [], [], [], []
    for i in range(400):
        n = int(rng.integers(0, 12))
        # radii falling inwards, some closer than the resolution, some bands wide (smears)
        steps = rng.choice([RESOLUTION * 0.5, RESOLUTION, 0.01, 0.1], size=n) * rng.uniform(0.5, 1.5, size=n)
        radius_pin = np.clip(1.0 - np.cumsum(steps), 1e-4, None)
        band = rng.choice([0.0, 1e-4, 0.05], size=n)
        solute = rng.choice([0.0, MIN_SOLUTE * 0.5, MIN_SOLUTE, 1e-3], size=n)
        pins.append(radius_pin)
        depins.append(radius_pin - band)
        solutes.append(solute)
        counts.append(n)
        r_acc.append(np.nan if i % 3 else 0.123)
    offsets = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
    flat = [np.concatenate(v) for v in (pins, depins, solutes)]
    ring_count, innermost, visible = _batch.summarise_rings(*flat, offsets, np.array(r_acc), MIN_SOLUTE, RESOLUTION)
    for i in range(len(counts)):
        expected = visible_rings(pins[i], depins[i], solutes[i])
        np.testing.assert_array_equal(visible[offsets[i] : offsets[i + 1]], expected.astype(float))
        assert ring_count[i] == expected.sum()
        np.testing.assert_array_equal(innermost[i], innermost_ring(pins[i], expected, r_acc[i]))
    assert 0 < visible.mean() < 1  # both kinds occur


def test_compiled_theory_equals_the_papers_formulas_at_random_scenes():
    """Eqs. 16, 17, 20, 21 and the creep test of the compiled sweep at 300 random scenes against the formulas."""
    from reduced.sweeps import _batch

    rng = np.random.default_rng(5)
    n = 300
    theta_e = rng.uniform(0.05, 0.95, n)
    theta_0 = theta_e * rng.uniform(0.2, 1.0, n)
    theta_r = theta_e * rng.choice([0.0, 0.5, 1.0, rng.uniform()], n)
    k_ev = 10 ** rng.uniform(-6, -1, n)
    C = rng.uniform(1.0, 20.0, n)
    alpha = rng.choice([0.0, 1.0, 30.0, np.inf], n)
    q = reduced.kernel.numerics_vector(reduced.Numerics(max_steps=50))
    friction, stick = _batch.friction_columns(np.full(n, "two-state"), alpha)
    floats, ints, *_ = _batch.run_points(theta_0, theta_e, theta_r, k_ev, C, friction, stick, q)
    # Eq. 17; Eq. 19's g with V0/R0^3 = pi theta_0 / 4; Eqs. 20, 21; Eq. 16 at the worst angle
    critical = theta_r**2 * (theta_e**2 - theta_r**2) / (C * (theta_0 / np.sqrt(2 * np.pi)) ** (2 / 3) * theta_e**3)
    v_factor = (np.pi * theta_0 / 4) ** (2 / 3)
    multiring = (0 < theta_r) & (theta_r < theta_e) & (k_ev <= critical)
    theta_c = theta_e / np.sqrt(2)

    def g(theta):
        return 2 * C * theta_e**3 * v_factor * k_ev / np.pi / (theta**2 * (theta_e**2 - theta**2))

    with np.errstate(divide="ignore"):  # g is infinite at theta_R = 0 and theta_e
        r_s = np.where(theta_r > theta_c, g(theta_r), 8 * C * v_factor * k_ev / (np.pi * theta_e))
        threshold = np.maximum(0.0, (1 / g(np.where(theta_r < theta_c, theta_c, theta_r)) - 1) / 4)
    np.testing.assert_allclose(floats[:, _batch.F_CRITICAL_K_EV], critical, rtol=1e-13)
    np.testing.assert_allclose(floats[:, _batch.F_RS_THEORY], np.where(multiring, r_s, np.nan), rtol=1e-13)
    np.testing.assert_allclose(floats[:, _batch.F_ALPHA_THRESHOLD], threshold, rtol=1e-13, atol=1e-300)
    np.testing.assert_array_equal(ints[:, _batch.K_MULTIRING], multiring)
    creeps = np.isfinite(alpha) & (alpha < 1.5 * threshold)
    np.testing.assert_array_equal(ints[:, _batch.K_CREEPS], creeps)
    assert 0 < creeps.sum() < n and 0 < multiring.sum() < n  # both kinds occur
    for i in range(0, n, 10):  # and the theory of a scene, the same compiled functions, gives the same bits
        scene = reduced.Scene(theta_0=theta_0[i], theta_e=theta_e[i], theta_r=theta_r[i], k_ev=k_ev[i], C=C[i],
                              alpha=alpha[i])  # fmt: skip
        assert floats[i, _batch.F_CRITICAL_K_EV] == reduced.theory.critical_k_ev(scene)
        assert ints[i, _batch.K_CREEPS] == reduced.theory.line_creeps(scene)


def test_the_compiled_sweep_equals_the_per_point_sweep(reference):
    """The default (compiled) sweep and the per-point path give the same Dataset but for the runner's name."""
    per_point = sweep(reduced.Scene(), theta_r_ratio=RATIOS, k_ev=K_EV, workers=2, batch_size=7,
                      runner=per_point_summary)  # fmt: skip
    assert per_point.attrs.pop("sweep_runner").endswith("per_point_summary")
    expected = reference.copy()
    assert expected.attrs.pop("sweep_runner") == "reduced.simulate.run_summary"
    assert_bitwise_equal(per_point.drop_attrs(deep=False), expected.drop_attrs(deep=False))
    for name in ("outcome", "ring_count", "radius_pin", "outcome_message"):
        xr.testing.assert_identical(per_point[name], reference[name])


@pytest.mark.slow  # dask's bits against the local run: test_dask_cluster_gives_bitwise_the_local_result
def test_dask_into_a_store_gives_bitwise_the_local_store(tmp_path):
    distributed = pytest.importorskip("distributed")
    axes = dict(theta_r_ratio=RATIOS, k_ev=K_EV)
    local = sweep(reduced.Scene(), store=tmp_path / "local.nc", workers=2, batch_size=4, **axes)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0") as cluster:
        with distributed.Client(cluster) as client:
            on_dask = sweep(reduced.Scene(), store=tmp_path / "dask.nc", scheduler=client, batch_size=3, **axes)
    assert_bitwise_equal(on_dask, local)
    assert on_dask.attrs["multiring_sha256"] == local.attrs["multiring_sha256"]


def test_an_interrupted_compiled_sweep_resumes_to_the_same_bits(tmp_path, monkeypatch):
    import reduced.sweeps.results as sweep_results

    monkeypatch.setattr(sweep_driver, "SAVE_INTERVAL", 0.0)
    run = sweep_results._run_compiled
    calls = []

    def stopping(task):
        calls.append(task.points.size)
        if len(calls) > 3:
            raise KeyboardInterrupt
        return run(task)

    monkeypatch.setattr(sweep_results, "_run_compiled", stopping)
    store = tmp_path / "map.nc"
    axes = dict(theta_r_ratio=RATIOS, k_ev=K_EV)
    with pytest.raises(KeyboardInterrupt):
        sweep(reduced.Scene(), store=store, workers=1, batch_size=4, **axes)
    assert len(list(journal_path(store).glob("part-*.nc"))) == 3
    monkeypatch.setattr(sweep_results, "_run_compiled", run)
    calls.clear()
    ds = sweep(reduced.Scene(), store=store, workers=1, batch_size=4, **axes)
    assert store.exists() and not journal_path(store).exists()
    assert_bitwise_equal(ds, sweep(reduced.Scene(), workers=1, **axes))


# -- any model through the engine --------------------------------------------------------------
class ToyModel(SweepModel):
    """The reduced model as a `SweepModel` of its own, with extras, a cost and failures (module level: pickled).

    Its cost is k_ev (so the largest k_ev runs first); it raises on the scenes whose k_ev is
    in `fail_k_ev`, and acts like Ctrl-C after `interrupt_after` runs in this process.
    """

    name = "toy"
    extras = {"rings_squared": ("1", "ring_count squared"), "log_drying_time": ("1", "ln of the drying time")}

    def __init__(self, fail_k_ev=(), interrupt_after=None):
        self.fail_k_ev = tuple(fail_k_ev)
        self.interrupt_after = interrupt_after
        self.runs = 0

    def __call__(self, scene):
        self.runs += 1
        if self.interrupt_after is not None and self.runs > self.interrupt_after:
            raise KeyboardInterrupt
        _log(scene)
        if scene.k_ev in self.fail_k_ev:
            raise ArithmeticError(f"no film at k_ev={scene.k_ev!r}")
        summary = reduced.run_summary(scene, reduced.Numerics())
        return {
            **summary,
            "rings_squared": float(summary["ring_count"] ** 2),
            "log_drying_time": float(np.log(summary["drying_time"])),
        }

    def attrs(self):
        return {"toy_fail_k_ev": " ".join(map(repr, self.fail_k_ev))}

    def cost(self, scene):
        return scene.k_ev


def test_a_model_writes_the_reduced_layout_with_its_extras(reference, tmp_path):
    """The same variables as the reduced sweep (same values: the toy is the reduced model) plus the model's extras."""
    ds = sweep(reduced.Scene(), theta_r_ratio=RATIOS, k_ev=K_EV, model=ToyModel(), store=tmp_path / "toy.nc")
    assert ds.attrs["model"] == ds.attrs["sweep_model"] == "toy"
    assert set(ds.data_vars) == set(reference.data_vars) | {"rings_squared", "log_drying_time"}
    for name in reference.data_vars:
        assert ds[name].values.tobytes() == reference[name].values.tobytes() or name == "outcome_message", name
    np.testing.assert_array_equal(ds["outcome_message"].values, reference["outcome_message"].values)
    np.testing.assert_array_equal(ds["rings_squared"], reference["ring_count"].values ** 2.0)
    np.testing.assert_array_equal(ds["log_drying_time"], np.log(reference["drying_time"].values))
    assert ds["rings_squared"].attrs == {"units": "1", "long_name": "ring_count squared"}
    with pytest.raises(ValueError, match="numerics= and runner= are the reduced model's"):
        sweep(reduced.Scene(), k_ev=K_EV, model=ToyModel(), runner=counting_runner)
    with pytest.raises(TypeError, match="^model=3 must be"):
        sweep(reduced.Scene(), k_ev=K_EV, model=3)


def test_a_models_scenes_run_costliest_first_and_a_failing_scene_is_kept(run_log):
    ds = sweep(reduced.Scene(), k_ev=K_EV, model=ToyModel(fail_k_ev=[K_EV[1]]), workers=1, progress=False)
    assert [k for _, k in logged_points(run_log)] == sorted(K_EV.tolist(), reverse=True)  # cost = k_ev
    failed = ds.sel(k_ev=K_EV[1])
    assert failed["outcome"] == Outcome.RAISED
    assert str(failed["outcome_message"].values) == f"ArithmeticError: no film at k_ev={float(K_EV[1])!r}"
    assert np.isnan(failed["rings_squared"]) and failed["ring_count"] == -1
    assert (ds["outcome"].drop_sel(k_ev=K_EV[1]) == Outcome.COMPLETED).all()


def test_a_models_sweep_interrupted_resumes_to_the_same_bits(tmp_path, monkeypatch, run_log):
    monkeypatch.setattr(sweep_driver, "SAVE_INTERVAL", 0.0)
    store, axes = tmp_path / "toy.nc", dict(theta_r_ratio=RATIOS, k_ev=K_EV)
    with pytest.raises(KeyboardInterrupt):
        sweep(reduced.Scene(), store=store, workers=1, model=ToyModel(interrupt_after=7), progress=False, **axes)
    first = logged_points(run_log)
    run_log.unlink()
    resumed = sweep(reduced.Scene(), store=store, workers=2, model=ToyModel(), progress=False, **axes)
    assert len(first) == 7 and len(logged_points(run_log)) == RATIOS.size * K_EV.size - 7  # none run twice
    assert_bitwise_equal(resumed.load(), sweep(reduced.Scene(), workers=1, model=ToyModel(), progress=False, **axes))


def summary_function(scene):
    """A plain function of the result contract: a model without extras."""
    return reduced.run_summary(scene, reduced.Numerics())


def test_a_list_of_scenes_and_a_plain_function_model():
    scenes = [reduced.Scene(k_ev=1e-3), reduced.Scene(theta_r=0.1, k_ev=1e-2), reduced.Scene(alpha=np.inf)]
    compiled = sweep(scenes=scenes, workers=1, progress=False)
    by_function = sweep(scenes=scenes, model=summary_function, workers=2, progress=False)
    assert compiled.sizes["scene"] == 3 and by_function.attrs["model"] == "test_sweep.summary_function"
    np.testing.assert_array_equal(compiled["alpha"], [100.0, 100.0, np.inf])  # each field a coordinate
    for i, scene in enumerate(scenes):
        expected = reduced.run_summary(scene, reduced.Numerics())
        for ds in (compiled, by_function):
            assert ds["ring_count"][i] == expected["ring_count"]
            assert ds["drying_time"][i].item() == expected["drying_time"]
    with pytest.raises(ValueError, match="not both"):
        sweep(scenes=scenes, k_ev=K_EV)
    with pytest.raises(ValueError, match=r"scenes\[1\]=0.5 must be a reduced.Scene"):
        sweep(scenes=[reduced.Scene(), 0.5])


#: the sample grid of `CurveModel`'s curves
CURVE_RADII = np.linspace(0.0, 1.0, 5)


class CurveModel(ToyModel):
    """`ToyModel` with two curves over a radius grid of its own: the rings' solute inside each radius, and r^k_ev.

    ``bad_length``: it returns a curve one sample short (a bug of the model, which stops the sweep).
    """

    name = "toy-curves"
    curves = {
        "solute_inside": ("1", "solute of the rings laid outside r", "radius"),
        "power": ("1", "r ** k_ev", "radius"),
    }

    def __init__(self, bad_length=False, **kwargs):
        super().__init__(**kwargs)
        self.bad_length = bad_length

    def __call__(self, scene):
        summary = super().__call__(scene)
        radius = np.asarray(summary["radius_pin"])
        solute = np.asarray(summary["solute_fraction"])
        inside = np.array([solute[radius >= r].sum() for r in CURVE_RADII])
        return {**summary, "solute_inside": inside[: -1 if self.bad_length else None], "power": CURVE_RADII**scene.k_ev}

    def samples(self):
        return {"radius": (CURVE_RADII, {"units": "R0", "long_name": "radius of the curves"})}


def test_a_models_curves_are_stored_over_their_own_dim_and_resume_to_the_same_bits(tmp_path, monkeypatch, run_log):
    """Curves over (axes, radius) with the radius coordinate; a store interrupted and resumed holds the same bits."""
    axes = dict(theta_r_ratio=RATIOS[:3], k_ev=K_EV)
    in_memory = sweep(reduced.Scene(), workers=1, model=CurveModel(fail_k_ev=[K_EV[0]]), progress=False, **axes)
    assert in_memory["power"].dims == ("theta_r_ratio", "k_ev", "radius")
    assert in_memory["power"].attrs == {"units": "1", "long_name": "r ** k_ev"}
    np.testing.assert_array_equal(in_memory["radius"], CURVE_RADII)
    for i, ratio in enumerate(axes["theta_r_ratio"]):
        for j, k_ev in enumerate(K_EV):
            scene = reduced.Scene(theta_r=ratio * reduced.Scene().theta_e, k_ev=k_ev)
            if j == 0:  # the failing scene: NaN curves, the rest go on
                assert np.isnan(in_memory["power"].values[i, j]).all()
                continue
            expected = CurveModel()(scene)
            np.testing.assert_array_equal(in_memory["power"].values[i, j], expected["power"])
            np.testing.assert_array_equal(in_memory["solute_inside"].values[i, j], expected["solute_inside"])
    monkeypatch.setattr(sweep_driver, "SAVE_INTERVAL", 0.0)
    store = tmp_path / "curves.nc"
    model = CurveModel(fail_k_ev=[K_EV[0]], interrupt_after=4)
    with pytest.raises(KeyboardInterrupt):
        sweep(reduced.Scene(), store=store, workers=1, model=model, progress=False, **axes)
    assert len(list(journal_path(store).glob("part-*.nc"))) == 4
    resumed = sweep(reduced.Scene(), store=store, workers=2, model=CurveModel(fail_k_ev=[K_EV[0]]), progress=False,
                    **axes)  # fmt: skip
    assert_bitwise_equal(resumed.load(), in_memory)
    assert resumed.attrs["multiring_sha256"] == in_memory.attrs["multiring_sha256"]
    with pytest.raises(ValueError, match=r"toy-curves returned solute_inside of shape \(4,\).*must have shape \(5,\)"):
        sweep(reduced.Scene(), workers=1, model=CurveModel(bad_length=True), progress=False, k_ev=K_EV[:1])


def test_a_models_curves_count_in_the_memory_estimate():
    """A limit the scalars and ring tables fit in refuses the sweep once the curves (8 bytes a sample) are counted."""
    from reduced.sweeps import memory_estimate

    enough_without_curves = memory_estimate({"k_ev": K_EV}, 128) + 1.0
    with pytest.raises(ValueError, match="would hold about"):
        sweep(reduced.Scene(), k_ev=K_EV, model=CurveModel(), memory_limit=enough_without_curves, workers=1)
    assert memory_estimate({"k_ev": K_EV}, 128, curve_bytes=80.0) == enough_without_curves - 1.0 + 2 * K_EV.size * 80


class ThreadsModel(ToyModel):
    """The toy model reporting the thread pools of the process that runs it (module level: pickled)."""

    name = "threads"
    extras = {"blas_threads": ("1", "largest thread count of a BLAS/OpenMP pool"), "omp_variable": ("1", "")}

    def __call__(self, scene):
        pools = threadpoolctl.threadpool_info()
        return {
            **reduced.run_summary(scene, reduced.Numerics()),
            "blas_threads": float(max(pool["num_threads"] for pool in pools)),
            "omp_variable": float(os.environ.get("OMP_NUM_THREADS", "nan")),
        }


def test_local_workers_run_their_numerical_libraries_on_one_thread():
    """Two workers on two cores with a BLAS pool of a thread a core each would run four busy threads."""
    before = threadpoolctl.threadpool_info()
    ds = sweep(reduced.Scene(), k_ev=K_EV, model=ThreadsModel(), workers=2, progress=False)
    np.testing.assert_array_equal(ds.blas_threads.values, 1.0)
    np.testing.assert_array_equal(ds.omp_variable.values, 1.0)
    assert threadpoolctl.threadpool_info() == before  # the caller's own pools are left as they were


class FakeClock:
    """`time` for `_PartSaver`: a wall clock the test moves, and a CPU clock each save moves by `save_cpu`."""

    def __init__(self):
        self.now, self.cpu = 0.0, 0.0

    def monotonic(self):
        return self.now

    def thread_time(self):
        return self.cpu


def test_costly_saves_are_spaced_out_to_keep_the_main_process_free(monkeypatch):
    """A save of 4 x SAVE_COST CPU seconds stretches the next interval to 4 x SAVE_INTERVAL; a cheap one does not."""
    clock, parts = FakeClock(), []

    class Sink:
        save_cpu = 0.4

        def append(self, part):
            parts.append((clock.now, part))
            clock.cpu += self.save_cpu

    monkeypatch.setattr(sweep_driver, "time", clock)
    monkeypatch.setattr(sweep_driver, "_part_dataset", lambda pending, extras: len(pending))
    monkeypatch.setattr(sweep_driver, "SAVE_INTERVAL", 10.0)
    monkeypatch.setattr(sweep_driver, "SAVE_COST", 0.1)
    sink = Sink()
    saver = sweep_driver._PartSaver(sink)
    for clock.now in np.arange(1.0, 100.0, 1.0):  # a batch a second
        saver.add({})
    # saved at 10 s (0.4 s of CPU: the next 40 s later), at 50 s, at 90 s: 10, 40, 40 batches a part
    assert parts == [(10.0, 10), (50.0, 40), (90.0, 40)]
    parts.clear()
    sink.save_cpu = 0.05
    saver = sweep_driver._PartSaver(sink)
    clock.now = 0.0
    saver.last_save = 0.0
    for clock.now in np.arange(1.0, 35.0, 1.0):
        saver.add({})
    assert parts == [(10.0, 10), (20.0, 10), (30.0, 10)]
