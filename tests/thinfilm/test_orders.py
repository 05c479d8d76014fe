"""Solution verification of the film: a clean discretisation, and monotone observed orders.

References: the film's own refinement (differences of successive levels, Richardson);
no external solution. The cost of the slow ones is stated in each.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import reduced
import thinfilm
from thinfilm.convergence import estimate

PINNED = reduced.Scene(k_ev=1e-3, theta_r=0.0)
FIG2 = reduced.Scene(theta_r=0.2, k_ev=1e-3)  # the paper's Fig. 2 stick-slip scene


def grid_scale_oscillation(height: np.ndarray) -> float:
    """Largest fourth difference of h over the inner fifth of the drop, relative to max h:
    a smooth profile's is O(dxi^4) (~1e-14 at n_cells = 1600), a sign-alternating
    oscillation of amplitude a gives 16 a."""
    n = height.size
    return float(np.max(np.abs(np.diff(height[: n // 5], 4))) / np.max(height))


@pytest.mark.parametrize("n_cells", [400, 1600])
def test_pinned_drop_is_clean_conserved_and_rarely_rejects(n_cells):
    """Pinned drop (k_ev = 1e-3) to V = 0.75 (an output interpolated inside a step):
    no grid-scale oscillation (fourth difference below 1e-10 of the height; the cubic
    Hermite interpolant gave 1.7e-7 at n_cells = 1600), liquid and solute conserved to
    1e-12 relative (measured 2e-16 .. 7e-16; 1.6e-9 and 5e-8 solute drift before the
    solves gave the sums back), at most 20 % of the steps rejected."""
    ds = thinfilm.simulate(PINNED, n_cells=n_cells, volume_end=0.75, progress=False)
    assert grid_scale_oscillation(ds["film_height"].values[-1]) < 1e-10
    assert ds.attrs["max_volume_error"] < 1e-12
    assert ds.attrs["max_solute_error"] < 1e-12
    assert ds.attrs["rejected_steps"] <= 0.2 * ds.attrs["steps"]


@pytest.mark.slow
def test_fig2_scene_dries_to_the_end_on_a_fine_grid():
    """The Fig. 2 scene at n_cells = 1600 (rtol 1e-5) to the end of drying: completed,
    conserved to 1e-12, at most 20 % of the steps rejected (measured 8,306 steps, 219
    rejected, 7.5 s). Late in drying (V = 1.7e-5) a step left the domain with an error of
    0.81 of the tolerance, and the controller tried it again at the same size without end
    (`test_a_step_that_leaves_the_domain_is_retried_shorter`)."""
    ds = thinfilm.simulate(FIG2, n_cells=1600, progress=False)
    assert ds.attrs["outcome"] == 0, ds.attrs["outcome_message"]
    assert ds.attrs["max_volume_error"] < 1e-12 and ds.attrs["max_solute_error"] < 1e-12
    assert ds.attrs["rejected_steps"] <= 0.2 * ds.attrs["steps"]


def test_the_end_of_drying_lays_every_bit_of_solute():
    """To the end of drying the deposit F(r) reaches 1 at r = R0 to round-off (measured
    1e-15 for the pinned drop at n_cells = 200)."""
    ds = thinfilm.simulate(PINNED, n_cells=100, progress=False)
    assert abs(1.0 - thinfilm.cumulative_deposit(ds, [1.0])[0]) < 1e-12


def at_volumes(ds, name, volumes) -> np.ndarray:
    """The film's `name` (a series in time) at the given volumes, interpolated in V between outputs."""
    order = np.argsort(ds["volume"].values)
    return np.interp(volumes, ds["volume"].values[order], ds[name].values[order])


def angle_at(ds, volumes) -> np.ndarray:
    """The film's contact angle at the given volumes."""
    return at_volumes(ds, "contact_angle", volumes)


def observed(values, ratio):
    """Differences of successive levels and the observed orders between them."""
    differences = np.diff(np.asarray(values, dtype=float), axis=0)
    orders = np.log(np.abs(differences[:-1] / differences[1:])) / math.log(ratio)
    return differences, orders


