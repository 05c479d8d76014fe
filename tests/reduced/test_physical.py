"""Real drops: SI quantities with units, a stick state that pins, visible rings, continuum limits."""

import math
import re
import warnings

import numpy as np
import pytest
import xarray as xr
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import reduced
from reduced import PhysicalDrop, Scene, physical, ring_table, run_summary, simulate, theory, to_physical
from reduced.theory import CreepWarning

#: the 1 mm water drop of the issue: drying in 10 minutes, theta_e = 0.4, theta_R = 0.2
WATER = dict(
    radius="1mm",
    theta_0=0.4,
    theta_e=0.4,
    theta_r=0.2,
    viscosity="1mPa.s",
    surface_tension="72mN/m",
    cutoff_length="1nm",
    drying_time="10min",
)


def water(**changes) -> PhysicalDrop:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", CreepWarning)
        return PhysicalDrop(**{**WATER, **changes})


@pytest.mark.parametrize("alpha", [math.inf, 1e6, 100.0, 1.0, 0.0])
def test_the_drying_time_is_met_for_any_stick_friction(alpha):
    drop = water(alpha=alpha)
    summary = run_summary(drop.scene())
    assert summary["outcome"].succeeded
    # the model's drying time in SI is the one asked for, to the stated tolerance
    assert drop.evaporation_time * summary["drying_time"] == pytest.approx(
        600.0, rel=2 * reduced.physical.DRYING_TIME_RTOL
    )
    # C from R0 and epsilon (by hand: ln(1e-3 / 2e-9) - 1)
    assert drop.C == pytest.approx(math.log(5e5) - 1.0, rel=1e-14)


def test_the_evaporation_time_is_solved_once(monkeypatch):
    drop = water()
    calls = []
    monkeypatch.setattr(reduced.physical, "run_summary", lambda *a, **k: calls.append(1))
    drop.k_ev, drop.scene(), drop.evaporation_time, drop.summary()
    assert calls == []


def test_a_drop_in_si_pins_truly_unless_given_a_friction():
    with warnings.catch_warnings():
        warnings.simplefilter("error", CreepWarning)  # a pinned drop does not warn
        pinned = PhysicalDrop(**WATER)
    assert pinned.alpha == math.inf
    rings = ring_table(pinned.simulate())
    # Eq. 15's ratio (theta_R / theta_e)^(1/3) between successive rings of a pinned line at small k_ev
    radii = rings.radius_pin.values[rings.visible.values == 1]
    np.testing.assert_allclose(radii[1:6] / radii[:5], 0.5 ** (1 / 3), rtol=2e-3)
    assert (rings.creep.values == 0).all()
    with pytest.warns(CreepWarning, match="alpha=100 is below the pinning threshold"):
        creeping = PhysicalDrop(**WATER, alpha=100.0)
    with pytest.warns(CreepWarning):
        ds = simulate(creeping.scene())
    first = ring_table(ds).isel(ring=0)
    # the "stuck" line creeps across the drop and holds nearly all the solute: not a ring
    assert float(first.creep) > 0.99 and float(first.solute_fraction) > 0.99 and int(first.visible) == 0


def test_the_paper_scene_keeps_alpha_100_and_does_not_warn():
    with warnings.catch_warnings():
        warnings.simplefilter("error", CreepWarning)
        ds = simulate(Scene())
    assert ds.attrs["scene_alpha"] == 100.0 and not theory.line_creeps(Scene())
    assert theory.line_creeps(Scene(k_ev=1e-5))


def test_a_sweep_says_where_the_line_creeps():
    with pytest.warns(CreepWarning, match="at 2 of 3 points"):
        ds = reduced.sweep(Scene(), k_ev=[1e-5, 3e-5, 1e-3], workers=1, progress=False)
    np.testing.assert_array_equal(ds["line_creeps"].values, [1, 1, 0])


@pytest.mark.parametrize(
    "changes, words",
    [
        ({"radius": "5kg"}, "radius='5kg' has [mass]"),
        ({"viscosity": "72mN/m"}, "viscosity='72mN/m' has"),
        ({"drying_time": "abc"}, "drying_time='abc' has no number"),
        ({"theta_0": -0.1}, "theta_0=-0.1"),
        ({"theta_r": 0.5}, "theta_r=0.5"),
        ({"theta_e": 0.0}, "theta_e=0.0"),
        ({"alpha": -1.0}, "alpha=-1.0"),
        ({"radius": -1e-3}, "radius=-0.001"),
        ({"cutoff_length": "1mm"}, "cutoff_length=0.001 must be below"),
        ({"evaporation_rate": "1nL/s"}, "give exactly one of"),
    ],
)
def test_bad_quantities_name_the_field(changes, words):
    with pytest.raises(ValueError, match=words.replace("[", r"\[").replace("(", r"\(")):
        PhysicalDrop(**{**WATER, **changes})


