"""The closed-form deposit (Eqs. 11-13) against direct particle tracking; mass conservation."""

import math

import numpy as np
import pytest

from reduced import Scene, cumulative_deposit, deposit_profile, ring_table, simulate, track_particles


@pytest.mark.parametrize(
    "scene",
    [Scene(), Scene(alpha=math.inf, theta_r=0.3, k_ev=0.01), Scene(theta_r=0.4)],
    ids=["default", "pinned", "mountain"],
)
def test_closed_form_agrees_with_particle_tracking(scene):
    ds = simulate(scene)
    n = 20_000
    deposit_radius, mass = track_particles(ds, n_particles=n)
    assert mass.sum() == pytest.approx(1.0, abs=1e-14)
    # compare the cumulative deposit F(r); tracking stops at V = 1e-9, whose radius bounds r
    r_min = float(
        np.exp(np.interp(np.log(1e-9), np.log(ds.volume.values[::-1]), np.log(ds.contact_radius.values[::-1])))
    )
    radii = np.linspace(max(r_min, 0.02) * 1.01, 1.0, 400)
    tracked = np.array([mass[deposit_radius <= r].sum() for r in radii])
    closed = cumulative_deposit(ds, radii)
    # agreement to within about one particle's mass (the tracking's own resolution)
    assert np.max(np.abs(tracked - closed)) < 1.5 * mass.max()
    assert mass.max() < 2.5e-4


def test_a_wrong_flow_law_would_fail_the_tracking_check():
    # sanity of the check itself: displacing the closed form by one tracking resolution
    # (shifting radii by 1 %) is detected
    ds = simulate(Scene())
    deposit_radius, mass = track_particles(ds, n_particles=20_000)
    radii = np.linspace(0.05, 0.99, 300)
    tracked = np.array([mass[deposit_radius <= r].sum() for r in radii])
    shifted = cumulative_deposit(ds, radii * 1.01)
    assert np.max(np.abs(tracked - shifted)) > 10 * mass.max()


@pytest.mark.parametrize("alpha", [100.0, math.inf])
def test_mass_is_conserved(alpha):
    ds = simulate(Scene(alpha=alpha))
    edges = np.linspace(0.0, 1.0, 1001)
    mu = deposit_profile(ds, edges)
    total = float((mu * np.pi * (mu.r_edge_high**2 - mu.r_edge_low**2)).sum())
    assert total == pytest.approx(1.0, abs=1e-10)
    assert np.all(mu.values >= 0)
    # the deposit inside the final wetted disc is the undeposited remainder, 1e-12
    assert cumulative_deposit(ds, [0.0])[0] == 0.0
    assert cumulative_deposit(ds, [1.0])[0] == pytest.approx(1.0, abs=1e-15)


def test_ring_masses_match_the_cumulative_deposit():
    # with a pinned line a ring is a jump of F(r) equal to the stick phase's solute fraction
    ds = simulate(Scene(alpha=math.inf))
    rings = ring_table(ds)
    for r, fraction in zip(rings.radius_pin.values[:5], rings.solute_fraction.values[:5]):
        jump = cumulative_deposit(ds, [r * (1 + 1e-12)])[0] - cumulative_deposit(ds, [r * (1 - 1e-12)])[0]
        assert jump == pytest.approx(fraction, rel=1e-8)


def test_coffee_ring_puts_everything_at_the_edge():
    ds = simulate(Scene(theta_r=0.0, alpha=math.inf))
    edges = np.array([0.0, 0.5, 0.999, 1.0])
    mu = deposit_profile(ds, edges)
    ring_area = math.pi * (1.0 - 0.999**2)
    assert float(mu[-1]) * ring_area == pytest.approx(1.0, abs=1e-11)
    assert float(mu[0]) < 1e-11


def test_profile_is_converged_in_the_tolerances():
    # the interpolated deposit at default settings against a tight run
    scene = Scene()
    radii = np.linspace(0.05, 1.0, 500)
    loose = cumulative_deposit(simulate(scene), radii)
    tight = cumulative_deposit(simulate(scene, rtol=1e-13, atol=1e-15, max_step=0.05), radii)
    # largest where a creeping stick phase makes ln R(ln V) flat and its inverse sensitive
    assert np.max(np.abs(loose - tight)) < 3e-7


def test_bad_edges():
    ds = simulate()
    with pytest.raises(ValueError, match="increase"):
        deposit_profile(ds, [0.0, 0.5, 0.4])
    with pytest.raises(ValueError, match=r"of 2 to 1e\+07 radii"):
        deposit_profile(ds, [0.5])
    with pytest.raises(ValueError, match="radii"):
        cumulative_deposit(ds, [-1.0])
