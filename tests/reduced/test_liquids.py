"""Liquids by name (CoolProp), the drying time from the room, and particles that decide what is a ring."""

import math
import re
import sys
import warnings

import numpy as np
import pytest

import reduced
from reduced import PhysicalDrop, evaporation, liquids, particles
from reduced.theory import CreepWarning

pytest.importorskip("CoolProp", reason="the liquids need CoolProp (the liquids extra, also in the test extra)")

#: the experimenter's drop: 1.5 mm of water at 25 C, 35 and 15 degrees, 50 % humidity, 2 wt % of 100 nm particles
BENCH = dict(
    radius="1.5mm",
    theta_e="35deg",
    theta_r="15deg",
    liquid="water",
    temperature="25C",
    humidity="50%",
    concentration="2wt%",
    particle_size="100nm",
)


@pytest.mark.parametrize(
    "name, celsius, density, viscosity, tension, rtol",
    [
        # IAPWS-95 (Wagner & Pruss 2002) 997.05 kg/m^3; IAPWS 2008 viscosity 890.02 uPa s; IAPWS 2014 surface
        # tension 71.97 mN/m; within 0.2 % (CoolProp's surface tension is Mulero et al.'s fit, 72.06)
        ("water", 25.0, 997.05, 0.89002e-3, 71.97e-3, 2e-3),
        # CRC Handbook (97th ed.), ethanol at 25 C: 785.1 kg/m^3, 1.074 mPa s, 21.97 mN/m; within 1 %
        ("ethanol", 25.0, 785.1, 1.074e-3, 21.97e-3, 1e-2),
    ],
)
def test_a_liquid_s_properties_are_the_reference_values(name, celsius, density, viscosity, tension, rtol):
    liquid = liquids.liquid_properties(name, 273.15 + celsius)
    assert liquid.density == pytest.approx(density, rel=rtol)
    assert liquid.viscosity == pytest.approx(viscosity, rel=rtol)
    assert liquid.surface_tension == pytest.approx(tension, rel=rtol)
    assert liquid.sources["viscosity"].startswith("CoolProp") and "-20" in liquid.sources["viscosity"]  # its paper


def cheng_viscosity(glycerol: float, celsius: float) -> float:
    """Cheng's correlation of water-glycerol viscosity (Pa s), Ind. Eng. Chem. Res. 47, 3285 (2008), Eqs. 5-10."""
    water = 1.790e-3 * math.exp((-1230 - celsius) * celsius / (36100 + 360 * celsius))
    pure = 12100e-3 * math.exp((-1233 + celsius) * celsius / (9900 + 70 * celsius))
    a = 0.705 - 0.0017 * celsius
    b = (4.9 + 0.036 * celsius) * a**2.5
    exponent = 1 - glycerol + a * b * glycerol * (1 - glycerol) / (a * glycerol + b * (1 - glycerol))
    return water**exponent * pure ** (1 - exponent)


@pytest.mark.parametrize("glycerol", [0.1, 0.3, 0.5, 0.6])
@pytest.mark.parametrize("celsius", [15.0, 25.0, 35.0])
def test_water_glycerol_is_the_measured_mixture(glycerol, celsius):
    # CoolProp's fit of Melinder's tables against Cheng's independent correlation of the measurements: within
    # 2.5 % (measured: at most 2.4 %), but 6 % at the fit's edge, 60 % glycerol at 15 C (measured 5.8 % low)
    mixture = liquids.liquid_properties(f"water-glycerol:{100 * glycerol:g}wt%", 273.15 + celsius)
    edge = glycerol == 0.6 and celsius == 15.0
    assert mixture.viscosity == pytest.approx(cheng_viscosity(glycerol, celsius), rel=0.06 if edge else 0.025)


def test_water_glycerol_has_no_surface_tension_in_the_library():
    cold = liquids.liquid_properties("water-glycerol:50wt%", 293.15)
    assert cold.density == pytest.approx(1126.3, rel=0.01)  # CRC Handbook, 50 wt % at 20 C
    assert math.isnan(cold.surface_tension)  # the library has none: a drop of it must be given one
    with pytest.raises(ValueError, match="the library has no surface tension; give surface_tension"):
        PhysicalDrop(**{**BENCH, "liquid": "water-glycerol:50wt%", "humidity": None, "drying_time": "10min"})


