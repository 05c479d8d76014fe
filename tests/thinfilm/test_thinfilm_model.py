"""The thin film's public API: model vs numerics, keywords, attributes, outcomes."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
import xarray as xr

import reduced
import thinfilm
from reduced.contract import STATE_STICK, Outcome
from thinfilm import ThinFilmModel, ThinFilmNumerics
from thinfilm.film import ThinFilmPDE
from thinfilm.plotting import plot_run
from thinfilm.rosenbrock import RosenbrockError, RosenbrockSolver

PINNED = reduced.Scene(k_ev=1e-3, alpha=math.inf, theta_r=0.0)
FAST = {"n_cells": 64, "rtol": 1e-5, "atol": 1e-9, "progress": False, "angle": "volume"}


# ------------------------------------------------------------------------- validation
@pytest.mark.parametrize(
    "cls, field, value",
    [
        (ThinFilmNumerics, "n_cells", 8),
        (ThinFilmNumerics, "n_cells", 100.5),
        (ThinFilmNumerics, "volume_end", 1.0),
        (ThinFilmNumerics, "max_steps", 0),
        (ThinFilmNumerics, "method", "ros4"),
        (ThinFilmModel, "cutoff_height", -1e-3),
        (ThinFilmModel, "angle", "tangent"),
        (ThinFilmModel, "evaporation", "flat"),
        (ThinFilmModel, "peclet", 0.0),
        (ThinFilmModel, "fit_extent", 0.0),
    ],
)
def test_bad_fields_are_refused_naming_the_field(cls, field, value):
    with pytest.raises(ValueError, match=field):
        cls(**{field: value})
    with pytest.raises(ValueError, match=field):  # the same words through simulate's keywords
        thinfilm.simulate(PINNED, progress=False, **{field: value})


def test_bad_scene_is_refused():
    with pytest.raises(ValueError, match="scene"):
        thinfilm.simulate({"k_ev": 1e-3})
    with pytest.raises(ValueError, match="theta_r"):
        thinfilm.simulate(reduced.Scene(theta_r=0.5))


def test_objects_of_the_wrong_kind_are_refused_naming_the_argument():
    with pytest.raises(ValueError, match=r"^numerics="):
        thinfilm.simulate(PINNED, numerics=ThinFilmModel())
    with pytest.raises(ValueError, match=r"^model="):
        thinfilm.simulate(PINNED, model=ThinFilmNumerics())
    with pytest.raises(ValueError, match=r"^model="):
        thinfilm.ring_radii(PINNED, model={"angle": "fit"})


def test_an_unknown_keyword_is_named_with_the_allowed_ones():
    with pytest.raises(ValueError, match="unknown keyword 'n_cell'") as info:
        thinfilm.simulate(PINNED, n_cell=100)
    message = str(info.value)
    for allowed in ("n_cells", "rtol", "max_steps", "angle", "cutoff_height", "peclet"):
        assert repr(allowed) in message
    with pytest.raises(ValueError, match="unknown keyword 'angel'"):
        thinfilm.ring_radii(PINNED, angel="fit")


def test_keywords_set_fields_of_either_object_without_a_warning():
    """``simulate(scene, n_cells=..., angle=...)`` is the convenient API: no warning, and the
    run records each keyword under its object's prefix."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ds = thinfilm.simulate(PINNED, n_cells=32, angle="local", volume_end=0.9, progress=False)
    assert ds.attrs["film_angle"] == "local"
    assert ds.attrs["numerics_n_cells"] == 32 and ds.sizes["cell"] == 32
    # keywords apply over the objects given
    ds = thinfilm.simulate(
        PINNED, model=ThinFilmModel(angle="fit", peclet=10.0), numerics=ThinFilmNumerics(n_cells=40),
        angle="volume", volume_end=0.9, progress=False,
    )  # fmt: skip
    assert ds.attrs["film_angle"] == "volume" and ds.attrs["film_peclet"] == 10.0
    assert ds.attrs["numerics_n_cells"] == 40 and ds.attrs["numerics_volume_end"] == 0.9


def test_model_fields_are_not_numerics():
    """What is solved is the model's: ThinFilmNumerics has no field of ThinFilmModel."""
    with pytest.raises(TypeError, match="angle"):
        ThinFilmNumerics(angle="volume", n_cells=32)
    assert not set(ThinFilmModel.__dataclass_fields__) & set(ThinFilmNumerics.__dataclass_fields__)


