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


def test_axis_specs():
    name, values = parse_axis("k_ev=log:1e-5:1e-1:5")
    assert name == "k_ev"
    np.testing.assert_array_equal(values, np.geomspace(1e-5, 1e-1, 5))
    np.testing.assert_array_equal(parse_axis("theta_r_ratio=0:1:3")[1], [0.0, 0.5, 1.0])
    np.testing.assert_array_equal(parse_axis("alpha=1,10,inf")[1], [1.0, 10.0, np.inf])
    assert parse_axis("friction=two-state,constant")[1] == ["two-state", "constant"]
    for bad in ("k_ev", "k_ev=", "k_ev=log:0:1:3", "k_ev=1:2:x", "k_ev=1:2", "k_ev=a,b", "k_ev=0:1:0"):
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