@pytest.mark.slow
def test_fig2_rings_converge_in_rtol_at_first_order():
    """Rings 2-4 of the Fig. 2 scene at n_cells = 200 for rtol = 1e-5, 1e-6, 1e-7: monotone,
    observed order in rtol 0.6..1.6 per decade (the integrator's error control keeps the
    global error proportional to rtol). Measured ring 2: 0.714193, 0.714271, 0.714280
    (orders 0.96, 0.95, 0.94 for rings 2-4); before the slip phase's end was read off the
    angle's step-end values: 0.714913, 0.713965, 0.714286, no order. The deposit too: the
    deposited fraction at V = 0.5, 0.25, 0.1 and F(0.5), F(0.9) at V = 0.01 (deposit and
    liquid) converge monotonically at orders 0.6..1.6 (measured 0.91, 1.09, 0.93, 0.88,
    0.98; last differences -2.9e-7, -2.8e-7, -1.7e-7, +1.0e-7, +1.8e-7); from rtol 1e-4
    the deposited fraction at V = 0.1 and F(0.5) turn once, at 2e-6 and 9e-6. About 15 s."""
    rings, angles, deposits = [], [], []
    for rtol in (1e-5, 1e-6, 1e-7):
        # to V = 0.01, past ring 4 (the same rings to the bit as a run to the end, in 2/3 of the time)
        ds = thinfilm.simulate(FIG2, n_cells=200, rtol=rtol, volume_end=0.01, output_interval=0.05, progress=False)
        rings.append(thinfilm.ring_table(ds)["radius_pin"].values[1:4])
        angles.append(angle_at(ds, (0.8, 0.5)))
        inside = thinfilm.cumulative_deposit(ds, np.array([0.5, 0.9]))
        deposits.append([*at_volumes(ds, "deposited_fraction", [0.5, 0.25, 0.1]), *inside])
    differences, orders = observed(rings, 10.0)
    assert np.all(np.sign(differences[0]) == np.sign(differences[1])), differences
    assert np.all((orders > 0.6) & (orders < 1.6)), orders
    assert np.all(np.abs(differences[-1]) < 2e-5)  # measured 8.5e-6 .. 1.1e-5
    # the spacings Delta L of rings 2-3 and 3-4: measured orders 0.91, 1.14; last differences
    # -2.1e-6, 3.6e-7
    differences, orders = observed(-np.diff(rings, axis=1), 10.0)
    assert np.all(np.sign(differences[0]) == np.sign(differences[1])), differences
    assert np.all((orders > 0.6) & (orders < 1.6)), orders
    # theta at V = 0.8 and 0.5 (in the second and third cycles): monotone, within 1e-7 from
    # 1e-6 to 1e-7 (measured 1.5e-9, 3.9e-8; orders 1.70, 0.33: near its time error's floor)
    differences, orders = observed(angles, 10.0)
    assert np.all(np.sign(differences[0]) == np.sign(differences[1])), differences
    assert np.all(np.abs(differences[-1]) < 1e-7), differences
    differences, orders = observed(deposits, 10.0)
    assert np.all(np.sign(differences[0]) == np.sign(differences[1])), differences
    assert np.all((orders > 0.6) & (orders < 1.6)), orders


@pytest.mark.slow
def test_fig2_rings_converge_in_the_grid_at_first_order():
    """Rings 2-4 of the Fig. 2 scene with ROS34PW2 at rtol 1e-9 (its time error below
    2e-7, `test_fig2_rings_with_the_third_order_method_converge_in_rtol`) on n_cells = 100,
    200, 400, 800: monotone from 100, observed order 0.7..1.4 from 200 (measured ring 2:
    0.71426391, 0.71427064, 0.71427816, 0.71428169, and 0.71428346 at 1600: orders 1.09,
    1.00; rings 3, 4: 1.00, 1.04 and 1.00, 0.95). At N = 100 the band thinner than the
    cut-off, ~ cutoff / theta_R wide, is inside the line cell: ring 2's first difference
    is smaller than its second. About 12 s."""
    rings, angles = [], []
    for n in (100, 200, 400, 800):
        ds = thinfilm.simulate(
            FIG2, n_cells=n, rtol=1e-9, method="ros34pw2", volume_end=0.01, output_interval=0.05, progress=False
        )
        rings.append(thinfilm.ring_table(ds)["radius_pin"].values[1:4])
        angles.append(angle_at(ds, (0.8, 0.5)))
    differences, orders = observed(rings, 2.0)
    assert np.all(np.sign(differences) == np.sign(differences[0])), differences
    assert np.all((orders[1:] > 0.7) & (orders[1:] < 1.4)), orders
    assert np.all(np.abs(differences[-1]) < 1e-5)  # measured 3.5e-6 .. 6.8e-6
    # the spacings Delta L of rings 2-3 and 3-4, monotone from 100 at first order (measured
    # 1.24, 1.60, then 0.82, 0.91); theta at V = 0.8 and 0.5 at second order (2.09, 3.00,
    # then 2.19, 2.05)
    for values, low, high in ((-np.diff(rings, axis=1), 0.7, 1.4), (angles, 1.6, 3.3)):
        differences, orders = observed(values, 2.0)
        assert np.all(np.sign(differences) == np.sign(differences[0])), differences
        assert np.all((orders[1:] > low) & (orders[1:] < high)), orders


