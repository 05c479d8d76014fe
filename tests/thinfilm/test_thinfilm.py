"""Stick-slip runs of the thin film against the reduced model: ring radii, angle rules, speed."""

from __future__ import annotations

import math

import numpy as np
import pytest

import reduced
import thinfilm
from reduced.contract import Outcome

FAST = {"n_cells": 64, "rtol": 1e-5, "atol": 1e-9, "progress": False, "angle": "volume"}
PINNED = reduced.Scene(k_ev=1e-3, alpha=math.inf, theta_r=0.0)


def pinning_radii(ds, count):
    """The first `count` pinning radii (R0) of a run's ring table."""
    return thinfilm.ring_table(ds)["radius_pin"].values[:count]


def test_stick_slip_matches_reduced_with_the_volume_angle():
    """With the apparent angle theta_0 V / R^3 the line obeys the reduced model's ODE exactly;
    the film's ring radii differ from `reduced.simulate` only by the time integration
    (measured 2.3e-4 at rtol=1e-5), and switches come in pairs at equal times."""
    scene = reduced.Scene(k_ev=1e-3)
    ds = thinfilm.simulate(scene, **FAST)
    reference = pinning_radii(reduced.simulate(scene), 4)
    radii = pinning_radii(ds, 4)
    assert radii.size == 4
    assert np.max(np.abs(radii / reference - 1.0)) < 1e-3
    assert ds.attrs["max_volume_error"] < 1e-9 and ds.attrs["max_solute_error"] < 1e-9
    switch = np.flatnonzero(np.diff(ds["state"].values) != 0)
    assert np.all(ds["time"].values[switch] == ds["time"].values[switch + 1])
    rings = thinfilm.ring_table(ds)
    assert np.all(rings["solute_fraction"].values > 0)


@pytest.mark.parametrize("alpha", [100.0, math.inf])
def test_fit_angle_stick_slip_gives_clean_rings_near_reduced(alpha):
    """angle="fit": the line is driven by the parabola fitted to the interior, so the ring
    radii test the parabolic assumption instead of repeating the reduced model's ODE.

    The rising-angle stick branch of the switching rule reads the apparent angle: with
    the fitted angle there, this run unpins just after every pinning (rings 6e-5 R0
    apart). Reference:
    `reduced.simulate` of the same scene at k_ev = 1e-3. Measured first-four-ring
    differences 9.0e-3 (n_cells = 100) and 8.7e-3 (n_cells = 200) for alpha = 100, 9.2e-3
    for alpha = inf: converged to 3e-4, so the bound 1.5e-2 holds with margin, while the
    spurious rings missed it by 30 %.
    """
    scene = reduced.Scene(k_ev=1e-3, alpha=alpha)
    ds = thinfilm.simulate(scene, n_cells=100, angle="fit", progress=False)
    radii = pinning_radii(ds, 6)
    reference = pinning_radii(reduced.simulate(scene), 4)
    assert radii.size >= 4
    assert np.min(-np.diff(radii)) > 0.05  # no bursts of near-coincident rings
    assert np.max(np.abs(radii[:4] / reference - 1.0)) < 1.5e-2
    assert np.max(np.abs(radii[:4] / reference - 1.0)) > 1e-3  # not the reduced ODE itself
    assert ds.attrs["max_volume_error"] < 1e-9 and ds.attrs["max_solute_error"] < 1e-9


def test_fit_angle_agreement_improves_as_k_ev_shrinks():
    """The second ring of angle="fit" against reduced: 0.197 off at k_ev = 1e-2 (the film is
    far from a parabola), 3.3e-4 at 1e-3 (measured, n_cells = 100)."""
    error = []
    for k_ev in (1e-2, 1e-3):
        scene = reduced.Scene(k_ev=k_ev)
        ds = thinfilm.simulate(scene, n_cells=100, angle="fit", progress=False)
        radii = pinning_radii(ds, 2)
        reference = pinning_radii(reduced.simulate(scene), 2)
        error.append(abs(radii[1] / reference[1] - 1.0))
    assert error[0] > 0.1
    assert error[1] < 2e-3
    assert error[1] < error[0] / 50


@pytest.mark.filterwarnings("ignore::reduced.theory.CreepWarning")  # alpha = 100 creeps at k_ev = 1e-4
@pytest.mark.parametrize("alpha", [100.0, math.inf])
def test_fit_angle_rings_within_two_percent_at_small_k_ev(alpha):
    """Issue check: at k_ev = 1e-4 the first four ring radii of angle="fit" agree with
    `reduced.simulate` within 2 %. Measured 9.6e-3 (alpha = 100; 9.6e-3 at n_cells = 200
    too) and 8.6e-3 (alpha = inf). Without the pin margin the first slip re-pinned 3e-3 R0
    inside the ring it had left (a 27 % miss on ring two)."""
    scene = reduced.Scene(k_ev=1e-4, alpha=alpha)
    ds = thinfilm.simulate(scene, n_cells=100, progress=False)
    radii = pinning_radii(ds, 4)
    reference = pinning_radii(reduced.simulate(scene), 4)
    assert radii.size == 4
    assert np.max(np.abs(radii / reference - 1.0)) < 0.02


