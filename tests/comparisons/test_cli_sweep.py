"""The ``sweep`` and ``phase-diagram`` commands: axis syntax, results, bad input."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
import xarray as xr

import reduced
from comparisons.cli import main
from comparisons.cli.sweep import parse_axis
from reduced.sweeps.checksum import CHECKSUM_ATTR


def test_axis_specs():
    name, values = parse_axis("k_ev=log:1e-5:1e-1:5")
    assert name == "k_ev"
    np.testing.assert_array_equal(values, np.geomspace(1e-5, 1e-1, 5))
    np.testing.assert_array_equal(parse_axis("theta_r_ratio=0:1:3")[1], [0.0, 0.5, 1.0])
    np.testing.assert_array_equal(parse_axis("alpha=1,10,inf")[1], [1.0, 10.0, np.inf])
    assert parse_axis("friction=two-state,constant")[1] == ["two-state", "constant"]
    # angles as their options take them: with units, or a bare number in rad
    np.testing.assert_allclose(parse_axis("theta_r=10deg,0.2")[1], [np.pi / 18, 0.2], rtol=1e-15)
    np.testing.assert_allclose(parse_axis("theta_e=0:20deg:3")[1], [0.0, np.pi / 18, np.pi / 9], rtol=1e-15)
    with pytest.raises(ValueError, match=r"--axis theta_r='10kg' has \[mass\]"):
        parse_axis("theta_r=10kg")
    for bad in ("k_ev", "k_ev=", "k_ev=log:0:1:3", "k_ev=1:2:x", "k_ev=1:2", "k_ev=a,b", "k_ev=0:1:0", "k_ev=1deg"):
        with pytest.raises(ValueError, match="--axis"):
            parse_axis(bad)


def test_sweep_then_phase_diagram(tmp_path, capsys, drawn):
    store, png = tmp_path / "map.nc", tmp_path / "map.png"
    args = ["--axis", "theta_r_ratio=0:1:5", "--axis", "k_ev=log:1e-4:1e-2:4", "--alpha", "inf"]
    assert main(["sweep", *args, "--store", str(store), "--workers", "2", "--no-progress"]) == 0
    assert "20 reduced scenes" in capsys.readouterr().out
    with xr.open_dataset(store) as ds:
        assert ds.sizes == {"theta_r_ratio": 5, "k_ev": 4, "ring": ds.sizes["ring"]}
        assert ds.attrs["scene_alpha"] == np.inf
        expected = reduced.sweep(
            reduced.Scene(alpha=float("inf")),
            theta_r_ratio=np.linspace(0, 1, 5),
            k_ev=np.geomspace(1e-4, 1e-2, 4),
        )
        xr.testing.assert_identical(ds.load(), expected)
    assert main(["phase-diagram", "--store", str(store), "--output", str(png)]) == 0
    drawn(png)
    # phase-diagram can run the sweep itself, here into memory
    png.unlink()
    assert main(["phase-diagram", "--axis", "k_ev=log:1e-4:1e-2:3", "--axis", "C=5,10", "--output", str(png)]) == 0
    drawn(png)


@pytest.mark.parametrize(
    "argv, words",
    [
        (["sweep", "--axis", "theta_x=0:1:3", "--store", "s.nc"], "unknown sweep axis 'theta_x'"),
        (["sweep", "--axis", "k_ev=0:1:3", "--store", "s.nc"], "k_ev=0.0 is outside"),
        (["sweep", "--store", "s.nc"], "at least one --axis"),
        (["sweep", "--axis", "k_ev=1e-3", "--axis", "k_ev=1e-4", "--store", "s.nc"], "given twice"),
        (["sweep", "--axis", "k_ev=1e-3", "--theta-r", "0.5", "--store", "s.nc"], "theta_r=0.5"),
        (["phase-diagram", "--store", "missing.nc", "--output", "m.png"], "does not exist"),
    ],
)
def test_bad_command_lines_are_one_line_and_exit_2(argv, words, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert words in err and err.count("\n") == 1
    assert not (tmp_path / "s.nc").exists()


def test_unreachable_scheduler_on_the_command_line(tmp_path, capsys):
    pytest.importorskip("distributed")
    argv = ["sweep", "--axis", "k_ev=1e-3", "--store", str(tmp_path / "s.nc"), "--scheduler", "tcp://127.0.0.1:9"]
    assert main([*argv, "--timeout", "1"]) == 1
    assert "no dask scheduler answered at 'tcp://127.0.0.1:9' within 1 s" in capsys.readouterr().err


def test_a_scheduler_that_is_not_an_address_is_one_line_without_noise(tmp_path):
    result = subprocess.run(
        [sys.executable, "-m", "comparisons.cli", "sweep", "--axis", "k_ev=1e-3", "--store", str(tmp_path / "s.nc"),
         "--scheduler", "not an address"],
        capture_output=True, text=True,
    )  # fmt: skip
    assert result.returncode == 2
    assert result.stderr.strip().splitlines() == [
        "multiring sweep: error: scheduler='not an address' must be an address like 'tcp://host:8786' or a"
        " distributed.Client"
    ]


def test_a_locked_store_is_one_line_with_its_exit_status(tmp_path, capsys):
    from comparisons.cli import EXIT_STORE
    from reduced.sweeps.grid import make_grid
    from reduced.sweeps.results import _grid_dataset
    from reduced.sweeps.store import SweepStore

    store = tmp_path / "s.nc"
    argv = ["sweep", "--axis", "k_ev=1e-3", "--store", str(store), "--no-progress"]
    grid = _grid_dataset(make_grid(reduced.Scene(), {"k_ev": [1e-3]}), reduced.Numerics(), reduced.run_summary, 128)
    holder = SweepStore(store, grid)
    holder.open()
    try:
        assert main(argv) == EXIT_STORE
    finally:
        holder.close()
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith("multiring sweep: another process is running a sweep into")
    assert "Traceback" not in "".join(err)


# -- the thin film through the engine ------------------------------------------------------------
#: a small, cheap film (0.1 to 0.5 s a scene): 16 cells to V = 0.5
FILM = dict(n_cells=16, volume_end=0.5)
FILM_ARGS = ["--model", "thinfilm", "--n-cells", "16", "--volume-end", "0.5"]
FILM_AXES = ["--axis", "k_ev=1e-3,1e-2", "--axis", "theta_r=0.1,0.3"]
#: the film's run times, which differ from run to run: every other variable is compared bit for bit
TIMINGS = ("wall_time", "cpu_time")


def assert_same_film_bits(a: xr.Dataset, b: xr.Dataset):
    """Every variable but the run times bit for bit, and every attribute but the checksum (which covers the times)."""
    a, b = a.drop_vars(TIMINGS), b.drop_vars(TIMINGS)
    a.attrs.pop(CHECKSUM_ATTR), b.attrs.pop(CHECKSUM_ATTR)
    assert a.identical(b)
    for name in a.variables:
        if a[name].dtype.kind in "fiu":
            assert a[name].values.tobytes() == b[name].values.tobytes(), name


def test_sweep_of_the_thin_film_on_the_command_line(tmp_path, capsys):
    """``multiring sweep --model thinfilm``: each scene's values are those of the film run on its own."""
    from comparisons.agreement import ThinFilmSweepModel

    store = tmp_path / "film.nc"
    assert main(["sweep", *FILM_ARGS, *FILM_AXES, "--store", str(store), "--workers", "2", "--no-progress"]) == 0
    captured = capsys.readouterr()
    assert "sweeping 4 thinfilm scenes" in captured.err and "4 thinfilm scenes in" in captured.out
    model = ThinFilmSweepModel(angle="fit", **FILM)
    with xr.open_dataset(store) as ds:
        assert ds.attrs["model"] == "thinfilm" and ds.attrs["numerics_n_cells"] == 16
        assert {"max_profile_deviation", "steps", "volume_error", "solute_error", *TIMINGS} <= set(ds.data_vars)
        for k_ev in (1e-3, 1e-2):
            for theta_r in (0.1, 0.3):
                alone = model(reduced.Scene(k_ev=k_ev, theta_r=theta_r))
                at = ds.sel(k_ev=k_ev, theta_r=theta_r)
                assert at["outcome"] == alone["outcome"]
                assert str(at["outcome_message"].values) == alone["outcome_message"]
                assert at["steps"] == alone["steps"] and at["max_profile_deviation"] == alone["max_profile_deviation"]
                radii = at["radius_pin"].values[: alone["radius_pin"].size]
                assert radii.tobytes() == alone["radius_pin"].tobytes()


