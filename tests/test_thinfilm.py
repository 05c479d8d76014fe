"""Checks of the thin-film model: Jacobian, conservation, pinned drop, stick-slip against reduced."""

from __future__ import annotations

import math

import numpy as np
import pytest

import reduced
import thinfilm
from thinfilm.film import ThinFilmPDE
from thinfilm.numerics import ThinFilmNumerics

PINNED = reduced.Scene(k_ev=1e-3, alpha=math.inf, theta_r=0.0)
FAST = dict(n_cells=64, rtol=1e-5, atol=1e-9, progress=False, angle="volume")


@pytest.fixture(autouse=True)
def _raise_on_float_errors():
    old = np.seterr(all="raise")
    yield
    np.seterr(**old)


# ------------------------------------------------------------------------- validation
@pytest.mark.parametrize(
    "field, value, words",
    [
        ("n_cells", 8, "n_cells"),
        ("n_cells", 100.5, "n_cells"),
        ("cutoff_height", -1e-3, "cutoff_height"),
        ("angle", "tangent", "angle"),
        ("evaporation", "flat", "evaporation"),
        ("volume_end", 1.0, "volume_end"),
        ("peclet", 0.0, "peclet"),
    ],
)
def test_bad_numerics_name_the_field(field, value, words):
    with pytest.raises(ValueError, match=words):
        ThinFilmNumerics(**{field: value})


def test_bad_scene_is_refused():
    with pytest.raises(ValueError, match="scene"):
        thinfilm.simulate({"k_ev": 1e-3})
    with pytest.raises(ValueError, match="theta_r"):
        thinfilm.simulate(reduced.Scene(theta_r=0.5))


# ------------------------------------------------------------------------- the operator
@pytest.mark.parametrize("angle, k_cl", [("volume", math.inf), ("volume", 0.0), ("volume", 100.0), ("fit", math.inf)])
def test_jacobian_matches_finite_differences(angle, k_cl):
    """The analytic Jacobian against central differences of the right-hand side.

    Reference: central differences, relative error ~1e-10 of the largest entry. The
    film-measured angle's coupling of the line speed to every cell is left out on purpose
    (see `ThinFilmPDE.line_speed`), so that angle is compared with a pinned line only.
    """
    film = ThinFilmPDE(reduced.Scene(k_ev=1e-3), ThinFilmNumerics(n_cells=24, cutoff_height=2e-2, peclet=50.0, angle=angle))
    y = film.initial_state()
    rng = np.random.default_rng(1)
    y[: film.nz] *= 1 + 0.1 * rng.standard_normal(film.nz)
    y[film.i_radius], y[film.i_volume] = 0.9, 0.8
    jac = film.dense_jacobian(y, k_cl)
    numeric = np.empty_like(jac)
    for j in range(film.size):
        step = 1e-6 * max(abs(y[j]), 1e-6)
        up, down = y.copy(), y.copy()
        up[j] += step
        down[j] -= step
        numeric[:, j] = (film.rhs(up, k_cl) - film.rhs(down, k_cl)) / (2 * step)
    assert np.max(np.abs(jac - numeric)) < 1e-8 * np.max(np.abs(numeric))
    # column sums over the cells vanish: each implicit stage conserves volume and solute
    volume_weights = np.zeros(film.size)
    volume_weights[film.sl_w] = 1.0
    volume_weights[film.i_evaporated] = 1.0
    solute_weights = np.zeros(film.size)
    solute_weights[film.sl_m] = 1.0
    solute_weights[film.i_deposit] = 1.0
    scale = np.max(np.abs(jac))
    assert np.max(np.abs(volume_weights @ jac)) < 1e-14 * scale
    assert np.max(np.abs(solute_weights @ jac)) < 1e-14 * scale


def test_stiffness_rules_out_explicit_steps():
    """The largest eigenvalue of the film operator grows like n^4 / k_ev.

    At n = 64 and k_ev = 1e-3 it is above 1e8, so an explicit (Euler or Runge-Kutta)
    step must stay below ~1e-8 tau_ev: 1e8 steps to dry the drop. Going from n = 32 to 64
    multiplies it by 2^4 = 16 within a factor 1.5.
    """
    largest = []
    for n in (32, 64):
        film = ThinFilmPDE(PINNED, ThinFilmNumerics(n_cells=n))
        y = film.initial_state()
        jac = film.dense_jacobian(y, math.inf)[: film.nz : 2, : film.nz : 2]
        largest.append(np.max(np.abs(np.linalg.eigvals(jac))))
    assert largest[1] > 1e8
    assert 16 / 1.5 < largest[1] / largest[0] < 16 * 1.5


