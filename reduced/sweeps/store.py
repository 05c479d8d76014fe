"""A sweep's results on disk: one netCDF file, filled through a journal of atomic parts.

Layout, for ``store="map.nc"``::

    map.nc.parts/grid.nc          the sweep's identity: axes as coordinates, every setting as attrs
    map.nc.parts/part-000001.nc   results of some points (their flat indices in ``point``)
    map.nc.parts/part-000002.nc   ...
    map.nc                        written once every point is done; the journal is then removed

Why netCDF parts rather than one growing file. HDF5 (under netCDF-4) keeps metadata in a
cache that a process killed in the middle of a write can leave inconsistent, losing the
whole file; so no file here is ever modified. Each part is written under a temporary name,
flushed to disk and renamed into place (atomic on POSIX and Windows), and the final file is
made the same way. A crash therefore loses at most the results not yet flushed, never ones
already saved, and a restarted sweep reads the parts to learn which points are done.
zarr would give the same property chunk by chunk, but it is not a dependency of the
package, and a sweep's results fit a single netCDF file that every tool reads (about
13 MB for the 200 x 200 map, ring tables compressed).
"""

from __future__ import annotations

import contextlib
import os
from pathlib import Path

import numpy as np
import xarray as xr

ENGINE = "h5netcdf"
GRID_FILE = "grid.nc"
PART_PREFIX = "part-"


class StoreMismatchError(ValueError):
    """A store on disk holds a different sweep from the one asked for."""


def journal_path(path) -> Path:
    """The directory holding a sweep's parts while it runs."""
    return Path(str(path) + ".parts")


def _fsync(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def write_atomic(ds: xr.Dataset, path: Path, encoding: dict | None = None) -> None:
    """Write `ds` to `path` as netCDF so that `path` is either absent or complete."""
    tmp = path.with_name(path.name + ".tmp")
    ds.to_netcdf(tmp, engine=ENGINE, encoding=encoding or {})
    _fsync(tmp)
    os.replace(tmp, path)


def identity_differences(expected: xr.Dataset, found: xr.Dataset) -> list[str]:
    """What differs between two sweeps' identities (axes, their values and all settings)."""
    out = []
    for name in expected.coords:
        if name not in found.coords:
            out.append(f"no axis {name!r}")
            continue
        a, b = expected[name].values, found[name].values
        if a.shape != b.shape or not np.array_equal(a, b):
            out.append(f"other values of axis {name!r}")
    for key in sorted(set(expected.attrs) | set(found.attrs)):
        a, b = expected.attrs.get(key), found.attrs.get(key)
        same = np.array_equal(a, b) if a is not None and b is not None else a is b
        if not same:
            out.append(f"{key}={b!r} instead of {a!r}")
    return out


class SweepStore:
    """The on-disk store of one sweep (see the module docstring for the layout).

    Parameters
    ----------
    path : str or Path
        The final netCDF file.
    grid : xarray.Dataset
        The sweep's identity: its axes as coordinates and its settings as attrs. A store
        already on disk must hold the same, else `StoreMismatchError` is raised.
    """

    def __init__(self, path, grid: xr.Dataset):
        self.path = Path(path)
        self.grid = grid
        self.journal = journal_path(self.path)
        self._lock_file = None
        self._next_part = 1

    # -- opening ----------------------------------------------------------------------------
    def complete(self) -> xr.Dataset | None:
        """The finished sweep, if the final file exists and matches; else None."""
        if not self.path.exists():
            return None
        with xr.open_dataset(self.path, engine=ENGINE) as ds:
            self._check(ds, self.path)
            return ds.load()

    def open(self) -> list[xr.Dataset]:
        """Create or reopen the journal, lock it, and return the parts already saved."""
        if self.path.is_dir():
            raise ValueError(f"store={str(self.path)!r} is a directory; give the path of a .nc file")
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.journal.mkdir(exist_ok=True)
        self._lock()
        grid_path = self.journal / GRID_FILE
        if grid_path.exists():
            with xr.open_dataset(grid_path, engine=ENGINE) as found:
                self._check(found, self.journal)
        else:
            write_atomic(self.grid, grid_path)
        for stale in self.journal.glob("*.tmp"):  # a write cut short: its points are not done
            stale.unlink()
        parts = []
        for part_path in sorted(self.journal.glob(PART_PREFIX + "*.nc")):
            try:
                with xr.open_dataset(part_path, engine=ENGINE) as part:
                    parts.append(part.load())
            except OSError as exc:
                raise OSError(
                    f"cannot read {part_path}: {exc}; parts are written atomically, so this file"
                    " was damaged after it was saved; delete it and its points will be run again"
                ) from exc
            self._next_part = max(self._next_part, int(part_path.stem[len(PART_PREFIX) :]) + 1)
        return parts

    def _check(self, found: xr.Dataset, where: Path) -> None:
        differences = identity_differences(self.grid, found)
        if differences:
            raise StoreMismatchError(
                f"the store {str(where)!r} holds a different sweep ({'; '.join(differences[:4])});"
                " remove it or choose another store"
            )

    def _lock(self) -> None:
        # Two sweeps appending to one journal would interleave parts of different runs; an
        # advisory lock (released by the OS if the process dies) keeps a second one out.
        try:
            import fcntl
        except ImportError:  # pragma: no cover - not on POSIX
            return
        handle = open(self.journal / "lock", "w")
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            handle.close()
            raise RuntimeError(f"another process is running a sweep into {str(self.path)!r}") from None
        self._lock_file = handle

    # -- writing ----------------------------------------------------------------------------
    def append(self, part: xr.Dataset) -> Path:
        """Save the results of some points as a new part."""
        path = self.journal / f"{PART_PREFIX}{self._next_part:06d}.nc"
        write_atomic(part, path)
        self._next_part += 1
        return path

    def finish(self, ds: xr.Dataset, encoding: dict | None = None) -> None:
        """Write the final file and remove the journal."""
        write_atomic(ds, self.path, encoding)
        self.close()
        for item in self.journal.iterdir():
            item.unlink()
        with contextlib.suppress(OSError):
            self.journal.rmdir()

    def close(self) -> None:
        """Release the journal's lock."""
        if self._lock_file is not None:
            self._lock_file.close()
            self._lock_file = None
