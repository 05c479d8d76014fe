"""The sweep store under faults: damaged parts and stores, a full disk, a second writer."""

from __future__ import annotations

import errno
import warnings

import numpy as np
import pytest
import xarray as xr

import reduced
import reduced.sweeps.driver as sweep_driver
from comparisons.cli import EXIT_STORE, main
from reduced import sweep
from reduced.sweeps import StoreCorruptError, StoreLockedError, StoreWriteError, journal_path
from reduced.sweeps.grid import make_grid
from reduced.sweeps.results import _grid_dataset
from reduced.sweeps.store import CHECKSUM_ATTR, SweepStore, data_checksum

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
    tampered["radius_pin"].values[0, 0] = -2.45e292  # the garbage, checksum left as it was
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
    with warnings.catch_warnings(record=True):
        warnings.simplefilter("always")
        ds = _resume(store)
    xr.testing.assert_identical(ds, reference)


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
    write = xr.Dataset.to_netcdf
    calls = []

    def full_disk(self, path=None, *args, **kwargs):
        calls.append(path)
        if len(calls) > 2:  # the grid and the first part fit, then the disk is full
            raise OSError(errno.ENOSPC, "No space left on device")
        return write(self, path, *args, **kwargs)

    monkeypatch.setattr(xr.Dataset, "to_netcdf", full_disk)
    with pytest.raises(StoreWriteError, match="No space left on device.*kept in"):
        Stop.after = 10**9
        sweep(reduced.Scene(), store=store, workers=1, batch_size=4, progress=False, runner=stopping_runner, **AXES)
    assert not list(journal_path(store).glob("*.tmp"))  # the cut-short write left nothing
    assert len(list(journal_path(store).glob("part-*.nc"))) == 1
    argv = ["sweep", "--axis", "k_ev=1e-3,1e-2", "--store", str(tmp_path / "cli.nc"), "--no-progress"]
    calls.clear()
    assert main(argv) == EXIT_STORE
    stage, error = capsys.readouterr().err.strip().splitlines()  # a piped run: a stage line, then the error
    assert stage.startswith("multiring sweep: sweeping 2 points") and "No space left on device" in error
    monkeypatch.setattr(xr.Dataset, "to_netcdf", write)  # space again: the same sweep resumes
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
