"""The shared contract: result builders (fast and public paths), outcomes, validation."""

import math
import warnings

import numpy as np
import pytest
import xarray as xr

import reduced
from reduced.contract import (
    Outcome,
    build,
    check_integer,
    make_dataarray,
    make_dataset,
    outcome_attrs,
    ring_table,
    rings,
    succeeded,
    write_netcdf,
)


@pytest.fixture
def both_paths():
    """Run a test body with the fast path forced on, then forced off; restore afterwards."""
    yield (True, False)
    build.set_fast_path(None)


def _specs():
    t = np.linspace(0, 1, 5)
    data_vars = {"a": (("t",), t**2, {"units": "R0"}), "n": ((), 3, {"units": "1"})}
    coords = {"time": (("t",), t, {"units": "tau_ev"})}
    return data_vars, coords


def test_both_paths_build_the_public_constructors_objects(both_paths):
    data_vars, coords = _specs()
    public = xr.Dataset(data_vars, coords=coords, attrs={"x": 1.0})
    r = np.arange(4.0)
    public_array = xr.DataArray(
        r, dims=("r",), coords={"radius": ("r", r + 0.5, {"units": "R0"})}, name="mu", attrs={"units": "1"}
    )
    for enabled in both_paths:
        build.set_fast_path(enabled)
        fast = make_dataset(data_vars, coords, {"x": 1.0})
        xr.testing.assert_identical(fast, public)
        assert fast.sizes == {"t": 5}
        array = make_dataarray("mu", (("r",), r, {"units": "1"}), {"radius": (("r",), r + 0.5, {"units": "R0"})})
        xr.testing.assert_identical(array, public_array)


def test_a_simulation_is_the_same_on_both_paths(both_paths):
    results = []
    for enabled in both_paths:
        build.set_fast_path(enabled)
        ds = reduced.simulate(reduced.Scene(theta_r=0.3))
        results.append((ds, reduced.ring_table(ds), reduced.deposit_profile(ds, np.linspace(0, 1, 11))))
    for fast, public in zip(*results):
        xr.testing.assert_identical(fast, public)


def test_the_fast_path_is_checked_once_and_falls_back_for_good(monkeypatch):
    build.set_fast_path(None)
    calls = []

    def broken(*args, **kwargs):
        calls.append(1)
        raise TypeError("a changed private signature")

    # as if xarray's private constructor had changed (the public one keeps working)
    monkeypatch.setattr(build, "_fast_dataset", broken)
    data_vars, coords = _specs()
    with pytest.warns(RuntimeWarning, match="fast path failed its check"):
        ds = make_dataset(data_vars, coords, {})
    xr.testing.assert_identical(ds, xr.Dataset(data_vars, coords=coords))
    assert build.fast_path_enabled() is False
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no second warning, no second attempt
        make_dataset(data_vars, coords, {})
    assert len(calls) == 1
    build.set_fast_path(None)


def test_a_fast_path_that_differs_is_not_used(monkeypatch):
    build.set_fast_path(None)
    original = build._fast_dataset

    def wrong(data_vars, coords, attrs):
        return original(data_vars, coords, {**attrs, "extra": 1})

    monkeypatch.setattr(build, "_fast_dataset", wrong)
    with pytest.warns(RuntimeWarning, match="differs"):
        assert build.fast_path_enabled() is False
    data_vars, coords = _specs()
    assert "extra" not in make_dataset(data_vars, coords, {}).attrs
    build.set_fast_path(None)


def test_mismatched_sizes_and_index_names_are_refused():
    with pytest.raises(ValueError, match="sizes"):
        make_dataset({"a": (("t",), np.zeros(3), {}), "b": (("t",), np.zeros(4), {})}, {}, {})
    with pytest.raises(ValueError, match="dimension's name"):
        make_dataset({"a": (("t",), np.zeros(3), {})}, {"t": (("t",), np.zeros(3), {})}, {})