def test_pypde_explicit_solver_fails_where_ours_succeeds():
    """py-pde's explicit Euler on the pinned film blows up at a step ten times 2/lambda_max."""
    pde = pytest.importorskip("pde")
    from thinfilm.pypde import PinnedFilmPDE

    model = PinnedFilmPDE(PINNED, ThinFilmNumerics(n_cells=32))
    state = model.initial_field()
    lam = model.largest_rate()
    assert lam > 1e7  # measured 2.6e7 at n_cells = 32, k_ev = 1e-3
    try:
        with np.errstate(all="ignore"):
            result = model.solve(state, t_range=200 * 20.0 / lam, dt=20.0 / lam, solver="euler", tracker=None)
        blew_up = not np.all(np.isfinite(result.data)) or np.max(np.abs(result.data)) > 1e3 * np.max(state.data)
    except FloatingPointError:  # the film went negative and the kernel refused it
        blew_up = True
    assert blew_up
    # below the stability limit the same solver is fine, but covers only 1e-5 tau_ev in 200 steps
    stable = model.solve(state, t_range=200 * 0.5 / lam, dt=0.5 / lam, solver="euler", tracker=None)
    assert np.all(stable.data > 0)
    assert abs(stable.data.sum() / state.data.sum() - 1.0) < 1e-3


# ------------------------------------------------------------------------- pinned drop
@pytest.fixture(scope="module")
def pinned_run():
    return thinfilm.simulate(PINNED, volume_end=0.05, **FAST)


def test_pinned_drop_follows_the_analytic_solution(pinned_run):
    """alpha = inf: R = 1, V = 1 - t exactly (Eq. 3 with R = 1), theta = theta_0 (1 - t)."""
    ds = pinned_run
    t = ds["time"].values
    assert ds.attrs["outcome_name"] == "completed"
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
    (1 - 0.05^(1/2))^2 = 0.603 of a parabolic cap. The film holds 0.81 of it in the outer
    20 % at n_cells = 64 (first-order upwind transport smears the ring inwards by about
    sqrt(u dr t)); uniform spreading would put 0.36 there.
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
        ds = thinfilm.simulate(PINNED.replace(k_ev=k_ev), volume_end=0.45, **FAST)
        k = int(np.argmin(np.abs(ds["time"].values - 0.5)))
        deviation.append(float(ds["profile_deviation_l2"].values[k]))
    assert deviation[1] < deviation[0] / 5
    assert deviation[1] < 6e-3  # measured 4.7e-3 at n_cells=64


# ------------------------------------------------------------------------- stick-slip
def ring_radii(ds, count):
    return thinfilm.ring_table(ds)["radius_pin"].values[:count]


def test_stick_slip_matches_reduced_with_the_volume_angle():
    """With the apparent angle theta_0 V / R^3 the line obeys the reduced model's ODE exactly;
    the film's ring radii differ from `reduced.simulate` only by the time integration
    (measured 1.5e-4 at rtol=1e-5), and switches come in pairs at equal times."""
    scene = reduced.Scene(k_ev=1e-3)
    ds = thinfilm.simulate(scene, **FAST)
    reference = ring_radii(reduced.simulate(scene), 4)
    radii = ring_radii(ds, 4)
    assert radii.size == 4
    assert np.max(np.abs(radii / reference - 1.0)) < 1e-3
    assert ds.attrs["max_volume_error"] < 1e-9 and ds.attrs["max_solute_error"] < 1e-9
    switch = np.flatnonzero(np.diff(ds["state"].values) != 0)
    assert np.all(ds["time"].values[switch] == ds["time"].values[switch + 1])
    rings = thinfilm.ring_table(ds)
    assert np.all(rings["solute_fraction"].values > 0)