def test_late_depinning_into_a_thin_film_completes():
    """theta_R = 0.08, k_ev = 1e-3 (a scene of the paper's Fig. 3): the line depins when the
    drop is thin (V ~ 0.17) and recedes fast over a film of h ~ 1e-4. The grid-motion
    flux, limited to twice its donor cell's height, keeps the cells positive; unlimited,
    the cell next to the line emptied and the run failed at t = 0.84. With the apparent
    angle the second ring agrees with reduced (0.42149 both, measured)."""
    scene = reduced.Scene(k_ev=1e-3, theta_r=0.08)
    ds = thinfilm.simulate(scene, n_cells=100, angle="volume", progress=False)
    assert Outcome(ds.attrs["outcome"]) is Outcome.COMPLETED
    radii = pinning_radii(ds, 2)
    reference = pinning_radii(reduced.simulate(scene), 2)
    assert radii.size == 2 and abs(radii[1] / reference[1] - 1.0) < 1e-3
    assert ds.attrs["max_volume_error"] < 1e-9 and ds.attrs["max_solute_error"] < 1e-9


@pytest.mark.filterwarnings("ignore::reduced.theory.CreepWarning")  # alpha = 100 creeps at k_ev = 1e-4
@pytest.mark.parametrize("k_ev", [1e-4, 1e-3])
def test_local_angle_rings_near_reduced(k_ev):
    """angle="local" (slope at the line): first four rings against reduced, measured
    9.1e-3 (k_ev = 1e-4) and 1.02e-2 (1e-3) at n_cells = 100; the angle is grid dependent,
    so the bound is 2 %. Its switching rate is the step's secant: with
    grad theta . f the line never re-pinned after the first ring."""
    scene = reduced.Scene(k_ev=k_ev)
    ds = thinfilm.simulate(scene, n_cells=100, angle="local", progress=False)
    radii = pinning_radii(ds, 4)
    reference = pinning_radii(reduced.simulate(scene), 4)
    assert radii.size == 4
    assert np.max(np.abs(radii / reference - 1.0)) < 0.02
    assert np.min(-np.diff(radii)) > 0.05


@pytest.mark.slow
def test_ring_radii_converge_with_the_grid():
    """Pinning radii of rings 2 and 3 (angle="fit", k_ev = 1e-3, cut-off 2e-2; ROS34PW2 at
    rtol 1e-9, whose time error is below 1e-6) against N = 400: errors 3.4e-5, 1.7e-5,
    6.2e-6 (ring 2) and 5.3e-5, 2.8e-5, 1.0e-5 (ring 3) at N = 50, 100, 200 (measured;
    ROS2 at rtol 1e-7 gave 3.7e-5, 1.6e-5, 8.8e-6 and 5.4e-5, 2.7e-5, 1.3e-5 in three times
    the CPU), fitted orders 1.23, 1.20. About 10 s."""
    scene = reduced.Scene(k_ev=1e-3)
    numerics = dict(cutoff_height=2e-2, rtol=1e-9, atol=1e-12, volume_end=0.05, progress=False, method="ros34pw2")
    reference = pinning_radii(thinfilm.simulate(scene, n_cells=400, **numerics), 3)
    sizes = np.array([50, 100, 200])
    errors = np.array(
        [np.abs(pinning_radii(thinfilm.simulate(scene, n_cells=n, **numerics), 3) - reference)[1:] for n in sizes]
    )
    for ring in range(2):
        order = -np.polyfit(np.log(sizes), np.log(errors[:, ring]), 1)[0]
        assert 0.7 < order < 2.5
    assert np.max(errors[-1]) < 3e-5


@pytest.mark.slow
def test_speed_targets():
    """Speed targets: the pinned drop at n_cells = 200 to its end of drying within 1 s
    (measured 0.39 s, `comparisons.scripts.benchmark_thinfilm`), and the default
    stick-slip scene at n_cells = 200 to V = 1e-3 through at least five rings within 10 s
    (measured 1.5 s, six rings, angle="fit"). The bounds carry 50 % for a loaded machine."""
    import time

    thinfilm.simulate(PINNED, n_cells=32, volume_end=0.5, progress=False)  # compiled kernels
    start = time.perf_counter()
    thinfilm.simulate(PINNED, n_cells=200, progress=False)
    pinned = time.perf_counter() - start
    start = time.perf_counter()
    ds = thinfilm.simulate(reduced.Scene(), n_cells=200, volume_end=1e-3, progress=False)
    stick_slip = time.perf_counter() - start
    assert int(thinfilm.ring_table(ds)["ring_count"]) >= 5
    assert pinned < 1.5
    assert stick_slip < 10.0
