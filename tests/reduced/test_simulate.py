"""The reduced model against exact solutions, the paper's analytic results and its limits."""

import importlib
import math
import warnings

import numpy as np
import pytest
import xarray as xr

import reduced
from reduced import Numerics, Scene, ring_table, run_summary, simulate, theory
from reduced.contract import STATE_SLIP
from reduced.simulate import invariant_error

# the module (``reduced.simulate`` is the function of that name)
simulate_module = importlib.import_module("reduced.simulate")

TIGHT = Numerics(rtol=1e-13, atol=1e-15, max_step=0.2)


def test_dataset_contract():
    ds = simulate()
    for name in ("contact_radius", "contact_angle", "volume", "height", "state", "deposited_fraction"):
        assert ds[name].dims == ("t",)
        assert "units" in ds[name].attrs and "long_name" in ds[name].attrs
    assert ds["time"].attrs["units"] == "tau_ev"
    for key in ("scene_theta_r", "scene_k_ev", "scene_C", "numerics_rtol", "multiring_version", "outcome_message"):
        assert key in ds.attrs
    assert ds.attrs["C_source"].startswith("assumed")
    # Eq. 2 holds at every sample; H = theta R / 2 for the parabola
    theta = 4 * ds.volume * ds.attrs["scene_theta_0"] / 4 / ds.contact_radius**3
    np.testing.assert_allclose(ds.contact_angle, theta, rtol=1e-13)
    np.testing.assert_allclose(ds.height, ds.contact_angle * ds.contact_radius / 2, rtol=1e-13)
    assert ds.attrs["outcome"] == reduced.Outcome.COMPLETED and ds.attrs["outcome_name"] == "completed"
    assert ds.volume.values[-1] < 1e-24  # dried until 1e-12 of the solute is left


def test_netcdf_round_trip(tmp_path):
    ds = simulate(Scene(alpha=math.inf))
    ds.to_netcdf(tmp_path / "run.nc", engine="h5netcdf")
    with xr.open_dataset(tmp_path / "run.nc", engine="h5netcdf") as back:
        xr.testing.assert_identical(back.load(), ds)
        # the deposit can be computed from the file alone
        edges = np.linspace(0, 1, 11)
        np.testing.assert_array_equal(reduced.deposit_profile(back, edges), reduced.deposit_profile(ds, edges))


def test_pinned_coffee_ring_is_exact():
    # alpha = inf, theta_R = 0: R = R0, dV/dt = -1, so V = 1 - t and theta = theta_0 (1 - t)
    ds = simulate(Scene(theta_r=0.0, alpha=math.inf))
    np.testing.assert_allclose(ds.contact_radius, 1.0, rtol=0, atol=0)
    np.testing.assert_allclose(ds.volume, 1.0 - ds.time, rtol=0, atol=1e-15)
    assert ds.attrs["drying_time"] == pytest.approx(1.0 - Numerics().final_volume, abs=1e-15)
    rings = ring_table(ds)
    assert int(rings.ring_count) == 1
    assert float(rings.radius_pin[0]) == 1.0
    assert float(rings.solute_fraction[0]) == pytest.approx(1.0 - 1e-12, abs=1e-13)


def test_slip_only_matches_scipy_reference():
    # theta_R = theta_e: the line never pins (mountain); compare with an independent
    # solve_ivp integration of Eqs. 3 and 9 in time (k_cl = 0) at V = 0.5 and V = 0.1
    from scipy.integrate import solve_ivp

    scene = Scene(theta_r=0.4, k_ev=1e-2)
    ds = simulate(scene)
    assert int(ring_table(ds).ring_count) == 0
    a = scene.capillary_speed

    def rhs(t, y):
        v, r = y
        th = scene.theta_0 * v / r**3
        return [-r, -r * r / (4 * v) + a * th * (th * th - scene.theta_e**2)]

    # the reference in time, evaluated at the model's own sample times down to V = 1e-3
    keep = ds.volume.values > 1e-3
    times = ds.time.values[keep]
    sol = solve_ivp(rhs, (0, times[-1]), [1.0, 1.0], method="DOP853", rtol=1e-12, atol=1e-14, t_eval=times)
    np.testing.assert_allclose(ds.volume.values[keep], sol.y[0], rtol=1e-8)
    np.testing.assert_allclose(ds.contact_radius.values[keep], sol.y[1], rtol=1e-8)
    assert keep.sum() > 10


