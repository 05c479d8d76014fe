"""The ``multiring thinfilm`` subcommand: run the thin-film model, write dataset and figure."""

from __future__ import annotations

import argparse
import math
import pathlib

from reduced import Scene

from .numerics import ThinFilmNumerics

SCENE_HELP = {
    "theta_0": "initial contact angle theta_0 (rad)",
    "theta_e": "equilibrium contact angle theta_e (rad)",
    "theta_r": "receding contact angle theta_R (rad)",
    "k_ev": "dimensionless evaporation rate k_ev = tau_re/tau_ev (1)",
    "C": "ln(R/2 epsilon) - 1 of the hydrodynamic friction (1)",
    "alpha": "stick-state friction k_cl (1); 'inf' pins the line",
}
NUMERICS_HELP = {
    "n_cells": "finite-volume cells on xi = r/R (1)",
    "cutoff_height": "film height below which evaporation tapers to zero (R0)",
    "evaporation": "evaporative flux profile: uniform or diffusion-limited",
    "angle": "contact angle driving Eq. 9: volume, fit or local",
    "fit_extent": "outer end of the fitted interior for angle=fit (xi, 1)",
    "peclet": "solute Peclet number R0^2/(D tau_ev) (1); 'inf' is no diffusion",
    "rtol": "relative tolerance of the integrator (1)",
    "atol": "absolute tolerance of the integrator (V0 per cell)",
    "volume_end": "stop when V/V0 reaches this (1)",
    "output_interval": "time between output samples (tau_ev)",
    "max_steps": "integrator steps before the run counts as diverging (1)",
}


def register(subparsers) -> argparse.ArgumentParser:
    """Add the ``thinfilm`` subcommand to an argparse subparsers object."""
    parser = subparsers.add_parser(
        "thinfilm",
        help="axisymmetric thin-film check of the reduced model",
        description="Solve the lubrication equation of a drying drop with a two-state contact line.",
    )
    scene_defaults = Scene()
    for name, text in SCENE_HELP.items():
        parser.add_argument(
            f"--{name.replace('_', '-')}", dest=name, type=float, default=getattr(scene_defaults, name),
            help=f"{text}; default {getattr(scene_defaults, name)}",
        )  # fmt: skip
    parser.add_argument(
        "--friction", choices=("two-state", "constant"), default="two-state",
        help="contact-line friction rule (Eq. 10 or constant k_cl = alpha)",
    )  # fmt: skip
    numerics_defaults = ThinFilmNumerics()
    for name, text in NUMERICS_HELP.items():
        default = getattr(numerics_defaults, name)
        kind = type(default) if not isinstance(default, float) else float
        parser.add_argument(
            f"--{name.replace('_', '-')}", dest=name, type=kind, default=default,
            help=f"{text}; default {default}",
        )  # fmt: skip
    parser.add_argument("--out", type=pathlib.Path, default=pathlib.Path("."), help="output directory")
    parser.add_argument("--no-figure", action="store_true", help="write the dataset only")
    parser.set_defaults(func=run_command)
    return parser


def run_command(args) -> int:
    """Run, write ``thinfilm.nc`` and ``thinfilm.png`` into args.out, print a summary."""
    from . import ring_table, simulate

    scene = Scene(**{name: getattr(args, name) for name in SCENE_HELP}, friction=args.friction)
    numerics = ThinFilmNumerics(**{name: getattr(args, name) for name in NUMERICS_HELP})
    out = pathlib.Path(args.out)
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out {str(out)!r} exists and is not a directory")
    out.mkdir(parents=True, exist_ok=True)
    ds = simulate(scene, numerics=numerics, progress=True)
    path = out / "thinfilm.nc"
    ds.to_netcdf(path, engine="h5netcdf")
    rings = ring_table(ds)
    print(f"thinfilm: {ds.attrs['outcome_message']}; wrote {path}")
    print(
        f"  {int(ds.attrs['steps'])} steps, {int(ds.attrs['switching_events'])} switches,"
        f" {ds.attrs['wall_time']:.2f} s; volume error {ds.attrs['max_volume_error']:.1e},"
        f" solute error {ds.attrs['max_solute_error']:.1e}"
    )
    radii = ", ".join(f"{r:.4f}" for r in rings["radius_pin"].values)
    print(f"  rings (radius at pinning, R0): {radii or 'none'}")
    if not args.no_figure:
        from .plotting import plot_run

        figure_path = out / "thinfilm.png"
        plot_run(ds, figure_path)
        print(f"  figure: {figure_path}")
    return 0


def _float_or_inf(text: str) -> float:  # pragma: no cover - argparse's float reads 'inf' already
    return math.inf if text.strip().lower() == "inf" else float(text)
