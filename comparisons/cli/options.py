"""Command-line options shared by the subcommands, each defined once.

The scene options come from the `Scene` fields with the help texts below (units and ranges),
so every command that takes a scene offers the same options with the same words.
"""

from __future__ import annotations

import argparse
import dataclasses
import errno
import math
import os
import sys
from pathlib import Path

from reduced import Numerics, PhysicalDrop, Scene
from reduced.contract.fields import SCENE_FIELDS
from reduced.units import to_kelvin, to_si

#: help text of every scene field, with its units and range
SCENE_HELP = {name: field.help for name, field in SCENE_FIELDS.items()}

#: the options of a drop given in SI units: field -> help (the units are parsed by pint)
DROP_HELP = {
    "radius": "initial contact radius R0, e.g. 1.5mm",
    "liquid": "the liquid by name, its density, viscosity and surface tension from CoolProp at --temperature:"
    " water, ethanol, water-glycerol:50wt%% (options given override them)",
    "temperature": "temperature, e.g. 25C, 298.15K (default 25C); with --liquid and --humidity",
    "viscosity": "dynamic viscosity, e.g. 1mPa.s (or --liquid)",
    "surface_tension": "liquid-vapour surface tension, e.g. 72mN/m (or --liquid)",
    "cutoff_length": "molecular cut-off length epsilon of the line's friction, C = ln(R0/2 epsilon) - 1: a molecular"
    " size, the paper gives none (default 1nm, an assumption; the rings depend on C k_ev only)",
    "drying_time": "total drying time, e.g. 10min (or --humidity, or --evaporation-rate)",
    "humidity": "relative humidity of still air around a water drop, e.g. 50%%: the drying time follows from"
    " diffusion-limited evaporation (Hu & Larson 2002) at --temperature (or --drying-time)",
    "evaporation_rate": "initial evaporation rate |dV/dt(0)|, e.g. 0.5nL/s (or --drying-time)",
    "density": "liquid density, e.g. 1000kg/m^3 (default the liquid's, or water's 997 kg/m^3; used to warn where"
    " gravity flattens the drop and for a concentration in wt%%)",
    "concentration": "particles in the drop: 2wt%% (mass), 2vol%% or 0.02 (volume fraction); with --particle-size"
    " they decide which rings are visible",
    "particle_size": "particle diameter, e.g. 100nm",
    "particle_density": "particle density, e.g. 1050kg/m^3 (default polystyrene's, 1050 kg/m^3)",
}
#: the scene fields that are angles: they take units (35deg, 0.6rad); a bare number is in radians
ANGLE_FIELDS = ("theta_0", "theta_e", "theta_r")


#: the folder every command writes into unless given --out
DEFAULT_OUT = "multiring-out"


def add_out_argument(parser: argparse.ArgumentParser) -> None:
    """--out, the same for every command."""
    parser.add_argument("--out", default=DEFAULT_OUT, help="output folder (default: %(default)s)")


def output_folder(path, option: str = "--out") -> Path:
    """The folder a command writes into, created now, before any computation; else a ValueError."""
    if not str(path).strip():
        raise ValueError(f"{option} {str(path)!r} is empty; give a folder (the default is {DEFAULT_OUT!r})")
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise ValueError(f"{option} {str(path)!r} exists and is not a folder")
    # a folder that cannot be made or written is an I/O failure (exit status 3), as the README says
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OSError(exc.errno, f"{option}: cannot create the folder ({exc.strerror or exc})", str(path)) from None
    if not os.access(path, os.W_OK | os.X_OK):
        raise PermissionError(errno.EACCES, f"{option}: the folder is not writable", str(path))
    return path