def test_failure_keeps_what_was_computed():
    """Uniform flux up to the line (cutoff 0) empties the line cell: a clear, located error."""
    with pytest.raises(thinfilm.ThinFilmError, match=r"t=\S+ tau_ev") as info:
        thinfilm.simulate(PINNED, cutoff_height=0.0, **FAST)
    err = info.value
    assert 0.0 < err.time < 1.0
    ds = err.dataset
    assert ds.attrs["outcome_name"] == "failed"
    assert ds["time"].values[-1] <= err.time
    partial = thinfilm.simulate(PINNED, cutoff_height=0.0, throw=False, **FAST)
    assert partial.attrs["outcome_name"] == "failed"
    assert partial.sizes["t"] > 10


def test_dataset_round_trips_through_netcdf(tmp_path, pinned_run):
    path = tmp_path / "run.nc"
    pinned_run.to_netcdf(path, engine="h5netcdf")
    import xarray as xr

    back = xr.open_dataset(path, engine="h5netcdf")
    assert reduced.Scene.from_attrs(back.attrs) == PINNED
    assert ThinFilmNumerics.from_attrs(back.attrs).n_cells == 64
    np.testing.assert_allclose(back["film_height"].values, pinned_run["film_height"].values)
    back.close()


def test_command_line_writes_dataset_and_figure(tmp_path, capsys):
    import argparse

    from thinfilm import cli

    parser = argparse.ArgumentParser()
    cli.register(parser.add_subparsers())
    args = parser.parse_args(
        ["thinfilm", "--n-cells", "32", "--alpha", "inf", "--theta-r", "0", "--volume-end", "0.5", "--out", str(tmp_path)]
    )
    assert args.func(args) == 0
    assert (tmp_path / "thinfilm.nc").stat().st_size > 0
    assert (tmp_path / "thinfilm.png").stat().st_size > 0
    assert "rings" in capsys.readouterr().out
    bad = parser.parse_args(["thinfilm", "--n-cells", "4", "--out", str(tmp_path)])
    with pytest.raises(ValueError, match="n_cells"):
        bad.func(bad)


# ------------------------------------------------------------------------- film-measured angles
@pytest.mark.parametrize("measure", ["fit", "local"])
def test_angle_rate_is_the_derivative_along_the_flow(measure):
    """grad theta . f (analytic) against a central difference of theta along f.

    Reference: central differences theta(y +- d f), d small; relative error ~1e-6."""
    film = ThinFilmPDE(reduced.Scene(k_ev=1e-3), ThinFilmNumerics(n_cells=32, angle=measure))
    y = film.initial_state()
    rng = np.random.default_rng(2)
    y[: film.nz : 2] *= 1 + 0.01 * rng.standard_normal(film.n)
    f = film.rhs(y, 0.0)
    delta = 1e-8
    numeric = (film.angle(y + delta * f) - film.angle(y - delta * f)) / (2 * delta)
    assert abs(film.angle_rate(y, 0.0) - numeric) < 1e-5 * max(1.0, abs(numeric))


@pytest.mark.parametrize("alpha", [100.0, math.inf])
def test_fit_angle_stick_slip_gives_clean_rings_near_reduced(alpha):
    """angle="fit": the line is driven by the parabola fitted to the interior, so the ring
    radii test the parabolic assumption instead of repeating the reduced model's ODE.

    Before the switching rule read the apparent angle in its rising-angle stick branch,
    this run unpinned just after every pinning (rings 6e-5 R0 apart). Reference:
    `reduced.simulate` of the same scene at k_ev = 1e-3. Measured first-four-ring
    differences 9.0e-3 (n_cells = 100) and 8.7e-3 (n_cells = 200) for alpha = 100, 9.2e-3
    for alpha = inf: converged to 3e-4, so the bound 1.5e-2 holds with margin, while the
    spurious rings missed it by 30 %.
    """
    scene = reduced.Scene(k_ev=1e-3, alpha=alpha)
    ds = thinfilm.simulate(scene, n_cells=100, angle="fit", progress=False)
    radii = ring_radii(ds, 6)
    reference = ring_radii(reduced.simulate(scene), 4)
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
        radii = ring_radii(ds, 2)
        reference = ring_radii(reduced.simulate(scene), 2)
        error.append(abs(radii[1] / reference[1] - 1.0))
    assert error[0] > 0.1
    assert error[1] < 2e-3
    assert error[1] < error[0] / 50


# ------------------------------------------------------------------------- deposit profile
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


