"""The analytic results (Eqs. 15, 17, 19-21), checked against the model's own equations.

The references are computed here from Eqs. 2, 3 and 9 (the ODE the simulation integrates)
with scipy's root finder and minimiser, not from the formulas under test.
"""

import math

import numpy as np
import pytest
from scipy.optimize import brentq, minimize_scalar

from reduced import Scene, theory


def slip_angle_rate(scene: Scene, theta: float, radius: float) -> float:
    """d theta / dt of a slipping line (k_cl = 0) at angle theta and radius R (Eqs. 2, 3, 9).

    theta = theta_0 V / R^3 gives V; dV/dt = -R (Eq. 3); dR/dt = -R^2/(4V) + A theta
    (theta^2 - theta_e^2) with A = scene.capillary_speed (Eq. 9); and
    d theta/dt = theta (V'/V - 3 R'/R).
    """
    volume = theta * radius**3 / scene.theta_0
    drdt = -(radius**2) / (4.0 * volume) + scene.capillary_speed * theta * (theta**2 - scene.theta_e**2)
    return theta * (-radius / volume - 3.0 * drdt / radius)


def boundary_radius(scene: Scene, theta: float) -> float:
    """The radius where a slipping line's angle stops falling, by root finding on the ODE."""
    return brentq(lambda r: slip_angle_rate(scene, theta, r), 1e-6, 1e3, xtol=1e-15, rtol=1e-14)


def test_eq_15_limits():
    # Delta L = R0 for theta_R = 0 (coffee ring), 0 for theta_R = theta_e (mountain)
    assert theory.ring_spacing(Scene(theta_r=0.0), 1.0) == 1.0
    assert theory.ring_spacing(Scene(theta_r=0.4), 1.0) == 0.0
    assert theory.ring_spacing(Scene(theta_r=0.05), 0.5) == pytest.approx(0.5 * (1 - 0.125 ** (1 / 3)))


@pytest.mark.parametrize("theta", [0.05, 0.2, 0.3, 0.39])
@pytest.mark.parametrize("k_ev", [1e-4, 1e-2])
def test_eq_19_is_where_the_slip_angle_stops_falling(theta, k_ev):
    scene = Scene(k_ev=k_ev)
    assert float(theory.g(scene, theta)) == pytest.approx(boundary_radius(scene, theta), rel=1e-10)
    # above g the angle of a slipping line grows (it pins again), below it falls
    g = float(theory.g(scene, theta))
    assert slip_angle_rate(scene, theta, 1.01 * g) > 0 > slip_angle_rate(scene, theta, 0.99 * g)


def test_eq_20_is_the_boundary_at_theta_r():
    # theta_R > theta_c: the state leaves the oscillating region at (theta_R, g(theta_R))
    scene = Scene(theta_r=0.3, k_ev=1e-2)
    assert scene.theta_r > scene.theta_c
    assert theory.innermost_ring_radius(scene) == pytest.approx(boundary_radius(scene, 0.3), rel=1e-10)


def test_eq_21_is_the_lowest_point_of_the_boundary():
    # theta_R <= theta_c: R_S ~ min over theta of the boundary, 8 C V0^(2/3) k_ev / (pi R0 theta_e)
    scene = Scene(theta_r=0.1, k_ev=1e-3)
    best = minimize_scalar(
        lambda th: boundary_radius(scene, th), bounds=(0.05, 0.39), method="bounded", options={"xatol": 1e-9}
    )
    assert theory.innermost_ring_radius(scene) == pytest.approx(best.fun, rel=1e-9)
    assert best.x == pytest.approx(scene.theta_c, rel=1e-4)


@pytest.mark.parametrize("theta_0, theta_e, theta_r", [(0.4, 0.4, 0.2), (0.3, 0.5, 0.1), (0.6, 0.6, 0.5)])
def test_eq_17_is_g_equal_to_r0(theta_0, theta_e, theta_r):
    # the critical k_ev (Eq. 17) is where g(theta_R) = R0 (Eq. 19): two forms of Eq. 16
    scene = Scene(theta_0=theta_0, theta_e=theta_e, theta_r=theta_r)
    critical = scene.replace(k_ev=theory.critical_k_ev(scene))
    assert float(theory.g(critical, theta_r)) == pytest.approx(1.0, rel=1e-13)
    assert theory.multiring_possible(critical.replace(k_ev=critical.k_ev * 0.999))
    assert not theory.multiring_possible(critical.replace(k_ev=critical.k_ev * 1.001))


def test_no_second_ring_at_the_limits():
    assert not theory.multiring_possible(Scene(theta_r=0.0))
    assert not theory.multiring_possible(Scene(theta_r=0.4))
    assert math.isnan(theory.innermost_ring_radius(Scene(theta_r=0.0)))


def test_g_is_infinite_at_the_ends():
    g = theory.g(Scene(), np.array([0.0, 0.4]))
    assert np.all(np.isinf(g))


def test_predictions_of_the_default_scene():
    # by hand from the paper's formulas: Eq. 15 at R0, 1 - (0.2/0.4)^(1/3); Eq. 17,
    # 0.2^2 (0.4^2 - 0.2^2) / (10 (0.4/sqrt(2 pi))^(2/3) 0.4^3); theta_c = 0.4/sqrt(2)
    pred = theory.predictions(Scene())
    assert pred["ring_spacing_at_R0"] == pytest.approx(0.2062994740159002, rel=1e-14)
    assert pred["critical_k_ev"] == pytest.approx(0.0048 / (10 * (0.4 / math.sqrt(2 * math.pi)) ** (2 / 3) * 0.064))
    assert pred["theta_c"] == pytest.approx(0.28284271247461906, rel=1e-14)
    assert pred["multiring_possible"] is True
    assert pred["innermost_ring_radius"] == pytest.approx(theory.g(Scene(), pred["theta_c"]))


@pytest.mark.parametrize("tolerance", [-1.0, 0.0, 1.0, math.nan, math.inf, True, "1e-3"])
def test_a_tolerance_outside_0_1_is_refused_by_name(tolerance):
    with pytest.raises(ValueError, match=r"tolerance=.*\(0, 1\)"):
        theory.check_tolerance(tolerance)


def test_the_simulated_critical_k_ev_search_is_bounded():
    from reduced import phase

    scene = Scene(alpha=float("inf"))
    with pytest.raises(ValueError, match=r"rtol=-1.0 .*\(0, 1\)"):
        phase.simulated_critical_k_ev(scene, rtol=-1.0)
    # a bracket narrower than the float spacing: the bisection stops at the spacing (it
    # looped for ever before); with a pinned line the boundary is Eq. 17's (module phase)
    found = phase.simulated_critical_k_ev(scene, rtol=1e-300)
    assert found == pytest.approx(theory.critical_k_ev(scene), rel=1e-6)  # measured: 1.8e-8
    assert found == pytest.approx(phase.simulated_critical_k_ev(scene, rtol=1e-12), rel=1e-11)