def output_file(path, option: str = "--output") -> Path:
    """A file a command will write, checked before any computation: its folder exists and is writable."""
    if not str(path).strip():
        raise ValueError(f"{option} {str(path)!r} is empty; give a file name")
    path = Path(path)
    if path.is_dir():
        raise ValueError(f"{option} {str(path)!r} is a folder; give a file name")
    folder = path.parent
    if not folder.is_dir():
        raise ValueError(f"{option} {str(path)!r}: the folder {str(folder)!r} does not exist")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise PermissionError(errno.EACCES, f"{option}: the folder {str(folder)!r} is not writable", str(path))
    return path


def option_flag(name: str) -> str:
    """The option of a field: ``theta_0`` -> ``--theta-0``."""
    return "--" + name.replace("_", "-")


def angle_type(name: str):
    """The argparse type of an angle option: "35deg", "0.6rad" or a bare number (rad), as a float in rad.

    Every command that takes an angle (run, theory, fit, ...) reads it through this, so all
    of them take the same units.
    """

    def angle(text: str) -> float:
        try:
            return to_si(option_flag(name), text, "angle")
        except (TypeError, ValueError) as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None

    angle.__name__ = "angle"
    return angle


def add_scene_arguments(parser: argparse.ArgumentParser) -> None:
    """One option per Scene field, with its default, range and units in the help; and a drop in SI."""
    group = parser.add_argument_group(
        "scene (angles in deg or rad, e.g. 35deg, a bare number in rad; lengths in R0, times in tau_ev)"
    )
    for field in dataclasses.fields(Scene):
        kind = str if field.name == "friction" else angle_type(field.name) if field.name in ANGLE_FIELDS else float
        text = SCENE_HELP[field.name]
        if field.name in ANGLE_FIELDS:
            text = text.replace("(rad)", "(35deg or 0.6rad; a bare number in rad)")
        default = "theta_e" if field.name == "theta_0" else field.default
        group.add_argument(
            option_flag(field.name),
            dest=field.name,
            type=kind,
            default=None,  # None: not given (a drop in SI units derives k_ev and C itself)
            metavar="ANGLE" if field.name in ANGLE_FIELDS else field.name.upper(),
            help=f"{text} (default: {default})",
        )
    drop = parser.add_argument_group(
        "a drop in SI units (quantities with units: 1.5mm, 1mPa.s, 72mN/m, 10min, 25C, 50%); k_ev and C follow from"
        " it, the angles come from --theta-0/-e/-r, and the line pins truly (alpha = inf) unless --alpha is given"
    )
    metavars = {"liquid": "NAME", "temperature": "TEMPERATURE", "humidity": "PERCENT", "concentration": "FRACTION"}
    for name, text in DROP_HELP.items():
        drop.add_argument(
            option_flag(name), dest=f"drop_{name}", default=None, metavar=metavars.get(name, "QUANTITY"), help=text
        )
    drop.add_argument(
        "--drop",
        dest="drop_file",
        type=Path,
        default=None,
        metavar="TOML",
        help="a TOML file with the drop: the keys are the options' names (radius, liquid, temperature, humidity,"
        " ...; strings with units), theta_0, theta_e, theta_r (angles: a number in rad or a string such as"
        ' "35deg") and alpha; options given override it',
    )


def _read_drop_file(path: Path) -> dict:
    if sys.version_info >= (3, 11):
        import tomllib
    else:  # pragma: no cover - the tomli backport (a dependency on Python 3.10)
        import tomli as tomllib
    if not path.is_file():  # a file that cannot be read: exit status 3, as for every file (see the README)
        raise FileNotFoundError(errno.ENOENT, "--drop: no such file", str(path))
    try:
        data = tomllib.loads(path.read_text())
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ValueError(f"--drop {str(path)!r} is not valid TOML: {exc}") from None
    known = set(DROP_HELP) | {"theta_0", "theta_e", "theta_r", "alpha"}

    unknown = sorted(set(data) - known)
    if unknown:
        raise ValueError(f"--drop {str(path)!r}: unknown key {unknown[0]!r}; the keys are {sorted(known)}")
    if not data:
        raise ValueError(f"--drop {str(path)!r} holds no quantity; give at least radius, viscosity, ... (see --help)")
    for name, value in data.items():
        if isinstance(value, bool) or not isinstance(value, (str, int, float)):
            raise ValueError(
                f"--drop {str(path)!r}: {name} = {value!r} must be a string with units (a number for an angle or alpha)"
            )
    return data