# ------------------------------------------------------------------------- attributes and outcome
def test_attributes_record_model_numerics_provenance_and_outcome(pinned_run):
    """The same provenance and outcome attributes as `reduced.simulate`, the model under
    film_*, the numerics under numerics_*, and no model field among the numerics."""
    attrs = pinned_run.attrs
    reduced_attrs = reduced.simulate(PINNED).attrs
    for key in ("model", "title", "multiring_version", "versions", "C_source", "units",
                "outcome", "outcome_name", "outcome_message"):  # fmt: skip
        assert key in attrs and key in reduced_attrs
    assert attrs["model"] == "thinfilm"
    assert "py-pde=" in attrs["versions"] and "scipy=" in attrs["versions"]
    assert attrs["C_source"] == reduced_attrs["C_source"]
    assert Outcome(attrs["outcome"]) is Outcome.COMPLETED
    assert attrs["outcome_name"] == Outcome.COMPLETED.label == reduced_attrs["outcome_name"]
    assert attrs["outcome_message"].startswith(Outcome.COMPLETED.message)
    assert attrs["film_angle"] == "volume"
    assert "numerics_angle" not in attrs
    assert ThinFilmModel.from_attrs(attrs) == ThinFilmModel(angle="volume")
    numerics_keys = {key[len("numerics_") :] for key in attrs if key.startswith("numerics_")}
    assert numerics_keys == {"n_cells", "rtol", "atol", "volume_end", "output_interval", "max_steps", "method"}
    assert {key for key in attrs if key.startswith("scene_")} == {k for k in reduced_attrs if k.startswith("scene_")}


def test_a_run_out_of_steps_records_max_steps():
    scene = reduced.Scene(k_ev=1e-3)
    ds = thinfilm.simulate(scene, n_cells=48, max_steps=20, throw=False, progress=False)
    assert Outcome(ds.attrs["outcome"]) is Outcome.MAX_STEPS
    assert ds.attrs["outcome_name"] == "max_steps"
    assert ds.attrs["outcome_message"].startswith(Outcome.MAX_STEPS.message)
    assert ds.attrs["steps"] == 20
    with pytest.raises(thinfilm.ThinFilmError, match=r"max_steps.* at t=\S+ tau_ev") as info:
        thinfilm.simulate(scene, n_cells=48, max_steps=20, progress=False)
    assert info.value.outcome is Outcome.MAX_STEPS
    assert Outcome(info.value.dataset.attrs["outcome"]) is Outcome.MAX_STEPS


def test_failure_keeps_what_was_computed():
    """Uniform flux up to the line (cutoff 0) empties the line cell: the step size collapses,
    a clear, located error with the shared outcome STEP_TOO_SMALL."""
    with pytest.raises(thinfilm.ThinFilmError, match=r"t=\S+ tau_ev") as info:
        thinfilm.simulate(PINNED, cutoff_height=0.0, **FAST)
    err = info.value
    assert err.outcome is Outcome.STEP_TOO_SMALL
    assert 0.0 < err.time < 1.0
    assert err.state.shape == (2 * 64 - 1 + 4,)  # the film's state vector: cells, then R, V, E, D
    ds = err.dataset
    assert ds.attrs["outcome_name"] == "step_too_small"
    assert not Outcome(ds.attrs["outcome"]).succeeded
    assert ds["time"].values[-1] <= err.time
    partial = thinfilm.simulate(PINNED, cutoff_height=0.0, throw=False, **FAST)
    assert Outcome(partial.attrs["outcome"]) is Outcome.STEP_TOO_SMALL
    assert partial.sizes["t"] > 10


def test_a_non_finite_state_is_reported_as_non_finite():
    """The solver maps a state that is no longer finite onto Outcome.NON_FINITE (a stand-in
    integrator whose step returns NaN: no real run of the film is known to get there)."""
    film = ThinFilmPDE(PINNED, ThinFilmModel(angle="volume"), ThinFilmNumerics(n_cells=16))
    solver = RosenbrockSolver(film)
    solver.make_stepper(film.get_initial_state())

    class NaNIntegrator:
        t = t_old = 0.25
        y = np.full(film.size, np.nan)
        n_rejected = 0

        def step(self):
            return self.t

    solver.integrator = NaNIntegrator()
    with pytest.raises(RosenbrockError, match="non-finite at t=0.25 tau_ev") as info:
        solver._step()
    assert info.value.outcome is Outcome.NON_FINITE and info.value.time == 0.25
    assert solver.system.mode == STATE_STICK


