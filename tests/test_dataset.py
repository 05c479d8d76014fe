"""The fast Dataset constructor builds the same object as xarray's public one."""

import numpy as np
import pytest
import xarray as xr

from reduced.dataset import make_dataarray, make_dataset


def test_fast_dataset_equals_public_constructor():
    t = np.linspace(0, 1, 5)
    data_vars = {"a": (("t",), t**2, {"units": "R0"}), "n": ((), 3, {"units": "1"})}
    coords = {"time": (("t",), t, {"units": "tau_ev"})}
    fast = make_dataset(data_vars, coords, {"x": 1.0})
    public = xr.Dataset(data_vars, coords=coords, attrs={"x": 1.0})
    xr.testing.assert_identical(fast, public)
    assert fast.sizes == {"t": 5}


def test_fast_dataarray_equals_public_constructor():
    r = np.arange(4.0)
    fast = make_dataarray("mu", (("r",), r, {"units": "1"}), {"radius": (("r",), r + 0.5, {"units": "R0"})})
    public = xr.DataArray(r, dims=("r",), coords={"radius": ("r", r + 0.5, {"units": "R0"})}, name="mu", attrs={"units": "1"})
    xr.testing.assert_identical(fast, public)


def test_mismatched_sizes_and_index_names_are_refused():
    with pytest.raises(ValueError, match="sizes"):
        make_dataset({"a": (("t",), np.zeros(3), {}), "b": (("t",), np.zeros(4), {})}, {}, {})
    with pytest.raises(ValueError, match="dimension's name"):
        make_dataset({"a": (("t",), np.zeros(3), {})}, {"t": (("t",), np.zeros(3), {})}, {})