def test_a_film_sweep_shows_the_model_and_counts_scenes(tmp_path, capsys):
    from comparisons.agreement import ThinFilmSweepModel

    reduced.sweep(k_ev=[1e-2], theta_r=[0.1, 0.3], model=ThinFilmSweepModel(**FILM), workers=1, progress=True)
    err = capsys.readouterr().err
    assert "thinfilm sweep" in err and "2/2" in err and "scene/s" in err

    class Bar:  # a bar of the caller's (the report's stage bar) is told the scenes as they finish
        counts = []

        def update(self, n):
            self.counts.append(n)

    reduced.sweep(k_ev=[1e-2], theta_r=[0.1, 0.3], model=ThinFilmSweepModel(**FILM), workers=1, progress=Bar())
    assert Bar.counts == [1, 1] and capsys.readouterr().err == ""


@pytest.mark.slow
def test_a_film_sweep_killed_resumes_to_the_same_bits_and_dask_gives_them_too(tmp_path):
    """SIGKILL in the middle (two scenes saved), resumed; then the same sweep on a LocalCluster."""
    import os
    import signal
    import time
    from pathlib import Path

    from comparisons.agreement import ThinFilmSweepModel
    from reduced.sweeps import journal_path

    distributed = pytest.importorskip("distributed")
    store = tmp_path / "film.nc"
    axes = dict(k_ev=np.geomspace(1e-3, 1e-2, 3), theta_r=np.linspace(0.1, 0.3, 3))
    script = (
        "import numpy as np, reduced, reduced.sweeps.driver as d\n"
        "from comparisons.agreement import ThinFilmSweepModel\n"
        "d.SAVE_INTERVAL = 0.0\n"
        f"reduced.sweep(model=ThinFilmSweepModel(n_cells=16, volume_end=0.5), store={str(store)!r}, workers=2,"
        " progress=False, k_ev=np.geomspace(1e-3, 1e-2, 3), theta_r=np.linspace(0.1, 0.3, 3))\n"
    )
    root = Path(__file__).parents[2]
    env = {**os.environ, "PYTHONPATH": str(root)}
    proc = subprocess.Popen([sys.executable, "-c", script], cwd=root, env=env, start_new_session=True)
    deadline = time.monotonic() + 120
    while len(list(journal_path(store).glob("part-*.nc"))) < 2:
        assert proc.poll() is None, "the sweep ended before it could be killed"
        assert time.monotonic() < deadline
        time.sleep(0.02)
    os.killpg(proc.pid, signal.SIGKILL)  # the parent and its workers at once
    proc.wait()
    assert not store.exists()
    model = ThinFilmSweepModel(**FILM)
    resumed = reduced.sweep(model=model, store=store, workers=2, progress=False, **axes).load()
    uninterrupted = reduced.sweep(model=model, workers=1, progress=False, **axes)
    assert_same_film_bits(resumed, uninterrupted)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0") as cluster:
        on_dask = reduced.sweep(model=model, scheduler=cluster.scheduler_address, progress=False, **axes)
    assert_same_film_bits(on_dask, uninterrupted)


