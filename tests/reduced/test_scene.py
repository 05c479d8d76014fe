"""Scene and numerics validation: every bad value names the parameter, value and range."""

import math

import pytest

import reduced
from reduced import Numerics, PhysicalDrop, Scene


@pytest.mark.parametrize(
    "field, value, words",
    [
        ("theta_r", 0.5, "theta_r=0.5"),  # theta_r > theta_e
        ("theta_r", -0.1, "theta_r=-0.1"),
        ("theta_e", -0.2, "theta_e=-0.2"),
        ("theta_0", -0.2, "theta_0=-0.2"),
        ("theta_0", 0.0, "theta_0=0.0"),
        ("theta_e", 0.0, "theta_e=0.0"),
        ("theta_e", 1.0, "theta_e=1.0"),  # outside the small-angle model
        ("theta_e", 1.3, "theta_e=1.3"),
        ("theta_0", 0.5, "theta_0=0.5"),  # above theta_e = 0.4: would advance
        ("k_ev", 0.0, "k_ev=0.0"),
        ("k_ev", -1e-3, "k_ev=-0.001"),
        ("k_ev", math.inf, "k_ev=inf"),
        ("k_ev", math.nan, "k_ev=nan"),
        ("C", 0.0, "C=0.0"),
        ("C", -1.0, "C=-1.0"),
        ("C", math.nan, "C=nan"),
        ("alpha", -1.0, "alpha=-1.0"),
        ("alpha", math.nan, "alpha=nan"),
        ("theta_r", math.nan, "theta_r=nan"),
        ("theta_r", "abc", "theta_r='abc'"),
        ("friction", "sticky", "friction='sticky'"),
    ],
)
def test_bad_scene_values_name_the_parameter(field, value, words):
    with pytest.raises(ValueError, match="allowed range|must be|NaN") as info:
        Scene(**{field: value})
    assert words in str(info.value)


def test_unknown_field_is_rejected():
    with pytest.raises(TypeError):
        Scene(theta_x=0.1)


def test_ranges_are_stated():
    with pytest.raises(ValueError) as info:
        Scene(theta_e=0.4, theta_r=0.5)
    assert "[0, 0.4]" in str(info.value)
    with pytest.raises(ValueError) as info:
        Scene(k_ev=-1)
    assert "(0, inf)" in str(info.value)


@pytest.mark.parametrize("theta_r, rings", [(0.0, 1), (0.4, 0)], ids=["coffee ring", "mountain"])
def test_the_limits_of_theta_r_are_valid_scenes_with_their_limiting_deposits(theta_r, rings):
    # theta_R = 0: a pinned line never depins (one ring at R0); theta_R = theta_e: it never pins
    scene = Scene(theta_r=theta_r, alpha=math.inf)
    assert scene.theta_r == theta_r
    table = reduced.ring_table(reduced.simulate(scene))
    assert int(table.ring_count) == rings
    if rings:
        assert float(table.radius_pin[0]) == 1.0 and float(table.radius_depin[0]) == 1.0


def test_infinite_alpha_only_for_two_state():
    assert math.isinf(Scene(alpha=math.inf).alpha)
    with pytest.raises(ValueError, match="alpha=inf"):
        Scene(alpha=math.inf, friction="constant")


def test_scene_is_frozen_and_replace_validates():
    scene = Scene()
    with pytest.raises(AttributeError):
        scene.k_ev = 1.0
    with pytest.raises(ValueError, match="k_ev"):
        scene.replace(k_ev=-1.0)


@pytest.mark.parametrize(
    "field, value",
    [("rtol", 0.0), ("rtol", 0.5), ("max_step", -1.0), ("max_steps", 2.5), ("max_events", 0), ("throw", "yes")],
)
def test_bad_numerics(field, value):
    with pytest.raises(ValueError, match=field):
        Numerics(**{field: value})


def test_final_volume_leaves_the_stated_solute():
    # solute still in the drop at volume V is 2 sqrt(V) - V (see reduced.deposit)
    numerics = Numerics(solute_tol=1e-12)
    v = numerics.final_volume
    assert 2 * math.sqrt(v) - v == pytest.approx(1e-12, rel=1e-9)


def test_physical_drop_gives_the_paper_numbers():
    # a 1 mm water drop: eta = 1e-3 Pa s, gamma = 0.072 N/m, dries in 600 s, epsilon = 1 nm
    drop = PhysicalDrop(
        radius=1e-3,
        theta_0=0.4,
        theta_e=0.4,
        theta_r=0.2,
        viscosity=1e-3,
        surface_tension=0.072,
        cutoff_length=1e-9,
        drying_time=600.0,
    )
    v0 = math.pi * 0.4 * 1e-9 / 4
    tau_re = 1e-3 * v0 ** (1 / 3) / (0.072 * 0.4**3)
    assert drop.volume == pytest.approx(v0, rel=1e-14)
    assert drop.relaxation_time == pytest.approx(tau_re, rel=1e-14)
    assert drop.C == pytest.approx(math.log(1e-3 / 2e-9) - 1, rel=1e-14)
    # the total drying time is the model's: tau_ev * t_end(k_ev) = 600 s
    t_end = reduced.run_summary(drop.scene())["drying_time"]
    assert drop.evaporation_time * t_end == pytest.approx(600.0, rel=1e-10)
    assert 1.0 < t_end < 2.0  # a receding line slows evaporation (dV/dt ~ R)
    scene = PhysicalDrop(
        radius=1e-3,
        theta_0=0.4,
        theta_e=0.4,
        theta_r=0.2,
        viscosity=1e-3,
        surface_tension=0.072,
        cutoff_length=1e-9,
        evaporation_rate=v0 / drop.evaporation_time,
    ).scene()
    assert scene.k_ev == pytest.approx(drop.k_ev, rel=1e-12)
    assert scene.C == pytest.approx(drop.C)
    assert drop.summary()["k_ev"] == (pytest.approx(drop.k_ev), "1")
    assert drop.summary()["evaporation_time"][1] == "s"


def test_physical_drop_bad_input():
    base = dict(
        radius=1e-3, theta_0=0.4, theta_e=0.4, theta_r=0.2, viscosity=1e-3, surface_tension=0.072, cutoff_length=1e-9
    )
    with pytest.raises(ValueError, match="exactly one"):
        PhysicalDrop(**base)
    with pytest.raises(ValueError, match="viscosity"):
        PhysicalDrop(**{**base, "viscosity": -1.0}, drying_time=1.0)
    with pytest.raises(ValueError, match="cutoff_length"):
        PhysicalDrop(**{**base, "cutoff_length": 1e-3}, drying_time=1.0)


def test_attrs_round_trip():
    scene = Scene(theta_r=0.1, alpha=math.inf)
    assert Scene.from_attrs(scene.as_attrs()) == scene
    assert reduced.DEFAULT_C == Scene().C == 10.0