def test_outcome_vocabulary():
    assert [m for m in Outcome if m.succeeded] == [Outcome.COMPLETED, Outcome.ACCUMULATED]
    assert all(m.message.startswith(("completed", "failed")) for m in Outcome)
    np.testing.assert_array_equal(succeeded([-1, 0, 1, 2, 5]), [False, True, True, False, False])
    attrs = outcome_attrs(Outcome.MAX_STEPS, "failed: here")
    assert attrs == {"outcome": 2, "outcome_name": "max_steps", "outcome_message": "failed: here"}
    flags = Outcome.flag_attrs()
    assert flags["flag_meanings"].split()[flags["flag_values"].tolist().index(1)] == "accumulated"


def test_results_carry_the_same_provenance_attributes():
    ds = reduced.simulate(reduced.Scene(C=12.0), max_steps=20, throw=False)
    assert ds.attrs["outcome"] == Outcome.MAX_STEPS and ds.attrs["outcome_name"] == "max_steps"
    assert ds.attrs["C_source"] == "given" and ds.attrs["model"] == "reduced"
    assert "numpy=" in ds.attrs["versions"] and ds.attrs["multiring_version"] == reduced.__version__


@pytest.mark.parametrize("bad, error", [(None, TypeError), (xr.Dataset(), ValueError), (3.0, TypeError)])
def test_ring_table_refuses_what_is_not_a_time_series(bad, error):
    with pytest.raises(error, match="time series"):
        ring_table(bad)


@pytest.mark.parametrize("value", [1.5, math.nan, math.inf, True, "3", None])
def test_integer_check_names_the_field(value):
    with pytest.raises(ValueError, match="max_steps="):
        check_integer("max_steps", value, 1, 10)


def test_selecting_a_sample_by_time():
    ds = reduced.simulate(reduced.Scene())
    with pytest.raises(Exception):  # noqa: B017 - xarray's own error: time is not an index
        ds.contact_radius.sel(time=1.0, method="nearest")
    sample = reduced.at_time(ds, 1.0)
    times = ds.time.values
    assert float(sample.time) <= 1.0 < times[times > float(sample.time)].min()
    # at a switch the duplicated time gives the new state's sample
    rings = reduced.ring_table(ds)
    t_pin = float(rings.time_pin[1])
    assert int(reduced.at_time(ds, t_pin).state) == reduced.STATE_STICK
    with pytest.raises(ValueError, match="time=nan"):
        reduced.at_time(ds, math.nan)


def test_fast_variables_hold_what_the_public_constructor_stores():
    specs = [
        (("t",), np.linspace(0.0, 1.0, 4), {"units": "R0"}),
        ((), 3, {"units": "1"}),
        ((), 0.5, {}),
        ("t", np.arange(4, dtype=np.int8), {"flag_values": np.array([0, 1], dtype=np.int8)}),
        (("t", "s"), np.ones((4, 2)), {"units": "1", "long_name": "x"}),
    ]
    for dims, values, attrs in specs:
        fast = build._variable((dims, values, attrs))
        public = xr.Variable(dims, np.asarray(values), attrs)
        assert build._same_slots(fast, public)
        assert fast.attrs is not attrs  # each result owns its attributes
    # the slot check sees what identical() does not look at
    public = xr.Variable(("t",), np.zeros(3), {"units": "1"})
    other = xr.Variable(("t",), np.zeros(3), {"units": "1"}, encoding={"dtype": "float32"})
    assert public.identical(other) and not build._same_slots(other, public)
    assert not build._same_slots(xr.Variable(("t",), np.zeros(3, dtype=np.float32)), public)
    with pytest.raises(ValueError, match="dimensions"):
        make_dataset({"a": (("t", "s"), np.zeros(3), {})}, {}, {})