def test_a_failing_film_scene_is_kept_with_its_outcome_and_the_rest_go_on():
    """A film that runs out of steps (max_steps=50) keeps that outcome and message; the others complete."""
    from comparisons.agreement import ThinFilmSweepModel

    ds = reduced.sweep(scenes=[reduced.Scene(k_ev=1e-2, theta_r=0.1)], model=ThinFilmSweepModel(**FILM), workers=1,
                       progress=False)  # fmt: skip
    short = reduced.sweep(scenes=[reduced.Scene(k_ev=1e-2, theta_r=0.1), reduced.Scene(k_ev=1e-2, theta_r=0.3)],
                          model=ThinFilmSweepModel(max_steps=50, **FILM), workers=1, progress=False)  # fmt: skip
    assert ds["outcome"].item() == reduced.Outcome.COMPLETED
    assert (short["outcome"] == reduced.Outcome.MAX_STEPS).all()
    assert all("steps" in str(m) for m in short["outcome_message"].values)


@pytest.mark.slow
def test_a_film_store_from_the_command_line_is_the_validity_maps_and_is_not_run_again(tmp_path, monkeypatch, capsys):
    """`multiring sweep --model thinfilm` over (k_ev, theta_r) makes the store `validity_map` (and the report) reads."""
    from comparisons import agreement
    from comparisons.report.settings import ReportSettings

    store = tmp_path / "film.nc"
    assert main(["sweep", *FILM_ARGS, "--angle", "fit", *FILM_AXES, "--store", str(store), "--no-progress"]) == 0
    expected = agreement.validity_map([1e-3, 1e-2], [0.1, 0.3], workers=1, **FILM)

    def no_run(self, scene):
        raise AssertionError("a film was run again")

    monkeypatch.setattr(agreement.ThinFilmSweepModel, "__call__", no_run)
    from_store = agreement.validity_map([1e-3, 1e-2], [0.1, 0.3], store=store, **FILM)
    xr.testing.assert_identical(from_store, expected)
    with pytest.raises(ValueError, match="holds a different sweep"):  # other settings: refused, not mixed
        agreement.validity_map([1e-3, 1e-2], [0.1, 0.3], store=store, n_cells=24, volume_end=0.5)
    full = ReportSettings.full()
    assert len(full.map_k_ev) >= 24 and len(full.map_theta_r) >= 24


