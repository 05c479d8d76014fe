"""One file of a store: written under a temporary name and renamed into place, checked when read.

A file is written as ``<name>.tmp``, flushed to disk and renamed (atomic on POSIX and
Windows), so that its name holds either nothing or the whole file; a write that fails
removes the temporary file.

HDF5 never sees a failed write. The library does not recover from one: after a write
error (a full disk) its close fails too ("Can't decrement id ref count") and leaves objects
whose finalisers flush into the broken file, which crashes the process. So a small file (the
grid, a part) is made in memory and only its bytes are written to disk, by Python; a large
one (the final file) goes through `GuardedFile`, which HDF5 writes to as to any file but
which holds back a failed write's error until HDF5 has closed the file, in order.
"""

from __future__ import annotations

import contextlib
import io
import os
from pathlib import Path

import xarray as xr
from xarray.backends.locks import HDF5_LOCK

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


def netcdf_image(ds: xr.Dataset, encoding: dict | None = None) -> bytes:
    """The bytes of `ds` as a netCDF-4 file, made in memory (what `reduced.contract.write_netcdf` writes)."""
    buffer = io.BytesIO()
    store = xr.backends.H5NetCDFStore.open(buffer, mode="w", lock=HDF5_LOCK)
    try:
        ds.dump_to_store(store, encoding=encoding)
    finally:
        store.close()  # in memory: cannot fail for want of space
    return buffer.getvalue()


def pwrite(fd: int, data: bytes, offset: int) -> int:
    """``os.pwrite``: every byte of a store reaches the disk through this function."""
    return os.pwrite(fd, data, offset)


def write_bytes(data: bytes, path: Path) -> None:
    """Write `data` to a new file at `path` (an `OSError` if it does not fit)."""
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
    try:
        written = 0
        while written < len(data):
            written += pwrite(fd, data[written:], written)
    finally:
        os.close(fd)


def write_atomic(ds: xr.Dataset, path: Path, encoding: dict | None = None) -> None:
    """Write `ds` with its checksum to `path` as netCDF, so that `path` is either absent or complete."""
    ds = ds.assign_attrs({CHECKSUM_ATTR: data_checksum(ds)})
    data = netcdf_image(ds, encoding)
    with replaced_atomically(path) as tmp:
        write_bytes(data, tmp)


class GuardedFile(io.RawIOBase):
    """A file for h5py's ``fileobj`` driver that never reports a failed write to HDF5.

    The first write that fails (a full disk) is recorded in `error`; from then on writes are
    held in memory (reads see them), so that HDF5 goes on and can close its file normally.
    The writer calls `raise_error` between its own steps, outside any HDF5 call: the
    `OSError` it raises closes the HDF5 file on its way out (its ``with`` block), then this
    one; the writes held since the error are at most one step's.
    """

    def __init__(self, path: Path):
        super().__init__()
        self._fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_TRUNC, 0o644)
        self._position = 0
        self._size = 0
        #: the first OSError of a write, or None
        self.error: OSError | None = None
        self._held: list[tuple[int, bytes]] = []  # writes after the error, in order

    def readable(self) -> bool:
        return True

    def writable(self) -> bool:
        return True

    def seekable(self) -> bool:
        return True

    def seek(self, offset: int, whence: int = os.SEEK_SET) -> int:
        base = {os.SEEK_SET: 0, os.SEEK_CUR: self._position, os.SEEK_END: self._size}[whence]
        self._position = base + offset
        return self._position

    def tell(self) -> int:
        return self._position

    def readinto(self, buffer) -> int:
        view = memoryview(buffer).cast("B")
        n = max(0, min(len(view), self._size - self._position))
        data = bytearray(os.pread(self._fd, n, self._position)) if n else bytearray()
        data.extend(bytes(n - len(data)))  # beyond what reached the disk: zeros, or held writes
        for offset, held in self._held:
            a, b = max(offset, self._position), min(offset + len(held), self._position + n)
            if a < b:
                data[a - self._position : b - self._position] = held[a - offset : b - offset]
        view[:n] = data
        self._position += n
        return n

    def write(self, buffer) -> int:
        data = bytes(buffer)
        if self.error is None:
            try:
                written = 0
                while written < len(data):
                    written += pwrite(self._fd, data[written:], self._position + written)
            except OSError as exc:
                self.error = exc
        if self.error is not None:
            self._held.append((self._position, data))
        self._position += len(data)
        self._size = max(self._size, self._position)
        return len(data)

    def truncate(self, size: int | None = None) -> int:
        size = self._position if size is None else size
        if self.error is None:
            try:
                os.ftruncate(self._fd, size)
            except OSError as exc:
                self.error = exc
        self._size = size
        return size

    def flush(self) -> None:
        pass

    def raise_error(self) -> None:
        """Raise the recorded write error, if there is one (never from inside an HDF5 call)."""
        if self.error is not None:
            raise self.error

    def close(self) -> None:
        if not self.closed:
            os.close(self._fd)
            self._held.clear()
        super().close()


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
