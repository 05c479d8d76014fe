"""Names, units and fast construction of the result datasets shared by all models.

Every model returns a time series over the dimension ``t`` with the variables below, so
that comparing two models is a subtraction. At each stick/slip switch the series holds two
samples at the same time: the last of the old state and the first of the new one.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

STATE_SLIP = 0
STATE_STICK = 1
STATE_CONSTANT = 2
STATE_ATTRS = {
    "long_name": "contact-line state",
    "units": "1",
    "flag_values": np.array([STATE_SLIP, STATE_STICK, STATE_CONSTANT], dtype=np.int8),
    "flag_meanings": "slip stick constant_friction",
}

#: units and long names of the time-series variables shared by all models
TIME_SERIES = {
    "time": ("tau_ev", "time in units of tau_ev = V0/|dV/dt(0)|"),
    "contact_radius": ("R0", "contact-line radius R/R0"),
    "contact_angle": ("rad", "contact angle theta"),
    "volume": ("V0", "drop volume V/V0"),
    "height": ("R0", "height at the centre H/R0"),
    "deposited_fraction": ("1", "solute deposited on the substrate, fraction of the initial mass"),
}


def attrs_of(name: str) -> dict:
    """The units and long name of a shared variable."""
    units, long_name = TIME_SERIES[name]
    return {"units": units, "long_name": long_name}


def make_dataset(data_vars: dict, coords: dict, attrs: dict) -> xr.Dataset:
    """Build a Dataset from ``name: (dims, values, attrs)`` tuples, cheaply.

    Coordinates must not share a dimension's name: they carry no index (the models'
    coordinates, such as ``time`` over ``t``, are not unique at switching events anyway).

    The public constructor spends ~0.3 ms aligning and validating, which dominates a run of
    the reduced model; the inputs here are already aligned numpy arrays, so the
    Dataset is assembled directly from `xarray.Variable` objects. Where that internal
    constructor is missing the public one is used; `tests/test_dataset.py` checks both agree.
    """
    # fastpath: the values are numpy arrays or scalars already
    variables = {
        name: xr.Variable(spec[0], np.asarray(spec[1]), spec[2], fastpath=True)
        for name, spec in {**coords, **data_vars}.items()
    }
    construct = getattr(xr.Dataset, "_construct_direct", None)
    if construct is None:  # pragma: no cover - depends on the xarray version
        return xr.Dataset(
            {k: variables[k] for k in data_vars}, coords={k: variables[k] for k in coords}, attrs=attrs
        )
    clash = set(coords) & {d for spec in {**coords, **data_vars}.values() for d in spec[0]}
    if clash:
        raise ValueError(f"coordinates {sorted(clash)} share a dimension's name")
    dims: dict = {}
    for var in variables.values():
        for dim, size in zip(var.dims, var.shape):
            if dims.setdefault(dim, size) != size:
                raise ValueError(f"dimension {dim!r} has sizes {dims[dim]} and {size}")
    return construct(variables, set(coords), dims=dims, attrs=dict(attrs))


def netcdf_safe(attrs: dict) -> dict:
    """Attributes converted to what netCDF stores: no None, no bool, no dicts."""
    out = {}
    for key, value in attrs.items():
        if value is None:
            continue
        if isinstance(value, (bool, np.bool_)):
            value = int(value)
        elif isinstance(value, dict):
            raise TypeError(f"attribute {key!r} is a dict, which netCDF cannot store")
        out[key] = value
    return out


def make_dataarray(name: str, spec: tuple, coords: dict) -> xr.DataArray:
    """Build a DataArray from ``(dims, values, attrs)`` specs, cheaply (see `make_dataset`)."""
    # fastpath, as in make_dataset: the slow path also probes for dask and other array
    # libraries on first use, which imports them (about a second)
    variable = xr.Variable(spec[0], np.asarray(spec[1]), spec[2], fastpath=True)
    coord_vars = {k: xr.Variable(v[0], np.asarray(v[1]), v[2], fastpath=True) for k, v in coords.items()}
    construct = getattr(xr.DataArray, "_construct_direct", None)
    if construct is None or set(coords) & set(variable.dims):  # pragma: no cover
        return xr.DataArray(variable, coords=coord_vars, name=name)
    return construct(variable, coord_vars, name, {})