@pytest.mark.slow
def test_fig2_deposit_converges_in_the_grid():
    """The Fig. 2 scene's deposited fraction at V = 0.5, 0.25, 0.1 and F(0.5) at V = 0.01
    (deposit and liquid; ROS2, rtol 1e-5, whose time error is 2e-6 .. 4e-6,
    `test_fig2_rings_converge_in_rtol_at_first_order`), n_cells = 200 .. 1600: monotone
    from 200, observed orders 1.2..4.5 (measured 3.43, 1.59; 2.47, 1.48; 1.89, 3.31; 4.04,
    1.92; at rtol 1e-6 and N = 3200 the next orders are 1.78, 1.79, 1.86, 1.82). At N = 100
    the band thinner than the cut-off is inside the line cell, and the first differences
    have the other sign. F(r) over the first slip's band, r = 0.8 .. 0.95, is not monotone
    (F(0.9): 0.90138, 0.90020, 0.89876, 0.89896, 0.89856 to N = 3200; "Known limits" in
    thinfilm/README.md). About 10 s."""
    values = []
    for n in (200, 400, 800, 1600):
        ds = thinfilm.simulate(FIG2, n_cells=n, rtol=1e-5, volume_end=0.01, output_interval=0.05, progress=False)
        fractions = at_volumes(ds, "deposited_fraction", [0.5, 0.25, 0.1])
        values.append([*fractions, *thinfilm.cumulative_deposit(ds, [0.5])])
    differences, orders = observed(values, 2.0)
    assert np.all(np.sign(differences) == np.sign(differences[0])), differences
    assert np.all((orders > 1.2) & (orders < 4.5)), orders


@pytest.mark.slow
def test_fig2_rings_with_the_third_order_method_converge_in_rtol():
    """ROS34PW2 on the Fig. 2 scene at n_cells = 200, rtol 1e-6 .. 1e-9: ring 2 monotone,
    observed order 0.7..1.6 per decade (measured 0.71430694, 0.71427313, 0.71427080,
    0.71427064: 1.16, 1.16), and every ring within 1e-6 between rtol 1e-8 and 1e-9
    (measured 1.6e-7 .. 6.8e-7). With the parabola through three step ends as the slip
    phase's trend and restarts from the quadratic interpolant, ring 2 was 0.7142855,
    0.7143125, 0.714261 at 1e-6, 1e-7, 1e-8. Rings 3 and 4 still turn once between 1e-7
    and 1e-8 (by 6.8e-6 and 6.3e-6). About 5 s."""
    rings = []
    for rtol in (1e-6, 1e-7, 1e-8, 1e-9):
        ds = thinfilm.simulate(
            FIG2, n_cells=200, rtol=rtol, method="ros34pw2", volume_end=0.01, output_interval=0.05, progress=False
        )
        rings.append(thinfilm.ring_table(ds)["radius_pin"].values[1:4])
    differences, orders = observed(rings, 10.0)
    assert np.all(np.sign(differences[:, 0]) == np.sign(differences[0, 0])), differences
    assert np.all((orders[:, 0] > 0.7) & (orders[:, 0] < 1.6)), orders
    assert np.all(np.abs(differences[-1]) < 1e-6), differences


