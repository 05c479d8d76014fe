"""The pinned drop (alpha = inf) of the thin film: analytic solution, conservation, deposit, convergence."""

from __future__ import annotations

import math

import numpy as np

import reduced
import thinfilm
from reduced.contract import Outcome

PINNED = reduced.Scene(k_ev=1e-3, alpha=math.inf, theta_r=0.0)
FAST = {"n_cells": 64, "rtol": 1e-5, "atol": 1e-9, "progress": False, "angle": "volume"}


def test_pinned_drop_follows_the_analytic_solution(pinned_run):
    """alpha = inf: R = 1, V = 1 - t exactly (Eq. 3 with R = 1), theta = theta_0 (1 - t)."""
    ds = pinned_run
    t = ds["time"].values
    assert Outcome(ds.attrs["outcome"]) is Outcome.COMPLETED and ds.attrs["outcome_name"] == "completed"
    assert np.max(np.abs(ds["contact_radius"].values - 1.0)) < 1e-14
    assert np.max(np.abs(ds["volume"].values - (1.0 - t))) < 1e-9
    assert abs(t[-1] - 0.95) < 1e-9
    assert np.max(np.abs(ds["contact_angle"].values - 0.4 * (1.0 - t))) < 1e-9
    # the interior fit follows the reduced model's theta(t) while the drop is not thin;
    # the film leads by a relative ~ k_ev / theta^3 (measured 1.1e-2 at V = 0.5, 7e-2 at 0.3)
    inner = ds["volume"].values >= 0.5
    fit = ds["contact_angle_fit"].values[inner]
    assert np.max(np.abs(fit / (0.4 * (1.0 - t[inner])) - 1.0)) < 0.02
    late = ds["volume"].values < 0.35
    assert np.all(ds["contact_angle_fit"].values[late] / (0.4 * (1.0 - t[late])) - 1.0 > 0.03)


def test_pinned_drop_conserves_volume_and_solute(pinned_run):
    """Liquid (with the evaporated volume) and solute (with the deposit) to 1e-9 relative."""
    assert pinned_run.attrs["max_volume_error"] < 1e-9
    assert pinned_run.attrs["max_solute_error"] < 1e-9
    # the deposit on the substrate holds all the solute at the end (rule: the rest dries in place)
    ds = pinned_run
    edges = np.linspace(0.0, 1.0, ds.sizes["bin"] + 1)
    total = np.sum(ds["deposit"].values * math.pi * (edges[1:] ** 2 - edges[:-1] ** 2))
    assert abs(total - 1.0) < 1e-9


def test_pinned_drop_makes_a_coffee_ring(pinned_run):
    """Solute is carried to the pinned line and left there: a ring in the outer 20 %.

    Reference: Eq. 11 of the reduced model, by which solute starting at r0 reaches the line
    when V = r0^4; by V = 0.05 that is the solute from r0 > 0.05^(1/4), a fraction
    (1 - 0.05^(1/2))^2 = 0.603 of a parabolic cap. The film holds 0.82 of it in the outer
    20 % at n_cells = 64 (0.80 at n_cells = 800: the dry edge at h = cutoff lies inside
    the line and the film, thinning in place late, lays solute inside the ring); uniform
    spreading would put 0.36 there.
    """
    ds = pinned_run
    edges = np.linspace(0.0, 1.0, ds.sizes["bin"] + 1)
    mass = ds["deposit"].values * math.pi * (edges[1:] ** 2 - edges[:-1] ** 2)
    arrived = (1.0 - 0.05**0.5) ** 2
    outer = mass[ds["r_deposit"].values > 0.8].sum()
    assert 0.7 * arrived < outer < 1.05 * arrived
    assert np.all(np.diff(ds["deposited_fraction"].values) >= -1e-15)


def test_pinned_profile_deviation_shrinks_with_k_ev():
    """The film departs from the parabola by O(k_ev): ten times slower evaporation, ~ten
    times smaller deviation at t = 0.5 (reference: lubrication theory, the flow driven by
    uniform evaporation at capillary number ~ k_ev)."""
    deviation = []
    for k_ev in (1e-2, 1e-3):
        ds = thinfilm.simulate(PINNED.replace(k_ev=k_ev), volume_end=0.45, cutoff_height=1e-4, **FAST)
        k = int(np.argmin(np.abs(ds["time"].values - 0.5)))
        deviation.append(float(ds["profile_deviation_l2"].values[k]))
    assert deviation[1] < deviation[0] / 5
    assert deviation[1] < 6e-3  # measured 4.7e-3 at n_cells=64


