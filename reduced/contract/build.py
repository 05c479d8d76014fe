"""Cheap construction of the result Datasets, checked against xarray's public constructor.

A run of the reduced model takes a fraction of a millisecond; xarray's public constructors
spend ~0.3 ms aligning and validating inputs that are already aligned numpy arrays, and even
``xarray.Variable(..., fastpath=True)`` costs 1 us a variable. So the results are assembled
from Variables whose slots are set directly (what that constructor stores for a numpy
array), in a Dataset or DataArray whose slots are set as xarray's internal
``_construct_direct`` sets them (past the Python-level ``__setattr__`` of xarray's objects,
0.3 us a slot); `dataset_values` reads results back the same way. That is a private API: on
first use the fast path builds a probe Dataset and DataArray both ways, and is used only if
they are identical, down to every slot of every object. A mismatch, or any exception of the
fast path later, switches to the public constructors for good (and says so once, as a
RuntimeWarning), so a changed xarray costs speed, never correctness.
"""

from __future__ import annotations

import warnings

import numpy as np
import xarray as xr

#: None until the fast path has been checked; then whether it is used
_fast_path: bool | None = None


def fast_path_enabled() -> bool:
    """Whether Datasets are built through the fast path (checked on the first call)."""
    global _fast_path
    if _fast_path is None:
        _fast_path = _probe()
    return _fast_path


def set_fast_path(enabled: bool | None) -> None:
    """Force the fast path on or off; None checks it again on the next build (for tests)."""
    global _fast_path
    _fast_path = enabled


def _disable(reason: str) -> None:
    global _fast_path
    _fast_path = False
    warnings.warn(
        f"multiring: building results through xarray's public constructors from now on ({reason})",
        RuntimeWarning,
        stacklevel=3,
    )


def _probe() -> bool:
    t = np.linspace(0.0, 1.0, 3)
    data_vars = {"a": (("t",), t**2, {"units": "R0"}), "n": ((), 3, {"units": "1"})}
    coords = {"time": (("t",), t, {"units": "tau_ev"})}
    try:
        fast = _fast_dataset(data_vars, coords, {"x": 1.0})
        public = _public_dataset(data_vars, coords, {"x": 1.0})
        same = (
            fast.identical(public)
            and _same_container_slots(fast, public, "_variables")
            and all(_same_slots(fast.variables[k], public.variables[k]) for k in public.variables)
        )
        spec = (("r",), t, {"units": "1"})
        r_coords = {"radius": (("r",), t + 0.5, {"units": "R0"})}
        fast = _fast_dataarray("mu", spec, r_coords)
        public = _public_dataarray("mu", spec, r_coords)
        same = same and fast.identical(public) and _same_slots(fast.variable, public.variable)
        same = same and _same_container_slots(fast, public, "_variable", "_coords")
        same = same and all(_same_slots(fast.coords[k].variable, public.coords[k].variable) for k in r_coords)
    except Exception as exc:  # noqa: BLE001 - any failure of a private API means: do not use it
        warnings.warn(f"multiring: xarray's fast path failed its check ({exc!r})", RuntimeWarning, stacklevel=3)
        return False
    if not same:
        warnings.warn("multiring: xarray's fast path differs from the public constructor", RuntimeWarning, stacklevel=3)
    return bool(same)


def _slots(cls) -> set:
    return {name for klass in cls.__mro__ for name in getattr(klass, "__slots__", ())}


def _same_slots(fast: xr.Variable, public: xr.Variable) -> bool:
    """Whether two Variables hold the same things in every slot (arrays: same type and values)."""
    if type(fast) is not type(public):
        return False
    for name in _slots(type(public)) - {"__weakref__", "__dict__"}:
        missing = object()
        a, b = getattr(fast, name, missing), getattr(public, name, missing)
        if (a is missing) != (b is missing):
            return False
        if isinstance(b, np.ndarray):
            if type(a) is not type(b) or a.dtype != b.dtype or not np.array_equal(a, b):
                return False
        elif a is not b and a != b:
            return False
    return True


def _same_container_slots(fast, public, *skip: str) -> bool:
    """Whether a Dataset or DataArray holds the same plain things in every slot but `skip` (the variables)."""
    if type(fast) is not type(public):
        return False
    for name in _slots(type(public)) - {"__weakref__", "__dict__", *skip}:
        missing = object()
        a, b = getattr(fast, name, missing), getattr(public, name, missing)
        if (a is missing) != (b is missing) or type(a) is not type(b) or (a is not b and a != b):
            return False
    return True


def _check_coordinates(specs: dict, coords: dict) -> None:
    if not coords:
        return
    names = coords.keys()
    if all(names.isdisjoint(spec[0]) for spec in specs.values()):
        return
    clash = set(names) & {d for spec in specs.values() for d in spec[0]}
    raise ValueError(f"coordinates {sorted(clash)} share a dimension's name")


def make_dataset(data_vars: dict, coords: dict, attrs: dict) -> xr.Dataset:
    """A Dataset from ``name: (dims, values, attrs)`` tuples, identical to ``xr.Dataset(...)``.

    Coordinates must not share a dimension's name: they carry no index (the models'
    coordinates, such as ``time`` over ``t``, are not unique at switching events anyway).
    """
    if fast_path_enabled():
        try:
            return _fast_dataset(data_vars, coords, attrs)
        except ValueError:
            raise  # the inputs are wrong (sizes that disagree), not the fast path
        except Exception as exc:  # noqa: BLE001 - see the module docstring
            _disable(f"the fast Dataset path raised {exc!r}")
    _check_coordinates({**coords, **data_vars}, coords)
    return _public_dataset(data_vars, coords, attrs)