@pytest.mark.parametrize("alpha", [100.0, math.inf])
def test_fit_angle_rings_within_two_percent_at_small_k_ev(alpha):
    """Issue check: at k_ev = 1e-4 the first four ring radii of angle="fit" agree with
    `reduced.simulate` within 2 %. Measured 9.6e-3 (alpha = 100; 9.6e-3 at n_cells = 200
    too) and 8.6e-3 (alpha = inf). Without the pin margin the first slip re-pinned 3e-3 R0
    inside the ring it had left (a 27 % miss on ring two)."""
    scene = reduced.Scene(k_ev=1e-4, alpha=alpha)
    ds = thinfilm.simulate(scene, n_cells=100, progress=False)
    radii = ring_radii(ds, 4)
    reference = ring_radii(reduced.simulate(scene), 4)
    assert radii.size == 4
    assert np.max(np.abs(radii / reference - 1.0)) < 0.02


# ------------------------------------------------------------------------- convergence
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
    across it, and the errors were not monotone (4.7e-4, 1.2e-4, 1.2e-4 at N = 32, 64, 128).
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


@pytest.mark.slow
def test_ring_radii_converge_with_the_grid():
    """Pinning radii of rings 2 and 3 (angle="fit", k_ev = 1e-3, cut-off 2e-2, rtol 1e-7)
    against N = 400: errors 3.7e-5, 1.6e-5, 8.8e-6 (ring 2) and 5.4e-5, 2.7e-5, 1.3e-5
    (ring 3) at N = 50, 100, 200 (measured), a fitted order near 1; the time error at
    this rtol is below 1e-6. Runs about 2 minutes."""
    scene = reduced.Scene(k_ev=1e-3)
    numerics = dict(cutoff_height=2e-2, rtol=1e-7, atol=1e-12, volume_end=0.05, progress=False)
    reference = ring_radii(thinfilm.simulate(scene, n_cells=400, **numerics), 3)
    sizes = np.array([50, 100, 200])
    errors = np.array(
        [np.abs(ring_radii(thinfilm.simulate(scene, n_cells=n, **numerics), 3) - reference)[1:] for n in sizes]
    )
    for ring in range(2):
        order = -np.polyfit(np.log(sizes), np.log(errors[:, ring]), 1)[0]
        assert 0.7 < order < 2.5
    assert np.max(errors[-1]) < 3e-5


# ------------------------------------------------------------------------- deposit against Eq. 11
def test_pinned_deposit_follows_eq11_while_the_drop_relaxes(pinned_run):
    """Solute left at the pinned line against Eq. 11, by which the solute from r0 > V^(1/4)
    has arrived: (1 - sqrt(V))^2 of it. Measured (n_cells = 64, k_ev = 1e-3): +5.6 %,
    +1.7 %, +0.2 %, -4.9 % at V = 0.6, 0.5, 0.4, 0.3 (first-order upwind transport runs a
    little ahead early on), then -34 % at V = 0.2: once the capillary relaxation time
    k_ev (theta_e / theta)^3 reaches the drying time left, the film thins in place instead
    of flowing to the line, and the reduced model's parabola no longer holds."""
    volume = pinned_run["volume"].values
    deposited = pinned_run["deposited_fraction"].values
    for v, bound in ((0.6, 0.08), (0.5, 0.03), (0.4, 0.01), (0.3, 0.07)):
        eq11 = (1.0 - math.sqrt(v)) ** 2
        assert abs(np.interp(-v, -volume, deposited) / eq11 - 1.0) < bound
    late = np.interp(-0.2, -volume, deposited) / (1.0 - math.sqrt(0.2)) ** 2 - 1.0
    assert late < -0.25


def test_pinned_deposit_approaches_reduced_as_k_ev_shrinks():
    """Final deposit (V = 0.01, n_cells = 100) on ten annuli against `reduced.deposit_profile`,
    which puts all the solute at the pinned line: the film's outer annulus holds 0.36, 0.50,
    0.61 of it at k_ev = 1e-3, 1e-4, 1e-5 (measured; the rest dried inside, see above) and
    the L1 difference of the annulus masses falls 1.27, 1.00, 0.79."""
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


