"""The multi-ring boundary of a sweep against Eq. 17, the phase diagram and the command line."""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr

import reduced
from reduced.phase import boundary_disagreement, plot_phase_diagram, simulated_critical_k_ev
from reduced.sweep import sweep
from comparisons.cli import main
from reduced.sweep_cli import parse_axis

matplotlib = pytest.importorskip("matplotlib")
matplotlib.use("Agg")

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def test_without_creep_the_boundary_is_eq17():
    """alpha = inf: the line cannot move in stick, which is Eq. 17's assumption."""
    ds = sweep(
        reduced.Scene(alpha=float("inf")),
        theta_r_ratio=np.linspace(0, 1, 25),
        k_ev=np.geomspace(1e-5, 1e-1, 25),
    )
    mismatch = (ds["ring_count"] >= 2) != (ds["multiring_theory"] == 1)
    assert int(mismatch.sum()) == 0  # a 200 x 200 map has none either
    assert boundary_disagreement(ds).sizes["point"] == 0
    # both kinds of point occur, so the comparison has a boundary to test
    assert 0 < int(ds["multiring_theory"].sum()) < ds["multiring_theory"].size


def test_with_creep_small_receding_angles_leave_eq17():
    """alpha = 100: the stuck line creeps inside R0 and depins where it cannot pin again."""
    ds = sweep(
        reduced.Scene(alpha=100.0),
        theta_r_ratio=np.linspace(0.0, 0.1, 41),
        k_ev=np.geomspace(1e-5, 1e-3, 21),
    )
    off = boundary_disagreement(ds)
    assert off.sizes["point"] >= 10
    assert (off["theta_r_ratio"] < 0.07).all()
    # Eq. 17 said multi-ring; the run gave one ring, because R_d < g(theta_R) (Eq. 19)
    assert (off["multiring_theory"] == 1).all() and (off["ring_count"] == 1).all()
    assert off["explained_by_creep"].all()
    assert (off["first_depinning_radius"] < 0.9).all()
    # elsewhere the boundary agrees with Eq. 17 within the grid spacing
    wide = ds.sel(theta_r_ratio=ds["theta_r_ratio"] >= 0.07)
    assert boundary_disagreement(wide, explain=False).sizes["point"] == 0


def test_phase_diagram_of_any_pair_of_axes(tmp_path):
    ds = sweep(
        reduced.Scene(),
        theta_r_ratio=np.linspace(0, 1, 6),
        k_ev=np.geomspace(1e-5, 1e-1, 5),
        alpha=[10.0, float("inf")],
    )
    ax = plot_phase_diagram(ds, x="k_ev", y="theta_r_ratio", alpha=np.inf)
    assert ax.get_xscale() == "log" and ax.get_yscale() == "linear"
    assert "alpha=inf" in ax.get_title()
    ax.figure.savefig(tmp_path / "a.png")
    ax = plot_phase_diagram(ds, x="alpha", y="theta_r_ratio")
    assert "k_ev=1e-05" in ax.get_title()
    for kwargs, words in [
        ({"x": "C"}, "x='C' is not an axis"),
        ({"x": "k_ev", "y": "k_ev"}, "both 'k_ev'"),
        ({"C": 3.0}, "are not axes"),
    ]:
        with pytest.raises(ValueError, match=words):
            plot_phase_diagram(ds, **kwargs)


# -- command line ------------------------------------------------------------------------------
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


def test_sweep_then_phase_diagram(tmp_path, capsys):
    store, png = tmp_path / "map.nc", tmp_path / "map.png"
    args = ["--axis", "theta_r_ratio=0:1:5", "--axis", "k_ev=log:1e-4:1e-2:4", "--alpha", "inf"]
    assert main(["sweep", *args, "--store", str(store), "--workers", "2", "--no-progress"]) == 0
    assert "20 points" in capsys.readouterr().out
    with xr.open_dataset(store) as ds:
        assert ds.sizes == {"theta_r_ratio": 5, "k_ev": 4, "ring": ds.sizes["ring"]}
        assert ds.attrs["scene_alpha"] == np.inf
        expected = sweep(
            reduced.Scene(alpha=float("inf")),
            theta_r_ratio=np.linspace(0, 1, 5),
            k_ev=np.geomspace(1e-4, 1e-2, 4),
        )
        xr.testing.assert_identical(ds.load(), expected)
    assert main(["phase-diagram", "--store", str(store), "--output", str(png)]) == 0
    assert png.read_bytes()[:8] == PNG_MAGIC
    # phase-diagram can run the sweep itself, here into memory
    png.unlink()
    assert main(["phase-diagram", "--axis", "k_ev=log:1e-4:1e-2:3", "--axis", "C=5,10", "--output", str(png)]) == 0
    assert png.read_bytes()[:8] == PNG_MAGIC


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


def test_creep_shifts_the_boundary_as_one_over_alpha():
    """The simulated critical k_ev: Eq. 17's for alpha = inf, below it by O(1/alpha) else."""
    scene = reduced.Scene(theta_r=0.1 * 0.4)
    predicted = reduced.theory.critical_k_ev(scene)
    exact = simulated_critical_k_ev(scene.replace(alpha=float("inf")), rtol=1e-8)
    assert exact == pytest.approx(predicted, rel=1e-6)
    shifts = [1.0 - simulated_critical_k_ev(scene.replace(alpha=a), rtol=1e-7) / predicted for a in (100.0, 1000.0)]
    assert 0.01 < shifts[0] < 0.05  # 2.7 %, less than a 200-point log grid's step (4.6 %)
    slope = np.log(shifts[1] / shifts[0]) / np.log(10.0)
    assert slope == pytest.approx(-1.0, abs=0.1)
