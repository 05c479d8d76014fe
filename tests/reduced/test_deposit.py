"""The closed-form deposit (Eqs. 11-13) against direct particle tracking; mass conservation."""

import math
import warnings

import numpy as np
import pytest
import xarray as xr

from reduced import (
    Scene,
    cumulative_deposit,
    deposit_profile,
    ring_table,
    simulate,
    theory,
    track_particles,
)
from reduced.contract import profile as profile_module
from reduced.contract import profile_from_cumulative
from reduced.kernel import _inversion
from reduced.simulate import sample_table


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


INVERSION_SCENES = {
    "default": Scene(),
    "pinned": Scene(alpha=math.inf),
    "creeping": Scene(k_ev=1e-4),
    "small k_ev": Scene(theta_r=0.3, k_ev=1e-5),
    "constant friction": Scene(friction="constant", alpha=3.0),
    "mountain": Scene(theta_r=0.4),
    "no stick friction": Scene(alpha=0.0),
    "coffee ring": Scene(theta_r=0.0, alpha=math.inf),
}


@pytest.mark.parametrize("scene", INVERSION_SCENES.values(), ids=INVERSION_SCENES.keys())
def test_the_batched_inversion_agrees_with_the_plain_one(scene):
    # the plain bracketed Newton iteration per radius (the earlier implementation) is the
    # reference; the batched one converges to the same root to round-off
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", theory.CreepWarning)
        ds = simulate(scene)
    table = sample_table(ds)
    rng = np.random.default_rng(7)
    sample_radii = np.exp(table[:, 1])
    queries = {
        "profile edges": np.linspace(0.0, 1.0, 1001),
        "unsorted": rng.uniform(0.0, 1.2, 700),
        "geometric": np.geomspace(1e-9, 1.0, 2000),
        "the samples' radii": np.concatenate([sample_radii, np.nextafter(sample_radii, 0.0)]),
        "decreasing": np.linspace(1.0, 0.0, 301),
    }
    for name, radii in queries.items():
        reference = _inversion.fraction_inside_reference(table, radii)
        fast = _inversion.fraction_inside(table, radii)
        assert np.max(np.abs(fast - reference)) <= 1e-13, name
        assert np.max(np.abs(cumulative_deposit(ds, radii) - reference)) <= 1e-13, name
    # the tolerance is far below what an inversion off by 1e-9 in the radius would give
    radii = np.linspace(0.3, 0.9, 50)
    shifted = _inversion.fraction_inside_reference(table, radii * (1 + 1e-9))
    if ds.sizes["t"] > 2:
        assert np.max(np.abs(shifted - _inversion.fraction_inside_reference(table, radii))) > 1e-11


def test_the_profile_is_the_plain_inversions_profile():
    ds = simulate(Scene(theta_r=0.3))
    edges = np.linspace(0.0, 1.0, 1001)
    reference = _inversion.fraction_inside_reference(sample_table(ds), edges)
    mu = deposit_profile(ds, edges)
    expected = np.diff(reference) / (np.pi * np.diff(edges**2))
    # F agrees to 1e-15; the annulus mean divides that by areas down to 3e-6
    np.testing.assert_allclose(mu.values, expected, rtol=1e-10, atol=1e-9)
    np.testing.assert_array_equal(mu.r_edge_low.values, edges[:-1])


@pytest.mark.parametrize("scene", INVERSION_SCENES.values(), ids=INVERSION_SCENES.keys())
def test_the_one_pass_profile_is_the_cumulative_profile(scene):
    # deposit_profile computes F and the annulus means in one compiled pass; the contract's
    # profile_from_cumulative over the same F is its definition, to the bit
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", theory.CreepWarning)
        ds = simulate(scene)
    rng = np.random.default_rng(5)
    edge_sets = [
        np.linspace(0.0, 1.0, 1001),
        np.linspace(0.0, 1.0, 2),
        np.geomspace(1e-9, 1.0, 500),
        np.sort(rng.uniform(0.0, 1.3, 300)),
        np.linspace(0.2, 2.0, 77),
        [0.0, 0.5, 1.0],
    ]
    for edges in edge_sets:
        profile = deposit_profile(ds, edges)
        reference = profile_from_cumulative(lambda radii: cumulative_deposit(ds, radii), edges)
        xr.testing.assert_identical(profile, reference)
        np.testing.assert_array_equal(profile.values, reference.values)
        assert profile.dtype == reference.dtype == np.float64


def test_the_edge_check_is_the_definition():
    # the one-pass check of increasing edges within [0, MAX_RADIUS] against its definition
    rng = np.random.default_rng(9)
    for trial in range(500):
        edges = np.cumsum(rng.uniform(-0.1, 1.0, int(rng.integers(2, 30)))) * rng.choice([1e-3, 1.0, 1e6])
        if trial % 5 == 0:
            edges[rng.integers(edges.size)] = rng.choice([np.nan, np.inf, -np.inf, -0.0])
        if trial % 11 == 0:
            edges[-1] = edges[-2]
        expected = bool(np.all(np.diff(edges) > 0) and edges[0] >= 0 and edges[-1] <= profile_module.MAX_RADIUS)
        assert profile_module._plain_edges(edges, profile_module.MAX_RADIUS) == expected, edges
