"""``multiring fit`` on radii and on an image; the thin film's rings fitted with the reduced model."""

import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

import reduced
import thinfilm
from comparisons import fit_methods
from comparisons.cli import main
from reduced import Scene, fit_rings


def test_fit_from_radii_prints_intervals_and_writes_dataset_and_figure(tmp_path, capsys, drawn):
    assert (
        main(
            [
                "fit",
                "--rings",
                "1,0.72,0.50,0.33",
                "--theta-e",
                "0.4",
                "--alpha",
                "100",
                "--surface",
                "15",
                "--out",
                str(tmp_path),
            ]
        )
        == 0
    )
    out = capsys.readouterr().out
    assert "95 % interval" in out and "theta_r" in out and "c_k_ev" in out
    assert "C and k_ev enter only as C k_ev" in out and "model runs" in out
    with xr.open_dataset(tmp_path / "fit.nc", engine="h5netcdf") as fit:
        low, high = float(fit["lower"].sel(parameter="theta_r")), float(fit["upper"].sel(parameter="theta_r"))
        # the four radii are the Fig. 2 scene's to 0.01 R0 (theta_R = 0.2): within the interval
        assert low <= 0.2 <= high
        assert f"{float(fit['estimate'].sel(parameter='theta_r')):.5g}" in out
        assert fit.attrs["sigma_source"].startswith("assumed")
    drawn(tmp_path / "fit.png", min_pixels=(900, 700))


def test_fit_from_an_image_with_pixel_size_and_radius(tmp_path, capsys):
    from PIL import Image

    scene = Scene(theta_r=0.2, k_ev=1e-3, alpha=math.inf)
    image = fit_methods.synthetic_deposit_image(
        scene, pixels=600, radius_pixels=250.0, center=(310.2, 288.9), dark_rings=True, seed=4
    )
    path = tmp_path / "deposit.png"
    Image.fromarray((image * 255).round().astype(np.uint8)).save(path)
    # 2 um pixels: R0 = 250 px = 0.5 mm
    args = ["fit", "--image", str(path), "--pixel-size", "2um", "--radius", "0.5mm", "--theta-e", "0.4"]
    assert main([*args, "--alpha", "inf", "--no-figure", "--out", str(tmp_path)]) == 0  # alpha given: no warning
    out = capsys.readouterr().out
    assert "rings found" in out and "R0 = 500 um (given)" in out
    # the centre and radii in SI beside the pixels: (310.2, 288.9) px of 2 um is (620.4, 577.8) um
    centre = next(line for line in out.splitlines() if line.startswith("centre"))
    x, y = (float(v) for v in centre.split("= (")[1].split(")")[0].replace(" um", "").split(", "))
    assert abs(x - 620.4) < 2 and abs(y - 577.8) < 2 and "from the image's top-left corner (2 um pixels)" in centre
    first = next(line for line in out.splitlines() if line.split()[:1] == ["1"])
    assert first.split()[4] == "um" and abs(float(first.split()[3]) - 500) < 2  # R0 = 250 px = 500 um
    theta = next(line for line in out.splitlines() if line.split()[:1] == ["theta_r"])
    assert theta.split()[-1] == "deg" and abs(float(theta.split()[1]) - math.degrees(0.2)) < 0.5
    with xr.open_dataset(tmp_path / "fit.nc", engine="h5netcdf") as fit:
        for name, value in (("theta_r", 0.2), ("c_k_ev", 0.01)):
            assert float(fit["lower"].sel(parameter=name)) <= value <= float(fit["upper"].sel(parameter=name))
    with xr.open_dataset(tmp_path / "image_rings.nc", engine="h5netcdf") as rings:
        assert rings.attrs["polarity"] == "dark-on-light" and rings.sizes["ring"] >= 6


