"""The multiring command line: outputs, and one line with exit status 2 on bad input."""

import subprocess
import sys
import time

import numpy as np
import pytest
import xarray as xr

from comparisons.cli import main


def run_cli(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "comparisons.cli", *args], capture_output=True, text=True, cwd=cwd)


def test_run_writes_table_netcdf_and_figure(tmp_path, capsys):
    assert main(["run", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "R_pin/R0" in out and "innermost ring radius" in out
    for name in ("run.nc", "rings.nc", "profile.nc", "run.png"):
        assert (tmp_path / name).stat().st_size > 0
    with xr.open_dataset(tmp_path / "rings.nc", engine="h5netcdf") as rings:
        assert int(rings.ring_count) == 8
        assert rings.attrs["scene_C"] == 10.0
    # the table printed is the table written
    assert f"{float(xr.open_dataset(tmp_path / 'rings.nc', engine='h5netcdf').radius_pin[1]):.7f}" in out


def test_run_loads_only_what_it_needs(tmp_path, imported_by):
    # the thin film (py-pde), scipy.optimize and dask.distributed cost ~1 s of start-up together
    code = f"from comparisons.cli import main; main(['run', '--no-figure', '--out', {str(tmp_path)!r}])"
    assert imported_by(code, {"thinfilm", "pde", "scipy.optimize", "distributed"}) == []


def test_run_every_scene_option(tmp_path):
    code = main(
        [
            "run",
            "--theta-0",
            "0.3",
            "--theta-e",
            "0.5",
            "--theta-r",
            "0.25",
            "--k-ev",
            "1e-4",
            "--C",
            "12",
            "--alpha",
            "inf",
            "--out",
            str(tmp_path),
            "--no-figure",
        ]
    )
    assert code == 0
    with xr.open_dataset(tmp_path / "run.nc", engine="h5netcdf") as ds:
        assert ds.attrs["scene_theta_0"] == 0.3 and ds.attrs["scene_alpha"] == float("inf")
        assert ds.attrs["C_source"] == "given"


@pytest.mark.parametrize(
    "args, words",
    [
        (["run", "--theta-r", "0.5"], "theta_r=0.5"),
        (["run", "--theta-e", "1.2"], "theta_e=1.2"),
        (["run", "--k-ev", "0"], "k_ev=0.0"),
        (["run", "--C", "-1"], "C=-1.0"),
        (["run", "--alpha", "-3"], "alpha=-3.0"),
        (["run", "--alpha", "nan"], "alpha=nan"),
        (["run", "--bins", "1"], "bins=1"),
        (["run", "--rtol", "0"], "rtol=0.0"),
        (["run", "--bogus"], "multiring run: error: unknown option --bogus; see multiring run --help"),
        (["run", "--theta-rr", "0.1"], "multiring run: error: unknown option --theta-rr; did you mean --theta-r?"),
        (["run", "--theta-r", "abc"], "--theta-r='abc' has no number; give an angle such as 0.4 or 23deg"),
        (["run", "--theta-r", "-1deg"], "theta_r=-0.017453292519943295 is outside the allowed range [0, 0.4]"),
        (["theory", "--theta-0", "-0.1"], "theta_0=-0.1"),
        (["nonsense"], "invalid choice"),
    ],
)
def test_bad_input_is_one_line_and_status_2(args, words, tmp_path, capsys):
    # in this process: the one-line errors are `main`'s (the process around it is the next test's)
    assert main([*args, "--out", str(tmp_path)] if args[0] == "run" else args) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1, lines
    assert words in lines[0]


@pytest.mark.parametrize(
    "args, words",
    [
        (["run", "--theta-r", "0.5"], "theta_r=0.5"),
        (["run", "--theta-rr", "0.1"], "multiring run: error: unknown option --theta-rr; did you mean --theta-r?"),
    ],
)
def test_bad_input_from_the_command_line_is_one_line_and_status_2(args, words, tmp_path):
    result = run_cli(*args, "--out", str(tmp_path))
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert words in lines[0]
    assert "Traceback" not in result.stderr


def test_theory_prints_the_predictions(capsys):
    assert main(["theory", "--theta-r", "0.3", "--k-ev", "0.01"]) == 0
    out = capsys.readouterr().out
    assert "0.2989 R0" in out  # Eq. 20 for this scene (see test_theory), at the default tolerance 1e-3
    assert "Eq. 17" in out


def test_help_documents_units():
    result = run_cli("run", "--help")
    assert result.returncode == 0
    for words in ("35deg", "bare number in rad", "tau_re/tau_ev", "R0", "assumption", "--liquid"):
        assert words in result.stdout


PAPER_FIGURES = (
    "fig2_motion.png",
    "fig3_patterns.png",
    "fig4_spacing.png",
    "fig5_phase_diagram.png",
    "fig6_phase_space.png",
)


@pytest.fixture(scope="module")
def paper_run(tmp_path_factory):
    """``multiring paper`` run once: its folder and wall time."""
    out = tmp_path_factory.mktemp("paper")
    start = time.perf_counter()
    assert main(["paper", "--out", str(out), "--no-progress"]) == 0
    return out, time.perf_counter() - start


@pytest.mark.slow
def test_paper_redraws_figures_2_to_6(paper_run, drawn):
    out, _ = paper_run
    for name in PAPER_FIGURES:
        drawn(out / name, min_pixels=(1000, 450))
    # each figure beside the data it draws
    with xr.open_dataset(out / "fig3_patterns.nc") as fig3:
        assert fig3.deposit_density.dims == ("theta_r", "r") and fig3.sizes["theta_r"] == 6
        area = np.pi * np.diff(np.linspace(0, 1, 501) ** 2)
        np.testing.assert_allclose((fig3.deposit_density.values * area).sum(axis=1), 1.0, atol=1e-9)
    with xr.open_dataset(out / "fig5_phase_diagram.nc") as fig5:
        assert fig5.ring_count.dims == ("theta_e", "k_ev", "theta_r_ratio")


def test_paper_in_pdf(tmp_path):
    from comparisons import paper

    path = tmp_path / "fig2.pdf"
    data = paper.fig2_motion(path)
    assert path.read_bytes()[:5] == b"%PDF-" and "contact_radius" in data


@pytest.mark.slow
def test_paper_within_its_time_budget(paper_run):
    assert paper_run[1] < 120  # the budget


def test_thinfilm_converge_prints_and_writes_the_estimates(tmp_path, capsys):
    args = ["thinfilm", "--theta-r", "0", "--volume-end", "0.45", "--n-cells", "32", "--converge"]
    args += ["--refine", "n_cells", "--target", "1e-2", "--no-figure", "--out", str(tmp_path)]
    assert main(args) == 0
    out = capsys.readouterr().out
    assert "refinement in n_cells (ratio 2, formal order 2): stopped at the target" in out
    assert "contact_angle[0]" in out and "extrapolated" in out
    with xr.open_dataset(tmp_path / "thinfilm.nc", engine="h5netcdf") as ds:
        assert ds.attrs["convergence_stop_reason"] == "target"
        # theta at V = 0.5 is measured, at V = 0.25 (after the run's end) not
        error, finest = ds["contact_angle_error"].values, ds["contact_angle_finest"].values
        assert error[0] / finest[0] <= 1e-2 and np.isnan(finest[1])
    assert "contact_angle[1]       not measured" in out


def test_thinfilm_converge_estimates_the_deposit_as_an_absolute_error(tmp_path, capsys):
    """--quantities picks what to estimate and --error absolute judges F(r), a fraction of
    the solute, by its absolute error; an unknown quantity is one line and status 2."""
    args = ["thinfilm", "--theta-r", "0", "--volume-end", "0.45", "--n-cells", "32", "--converge", "--no-figure"]
    args += ["--quantities", "cumulative_deposit", "--error", "absolute", "--refine", "n_cells", "--target", "1e-3"]
    assert main([*args, "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "every absolute estimate <= 0.001" in out and "cumulative_deposit[1]" in out
    assert "ring_radius" not in out.split("quantity")[-1]
    with xr.open_dataset(tmp_path / "thinfilm.nc", engine="h5netcdf") as ds:
        assert np.all(ds["cumulative_deposit_error"].values <= 1e-3)
    assert main(["thinfilm", "--converge", "--quantities", "ring_radius,F"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--quantities" in err[0] and "'F' is not a quantity" in err[0]