def test_quantities_may_be_numbers_in_si_strings_or_angles_in_degrees():
    numbers = water(radius=1e-3, viscosity=1e-3, surface_tension=0.072, cutoff_length=1e-9, drying_time=600.0)
    assert numbers.k_ev == pytest.approx(water().k_ev, rel=1e-12)
    degrees = water(theta_0="22.918311805232928deg", theta_e="22.918311805232928deg")
    assert degrees.theta_e == pytest.approx(0.4, rel=1e-14)


def test_results_in_si_units():
    drop = water()
    ds = drop.simulate()
    for key in ("scale_R0_m", "scale_V0_m3", "scale_tau_ev_s", "scale_tau_re_s", "drop_viscosity"):
        assert key in ds.attrs
    si = to_physical(ds)
    np.testing.assert_array_equal(si.contact_radius.values, ds.contact_radius.values * 1e-3)
    np.testing.assert_array_equal(si.time.values, ds.time.values * drop.evaporation_time)
    np.testing.assert_allclose(si.volume.values, ds.volume.values * math.pi * 0.4 * 1e-9 / 4, rtol=1e-15)
    assert si.contact_radius.attrs["units"] == "m" and si.time.attrs["units"] == "s"
    assert si.volume.attrs["units"] == "m^3" and "R0" not in si.contact_radius.attrs["long_name"]
    assert si.contact_angle.attrs["units"] == "rad"  # dimensionless variables are kept
    rings = to_physical(ring_table(ds))
    assert rings.radius_pin.attrs["units"] == "m" and rings.time_pin.attrs["units"] == "s"
    profile = to_physical(reduced.deposit_profile(ds, np.linspace(0, 1, 11)), drop.scales())
    assert profile.attrs["units"] == "1/m^2" and profile.radius.attrs["units"] == "m"
    assert float(profile.radius[0]) == pytest.approx(5e-5)
    with pytest.raises(ValueError, match="no scales"):
        to_physical(simulate(Scene()))


# -- the rings a person would count -----------------------------------------------------------
def test_a_mountain_has_no_visible_ring():
    # alpha = 0: stick and slip obey the same law, the line never sticks (no stick phase)
    with pytest.warns(CreepWarning):
        rings = ring_table(simulate(Scene(alpha=0.0)))
    assert int(rings.ring_count) == 0 and math.isnan(float(rings.innermost_ring_radius))
    # theta_R just below theta_e: one stick phase holding 1.6e-18 of the solute
    rings = ring_table(simulate(Scene(theta_r=0.4 - 1e-9)))
    assert int(rings.stick_phase_count) == 1 and float(rings.solute_fraction[0]) < 1e-15
    assert int(rings.ring_count) == 0


def test_accumulation_micro_rings_merge_into_the_solid_circle():
    rings = ring_table(simulate(Scene(theta_r=0.32)))
    visible = rings.visible.values == 1
    assert int(rings.stick_phase_count) == 19 and int(rings.ring_count) == 16
    # the three hidden ones are the innermost, each closer than the resolution to the last visible ring
    assert np.flatnonzero(~visible).tolist() == [16, 17, 18]
    last = rings.radius_pin.values[15]
    assert np.all(last - rings.radius_pin.values[16:] < reduced.contract.RESOLUTION)
    # they are the last visible ring's inner edge, and the last depins within 1e-6 of the
    # rings' end, so R_S is that end: Eq. 20's g(theta_R), where the last visible ring itself
    # is 5 % outside it
    assert float(rings.innermost_ring_radius) == pytest.approx(rings.radius_pin.values[18], rel=1e-10)
    eq20 = reduced.theory.innermost_ring_radius(Scene(theta_r=0.32))
    assert float(rings.innermost_ring_radius) == pytest.approx(eq20, rel=1e-8)
    assert last / eq20 - 1 > 0.04


def test_visibility_settings_and_the_paper_scene():
    rings = ring_table(simulate(Scene()))
    assert int(rings.ring_count) == int(rings.stick_phase_count) == 8
    # the innermost ring holds 6.6e-5 of the solute: hidden by a stricter mass threshold
    assert int(ring_table(simulate(Scene()), min_solute=1e-4).ring_count) == 7
    assert int(ring_table(simulate(Scene()), resolution=0.01).ring_count) == 7  # 0.0465 and 0.0386 merge
    with pytest.raises(ValueError, match="resolution=-1"):
        ring_table(simulate(Scene()), resolution=-1)