@pytest.mark.parametrize(
    "scene",
    [
        Scene(),
        Scene(alpha=math.inf),
        Scene(theta_r=0.32),
        Scene(theta_r=0.08, k_ev=1e-4),
        Scene(theta_r=0.3, k_ev=0.01),
        Scene(theta_r=0.2, alpha=math.inf, k_ev=4e-7),
    ],
    ids=["default", "pinned", "theta_r=0.32", "k_ev=1e-4", "accumulating", "mm water drop"],
)
def test_ring_radii_converge(scene):
    # default tolerances against a tight-tolerance run: 1e-6 relative. The millimetre water
    # drop's k_ev (4e-7) is where the pinnings' conditioning starts to show: its radii are
    # 2.3e-7 off at the default rtol (README, "How the reduced model is solved")
    default = run_summary(scene)
    tight = run_summary(scene, TIGHT)
    n = min(default["ring_count"], tight["ring_count"])
    assert n >= 3
    assert abs(default["ring_count"] - tight["ring_count"]) <= 1
    np.testing.assert_allclose(default["radius_pin"][:n], tight["radius_pin"][:n], rtol=1e-6, atol=0)
    assert default["innermost_ring_radius"] == pytest.approx(tight["innermost_ring_radius"], rel=1e-6)


def test_tolerance_controls_the_error():
    # the error shrinks with rtol: a loose run is measurably worse than the default
    scene = Scene(theta_r=0.32)
    tight = run_summary(scene, TIGHT)["radius_pin"]
    errors = []
    for rtol in (1e-5, 1e-7, 1e-9):
        radii = run_summary(scene, Numerics(rtol=rtol))["radius_pin"]
        n = min(radii.size, tight.size)
        errors.append(np.max(np.abs(radii[:n] / tight[:n] - 1)))
    assert errors[0] > errors[1] > errors[2]
    assert errors[2] < 1e-7


@pytest.mark.parametrize("theta_r", [0.2, 0.396])
def test_slowly_drying_pinnings_converge_monotonically_in_rtol(theta_r):
    # at k_ev = 1e-8 a pinning is set by theta_e^2 - theta^2 ~ 1 / (B R); in rho it carried
    # the rounding of the difference of the squares and the radii moved by up to ~1e-6 with
    # rtol, changing direction 1 to 4 times from 1e-8 to 1e-14. The slips' angular state
    # variable holds it exactly: the radii move one way (measured: by 1e-8 to 3e-8 of R a
    # decade down to rtol 1e-11, then by less)
    scene = Scene(theta_r=theta_r, alpha=math.inf, k_ev=1e-8)
    radii = np.array(
        [
            run_summary(scene, Numerics(rtol=r, atol=r * 1e-2, max_events=40, throw=False))["radius_pin"][:20]
            for r in (1e-8, 1e-9, 1e-10, 1e-11, 1e-12)
        ]
    )
    steps = np.diff(radii, axis=0)
    for ring in (1, 5, 10, 19):
        assert np.all(steps[:, ring] < 0) or np.all(steps[:, ring] > 0), (ring, steps[:, ring])
    assert np.max(np.abs(radii[2] / radii[-1] - 1)) < 5e-6  # the default rtol against 1e-12


@pytest.mark.parametrize("alpha", [100.0, math.inf])
def test_innermost_ring_radius_matches_eq_20(alpha):
    # theta_R = 0.3 > theta_c = 0.283: R_S = g(theta_R) (Eq. 20), within 0.5 %
    scene = Scene(k_ev=0.01, theta_r=0.3, alpha=alpha)
    assert scene.theta_r > scene.theta_c
    r_s = float(ring_table(simulate(scene))["innermost_ring_radius"])
    assert r_s == pytest.approx(theory.innermost_ring_radius(scene), rel=5e-3)


