"""Code verification of the finite-element pinned film (`comparisons.fem`), and the thin
film against it (`comparisons.thinfilm_methods.film_against_fem`).

References: the manufactured film (an analytic solution with its source term) for the FE
code's orders; the FE solution, whose own error is measured by refinement, for the film.
The numbers quoted were measured on the shared 2-core machine (CPU seconds).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from comparisons import fem, thinfilm_methods

MANUFACTURED = fem.manufactured_film(k_ev=0.1, cutoff=0.02)
T_END = 0.2


def _manufactured_error(n_elements, rtol=1e-8, fixed_step=None):
    system = MANUFACTURED.system(n_elements)
    y0 = system.consistent_state(MANUFACTURED.height(system.nodes, 0.0))
    out, _ = fem.integrate(system, y0, [T_END], rtol, rtol / 100, fixed_step=fixed_step)
    return system, out[-1]


def test_the_manufactured_film_converges_at_third_order_in_space():
    """P2 elements: the L2 error of h (weight r) at t = 0.2 falls as n^-3 (formal order 3;
    measured at rtol 1e-8: 1.70e-5, 2.17e-6, 2.72e-7 for 8, 16, 32 elements, orders 2.97,
    2.99; to t = 0.5 at rtol 1e-11 the sequence 4 .. 64 gives 3.6, 2.99, 2.99, 3.00); a P1
    discretisation or a wrong boundary term would give 2 or less. ~3 s."""
    errors = [MANUFACTURED.l2_error(*_manufactured_error(n), T_END) for n in (8, 16, 32)]
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all((orders > 2.8) & (orders < 3.3)), (errors, orders)
    assert errors[-1] < 3e-7


def test_the_manufactured_film_converges_at_third_order_in_time():
    """Kvaerno's ESDIRK3(2) with fixed steps T/5, T/10, T/20, T/40 on 8 elements: the
    differences of successive step sizes (L2 of h) fall at order 3 (measured 3.30e-7,
    4.08e-8, 5.04e-9: 3.02, 3.02; to t = 0.5 on 16 elements against rtol 1e-12: 2.97 - 2.98);
    an order-2 tableau gives 2. ~1 s."""
    system = MANUFACTURED.system(8)
    levels = [_manufactured_error(8, fixed_step=T_END / n)[1] for n in (5, 10, 20, 40)]

    def distance(y, z):
        d = (system.nodal_height(y) - system.nodal_height(z))[system.connectivity] @ system.phi.T
        return float(np.sqrt(np.sum(system.weight * d**2)))

    differences = np.array([distance(y, z) for y, z in zip(levels[:-1], levels[1:])])
    orders = np.log2(differences[:-1] / differences[1:])
    assert np.all((orders > 2.7) & (orders < 3.3)), (differences, orders)


def test_the_esdirk_tableau_has_order_three_and_is_l_stable():
    """The order conditions of order 3 hold to round-off, and R(z) -> 0 as z -> -inf."""
    a, c = fem.ESDIRK_A, fem.ESDIRK_C
    b = a[-1]
    assert b.sum() == pytest.approx(1.0, abs=1e-14)
    assert b @ c == pytest.approx(0.5, abs=1e-14)
    assert b @ c**2 == pytest.approx(1.0 / 3.0, abs=1e-14)
    assert b @ a @ c == pytest.approx(1.0 / 6.0, abs=1e-14)
    z = -1e8
    stability = 1.0 + z * b @ np.linalg.solve(np.eye(4) - z * a, np.ones(4))
    assert abs(stability) < 1e-6


def test_the_film_agrees_with_the_finite_elements_at_second_order():
    """The pinned drop at V = 0.5: the film's cell means against the FE's on the same cells
    (FE: 40 elements, rtol 1e-7, whose own error is ~1e-8, below the film's by 500;
    measured against 400 elements at rtol 1e-9 it moves the difference by < 1 %).
    Measured: max |h_film - h_fem| 2.46e-5 (N = 50), 5.33e-6 (N = 100; 5.34e-6 at rtol
    1e-7), order 2.2; the film's own estimate at N = 100 (6.4e-6) bounds it. A 10 % error
    in k_ev moves the FE profile by 6.0e-5, in the cut-off by a factor 2 by 2.2e-5. ~2 s."""
    reference = fem.pinned_drop(40, 1e-7, volumes=(0.5,))
    ds = thinfilm_methods.film_against_fem(n_cells=(50, 100), film_rtol=1e-6, reference=reference, volumes=(0.5,))
    difference = ds.max_difference.values[:, 0]
    assert difference[1] < 7e-6
    assert 1.7 < float(ds.observed_order.values[0, 0]) < 2.7
    assert difference[1] <= ds.film_estimate.values[1, 0] * 1.5
    # the FE's own volume error, fourth order in the elements (measured 9.7e-8 at 40, 3.8e-9 at 100)
    assert abs(reference.liquid_volume[0] - 0.5) < 2e-7


def test_bad_input_names_the_parameter():
    with pytest.raises(ValueError, match="n_elements=1"):
        fem.pinned_drop(1)
    with pytest.raises(ValueError, match="rtol=0"):
        fem.pinned_drop(10, rtol=0)
    with pytest.raises(ValueError, match="volumes=1.5"):
        fem.pinned_drop(10, volumes=(0.5, 1.5))
    with pytest.raises(ValueError, match="scene="):
        fem.pinned_drop(10, scene="pinned")


def test_a_failed_integration_says_when_and_where():
    """A run that cannot end within max_steps raises FEMError with the time and the state
    reached (the L-stable method with a fresh Jacobian takes even one step of 0.5 on this
    film, so a step-size failure is not what is provoked here)."""
    system = MANUFACTURED.system(8)
    y0 = system.consistent_state(MANUFACTURED.height(system.nodes, 0.0))
    with pytest.raises(fem.FEMError, match="max_steps=3") as failure:
        fem.integrate(system, y0, [0.5], 1e-8, 1e-10, max_steps=3)
    assert 0.0 < failure.value.time < 0.5
    assert failure.value.state.shape == y0.shape


@pytest.mark.slow
def test_the_fe_pinned_drop_converges_monotonically_in_space_and_time():
    """Solution verification of the FE reference itself, h at V = 0.25 (max over 4001
    points): 50, 100, 200 elements at rtol 1e-9, differences 5.6e-7, 6.7e-8, order 3.07
    (P2: 3; on to 800 elements 3.13, 3.04, `fem.refinement`); rtol 1e-6 .. 1e-9 at 50
    elements, differences 1.30e-8, 1.27e-9, 1.18e-10, orders 1.01, 1.03 per decade (the error control
    keeps the global error proportional to rtol; at 200 elements 1.01, 1.04). Richardson's
    estimate of the FE's error at (400, 1e-9): ~1e-9. ~25 s."""
    r = np.linspace(0.0, 1.0, 4001)
    space = [fem.pinned_drop(n, 1e-9, volumes=(0.25,)).height(r) for n in (50, 100, 200)]
    d = np.max(np.abs(np.diff(space, axis=0)), axis=1)
    orders = np.log2(d[:-1] / d[1:])
    assert np.all(np.diff(d) < 0) and np.all((orders > 2.7) & (orders < 3.5)), (d, orders)
    time_levels = [fem.pinned_drop(50, rtol, volumes=(0.25,)).height(r) for rtol in (1e-6, 1e-7, 1e-8, 1e-9)]
    d = np.max(np.abs(np.diff(time_levels, axis=0)), axis=1)
    orders = np.log10(d[:-1] / d[1:])
    assert np.all(np.diff(d) < 0) and np.all((orders > 0.7) & (orders < 1.4)), (d, orders)


