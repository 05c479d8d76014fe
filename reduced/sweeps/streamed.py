"""The final file of a sweep, written from the journal's parts without holding the results whole.

Held in memory, a sweep's results are mostly NaN padding of the ring tables (a 1000 x 1000
map with 128 rings a point is 3 GB, for ~14 rings a point on average). So the final file is
written a variable at a time in C order of the points, from the parts: the variables over
the points whole (a few tens of bytes a point), the messages and each ring table gathered
unpadded and padded a slab at a time, the ring tables in chunks of 16 rings of which those
holding only padding are never written. Its checksum is computed from the slabs as they are
written, so the file is not read again.
"""

from __future__ import annotations

import concurrent.futures
import hashlib
import math
import sys
import zlib
from pathlib import Path

import h5netcdf
import h5py
import numpy as np
import xarray as xr
from tqdm.auto import tqdm
from xarray.backends.locks import HDF5_LOCK

from .checksum import CHECKSUM_ATTR, STRING_BYTES, hash_variable, slab_rows
from .files import GuardedFile, read_verified, replaced_atomically
from .journal import ENTRY_COUNT, PART_POINT, padded

#: the dim of the ring table in the final file
RING_DIM = "ring"


def write_streamed(
    template: xr.Dataset,
    part_paths: list[Path],
    path: Path,
    point_dims: tuple,
    encoding: dict,
    progress: bool | None,
    trusted: frozenset,
    threads: int,
) -> dict[str, int]:
    """Write the Dataset over `point_dims` that the parts hold, part by part, as `write_atomic` would write it.

    The coordinates and attrs are written by xarray, the data variables created by xarray's
    netCDF store from `template` (so the file reads back as xarray would have written the
    whole Dataset) and filled from the parts (over dim ``point``, the flat C-order index of
    `point_dims`; the ring tables flat over ``entry``, `ENTRY_COUNT` entries a point). The
    checksum is computed from the values as they are written, in the order `data_checksum`
    reads them. A part in `trusted` (one this process wrote or has already checked) is read
    without checking its checksum again. The ring tables are compressed on `threads` threads.
    Returns the length of the longest string of each variable of strings (see
    `reduced.sweeps.finished.open_streamed`).
    """
    shape = tuple(template.sizes[d] for d in point_dims)
    with replaced_atomically(path) as tmp:
        # Every HDF5 opening of the file goes through one GuardedFile, and each is closed
        # (in the order opened) before the next: HDF5 never sees a failed write, and no HDF5
        # object outlives its block. A write that failed is raised (an OSError) at the next
        # step of ours, and the open ``with`` closes the HDF5 file on its way out.
        disk = GuardedFile(tmp)
        try:
            _to_netcdf(template, disk, encoding, writer=_CoordinatesOnly(set(template.data_vars)))
            disk.raise_error()
            coords = {name: np.asarray(variable.values) for name, variable in template.coords.items()}
            # filled through h5py itself: a write through h5netcdf's variables costs ~10 ms
            # (it looks up the dimension scales every time), one through h5py ~50 us
            with h5py.File(disk, "r+") as f:
                targets = {name: f[name] for name in template.data_vars}
                parts = _PartIndex(template, targets, part_paths, shape, progress, trusted)
                checksum, widths = _fill(targets, template, coords, parts, threads, disk)
                del targets
            disk.raise_error()
            with h5netcdf.File(disk, "a") as f:
                f.attrs[CHECKSUM_ATTR] = checksum
            disk.raise_error()
        finally:
            disk.close()
    return widths


def _to_netcdf(ds: xr.Dataset, path, encoding: dict, writer) -> None:
    """``ds.to_netcdf(path, engine="h5netcdf", encoding=encoding)`` for numpy arrays, the values through `writer`.

    The calls `to_netcdf` makes into xarray's netCDF store, with a writer that may leave some
    values out (`_CoordinatesOnly`), and the HDF5 lock xarray takes when dask has no
    scheduler (asking dask imports dask.distributed).
    """
    store = xr.backends.H5NetCDFStore.open(path, mode="w", lock=HDF5_LOCK)
    try:
        variables, attrs = xr.conventions.encode_dataset_coordinates(ds)
        for name, settings in encoding.items():
            variables[name].encoding = dict(settings)
        store.store(variables, attrs, set(encoding), writer)
        writer.sync()
    finally:
        store.close()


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