@pytest.mark.parametrize(
    "name, kelvin, words",
    [
        ("mercury", 300.0, "liquid='mercury' is not known; the liquids are water, ethanol and water-glycerol"),
        ("water", 400.0, "temperature=400.0 K (126.9 C) is outside the range where water is a liquid at 1 atm"),
        ("water-glycerol:70wt%", 300.0, "glycerol mass fraction 0.7 is outside the library's range [0, 0.6]"),
        ("water-glycerol", 300.0, "give the glycerol mass fraction"),
    ],
)
def test_an_unknown_liquid_or_temperature_is_a_clear_error(name, kelvin, words):
    with pytest.raises(ValueError, match=re.escape(words)):
        liquids.liquid_properties(name, kelvin)


def test_without_coolprop_the_error_says_how_to_install_it(monkeypatch):
    liquids.coolprop.cache_clear()
    monkeypatch.setitem(sys.modules, "CoolProp", None)  # an import of it fails
    monkeypatch.setitem(sys.modules, "CoolProp.CoolProp", None)
    try:
        with pytest.raises(liquids.LiquidLibraryMissing, match=r'pip install "multiring\[liquids\]"'):
            liquids.liquid_properties("water", 298.15)
    finally:
        liquids.coolprop.cache_clear()


def bench(**changes) -> PhysicalDrop:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", CreepWarning)
        return PhysicalDrop(**{**BENCH, **changes})


def test_a_user_s_value_overrides_the_library_s_and_each_source_is_recorded():
    library, own = bench(), bench(viscosity="2mPa.s")
    assert own.viscosity == 2e-3 and own.sources["viscosity"] == "given"
    assert own.surface_tension == library.surface_tension and "Mulero" in own.sources["surface_tension"]
    # tau_re is linear in the viscosity
    assert own.relaxation_time / library.relaxation_time == pytest.approx(2e-3 / library.viscosity, rel=1e-12)
    attrs = library.as_attrs()
    assert attrs["drop_liquid"] == "water" and attrs["liquid_temperature_K"] == 298.15
    assert "Huber" in attrs["drop_viscosity_source"] and "Hu & Larson" in attrs["drop_evaporation_rate_source"]
    assert "assumed" in attrs["drop_cutoff_length_source"] and "(1 - r^2/R^2)^-" in attrs["evaporation_flux_note"]
    assert all(isinstance(v, (int, float, str)) for v in attrs.values())  # netCDF-safe


def test_theta_0_follows_theta_e_unless_given():
    assert bench().theta_0 == bench().theta_e == pytest.approx(math.radians(35), rel=1e-14)
    assert bench(theta_0="30deg").theta_0 == pytest.approx(math.radians(30), rel=1e-14)


def test_the_diffusion_limited_rate_has_the_exact_limits():
    """Hu & Larson's fit against the exact rates of a cap in still air: a flat disk (theta -> 0,
    dm/dt = 4 R D dc; Weber's disk) and a hemisphere (theta = pi/2, 2 pi R D dc), within their 2 %."""
    water = liquids.liquid_properties("water", 298.15)
    d = evaporation.water_vapour_diffusivity(298.15)
    c_s = water.saturation_pressure * water.molar_mass / (evaporation.GAS_CONSTANT * 298.15)
    radius = 1e-3
    flat = evaporation.initial_evaporation_rate(water, radius, 1e-6, 0.0) * water.density
    assert flat == pytest.approx(4 * radius * d * c_s, rel=0.022)
    hemisphere = evaporation.initial_evaporation_rate(water, radius, math.pi / 2 - 1e-9, 0.0) * water.density
    assert hemisphere == pytest.approx(2 * math.pi * radius * d * c_s, rel=0.02)
    # Bird, Stewart & Lightfoot, Transport Phenomena (2nd ed.), Table 17.1-1: water-air 0.260 cm^2/s at 298.2 K
    assert d == pytest.approx(0.260e-4, rel=0.05)


