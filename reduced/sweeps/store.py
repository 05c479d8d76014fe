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

Integrity. Every file carries the SHA-256 of its data (``multiring_sha256``: every
variable's name, type, shape and values), checked whenever it is read: a part that fails the
check, or cannot be read at all, is named in a warning, moved to ``<store>.parts/damaged/``
and its points run again; a damaged finished store is refused with `StoreCorruptError`. A
write that fails (a full disk, a read-only folder) removes its temporary file and raises
`StoreWriteError` naming the file and the cause: the parts saved before stay, and the same
sweep resumes once the cause is gone. A second process sweeping into the same store gets
`StoreLockedError`. All three are `StoreError`s.
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import warnings
from pathlib import Path

import numpy as np
import xarray as xr

ENGINE = "h5netcdf"
GRID_FILE = "grid.nc"
PART_PREFIX = "part-"
DAMAGED = "damaged"
CHECKSUM_ATTR = "multiring_sha256"


class StoreMismatchError(ValueError):
    """A store on disk holds a different sweep from the one asked for."""


class StoreError(RuntimeError):
    """A store that cannot be used as it is: damaged, not writable, or in use."""


class StoreCorruptError(StoreError):
    """A file of the store fails its checksum or cannot be read."""


class StoreWriteError(StoreError):
    """A file of the store could not be written (full disk, read-only folder, ...)."""


class StoreLockedError(StoreError):
    """Another process is sweeping into the same store."""


def data_checksum(ds: xr.Dataset) -> str:
    """SHA-256 of a Dataset's data: each variable's name, type, shape and values, in name order.

    Strings are hashed as text, so fixed-width and variable-length strings (as netCDF reads
    them back) hash alike; attributes are not part of it (the identity check covers them).
    """
    digest = hashlib.sha256()
    for name in sorted(ds.variables):
        values = np.asarray(ds.variables[name].values)
        digest.update(f"{name}|{values.shape}|".encode())
        if values.dtype.kind in "OUS":
            digest.update(b"str|" + "\0".join(str(v) for v in values.ravel()).encode())
        else:
            digest.update(f"{values.dtype.str}|".encode() + np.ascontiguousarray(values).tobytes())
    return digest.hexdigest()


def read_verified(path: Path) -> xr.Dataset:
    """A store file loaded into memory, or `StoreCorruptError` if it is unreadable or fails its checksum."""
    try:
        with xr.open_dataset(path, engine=ENGINE) as opened:
            ds = opened.load()
    except Exception as exc:  # noqa: BLE001 - h5py raises many kinds for a damaged file
        raise StoreCorruptError(f"{path} cannot be read ({type(exc).__name__}: {exc})") from None
    expected = ds.attrs.get(CHECKSUM_ATTR)
    if expected is not None and data_checksum(ds) != expected:
        raise StoreCorruptError(f"{path} fails its checksum: its data changed after it was written")
    return ds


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
    """Write `ds` with its checksum to `path` as netCDF, so that `path` is either absent or complete."""
    tmp = path.with_name(path.name + ".tmp")
    ds = ds.assign_attrs({CHECKSUM_ATTR: data_checksum(ds)})
    try:
        ds.to_netcdf(tmp, engine=ENGINE, encoding=encoding or {})
        _fsync(tmp)
        os.replace(tmp, path)
    except OSError as exc:
        with contextlib.suppress(OSError):
            tmp.unlink()
        reason = exc.strerror or str(exc)
        raise StoreWriteError(f"cannot write {path}: {reason}") from None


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
    for key in sorted((set(expected.attrs) | set(found.attrs)) - {CHECKSUM_ATTR}):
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
        if self.path.is_dir():
            raise ValueError(f"store={str(self.path)!r} is a directory; give the path of a .nc file")
        if not self.path.exists():
            return None
        try:
            ds = read_verified(self.path)
        except StoreCorruptError as exc:
            raise StoreCorruptError(
                f"the finished store is damaged: {exc}; remove it and run the sweep again"
            ) from None
        self._check(ds, self.path)
        return ds

    def open(self) -> list[xr.Dataset]:
        """Create or reopen the journal, lock it, and return the parts already saved."""
        if self.path.is_dir():
            raise ValueError(f"store={str(self.path)!r} is a directory; give the path of a .nc file")
        if not self.path.parent.is_dir():
            raise ValueError(f"store={str(self.path)!r}: the folder {str(self.path.parent)!r} does not exist")
        try:
            self.journal.mkdir(exist_ok=True)
        except OSError as exc:
            raise StoreWriteError(f"cannot create {self.journal}: {exc.strerror or exc}") from None
        self._lock()
        grid_path = self.journal / GRID_FILE
        if grid_path.exists():
            try:
                found = read_verified(grid_path)
            except StoreCorruptError as exc:
                self._set_aside(grid_path, exc)
            else:
                self._check(found, self.journal)
        if not grid_path.exists():
            write_atomic(self.grid, grid_path)
        for stale in self.journal.glob("*.tmp"):  # a write cut short: its points are not done
            stale.unlink()
        parts = []
        for part_path in sorted(self.journal.glob(PART_PREFIX + "*.nc")):
            self._next_part = max(self._next_part, int(part_path.stem[len(PART_PREFIX) :]) + 1)
            try:
                parts.append(read_verified(part_path))
            except StoreCorruptError as exc:
                self._set_aside(part_path, exc)
        return parts

    def _set_aside(self, path: Path, reason: Exception) -> None:
        """Move a damaged file out of the journal (kept for inspection) and say so."""
        damaged = self.journal / DAMAGED
        damaged.mkdir(exist_ok=True)
        target = damaged / path.name
        os.replace(path, target)
        warnings.warn(f"{reason}; moved to {target}, its points will be run again", RuntimeWarning, stacklevel=3)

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
            raise StoreLockedError(f"another process is running a sweep into {str(self.path)!r}") from None
        self._lock_file = handle

    # -- writing ----------------------------------------------------------------------------
    def append(self, part: xr.Dataset) -> Path:
        """Save the results of some points as a new part."""
        path = self.journal / f"{PART_PREFIX}{self._next_part:06d}.nc"
        try:
            write_atomic(part, path)
        except StoreWriteError as exc:
            raise StoreWriteError(
                f"{exc}; the points finished before are kept in {self.journal}: run the same sweep again"
                " once the cause is gone"
            ) from None
        self._next_part += 1
        return path

    def finish(self, ds: xr.Dataset, encoding: dict | None = None) -> None:
        """Write the final file and remove the journal (damaged parts set aside stay)."""
        try:
            write_atomic(ds, self.path, encoding)
        except StoreWriteError as exc:
            raise StoreWriteError(
                f"{exc}; every point is kept in {self.journal}: run the same sweep again once the cause is gone"
            ) from None
        self.close()
        for item in self.journal.iterdir():
            if item.is_file():
                item.unlink()
        with contextlib.suppress(OSError):
            self.journal.rmdir()

    def close(self) -> None:
        """Release the journal's lock."""
        if self._lock_file is not None:
            self._lock_file.close()
            self._lock_file = None