def make_dataarray(name: str, spec: tuple, coords: dict) -> xr.DataArray:
    """A DataArray from ``(dims, values, attrs)`` specs, identical to ``xr.DataArray(...)``."""
    if fast_path_enabled():
        try:
            return _fast_dataarray(name, spec, coords)
        except ValueError:
            raise  # the inputs are wrong (sizes that disagree), not the fast path
        except Exception as exc:  # noqa: BLE001 - see the module docstring
            _disable(f"the fast DataArray path raised {exc!r}")
    _check_coordinates({name: spec, **coords}, coords)
    return _public_dataarray(name, spec, coords)


_VARIABLE = xr.Variable
_DATASET = xr.Dataset
_DATAARRAY = xr.DataArray
_SETSLOT = object.__setattr__
#: the key of a DataArray's own Variable among its coordinates' while they are built
_THE_ARRAY = object()


def dataset_values(ds: xr.Dataset, names: tuple) -> list:
    """``[ds.variables[name].values for name in names]``, without its cost for the numpy arrays results hold.

    A name that `ds` lacks raises KeyError.
    """
    if _fast_path and type(ds) is _DATASET:
        variables = ds._variables
        out = []
        for name in names:
            variable = variables[name]
            data = variable._data
            out.append(data if type(data) is np.ndarray else variable.values)
        return out
    variables = ds.variables
    return [variables[name].values for name in names]


def _variable(spec) -> xr.Variable:
    """What ``xr.Variable(dims, values, attrs, fastpath=True)`` builds for numpy values.

    The public path also probes for dask and other array libraries on first use, which
    imports them (~1 s).
    """
    dims, data, attrs = spec
    if type(data) is not np.ndarray:
        data = np.asarray(data)
    if type(dims) is not tuple:
        dims = (dims,) if isinstance(dims, str) else tuple(dims)
    if len(dims) != data.ndim:
        raise ValueError(f"dimensions {dims} must have the same length as the number of data dimensions, {data.ndim}")
    var = object.__new__(_VARIABLE)
    var._dims = dims
    var._data = data
    var._attrs = dict(attrs) if attrs else None
    var._encoding = None
    return var


def _fast_variables(*groups: dict) -> tuple[dict, dict]:
    """The Variables of some groups of specs (`_variable` on each) and their dimension sizes."""
    variables = {}
    sizes: dict = {}
    checked_dims = checked_shape = None
    new = object.__new__
    for specs in groups:
        # `_variable` inlined: a result has up to 15 variables, and a call costs 0.1 us
        for name, (dims, data, var_attrs) in specs.items():
            if type(data) is not np.ndarray:
                data = np.asarray(data)
            if type(dims) is not tuple:
                dims = (dims,) if isinstance(dims, str) else tuple(dims)
            shape = data.shape
            if dims is not checked_dims or shape != checked_shape:  # runs of variables share them
                if len(dims) != len(shape):
                    raise ValueError(f"dimensions {dims} must have the same length as the number of data dimensions")
                for dim, size in zip(dims, shape):
                    if sizes.setdefault(dim, size) != size:
                        raise ValueError(f"dimension {dim!r} has sizes {sizes[dim]} and {size}")
                checked_dims, checked_shape = dims, shape
            var = new(_VARIABLE)
            var._dims = dims
            var._data = data
            var._attrs = dict(var_attrs) if var_attrs else None
            var._encoding = None
            variables[name] = var
    return variables, sizes


def _fast_dataset(data_vars: dict, coords: dict, attrs: dict) -> xr.Dataset:
    variables, sizes = _fast_variables(coords, data_vars)
    if coords and not sizes.keys().isdisjoint(coords):
        # the check of `_check_coordinates`: the dimensions are those of all the variables
        _check_coordinates({**coords, **data_vars}, coords)
    # what ``xr.Dataset._construct_direct(variables, set(coords), sizes, dict(attrs))`` stores
    obj = object.__new__(_DATASET)
    setslot = _SETSLOT
    setslot(obj, "_variables", variables)
    setslot(obj, "_coord_names", set(coords))
    setslot(obj, "_dims", sizes)
    setslot(obj, "_indexes", {})
    setslot(obj, "_attrs", dict(attrs))
    setslot(obj, "_close", None)
    setslot(obj, "_encoding", None)
    return obj


def _public_dataset(data_vars: dict, coords: dict, attrs: dict) -> xr.Dataset:
    return xr.Dataset(
        {k: xr.Variable(*v) for k, v in data_vars.items()},
        coords={k: xr.Variable(*v) for k, v in coords.items()},
        attrs=dict(attrs),
    )


def _fast_dataarray(name: str, spec: tuple, coords: dict) -> xr.DataArray:
    coord_vars, sizes = _fast_variables(coords, {_THE_ARRAY: spec})
    variable = coord_vars.pop(_THE_ARRAY)
    if coords and not sizes.keys().isdisjoint(coords):
        _check_coordinates({name: spec, **coords}, coords)
    # what ``xr.DataArray._construct_direct(variable, coord_vars, name, {})`` stores
    obj = object.__new__(_DATAARRAY)
    setslot = _SETSLOT
    setslot(obj, "_variable", variable)
    setslot(obj, "_coords", coord_vars)
    setslot(obj, "_name", name)
    setslot(obj, "_indexes", {})
    setslot(obj, "_close", None)
    return obj


def _public_dataarray(name: str, spec: tuple, coords: dict) -> xr.DataArray:
    return xr.DataArray(xr.Variable(*spec), coords={k: xr.Variable(*v) for k, v in coords.items()}, name=name)