@pytest.mark.slow
def test_fig2_innermost_ring_converges_in_the_grid_and_in_rtol():
    """R_S of the Fig. 2 scene, to the end of drying with ROS34PW2 (7 rings at every level).
    In N at rtol 1e-9 (N = 100 .. 800): 0.0340188, 0.0340196, 0.0340237, 0.0340255,
    monotone from N = 100, order 1.19 from N = 200 (the first difference, 8.8e-7, is smaller
    than the second: at N = 100 the band thinner than the cut-off is inside the line cell);
    in rtol at N = 200 (1e-8, 1e-9, 1e-10): 0.0340176, 0.0340196, 0.0340197, order 1.64 per
    decade. At rtol 1e-8 the time error (2e-6) hides the grid's: R_S turned in N there
    (0.0340186, 0.0340176, 0.0340213). About 20 s."""

    def r_s(n_cells, rtol):
        ds = thinfilm.simulate(FIG2, n_cells=n_cells, rtol=rtol, method="ros34pw2", progress=False)
        rings = thinfilm.ring_table(ds)
        assert rings.sizes["ring"] == 7
        return float(rings["innermost_ring_radius"])

    in_grid = [r_s(n, 1e-9) for n in (100, 200, 400, 800)]
    differences, orders = observed(in_grid, 2.0)
    assert np.all(differences > 0), differences
    assert 0.7 < orders[-1] < 1.8, orders
    assert differences[-1] < 4e-6, differences  # measured 1.8e-6
    in_rtol = [r_s(200, 1e-8), in_grid[1], r_s(200, 1e-10)]
    differences, orders = observed(in_rtol, 10.0)
    assert np.all(differences > 0), differences
    assert 1.0 < orders[0] < 2.5, orders
    assert differences[-1] < 2e-7, differences  # measured 4.6e-8


@pytest.mark.slow
def test_pinned_drop_converges_in_the_grid_at_second_order():
    """The pinned drop to V = 0.25 at rtol 1e-7 on n_cells = 200, 400, 800, 1600: the
    height at the axis and the angle at V = 0.3 converge monotonically, observed orders
    1.6..3.3 (second-order fluxes; measured h(0): 2.37, 2.55; theta(0.3), 200 .. 800: 2.98;
    with the taper of the cell mean h(0): 2.2, 2.4, theta(0.3): 2.0, 2.8). n_cells
    = 100 is left out: its line cell is in the tapered band (cut-off 1e-3), and the angle
    moves the other way there. About 6 s."""
    heights, angles = [], []
    for n in (200, 400, 800, 1600):
        ds = thinfilm.simulate(PINNED, n_cells=n, rtol=1e-7, volume_end=0.25, output_interval=0.01, progress=False)
        heights.append(ds["film_height"].values[-1, 0])
        angles.append(angle_at(ds, 0.3))
    # the angle from 200 to 800: at 1600 its difference, -4.7e-8 (3.4e-7 relative, rtol 1e-7
    # and 1e-8 alike), turns, 20 times below the one before
    for values in (heights, angles[:3]):
        differences, orders = observed(values, 2.0)
        assert np.all(np.sign(differences) == np.sign(differences[0])), differences
        assert np.all((orders > 1.6) & (orders < 3.3)), orders


@pytest.mark.slow
def test_pinned_drop_converges_in_rtol():
    """The pinned drop at n_cells = 200 for rtol = 1e-5 .. 1e-8 (ROS2): the height at the axis
    at V = 0.25 and the angle at V = 0.3 converge monotonically, observed orders per decade
    0.3..1.5 (measured h(0): 0.76, 0.46; theta(0.3): 0.87, 0.58; the last differences 1.9e-8
    and 4.6e-8, 3e-7 relative). About 8 s."""
    values = []
    for rtol in (1e-5, 1e-6, 1e-7, 1e-8):
        ds = thinfilm.simulate(PINNED, n_cells=200, rtol=rtol, volume_end=0.25, output_interval=0.01, progress=False)
        values.append((ds["film_height"].values[-1, 0], angle_at(ds, 0.3)))
    differences, orders = observed(values, 10.0)
    assert np.all(np.sign(differences) == np.sign(differences[0])), differences
    assert np.all((orders > 0.3) & (orders < 1.5)), orders
    assert np.all(np.abs(differences[-1]) < 1e-7), differences


