"""A sweep's results on disk: one netCDF file, filled through a journal of atomic parts.

Layout, for ``store="map.nc"``::

    map.nc.parts/grid.nc          the sweep's identity: axes as coordinates, every setting as attrs
    map.nc.parts/part-000001.nc   results of some points (their flat indices in ``point``; their
                                  ring tables flat over ``entry``, ``ring_entries`` a point)
    map.nc.parts/part-000002.nc   ...
    map.nc                        written once every point is done; the journal is then removed

Why netCDF parts rather than one growing file. HDF5 (under netCDF-4) keeps metadata in a
cache that a process killed in the middle of a write can leave inconsistent, losing the
whole file; so no file here is ever modified. Each part is written under a temporary name,
flushed to disk and renamed into place (atomic on POSIX and Windows), and the final file is
made the same way. A crash therefore loses at most the results not yet flushed, never ones
already saved, and a restarted sweep reads the parts to learn which points are done.
zarr would give the same property chunk by chunk, but it is not a dependency of the
package, and a sweep's results fit a single netCDF file that every tool reads.

Size. Held in memory, a sweep's results are mostly NaN padding of the ring tables (a
1000 x 1000 map with 128 rings a point is 3 GB, for ~14 rings a point on average). So
nothing holds them whole: a part stores the ring tables unpadded, and the final file is
written by `write_streamed` a variable at a time in C order of the points, from the parts:
the variables over the points whole (a few tens of bytes a point), the messages and each
ring table gathered unpadded and padded a slab at a time, the ring tables in chunks of 16
rings of which those holding only padding are never written. Its checksum is computed from
the slabs as they are written (the file is not read again); a finished store asked for
again is checked a slab at a time (`file_checksum`) and returned open, read when used.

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

import concurrent.futures
import contextlib
import hashlib
import itertools
import math
import os
import sys
import warnings
import zlib
from pathlib import Path

import h5netcdf
import h5py
import numpy as np
import xarray as xr
from tqdm.auto import tqdm
from xarray.backends.locks import HDF5_LOCK

from ..contract import write_netcdf

ENGINE = "h5netcdf"
GRID_FILE = "grid.nc"
PART_PREFIX = "part-"
DAMAGED = "damaged"
CHECKSUM_ATTR = "multiring_sha256"
#: a part's dims: its points, and the entries of their ring tables one point after another
PART_POINT, PART_ENTRY = "point", "entry"
#: the variable of a part that says how many ring-table entries each point has
ENTRY_COUNT = "ring_entries"
#: the dim of the ring table in the final file
RING_DIM = "ring"


def padded(values: np.ndarray, counts: np.ndarray, width: int) -> np.ndarray:
    """Flat ring-table entries (`counts` per point, point after point) as a (points, width) table, NaN-padded."""
    out = np.full((counts.size, width), np.nan)
    if values.size:
        starts = np.cumsum(counts) - counts
        rows = np.repeat(np.arange(counts.size), counts)
        out[rows, np.arange(values.size) - np.repeat(starts, counts)] = values
    return out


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
        _hash_variable(digest, name, values.shape, values.dtype, [values])
    return digest.hexdigest()


def _hash_variable(digest, name: str, shape: tuple, dtype: np.dtype, slabs) -> None:
    """Add one variable to `digest` from its values in C-order slabs (as `data_checksum` does at once)."""
    digest.update(f"{name}|{shape}|".encode())
    if dtype.kind in "OUS":
        digest.update(b"str|")
        first = True
        for slab in slabs:
            if slab.size:
                text = "\0".join(map(str, slab.ravel().tolist()))
                digest.update(("" if first else "\0").encode() + text.encode())
                first = False
    else:
        digest.update(f"{dtype.str}|".encode())
        for slab in slabs:
            digest.update(np.ascontiguousarray(slab).reshape(-1).view(np.uint8))  # its bytes, not copied


#: bytes of one variable read (or padded) at a time while a file is hashed or written
SLAB_BYTES = 4 * 2**20
#: bytes a string is counted for in a slab: strings are read as fixed-width text of 128 characters of 4 bytes
STRING_BYTES = 512


def file_checksum(path: Path) -> str:
    """`data_checksum` of a store file, read a slab at a time (a file larger than memory can be checked)."""
    with xr.open_dataset(path, engine=ENGINE) as ds:
        digest = hashlib.sha256()
        for name in sorted(ds.variables):
            variable = ds.variables[name]
            if variable.ndim == 0 or variable.size == 0:
                values = np.asarray(variable.values)
                _hash_variable(digest, name, values.shape, values.dtype, [values])
                continue
            itemsize = STRING_BYTES if variable.dtype.kind in "OUS" else variable.dtype.itemsize
            step = max(1, SLAB_BYTES // (max(variable.size // variable.shape[0], 1) * itemsize))
            slabs = (np.asarray(variable[i : i + step].values) for i in range(0, variable.shape[0], step))
            first = next(slabs)
            _hash_variable(digest, name, variable.shape, first.dtype, itertools.chain([first], slabs))
        return digest.hexdigest()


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


def journal_path(path) -> Path:
    """The directory holding a sweep's parts while it runs."""
    return Path(str(path) + ".parts")


