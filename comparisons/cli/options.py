"""Command-line options shared by the subcommands, each defined once.

The scene options come from the `Scene` fields with the help texts below (units and ranges),
so every command that takes a scene offers the same options with the same words.
"""

from __future__ import annotations

import argparse
import dataclasses

from reduced import Numerics, Scene
from thinfilm.model import ThinFilmModel
from thinfilm.numerics import ThinFilmNumerics

#: help text of every scene field, with its units and range
SCENE_HELP = {
    "theta_0": "initial contact angle (rad), 0 < theta_0 <= theta_e",
    "theta_e": "equilibrium contact angle (rad), 0 < theta_e < 1",
    "theta_r": "receding contact angle (rad), 0 <= theta_r <= theta_e",
    "k_ev": "evaporation rate tau_re/tau_ev (dimensionless), > 0",
    "C": "ln(R/2 epsilon) - 1 (dimensionless), > 0; the paper gives no value: 10 is an assumption",
    "alpha": "contact-line friction k_cl in stick (dimensionless), >= 0; 'inf' pins the line",
    "friction": "'two-state' (Eq. 10, stick-slip) or 'constant' (k_cl = alpha throughout)",
}

#: help text of the thin film's model choices and numerics
THINFILM_HELP = {
    "cutoff_height": "film height below which evaporation tapers to zero (R0)",
    "evaporation": "evaporative flux profile: uniform or diffusion-limited",
    "angle": "contact angle driving Eq. 9: volume, fit or local",
    "fit_extent": "outer end of the fitted interior for angle=fit (xi, 1)",
    "pin_margin": "a slip phase ends only at an angle maximum this far above theta_R (rad)",
    "peclet": "solute Peclet number R0^2/(D tau_ev) (1); 'inf' is no diffusion",
    "n_cells": "finite-volume cells on xi = r/R (1)",
    "rtol": "relative tolerance of the integrator (1)",
    "atol": "absolute tolerance of the integrator (V0 per cell)",
    "volume_end": "stop when V/V0 reaches this (1)",
    "output_interval": "time between output samples (tau_ev)",
    "max_steps": "integrator steps before the run counts as diverging (1)",
}


def _option(name: str) -> str:
    return "--" + name.replace("_", "-")


def add_scene_arguments(parser: argparse.ArgumentParser) -> None:
    """One option per Scene field, with its default, range and units in the help."""
    group = parser.add_argument_group("scene (lengths in R0, volumes in V0, times in tau_ev)")
    for field in dataclasses.fields(Scene):
        kind = str if field.name == "friction" else float
        group.add_argument(
            _option(field.name),
            dest=field.name,
            type=kind,
            default=field.default,
            metavar=field.name.upper(),
            help=f"{SCENE_HELP[field.name]} (default: {field.default})",
        )


def scene_from_args(args: argparse.Namespace) -> Scene:
    """The Scene named by the options of `add_scene_arguments`."""
    return Scene(**{f.name: getattr(args, f.name) for f in dataclasses.fields(Scene)})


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


def add_thinfilm_arguments(parser: argparse.ArgumentParser) -> None:
    """One option per field of `ThinFilmModel` and `ThinFilmNumerics`, in two groups."""
    for title, cls in (("thin-film model", ThinFilmModel), ("thin-film numerics", ThinFilmNumerics)):
        group = parser.add_argument_group(title)
        for field in dataclasses.fields(cls):
            if field.name not in THINFILM_HELP or not field.repr:  # deprecated fields have no option
                continue
            default = field.default
            kind = float if isinstance(default, float) else type(default)
            group.add_argument(
                _option(field.name),
                dest=field.name,
                type=kind,
                default=default,
                help=f"{THINFILM_HELP[field.name]} (default: {default})",
            )


def thinfilm_from_args(args: argparse.Namespace) -> tuple[ThinFilmModel, ThinFilmNumerics]:
    """The thin film's model choices and numerics named by `add_thinfilm_arguments`."""
    model = ThinFilmModel(**{f.name: getattr(args, f.name) for f in dataclasses.fields(ThinFilmModel)})
    numerics = ThinFilmNumerics(
        **{f.name: getattr(args, f.name) for f in dataclasses.fields(ThinFilmNumerics) if f.repr}
    )
    return model, numerics