@pytest.mark.parametrize("theta_r", [0.1, 0.2, 0.3, 0.35])
@pytest.mark.parametrize("alpha", [100.0, math.inf])
def test_phase_boundary_of_eq_17(theta_r, alpha):
    # just below the critical k_ev of Eq. 17 the line pins again (>= 2 rings), just above not
    scene = Scene(theta_r=theta_r, alpha=alpha)
    k_c = theory.critical_k_ev(scene)
    assert run_summary(scene.replace(k_ev=0.97 * k_c))["stick_phase_count"] >= 2
    assert run_summary(scene.replace(k_ev=1.03 * k_c))["stick_phase_count"] == 1


def test_pinned_boundary_is_sharp():
    # with alpha = inf the first depinning is exactly at R0, so Eq. 17 holds to 1e-6
    scene = Scene(theta_r=0.2, alpha=math.inf)
    k_c = theory.critical_k_ev(scene)
    assert run_summary(scene.replace(k_ev=k_c * (1 - 1e-6)))["stick_phase_count"] >= 2
    assert run_summary(scene.replace(k_ev=k_c * (1 + 1e-6)))["stick_phase_count"] == 1


def test_coffee_ring_and_mountain_limits():
    coffee = ring_table(simulate(Scene(theta_r=0.0)))
    assert int(coffee.ring_count) == 1 and float(coffee.radius_pin[0]) == 1.0
    assert float(coffee.solute_fraction[0]) > 0.999
    mountain = simulate(Scene(theta_r=0.4))
    assert int(ring_table(mountain).ring_count) == 0
    assert np.all(mountain.state.values == reduced.STATE_SLIP)


def test_more_rings_and_smaller_spacing_as_theta_r_grows():
    counts, spacings = [], []
    for theta_r in (0.08, 0.16, 0.24, 0.32):
        rings = ring_table(simulate(Scene(theta_r=theta_r)))
        counts.append(int(rings.ring_count))
        spacings.append(float(rings.spacing[0]))  # the outermost spacing
    assert counts == sorted(counts) and counts[0] < counts[-1]
    assert spacings == sorted(spacings, reverse=True) and spacings[0] > 2 * spacings[-1]


