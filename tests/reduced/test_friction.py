"""Friction laws as plug-ins: a law defined here runs in the kernel without a change to its state machine."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import reduced
from comparisons.scipy_baseline import solve_ivp_rings
from reduced.contract import STATE_CONSTANT, STATE_SLIP, STATE_STICK, FrictionLaw, friction_law, friction_laws


class HalvedConstantFriction(FrictionLaw, name="test-halved-constant"):
    """k_cl = alpha / 2 at all times: a constant-friction law the package does not have."""

    description = "k_cl = alpha / 2 at all times"

    def k_cl(self, state, alpha):
        return 0.5 * alpha


class DraggedSlipFriction(FrictionLaw, name="test-dragged-slip"):
    """Eq. 10's stick-slip rule with a slipping line that feels friction too: k_cl = alpha in stick, 1 in slip."""

    description = "k_cl = alpha in stick, 1 in slip"
    pinnable = True
    sticks = True

    def switches(self, alpha):
        return alpha > 0.0

    def k_cl(self, state, alpha):
        return 1.0 if state == STATE_SLIP else alpha


def _eq9_in_time(scene, k_cl, t_end):
    """(V, R)(t) of Eqs. 3 and 9 at constant friction k_cl, dV/dt = -R: scipy's Radau at rtol 1e-12 (the reference)."""
    a = scene.capillary_speed

    def rhs(t, y):
        v, r = y
        theta = scene.theta_0 * v / r**3
        return [-r, (-(r**2) / (4.0 * v) + a * theta * (theta**2 - scene.theta_e**2)) / (1.0 + k_cl)]

    return solve_ivp(rhs, (0.0, t_end), [1.0, 1.0], method="Radau", rtol=1e-12, atol=1e-14, dense_output=True).sol


def test_the_registered_laws_are_found_by_name_and_validate_their_parameter():
    assert {"two-state", "constant", "test-halved-constant"} <= set(friction_laws())
    assert friction_law("two-state").k_cl(STATE_STICK, 7.0) == 7.0
    assert friction_law("two-state").k_cl(STATE_SLIP, 7.0) == 0.0
    assert friction_law("constant").weights(3.0) == (0.25, 0.25, 0.25)
    with pytest.raises(ValueError, match="friction='sticky' must be one of"):
        reduced.Scene(friction="sticky")
    with pytest.raises(ValueError, match="alpha=inf"):  # a constant law cannot pin the line
        reduced.Scene(friction="test-halved-constant", alpha=math.inf)
    assert reduced.Scene(friction="test-dragged-slip", alpha=math.inf).friction_law.weights(math.inf) == (0.5, 0.0, 0.0)


def test_a_new_constant_law_runs_in_the_kernel_and_matches_eq_9():
    scene = reduced.Scene(friction="test-halved-constant", alpha=6.0, k_ev=1e-2)
    ds = reduced.simulate(scene)
    assert ds.attrs["scene_friction"] == "test-halved-constant"
    assert set(np.unique(ds["state"].values)) == {STATE_CONSTANT}
    # the same weights as the package's constant law at alpha = 3: the same run, to the bit
    same = reduced.simulate(reduced.Scene(friction="constant", alpha=3.0, k_ev=1e-2))
    np.testing.assert_array_equal(ds["contact_radius"].values, same["contact_radius"].values)
    # and Eq. 9 at k_cl = 3 integrated in time by scipy
    t = ds["time"].values
    inside = t < 0.9
    reference = _eq9_in_time(scene, 3.0, 0.9)(t[inside])[1]
    assert np.max(np.abs(ds["contact_radius"].values[inside] / reference - 1.0)) < 1e-8
    # a wrong weight (alpha itself, not alpha / 2) is far off
    wrong = _eq9_in_time(scene, 6.0, 0.9)(t[inside])[1]
    assert np.max(np.abs(ds["contact_radius"].values[inside] / wrong - 1.0)) > 1e-3


def test_a_new_two_state_law_switches_with_its_own_slip_friction():
    # with slip drag, 3 d ln R / d ln V = 3 w (1/4 + B X) reaches 1 (the angle's turn, where the
    # line pins again) only at a larger B X: the line slides further in before it pins
    dragged = reduced.Scene(friction="test-dragged-slip", alpha=math.inf, theta_r=0.2, k_ev=1e-3)
    paper = dragged.replace(friction="two-state")
    rings_dragged = reduced.ring_table(reduced.simulate(dragged))
    rings_paper = reduced.ring_table(reduced.simulate(paper))
    assert int(rings_dragged.ring_count) > 1 and int(rings_paper.ring_count) > 1
    assert float(rings_dragged.radius_pin[1]) < float(rings_paper.radius_pin[1]) - 0.02
    # against scipy's LSODA with events on the same law (an independent integrator and event handling)
    reference = solve_ivp_rings(dragged, rtol=1e-11, atol=1e-13)
    assert reference["status"] == "completed"
    ours = rings_dragged.radius_pin.values[: min(5, reference["radius_pin"].size)]
    np.testing.assert_allclose(ours, reference["radius_pin"][: ours.size], rtol=1e-6)