@pytest.mark.slow
def test_the_film_converges_to_the_finite_elements_at_second_order():
    """The film (rtol 1e-7) against the FE reference (400 elements, rtol 1e-9, error ~1e-9)
    at V = 0.75, 0.5, 0.25 for N = 100 .. 800: max |h_film - h_fem| at V = 0.25 1.10e-4,
    2.90e-5, 7.13e-6, 1.74e-6 (N = 1600: 4.0e-7), orders 1.93, 2.02, 2.03 (formal 2); the
    film's own estimate (its refinement) within a factor 2 of the difference at every
    level (measured 0.68 .. 1.12; at N = 1600: 2.7e-8, 4.0e-8, 4.0e-7 against estimates
    2.8e-8, 4.0e-8, 4.5e-7). The film's fitted angle minus the FE's converges at second
    order too: at V = 0.25 -6.4e-5, -1.5e-5, -3.6e-6 for N = 200, 400, 800 (ratios 3.5 ..
    5.1 over the three volumes). ~25 s."""
    ds = thinfilm_methods.film_against_fem(n_cells=(100, 200, 400, 800))
    difference = ds.max_difference.values
    assert np.all(np.diff(difference, axis=0) < 0)
    orders = ds.observed_order.values
    assert np.all((orders[1:] > 1.7) & (orders[1:] < 2.4)), orders
    assert difference[-1, -1] < 2.5e-6
    ratio = ds.film_estimate.values[1:] / difference[1:]
    assert np.all((ratio > 0.6) & (ratio < 1.6)), ratio
    angle = np.abs(ds.angle_difference.values[1:])
    assert np.all((angle[:-1] / angle[1:] > 3.0) & (angle[:-1] / angle[1:] < 6.0)), angle
    assert np.all(angle[-1] < 5e-6), angle
    assert math.isfinite(ds.attrs["fem_cpu_time"])
