"""``multiring run``: one scene with the reduced model; ring table, netCDF files, figure."""

from __future__ import annotations

import argparse
import pathlib
import time

import numpy as np

from reduced import deposit_profile, ring_table, simulate

from .options import add_numerics_arguments, add_scene_arguments, numerics_from_args, scene_from_args


def format_ring_table(rings) -> str:
    """The ring table as aligned text."""
    lines = [f"{'ring':>4} {'R_pin/R0':>11} {'R_depin/R0':>11} {'t_pin':>9} {'t_depin':>9} {'solute':>9} {'dL/R0':>9}"]
    for i in range(rings.sizes["ring"]):
        lines.append(
            f"{i + 1:>4} {rings['radius_pin'].values[i]:>11.7f} {rings['radius_depin'].values[i]:>11.7f}"
            f" {rings['time_pin'].values[i]:>9.5f} {rings['time_depin'].values[i]:>9.5f}"
            f" {100 * rings['solute_fraction'].values[i]:>8.3f}% {rings['spacing'].values[i]:>9.5f}"
        )
    if rings.sizes["ring"] == 0:
        lines.append("   (no stick phase: the line slips throughout, a mountain-like deposit)")
    return "\n".join(lines)


def command(args: argparse.Namespace) -> int:
    """Simulate one scene; print the ring table; write the netCDF files and the figure."""
    scene = scene_from_args(args)
    numerics = numerics_from_args(args)
    if args.bins < 2:
        raise ValueError(f"bins={args.bins} must be an integer >= 2")
    out = pathlib.Path(args.out)
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out {str(out)!r} exists and is not a directory")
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
        # imported here: matplotlib costs ~0.5 s of start-up, which --no-figure should not pay
        from reduced.plotting import plot_run

        plot_run(ds, rings, profile, out / "run.png")
        written.append(out / "run.png")
    print("wrote " + ", ".join(str(p) for p in written))
    return 0


def register(subparsers) -> None:
    """Add ``run``."""
    parser = subparsers.add_parser(
        "run",
        help="simulate one drop: ring table, netCDF files and a figure",
        description="Simulate one drying drop with the reduced (Onsager) model and print its ring table. "
        "Writes run.nc (time series), rings.nc, profile.nc and run.png into --out.",
    )
    add_scene_arguments(parser)
    add_numerics_arguments(parser)
    parser.add_argument("--out", default="multiring-out", help="output folder (default: %(default)s)")
    parser.add_argument(
        "--bins", type=int, default=400, help="annuli of the deposit profile on [0, R0] (default: %(default)s)"
    )
    parser.add_argument("--no-figure", action="store_true", help="skip the figure")
    parser.set_defaults(func=command)