def test_dataset_round_trips_through_netcdf(tmp_path, pinned_run):
    path = tmp_path / "run.nc"
    pinned_run.to_netcdf(path, engine="h5netcdf")
    back = xr.open_dataset(path, engine="h5netcdf")
    assert reduced.Scene.from_attrs(back.attrs) == PINNED
    assert ThinFilmNumerics.from_attrs(back.attrs).n_cells == 64
    assert ThinFilmModel.from_attrs(back.attrs) == ThinFilmModel(angle="volume")
    assert back.attrs["outcome"] == Outcome.COMPLETED
    np.testing.assert_allclose(back["film_height"].values, pinned_run["film_height"].values)
    back.close()


def test_the_figure_names_the_scene(pinned_run, tmp_path):
    fig = plot_run(pinned_run, tmp_path / "run.png")
    title = fig.get_suptitle()
    assert r"$\theta_R$ = 0" in title and r"$k_\mathrm{ev}$ = 0.001" in title and r"$\alpha$ = inf" in title
    assert "angle = volume" in title and "64 cells" in title
    assert (tmp_path / "run.png").stat().st_size > 0


def test_the_figure_draws_the_reduced_model_over_the_film(pinned_run):
    ours = reduced.simulate(PINNED)
    profile = reduced.deposit_profile(ours, np.linspace(0, 1, 101))
    fig = plot_run(pinned_run, reduced=ours, reduced_deposit=profile)
    by_title = {ax.get_title(): ax for ax in fig.axes}
    line = by_title["Contact line"]
    labels = [text.get_text() for text in line.get_legend().get_texts()]
    assert labels == ["thin film", "reduced model"]
    np.testing.assert_array_equal(line.lines[1].get_xdata(), ours["time"].values)
    deposit = by_title["Deposit (annulus means)"]
    np.testing.assert_array_equal(deposit.lines[1].get_ydata(), profile.values)
    # the times in the profile legend carry their unit in the legend's title
    assert "tau" in by_title["Film height"].get_legend().get_title().get_text()
    bare = plot_run(pinned_run)
    assert len({ax.get_title(): ax for ax in bare.axes}["Contact line"].lines) == 1


def test_command_line_writes_dataset_and_figure(tmp_path, capsys):
    from comparisons.cli import main

    argv = ["thinfilm", "--n-cells", "32", "--alpha", "inf", "--theta-r", "0", "--volume-end", "0.5"]
    assert main([*argv, "--out", str(tmp_path)]) == 0
    assert (tmp_path / "thinfilm.nc").stat().st_size > 0
    assert (tmp_path / "thinfilm.png").stat().st_size > 0
    assert "rings" in capsys.readouterr().out
    assert main(["thinfilm", "--n-cells", "4", "--out", str(tmp_path)]) == 2
    assert "n_cells" in capsys.readouterr().err


# ------------------------------------------------------------------------- ring_radii
def pinning_radii(ds, count):
    """The first `count` pinning radii (R0) of a run's ring table."""
    return thinfilm.ring_table(ds)["radius_pin"].values[:count]


def test_ring_radii_helper_matches_the_ring_table():
    """`thinfilm.ring_radii` is `simulate` + `ring_table` with coarse output: the events are
    located exactly, so the radii are those of a finely sampled run to round-off; missing
    rings are NaN and a failure is returned as its message, not raised."""
    scene = reduced.Scene(k_ev=1e-3)
    radii, message = thinfilm.ring_radii(scene, rings=4, n_cells=48, volume_end=0.2)
    fine = pinning_radii(thinfilm.simulate(scene, n_cells=48, volume_end=0.2, progress=False), 4)
    assert message.startswith("completed")
    np.testing.assert_allclose(radii[: fine.size], fine, rtol=1e-12)
    assert np.all(np.isnan(radii[fine.size :])) and fine.size < 4
    radii, message = thinfilm.ring_radii(PINNED, cutoff_height=0.0, n_cells=48)
    assert "t=" in message and radii[0] == 1.0
    # a model object is used as given
    by_model, _ = thinfilm.ring_radii(scene, rings=4, model=ThinFilmModel(angle="volume"), n_cells=48, volume_end=0.2)
    by_keyword, _ = thinfilm.ring_radii(scene, rings=4, angle="volume", n_cells=48, volume_end=0.2)
    np.testing.assert_array_equal(by_model, by_keyword)


def test_hostile_arguments_are_refused_by_name():
    # an output interval that would grow without bound, and a reduced Dataset given to the film's deposit
    with pytest.raises(ValueError, match="output_interval=5e-324"):
        ThinFilmNumerics(output_interval=5e-324)
    with pytest.raises(ValueError, match="model='reduced'"):
        thinfilm.deposit_profile(reduced.simulate(reduced.Scene()), [0.0, 1.0])
    with pytest.raises(TypeError, match="thinfilm.simulate"):
        thinfilm.cumulative_deposit(None, [0.5])