def test_a_film_sweep_to_a_convergence_target_stores_the_error_estimates(tmp_path, capsys):
    """``--target``: each scene refined by `thinfilm.converge`, its estimates stored; the same as converge alone."""
    import thinfilm

    store = tmp_path / "converged.nc"
    args = ["sweep", *FILM_ARGS, "--target", "1e-3", "--budget", "20", "--axis", "k_ev=1e-3", "--axis", "theta_r=0.3"]
    assert main([*args, "--store", str(store), "--workers", "1", "--no-progress"]) == 0
    assert "1 thinfilm-converged scenes in" in capsys.readouterr().out
    with xr.open_dataset(store) as ds:
        assert ds.attrs["model"] == "thinfilm-converged" and ds.attrs["film_target"] == 1e-3
        assert ds["ring_radius_error"].dims == ("k_ev", "theta_r", "convergence_ring")
        alone = thinfilm.converge(reduced.Scene(k_ev=1e-3, theta_r=0.3), ("ring_radius",), target=1e-3, budget=20.0,
                                  angle="fit", **FILM)  # fmt: skip
        radius = alone.quantities["ring_radius"]
        assert radius.measured.sum() >= 2  # a second ring to estimate
        count = min(4, radius.finest.size)
        expected = np.where(radius.measured, radius.error, np.nan)[:count]
        np.testing.assert_array_equal(ds["ring_radius_error"].values[0, 0, :count], expected)
        assert ds["largest_relative_error"].item() == alone.largest_relative_error
        assert ds["finest_n_cells"].item() == alone.n_cells[-1] and ds["convergence_levels"].item() == len(
            alone.n_cells
        )
        np.testing.assert_array_equal(ds["radius_pin"].values[0, 0, :count], reduced.ring_table(alone.dataset)
                                      .radius_pin.values[:count])  # fmt: skip
    assert main(["sweep", *FILM_ARGS, "--target", "2", "--axis", "k_ev=1e-3", "--out", str(tmp_path)]) == 2
    assert "target=2" in capsys.readouterr().err
    assert main(["sweep", "--target", "1e-3", "--axis", "k_ev=1e-3", "--out", str(tmp_path)]) == 2
    assert "--target 0.001 refines the thin film: give it with --model thinfilm" in capsys.readouterr().err
