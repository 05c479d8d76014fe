"""Subcommands of the reduced model: ``run``, ``theory`` and ``paper``.

Each ``register`` adds subcommands to the ``multiring`` parser; bad input raises
ValueError, which the main command turns into one line and exit status 2.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import pathlib
import time

#: help text of every scene field, with its units
SCENE_HELP = {
    "theta_0": "initial contact angle (rad), 0 < theta_0 <= theta_e",
    "theta_e": "equilibrium contact angle (rad), 0 < theta_e < 1",
    "theta_r": "receding contact angle (rad), 0 <= theta_r <= theta_e",
    "k_ev": "evaporation rate tau_re/tau_ev (dimensionless), > 0",
    "C": "ln(R/2 epsilon) - 1 (dimensionless), > 0; the paper gives no value: 10 is an assumption",
    "alpha": "contact-line friction k_cl in stick (dimensionless), >= 0; 'inf' pins the line",
    "friction": "'two-state' (Eq. 10, stick-slip) or 'constant' (k_cl = alpha throughout)",
}


def add_scene_arguments(parser: argparse.ArgumentParser) -> None:
    """One option per Scene field, with its default, range and units in the help."""
    from .scene import Scene

    group = parser.add_argument_group("scene (lengths in R0, volumes in V0, times in tau_ev)")
    for field in dataclasses.fields(Scene):
        option = "--" + field.name.replace("_", "-")
        kind = str if field.name == "friction" else float
        group.add_argument(
            option,
            dest=field.name,
            type=kind,
            default=field.default,
            metavar=field.name.upper(),
            help=f"{SCENE_HELP[field.name]} (default: {field.default})",
        )


def scene_from_args(args: argparse.Namespace):
    """The Scene named by the options of `add_scene_arguments`."""
    from .scene import Scene

    return Scene(**{f.name: getattr(args, f.name) for f in dataclasses.fields(Scene)})


def add_numerics_arguments(parser: argparse.ArgumentParser) -> None:
    """Options for the integrator settings most worth changing."""
    from .numerics import Numerics

    group = parser.add_argument_group("numerics")
    defaults = Numerics()
    group.add_argument("--rtol", type=float, default=defaults.rtol, help="relative tolerance (default: %(default)g)")
    group.add_argument("--atol", type=float, default=defaults.atol, help="absolute tolerance on ln R and t (default: %(default)g)")
    group.add_argument("--max-step", type=float, default=defaults.max_step, help="largest step in ln V (default: %(default)g)")


def numerics_from_args(args: argparse.Namespace):
    from .numerics import Numerics

    return Numerics(rtol=args.rtol, atol=args.atol, max_step=args.max_step)


def format_ring_table(rings) -> str:
    """The ring table as aligned text."""
    lines = [
        f"{'ring':>4} {'R_pin/R0':>11} {'R_depin/R0':>11} {'t_pin':>9} {'t_depin':>9} {'solute':>9} {'dL/R0':>9}"
    ]
    for i in range(rings.sizes["ring"]):
        lines.append(
            f"{i + 1:>4} {rings['radius_pin'].values[i]:>11.7f} {rings['radius_depin'].values[i]:>11.7f}"
            f" {rings['time_pin'].values[i]:>9.5f} {rings['time_depin'].values[i]:>9.5f}"
            f" {100 * rings['solute_fraction'].values[i]:>8.3f}% {rings['spacing'].values[i]:>9.5f}"
        )
    if rings.sizes["ring"] == 0:
        lines.append("   (no stick phase: the line slips throughout, a mountain-like deposit)")
    return "\n".join(lines)


def run_command(args: argparse.Namespace) -> int:
    """Simulate one scene; print the ring table; write the netCDF files and the figure."""
    import numpy as np

    from . import deposit_profile, ring_table, simulate

    scene = scene_from_args(args)
    numerics = numerics_from_args(args)
    if args.bins < 2:
        raise ValueError(f"bins={args.bins} must be an integer >= 2")
    out = pathlib.Path(args.out)
    start = time.perf_counter()
    ds = simulate(scene, numerics)
    rings = ring_table(ds)
    profile = deposit_profile(ds, np.linspace(0.0, 1.0, args.bins + 1))
    elapsed = time.perf_counter() - start
    print(format_ring_table(rings))
    r_s = float(rings["innermost_ring_radius"])
    print(f"innermost ring radius R_S = {r_s:.7f} R0 (solid circle inside); {ds.attrs['outcome_message']}")
    print(f"C = {scene.C:g} ({ds.attrs['C_source']}); computed in {1e3 * elapsed:.2f} ms")
    out.mkdir(parents=True, exist_ok=True)
    ds.to_netcdf(out / "run.nc", engine="h5netcdf")
    rings.to_netcdf(out / "rings.nc", engine="h5netcdf")
    profile.to_dataset().assign_attrs(ds.attrs).to_netcdf(out / "profile.nc", engine="h5netcdf")
    written = [out / "run.nc", out / "rings.nc", out / "profile.nc"]
    if not args.no_figure:
        from .plotting import plot_run

        plot_run(ds, rings, profile, out / "run.png")
        written.append(out / "run.png")
    print("wrote " + ", ".join(str(p) for p in written))
    return 0


def theory_command(args: argparse.Namespace) -> int:
    """Print the paper's analytic predictions for a scene."""
    from . import theory

    scene = scene_from_args(args)
    pred = theory.predictions(scene)
    print(f"scene: {scene}")
    print(f"Eq. 15  ring spacing at r = R0:        Delta L = {pred['ring_spacing_at_R0']:.6g} R0 (Delta L = r [1 - (theta_R/theta_e)^(1/3)])")
    print(f"Eq. 17  critical k_ev:                 {pred['critical_k_ev']:.6g} (multi-ring {'possible' if pred['multiring_possible'] else 'not possible'} at k_ev = {scene.k_ev:g})")
    print(f"        theta_c = theta_e/sqrt(2):     {pred['theta_c']:.6g} rad")
    print(f"Eq. 19  g(theta_R):                    {pred['g_at_theta_r']:.6g} R0")
    which = "Eq. 20, theta_R > theta_c" if scene.theta_r > scene.theta_c else "Eq. 21, theta_R <= theta_c"
    r_s = pred["innermost_ring_radius"]
    print(f"        innermost ring radius R_S:     {r_s:.6g} R0 ({which})" if not math.isnan(r_s) else "        innermost ring radius R_S:     none (no second ring by Eq. 17)")
    print(f"Eq. 16  alpha needed to pin at R0:     {pred['alpha_pinning_threshold']:.6g} (alpha = {scene.alpha:g})")
    return 0


