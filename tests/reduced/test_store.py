"""The sweep store under faults: damaged parts and stores, a full disk, a second writer."""

from __future__ import annotations

import errno
import gc
import os
import re
import shutil
import subprocess
import sys
import tempfile
import warnings
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

import reduced
import reduced.sweeps.checksum as sweep_checksum
import reduced.sweeps.driver as sweep_driver
import reduced.sweeps.files as sweep_files
from comparisons.cli import EXIT_STORE, main
from reduced import sweep
from reduced.sweeps import StoreCorruptError, StoreLockedError, StoreWriteError, journal_path
from reduced.sweeps.grid import make_grid
from reduced.sweeps.results import _grid_dataset
from reduced.sweeps.store import CHECKSUM_ATTR, SweepStore, data_checksum, file_checksum

# the grids span the creeping region of the paper's alpha = 100 on purpose: its CreepWarning
# is part of these scenes, not of what the tests check
pytestmark = pytest.mark.filterwarnings("ignore::reduced.theory.CreepWarning")

AXES = dict(theta_r_ratio=np.linspace(0.0, 1.0, 4), k_ev=np.geomspace(1e-4, 1e-2, 4))


class Stop:
    after = 8


def stopping_runner(scene, numerics):
    """Acts like Ctrl-C on its `Stop.after`-th call (module level: it is pickled)."""
    Stop.after -= 1
    if Stop.after < 0:
        raise KeyboardInterrupt
    return reduced.run_summary(scene, numerics)


@pytest.fixture
def reference():
    Stop.after = 10**9
    return sweep(reduced.Scene(), workers=1, progress=False, runner=stopping_runner, **AXES)


@pytest.fixture
def interrupted(tmp_path, monkeypatch):
    """A store whose sweep stopped after two saved batches of four points."""
    monkeypatch.setattr(sweep_driver, "SAVE_INTERVAL", 0.0)
    store = tmp_path / "map.nc"
    Stop.after = 8
    with pytest.raises(KeyboardInterrupt):
        sweep(reduced.Scene(), store=store, workers=1, batch_size=4, runner=stopping_runner, progress=False, **AXES)
    parts = sorted(journal_path(store).glob("part-*.nc"))
    assert len(parts) == 2
    return store, parts


def _resume(store):
    Stop.after = 10**9
    return sweep(reduced.Scene(), store=store, workers=1, batch_size=4, progress=False, runner=stopping_runner, **AXES)


def test_every_file_carries_the_checksum_of_its_data(interrupted, reference):
    store, parts = interrupted
    with xr.open_dataset(parts[0]) as part:
        assert part.attrs[CHECKSUM_ATTR] == data_checksum(part.load())
    ds = _resume(store)
    with xr.open_dataset(store) as finished:
        assert finished.attrs[CHECKSUM_ATTR] == data_checksum(finished.load())
    xr.testing.assert_identical(ds, reference)


def test_a_changed_value_in_a_part_is_caught_and_its_points_run_again(interrupted, reference):
    store, parts = interrupted
    with xr.open_dataset(parts[1]) as part:
        tampered = part.load()
    tampered["radius_pin"].values[0] = -2.45e292  # garbage (a part's ring table is flat), checksum left as it was
    tampered.to_netcdf(parts[1], engine="h5netcdf")
    with pytest.warns(RuntimeWarning, match="fails its checksum"):
        ds = _resume(store)
    xr.testing.assert_identical(ds, reference)  # the damaged part's points were run again
    assert (journal_path(store) / "damaged" / parts[1].name).exists()


