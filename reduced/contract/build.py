"""Cheap construction of the result Datasets, checked against xarray's public constructor.

A run of the reduced model takes a fraction of a millisecond; xarray's public constructors
spend ~0.3 ms aligning and validating inputs that are already aligned numpy arrays, and even
``xarray.Variable(..., fastpath=True)`` costs 1 us a variable. So the results are assembled
from Variables whose slots are set directly (what that constructor stores for a numpy
array) through xarray's internal ``_construct_direct``. That is a private API: on first use
the fast path builds a probe Dataset and DataArray both ways, and is used only if they are
identical, down to every slot of every Variable. A mismatch, or any exception of the fast
path later, switches to the public constructors for good (and says so once, as a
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
        same = fast.identical(public) and all(
            _same_slots(fast.variables[k], public.variables[k]) for k in public.variables
        )
        spec = (("r",), t, {"units": "1"})
        r_coords = {"radius": (("r",), t + 0.5, {"units": "R0"})}
        fast = _fast_dataarray("mu", spec, r_coords)
        public = _public_dataarray("mu", spec, r_coords)
        same = same and fast.identical(public) and _same_slots(fast.variable, public.variable)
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


def _check_coordinates(specs: dict, coords: dict) -> None:
    if not coords:
        return
    names = coords.keys()
    if all(names.isdisjoint(spec[0]) for spec in specs.values()):
        return
    clash = set(names) & {d for spec in specs.values() for d in spec[0]}
    raise ValueError(f"coordinates {sorted(clash)} share a dimension's name")


def _sizes(variables) -> dict:
    """The dimension sizes of some Variables, or a ValueError if two disagree."""
    dims: dict = {}
    for var in variables:
        _add_sizes(dims, var._dims, var._data.shape)
    return dims


def _add_sizes(dims: dict, names: tuple, shape: tuple) -> None:
    for dim, size in zip(names, shape):
        if dims.setdefault(dim, size) != size:
            raise ValueError(f"dimension {dim!r} has sizes {dims[dim]} and {size}")


def make_dataset(data_vars: dict, coords: dict, attrs: dict) -> xr.Dataset:
    """A Dataset from ``name: (dims, values, attrs)`` tuples, identical to ``xr.Dataset(...)``.

    Coordinates must not share a dimension's name: they carry no index (the models'
    coordinates, such as ``time`` over ``t``, are not unique at switching events anyway).
    """
    _check_coordinates({**coords, **data_vars}, coords)
    if fast_path_enabled():
        try:
            return _fast_dataset(data_vars, coords, attrs)
        except ValueError:
            raise  # the inputs are wrong (sizes that disagree), not the fast path
        except Exception as exc:  # noqa: BLE001 - see the module docstring
            _disable(f"the fast Dataset path raised {exc!r}")
    return _public_dataset(data_vars, coords, attrs)


def make_dataarray(name: str, spec: tuple, coords: dict) -> xr.DataArray:
    """A DataArray from ``(dims, values, attrs)`` specs, identical to ``xr.DataArray(...)``."""
    _check_coordinates({name: spec, **coords}, coords)
    if fast_path_enabled():
        try:
            return _fast_dataarray(name, spec, coords)
        except ValueError:
            raise  # the inputs are wrong (sizes that disagree), not the fast path
        except Exception as exc:  # noqa: BLE001 - see the module docstring
            _disable(f"the fast DataArray path raised {exc!r}")
    return _public_dataarray(name, spec, coords)


_VARIABLE = xr.Variable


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


def _fast_dataset(data_vars: dict, coords: dict, attrs: dict) -> xr.Dataset:
    variables = {}
    new = object.__new__
    for specs in (coords, data_vars):
        # `_variable`, inlined: a result has up to 15 variables, and a call costs 0.1 us
        for name, (dims, data, var_attrs) in specs.items():
            if type(data) is not np.ndarray:
                data = np.asarray(data)
            if type(dims) is not tuple:
                dims = (dims,) if isinstance(dims, str) else tuple(dims)
            if len(dims) != data.ndim:
                raise ValueError(f"dimensions {dims} must have the same length as the number of data dimensions")
            var = new(_VARIABLE)
            var._dims = dims
            var._data = data
            var._attrs = dict(var_attrs) if var_attrs else None
            var._encoding = None
            variables[name] = var
    sizes: dict = {}
    for var in variables.values():
        for dim, size in zip(var._dims, var._data.shape):
            if sizes.setdefault(dim, size) != size:
                raise ValueError(f"dimension {dim!r} has sizes {sizes[dim]} and {size}")
    return xr.Dataset._construct_direct(variables, set(coords), dims=sizes, attrs=dict(attrs))


def _public_dataset(data_vars: dict, coords: dict, attrs: dict) -> xr.Dataset:
    return xr.Dataset(
        {k: xr.Variable(*v) for k, v in data_vars.items()},
        coords={k: xr.Variable(*v) for k, v in coords.items()},
        attrs=dict(attrs),
    )


def _fast_dataarray(name: str, spec: tuple, coords: dict) -> xr.DataArray:
    coord_vars = {k: _variable(v) for k, v in coords.items()}
    variable = _variable(spec)
    _sizes([variable, *coord_vars.values()])
    return xr.DataArray._construct_direct(variable, coord_vars, name, {})


def _public_dataarray(name: str, spec: tuple, coords: dict) -> xr.DataArray:
    return xr.DataArray(xr.Variable(*spec), coords={k: xr.Variable(*v) for k, v in coords.items()}, name=name)