def test_spacings_below_the_cutoff_length_are_flagged():
    # C = 0.5 means epsilon = R0 e^(-1.5) / 2 = 0.11 R0: spacings below it are not physical
    rings = ring_table(simulate(Scene(C=0.5, k_ev=1e-2, theta_r=0.3)))
    epsilon = 0.5 * math.exp(-1.5)
    assert rings.attrs["cutoff_length_R0"] == pytest.approx(epsilon)
    spacing = rings.spacing.values
    np.testing.assert_array_equal(rings.below_continuum.values == 1, np.nan_to_num(spacing, nan=np.inf) < epsilon)
    assert rings.below_continuum.values.any()
    assert isinstance(rings, xr.Dataset)


def test_a_micro_ring_next_to_a_ring_does_not_hide_it():
    # a point of Fig. 5's grid: ring 2 (7 % of the solute) has a stick phase 1.1e-3 R0 inside
    # it; that one merges into ring 2 (closer than the resolution), ring 2 stays visible
    rings = ring_table(simulate(Scene(theta_r=0.22000000000000003, k_ev=0.01165914401179831)))
    assert int(rings.stick_phase_count) == 3 and float(rings.solute_fraction[1]) > 0.05
    assert rings.radius_pin.values[1] - rings.radius_pin.values[2] < reduced.contract.RESOLUTION
    assert rings.visible.values.tolist() == [1, 1, 0] and int(rings.ring_count) == 2


def test_the_gravity_flattened_volume_is_the_bessel_profile_s_and_tends_to_the_cap():
    """`cap_volume_ratio` against scipy's Bessel functions, the profile integrated numerically, and its limit."""
    from scipy.integrate import quad
    from scipy.optimize import brentq
    from scipy.special import i0, i0e, i1, i1e

    from reduced.physical import _RADIUS_AT_TOLERANCE, GRAVITY_TOLERANCE, cap_volume_ratio

    for bond in (1e-2, 0.5, 4.0, 100.0, 1e4, 499.0**2, 501.0**2, 1e7):
        x = math.sqrt(bond)
        assert cap_volume_ratio(bond) == pytest.approx(4 * i0e(x) / (x * i1e(x)) - 8 / x**2, rel=1e-10), bond
    for bond in (1e-12, 1e-6, 1e-3, 0.25):  # the Taylor series, where the closed form cancels
        assert cap_volume_ratio(bond) == pytest.approx(1 - bond / 24 + bond**2 / 384, abs=bond**3 / 1000 + 1e-15)
    assert cap_volume_ratio(0.0) == 1.0
    # the profile h = I0(x) - I0(r/l_c) (l_c = 1, R = x) integrated over the drop, at its angle -h'(R) = I1(x)
    for x in (0.3, 1.0, 2.5):
        volume = quad(lambda r, x=x: 2 * math.pi * r * (i0(x) - i0(r)), 0.0, x, epsabs=0, epsrel=1e-13)[0]
        assert cap_volume_ratio(x * x) == pytest.approx(volume / (math.pi * i1(x) * x**3 / 4), rel=1e-10)
    at_tolerance = brentq(lambda x: 1 - cap_volume_ratio(x * x) - GRAVITY_TOLERANCE, 0.1, 5.0, xtol=1e-12)
    assert _RADIUS_AT_TOLERANCE == pytest.approx(at_tolerance, abs=1e-7)
    with pytest.raises(ValueError, match="bond=-1.0"):
        cap_volume_ratio(-1.0)


def test_a_drop_wider_than_its_capillary_length_warns_that_gravity_flattens_it():
    from reduced.physical import GravityWarning

    with warnings.catch_warnings():
        warnings.simplefilter("error", GravityWarning)
        millimetre = water()  # Bond number 0.14: the cap holds within 0.6 %
        water(radius="3mm")  # 1.1 capillary lengths, 4.8 %
        water(radius="5mm", density="1kg/m^3")  # a liquid 1000 times lighter: l_c = 86 mm
    assert millimetre.capillary_length == pytest.approx(math.sqrt(0.072 / (997.0 * 9.80665)))
    assert millimetre.summary()["bond_number"][0] == pytest.approx((1e-3 / millimetre.capillary_length) ** 2)
    with pytest.warns(GravityWarning, match=r"radius 5 mm is 1\.84 capillary lengths .* 12 % below the spherical cap"):
        wide = water(radius="5mm")
    assert wide.simulate().attrs["drop_density"] == 997.0  # recorded with the drop
    with pytest.raises(ValueError, match="density='5mm' has"):
        water(density="5mm")