def _visible_by_definition(radius_pin, radius_depin, solute, min_solute, resolution):
    """The visible-ring rule of `reduced.contract.rings`, transcribed literally (arrays, no shortcuts)."""
    n = len(radius_pin)
    visible = np.zeros(n, dtype=bool)
    last = math.inf
    for i in range(n):
        later = [radius_pin[j] for j in range(i + 1, n) if radius_pin[j] <= radius_pin[i] - resolution]
        inner = later[0] if later else 0.0
        stands_out = radius_pin[i] - radius_depin[i] <= 0.5 * (radius_pin[i] - inner)
        if solute[i] >= min_solute and stands_out and last - radius_pin[i] >= resolution:
            visible[i] = True
            last = radius_pin[i]
    return visible


@pytest.mark.parametrize("receding", [True, False], ids=["receding", "any order"])
def test_visible_rings_follow_the_definition(receding):
    rng = np.random.default_rng(3)
    for trial in range(300):
        n = int(rng.integers(0, 25))
        radius_pin = rng.uniform(0.0, 1.0, n)
        if receding:
            radius_pin = np.sort(radius_pin)[::-1]
            if n > 3:
                radius_pin[1] = radius_pin[0]  # ties, and phases closer than the resolution
                radius_pin[3] = radius_pin[2] - 1e-4
        radius_depin = radius_pin * (1.0 - rng.uniform(0.0, 0.3, n) ** 3)
        solute = rng.uniform(0.0, 1e-4, n)
        resolution = float(rng.choice([0.0, 2e-3, 0.05]))
        expected = _visible_by_definition(radius_pin, radius_depin, solute, 1e-5, resolution)
        got = reduced.contract.visible_rings(radius_pin, radius_depin, solute, resolution=resolution)
        np.testing.assert_array_equal(got, expected, err_msg=f"trial {trial}")
        assert got.dtype == bool
        r_s = reduced.contract.innermost_ring(radius_pin, got, resolution=resolution)
        if not got.any():
            assert math.isnan(r_s)
            continue
        # the inner edge of the innermost visible ring: the last pin less than the resolution inside it
        last = np.flatnonzero(expected)[-1]
        ring = radius_pin[last]
        inside = [r for r in radius_pin[last + 1 :] if ring - resolution < r <= ring]
        assert r_s == (inside[-1] if inside else ring)


#: runs whose ring tables take every branch: no stick friction, theta_R = 0, theta_R close to
#: theta_e, a creeping line, a pinned line, accumulating switches (Aitken's R_S)
RING_SCENES = {
    "default": reduced.Scene(),
    "alpha=0": reduced.Scene(alpha=0.0),
    "theta_R=0": reduced.Scene(theta_r=0.0),
    "theta_R near theta_e": reduced.Scene(theta_r=0.399),
    "creeping": reduced.Scene(alpha=0.05, theta_r=0.3),
    "pinned": reduced.Scene(alpha=math.inf, theta_r=0.3),
    # two random scenes whose switches accumulate (at R_S = 0.069 and 0.032)
    "accumulating": reduced.Scene(theta_r=0.37504630552887686, alpha=7.92792920084164),
    "accumulating, creeping": reduced.Scene(theta_r=0.3228040115899723, alpha=0.43330783852286625),
    "constant friction": reduced.Scene(friction="constant", alpha=3.0),
}


def _ring_samples(ds):
    return [ds.variables[name].values for name in rings._NEEDED]


def _ring_columns_by_definition(state, radius, time, volume, deposited, min_solute, resolution, epsilon):
    """The ring table's columns by their definitions, in numpy and Python: the reference of `rings.ring_columns`."""
    stick = np.concatenate([[False], np.asarray(state) == reduced.STATE_STICK, [False]])
    changes = np.flatnonzero(stick[1:] != stick[:-1])  # alternately a run's start and its end + 1
    first, last = changes[0::2], changes[1::2] - 1
    radius_pin, radius_depin = radius[first], radius[last]
    solute = deposited[last] - deposited[first]
    spacing = np.append(radius_pin[:-1] - radius_pin[1:], np.nan) if first.size else np.empty(0)
    visible = _visible_by_definition(radius_pin, radius_depin, solute, min_solute, resolution)
    creep = (radius_pin - radius_depin) / radius_pin
    floats = [radius_pin, radius_depin, time[first], time[last], volume[first], volume[last], solute, spacing, creep]
    flags = [visible.astype(np.int8), (spacing < epsilon).astype(np.int8)]
    innermost = int(np.flatnonzero(visible)[-1]) if visible.any() else -1
    return floats, flags, int(visible.sum()), innermost