def paper_command(args: argparse.Namespace) -> int:
    """Redraw the paper's Figs. 2-6."""
    from .paper import draw_all

    start = time.perf_counter()
    paths = draw_all(pathlib.Path(args.out), progress=not args.no_progress)
    for path in paths:
        print(f"wrote {path}")
    print(f"done in {time.perf_counter() - start:.1f} s")
    return 0


def register(subparsers) -> None:
    """Add ``run``, ``theory`` and ``paper`` to the multiring command."""
    run = subparsers.add_parser(
        "run",
        help="simulate one drop: ring table, netCDF files and a figure",
        description="Simulate one drying drop with the reduced (Onsager) model and print its ring table. "
        "Writes run.nc (time series), rings.nc, profile.nc and run.png into --out.",
    )
    add_scene_arguments(run)
    add_numerics_arguments(run)
    run.add_argument("--out", default="multiring-out", help="output folder (default: %(default)s)")
    run.add_argument("--bins", type=int, default=400, help="annuli of the deposit profile on [0, R0] (default: %(default)s)")
    run.add_argument("--no-figure", action="store_true", help="skip the figure")
    run.set_defaults(func=run_command)

    th = subparsers.add_parser(
        "theory", help="the paper's analytic predictions for a scene (Eqs. 15-21)",
        description="Print the analytic predictions of Wu, Man & Doi for a scene.",
    )
    add_scene_arguments(th)
    th.set_defaults(func=theory_command)

    paper = subparsers.add_parser(
        "paper", help="redraw the paper's Figs. 2-6",
        description="Redraw Figs. 2-6 of Wu, Man & Doi with the captions' parameters (C = 10 assumed).",
    )
    paper.add_argument("--out", default="multiring-paper", help="output folder (default: %(default)s)")
    paper.add_argument("--no-progress", action="store_true", help="no progress bar")
    paper.set_defaults(func=paper_command)