@pytest.mark.parametrize("theta_r", [0.16, 0.24, 0.32])
def test_spacing_grows_with_radius(theta_r):
    rings = ring_table(simulate(Scene(theta_r=theta_r)))
    spacing = rings.spacing.values[:-1]
    # Delta L increases with r (Fig. 4), away from the innermost rings
    outer = spacing[: max(3, spacing.size // 2)]
    assert np.all(np.diff(outer) < 0)


def test_spacing_approaches_eq_15_for_slow_evaporation():
    # Eq. 15 assumes the volume change during a slip is negligible (k_ev -> 0) and a pinned
    # line: the first spacing converges to R0 (1 - (theta_R/theta_e)^(1/3)) as k_ev shrinks
    errors = []
    for k_ev in (1e-3, 1e-4, 1e-5):
        scene = Scene(theta_r=0.2, k_ev=k_ev, alpha=math.inf)
        rings = ring_table(simulate(scene))
        errors.append(abs(float(rings.spacing[0]) / float(theory.ring_spacing(scene, 1.0)) - 1))
    assert errors[0] > errors[1] > errors[2]
    assert errors[2] < 0.01


def test_constant_friction_has_no_switching():
    ds = simulate(Scene(friction="constant", alpha=5.0))
    assert np.all(ds.state.values == reduced.STATE_CONSTANT)
    assert int(ring_table(ds).ring_count) == 0
    assert ds.attrs["switching_events"] == 0


def test_accumulation_is_detected_and_extrapolated_to_eq_20():
    # the Zeno point of the innermost ring (theta_R = 0.36 > theta_c = 0.283): with
    # accumulation_rtol = 1e-4 the run stops resolving the shrinking cycles, extrapolates
    # their limit and slips from there; the limit is Eq. 20's R_S = g(theta_R)
    scene = Scene(theta_r=0.36, k_ev=3e-3)
    ds = simulate(scene, accumulation_rtol=1e-4)
    assert ds.attrs["outcome"] == reduced.Outcome.ACCUMULATED
    assert "accumulated" in ds.attrs["outcome_message"]
    rings = ring_table(ds)
    r_s = float(rings.innermost_ring_radius)
    assert r_s == ds.attrs["accumulation_radius"]
    # below the last resolved ring, and within 1e-7 of Eq. 20 (the last ring is 1e-6 off)
    assert r_s < float(rings.radius_pin[-1])
    assert r_s == pytest.approx(theory.innermost_ring_radius(scene), rel=1e-7)
    assert ds.volume.values[-1] < 1e-24
    # resolving the cycles at the default accumulation_rtol (1e-7), the line depins within
    # 10 accumulation_rtol of the rings' end R_h (`_machine.rings_end`), and R_S is R_h:
    # Eq. 20 to rounding
    resolved = simulate(scene)
    assert resolved.attrs["outcome"] == reduced.Outcome.ACCUMULATED
    r_end = float(ring_table(resolved).innermost_ring_radius)
    assert r_end == pytest.approx(theory.innermost_ring_radius(scene), rel=1e-12)
    assert r_end < float(ring_table(resolved).radius_pin[-1]) < r_end * (1 + 1e-6)


def test_cycles_that_end_at_the_rings_end_have_accumulated():
    # theta_R = 0.94 theta_e, k_ev = 5.7e-9, pinned: the cycles shrink towards R_h = 2.25e-7
    # and the last depinning lies 1.4e-7 R above it, where the next slip finds no pinning;
    # the extrapolation from three cycles never fired (it had, on a cycle at rounding level)
    scene = Scene(
        theta_0=0.36339902509263117, theta_e=0.6422988818505027, theta_r=0.6013059746106806,
        k_ev=5.679588368916631e-09, alpha=math.inf,
    )  # fmt: skip
    ds = simulate(scene)
    assert ds.attrs["outcome"] == reduced.Outcome.ACCUMULATED, ds.attrs["outcome_message"]
    assert ds.attrs["accumulation_radius"] == pytest.approx(theory.innermost_ring_radius(scene), rel=1e-12)
    # a line that depins far from R_h is not affected: the paper's default scene
    assert simulate(Scene()).attrs["outcome"] == reduced.Outcome.COMPLETED


def test_failure_keeps_what_was_computed():
    with pytest.raises(reduced.SimulationError) as info:
        simulate(Scene(), max_steps=20)
    err = info.value
    assert "max_steps" in str(err) and "t=" in str(err)
    assert err.dataset.sizes["t"] > 5 and err.dataset.attrs["outcome"] == reduced.Outcome.MAX_STEPS
    assert 0 < err.time < 1.4
    partial = simulate(Scene(), max_steps=20, throw=False)
    assert partial.attrs["outcome_name"] == "max_steps"
    assert partial.attrs["outcome_message"].startswith("failed")
    assert partial.sizes["t"] == err.dataset.sizes["t"]


def test_same_inputs_same_outputs():
    a, b = simulate(Scene(theta_r=0.24)), simulate(Scene(theta_r=0.24))
    xr.testing.assert_identical(a, b)


def test_bad_simulate_arguments():
    with pytest.raises(TypeError, match="reduced.Scene"):
        simulate({"theta_r": 0.2})
    with pytest.raises(ValueError, match="unknown option 'bogus'"):
        simulate(Scene(), bogus=1)


def test_the_dataset_is_numpys_arithmetic_on_the_kernels_table():
    # the series are computed in one compiled pass; the reference is the same formulas in numpy
    scene = Scene(theta_r=0.3, theta_0=0.35)
    ds = simulate(scene)
    table, _info = reduced.run_kernel(scene)
    volume = np.exp(-table[:, 0])
    radius = np.exp(table[:, 1])
    angle = scene.theta_0 * volume / radius**3
    expected = {
        "volume": volume,
        "contact_radius": radius,
        "contact_angle": angle,
        "height": 0.5 * angle * radius,
        "state": table[:, 3].astype(np.int8),
        "deposited_fraction": (1.0 - np.sqrt(volume)) ** 2,
        "dlnR_dlnV": -table[:, 4],
        "d2lnR_dlnV2": table[:, 5],
        "time": table[:, 2],
    }
    for name, values in expected.items():
        assert ds[name].dtype == values.dtype, name
        np.testing.assert_array_equal(ds[name].values, values, err_msg=name)


def test_results_share_no_mutable_state():
    # the attributes made once per scene and numerics are copied into every result
    scene = Scene(theta_r=0.25)
    first = simulate(scene)
    first.attrs["scene_theta_r"] = -1.0
    first["volume"].attrs["units"] = "litre"
    first["state"].attrs["flag_meanings"] = "changed"
    reduced.ring_table(first).attrs["model"] = "changed"
    second = simulate(scene)
    assert second.attrs["scene_theta_r"] == 0.25 and second["volume"].attrs["units"] == "V0"
    assert second["state"].attrs["flag_meanings"] == "slip stick constant_friction"
    assert reduced.ring_table(second).attrs["model"] == "reduced"
    xr.testing.assert_identical(second, simulate(Scene(theta_r=0.25)))


def test_a_creeping_line_warns_on_every_run():
    scene = Scene(k_ev=1e-4)  # alpha = 100 is below the pinning threshold here
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        simulate(scene)
        simulate(scene)
    assert sum(issubclass(w.category, theory.CreepWarning) for w in caught) == 2
    assert all(w.filename == __file__ for w in caught)


def test_the_invariant_check_is_numpys():
    rng = np.random.default_rng(5)
    scene = Scene()
    for trial in range(200):
        n = int(rng.integers(1, 40))
        table = np.zeros((n, 6))
        table[:, 0] = np.cumsum(rng.uniform(0.0, 1.0, n))
        table[:, 1] = -np.cumsum(rng.uniform(-0.01, 0.1, n))
        if trial % 10 == 0:
            table[rng.integers(0, n), int(rng.integers(0, 2))] = np.nan
        rho = table[:, 1]
        with np.errstate(invalid="ignore"):
            rise = float(np.max(np.diff(rho), initial=0.0))
            log_theta = math.log(scene.theta_0) - table[:, 0] - 3.0 * rho
            above = math.expm1(float(np.max(log_theta)) - math.log(scene.theta_e))
        expected = max(rise, above - 1e-12, 0.0)
        got = invariant_error(scene, table)
        assert got == expected or (math.isnan(got) and math.isnan(expected)), trial


def test_every_outcome_code_reads_as_its_member_and_sentence():
    # the one outcome sentence of the kernel, sweeps and simulate (`reduced.kernel.outcome_message`)
    where = "at t=1.5, V=0.135, R=0.904837"  # sigma = 2 (V = e^-2), rho = -0.1
    for member in reduced.Outcome:
        message = reduced.kernel.outcome_message(int(member), 1.5, 2.0, -0.1, 0.3, 1.25, 10, 3)
        assert reduced.kernel.outcome_of(int(member)) is member
        if member is reduced.Outcome.COMPLETED:
            assert message == f"completed: dried {where}"
        elif member is reduced.Outcome.ACCUMULATED:
            accumulated = "completed: stick-slip switches accumulated at R_S=0.3 (t=1.25)"
            assert message == f"{accumulated}; the line slipped from there and dried {where}"
        else:
            assert message == f"{member.message} after 10 steps and 3 switching events, {where}"
    with pytest.raises(ValueError):
        reduced.kernel.outcome_of(99)
    failed = reduced.run_kernel(Scene(), reduced.Numerics(max_steps=20))
    assert failed.outcome is reduced.Outcome.MAX_STEPS and failed.steps == 20
    assert failed.message() == simulate(Scene(), max_steps=20, throw=False).attrs["outcome_message"]


def test_simulate_is_to_dataset_of_the_kernels_run():
    scene = Scene(theta_r=0.3)
    numerics = reduced.Numerics(rtol=1e-9)
    table, info = reduced.run_kernel(scene, numerics)
    ds = simulate_module.to_dataset(scene, numerics, table, info)
    xr.testing.assert_identical(ds, simulate(scene, numerics))
    assert [type(v) for v in ds.attrs.values()] == [type(v) for v in simulate(scene, numerics).attrs.values()]
    failed = simulate(scene, max_steps=20, throw=False)
    assert failed.attrs["outcome"] == int(reduced.Outcome.MAX_STEPS)
    assert failed.attrs["outcome_name"] == "max_steps" and failed.attrs["outcome_message"].startswith("failed")


def test_the_result_names_its_integration_method():
    default = simulate(Scene())
    assert default.attrs["integrator"] == "DOP853, Rodas4 in stiff stick phases"
    assert default.attrs["stiff_steps"] == 0
    # a line that slips all the time on a slowly drying drop (theta_R = theta_e): stiff
    stiff = simulate(Scene(theta_r=0.4, alpha=float("inf"), k_ev=1e-8))
    assert stiff.attrs["integrator"] == "DOP853, Rodas4 in stiff phases of every state (stiff free line)"
    assert 0 < stiff.attrs["stiff_steps"] < stiff.attrs["steps"]
    assert stiff.attrs["outcome_name"] == "completed"
    assert np.all(stiff["state"].values == STATE_SLIP)
    assert default.attrs["refused_depinnings"] == stiff.attrs["refused_depinnings"] == 0
    # a stiff line on its quasi-static line at a small alpha: its stick rate's crossings of
    # zero are its error, refused (the line sticks); 113 at this rtol, 0 switches after the first
    with pytest.warns(theory.CreepWarning):  # alpha far below Eq. 16's pinning threshold
        creeping = simulate(Scene(theta_0=0.3, theta_e=0.66, theta_r=0.0, k_ev=1.2e-10, alpha=1.4e-3))
    assert creeping.attrs["refused_depinnings"] > 0 and creeping.attrs["switching_events"] == 1


# theta_R = 0.999 theta_e: Eq. 15 spacing 3.3e-4 R, finer than the default cycle resolution
_FINE = {"theta_r": 0.3996, "k_ev": 1e-6}


@pytest.mark.parametrize("alpha", [1e3, math.inf])
def test_fine_cycles_are_averaged_close_to_the_full_run(alpha):
    # the full run (cycle_resolution = 0) resolves 5000-5500 cycles; the averaged one runs
    # one, then holds the line at theta_R. Outside the switch the rings are the same to the
    # bit; at every volume (so at every deposited fraction, (1 - sqrt V)^2) the radii agree
    # within the first cycle's Delta L (measured 3.1e-3 R over theta_e 0.4, 0.8, theta_R
    # 0.9975-0.9995 theta_e, k_ev 1e-4-1e-10: at most 4.0e-3), and so does the drying time
    # (measured 2e-4 here, 5.4e-4 at most over that grid)
    scene = Scene(alpha=alpha, **_FINE)
    averaged = reduced.run_kernel(scene)
    full = reduced.run_kernel(scene, Numerics(cycle_resolution=0.0, max_events=10**5))
    assert math.isnan(full.averaged_radius) and full.events > 9000, full.events
    assert averaged.events == 3 and averaged.averaged_radius > 0.99
    pins_a, _ = averaged.stick_phases()
    pins_f, _ = full.stick_phases()
    np.testing.assert_array_equal(averaged.table[pins_a], full.table[pins_f[: pins_a.size]])
    assert averaged.drying_time == pytest.approx(full.drying_time, rel=5e-4)
    sigma = np.linspace(0.0, min(averaged.table[-1, 0], full.table[-1, 0]), 20001)
    rho_a = np.interp(sigma, averaged.table[:, 0], averaged.log_radius)
    rho_f = np.interp(sigma, full.table[:, 0], full.log_radius)
    gap = np.max(np.abs(np.expm1(rho_a - rho_f)))
    assert 1e-5 < gap < 4e-3, gap  # the held line is not the staircase, but within one cycle of it


def test_averaged_line_is_held_at_theta_r_down_to_eq_20():
    scene = Scene(alpha=1e3, **_FINE)
    ds = simulate(scene)
    assert ds.attrs["outcome"] == reduced.Outcome.COMPLETED
    assert "averaged from R=" in ds.attrs["outcome_message"]
    r_avg = ds.attrs["averaged_radius"]
    radius, time = ds.contact_radius.values, ds.time.values
    held = (time > ds.attrs["averaged_time"]) & (radius > theory.innermost_ring_radius(scene) * (1 + 1e-12))
    assert radius[held].max() < r_avg
    assert held.sum() > 10
    np.testing.assert_allclose(ds.contact_angle.values[held], scene.theta_r, rtol=1e-12)
    assert np.all(ds.state.values[held] == STATE_SLIP)
    # the held line ends where a free slip at theta_R no longer raises theta: Eq. 20's R_S
    p = reduced.kernel.parameters(scene)
    r_h = math.exp(reduced.kernel.held_end(0.0, p))
    assert r_h == pytest.approx(theory.innermost_ring_radius(scene), rel=1e-12)
    assert ring_table(ds).sizes["ring"] == 2  # the stick phases of the one resolved cycle


# theta_R = 0.99648 theta_e: Eq. 15 spacing 1.17e-3 R, just coarser than the cycle
# resolution; at k_ev = 1e-10 the full run resolves 20,817 switching events, above the default limit
_MANY_CYCLES = Scene(theta_0=0.5, theta_e=0.5, theta_r=0.49824, k_ev=1e-10, alpha=math.inf)


def test_cycles_beyond_the_event_limit_are_averaged():
    # at the default max_events (20,000) the run depins for the 10,000th time two events
    # before the limit and holds the line at theta_R from there (R = 2.2e-6), instead of
    # ending as MAX_EVENTS; the full run, with room for its events, is the reference
    averaged = reduced.run_kernel(_MANY_CYCLES)
    full = reduced.run_kernel(_MANY_CYCLES, Numerics(max_events=200_000))
    assert averaged.outcome == reduced.Outcome.COMPLETED, averaged.message()
    assert "beyond the limit of switching events (Numerics.max_events), were averaged from R=" in averaged.message()
    assert averaged.events == Numerics().max_events - 1
    # the full run needs more events than the limit (measured: 20,817)
    assert math.isnan(full.averaged_radius) and full.events > Numerics().max_events, full.events
    pins_a, _ = averaged.stick_phases()
    pins_f, _ = full.stick_phases()
    assert pins_a.size == 10_000 and pins_f.size > pins_a.size
    # the rings outside the averaging point: the same bits
    np.testing.assert_array_equal(averaged.table[pins_a], full.table[pins_f[: pins_a.size]])
    assert averaged.table[pins_a[-1], 2] <= averaged.averaged_time
    # inside, the held line lies within one cycle's Delta L (1.17e-3 R) of the staircase
    # (measured 1.12e-3), and the drying times agree (measured 3e-15)
    sigma = np.linspace(0.0, min(averaged.table[-1, 0], full.table[-1, 0]), 200_001)
    rho_a = np.interp(sigma, averaged.table[:, 0], averaged.log_radius)
    rho_f = np.interp(sigma, full.table[:, 0], full.log_radius)
    gap = np.max(np.abs(np.expm1(rho_a - rho_f)))
    assert 1e-5 < gap < theory.ring_spacing(_MANY_CYCLES, 1.0), gap
    assert averaged.drying_time == pytest.approx(full.drying_time, rel=1e-9)
    # a run that never reaches its limit is unchanged: the same bits at a lower limit
    within = reduced.run_kernel(_MANY_CYCLES, Numerics(max_events=full.events + 3))
    np.testing.assert_array_equal(within.table, full.table)
    np.testing.assert_array_equal(within.info, full.info)


@pytest.mark.parametrize("scene", [Scene(), Scene(theta_r=0.395, k_ev=1e-6), Scene(theta_r=0.3, alpha=math.inf)])
def test_scenes_coarser_than_the_cycle_resolution_are_unchanged(scene):
    # theta_R up to 0.9875 theta_e (Eq. 15: 4.2e-3 R per cycle): no averaging, the same bits
    default = reduced.run_kernel(scene)
    resolved = reduced.run_kernel(scene, Numerics(cycle_resolution=0.0))
    assert math.isnan(default.averaged_radius)
    np.testing.assert_array_equal(default.table, resolved.table)
    np.testing.assert_array_equal(default.info, resolved.info, strict=True)


def test_cycle_resolution_is_checked():
    with pytest.raises(ValueError, match=r"cycle_resolution=-0.001 is outside the allowed range \[0, 0.01\]"):
        Numerics(cycle_resolution=-1e-3)