def _assert_same_columns(compiled, reference):
    floats, flags, count, innermost = compiled
    assert floats.dtype == np.float64 and flags.dtype == np.int8
    assert len(reference[0]) == floats.shape[0] and len(reference[1]) == flags.shape[0]
    for row, expected in zip(floats, reference[0]):
        assert expected.dtype == np.float64
        np.testing.assert_array_equal(row, expected)  # NaN where NaN, the rest to the bit
    for row, expected in zip(flags, reference[1]):
        assert expected.dtype == np.int8
        np.testing.assert_array_equal(row, expected)
    assert (count, innermost) == (reference[2], reference[3])


@pytest.mark.parametrize("scene", RING_SCENES.values(), ids=RING_SCENES.keys())
def test_the_compiled_ring_columns_are_the_definitions(scene):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", reduced.theory.CreepWarning)
        ds = reduced.simulate(scene)
    samples = _ring_samples(ds)
    epsilon = rings.cutoff_length(scene.C)
    for min_solute, resolution in ((rings.MIN_SOLUTE, rings.RESOLUTION), (0.0, 0.0), (1e-2, 0.05), (0.5, 1.0)):
        compiled = rings.ring_columns(*samples, min_solute, resolution, epsilon, math.nan)[:4]
        _assert_same_columns(compiled, _ring_columns_by_definition(*samples, min_solute, resolution, epsilon))
    # a model that stores its states as int64 gets the same table
    as_int64 = ds.assign(state=ds["state"].astype(np.int64))
    table = ring_table(ds)
    xr.testing.assert_identical(table, ring_table(as_int64))
    assert [table[name].dtype for name in table.variables] == [ring_table(as_int64)[n].dtype for n in table.variables]
    if scene.theta_r == 0.37504630552887686:
        assert not math.isnan(ds.attrs["accumulation_radius"])
        assert float(table.innermost_ring_radius) == ds.attrs["accumulation_radius"]


def test_the_compiled_ring_columns_are_the_definitions_on_any_series():
    # random state sequences (stick, slip and constant codes; a stick run at either end),
    # radii that advance as well as recede, ties, NaN
    rng = np.random.default_rng(11)
    for trial in range(400):
        n = int(rng.integers(0, 40))
        state = rng.choice(np.array([0, 1, 2], dtype=np.int8), n, p=[0.3, 0.6, 0.1])
        radius = rng.uniform(0.0, 1.0, n)
        if trial % 2:
            radius = np.sort(radius)[::-1].copy()
        if n > 4:
            radius[3] = radius[2]
            radius[4] = radius[3] - 1e-4
        if trial % 7 == 0 and n:
            radius[rng.integers(n)] = np.nan
        time = np.cumsum(rng.uniform(0.0, 0.1, n))
        volume = rng.uniform(0.0, 1.0, n)
        deposited = np.cumsum(rng.uniform(0.0, 1e-3, n))
        samples = [state, radius, time, volume, deposited]
        resolution = float(rng.choice([0.0, 2e-3, 0.05]))
        min_solute = float(rng.choice([0.0, 1e-5, 1e-3]))
        epsilon = float(rng.choice([0.0, 1e-3, 0.1]))
        compiled = rings.ring_columns(*samples, min_solute, resolution, epsilon, math.nan)[:4]
        _assert_same_columns(compiled, _ring_columns_by_definition(*samples, min_solute, resolution, epsilon))
        visible = (
            _visible_by_definition(compiled[0][0], compiled[0][1], compiled[0][6], min_solute, resolution)
            if not np.isnan(radius).any()
            else None
        )
        if visible is not None:
            np.testing.assert_array_equal(compiled[1][0].astype(bool), visible, err_msg=f"trial {trial}")