def test_deposit_profile_has_reduced_normalisation(pinned_run):
    """`thinfilm.deposit_profile` integrates to the solute mass over [0, 1] (1e-9) and
    to the partial sums of the dataset's own bins on coarser edges, like reduced's."""
    edges = np.linspace(0.0, 1.0, 9)
    mu = thinfilm.deposit_profile(pinned_run, edges)
    area = math.pi * np.diff(edges**2)
    assert abs(float((mu * area).sum()) - 1.0) < 1e-9
    reference = reduced.deposit_profile(reduced.simulate(PINNED), edges)
    assert mu.dims == reference.dims and mu.name == reference.name
    np.testing.assert_allclose(mu["radius"].values, reference["radius"].values)
    bins = pinned_run["deposit"].values
    bin_area = math.pi * np.diff(np.linspace(0.0, 1.0, bins.size + 1) ** 2)
    per_edge = bins.size // 8
    coarse = (bins * bin_area).reshape(8, per_edge).sum(axis=1) / area
    np.testing.assert_allclose(mu.values, coarse, rtol=1e-12)


def test_pinned_deposit_follows_eq11_while_the_drop_relaxes(pinned_run):
    """Solute deposited on the pinned drop against Eq. 11, by which the solute from
    r0 > V^(1/4) has arrived at the line: (1 - sqrt(V))^2 of it. Measured (n_cells = 64,
    k_ev = 1e-3): +13 %, +8.9 %, +6.7 %, +0.6 %, +11 %, +8.9 % at V = 0.6, 0.5, 0.4,
    0.3, 0.2, 0.1 (n_cells = 800: -3.1, -2.0, -1.4, +2.2, +7.5, +7.9 %). Late, the film
    deposits a little more than Eq. 11: its dry edge, where the film is thinner than the
    cut-off, lies inside the line and moves inwards as the drop thins, and the solute it
    overtakes is laid down there. Counted as still in the liquid, that solute would make
    a deficit (-34 % at V = 0.2) for the same final deposit profile (the outer tenth of
    the substrate holds 0.37 of the solute)."""
    volume = pinned_run["volume"].values
    deposited = pinned_run["deposited_fraction"].values
    for v, bound in ((0.6, 0.2), (0.5, 0.15), (0.4, 0.12), (0.3, 0.05), (0.2, 0.15), (0.1, 0.15)):
        eq11 = (1.0 - math.sqrt(v)) ** 2
        assert abs(np.interp(-v, -volume, deposited) / eq11 - 1.0) < bound
    late = np.interp(-0.2, -volume, deposited) / (1.0 - math.sqrt(0.2)) ** 2 - 1.0
    assert late > 0.0  # the dry edge runs ahead of the line (Eq. 11)


def test_pinned_deposit_approaches_reduced_as_k_ev_shrinks():
    """Final deposit (to the end of drying, n_cells = 100) on ten annuli against
    `reduced.deposit_profile`, which puts all the solute at the pinned line: the film's
    outer annulus holds 0.37, 0.50, 0.61 of it at k_ev = 1e-3, 1e-4, 1e-5 (measured; the
    rest is laid inside by the dry edge as the film thins in place: late, the capillary
    relaxation is slower than the drying) and the L1 difference of the annulus masses
    falls 1.26, 0.99, 0.78."""
    edges = np.linspace(0.0, 1.0, 11)
    area = math.pi * np.diff(edges**2)
    outer, l1 = [], []
    for k_ev in (1e-3, 1e-4, 1e-5):
        scene = PINNED.replace(k_ev=k_ev)
        film = thinfilm.deposit_profile(thinfilm.simulate(scene, n_cells=100, progress=False), edges)
        reference = reduced.deposit_profile(reduced.simulate(scene), edges)
        difference = film - reference  # same names and coordinates: a subtraction
        assert difference.sizes == film.sizes
        mass = float(film.values[-1] * area[-1])
        outer.append(mass)
        l1.append(float(np.sum(np.abs(difference.values) * area)))
    assert np.all(np.diff(outer) > 0.08) and np.all(np.diff(l1) < -0.15)
    assert 0.3 < outer[0] < 0.45 and outer[-1] > 0.55


