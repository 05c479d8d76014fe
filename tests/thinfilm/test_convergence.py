"""Grid convergence of the solute and the deposit, and the run to the end of drying."""

from __future__ import annotations

import math

import numpy as np
import pytest

import reduced
import thinfilm

PINNED = reduced.Scene(k_ev=1e-3, alpha=math.inf, theta_r=0.0)


def solute_inside(ds, radii) -> np.ndarray:
    """Solute in the liquid inside each radius (initial mass) at the last sample of a pinned
    run (R = R0), summed over whole cells: the radii must be faces of the grid."""
    n = ds.sizes["cell"]
    height, concentration = ds["film_height"].values[-1], ds["concentration"].values[-1]
    mass = concentration * height * np.pi * np.diff(np.linspace(0.0, 1.0, n + 1) ** 2) / PINNED.volume_factor
    inside = np.concatenate([[0.0], np.cumsum(mass)])
    return np.array([inside[int(round(r * n))] for r in radii])


def pairwise_differences(values) -> np.ndarray:
    """|v(N) - v(2N)| for successive grids (rows)."""
    return np.abs(np.diff(np.asarray(values), axis=0))


@pytest.mark.slow
def test_solute_transport_converges_at_second_order():
    """The limited (van Leer) solute flux: the solute in the liquid inside r = 0.3, 0.5, 0.7
    of the pinned drop at V = 0.5, for N = 100, 200, 400, 800 (differences of successive
    grids; cut-off 2e-2, so that the tapered band spans cells on every grid, and rtol 1e-8).
    Measured: 3.4e-6, 8.9e-7, 2.3e-7 (r = 0.3) and 6.8e-6, 2.0e-6, 5.0e-7 (r = 0.7), fitted
    orders 1.95-1.97 and 1.88; first-order upwind transport halves its error with each
    doubling (measured against a finite-element solution). Runs about 15 s."""
    sizes = np.array([100, 200, 400, 800])
    radii = (0.3, 0.5, 0.7)
    values = []
    for n in sizes:
        ds = thinfilm.simulate(
            PINNED, n_cells=n, cutoff_height=2e-2, volume_end=0.5, rtol=1e-8, atol=1e-12, output_interval=0.1,
            progress=False,
        )  # fmt: skip
        values.append(solute_inside(ds, radii))
    differences = pairwise_differences(values)
    for k in range(len(radii)):
        order = -np.polyfit(np.log(sizes[:-1]), np.log(differences[:, k]), 1)[0]
        assert 1.7 < order < 2.4, (radii[k], differences[:, k])
    assert np.all(differences[-1] < 1e-6)


@pytest.fixture(scope="module")
def deposit_sequence():
    """The pinned drop (default cut-off 1e-3) to V = 0.1 on N = 200, 400, 800, 1600 cells:
    the deposited fraction at V = 0.25 and 0.1 of each."""
    volumes = (0.25, 0.1)
    rows = []
    for n in (200, 400, 800, 1600):
        ds = thinfilm.simulate(
            PINNED, n_cells=n, volume_end=0.1, rtol=1e-6, atol=1e-10, output_interval=0.01, progress=False
        )
        volume, deposited = ds["volume"].values, ds["deposited_fraction"].values
        rows.append([np.interp(-v, -volume, deposited) for v in volumes])
    return np.array(rows)


@pytest.mark.slow
def test_deposited_fraction_converges_with_the_grid(deposit_sequence):
    """The deposition rule (solute is left where it enters, or is overtaken by, film
    thinner than the cut-off) does not depend on the grid: the deposited fraction at
    V = 0.25 and 0.1 converges. Measured at rtol 1e-6: 0.262583, 0.263433, 0.263678,
    0.263713 at V = 0.25 and 0.504056, 0.504335, 0.504410, 0.504422 at V = 0.1 for
    N = 200, 400, 800, 1600, differences of successive grids 8.5e-4, 2.5e-4, 3.5e-5 and
    2.8e-4, 7.4e-5, 1.3e-5 (before a cell's dry share counted as deposited: 3.5e-4,
    1.1e-3, 6.1e-5 and 1.3e-3, 4.8e-4, 7.7e-5; a rule that takes a share of the flux at
    every face of the tapered band gives 0.144, 0.132, 0.170, 0.228 at V = 0.25: the finer
    the grid, the more faces). This drop is held (alpha = inf); with the default alpha = 100
    at theta_R = 0 (`test_orders`) the line creeps and V = 0.25 has 0.258740 at N = 400.
    The bound: the differences shrink at least 3 times from N = 200 to 1600. About 12 s."""
    differences = pairwise_differences(deposit_sequence)
    assert np.all(differences[-1] * 3.0 <= differences[0])
    assert np.all(differences[-1] < 2e-4)
    # and it is close to Eq. 11's (1 - sqrt(V))^2 of the reduced model: 0.25 and 0.468
    np.testing.assert_allclose(deposit_sequence[-1], [0.25, (1.0 - math.sqrt(0.1)) ** 2], rtol=0.1)


def test_the_run_goes_to_the_end_of_drying():
    """The default run ends when the film is nowhere thicker than two cut-off heights
    (V = 1e-5, R = 0.029): the line has left its last rings (7 at N = 100 and 200, the
    innermost at 0.0340 R0; reduced: 8, R_S = 0.0386), and the film still held 0.56 % of
    the solute, laid where it was (measured). At V = 0.01 the line is at R = 0.2, before
    the last two rings and R_S."""
    scene = reduced.Scene(k_ev=1e-3)
    ds = thinfilm.simulate(scene, n_cells=100, progress=False)
    assert "nowhere thicker than 2 cut-off heights" in ds.attrs["outcome_message"]
    assert float(ds["volume"][-1]) < 1e-4 and float(ds["contact_radius"][-1]) < 0.04
    assert 1.0 - float(ds["deposited_fraction"][-1]) < 1e-2
    rings = thinfilm.ring_table(ds)
    reference = reduced.ring_table(reduced.simulate(scene))
    assert int(rings["ring_count"]) >= int(reference["ring_count"]) - 1
    r_s, r_s_reduced = float(rings["innermost_ring_radius"]), float(reference["innermost_ring_radius"])
    assert abs(r_s / r_s_reduced - 1.0) < 0.2
    # the whole solute is on the substrate, on bins of equal width
    edges = np.linspace(0.0, 1.0, ds.sizes["bin"] + 1)
    total = np.sum(ds["deposit"].values * math.pi * np.diff(edges**2))
    assert abs(total - 1.0) < 1e-9


@pytest.mark.slow
@pytest.mark.parametrize("k_ev", [1e-5, 1.8e-5, 1e-3, 1e-1])
def test_solute_is_conserved_within_the_stated_bound(k_ev):
    # the README's bound: 1e-8 over k_ev in [1e-5, 1e-1] (measured at N = 200, theta_R = 0.2:
    # 3.7e-9 and 4.0e-9 pinned at k_ev = 1e-5 and 1.8e-5, 7e-11 at 1e-3, 6e-14 at 1e-1)
    ds = thinfilm.simulate(reduced.Scene(k_ev=k_ev, alpha=math.inf, theta_r=0.2), n_cells=200, progress=False)
    assert ds.attrs["outcome_name"] == "completed"
    assert ds.attrs["max_solute_error"] <= 1e-8
    assert ds.attrs["max_volume_error"] <= 1e-12