def test_results_own_their_attributes():
    # the builders copy every attribute dict: changing one result changes no other
    first, second = reduced.simulate(reduced.Scene()), reduced.simulate(reduced.Scene())
    first.attrs["model"] = "changed"
    first["volume"].attrs["units"] = "changed"
    assert second.attrs["model"] == "reduced" and second["volume"].attrs["units"] == "V0"
    rings_a, rings_b = ring_table(second), ring_table(second)
    rings_a.attrs["ring_min_solute"] = -1.0
    rings_a["radius_pin"].attrs["units"] = "changed"
    assert rings_b.attrs["ring_min_solute"] == rings.MIN_SOLUTE and rings_b["radius_pin"].attrs["units"] == "R0"
    assert "ring_min_solute" not in second.attrs
    edges = np.linspace(0.0, 1.0, 5)
    mu_a, mu_b = reduced.deposit_profile(second, edges), reduced.deposit_profile(second, edges)
    mu_a.attrs["units"] = "changed"
    mu_a["radius"].attrs["units"] = "changed"
    assert mu_b.attrs["units"] == "1/R0^2" and mu_b["radius"].attrs["units"] == "R0"


def test_r_s_is_the_inner_edge_of_the_innermost_visible_ring():
    # pins closer than the resolution (2e-3) to the innermost visible ring are part of it
    pins = np.array([1.0, 0.5, 0.4995, 0.4991])
    visible = rings.visible_rings(pins, pins, np.full(4, 0.1))
    assert visible.tolist() == [True, True, False, False]
    assert rings.inner_edge(pins, 1, 2e-3) == 3
    assert rings.innermost_ring(pins, visible) == 0.4991
    assert rings.innermost_ring(pins, visible, accumulation_radius=0.45) == 0.45  # a found limit wins
    # Eq. 20 (theta_R > theta_c): the line's last pin is at g(theta_R), 3e-5 R0 inside the last
    # visible ring and with 4e-10 of the solute; R_S is that pin, Eq. 20's value to 1.8e-9 (measured)
    scene = reduced.Scene(k_ev=0.01, theta_r=0.3)
    table = ring_table(reduced.simulate(scene))
    assert float(table.innermost_ring_radius) == pytest.approx(reduced.theory.innermost_ring_radius(scene), rel=1e-8)
    assert reduced.run_summary(scene)["innermost_ring_radius"] == float(table.innermost_ring_radius)


def test_write_netcdf_writes_the_file_to_netcdf_writes(tmp_path):
    ds = reduced.simulate(reduced.Scene(theta_r=0.2))
    for name, result in (("run", ds), ("rings", ring_table(ds))):
        result.to_netcdf(tmp_path / f"{name}_xarray.nc", engine="h5netcdf")
        write_netcdf(result, tmp_path / f"{name}.nc")
        assert (tmp_path / f"{name}.nc").read_bytes() == (tmp_path / f"{name}_xarray.nc").read_bytes()
    encoding = {"contact_radius": {"zlib": True, "complevel": 1, "chunksizes": (16,)}}
    ds.to_netcdf(tmp_path / "encoded_xarray.nc", engine="h5netcdf", encoding=encoding)
    write_netcdf(ds, tmp_path / "encoded.nc", encoding)
    assert (tmp_path / "encoded.nc").read_bytes() == (tmp_path / "encoded_xarray.nc").read_bytes()
    with pytest.raises(ValueError, match="dask arrays"):
        write_netcdf(ds.chunk(), tmp_path / "chunked.nc")