# ------------------------------------------------------------------------- diagnostics
def test_diagnostics_at_every_output_time_shrink_with_k_ev():
    """Profile deviation from the same-volume parabola (max and L2), apparent against local
    and fitted angle, and the film's velocity against Eq. 11, at every output time, for a
    pinned drop while 0.5 <= V <= 0.9 (n_cells = 64). Measured at k_ev = 1e-3 / 1e-4:
    velocity 1.5e-2 / 1.4e-3, deviation max 5.8e-3 / 4.7e-4, L2 4.5e-3 / 3.5e-4, local
    angle 5.6e-2 / 5.5e-3, fitted angle 1.0e-2 / 8.2e-4 (relative): all O(k_ev), the
    lubrication correction to the parabola. The velocity comes from the cell balances of
    the interpolant (`ThinFilmPDE.film_velocity`); evaluated directly at interpolated
    states it was off by 50 times Eq. 11 at k_ev = 1e-5."""
    names = ("velocity_deviation", "profile_deviation_max", "profile_deviation_l2", "local", "fit")
    measured = []
    for k_ev in (1e-3, 1e-4):
        ds = thinfilm.simulate(PINNED.replace(k_ev=k_ev), volume_end=0.45, **FAST)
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


def test_ring_radii_helper_matches_the_ring_table():
    """`thinfilm.ring_radii` is `simulate` + `ring_table` with coarse output: the events are
    located exactly, so the radii are those of a finely sampled run to round-off; missing
    rings are NaN and a failure is returned as its message, not raised."""
    scene = reduced.Scene(k_ev=1e-3)
    radii, message = thinfilm.ring_radii(scene, rings=4, n_cells=48, volume_end=0.2)
    fine = ring_radii(thinfilm.simulate(scene, n_cells=48, volume_end=0.2, progress=False), 4)
    assert message.startswith("completed")
    np.testing.assert_allclose(radii[: fine.size], fine, rtol=1e-12)
    assert np.all(np.isnan(radii[fine.size :])) and fine.size < 4
    radii, message = thinfilm.ring_radii(PINNED, cutoff_height=0.0, n_cells=48)
    assert "t=" in message and radii[0] == 1.0


# ------------------------------------------------------------------------- speed
@pytest.mark.slow
def test_speed_targets():
    """Issue targets, measured side by side in one process: pinned drop at n_cells = 200 to
    V = 0.01 within 1 s (measured 0.85-1.2 s with the two cores shared), and the default
    stick-slip scene at n_cells = 200 through at least five rings within 10 s (measured
    3.5-5.2 s, six rings, angle="fit"). The bounds carry 50 % for a loaded machine."""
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


def test_late_depinning_into_a_thin_film_completes():
    """theta_R = 0.08, k_ev = 1e-3 (a scene of the paper's Fig. 3): the line depins when the
    drop is thin (V ~ 0.17) and recedes fast over a film of h ~ 1e-4. The grid-motion
    flux, limited to twice its donor cell's height, keeps the cells positive; unlimited,
    the cell next to the line emptied and the run failed at t = 0.84. With the apparent
    angle the second ring agrees with reduced (0.42149 both, measured)."""
    scene = reduced.Scene(k_ev=1e-3, theta_r=0.08)
    ds = thinfilm.simulate(scene, n_cells=100, angle="volume", progress=False)
    assert ds.attrs["outcome_name"] == "completed"
    radii = ring_radii(ds, 2)
    reference = ring_radii(reduced.simulate(scene), 2)
    assert radii.size == 2 and abs(radii[1] / reference[1] - 1.0) < 1e-3
    assert ds.attrs["max_volume_error"] < 1e-9 and ds.attrs["max_solute_error"] < 1e-9


@pytest.mark.parametrize("k_ev", [1e-4, 1e-3])
def test_local_angle_rings_near_reduced(k_ev):
    """angle="local" (slope at the line): first four rings against reduced, measured
    9.1e-3 (k_ev = 1e-4) and 1.02e-2 (1e-3) at n_cells = 100; the angle is grid dependent,
    so the bound is the issue's 2 %. Its switching rate is the step's secant: with
    grad theta . f the line never re-pinned after the first ring."""
    scene = reduced.Scene(k_ev=k_ev)
    ds = thinfilm.simulate(scene, n_cells=100, angle="local", progress=False)
    radii = ring_radii(ds, 4)
    reference = ring_radii(reduced.simulate(scene), 4)
    assert radii.size == 4
    assert np.max(np.abs(radii / reference - 1.0)) < 0.02
    assert np.min(-np.diff(radii)) > 0.05
