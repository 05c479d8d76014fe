"""A real drop from the command line: SI quantities with units in, SI and paper units out."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from comparisons.cli import main

ROOT = Path(__file__).resolve().parents[2]
WATER = [
    "--radius", "1mm", "--viscosity", "1mPa.s", "--surface-tension", "72mN/m",
    "--drying-time", "10min", "--cutoff-length", "1nm", "--theta-e", "0.4", "--theta-r", "0.2",
]  # fmt: skip


def run_cli(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "comparisons.cli", *args], capture_output=True, text=True, cwd=cwd)


def test_water_drop_end_to_end(tmp_path):
    result = run_cli("run", *WATER, "--out", str(tmp_path), "--no-figure")
    assert result.returncode == 0, result.stderr
    assert result.stderr == ""  # pinned truly: no creep warning
    with xr.open_dataset(tmp_path / "rings.nc") as rings, xr.open_dataset(tmp_path / "rings_si.nc") as si:
        assert 5 <= int(rings.ring_count) < int(rings.stick_phase_count)
        np.testing.assert_array_equal(si.radius_pin.values, rings.radius_pin.values * 1e-3)
        assert si.radius_pin.attrs["units"] == "m"
        assert rings.attrs["scale_R0_m"] == 1e-3 and rings.attrs["scene_alpha"] == np.inf
        second_um = float(rings.radius_pin[1]) * 1e3  # R0 = 1 mm = 1000 um
    # the table prints the radii in um beside the paper units, and the drop's numbers
    assert f"{second_um:.4g} um" in result.stdout
    assert "dries in 10 min" in result.stdout and "visible rings" in result.stdout


def test_a_creeping_stick_friction_warns_in_one_line(tmp_path):
    result = run_cli("run", *WATER, "--alpha", "100", "--out", str(tmp_path), "--no-figure")
    assert result.returncode == 0
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "warning: alpha=100 is below the pinning threshold" in lines[0]


def test_a_drop_wider_than_its_capillary_length_warns_in_one_line(tmp_path, capsys):
    # in this process: the warning's one line is `main`'s (the creeping line's test above runs a process)
    wide = [*WATER[:1], "5mm", *WATER[2:]]
    assert main(["run", *wide, "--out", str(tmp_path), "--no-figure"]) == 0
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and "warning: radius 5 mm is 1.84 capillary lengths" in lines[0]
    assert main(["run", *wide, "--density", "1kg/m^3", "--out", str(tmp_path), "--no-figure"]) == 0
    assert capsys.readouterr().err == ""  # l_c = 86 mm
    with xr.open_dataset(tmp_path / "run.nc") as run:
        assert run.attrs["drop_density"] == 1.0


def test_a_drop_file_gives_the_same_drop(tmp_path):
    drop = tmp_path / "drop.toml"
    drop.write_text(
        'radius = "1mm"\nviscosity = "1mPa.s"\nsurface_tension = "72mN/m"\ndrying_time = "10min"\n'
        'cutoff_length = "1nm"\ntheta_e = 0.4\ntheta_0 = 0.4\ntheta_r = 0.2\n'
    )
    assert main(["run", "--drop", str(drop), "--out", str(tmp_path / "a"), "--no-figure"]) == 0
    assert main(["run", *WATER, "--out", str(tmp_path / "b"), "--no-figure"]) == 0
    with xr.open_dataset(tmp_path / "a" / "rings.nc") as a, xr.open_dataset(tmp_path / "b" / "rings.nc") as b:
        xr.testing.assert_identical(a.load(), b.load())


@pytest.mark.parametrize(
    "args, words",
    [
        (["--radius", "5kg"], "radius='5kg' has [mass]; give a length such as 1mm"),
        (["--radius", "1"], "radius='1' has no units"),
        (["--viscosity", "1 m/s"], "viscosity='1 m/s' has"),
        (["--drying-time", "soon"], "drying_time='soon' has no number"),
        (["--k-ev", "1e-3"], "--k-ev is derived from the drop"),
    ],
)
def test_unit_errors_are_one_line_and_exit_2(args, words, tmp_path, capsys):
    # in this process (`main`'s one-line errors); `test_a_missing_drop_file_is_an_io_error_status_3`
    # and the others here run the command as a process
    base = dict(zip(WATER[::2], WATER[1::2]))
    for option, value in zip(args[::2], args[1::2]):
        base[option] = value
    argv = [x for pair in base.items() for x in pair]
    assert main(["run", *argv, "--out", str(tmp_path), "--no-figure"]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and words in lines[0], lines


def test_a_missing_drop_file_is_an_io_error_status_3(tmp_path):
    result = run_cli("run", "--drop", str(tmp_path / "missing.toml"), "--out", str(tmp_path), "--no-figure")
    assert result.returncode == 3
    assert result.stderr.strip() == f"multiring run: --drop: no such file ({tmp_path / 'missing.toml'})"


def test_a_missing_quantity_is_named(tmp_path):
    result = run_cli("run", "--radius", "1mm", "--drying-time", "10min", "--out", str(tmp_path))
    assert result.returncode == 2
    assert "needs --viscosity, --surface-tension as well, or the liquid by name (--liquid water)" in result.stderr


def test_theory_and_predict_speak_si_and_json(capsys, tmp_path):
    assert main(["theory", *WATER, "--json"]) == 0
    theory = json.loads(capsys.readouterr().out)
    assert theory["scales"]["R0_m"] == 1e-3
    spacing = next(r for r in theory["results"] if r["equation"] == "Eq. 15")
    assert spacing["analytic"] == pytest.approx(1 - 0.5 ** (1 / 3)) and spacing["units"] == "R0"
    # pinned and slow: the simulated first spacing is Eq. 15's within 1e-3
    assert spacing["simulated"] == pytest.approx(spacing["analytic"], rel=1e-3)
    assert main(["predict", *WATER, "--question", "ring_radii", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "ring_radii: 1 mm, 794 um," in out and "R0" not in out  # SI alone for a drop in SI units
    assert main(["predict", *WATER, "--question", "ring_radii", "--out", str(tmp_path), "--units", "paper"]) == 0
    assert "ring_radii: 1 R0, 0.794 R0," in capsys.readouterr().out
    assert main(["predict", *WATER, "--question", "innermost_ring_radius", "--json", "--out", str(tmp_path)]) == 0
    answer = json.loads(capsys.readouterr().out)["answers"][0]
    assert answer["units"] == "R0" and 0 < answer["answer"] < 0.01


def test_predict_prints_none_for_no_ring(capsys, tmp_path):
    assert main(["predict", "--theta-r", "0.4", "--question", "innermost_ring_radius", "--out", str(tmp_path)]) == 0
    assert "innermost_ring_radius: none" in capsys.readouterr().out


def test_predict_prints_a_long_answer_in_part_and_writes_every_value(capsys, tmp_path):
    assert main(["predict", "--question", "deposit_profile", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "(50 values in all; every one in predict.json)" in out
    answer = json.loads((tmp_path / "predict.json").read_text())["answers"][0]
    assert answer["question"] == "deposit_profile" and len(answer["answer"]) == 50
    # the printed values are the file's, rounded to the tolerance (three significant digits)
    first = out.split(": ", 1)[1].split(",")[0]
    assert first == f"{answer['answer'][0]:.3g} 1/R0^2"


def test_a_sweep_of_a_drop_records_its_scales(tmp_path):
    store = tmp_path / "drop.nc"
    assert main(["sweep", *WATER, "--axis", "theta_r_ratio=0.2,0.5", "--store", str(store), "--no-progress"]) == 0
    with xr.open_dataset(store) as ds:
        assert ds.attrs["scale_R0_m"] == 1e-3 and ds.attrs["drop_viscosity"] == 1e-3
        assert (ds.ring_count.values >= 1).all()


def test_predict_puts_the_simulated_value_beside_a_formula(capsys, tmp_path):
    argv = ["predict", "--question", "innermost_ring_radius", "--theta-r", "0.3", "--k-ev", "0.01"]
    assert main([*argv, "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "model: Eq. 20" in out and "0.299 R0 (simulated: 0.299 R0)" in out


#: a small, viscous drop drying in seconds: k_ev ~ 9e-3, so the film runs in a second
SYRUP = [
    "--radius", "0.2mm", "--viscosity", "1Pa.s", "--surface-tension", "20mN/m", "--drying-time", "5s",
    "--theta-e", "35deg", "--theta-r", "15deg", "--concentration", "2wt%", "--particle-size", "100nm",
]  # fmt: skip


def test_thinfilm_of_a_drop_prints_and_draws_in_si(capsys, tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    from thinfilm.plotting import plot_run

    film = ["thinfilm", *SYRUP, "--n-cells", "16", "--volume-end", "0.5", "--out", str(tmp_path), "--no-figure"]
    assert main(film) == 0
    out = capsys.readouterr().out
    assert "visible rings (radius at pinning): 200 um" in out and "innermost ring radius R_S = 200 um" in out
    with xr.open_dataset(tmp_path / "thinfilm.nc") as ds:
        ds.load()
    from reduced.contract import ring_table

    fig = plot_run(ds, rings=ring_table(ds), units="si")
    axes = fig.axes
    assert [a.get_xlabel() for a in axes[:4]] == ["radius $r$ (um)", "time $t$ (s)", "time $t$ (s)", "radius $r$ (um)"]
    assert axes[2].get_ylabel() == r"contact angle $\theta$ (deg)" and axes[2].get_ylim()[1] > 30  # 35 degrees
    assert axes[1].get_ylim()[1] == pytest.approx(200, rel=0.1)  # R0 = 200 um
    assert "thin film's $R_S$ = 200 um" in [t.get_text() for t in axes[3].get_legend().get_texts()]
    assert "$R_0$ = 200 um" in fig._suptitle.get_text() and "35 deg" in fig._suptitle.get_text()
    assert main([*film, "--units", "paper"]) == 0
    assert "visible rings (radius at pinning, R0): 1.0000\n" in capsys.readouterr().out
