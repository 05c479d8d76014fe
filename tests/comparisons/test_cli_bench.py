"""The experimenter's drop on the command line: a liquid by name, the room, particles, degrees, SI out."""

import math
import re

import matplotlib
import pytest
import xarray as xr

from comparisons.cli import EXIT_BAD_INPUT, main

pytest.importorskip("CoolProp", reason="the liquids need CoolProp (the liquids extra, also in the test extra)")

BENCH = [
    "--radius", "1.5mm", "--liquid", "water", "--temperature", "25C", "--humidity", "50%",
    "--theta-e", "35deg", "--theta-r", "15deg", "--concentration", "2wt%", "--particle-size", "100nm",
]  # fmt: skip


@pytest.fixture(scope="module")
def bench_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("bench")
    return out, main(["run", *BENCH, "--out", str(out)])


def test_the_bench_drop_runs_with_its_sources_in_the_result(bench_run, capfd):
    out, code = bench_run
    assert code == 0
    with xr.open_dataset(out / "rings.nc") as rings, xr.open_dataset(out / "rings_si.nc") as si:
        assert rings.attrs["drop_liquid"] == "water" and rings.attrs["liquid_temperature_K"] == 298.15
        assert "Huber" in rings.attrs["drop_viscosity_source"]
        assert "Hu & Larson" in rings.attrs["drop_evaporation_rate_source"]
        assert rings.attrs["scene_theta_0"] == pytest.approx(math.radians(35), rel=1e-14)  # theta_0 = theta_e
        assert rings.attrs["innermost_ring_below_particle_size"] == 1 and "coverage" in rings
        assert si.radius_depin.attrs["units"] == "m" and si.time_depin.attrs["units"] == "s"
    assert (out / "run.png").stat().st_size > 10_000


def test_the_table_is_in_si_and_paper_units_on_request(tmp_path, capsys):
    assert main(["run", *BENCH, "--out", str(tmp_path), "--no-figure"]) == 0
    out = capsys.readouterr().out
    head = next(line for line in out.splitlines() if line.startswith("ring"))
    assert head.split() == ["ring", "R_pin", "R_depin", "t_pin", "t_depin", "solute", "dL", "creep", "layers", "seen"]
    second = next(line for line in out.splitlines() if line.strip().startswith("2 "))
    assert "1.131 mm" in second and "12.66 min" in second  # R_depin and t_depin in SI too
    assert "viscosity 0.89002 mPa s: CoolProp" in out and "liquid: water at 25 C" in out
    assert "innermost ring radius R_S is below the particle size (100 nm" in out
    assert main(["run", *BENCH, "--out", str(tmp_path), "--no-figure", "--units", "paper"]) == 0
    paper = capsys.readouterr().out
    assert "R_pin/R0  R_depin/R0" in paper and " mm " not in paper.split("ring ")[1].splitlines()[1]


def test_theory_and_predict_of_the_bench_drop_put_r_s_below_a_particle(capsys, tmp_path):
    from reduced import PhysicalDrop, theory

    assert main(["theory", *BENCH]) == 0
    out = capsys.readouterr().out
    r_s = next(line for line in out.splitlines() if "innermost ring radius R_S" in line)
    assert r_s.count("below the particle size (100 nm)") == 2  # the formula's and the particle rule's
    assert re.search(r"\d (R0|rad)\b", out) is None and "24.75 deg" in out  # theta_c = 35 deg / sqrt(2)
    drop = PhysicalDrop(**dict(zip([a[2:].replace("-", "_") for a in BENCH[::2]], BENCH[1::2])))
    formula = theory.innermost_ring_radius(drop.scene()) * 1.5e-3 / 1e-9  # Eq. 21, in nm
    assert f"R_S without the particle rule: {formula:.4g} nm by the formula" in out
    assert main(["predict", *BENCH, "--question", "innermost_ring_radius", "--out", str(tmp_path)]) == 0
    assert "innermost_ring_radius: below the particle size (100 nm)\n" in capsys.readouterr().out
    assert main(["theory", *BENCH, "--units", "paper"]) == 0
    assert f"{theory.innermost_ring_radius(drop.scene()):.4g} R0" in capsys.readouterr().out


def test_the_figure_of_a_drop_is_drawn_in_si(tmp_path):
    matplotlib.use("Agg")
    from reduced import PhysicalDrop, deposit_profile
    from reduced.plotting import plot_run

    drop = PhysicalDrop(**dict(zip([a[2:].replace("-", "_") for a in BENCH[::2]], BENCH[1::2])))
    ds = drop.simulate()
    rings = drop.ring_table(ds)
    fig = plot_run(ds, rings, deposit_profile(ds, [i / 400 for i in range(401)]), units="si")
    labels = [(ax.get_xlabel(), ax.get_ylabel()) for ax in fig.axes[:4]]
    assert labels[0] == ("time $t$ (min)", "contact radius $R$ (mm)")
    assert labels[1] == ("time $t$ (min)", r"contact angle $\theta$ (deg)")
    assert labels[2][0] == "radius $r$ (mm)" and labels[3] == ("$x$ (mm)", "$y$ (mm)")
    legend = [t.get_text() for t in fig.axes[2].get_legend().get_texts()]
    assert legend == ["$R_S$ below the particle size (100 nm)"]
    # the top view's colour bar in the profile's units: the same largest density, per mm^2
    bar = fig.axes[4]
    assert bar.get_ylabel() == r"$\mu$ (solute fraction / mm$^2$, log scale)"
    assert fig.axes[3].images[0].norm.vmax == pytest.approx(fig.axes[2].get_lines()[0].get_ydata().max(), rel=0.05)
    without = drop.replace(concentration=None, particle_size=None)  # no particles: R_S in its unit
    rings = without.ring_table(ds)
    fig = plot_run(ds, rings, deposit_profile(ds, [i / 400 for i in range(401)]), units="si")
    r_s = float(rings.innermost_ring_radius) * 1.5e-3
    assert [t.get_text() for t in fig.axes[2].get_legend().get_texts()] == [f"$R_S$ = {r_s * 1e9:.4g} nm"]
    assert fig.axes[0].get_xlim()[1] == pytest.approx(float(ds.time[-1]) * drop.evaporation_time / 60, rel=0.1)
    paper = plot_run(ds, rings.assign_attrs(innermost_ring_below_particle_size=0), deposit_profile(ds, [0, 0.5, 1]))
    assert paper.axes[0].get_xlabel() == r"time $t/\tau_\mathrm{ev}$"