def _fsync(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _to_netcdf(ds: xr.Dataset, path: Path, encoding: dict, writer) -> None:
    """``ds.to_netcdf(path, engine="h5netcdf", encoding=encoding)`` for numpy arrays, the values through `writer`.

    The calls `to_netcdf` makes into xarray's netCDF store, with a writer that may leave some
    values out (`_CoordinatesOnly`), and the HDF5 lock xarray takes when dask has no
    scheduler (asking dask imports dask.distributed).
    """
    store = xr.backends.H5NetCDFStore.open(str(path), mode="w", lock=HDF5_LOCK)
    try:
        variables, attrs = xr.conventions.encode_dataset_coordinates(ds)
        for name, settings in encoding.items():
            variables[name].encoding = dict(settings)
        store.store(variables, attrs, set(encoding), writer)
        writer.sync()
    finally:
        store.close()


def write_atomic(ds: xr.Dataset, path: Path, encoding: dict | None = None) -> None:
    """Write `ds` with its checksum to `path` as netCDF, so that `path` is either absent or complete."""
    tmp = path.with_name(path.name + ".tmp")
    ds = ds.assign_attrs({CHECKSUM_ATTR: data_checksum(ds)})
    try:
        write_netcdf(ds, tmp, encoding)
        _fsync(tmp)
        os.replace(tmp, path)
    except OSError as exc:
        with contextlib.suppress(OSError):
            tmp.unlink()
        reason = exc.strerror or str(exc)
        raise StoreWriteError(f"cannot write {path}: {reason}") from None


def boxes(start: int, stop: int, shape: tuple) -> list[tuple[slice, ...]]:
    """The hyperslabs (a slice per dimension) that make up the C-order flat range [start, stop) of `shape`."""
    if start >= stop:
        return []
    if len(shape) == 1:
        return [(slice(start, stop),)]
    inner = math.prod(shape[1:])
    first, last = start // inner, (stop - 1) // inner
    if first == last:
        return [(slice(first, first + 1), *b) for b in boxes(start - first * inner, stop - first * inner, shape[1:])]
    out = []
    if start % inner:
        out += [(slice(first, first + 1), *b) for b in boxes(start - first * inner, inner, shape[1:])]
        first += 1
    whole = stop // inner  # rows first .. whole - 1 are complete
    if whole > first:
        out.append((slice(first, whole), *(slice(0, n) for n in shape[1:])))
    if stop % inner:
        out += [(slice(whole, whole + 1), *b) for b in boxes(0, stop - whole * inner, shape[1:])]
    return out


def write_streamed(
    template: xr.Dataset,
    part_paths: list[Path],
    path: Path,
    point_dims: tuple,
    encoding: dict,
    progress=None,
    trusted: frozenset = frozenset(),
) -> dict[str, int]:
    """Write the Dataset over `point_dims` that the parts hold, part by part, as `write_atomic` would write it.

    The coordinates and attrs are written by xarray, the data variables created by xarray's
    netCDF store from `template` (so the file reads back as xarray would have written the
    whole Dataset) and filled from the parts (over dim ``point``, the flat C-order index of
    `point_dims`; the ring tables flat over ``entry``, `ENTRY_COUNT` entries a point). The
    checksum is computed from the values as they are written, in the order `data_checksum`
    reads them, so the file is not read again. A part in `trusted` (one this process wrote or
    has already checked) is read without checking its checksum again. Returns the length of
    the longest string of each variable of strings (see `open_streamed`).
    """
    tmp = path.with_name(path.name + ".tmp")
    shape = tuple(template.sizes[d] for d in point_dims)
    try:
        _to_netcdf(template, tmp, encoding, writer=_CoordinatesOnly(set(template.data_vars)))
        coords = {name: np.asarray(variable.values) for name, variable in template.coords.items()}
        # filled through h5py itself: a write through h5netcdf's variables costs ~10 ms
        # (it looks up the dimension scales every time), one through h5py ~50 us
        with h5py.File(tmp, "r+") as f:
            targets = {name: f[name] for name in template.data_vars}
            checksum, widths = _fill(targets, template, coords, part_paths, shape, progress, trusted)
        with h5netcdf.File(tmp, "a") as f:
            f.attrs[CHECKSUM_ATTR] = checksum
        _fsync(tmp)
        os.replace(tmp, path)
        return widths
    except OSError as exc:
        with contextlib.suppress(OSError):
            tmp.unlink()
        reason = exc.strerror or str(exc)
        raise StoreWriteError(f"cannot write {path}: {reason}") from None
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise


class _FixedWidthText(xr.backends.BackendArray):
    """Variable-length strings of a file read as fixed-width text of `dtype`, only the part indexed."""

    def __init__(self, array, dtype):
        self.array, self.shape, self.dtype = array, array.shape, np.dtype(dtype)

    def __getitem__(self, key):
        return np.asarray(self.array[key]).astype(self.dtype)


def open_streamed(path: Path, widths: dict[str, int]) -> xr.Dataset:
    """``xr.open_dataset(path)`` of a file `write_streamed` made, its strings read when used.

    xarray turns a variable of strings into fixed-width text as it opens the file, reading all
    of it (600 bytes a point for the messages: 600 MB for a 1000 x 1000 map). Here the longest
    string of each is known from the write (`widths`), so the same text of the same dtype is
    read a slab at a time, when used. The file is opened once (each opening reads the
    metadata of every variable, ~0.1 s): xarray opens the Dataset from our store, which it
    closes with the Dataset.
    """
    store = xr.backends.H5NetCDFStore.open(str(path), mode="r")
    try:
        ds = xr.open_dataset(store, drop_variables=list(widths))
        order = list(store.ds.variables)
        for name, width in widths.items():
            raw = store.open_store_variable(name, store.ds.variables[name])
            text = xr.core.indexing.LazilyIndexedArray(_FixedWidthText(raw._data, f"<U{max(width, 1)}"))
            attrs = {k: v for k, v in raw.attrs.items() if k != "coordinates"}
            ds[name] = xr.Variable(raw.dims, text, attrs)
    except BaseException:
        store.close()
        raise
    close = ds._close
    ds = ds[[name for name in order if name in ds.data_vars]]  # in the file's order
    ds.set_close(close)
    return ds


class _CoordinatesOnly:
    """An xarray writer that writes the values of every variable but `skip`: those are created, filled later."""

    def __init__(self, skip: set):
        self.skip = skip

    def add(self, source, target, region=None):
        if target.variable_name not in self.skip:
            target[...] = source

    def sync(self):
        pass


def _read_part(path: Path, names: list[str], trusted: frozenset) -> dict[str, np.ndarray]:
    """Some variables of a part; checked against its checksum unless it is in `trusted`.

    A trusted part is read through h5py: the values xarray would decode (the part's
    variables carry no scale, offset or masked fill value but NaN), at ~1/20 of the cost.
    """
    if path not in trusted:
        part = read_verified(path)
        return {name: part[name].values for name in names}
    with h5py.File(path, "r") as f:
        return {name: f[name][...] for name in names}


def _fill(targets, template, coords, part_paths, shape, progress, trusted=frozenset()) -> tuple[str, dict]:
    """Fill the data variables from the parts; return the checksum of the whole file and the widths of its strings.

    The variables over the points only are gathered whole (a few tens of bytes a point) and
    written in one call each; the messages and each ring table are gathered from the parts
    one variable at a time (in their compact, unpadded form) and written and hashed a block
    of points at a time, so that no padded table is ever held whole.
    """
    size = math.prod(shape)
    heavy = [name for name in targets if RING_DIM in template[name].dims or template[name].dtype.kind in "OUS"]
    grid = {name: np.empty(size, template[name].dtype) for name in targets if name not in heavy}
    counts = np.zeros(size, np.int64)
    done = np.zeros(size, bool)
    layout = []  # per part: its path and its points
    bar = tqdm(part_paths, desc="writing the store", unit="part", disable=None if progress is None else not progress,
               file=sys.stderr, leave=False)  # fmt: skip
    for part_path in bar:
        part = _read_part(part_path, [PART_POINT, ENTRY_COUNT, *grid], trusted)
        points = part[PART_POINT].astype(np.int64)
        if done[points].any():
            raise RuntimeError(f"points {points[done[points]][:5]} were saved twice in {part_path}")
        done[points] = True
        for name, values in grid.items():
            values[points] = part[name]
        counts[points] = part[ENTRY_COUNT]
        layout.append((part_path, points))
        del part
    bar.close()
    if not done.all():
        raise RuntimeError(f"{size - int(done.sum())} points are in no part of the journal")
    del done
    offsets = np.concatenate([[0], np.cumsum(counts)])
    digest = hashlib.sha256()
    widths = {}
    for name in sorted([*coords, *targets]):
        if name in coords:
            values = coords[name]
            _hash_variable(digest, name, values.shape, values.dtype, [values])
        elif name in grid:
            values = grid.pop(name).reshape(shape)
            targets[name][...] = values
            _hash_variable(digest, name, values.shape, values.dtype, [values])
        elif RING_DIM in template[name].dims:
            _fill_ring_table(digest, name, targets[name], _gathered(name, layout, counts, offsets), counts, shape)
        else:
            values = _gathered(name, layout, counts, offsets).reshape(shape)
            widths[name] = _fill_strings(digest, name, targets[name], values)
            del values
    return digest.hexdigest(), widths


def _fill_strings(digest, name: str, target, values: np.ndarray) -> int:
    """Write and hash a variable of strings, given whole, a slab at a time; return the longest string's length."""
    step = max(1, SLAB_BYTES // (STRING_BYTES * math.prod(values.shape[1:])))
    slabs = [values[start : start + step] for start in range(0, values.shape[0], step)]
    for start, slab in zip(range(0, values.shape[0], step), slabs):
        target[start : start + step] = slab
    _hash_variable(digest, name, values.shape, values.dtype, slabs)
    return max(map(len, values.ravel().tolist()), default=0)


def _gathered(name: str, layout: list, counts: np.ndarray, offsets: np.ndarray) -> np.ndarray:
    """One variable of all parts in C order of the points: a ring table flat (`counts` entries a point)."""
    out = None
    for part_path, points in layout:
        with h5py.File(part_path, "r") as f:
            variable = f[name]
            values = variable.asstr()[...] if h5py.check_string_dtype(variable.dtype) else variable[...]
        if values.dtype.kind in "OUS":
            if out is None:
                out = np.empty(counts.size, object)
            out[points] = values
            continue
        if out is None:
            out = np.empty(int(offsets[-1]), values.dtype)
        part_counts = counts[points]
        starts = np.cumsum(part_counts) - part_counts
        out[np.repeat(offsets[:-1][points] - starts, part_counts) + np.arange(values.size)] = values
    return out


def usable_cores() -> int:
    """The number of cores this process may use: a sweep's default workers, the final write's threads."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not on Linux
        return os.cpu_count() or 1


def _fill_ring_table(digest, name, target, flat, counts, shape) -> None:
    """Write and hash a ring table, given flat in C order of the points, a block of whole rows at a time.

    Written chunk by chunk, compressed here as HDF5's deflate filter would (`write_direct_chunk`:
    no chunk cache, one call a chunk). Only the chunks holding some entry are written: the
    rest is NaN padding, the variable's fill value, and reads back as such. zlib and
    hashlib release the GIL, so a block's chunks are compressed on every core while it is
    hashed in another thread (in order: the digest is the same) and written here.
    """
    width = target.shape[-1]
    digest.update(f"{name}|{(*shape, width)}|{flat.dtype.str}|".encode())
    last = shape[-1]
    rows = math.prod(shape[:-1])
    if width == 0:
        return
    step = max(1, SLAB_BYTES // (last * width * flat.itemsize))
    offsets = np.concatenate([[0], np.cumsum(counts)])
    # chunks of one row each (as `_encoding` makes them) are written directly; other layouts row by row
    direct = target.chunks is not None and all(n == 1 for n in target.chunks[:-2])
    chunk_points, chunk_rings = target.chunks[-2:] if direct else (last, width)
    level = target.compression_opts if target.compression == "gzip" else None
    compress = (lambda data: data) if level is None else (lambda data: zlib.compress(data, level))
    # a row padded to whole chunks, so that every chunk is a plain slice of it
    row_table = np.full((-(-last // chunk_points) * chunk_points, -(-width // chunk_rings) * chunk_rings), np.nan)
    with (
        concurrent.futures.ThreadPoolExecutor(usable_cores()) as pool,  # the workers are done
        concurrent.futures.ThreadPoolExecutor(1) as hasher,
    ):
        for row in range(0, rows, step):
            a, b = row * last, min(rows, row + step) * last
            block_counts = counts[a:b]
            block = padded(flat[offsets[a] : offsets[b]], block_counts, width)
            hashed = hasher.submit(digest.update, block.reshape(-1).view(np.uint8))
            keys, chunks = [], []
            for r in range(row, min(rows, row + step)):
                index = np.unravel_index(r, shape[:-1]) if len(shape) > 1 else ()
                row_counts = block_counts[(r - row) * last : (r - row + 1) * last]
                row_table[:last, :width] = block[(r - row) * last : (r - row + 1) * last]
                for start in range(0, last, chunk_points):
                    filled = int(row_counts[start : start + chunk_points].max(initial=0))
                    for ring in range(0, filled, chunk_rings):
                        chunk = row_table[start : start + chunk_points, ring : ring + chunk_rings]
                        if not direct:
                            target[(*index, slice(0, last), slice(0, width))] = chunk[:last, :width]
                            continue
                        keys.append((*index, start, ring))
                        chunks.append(np.ascontiguousarray(chunk).tobytes())
            for key, data in zip(keys, pool.map(compress, chunks)):
                target.id.write_direct_chunk(key, data)
            hashed.result()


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
        #: the parts this process wrote or checked: the final write reads them unchecked
        self._verified: set[Path] = set()
        #: the widest ring dimension of the parts saved so far
        self.ring_width = 0

    # -- opening ----------------------------------------------------------------------------
    def complete(self) -> xr.Dataset | None:
        """The finished sweep, if the final file exists and matches; else None."""
        if self.path.is_dir():
            raise ValueError(f"store={str(self.path)!r} is a directory; give the path of a .nc file")
        if not self.path.exists():
            return None
        try:
            ds = read_verified(self.path, load=False)
        except StoreCorruptError as exc:
            raise StoreCorruptError(
                f"the finished store is damaged: {exc}; remove it and run the sweep again"
            ) from None
        try:
            self._check(ds, self.path)
        except StoreMismatchError:
            ds.close()
            raise
        return ds

    def open(self) -> np.ndarray:
        """Create or reopen the journal, lock it, and return the flat indices of the points already saved."""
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
        saved = []
        for part_path in self.parts():
            self._next_part = max(self._next_part, int(part_path.stem[len(PART_PREFIX) :]) + 1)
            try:
                part = read_verified(part_path)
                if ENTRY_COUNT not in part:
                    raise StoreCorruptError(f"{part_path} holds its ring tables in an older layout")
            except StoreCorruptError as exc:
                self._set_aside(part_path, exc)
                continue
            self._verified.add(part_path)
            saved.append(part[PART_POINT].values)
            self.ring_width = max(self.ring_width, int(part[ENTRY_COUNT].values.max(initial=0)))
        return np.concatenate(saved) if saved else np.empty(0, np.int64)

    def parts(self) -> list[Path]:
        """The parts in the journal, oldest first."""
        return sorted(self.journal.glob(PART_PREFIX + "*.nc"))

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
        self._verified.add(path)
        self.ring_width = max(self.ring_width, int(part[ENTRY_COUNT].values.max(initial=0)))
        return path

    def finish_streamed(
        self, template: xr.Dataset, point_dims: tuple, encoding: dict, progress: bool | None = None
    ) -> xr.Dataset:
        """Write the final file from the parts, one at a time, and remove the journal; return it opened.

        `template` describes the final Dataset: its coordinates, attrs and data variables
        (dims, dtype, attrs; their values are not read). Every point's values come from
        the parts, and the final file holds exactly what the Dataset over all parts would
        (`tests/reduced/test_store.py` checks it), without all of them in memory at once.
        """
        try:
            widths = write_streamed(
                template, self.parts(), self.path, point_dims, encoding, progress, frozenset(self._verified)
            )
        except StoreWriteError as exc:
            self.close()
            raise StoreWriteError(
                f"{exc}; every point is kept in {self.journal}: run the same sweep again once the cause is gone"
            ) from None
        except BaseException:
            self.close()
            raise
        self.remove_journal()
        return open_streamed(self.path, widths)

    def remove_journal(self) -> None:
        """Release the lock and remove the journal (damaged parts set aside stay)."""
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
