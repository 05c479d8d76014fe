"""The SHA-256 of a store file's data (``multiring_sha256``), computed at once or a slab at a time.

The checksum covers every variable's name, type, shape and values, in name order; not the
attributes (the identity check of `reduced.sweeps.journal` covers those). Its definition
never changes, so that every store written before still verifies. The same digest is
reached from a Dataset in memory (`data_checksum`), from a file read a slab at a time
(`file_checksum`) and from the slabs of the final file as they are written
(`reduced.sweeps.streamed`).
"""

from __future__ import annotations

import hashlib
import itertools
import math
from pathlib import Path

import numpy as np
import xarray as xr

#: the attribute of every store file that holds the checksum of its data
CHECKSUM_ATTR = "multiring_sha256"
#: the netCDF engine of every store file
ENGINE = "h5netcdf"
#: bytes of one variable read (or padded) at a time while a file is hashed or written
SLAB_BYTES = 4 * 2**20
#: bytes a string is counted for in a slab: strings are read as fixed-width text of 128 characters of 4 bytes
STRING_BYTES = 512


def slab_rows(shape: tuple, itemsize: int) -> int:
    """Rows (along the first dimension) of a C-order array of `shape` that make a slab of about `SLAB_BYTES`."""
    return max(1, SLAB_BYTES // (max(math.prod(shape[1:]), 1) * itemsize))


def data_checksum(ds: xr.Dataset) -> str:
    """SHA-256 of a Dataset's data: each variable's name, type, shape and values, in name order.

    Strings are hashed as text, so fixed-width and variable-length strings (as netCDF reads
    them back) hash alike; attributes are not part of it (the identity check covers them).
    """
    digest = hashlib.sha256()
    for name in sorted(ds.variables):
        values = np.asarray(ds.variables[name].values)
        hash_variable(digest, name, values.shape, values.dtype, [values])
    return digest.hexdigest()


def hash_variable(digest, name: str, shape: tuple, dtype: np.dtype, slabs) -> None:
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


def file_checksum(path: Path) -> str:
    """`data_checksum` of a store file, read a slab at a time (a file larger than memory can be checked)."""
    with xr.open_dataset(path, engine=ENGINE) as ds:
        digest = hashlib.sha256()
        for name in sorted(ds.variables):
            variable = ds.variables[name]
            if variable.ndim == 0 or variable.size == 0:
                values = np.asarray(variable.values)
                hash_variable(digest, name, values.shape, values.dtype, [values])
                continue
            itemsize = STRING_BYTES if variable.dtype.kind in "OUS" else variable.dtype.itemsize
            step = slab_rows(variable.shape, itemsize)
            slabs = (np.asarray(variable[i : i + step].values) for i in range(0, variable.shape[0], step))
            first = next(slabs)
            hash_variable(digest, name, variable.shape, first.dtype, itertools.chain([first], slabs))
        return digest.hexdigest()