def test_cutoff_length_gives_c_and_so_k_ev(tmp_path, capsys):
    args = ["fit", "--rings", "1mm,0.72mm,0.5mm,0.33mm", "--radius", "1mm", "--cutoff-length", "10nm"]
    assert main([*args, "--theta-e", "0.4", "--no-figure", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    c = math.log(1e-3 / 2e-8) - 1.0  # C = ln(R0 / 2 epsilon) - 1 = 9.82
    assert f"k_ev = C k_ev / C with C = {c:g} given" in out


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--rings", "1,0.5,0.6"], "must decrease strictly"),
        (["--rings", "1,0.9,0.5"], "spacing grows inwards"),
        (["--rings", "1.2,1.1,1.0"], "rings lie outside R0"),
        (["--rings", "1,0.7,0.5", "--theta-r", "0.2"], "--theta-r is what fit estimates"),
        ([], "give the rings either"),
        (["--rings", "1,0.7", "--image", "x.png"], "give the rings either"),
        (["--rings", "1mm,0.7"], "mixes plain numbers"),
        (["--rings", "1,0.7,0.5", "--viscosity", "1mPa.s"], "--viscosity is not used by fit"),
        (["--image", "no-such.png"], "is not a file"),
        (["no-such.png"], "is not a file"),
        (["--image", "x.png", "y.png"], "the image is given twice"),
    ],
)
def test_bad_input_is_one_line_with_status_2(args, message, tmp_path, capsys):
    assert main(["fit", *args, "--theta-e", "0.4", "--no-figure", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1


def _photo(tmp_path, **options):
    from PIL import Image

    scene = Scene(theta_r=0.2, k_ev=1e-3, alpha=math.inf)
    image = fit_methods.synthetic_deposit_image(
        scene, pixels=500, radius_pixels=200.0, center=(260.2, 238.9), supersample=2, seed=4, **options
    )
    path = tmp_path / "photo.png"
    Image.fromarray((image * 255).round().astype(np.uint8)).convert("RGB").save(path)
    return path


@pytest.mark.slow  # ~10 s: a 520 px photograph with alpha fitted; the quick tier reads one with alpha given
def test_fit_of_a_photograph_with_angles_in_degrees_draws_the_rings_over_it(tmp_path, capsys, drawn):
    # the command an experimenter types: the image as the argument, the angle in degrees; a tilted
    # camera on a clipped background with dust; alpha unknown (fitted: the warning says it is bounded)
    path = _photo(tmp_path, dark_rings=True, substrate=1.05, contrast=0.6, axis_ratio=0.96, axis_angle=40.0, dust=20)
    args = ["fit", str(path), "--pixel-size", "2um", "--theta-e", "22.918deg", "--surface", "0"]
    assert main([*args, "--out", str(tmp_path / "out")]) == 0
    captured = capsys.readouterr()
    out = captured.out
    assert "centre (260." in out and "238." in out and "axis ratio 0.96" in out
    assert "radius (px)" in out and "CNR" in out
    assert "alpha" in out and "The rings do not determine alpha" in out
    assert "warning: The rings do not determine alpha" in captured.err and captured.err.count("\n") == 1
    with xr.open_dataset(tmp_path / "out" / "fit.nc", engine="h5netcdf") as fit:
        assert fit.attrs["scene_theta_e"] == pytest.approx(0.4, abs=1e-4)  # 22.918 deg
        assert fit.attrs["alpha_setting"] == "fit"
        for name, value in (("theta_r", 0.2), ("c_k_ev", 0.01)):
            assert float(fit["lower"].sel(parameter=name)) <= value <= float(fit["upper"].sel(parameter=name))
    with xr.open_dataset(tmp_path / "out" / "image_rings.nc", engine="h5netcdf") as rings:
        assert abs(rings.attrs["center_x"] - 260.2) < 1.0 and abs(rings.attrs["center_y"] - 238.9) < 1.0
        assert rings.attrs["axis_ratio"] == pytest.approx(0.96, abs=3e-3)
    drawn(tmp_path / "out" / "rings.png", min_pixels=(1000, 500))


@pytest.mark.parametrize(
    ("center", "message"),
    [
        ("1e9,1e9", "is outside the image"),
        ("a,b", "--center 'a,b' must be two numbers X,Y in pixels"),
        ("1,2,3", "must be two numbers"),
    ],
)
def test_a_wild_centre_is_bad_input_in_one_line(center, message, tmp_path, capsys):
    path = _photo(tmp_path)
    assert main(["fit", str(path), "--center", center, "--theta-e", "0.4", "--no-figure", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1


def test_a_huge_image_is_bad_input_in_one_line(tmp_path, capsys):
    import struct
    import zlib

    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)

    path = tmp_path / "huge.png"
    header = struct.pack(">IIBBBBB", 20000, 20000, 8, 0, 0, 0, 0)
    path.write_bytes(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IEND", b""))
    assert main(["fit", str(path), "--theta-e", "0.4", "--no-figure", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "MAX_IMAGE_PIXELS" in err and err.count("\n") == 1


def test_an_image_without_rings_is_bad_input_in_one_line(tmp_path):
    from PIL import Image

    rng = np.random.default_rng(0)
    Image.fromarray((np.clip(0.5 + rng.normal(0, 0.02, (200, 200)), 0, 1) * 255).astype(np.uint8)).save(
        tmp_path / "blank.png"
    )
    result = subprocess.run(
        [sys.executable, "-m", "comparisons.cli", "fit", "--image", str(tmp_path / "blank.png"), "--theta-e", "0.4"],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        # this checkout's code, not an installed one
        env={**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[2])},
    )
    assert result.returncode == 2
    assert result.stderr.count("\n") == 1 and "too poor to fit: no rings" in result.stderr


def test_an_angle_without_angle_units_is_bad_input(tmp_path, capsys):
    args = ["fit", "--rings", "1,0.7,0.5", "--theta-e", "35kg", "--no-figure", "--out", str(tmp_path)]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert "--theta-e" in err and err.count("\n") == 1


def test_thin_film_rings_fitted_with_the_reduced_model_give_its_theta_r():
    # The thin film solves the lubrication equation with the same scene; its first four rings
    # (those the report's section 1 compares) differ from the reduced model's by a measured ring
    # error (~1 % at k_ev = 1e-3). Fitted with that error as sigma, the reduced model must
    # recover theta_R = 0.2 within it.
    scene = Scene(theta_r=0.2, k_ev=1e-3)
    film = reduced.ring_table(thinfilm.simulate(scene, n_cells=50, angle="fit", progress=False))["radius_pin"].values
    assert film.size >= 4
    film = film[:4]
    model = reduced.ring_table(reduced.simulate(scene))["radius_pin"].values[:4]
    ring_error = float(np.max(np.abs(film - model)))
    assert 1e-4 < ring_error < 0.01  # the measured disagreement between the models
    fit = fit_rings(film, theta_e=0.4, sigma=ring_error, ring_position="pin", alpha=scene.alpha)
    low, high = fit["lower"].sel(parameter="theta_r").item(), fit["upper"].sel(parameter="theta_r").item()
    assert low <= 0.2 <= high
    assert abs(fit["estimate"].sel(parameter="theta_r").item() - 0.2) < 0.01  # 5 %: one ring error's worth
    assert high - low < 0.04


def test_identifiability_map_widens_with_sigma_and_narrows_with_rings():
    imap = fit_methods.identifiability_map(ring_counts=(3, 6), sigmas=(1e-3, 1e-2))
    width = imap["theta_r_relative_halfwidth"].values
    assert width[0, 1] > width[0, 0] and width[1, 1] > width[1, 0]  # larger sigma: wider
    assert width[1, 0] < width[0, 0] and width[1, 1] < width[0, 1]  # more rings: narrower
    # 6 rings to 0.1 % of R0: theta_R to better than 1 %
    assert width[1, 0] < 0.01
    assert (imap["theta_r_lower"] <= 0.2).all() and (imap["theta_r_upper"] >= 0.2).all()


def test_benchmark_reports_time_runs_and_image_step():
    result = fit_methods.benchmark_fit(repeats=1, image_pixels=512)
    assert result["model_runs"] > 50 and result["fit_seconds"] > 0 and result["image_rings"] >= 6
    assert "model runs" in fit_methods.format_benchmark(result)


def test_report_section_draws_the_identifiability_map(tmp_path, drawn):
    import dataclasses

    from comparisons.report import ReportSettings, fit

    # a corner of the quick report's map: few and most rings, the least and most noise
    settings = dataclasses.replace(ReportSettings.quick(), fit_rings=(3, 7), fit_sigmas=(1e-3, 3e-2))
    imap = fit.compute_fit(settings)
    fig = fit.draw_fit(imap)["fit_identifiability"]
    fig.savefig(tmp_path / "fit_identifiability.png", dpi=110)
    text = fit.html_fit(imap, {"fit_identifiability": "fit_identifiability.png"})
    assert "6. From a deposit back to the drop" in text and 'src="fit_identifiability.png"' in text
    drawn(tmp_path / "fit_identifiability.png")
    assert imap.sizes["rings"] * imap.sizes["sigma"] == fit.fit_steps(settings)
    assert fit.numbers_fit(imap)["fit_seconds_median"] < 2.0
