"""The analytic results (Eqs. 15, 17, 19-21) as functions, checked against each other."""

import math

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from reduced import Scene, theory


def test_eq_15_limits():
    # Delta L = R0 for theta_R = 0 (coffee ring), 0 for theta_R = theta_e (mountain)
    assert theory.ring_spacing(Scene(theta_r=0.0), 1.0) == 1.0
    assert theory.ring_spacing(Scene(theta_r=0.4), 1.0) == 0.0
    assert theory.ring_spacing(Scene(theta_r=0.05), 0.5) == pytest.approx(0.5 * (1 - 0.125 ** (1 / 3)))


def test_theta_c_minimises_g():
    scene = Scene(k_ev=1e-3)
    best = minimize_scalar(lambda th: float(theory.g(scene, th)), bounds=(0.01, 0.39), method="bounded",
                           options={"xatol": 1e-10})
    assert best.x == pytest.approx(theory.theta_c(scene), rel=1e-5)


def test_eq_21_is_g_at_theta_c():
    scene = Scene(theta_r=0.1, k_ev=1e-3)
    assert theory.innermost_ring_radius(scene) == pytest.approx(float(theory.g(scene, scene.theta_c)), rel=1e-13)


def test_eq_20_is_g_at_theta_r():
    scene = Scene(theta_r=0.3, k_ev=1e-2)
    assert theory.innermost_ring_radius(scene) == pytest.approx(float(theory.g(scene, 0.3)), rel=1e-13)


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


def test_predictions_names():
    pred = theory.predictions(Scene())
    assert set(pred) >= {"critical_k_ev", "innermost_ring_radius", "ring_spacing_at_R0", "theta_c"}