@pytest.mark.slow
def test_pinned_deposit_converges_in_rtol():
    """The pinned drop at n_cells = 200 to V = 0.25 for rtol = 1e-4 .. 1e-7 (ROS2): the
    deposited fraction and F(0.9) converge monotonically, observed orders per decade
    0.6..1.5 (measured: deposited fraction 0.2575418, 0.2575046, 0.2575008, 0.2575001,
    orders 0.98, 0.77; F(0.9) 0.6897468, 0.6897678, 0.6897702, 0.6897704, orders 0.94,
    1.19), and F(0.5) moves by less than 3e-7 (its solute is mostly still in the film,
    held by the cells' norm; measured -1.8e-7, -1.4e-7, -6.2e-8). With the deposited
    share out of the error norm the deposited fraction moved by -2.7e-5, +9.9e-6, -7.6e-6
    from rtol 1e-5 to 1e-8: a floor that did not fall with rtol. About 2 s."""
    values = []
    for rtol in (1e-4, 1e-5, 1e-6, 1e-7):
        ds = thinfilm.simulate(PINNED, n_cells=200, rtol=rtol, volume_end=0.25, output_interval=0.01, progress=False)
        deposit = thinfilm.cumulative_deposit(ds, np.array([0.9, 0.5]))
        values.append([float(ds["deposited_fraction"].values[-1]), *deposit])
    values = np.array(values)
    differences, orders = observed(values[:, :2], 10.0)
    assert np.all(np.sign(differences) == np.sign(differences[0])), differences
    assert np.all((orders > 0.6) & (orders < 1.5)), orders
    assert np.all(np.abs(np.diff(values[:, 2])) < 3e-7), values[:, 2]


def test_pinned_solute_inside_r_converges_in_the_grid_at_second_order():
    """The solute inside r = 0.5 and 0.9 of the pinned drop (deposit and liquid) at V = 0.2,
    n_cells = 100, 200, 400, 800, rtol 1e-6: monotone from n_cells = 100, observed orders
    1.7..2.6 (measured F(0.5): 0.248085, 0.248464, 0.248558, 0.248579, orders 2.01, 2.13;
    F(0.9): 0.658420, 0.658823, 0.658906, 0.658923, orders 2.28, 2.27). With the evaporation taper of the
    cell-mean height instead of its mean over the cell the sequence had no order (F(0.9):
    0.655885, 0.658292, 0.658941, 0.658922: it turns back at 800). About 2 s."""
    values = []
    for n in (100, 200, 400, 800):
        ds = thinfilm.simulate(PINNED, n_cells=n, rtol=1e-6, volume_end=0.2, output_interval=0.05, progress=False)
        values.append(thinfilm.cumulative_deposit(ds, np.array([0.5, 0.9])))
    differences, orders = observed(values, 2.0)
    assert np.all(np.sign(differences) == np.sign(differences[0])), differences
    assert np.all((orders > 1.7) & (orders < 2.6)), orders


@pytest.fixture(scope="module")
def pinned_to_the_end():
    """The pinned drop (k_ev = 1e-3, default cut-off 1e-3) to the end of drying on
    n_cells = 100, 200, 400, 800 at rtol 1e-7: the deposited fraction at V = 0.5, 0.25, 0.1
    and F(0.5), F(0.9) at the end, one row per grid. About 23 s (16,200-16,700 steps each:
    twice those of the norm without the deposited share, which the end of drying costs)."""
    rows = []
    for n in (100, 200, 400, 800):
        ds = thinfilm.simulate(PINNED, n_cells=n, rtol=1e-7, output_interval=0.01, progress=False)
        fractions = at_volumes(ds, "deposited_fraction", [0.5, 0.25, 0.1])
        rows.append([*fractions, *thinfilm.cumulative_deposit(ds, np.array([0.5, 0.9]))])
    return np.array(rows)


