"""Wild numbers, empty names and Ctrl-C on the command line: one line and a documented exit status."""

import signal
import subprocess
import sys
import time

import pytest

from comparisons.cli import EXIT_BAD_INPUT, EXIT_INTERRUPTED, main

WATER = [
    "--radius", "1mm", "--viscosity", "1mPa.s", "--surface-tension", "72mN/m",
    "--drying-time", "10min", "--cutoff-length", "1nm",
]  # fmt: skip


def with_quantity(option, value):
    args = dict(zip(WATER[::2], WATER[1::2]))
    args[option] = value
    return [x for pair in args.items() for x in pair]


def one_line_error(capsys, argv, status=EXIT_BAD_INPUT) -> str:
    assert main(argv) == status
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    return lines[0]


COMMANDS = {
    "run": ["run", "--no-figure"],
    "theory": ["theory"],
    "predict": ["predict", "--question", "ring_radii"],
    "thinfilm": ["thinfilm", "--no-figure"],
    "sweep": ["sweep", "--axis", "theta_r_ratio=0.2,0.5", "--no-progress"],
}


@pytest.mark.parametrize("command", COMMANDS)
@pytest.mark.parametrize(
    "option, value, words",
    [
        ("--radius", "1e300km", "radius='1e300km' (= 1e+303 m) is outside the allowed range [1e-09, 1] m"),
        ("--density", "1e308kg/m^3", "density='1e308kg/m^3' (= 1e+308 kg/m**3) is outside the allowed range"),
        ("--surface-tension", "1e-320N/m", "surface_tension='1e-320N/m' (= 1e-320 N/m) is outside the allowed"),
        ("--radius", "-1mm", "radius='-1mm' (= -0.001 m) is outside the allowed range"),
        ("--viscosity", "mPa.s", "viscosity='mPa.s' has no number"),
    ],
)
def test_a_wild_quantity_is_a_range_error_on_every_command(command, option, value, words, capsys, tmp_path):
    argv = [*COMMANDS[command], *with_quantity(option, value), "--out", str(tmp_path / "out")]
    if command in ("sweep", "theory"):  # theory writes nothing, a sweep writes its store
        argv = argv[:-2] + (["--store", str(tmp_path / "s.nc")] if command == "sweep" else [])
    line = one_line_error(capsys, argv)
    assert line.startswith(f"multiring {command}: error: ") and words in line


@pytest.mark.parametrize(
    "text, words",
    [
        ("", "holds no quantity"),
        (
            'radius = "1e300km"\nviscosity = "1mPa.s"\nsurface_tension = "72mN/m"\ncutoff_length = "1nm"\n'
            'drying_time = "10min"',
            "radius='1e300km' (= 1e+303 m) is outside the allowed range",
        ),
        ("radius = true", "radius = True must be a string with units"),
        ('radius = "1mm"\ntheta_e = [0.4]', "theta_e = [0.4] must be a string"),
    ],
)
def test_a_drop_file_that_gives_no_usable_drop_is_one_line(text, words, capsys, tmp_path):
    path = tmp_path / "drop.toml"
    path.write_text(text)
    line = one_line_error(capsys, ["run", "--drop", str(path), "--no-figure", "--out", str(tmp_path / "o")])
    assert words in line