#: a drop given by its initial evaporation rate (no drying time to solve for: constructing it is cheap)
RATE = {**WATER, "drying_time": None, "evaporation_rate": "0.5nL/s"}


@pytest.mark.parametrize(
    "changes, error, words",
    [
        ({"radius": 1e308}, ValueError, "radius=1e+308 is outside the allowed range [1e-09, 1] m"),
        ({"radius": "1e300km"}, ValueError, "radius='1e300km' (= 1e+303 m) is outside the allowed range"),
        ({"surface_tension": 5e-324}, ValueError, "surface_tension=5e-324 is outside the allowed range [1e-05, 10]"),
        ({"surface_tension": "1e-320N/m"}, ValueError, "surface_tension='1e-320N/m'"),
        ({"density": 1e308}, ValueError, "density=1e+308 is outside the allowed range [0.001, 100000]"),
        ({"radius": "mm"}, ValueError, "radius='mm' has no number; give a length such as 1mm"),
        ({"radius": True}, TypeError, "radius=True must be a number"),
        ({"viscosity": [1e-3]}, TypeError, "viscosity=[0.001] must be a number"),
        ({"theta_e": False}, TypeError, "theta_e=False must be a number"),
        ({"alpha": True}, ValueError, "alpha=True must be a number"),
        ({"radius": "1 j mm"}, ValueError, "radius='1 j mm' is not a quantity"),
        ({"evaporation_rate": "1e-300m^3/s"}, ValueError, "evaporation_rate='1e-300m^3/s'"),
    ],
)
def test_wild_numbers_are_range_errors_of_the_right_kind(changes, error, words):
    """The campaign's cases (OverflowError, ZeroDivisionError, "mm" read as 1 mm) in our words."""
    with pytest.raises(error, match=re.escape(words)):
        PhysicalDrop(**{**RATE, **changes})


_FIELD_VALUES = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.booleans(),
    st.sampled_from(["mm", "", "1e300km", "1e-320 m", "-1mm", "0 mm", "nan mm", "inf mm", "1e308 mPa.s", "35deg"]),
    st.builds(lambda x, u: f"{x!r} {u}", st.floats(), st.sampled_from(["mm", "mPa.s", "mN/m", "nL/s", "kg/m^3", "s"])),
)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(name=st.sampled_from([*physical.SI_RANGES.keys() - {"drying_time"}, "theta_e", "theta_r"]), value=_FIELD_VALUES)
def test_any_value_of_any_quantity_gives_a_drop_or_an_error_naming_it(name, value):
    """Over every field and any float, bool or string: a usable drop (finite scales, a valid scene)
    or a ValueError/TypeError that names the field; never an OverflowError or ZeroDivisionError."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", physical.GravityWarning)
            drop = PhysicalDrop(**{**RATE, name: value})
    except (ValueError, TypeError) as err:
        assert name in str(err) or "theta_0" in str(err) or "k_ev" in str(err), str(err)
        return
    assert all(math.isfinite(v) and v > 0 for v in drop.scales().values())
    assert 0 < drop.k_ev < math.inf and 0 < drop.C < math.inf
    if name in physical.SI_RANGES:
        _, low, high = physical.SI_RANGES[name]
        assert low <= getattr(drop, name) <= high


@settings(max_examples=400, deadline=None)
@given(
    text=st.one_of(
        st.text(max_size=20),
        st.builds(lambda x, u: f"{x}{u}", st.floats(), st.sampled_from(["", "mm", " km", "C", "degC", "%", "K"])),
    ),
    kind=st.sampled_from(sorted(reduced.units.KINDS)),
)
def test_any_text_is_a_quantity_or_an_error_in_our_words(text, kind):
    """Every reader of quantities (to_si, to_kelvin, to_fraction) returns a float or raises a ValueError or
    TypeError naming the argument: no pint error, OverflowError or UnicodeError escapes."""
    for read in (
        lambda: reduced.units.to_si("q", text, kind, low=1e-9, high=1.0),
        lambda: reduced.units.to_kelvin("q", text),
        lambda: reduced.units.to_fraction("q", text),
    ):
        try:
            value = read()
        except (ValueError, TypeError) as err:
            assert str(err).startswith("q="), str(err)
        else:
            assert isinstance(value, float) and not math.isnan(value)