@pytest.mark.slow
def test_pinned_deposited_fraction_converges_in_the_grid(pinned_to_the_end):
    """The deposited fraction at V = 0.25 and 0.1 converges monotonically from
    n_cells = 100, observed orders 1.2..3 (measured V = 0.25: 0.254340, 0.257489, 0.258740,
    0.258938, orders 1.33, 2.66, and 0.258986 at 1600 (rtol 1e-8), order 2.0; V = 0.1:
    0.501694 .. 0.503153, orders 1.96, 2.39). Before a cell's dry share counted as
    deposited (its whole solute drained at a rate ~ its dry fraction, a lump as the dry
    edge entered it) V = 0.25 turned at 400: 0.26346, 0.26090, 0.25883, 0.25902. At V = 0.5
    the sequence is monotone from n_cells = 200, where the band thinner than the cut-off
    leaves the line cell (0.077752, 0.082334, 0.082761: order 3.4; 0.082902 at 1600, order
    1.6)."""
    differences, orders = observed(pinned_to_the_end[:, 1:3], 2.0)
    assert np.all(np.sign(differences) == np.sign(differences[0])), differences
    assert np.all((orders > 1.2) & (orders < 3.0)), orders
    differences, orders = observed(pinned_to_the_end[1:, 0], 2.0)
    assert np.all(np.sign(differences) == np.sign(differences[0])), differences
    assert np.all(orders > 1.5), orders


@pytest.mark.slow
def test_pinned_deposit_at_the_end_of_drying_converges_in_the_grid(pinned_to_the_end):
    """F(0.5) and F(0.9), the solute deposited inside r at the end of drying, converge
    monotonically from n_cells = 100 at second order (measured F(0.5): 0.2312546,
    0.2324426, 0.2327562, 0.2328342, orders 1.92, 2.01; F(0.9): 0.6483722, 0.6493867,
    0.6496186, 0.6496587, orders 2.13, 2.53). With each step's deposit shared among the
    faces and cells by the trapezoid of their rates, and a dry cell's solute laid over its
    annulus as it decayed, F(0.9) was 0.648960, 0.649836, 0.650014, 0.650032, and turned
    at 1600 .. 3200 (0.650030, 0.650001)."""
    differences, orders = observed(pinned_to_the_end[:, 3:], 2.0)
    assert np.all(np.sign(differences) == np.sign(differences[0])), differences
    assert np.all((orders > 1.6) & (orders < 3.0)), orders


@pytest.mark.slow
def test_pinned_deposit_converges_to_n_cells_1600_inside_the_coffee_ring():
    """F(0.5), F(0.9) and F(0.95) (inside the coffee ring, which peaks at r ~ 0.97) at the
    end of drying, n_cells = 200 .. 1600 at rtol 1e-6 (its time error below 1e-6 at
    1600: rtol 1e-7 moves F(0.5) by 5e-7): monotone, F(0.5) and F(0.9) at second order
    (measured F(0.5): 0.2324438, 0.2327572, 0.2328347, 0.2328545, orders 2.02, 1.97;
    F(0.9): 0.6493869, 0.6496183, 0.6496583, 0.6496664, orders 2.53, 2.30), F(0.95) at
    least at first (0.7420923, 0.7415677, 0.7414673, 0.7414227, orders 2.39, 1.17: the
    ring's foot is laid while the band thinner than the cut-off is a cell or two wide).
    With the trapezoidal laying F(0.9) turned between 800 and 1600, and the deposit at the
    ring's foot carried bin-scale noise: the largest second difference of the density over
    r = 0.92 .. 0.95 at n_cells = 1600 was 3.5e-2 of its largest value, now 5.6e-3.
    About 10 s."""
    values = []
    for n in (200, 400, 800, 1600):
        ds = thinfilm.simulate(PINNED, n_cells=n, rtol=1e-6, output_interval=0.05, progress=False)
        values.append(thinfilm.cumulative_deposit(ds, np.array([0.5, 0.9, 0.95])))
    density = ds["deposit"].sel(r_deposit=slice(0.92, 0.95)).values
    assert np.max(np.abs(np.diff(density, 2))) < 1.5e-2 * np.max(density)
    differences, orders = observed(values, 2.0)
    assert np.all(np.sign(differences) == np.sign(differences[0])), differences
    assert np.all((orders[:, :2] > 1.7) & (orders[:, :2] < 2.7)), orders
    assert np.all((orders[:, 2] > 0.9) & (orders[:, 2] < 2.7)), orders


