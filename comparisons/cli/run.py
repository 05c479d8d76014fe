"""``multiring run``: one scene with the reduced model; ring table, netCDF files, figure."""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from reduced import deposit_profile, ring_table, simulate, to_physical
from reduced.contract import write_netcdf
from reduced.units import format_length, format_time

from .options import (
    add_numerics_arguments,
    add_out_argument,
    add_scene_arguments,
    drop_from_args,
    numerics_from_args,
    output_folder,
    scene_from_args,
)


def format_ring_table(rings, scales: dict | None = None) -> str:
    """The ring table as aligned text; with a drop's `scales`, radii and times in SI beside."""
    si = scales is not None
    head = f"{'ring':>4} {'R_pin/R0':>11} {'R_depin/R0':>11} {'t_pin':>9} {'t_depin':>9} {'solute':>9} {'dL/R0':>9}"
    head += f" {'creep':>8} {'seen':>4}" + (f" {'R_pin':>11} {'t_pin':>10}" if si else "")
    lines = [head]
    for i in range(rings.sizes["ring"]):
        spacing = rings["spacing"].values[i]
        line = (
            f"{i + 1:>4} {rings['radius_pin'].values[i]:>11.7f} {rings['radius_depin'].values[i]:>11.7f}"
            f" {rings['time_pin'].values[i]:>9.5f} {rings['time_depin'].values[i]:>9.5f}"
            f" {100 * rings['solute_fraction'].values[i]:>8.3f}%"
            f" {'-' if np.isnan(spacing) else f'{spacing:.5f}':>9}"
            f" {rings['creep'].values[i]:>8.1e} {'yes' if rings['visible'].values[i] else 'no':>4}"
        )
        if si:
            line += f" {format_length(rings['radius_pin'].values[i] * scales['R0_m']):>11}"
            line += f" {format_time(rings['time_pin'].values[i] * scales['tau_ev_s']):>10}"
        lines.append(line)
    if rings.sizes["ring"] == 0:
        lines.append("   (no stick phase: the line slips throughout, a mountain-like deposit)")
    return "\n".join(lines)


def format_rings_summary(rings, scales: dict | None = None) -> str:
    """Visible rings, R_S (or none), and the continuum and visibility limits, in words."""
    count, phases = int(rings["ring_count"]), int(rings["stick_phase_count"])
    r_s = float(rings["innermost_ring_radius"])
    text = (
        f"{count} visible ring{'s' if count != 1 else ''} ({phases} stick phases; visible: at least"
        f" {rings.attrs['ring_min_solute']:g} of the solute and {rings.attrs['ring_resolution_R0']:g} R0 apart)"
    )
    if np.isnan(r_s):
        return text + "; innermost ring radius R_S: none (no visible ring)"
    where = f"{r_s:.7f} R0" + (f" = {format_length(r_s * scales['R0_m'])}" if scales else "")
    text += f"; innermost ring radius R_S = {where} (solid circle inside)"
    if rings.attrs.get("innermost_ring_below_continuum"):
        text += "; R_S is below the molecular cut-off length: not a physical radius"
    elif rings.attrs.get("innermost_ring_below_resolution"):
        text += "; R_S is below the resolution: the solid circle is not resolved"
    if int(rings["below_continuum"].sum()):
        text += f"; {int(rings['below_continuum'].sum())} spacings below the cut-off length"
    return text


def command(args: argparse.Namespace) -> int:
    """Simulate one scene; print the ring table; write the netCDF files and the figure."""
    scene = scene_from_args(args)
    drop = drop_from_args(args)
    numerics = numerics_from_args(args)
    if not 2 <= args.bins <= 10**6:
        raise ValueError(f"bins={args.bins} must be an integer in [2, 1e6]")
    out = output_folder(args.out)
    edges = np.linspace(0.0, 1.0, args.bins + 1)

    def compute():
        ds = simulate(scene, numerics) if drop is None else drop.simulate(numerics)
        return ds, ring_table(ds), deposit_profile(ds, edges)

    # The first call of a process also loads the compiled kernel and checks the result
    # builders (~0.4 s), which says nothing of what a run of the model costs: that is the
    # fastest of a few more calls (at most 5, within ~50 ms).
    start = time.perf_counter()
    ds, rings, profile = compute()
    first = time.perf_counter() - start
    repeats = []
    while len(repeats) < 5 and sum(repeats) < 0.05:
        start = time.perf_counter()
        compute()
        repeats.append(time.perf_counter() - start)
    elapsed = min(repeats)
    scales = None if drop is None else drop.scales()
    if drop is not None:
        print(
            f"drop: R0 = {format_length(drop.radius)}, dries in {format_time(drop.drying_time or math.nan)};"
            f" tau_ev = {format_time(scales['tau_ev_s'])}, tau_re = {scales['tau_re_s']:.3g} s,"
            f" k_ev = {scene.k_ev:.4g}, C = {scene.C:.4g}, alpha = {scene.alpha:g};"
            f" Bond number {drop.bond_number:.3g} (capillary length {format_length(drop.capillary_length)})"
        )
    print(format_ring_table(rings, scales))
    print(format_rings_summary(rings, scales))
    print(f"{ds.attrs['outcome_message']}")
    print(
        f"C = {scene.C:g} ({ds.attrs['C_source']}); computed in {1e3 * elapsed:.3g} ms"
        f" (the first call of this process, with its one-time loading of compiled code, {1e3 * first:.3g} ms)"
    )
    write_netcdf(ds, out / "run.nc")
    write_netcdf(rings, out / "rings.nc")
    write_netcdf(profile.to_dataset().assign_attrs(ds.attrs), out / "profile.nc")
    written = [out / "run.nc", out / "rings.nc", out / "profile.nc"]
    if drop is not None:
        write_netcdf(to_physical(ds), out / "run_si.nc")
        write_netcdf(to_physical(rings), out / "rings_si.nc")
        written += [out / "run_si.nc", out / "rings_si.nc"]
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
        "Writes run.nc (time series), rings.nc, profile.nc and run.png into --out; for a drop given in SI"
        " units also run_si.nc and rings_si.nc (lengths in m, times in s).",
    )
    add_scene_arguments(parser)
    add_numerics_arguments(parser)
    add_out_argument(parser)
    parser.add_argument(
        "--bins", type=int, default=400, help="annuli of the deposit profile on [0, R0] (default: %(default)s)"
    )
    parser.add_argument("--no-figure", action="store_true", help="skip the figure")
    parser.set_defaults(func=command)
