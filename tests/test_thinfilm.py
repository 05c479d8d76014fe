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
FAST = dict(n_cells=64, rtol=1e-5, atol=1e-9, progress=False)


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