def test_an_empty_out_is_refused_not_the_current_folder(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    line = one_line_error(capsys, ["run", "--no-figure", "--out", ""])
    assert "--out '' is empty; give a folder" in line
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("value", ["-1", "0", "nan", "1e-300", "inf"])
def test_theory_refuses_a_tolerance_it_cannot_reach(value, capsys):
    line = one_line_error(capsys, ["theory", "--tolerance", value])
    assert "--tolerance=" in line and "[1e-12, 0.5]" in line


@pytest.mark.parametrize(
    "argv, delay",
    [
        (["paper"], 1.0),  # while numpy, numba and xarray load (they take ~1.5 s)
        (["paper"], 4.0),  # while the first figure's runs compute
        (["sweep", "--axis", "k_ev=log:1e-7:1e-2:200000", "--no-progress"], 5.0),  # while workers run (~40 s of work)
    ],
)
def test_ctrl_c_ends_any_command_with_130_and_one_line(argv, delay, tmp_path):
    where = ["--store", str(tmp_path / "s.nc")] if argv[0] == "sweep" else ["--out", str(tmp_path)]
    process = subprocess.Popen(
        [sys.executable, "-m", "comparisons.cli", *argv, *where],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    time.sleep(delay)
    assert process.poll() is None, "the command ended before it could be interrupted"
    process.send_signal(signal.SIGINT)
    _, err = process.communicate(timeout=60)
    assert process.returncode == EXIT_INTERRUPTED, err
    assert "Traceback" not in err and "SystemError" not in err
    last = err.strip().splitlines()[-1]
    assert f"multiring {argv[0]}: interrupted" in last or "multiring: interrupted" in last
    assert sum("interrupted" in line for line in err.splitlines()) == 1


_CTRL_C_IN_A_CALLBACK = """
import os, signal, sys, weakref
from comparisons import cli
signal.signal(signal.SIGINT, cli._on_interrupt)  # as cli.main sets them
sys.unraisablehook = cli._on_unraisable
class Held: pass
def callback(ref):
    os.kill(os.getpid(), signal.SIGINT)  # Ctrl-C while a weakref callback runs
    for _ in range(1000): pass
held = Held()
ref = weakref.ref(held, callback)
try:
    del held
    for _ in range(10**6): pass
    print("went on")
except KeyboardInterrupt:
    print("interrupted in the command")
"""


def test_a_ctrl_c_inside_a_weakref_callback_reaches_the_command():
    # Python ignores an exception raised in a weakref callback or finaliser (it printed a
    # traceback, and `multiring paper` went on to exit 0, 1 time in 6); the hook delivers it again
    done = subprocess.run([sys.executable, "-c", _CTRL_C_IN_A_CALLBACK], capture_output=True, text=True, timeout=60)
    assert done.stdout.strip() == "interrupted in the command", done.stdout + done.stderr
    assert "Traceback" not in done.stderr and "Exception ignored" not in done.stderr


def test_a_warning_is_shown_once_per_cause_and_its_repeats_counted(monkeypatch, capsys):
    import warnings

    from comparisons.cli import run
    from reduced.theory import CreepWarning

    def many_runs(args):
        for k_ev in (1e-4, 2e-4, 3e-4):
            warnings.warn(f"alpha=100 is below the pinning threshold at k_ev={k_ev:g}", CreepWarning, stacklevel=1)
        warnings.warn("radius 5 mm is 1.84 capillary lengths", UserWarning, stacklevel=1)
        return 0

    monkeypatch.setattr(run, "command", many_runs)
    assert main(["run"]) == 0
    assert capsys.readouterr().err.splitlines() == [
        "multiring run: warning: alpha=100 is below the pinning threshold at k_ev=0.0001",
        "multiring run: warning: radius 5 mm is 1.84 capillary lengths",
        "multiring run: (CreepWarning 2 more times, with other numbers)",
    ]


def test_fit_takes_angles_with_units_through_the_shared_options():
    from comparisons.cli import build_parser

    args = build_parser("fit").parse_args(["fit", "--rings", "1,0.7", "--theta-e", "35deg", "--theta-0", "0.5rad"])
    assert args.theta_e == pytest.approx(0.6108652381980153, rel=1e-15) and args.theta_0 == 0.5


def test_an_out_folder_that_cannot_be_made_is_an_io_error_status_3(tmp_path, capsys):
    blocker = tmp_path / "a-file"
    blocker.write_text("")
    assert main(["run", "--no-figure", "--out", str(blocker / "sub")]) == 3
    err = capsys.readouterr().err.strip()
    assert err == f"multiring run: --out: cannot create the folder (Not a directory) ({blocker / 'sub'})"
    assert main(["run", "--no-figure", "--out", str(blocker)]) == EXIT_BAD_INPUT  # a file named as the folder
    assert "exists and is not a folder" in capsys.readouterr().err
