"""One file of a store: written under a temporary name and renamed into place, checked when read.

A file is written as ``<name>.tmp``, flushed to disk and renamed (atomic on POSIX and
Windows), so that its name holds either nothing or the whole file; a write that fails
removes the temporary file.
"""

from __future__ import annotations

import contextlib
import os
from pathlib import Path

import xarray as xr

from ..contract import write_netcdf
from .checksum import CHECKSUM_ATTR, ENGINE, data_checksum, file_checksum
from .errors import StoreCorruptError, StoreWriteError


def _fsync(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


@contextlib.contextmanager
def replaced_atomically(path: Path):
    """The temporary path to write `path` to; renamed to `path`, flushed to disk, when the block ends.

    An `OSError` in the block (a full disk, a read-only folder) becomes a `StoreWriteError`
    naming `path` and the cause; on any error the temporary file is removed.
    """
    tmp = path.with_name(path.name + ".tmp")
    try:
        yield tmp
        _fsync(tmp)
        os.replace(tmp, path)
    except OSError as exc:
        with contextlib.suppress(OSError):
            tmp.unlink()
        reason = exc.strerror or str(exc)
        raise StoreWriteError(f"cannot write {path}: {reason}") from None
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise


def write_atomic(ds: xr.Dataset, path: Path, encoding: dict | None = None) -> None:
    """Write `ds` with its checksum to `path` as netCDF, so that `path` is either absent or complete."""
    ds = ds.assign_attrs({CHECKSUM_ATTR: data_checksum(ds)})
    with replaced_atomically(path) as tmp:
        write_netcdf(ds, tmp, encoding)


def read_verified(path: Path, load: bool = True) -> xr.Dataset:
    """A store file, or `StoreCorruptError` if it is unreadable or fails its checksum.

    With ``load=False`` the file is checked a slab at a time and returned open, its data
    read when used: how a finished sweep larger than memory is returned.
    """
    try:
        if load:
            with xr.open_dataset(path, engine=ENGINE) as opened:
                ds = opened.load()
            found = data_checksum(ds)
        else:
            found = file_checksum(path)
            ds = xr.open_dataset(path, engine=ENGINE)
    except Exception as exc:  # noqa: BLE001 - h5py raises many kinds for a damaged file
        raise StoreCorruptError(f"{path} cannot be read ({type(exc).__name__}: {exc})") from None
    expected = ds.attrs.get(CHECKSUM_ATTR)
    if expected is not None and found != expected:
        ds.close()
        raise StoreCorruptError(f"{path} fails its checksum: its data changed after it was written")
    return ds