def drop_from_args(args: argparse.Namespace) -> PhysicalDrop | None:
    """The drop in SI units the options (or --drop FILE) give, or None for a dimensionless scene.

    Made once per command line (a drying time is solved for by simulations) and kept on `args`.
    """
    if "drop_object" not in vars(args):
        args.drop_object = _make_drop(args)
    return args.drop_object


def _make_drop(args: argparse.Namespace) -> PhysicalDrop | None:
    data = _read_drop_file(args.drop_file) if getattr(args, "drop_file", None) is not None else {}
    for name in DROP_HELP:
        if getattr(args, f"drop_{name}", None) is not None:
            data[name] = getattr(args, f"drop_{name}")
    if not data:
        return None
    for name in ("k_ev", "C"):
        if getattr(args, name) is not None:
            raise ValueError(
                f"{option_flag(name)} is derived from the drop in SI units; leave it out, or give no SI quantities"
            )
    for name in ("theta_0", "theta_e", "theta_r", "alpha"):
        if getattr(args, name) is not None:
            data[name] = getattr(args, name)
    defaults = Scene()
    data.setdefault("theta_e", defaults.theta_e)
    data.setdefault("theta_r", defaults.theta_r)
    data.setdefault("alpha", math.inf)
    for name in DROP_HELP:
        if name in data and not isinstance(data[name], str):
            example = DROP_HELP[name].replace("%%", "%")
            raise ValueError(f"{name}={data[name]!r} has no units; give it with units, e.g. {example}")
    if "temperature" in data:
        data["temperature"] = to_kelvin("--temperature", data["temperature"], need_units=True)
    if "radius" not in data:
        raise ValueError("a drop in SI units needs --radius as well")
    missing = [n for n in ("viscosity", "surface_tension") if n not in data and "liquid" not in data]
    if missing:
        raise ValueError(
            f"a drop in SI units needs {', '.join(option_flag(n) for n in missing)} as well, or the liquid by name"
            " (--liquid water)"
        )
    if not {"drying_time", "evaporation_rate", "humidity"} & set(data):
        raise ValueError("a drop in SI units needs --drying-time, or --humidity (with --liquid water), as well")
    return PhysicalDrop(**data)


def scene_from_args(args: argparse.Namespace) -> Scene:
    """The Scene named by the options of `add_scene_arguments` (of the drop, if one is given).

    theta_0 follows theta_e unless given: a drop deposited at its equilibrium angle.
    """
    drop = drop_from_args(args)
    if drop is not None:
        return drop.scene()
    defaults = Scene()
    values = {
        f.name: getattr(defaults, f.name) if getattr(args, f.name) is None else getattr(args, f.name)
        for f in dataclasses.fields(Scene)
    }
    if getattr(args, "theta_0", None) is None:
        values["theta_0"] = values["theta_e"]
    return Scene(**values)


def add_numerics_arguments(parser: argparse.ArgumentParser) -> None:
    """Options for the reduced model's integrator settings most worth changing."""
    group = parser.add_argument_group("numerics of the reduced model")
    defaults = Numerics()
    group.add_argument("--rtol", type=float, default=defaults.rtol, help="relative tolerance (default: %(default)g)")
    group.add_argument(
        "--atol", type=float, default=defaults.atol, help="absolute tolerance on ln R and t (default: %(default)g)"
    )
    group.add_argument(
        "--max-step", type=float, default=defaults.max_step, help="largest step in ln V (default: %(default)g)"
    )


def numerics_from_args(args: argparse.Namespace) -> Numerics:
    """The Numerics named by the options of `add_numerics_arguments`."""
    return Numerics(rtol=args.rtol, atol=args.atol, max_step=args.max_step)
