"""Results written as netCDF files, without asking dask how to write them."""

from __future__ import annotations

import os

import xarray as xr
from xarray.backends.locks import HDF5_LOCK


def write_netcdf(ds: xr.Dataset, path, encoding: dict | None = None) -> None:
    """``ds.to_netcdf(path, engine="h5netcdf", encoding=encoding)`` for a result built in memory (numpy arrays).

    `Dataset.to_netcdf` asks dask which scheduler runs, to choose its file locks, and the
    asking imports dask.distributed (~0.3 s, more than a small result takes to write). A
    Dataset in memory is written by no scheduler, so this takes the lock xarray takes then
    (the process-wide HDF5 lock; the per-file lock it adds guards dask's threads writing
    one file) and makes the calls `to_netcdf` makes: the file is the same.
    """
    if ds.chunks:
        raise ValueError("write_netcdf writes Datasets held in memory; this one has dask arrays (use to_netcdf)")
    store = xr.backends.H5NetCDFStore.open(os.fspath(path), mode="w", lock=HDF5_LOCK)
    try:
        ds.dump_to_store(store, encoding=encoding)
    finally:
        store.close()