def test_diagnostics_at_every_output_time_shrink_with_k_ev():
    """Profile deviation from the same-volume parabola (max and L2), apparent against local
    and fitted angle, and the film's velocity against Eq. 11, at every output time, for a
    pinned drop while 0.5 <= V <= 0.9 (n_cells = 64). Measured at k_ev = 1e-3 / 1e-4:
    velocity 1.5e-2 / 1.4e-3, deviation max 5.8e-3 / 4.7e-4, L2 4.5e-3 / 3.5e-4, local
    angle 5.6e-2 / 5.5e-3, fitted angle 1.0e-2 / 8.2e-4 (relative): all O(k_ev), the
    lubrication correction to the parabola. The velocity comes from the cell balances of
    the interpolant (`ThinFilmPDE.film_velocity`); evaluated directly at interpolated
    states it is off by 50 times Eq. 11 at k_ev = 1e-5. With cut-off 1e-4 (measured now
    velocity 1.6e-2 / 2.0e-3): at the default 1e-3 the dry band's share of the rescaled
    evaporation, ~cutoff / theta, holds the velocity at 8e-3 of Eq. 11 at k_ev = 1e-4 (the
    line cell, a sixth of it below the cut-off, evaporates only where it is above)."""
    names = ("velocity_deviation", "profile_deviation_max", "profile_deviation_l2", "local", "fit")
    measured = []
    for k_ev in (1e-3, 1e-4):
        ds = thinfilm.simulate(PINNED.replace(k_ev=k_ev), volume_end=0.45, cutoff_height=1e-4, **FAST)
        for name in ("film_velocity", "eq11_velocity", "contact_angle_local", "profile_deviation_l2"):
            assert ds[name].dims[0] == "t" and np.all(np.isfinite(ds[name].values))
        volume = ds["volume"].values
        inner = (volume <= 0.9) & (volume >= 0.5)
        apparent = ds["contact_angle_volume"].values[inner]
        row = [float(np.max(ds[name].values[inner])) for name in names[:3]]
        row += [float(np.max(np.abs(ds[f"contact_angle_{m}"].values[inner] / apparent - 1.0))) for m in names[3:]]
        measured.append(row)
    coarse, fine = np.array(measured)
    np.testing.assert_array_less(coarse, [0.02, 8e-3, 6e-3, 7e-2, 1.3e-2])
    np.testing.assert_array_less(fine, coarse / 6)


def pinned_profile(n_cells, cutoff_height, rtol=1e-8):
    """Cell-mean film height of the pinned drop at t = 0.5 (an output time exactly)."""
    ds = thinfilm.simulate(
        PINNED, n_cells=n_cells, cutoff_height=cutoff_height, rtol=rtol, atol=1e-12,
        volume_end=0.45, output_interval=0.1, progress=False,
    )  # fmt: skip
    k = int(np.argmin(np.abs(ds["time"].values - 0.5)))
    assert abs(ds["time"].values[k] - 0.5) < 1e-12
    return ds["film_height"].values[k]


def restrict(h_fine, n_cells):
    """Cell means of a fine profile on the coarser, nested grid (weight xi, as the cells)."""
    n_fine = h_fine.size
    xi_face = np.linspace(0.0, 1.0, n_fine + 1)
    area = 0.5 * np.diff(xi_face**2)
    f = n_fine // n_cells
    return (h_fine * area).reshape(n_cells, f).sum(axis=1) / area.reshape(n_cells, f).sum(axis=1)


def test_profile_converges_at_second_order_in_space():
    """Profile error max|h_N - h_256| / H (cell means, t = 0.5) for N = 32, 64, 128: the
    fitted order is 2 (measured 2.02, 2.07 against N = 512).

    The errors compare cell means of nested grids, so no interpolation enters; rtol = 1e-8
    keeps the time error below 1e-7 of H. The cut-off height is 2e-2, so that the taper
    (where h < cutoff, a band 0.1 R0 wide here) spans several cells on every grid: with the
    default 1e-3 the band is thinner than one cell, each refinement moves the line cell
    across it, and the errors are not monotone (4.7e-4, 1.2e-4, 1.2e-4 at N = 32, 64, 128).
    """
    cutoff = 2e-2
    reference = pinned_profile(256, cutoff)
    sizes = np.array([32, 64, 128])
    errors = np.array([np.max(np.abs(pinned_profile(n, cutoff) - restrict(reference, n))) for n in sizes])
    errors /= reference.max()
    order = -np.polyfit(np.log(sizes), np.log(errors), 1)[0]
    assert np.all(np.diff(errors) < 0)
    assert 1.7 < order < 2.6
    assert errors[-1] < 1e-4


def test_profile_converges_as_the_cutoff_shrinks():
    """Profile at t = 0.5 (N = 128) for cut-off heights 4e-2, 2e-2, 1e-2 against 5e-3: the
    difference falls at first order in the cut-off (measured 3.7e-3, 2.1e-3, 1.1e-3
    against 2.5e-3), as the tapered band's width does."""
    reference = pinned_profile(128, 5e-3, rtol=1e-7)
    cutoffs = np.array([4e-2, 2e-2, 1e-2])
    errors = np.array([np.max(np.abs(pinned_profile(128, c, rtol=1e-7) - reference)) for c in cutoffs])
    errors /= reference.max()
    order = np.polyfit(np.log(cutoffs), np.log(errors), 1)[0]
    assert np.all(np.diff(errors) < 0)
    assert 0.6 < order < 1.6
    assert errors[-1] < 2e-3