def _is_heavy(variable) -> bool:
    """Whether a variable is written a slab at a time: a ring table, or strings."""
    return RING_DIM in variable.dims or variable.dtype.kind in "OUS"


class _PartIndex:
    """Where each point's results are in the parts, and the light variables (over the points only) gathered whole.

    Reading every part once, it learns each part's points, each point's ring-table entry
    count and the values of the variables over the points only (a few tens of bytes a
    point); a point saved twice, or in no part, is an error.
    """

    def __init__(self, template, targets, part_paths, shape, progress, trusted):
        self.shape = shape
        size = math.prod(shape)
        #: the variables over the points only, flat in C order
        #: (a model's curves too: their values over the points and the curve's own dim)
        self.light = {
            name: np.empty((size, *template[name].shape[len(shape) :]), template[name].dtype)
            for name in targets
            if not _is_heavy(template[name])
        }
        #: ring-table entries of each point
        self.counts = np.zeros(size, np.int64)
        #: per part: its path and its points
        self.layout = []
        done = np.zeros(size, bool)
        disable = None if progress is None else not progress
        bar = tqdm(part_paths, desc="writing the store", unit="part", disable=disable, file=sys.stderr, leave=False)
        for part_path in bar:
            part = _read_part(part_path, [PART_POINT, ENTRY_COUNT, *self.light], trusted)
            points = part[PART_POINT].astype(np.int64)
            if done[points].any():
                raise RuntimeError(f"points {points[done[points]][:5]} were saved twice in {part_path}")
            done[points] = True
            for name, values in self.light.items():
                values[points] = part[name]
            self.counts[points] = part[ENTRY_COUNT]
            self.layout.append((part_path, points))
            del part
        bar.close()
        if not done.all():
            raise RuntimeError(f"{size - int(done.sum())} points are in no part of the journal")
        self.offsets = np.concatenate([[0], np.cumsum(self.counts)])

    def gathered(self, name: str) -> np.ndarray:
        """One variable of all parts in C order of the points: a ring table flat (`counts` entries a point)."""
        out = None
        for part_path, points in self.layout:
            with h5py.File(part_path, "r") as f:
                variable = f[name]
                values = variable.asstr()[...] if h5py.check_string_dtype(variable.dtype) else variable[...]
            if values.dtype.kind in "OUS":
                if out is None:
                    out = np.empty(self.counts.size, object)
                out[points] = values
                continue
            if out is None:
                out = np.empty(int(self.offsets[-1]), values.dtype)
            part_counts = self.counts[points]
            starts = np.cumsum(part_counts) - part_counts
            out[np.repeat(self.offsets[:-1][points] - starts, part_counts) + np.arange(values.size)] = values
        return out


def _fill(targets, template, coords, parts: _PartIndex, threads: int, disk: GuardedFile) -> tuple[str, dict]:
    """Fill the data variables from the parts; return the checksum of the whole file and the widths of its strings.

    The variables over the points only are written in one call each; the messages and each
    ring table are gathered from the parts one variable at a time (in their compact,
    unpadded form) and written and hashed a block of points at a time, so that no padded
    table is ever held whole. Variables are hashed in name order, as `data_checksum` does.
    A write to `disk` that failed stops the filling after the variable or block at hand.
    """
    digest = hashlib.sha256()
    widths = {}
    for name in sorted([*coords, *targets]):
        if name in coords:
            values = coords[name]
            hash_variable(digest, name, values.shape, values.dtype, [values])
        elif name in parts.light:
            values = parts.light.pop(name).reshape(template[name].shape)
            targets[name][...] = values
            disk.raise_error()
            hash_variable(digest, name, values.shape, values.dtype, [values])
        elif RING_DIM in template[name].dims:
            _fill_ring_table(digest, name, targets[name], parts.gathered(name), parts, threads, disk)
        else:
            values = parts.gathered(name).reshape(parts.shape)
            widths[name] = _fill_strings(digest, name, targets[name], values, disk)
            del values
    return digest.hexdigest(), widths