def test_richardson_estimate_of_a_known_sequence():
    """`estimate` on f(h) = 1 + h^2 (h = 1/8 .. 1/32) extrapolates to 1 within 1e-12 and
    observes order 2; on a sequence with a sign change it falls back on the last difference."""
    h = np.array([1 / 8, 1 / 16, 1 / 32])
    extrapolated, error, order, trusted = estimate((1 + h**2)[:, None], 2.0, 2.0)
    assert abs(extrapolated[0] - 1.0) < 1e-12 and abs(order[0] - 2.0) < 1e-12 and trusted[0]
    assert abs(error[0] - h[-1] ** 2) < 1e-12
    _, error, _, trusted = estimate(np.array([[1.0], [1.1], [1.05]]), 2.0, 2.0)
    assert not trusted[0] and abs(error[0] - 0.05) < 1e-12


def test_converge_stops_at_the_target_or_the_budget():
    """`thinfilm.converge` on the pinned drop's angle at V = 0.5: a loose target is met on
    the third level at the latest, with the estimate in the Dataset; a budget smaller than
    one level stops after the first and says so."""
    result = thinfilm.converge(
        PINNED, ["contact_angle"], target=1e-3, budget=60.0, refine="n_cells", n_cells=50, volumes=[0.5],
        volume_end=0.45,
    )  # fmt: skip
    assert result.stop_reason == "target"
    assert len(result.n_cells) <= 3 and result.n_cells[:2] == (50, 100)
    assert np.all(result.quantities["contact_angle"].relative_error <= 1e-3)
    assert "contact_angle_error" in result.dataset and result.dataset.attrs["convergence_stop_reason"] == "target"
    assert "stopped at the target" in result.summary()
    tiny = thinfilm.converge(
        PINNED, ["contact_angle"], target=1e-9, budget=1e-3, n_cells=50, volumes=[0.5], volume_end=0.45
    )
    assert tiny.stop_reason == "budget" and len(tiny.n_cells) == 1
    with pytest.raises(ValueError, match="refine"):
        thinfilm.converge(PINNED, refine="dt")
    with pytest.raises(ValueError, match="error"):
        thinfilm.converge(PINNED, error="percent")
    with pytest.raises(ValueError, match="quantities"):
        thinfilm.converge(PINNED, ["ring_count"])


@pytest.mark.slow
def test_converge_gives_the_pinned_deposit_to_1e5_within_ten_seconds():
    """`thinfilm.converge` on F(0.5), F(0.9) of the pinned drop at the end of drying, from
    n_cells = 400 at rtol 3e-6, to an absolute 1e-5 (F is a fraction of the solute): the
    target on the third level (N = 1600) with trusted orders 1.7..2.7 (measured 6.4e-6,
    2.7e-6; orders 2.02, 2.32; 5.05 s CPU on the quiet machine, 6.17 s since the error norm
    holds the deposited share (6.5e-6, 2.5e-6; orders 2.00, 2.44), 15 s allowed for a loaded
    one), and its extrapolation within twice its estimate of the reference, Richardson's
    extrapolation of N = 800, 1600, 3200 at rtol 1e-7 (0.2328622, 0.6496683; measured
    3e-7, 5e-7 off). Refining from N = 100 at rtol 1e-7 took 18.7 s to the same target."""
    result = thinfilm.converge(
        PINNED, ["cumulative_deposit"], target=1e-5, error="absolute", refine="n_cells", n_cells=400, rtol=3e-6,
        radii=[0.5, 0.9], budget=30.0,
    )  # fmt: skip
    q = result.quantities["cumulative_deposit"]
    assert result.stop_reason == "target" and result.n_cells == (400, 800, 1600), result.summary()
    assert np.all(q.trusted) and np.all((q.order > 1.7) & (q.order < 2.7)), q.order
    assert np.all(q.error <= 1e-5), q.error
    reference = np.array([0.2328622, 0.6496683])
    assert np.all(np.abs(q.extrapolated - reference) <= 2.0 * q.error), q.extrapolated - reference
    assert sum(result.cpu_time) < 15.0, result.cpu_time