def test_the_drying_time_follows_the_room():
    dry, humid = bench(humidity="0%"), bench(humidity="50%")
    # the rate is proportional to 1 - H, so tau_ev doubles from 0 % to 50 %
    assert humid.evaporation_time / dry.evaporation_time == pytest.approx(2.0, rel=1e-12)
    warm = bench(temperature="35C")
    assert warm.evaporation_time < 0.6 * humid.evaporation_time  # the vapour pressure nearly doubles (4.2 / 3.2 kPa)
    # the bench drop of the README dries in about a quarter of an hour at 50 % (the model's t_end in tau_ev)
    assert 10 * 60 < humid.evaporation_time * reduced.run_summary(humid.scene())["drying_time"] < 25 * 60
    with pytest.raises(ValueError, match="computed for water only"):
        bench(liquid="ethanol")
    with pytest.raises(ValueError, match="give exactly one of evaporation_rate"):
        bench(drying_time="10min")
    with pytest.raises(ValueError, match="humidity needs the liquid by name"):
        bench(liquid=None, viscosity="1mPa.s", surface_tension="72mN/m")


def test_the_coverage_is_the_particle_volume_over_one_layer():
    drop = bench()
    rings = drop.ring_table(drop.simulate())
    p = drop.particles
    # 2 wt % polystyrene (1050 kg/m^3) in water (997.05 kg/m^3), by hand
    assert p.volume_fraction == pytest.approx((0.02 / 1050) / (0.02 / 1050 + 0.98 / 997.047636760347), rel=1e-6)
    ring = 1  # the second ring, pinned: its width is the optical resolution
    r = float(rings.radius_pin[ring]) * drop.radius
    solid = float(rings.solute_fraction[ring]) * p.volume_fraction * drop.volume
    layer = math.pi / (3 * math.sqrt(3)) * 100e-9  # a hexagonal layer of 100 nm spheres
    assert float(rings.coverage[ring]) == pytest.approx(solid / (2 * math.pi * r * 2e-6 * layer), rel=1e-12)
    assert "particle layer" in rings.attrs["ring_rule"]


def test_particles_decide_the_visible_rings_and_r_s_below_their_size_is_said():
    drop = bench()
    ds = drop.simulate()
    plain = reduced.ring_table(ds)
    rings = drop.ring_table(ds)
    # the model's R_S is nanometres: below a 100 nm particle, and said so
    assert float(plain.innermost_ring_radius) * drop.radius < 100e-9
    assert rings.attrs["innermost_ring_below_particle_size"] == 1
    # no visible ring is smaller than a particle
    visible = rings.radius_pin.values[rings.visible.values == 1]
    assert visible.min() * drop.radius >= 100e-9
    # fewer particles, fewer rings: each ring's coverage scales with the volume fraction
    counts = [int(drop.ring_table(ds).ring_count)]
    for fraction in ("1e-4", "1e-6", "1e-8"):
        counts.append(int(bench(concentration=fraction).ring_table(ds).ring_count))
    assert counts == sorted(counts, reverse=True) and counts[-1] < counts[0]
    without = bench(concentration=None, particle_size=None).ring_table(ds)
    assert "no particles given" in without.attrs["ring_rule"]


@pytest.mark.parametrize(
    "changes, words",
    [
        ({"concentration": None}, "give both concentration and particle_size"),
        ({"concentration": "120%"}, "concentration='120%' is outside the allowed range [0, 1]"),
        ({"concentration": True}, "concentration=True must be a fraction"),
        ({"particle_size": "1m"}, "particle_size='1m' (= 1 m) is outside the allowed range"),
        ({"humidity": "50"}, "humidity='50' is outside the allowed range [0, 1]"),
        ({"temperature": "25"}, "temperature='25' has no units"),
        ({"temperature": "25 kelvins"}, "temperature='25 kelvins' is not a temperature"),
        ({"temperature": "-300C"}, "temperature='-300C' is outside the allowed range (0, 1e4) K"),
    ],
)
def test_bad_room_and_particle_values_name_the_field(changes, words):
    with pytest.raises((ValueError, TypeError), match=re.escape(words)):
        bench(**changes)


def test_the_particles_module_states_its_layer_thickness():
    assert particles.MONOLAYER_THICKNESS == pytest.approx(0.6046, abs=1e-4)
    assert np.isfinite(particles.OPTICAL_RESOLUTION)
