"""``multiring thinfilm``: run the thin-film (lubrication) model, write dataset and figure."""

from __future__ import annotations

import argparse
import dataclasses
import sys

import numpy as np

import reduced
import thinfilm
from reduced import theory
from reduced.contract import ring_table, write_netcdf
from reduced.units import format_length
from thinfilm.model import ThinFilmModel
from thinfilm.numerics import ThinFilmNumerics

from ..progress import on_terminal
from .options import add_out_argument, add_scene_arguments, drop_from_args, option_flag, output_folder, scene_from_args
from .run import add_units_argument, format_rings_summary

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
    "volume_end": "stop at the latest when V/V0 reaches this (1); a run ends by itself when the film has dried",
    "output_interval": "time between output samples (tau_ev)",
    "max_steps": "integrator steps before the run counts as diverging (1)",
    "method": "Rosenbrock method: ros2 (second order) or ros34pw2 (third order)",
}


#: what `multiring thinfilm --converge` estimates unless --quantities says otherwise
CONVERGE_QUANTITIES = ("ring_radius", "innermost_ring_radius", "contact_angle")


def quantity_list(text: str) -> tuple[str, ...]:
    """``--quantities``: names of `thinfilm.convergence.QUANTITIES`, comma separated."""
    names = tuple(name.strip() for name in text.split(",") if name.strip())
    unknown = [name for name in names if name not in thinfilm.convergence.QUANTITIES]
    if unknown or not names:
        raise argparse.ArgumentTypeError(
            f"{unknown[0] if unknown else text!r} is not a quantity; give some of"
            f" {', '.join(thinfilm.convergence.QUANTITIES)}, comma separated"
        )
    return names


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
                option_flag(field.name),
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


def command(args: argparse.Namespace) -> int:
    """Run, write ``thinfilm.nc`` and ``thinfilm.png`` (the reduced model drawn over the film) into
    args.out, print a summary."""
    scene = scene_from_args(args)
    drop = drop_from_args(args)
    model, numerics = thinfilm_from_args(args)
    out = output_folder(args.out)
    theory.warn_if_creeping(scene)
    convergence = None
    if args.converge:
        print(
            f"multiring thinfilm: refining the film from {numerics.n_cells} cells, rtol {numerics.rtol:g}"
            f" ({args.refine}) to {args.target:g} or {args.budget:g} CPU s ...",
            file=sys.stderr,
            flush=True,
        )
        convergence = thinfilm.converge(
            scene, args.quantities, target=args.target, budget=args.budget, refine=args.refine,
            error=args.error, model=model, numerics=numerics,
        )  # fmt: skip
        ds = convergence.dataset
    else:
        if not on_terminal():  # no bar when piped: one line for the stage instead
            print(f"multiring thinfilm: solving the film on {numerics.n_cells} cells ...", file=sys.stderr, flush=True)
        ds = thinfilm.simulate(scene, model=model, numerics=numerics, progress=True)
    if drop is not None:
        ds = ds.assign_attrs(drop.as_attrs())
    path = out / "thinfilm.nc"
    write_netcdf(ds, path)
    rings = ring_table(ds) if drop is None else drop.ring_table(ds)
    si = drop is not None and args.units == "si"
    print(f"thinfilm: {ds.attrs['outcome_message']}; wrote {path}")
    print(
        f"  {int(ds.attrs['steps'])} steps, {int(ds.attrs['switching_events'])} switches,"
        f" {ds.attrs['wall_time']:.2f} s; volume error {ds.attrs['max_volume_error']:.1e},"
        f" solute error {ds.attrs['max_solute_error']:.1e}"
    )
    visible = rings["radius_pin"].values[rings["visible"].values == 1]
    if si:
        radii = ", ".join(format_length(r * drop.radius) for r in visible)
        print(f"  visible rings (radius at pinning): {radii or 'none'}")
    else:
        print(f"  visible rings (radius at pinning, R0): {', '.join(f'{r:.4f}' for r in visible) or 'none'}")
    print(f"  {format_rings_summary(rings, drop.scales() if si else None)}")
    if convergence is not None:
        print(convergence.summary())
    if not args.no_figure:
        # imported here: matplotlib costs ~0.5 s of start-up, which --no-figure should not pay
        from thinfilm.plotting import plot_run

        figure_path = out / "thinfilm.png"
        ours = reduced.simulate(scene)
        deposit = reduced.deposit_profile(ours, np.linspace(0, 1, 401))
        plot_run(ds, figure_path, reduced=ours, reduced_deposit=deposit, rings=rings, units="si" if si else "paper")
        print(f"  figure: {figure_path}")
    return 0


def register(subparsers) -> None:
    """Add ``thinfilm``."""
    parser = subparsers.add_parser(
        "thinfilm",
        help="axisymmetric thin-film check of the reduced model",
        description="Solve the lubrication equation of a drying drop with a two-state contact line.",
    )
    add_scene_arguments(parser)
    add_thinfilm_arguments(parser)
    add_out_argument(parser)
    add_units_argument(parser)
    parser.add_argument("--no-figure", action="store_true", help="write the dataset only")
    group = parser.add_argument_group("error estimate (thinfilm.converge)")
    group.add_argument(
        "--converge",
        action="store_true",
        help="refine from the given numerics until the estimated errors of --quantities (the rings, R_S and"
        " theta(V)) reach --target, and print the estimates (the dataset carries them)",
    )
    group.add_argument(
        "--quantities",
        type=quantity_list,
        default=CONVERGE_QUANTITIES,
        metavar="Q[,Q...]",
        help=f"what to estimate, of {', '.join(thinfilm.convergence.QUANTITIES)}"
        f" (default: {','.join(CONVERGE_QUANTITIES)})",
    )
    group.add_argument("--target", type=float, default=1e-4, help="error estimate to stop at (1) (default: 1e-4)")
    group.add_argument(
        "--error",
        choices=thinfilm.convergence.ERROR_KINDS,
        default="relative",
        help="judge the estimates relative to each value, or absolute (for the deposit, a fraction of"
        " all the solute) (default: relative)",
    )
    group.add_argument(
        "--budget", type=float, default=60.0, help="CPU seconds the refinement may take (s) (default: 60)"
    )
    group.add_argument(
        "--refine",
        choices=tuple(thinfilm.convergence.REFINEMENTS),
        default="both",
        help="refine n_cells (x2), rtol (/4) or both at each level (default: both)",
    )
    parser.set_defaults(func=command)