def test_degrees_and_radians_are_the_same_scene_and_theta_0_follows_theta_e(tmp_path):
    assert main(["run", "--theta-e", "0.3", "--theta-r", "0.2", "--out", str(tmp_path / "r"), "--no-figure"]) == 0
    degrees = ["--theta-e", f"{math.degrees(0.3)!r}deg", "--theta-r", f"{math.degrees(0.2)!r} deg"]
    assert main(["run", *degrees, "--out", str(tmp_path / "d"), "--no-figure"]) == 0
    with xr.open_dataset(tmp_path / "r" / "rings.nc") as r, xr.open_dataset(tmp_path / "d" / "rings.nc") as d:
        assert r.attrs["scene_theta_0"] == 0.3  # followed theta_e, not the default 0.4
        assert d.attrs["scene_theta_e"] == pytest.approx(0.3, rel=1e-15)
        xr.testing.assert_allclose(r.radius_pin, d.radius_pin, rtol=1e-9)


def test_a_drop_file_takes_the_same_words(tmp_path):
    path = tmp_path / "drop.toml"
    path.write_text(
        'radius = "1.5mm"\nliquid = "water"\ntemperature = "25C"\nhumidity = "50%"\ntheta_e = "35deg"\n'
        'theta_r = "15deg"\nconcentration = "2wt%"\nparticle_size = "100nm"\n'
    )
    assert main(["run", "--drop", str(path), "--out", str(tmp_path / "a"), "--no-figure"]) == 0
    assert main(["run", *BENCH, "--out", str(tmp_path / "b"), "--no-figure"]) == 0
    with xr.open_dataset(tmp_path / "a" / "rings.nc") as a, xr.open_dataset(tmp_path / "b" / "rings.nc") as b:
        xr.testing.assert_identical(a.load(), b.load())


@pytest.mark.parametrize(
    "change, words",
    [
        (("--liquid", "mercury"), "liquid='mercury' is not known"),
        (("--temperature", "25"), "--temperature='25' has no units"),
        (("--temperature", "150C"), "is outside the range where water is a liquid at 1 atm"),
        (("--humidity", "150%"), "humidity='150%' is outside the allowed range [0, 1]"),
        (("--particle-size", "-1nm"), "particle_size='-1nm' (= -1e-09 m) is outside the allowed range"),
    ],
)
def test_bad_room_values_are_one_line(change, words, capsys, tmp_path):
    args = dict(zip(BENCH[::2], BENCH[1::2]))
    args[change[0]] = change[1]
    argv = ["run", *[x for pair in args.items() for x in pair], "--out", str(tmp_path), "--no-figure"]
    assert main(argv) == EXIT_BAD_INPUT
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and words in lines[0], lines


def test_a_sweep_writes_into_out(tmp_path):
    out = tmp_path / "out"
    assert main(["sweep", "--axis", "theta_r_ratio=0.2,0.5", "--out", str(out), "--no-progress"]) == 0
    with xr.open_dataset(out / "sweep.nc") as ds:
        assert ds.ring_count.size == 2


@pytest.mark.slow
def test_a_report_of_the_drop(tmp_path, capsys):
    """``multiring report --drop``: its rings in SI, the film on the same drop, the open parameters."""
    path = tmp_path / "drop.toml"
    path.write_text(
        'radius = "1.5mm"\nliquid = "water"\ntemperature = "25C"\nhumidity = "50%"\ntheta_e = "35deg"\n'
        'theta_r = "15deg"\nconcentration = "2wt%"\nparticle_size = "100nm"\n'
    )
    assert main(["report", "--drop", str(path), "--quick", "--out", str(tmp_path / "r")]) == 0
    page = (tmp_path / "r" / "index.html").read_text()
    assert "CoolProp" in page and "Hu &amp; Larson" in page  # the sources
    assert "<td>1.131 mm</td>" in page and "<td>12.66 min</td>" in page  # the second ring in SI
    assert "the reduced model is trusted for it" in page  # the film within 2 % on the outer rings
    assert "cutoff length = 10 nm" in page and "alpha = 10000" in page
    assert "nan" not in page.replace("nanometre", "")
    with xr.open_dataset(tmp_path / "r" / "film.nc") as film:
        assert film.attrs["drop_liquid"] == "water"
    # a dimensionless scene is not a drop: said, not silently ignored
    assert main(["report", "--theta-r", "0.2", "--out", str(tmp_path / "s")]) == EXIT_BAD_INPUT
    assert "the report of one drop takes it in SI units" in capsys.readouterr().err


@pytest.mark.parametrize("command", ["run", "predict", "thinfilm", "report", "paper", "sweep", "phase-diagram", "fit"])
def test_every_command_that_writes_takes_out(command):
    from comparisons.cli import build_parser

    args = build_parser(command).parse_args([command, *_required(command)])
    assert args.out == "multiring-out"


def _required(command):
    return {"fit": ["--rings", "1,0.7", "--theta-e", "0.4"]}.get(command, [])
