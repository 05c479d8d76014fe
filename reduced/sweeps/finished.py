"""A finished store opened for reading: checked, returned open, its data read when used."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import xarray as xr

from .errors import StoreCorruptError, StoreMismatchError
from .files import read_verified
from .journal import check_identity


def open_finished(path: Path, grid: xr.Dataset) -> xr.Dataset | None:
    """The finished sweep of identity `grid` at `path`, checked a slab at a time and open; None if absent.

    A damaged file raises `StoreCorruptError`, one of another sweep `StoreMismatchError`.
    """
    if not path.exists():
        return None
    try:
        ds = read_verified(path, load=False)
    except StoreCorruptError as exc:
        raise StoreCorruptError(f"the finished store is damaged: {exc}; remove it and run the sweep again") from None
    try:
        check_identity(grid, ds, path)
    except StoreMismatchError:
        ds.close()
        raise
    return ds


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