def _fill_strings(digest, name: str, target, values: np.ndarray, disk: GuardedFile) -> int:
    """Write and hash a variable of strings, given whole, a slab at a time; return the longest string's length."""
    step = slab_rows(values.shape, STRING_BYTES)
    slabs = [values[start : start + step] for start in range(0, values.shape[0], step)]
    for start, slab in zip(range(0, values.shape[0], step), slabs):
        target[start : start + step] = slab
        disk.raise_error()
    hash_variable(digest, name, values.shape, values.dtype, slabs)
    return max(map(len, values.ravel().tolist()), default=0)


def _fill_ring_table(
    digest, name: str, target, flat: np.ndarray, parts: _PartIndex, threads: int, disk: GuardedFile
) -> None:
    """Write and hash a ring table, given flat in C order of the points, a block of whole rows at a time.

    Only the chunks holding some entry are written (`_RowChunks`): the rest is NaN padding,
    the variable's fill value, and reads back as such. zlib and hashlib release the GIL, so
    a block's chunks are compressed on `threads` threads while it is hashed in another (in
    order: the digest is the same) and written here.
    """
    shape, counts, offsets = parts.shape, parts.counts, parts.offsets
    width = target.shape[-1]
    digest.update(f"{name}|{(*shape, width)}|{flat.dtype.str}|".encode())
    if width == 0:
        return
    last, rows = shape[-1], math.prod(shape[:-1])
    step = slab_rows((rows, last, width), flat.itemsize)
    row_chunks = _RowChunks(target, last, width)
    with (
        concurrent.futures.ThreadPoolExecutor(threads) as pool,
        concurrent.futures.ThreadPoolExecutor(1) as hasher,
    ):
        for row in range(0, rows, step):
            a, b = row * last, min(rows, row + step) * last
            block = padded(flat[offsets[a] : offsets[b]], counts[a:b], width)
            hashed = hasher.submit(digest.update, block.reshape(-1).view(np.uint8))
            keys, chunks = [], []
            for r in range(row, min(rows, row + step)):
                start = (r - row) * last
                index = np.unravel_index(r, shape[:-1]) if len(shape) > 1 else ()
                row_chunks.add(index, block[start : start + last], counts[a + start : a + start + last], keys, chunks)
            for key, data in zip(keys, pool.map(row_chunks.compress, chunks)):
                target.id.write_direct_chunk(key, data)
            hashed.result()
            disk.raise_error()


class _RowChunks:
    """The HDF5 chunks of one row of a ring table (the points along the last axis, all rings) that hold an entry.

    With chunks of one row each (as `reduced.sweeps.results._encoding` makes them) the
    chunks are compressed here as HDF5's deflate filter would and written directly
    (`write_direct_chunk`: no chunk cache, one call a chunk); another layout is written a
    row at a time through h5py.
    """

    def __init__(self, target, last: int, width: int):
        self.target, self.last, self.width = target, last, width
        self.direct = target.chunks is not None and all(n == 1 for n in target.chunks[:-2])
        self.points, self.rings = target.chunks[-2:] if self.direct else (last, width)
        self.level = target.compression_opts if target.compression == "gzip" else None
        # a row padded to whole chunks, so that every chunk is a plain slice of it
        self.table = np.full((-(-last // self.points) * self.points, -(-width // self.rings) * self.rings), np.nan)

    def compress(self, data: bytes) -> bytes:
        return data if self.level is None else zlib.compress(data, self.level)

    def add(self, index: tuple, values: np.ndarray, counts: np.ndarray, keys: list, chunks: list) -> None:
        """Append the keys and raw bytes of the chunks of row `index` that hold an entry (or write the row)."""
        if not self.direct:
            if counts.max(initial=0) > 0:
                self.target[(*index, slice(0, self.last), slice(0, self.width))] = values
            return
        self.table[: self.last, : self.width] = values
        for start in range(0, self.last, self.points):
            filled = int(counts[start : start + self.points].max(initial=0))
            for ring in range(0, filled, self.rings):
                chunk = self.table[start : start + self.points, ring : ring + self.rings]
                keys.append((*index, start, ring))
                chunks.append(np.ascontiguousarray(chunk).tobytes())