def test_a_truncated_part_is_set_aside(interrupted, reference):
    store, parts = interrupted
    data = parts[0].read_bytes()
    parts[0].write_bytes(data[: len(data) // 2])
    with pytest.warns(RuntimeWarning, match="cannot be read"):
        ds = _resume(store)
    xr.testing.assert_identical(ds, reference)


def test_random_bytes_in_a_part_never_reach_the_result(interrupted, reference):
    store, parts = interrupted
    data = bytearray(parts[1].read_bytes())
    rng = np.random.default_rng(0)
    middle = len(data) // 2
    data[middle : middle + 64] = rng.integers(0, 256, 64, dtype=np.uint8).tobytes()
    parts[1].write_bytes(bytes(data))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        ds = _resume(store)
    xr.testing.assert_identical(ds, reference)
    # these bytes land in an HDF5 object header: the part cannot be read, is named and set aside
    named = [str(w.message) for w in caught if w.category is RuntimeWarning and parts[1].name in str(w.message)]
    assert len(named) == 1 and "cannot be read" in named[0], named
    assert (journal_path(store) / "damaged" / parts[1].name).exists()


def test_a_damaged_finished_store_is_refused(tmp_path):
    store = tmp_path / "map.nc"
    sweep(reduced.Scene(), store=store, workers=1, progress=False, k_ev=[1e-3, 1e-2])
    with xr.open_dataset(store) as finished:
        tampered = finished.load()
    tampered["innermost_ring_radius"].values[0] = 0.5  # its checksum left as it was
    tampered.to_netcdf(store, engine="h5netcdf")
    with pytest.raises(StoreCorruptError, match="finished store is damaged.*fails its checksum"):
        sweep(reduced.Scene(), store=store, workers=1, progress=False, k_ev=[1e-3, 1e-2])
    store.write_bytes(b"not a netCDF file")
    with pytest.raises(StoreCorruptError, match="cannot be read"):
        sweep(reduced.Scene(), store=store, workers=1, progress=False, k_ev=[1e-3, 1e-2])


def test_a_full_disk_stops_the_sweep_in_one_line_and_it_resumes(tmp_path, monkeypatch, capsys, reference):
    monkeypatch.setattr(sweep_driver, "SAVE_INTERVAL", 0.0)
    store = tmp_path / "map.nc"
    write = sweep_files.write_bytes  # how the store writes the grid and each part
    calls = []

    def full_disk(data, path):
        calls.append(path)
        if len(calls) > 2:  # the grid and the first part fit, then the disk is full
            raise OSError(errno.ENOSPC, "No space left on device")
        return write(data, path)

    monkeypatch.setattr(sweep_files, "write_bytes", full_disk)
    with pytest.raises(StoreWriteError, match="No space left on device.*kept in"):
        Stop.after = 10**9
        sweep(reduced.Scene(), store=store, workers=1, batch_size=4, progress=False, runner=stopping_runner, **AXES)
    assert not list(journal_path(store).glob("*.tmp"))  # the cut-short write left nothing
    assert len(list(journal_path(store).glob("part-*.nc"))) == 1
    argv = ["sweep", "--axis", "k_ev=1e-3,1e-2", "--store", str(tmp_path / "cli.nc"), "--no-progress"]
    calls.clear()
    assert main(argv) == EXIT_STORE
    stage, error = capsys.readouterr().err.strip().splitlines()  # a piped run: a stage line, then the error
    assert stage.startswith("multiring sweep: sweeping 2 reduced scenes") and "No space left on device" in error
    monkeypatch.setattr(sweep_files, "write_bytes", write)  # space again: the same sweep resumes
    xr.testing.assert_identical(_resume(store), reference)


def test_a_second_writer_is_refused(tmp_path):
    store = tmp_path / "map.nc"
    grid = _grid_dataset(make_grid(reduced.Scene(), {"k_ev": [1e-3]}), reduced.Numerics(), reduced.run_summary, 128)
    first = SweepStore(store, grid)
    first.open()
    try:
        with pytest.raises(StoreLockedError, match="another process"):
            sweep(reduced.Scene(), store=store, workers=1, progress=False, k_ev=[1e-3])
    finally:
        first.close()


def test_a_store_in_a_missing_folder_is_refused(tmp_path):
    with pytest.raises(ValueError, match="does not exist"):
        sweep(reduced.Scene(), store=tmp_path / "no" / "map.nc", workers=1, progress=False, k_ev=[1e-3])
    assert not (tmp_path / "no").exists()


# -- the streamed final file -------------------------------------------------------------------
def test_the_streamed_store_reads_back_as_xarray_writes_the_whole_dataset(tmp_path, monkeypatch):
    """Parts written every batch; the final file, filled part by part, equals the in-memory sweep written at once."""
    monkeypatch.setattr(sweep_driver, "SAVE_INTERVAL", 0.0)
    axes = dict(theta_r_ratio=np.linspace(0.0, 1.0, 9), k_ev=np.geomspace(1e-5, 1e-2, 7))
    store = tmp_path / "map.nc"
    streamed = sweep(reduced.Scene(), store=store, workers=2, batch_size=5, max_rings=40, progress=False, **axes)
    in_memory = sweep(reduced.Scene(), workers=1, max_rings=40, progress=False, **axes)
    assert in_memory.sizes["ring"] == 40  # some points have more stick phases than kept
    whole = tmp_path / "whole.nc"
    in_memory.to_netcdf(whole, engine="h5netcdf")
    with xr.open_dataset(whole, engine="h5netcdf") as expected, xr.open_dataset(store, engine="h5netcdf") as found:
        xr.testing.assert_identical(found.load(), expected.load())
        for name in found.variables:
            assert found[name].dtype == expected[name].dtype, name
            fill, expected_fill = found[name].encoding.get("_FillValue"), expected[name].encoding.get("_FillValue")
            assert (fill is None) == (expected_fill is None), name
            assert fill is None or np.array_equal(fill, expected_fill, equal_nan=True), name
    xr.testing.assert_identical(streamed.load(), in_memory)
    assert store_checksum_of(store) == in_memory.attrs[CHECKSUM_ATTR]


def store_checksum_of(path):
    with xr.open_dataset(path, engine="h5netcdf") as ds:
        assert file_checksum(path) == data_checksum(ds.load())
    return file_checksum(path)


@pytest.mark.slow  # a memory measurement over a whole sweep: 7 s
def test_a_streamed_sweep_holds_its_results_a_part_at_a_time(tmp_path, monkeypatch):
    """Python's peak allocation while a sweep streams to a store is a fraction of its results' size."""
    import tracemalloc

    monkeypatch.setattr(sweep_driver, "SAVE_INTERVAL", 0.0)  # a part a batch
    monkeypatch.setattr(sweep_checksum, "SLAB_BYTES", 2**16)  # the checksum reads 64 kB at a time

    axes = dict(theta_r_ratio=np.linspace(0.5, 1.0, 40), k_ev=np.geomspace(1e-5, 1e-4, 40))  # many rings a point
    store = tmp_path / "map.nc"
    warm = dict(theta_r_ratio=[0.5], k_ev=[1e-3])  # imports and caches before the count
    sweep(reduced.Scene(), store=tmp_path / "warm.nc", workers=1, progress=False, **warm)
    sweep(reduced.Scene(), store=tmp_path / "warm.nc", workers=1, progress=False, **warm)
    tracemalloc.start()
    try:
        ds = sweep(reduced.Scene(alpha=float("inf")), store=store, workers=1, batch_size=100, progress=False, **axes)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    size = ds.load().nbytes
    assert ds.sizes["ring"] > 60
    assert peak < size / 2, (peak, size)  # held in memory, the results would take twice their size


def test_a_finished_store_is_returned_open_and_checked_a_slab_at_a_time(tmp_path, monkeypatch):
    store = tmp_path / "map.nc"
    first = sweep(reduced.Scene(), store=store, workers=1, progress=False, **AXES)
    monkeypatch.setattr(sweep_checksum, "SLAB_BYTES", 64)  # many slabs a variable
    hash_variable, slabs = sweep_checksum.hash_variable, {}

    def counting(digest, name, shape, dtype, values):
        values = list(values)
        slabs[name] = len(values)
        hash_variable(digest, name, shape, dtype, values)

    monkeypatch.setattr(sweep_checksum, "hash_variable", counting)
    again = sweep(reduced.Scene(), store=store, workers=1, progress=False, **AXES)
    assert again["radius_pin"].variable._in_memory is False  # read when used
    # the ring tables (4 x 4 x rings of 8 bytes) in slabs of 64 bytes: one row of the first axis at a time
    assert slabs["radius_pin"] == slabs["outcome_message"] == AXES["theta_r_ratio"].size, slabs
    xr.testing.assert_identical(again.load(), first.load())
    first.close()
    again.close()
    with xr.open_dataset(store) as finished:
        tampered = finished.load()
    tampered["visible"].values[1, 2, 0] = 0.5
    tampered.to_netcdf(store, engine="h5netcdf")
    with pytest.raises(StoreCorruptError, match="fails its checksum"):
        sweep(reduced.Scene(), store=store, workers=1, progress=False, **AXES)


def test_the_checksum_keeps_its_definition_so_older_stores_still_verify(tmp_path):
    """`data_checksum`, computed in slabs without copies, equals its definition computed at once."""
    import hashlib

    def definition(ds):
        digest = hashlib.sha256()
        for name in sorted(ds.variables):
            values = np.asarray(ds.variables[name].values)
            digest.update(f"{name}|{values.shape}|".encode())
            if values.dtype.kind in "OUS":
                digest.update(b"str|" + "\0".join(str(v) for v in values.ravel()).encode())
            else:
                digest.update(f"{values.dtype.str}|".encode() + np.ascontiguousarray(values).tobytes())
        return digest.hexdigest()

    rng = np.random.default_rng(1)
    ds = xr.Dataset(
        {
            "table": (("x", "y"), rng.random((4, 3)).T.copy().T),  # not C-contiguous
            "text": ("x", np.array(["ab", "c", "", "d"])),
            "objects": ("x", np.array(["q", "", "r", "s"], dtype=object)),
            "codes": ("x", np.arange(4, dtype=np.int8)),
            "empty": (("z",), np.empty(0)),
            "scalar": ((), 3.5),
        }
    )
    assert data_checksum(ds) == definition(ds)
    path = tmp_path / "c.nc"
    ds.to_netcdf(path, engine="h5netcdf")
    assert file_checksum(path) == definition(xr.load_dataset(path, engine="h5netcdf"))


@pytest.mark.filterwarnings("ignore::reduced.theory.CreepWarning")
@pytest.mark.parametrize(
    "axes, max_rings",
    [
        (dict(k_ev=np.geomspace(1e-5, 1e-2, 300)), 40),  # one axis, longer than an HDF5 chunk of points
        (dict(alpha=[30.0, 1e3], theta_r_ratio=np.linspace(0.0, 1.0, 3), k_ev=np.geomspace(1e-5, 1e-2, 5)), 200),
        (dict(theta_r_ratio=np.linspace(0.0, 1.0, 3), k_ev=[1e-3, 1e-2]), 0),  # no ring table at all
    ],
)
def test_the_streamed_store_equals_the_sweep_in_memory_over_any_number_of_axes(tmp_path, monkeypatch, axes, max_rings):
    """Parts out of order, the ring tables written chunk by chunk: the same values and checksum as in memory."""
    monkeypatch.setattr(sweep_driver, "SAVE_INTERVAL", 0.0)
    store = tmp_path / "map.nc"
    streamed = sweep(reduced.Scene(), store=store, workers=2, batch_size=7, max_rings=max_rings, progress=False, **axes)
    in_memory = sweep(reduced.Scene(), workers=1, max_rings=max_rings, progress=False, **axes)
    assert streamed["outcome_message"].variable._in_memory is False  # the messages are read when used
    assert streamed["outcome_message"].dtype == in_memory["outcome_message"].dtype
    xr.testing.assert_identical(streamed.load(), in_memory)
    for name in in_memory.data_vars:
        if in_memory[name].dtype.kind in "fiu":
            assert streamed[name].values.tobytes() == in_memory[name].values.tobytes(), name
    streamed.close()
    assert store_checksum_of(store) == in_memory.attrs[CHECKSUM_ATTR]


def test_a_local_sweep_into_a_store_does_not_import_dask_distributed(tmp_path, imported_by):
    """Writing the store asks dask for no scheduler: importing dask.distributed (~0.35 s) would double a small sweep."""
    store = str(tmp_path / "map.nc")
    code = f"import reduced; reduced.sweep(store={store!r}, workers=1, progress=False, k_ev=[1e-3, 1e-2]).close()"
    assert imported_by(code, {"distributed"}) == []


# -- a full disk -------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def budget_reference():
    return sweep(reduced.Scene(), workers=1, progress=False, **BUDGET_AXES)


def budgeted_pwrite(budget: int):
    """`reduced.sweeps.files.pwrite` on a disk with `budget` bytes free: a short write, then ENOSPC."""
    left = [budget]

    def pwrite(fd, data, offset):
        if left[0] <= 0:
            raise OSError(errno.ENOSPC, "No space left on device")
        n = min(len(data), left[0])
        left[0] -= n
        return os.pwrite(fd, bytes(data[:n]), offset)

    return pwrite


#: the sweep of the full-disk property: its grid, two parts and final file take 124,445 bytes (measured)
BUDGET_AXES = dict(theta_r_ratio=np.linspace(0.0, 1.0, 4), k_ev=[1e-4, 1e-2])
FULL_SWEEP_BYTES = 124_445


@settings(max_examples=3, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(budget=st.integers(0, FULL_SWEEP_BYTES + 1000))
# every point computed, the disk full in the last part: the lock must still be released (it was not)
@example(budget=57_423)
def test_a_disk_full_at_any_byte_is_an_error_and_the_sweep_resumes(monkeypatch, budget_reference, budget):
    """Whichever write the disk fills at (the grid, a part, the final file's data or metadata):
    a StoreWriteError, no crash of HDF5 (its objects are all closed, none is left to a
    finaliser), no temporary file, the saved parts intact; with space again the same sweep
    resumes to the uninterrupted result."""
    monkeypatch.setattr(sweep_driver, "SAVE_INTERVAL", 0.0)
    with tempfile.TemporaryDirectory() as folder:
        store = Path(folder) / "map.nc"
        run = dict(store=store, workers=1, batch_size=4, progress=False, **BUDGET_AXES)
        monkeypatch.setattr(sweep_files, "pwrite", budgeted_pwrite(budget))
        try:
            ds = sweep(reduced.Scene(), **run)
        except StoreWriteError as exc:
            assert "No space left on device" in str(exc)
            gc.collect()  # a finaliser of a half-closed HDF5 object would crash here
            assert not list(Path(folder).rglob("*.tmp"))
            assert not store.exists()
            monkeypatch.setattr(sweep_files, "pwrite", os.pwrite)
            ds = sweep(reduced.Scene(), **run)
        else:
            assert budget >= FULL_SWEEP_BYTES  # it all fitted: only a budget of the whole may get here
        xr.testing.assert_identical(ds.load(), budget_reference)
        ds.close()


def _on_small_disk(folder: Path, size: str, argv: list[str]) -> tuple[list[str], Callable]:
    """`argv` to run with a tmpfs of `size` mounted at `folder`, and the clean-up; skips where no mount is possible.

    As root the tmpfs is mounted here; elsewhere in a user and mount namespace of its own
    (``unshare -rm``), where it lives as long as the command.
    """
    folder.mkdir()
    if not sys.platform.startswith("linux"):
        pytest.skip("a small filesystem is mounted as a Linux tmpfs")
    if os.geteuid() == 0:
        mounted = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(folder)], check=False)
        if mounted.returncode == 0:
            return argv, lambda: subprocess.run(["umount", str(folder)], check=False)
    unshare = shutil.which("unshare")
    if unshare and subprocess.run([unshare, "-rm", "true"], check=False, capture_output=True).returncode == 0:
        shell = 'mount -t tmpfs -o size="$1" tmpfs "$2" && shift 2 && exec "$@"'
        return [unshare, "-rm", "sh", "-c", shell, "sh", size, str(folder), *argv], lambda: None
    pytest.skip("mounting a small tmpfs needs root or unprivileged user namespaces (unshare -rm); neither is allowed")


#: runs ``multiring`` with the arguments given, then copies the store's journal to a folder outside the small disk
CLI_THEN_KEEP = """
import shutil, sys
from comparisons.cli import main
journal, kept, *argv = sys.argv[1:]
code = main(argv)
shutil.copytree(journal, kept)
sys.exit(code)
"""
SMALL_DISK_AXES = dict(theta_r_ratio=np.linspace(0.0, 1.0, 60), k_ev=np.geomspace(1e-5, 1e-1, 60))
SMALL_DISK_ARGS = [
    *("--axis", "theta_r_ratio=0:1:60", "--axis", "k_ev=log:1e-5:1e-1:60"),
    *("--workers", "2", "--no-progress"),
]


def _sweep_on_small_disk(tmp_path, size: str):
    """``multiring sweep`` into a tmpfs of `size`; its exit status, its stderr lines and the journal it left."""
    disk, kept = tmp_path / "disk", tmp_path / "kept"
    store = disk / "map.nc"
    argv = [sys.executable, "-c", CLI_THEN_KEEP, str(journal_path(store)), str(kept), "sweep", "--store", str(store)]
    argv, clean_up = _on_small_disk(disk, size, [*argv, *SMALL_DISK_ARGS])
    root = Path(__file__).parents[2]
    try:
        proc = subprocess.run(
            argv, cwd=root, env={**os.environ, "PYTHONPATH": str(root)}, capture_output=True, text=True, timeout=300
        )
    finally:
        clean_up()
    return proc.returncode, proc.stderr.strip().splitlines(), kept


def _resumed_from(kept: Path, tmp_path) -> xr.Dataset:
    """The sweep resumed on a disk with space from the journal `kept`, with the points it holds."""
    store = tmp_path / "resumed.nc"
    shutil.copytree(kept, journal_path(store))
    saved = 0
    for part in journal_path(store).glob("part-*.nc"):
        with xr.open_dataset(part) as p:
            saved += p.sizes["point"]
    return sweep(reduced.Scene(), store=store, workers=1, progress=False, **SMALL_DISK_AXES), saved


@pytest.fixture(scope="module")
def small_disk_reference():
    return sweep(reduced.Scene(), workers=1, progress=False, **SMALL_DISK_AXES)


@pytest.mark.slow
def test_a_disk_too_small_for_a_part_is_exit_status_3_in_one_line_and_keeps_what_fits(tmp_path, small_disk_reference):
    """A real 1 MB filesystem: the sweep's one part of 3600 points (~1.7 MB) does not fit, nor do all its batches."""
    code, lines, kept = _sweep_on_small_disk(tmp_path, "1m")
    assert code == EXIT_STORE, lines
    assert len(lines) == 2 and lines[0].startswith("multiring sweep: sweeping 3600 reduced scenes"), lines
    saved_said = re.search(r"No space left on device; the (\d+) points saved before are kept in", lines[1])
    assert saved_said, lines[1]
    resumed, saved = _resumed_from(kept, tmp_path)
    assert 0 < saved == int(saved_said.group(1)) < 3600  # the batches that fitted, one part each
    xr.testing.assert_identical(resumed.load(), small_disk_reference)
    resumed.close()


@pytest.mark.slow
def test_a_disk_full_during_the_final_file_is_exit_status_3_and_keeps_every_point(tmp_path, small_disk_reference):
    """A real filesystem with room for the journal and half the final file."""
    probe = tmp_path / "probe.nc"
    with pytest.raises(KeyboardInterrupt), pytest.MonkeyPatch.context() as patch:
        patch.setattr(SweepStore, "finish_streamed", _interrupt)
        sweep(reduced.Scene(), store=probe, workers=2, progress=False, **SMALL_DISK_AXES)
    journal_bytes = sum(p.stat().st_size for p in journal_path(probe).iterdir())
    sweep(reduced.Scene(), store=probe, workers=1, progress=False, **SMALL_DISK_AXES).close()
    size = f"{(journal_bytes + probe.stat().st_size // 2) // 1024 + 64}k"  # + room for a part laid out otherwise
    code, lines, kept = _sweep_on_small_disk(tmp_path, size)
    assert code == EXIT_STORE, lines
    assert len(lines) == 2 and "map.nc: No space left on device; every point is kept in" in lines[1], lines
    resumed, saved = _resumed_from(kept, tmp_path)
    assert saved == 3600
    xr.testing.assert_identical(resumed.load(), small_disk_reference)
    resumed.close()


def _interrupt(*args, **kwargs):
    raise KeyboardInterrupt
