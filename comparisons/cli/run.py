"""``multiring run``: one scene with the reduced model; ring table, netCDF files, figure."""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from reduced import deposit_profile, ring_table, simulate, to_physical
from reduced.contract import write_netcdf
from reduced.particles import rule_text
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
    """The ring table as aligned text: in the paper's units (R0, tau_ev), or with a drop's `scales`
    every radius, spacing and time in SI (mm or um, s or min)."""
    si = scales is not None
    coverage = "coverage" in rings
    if si:
        head = f"{'ring':>4} {'R_pin':>10} {'R_depin':>10} {'t_pin':>10} {'t_depin':>10} {'solute':>9} {'dL':>10}"
    else:
        head = f"{'ring':>4} {'R_pin/R0':>11} {'R_depin/R0':>11} {'t_pin':>9} {'t_depin':>9} {'solute':>9} {'dL/R0':>9}"
    head += f" {'creep':>8}" + (f" {'layers':>8}" if coverage else "") + f" {'seen':>4}"
    lines = [head]
    for i in range(rings.sizes["ring"]):
        spacing = rings["spacing"].values[i]
        pin, depin = rings["radius_pin"].values[i], rings["radius_depin"].values[i]
        t_pin, t_depin = rings["time_pin"].values[i], rings["time_depin"].values[i]
        if si:
            r0, tau = scales["R0_m"], scales["tau_ev_s"]
            line = (
                f"{i + 1:>4} {format_length(pin * r0):>10} {format_length(depin * r0):>10}"
                f" {format_time(t_pin * tau):>10} {format_time(t_depin * tau):>10}"
                f" {100 * rings['solute_fraction'].values[i]:>8.3f}%"
                f" {'-' if np.isnan(spacing) else format_length(spacing * r0):>10}"
            )
        else:
            line = (
                f"{i + 1:>4} {pin:>11.7f} {depin:>11.7f} {t_pin:>9.5f} {t_depin:>9.5f}"
                f" {100 * rings['solute_fraction'].values[i]:>8.3f}%"
                f" {'-' if np.isnan(spacing) else f'{spacing:.5f}':>9}"
            )
        line += f" {rings['creep'].values[i]:>8.1e}"
        if coverage:
            line += f" {rings['coverage'].values[i]:>8.3g}"
        line += f" {'yes' if rings['visible'].values[i] else 'no':>4}"
        lines.append(line)
    if rings.sizes["ring"] == 0:
        lines.append("   (no stick phase: the line slips throughout, a mountain-like deposit)")
    return "\n".join(lines)


def format_rings_summary(rings, scales: dict | None = None) -> str:
    """Visible rings, R_S (or none), and the rule that decides what is visible, in words."""
    count, phases = int(rings["ring_count"]), int(rings["stick_phase_count"])
    r_s = float(rings["innermost_ring_radius"])
    text = f"{count} visible ring{'s' if count != 1 else ''} ({phases} stick phases; {rule_text(rings)})"
    if np.isnan(r_s):
        return text + "; innermost ring radius R_S: none (no visible ring)"
    if rings.attrs.get("innermost_ring_below_particle_size"):
        model = format_length(r_s * scales["R0_m"]) if scales else f"{r_s:.3g} R0"
        where = (
            f"below the particle size ({format_length(rings.attrs['particle_size_m'])}; without the particle rule"
            f" the model gives {model})"
        )
    else:
        where = format_length(r_s * scales["R0_m"]) if scales else f"{r_s:.7f} R0"
    text += f"; innermost ring radius R_S {'=' if where[0].isdigit() else 'is'} {where} (solid circle inside)"
    if rings.attrs.get("innermost_ring_below_continuum"):
        text += "; R_S is below the molecular cut-off length: not a physical radius"
    elif rings.attrs.get("innermost_ring_below_resolution"):
        text += "; R_S is below the resolution: the solid circle is not resolved"
    if int(rings["below_continuum"].sum()):
        text += f"; {int(rings['below_continuum'].sum())} spacings below the cut-off length"
    return text


def format_drop(drop, ds) -> list[str]:
    """What a drop is, where its properties came from, and the numbers derived from it, in lines."""
    scales = drop.scales()
    dried = float(ds["time"].values[-1]) * scales["tau_ev_s"]
    lines = [
        f"drop: R0 = {format_length(drop.radius)}, theta_0 = {math.degrees(drop.theta_0):.3g} deg, theta_e ="
        f" {math.degrees(drop.theta_e):.3g} deg, theta_R = {math.degrees(drop.theta_r):.3g} deg; dries in"
        f" {format_time(dried)}; tau_ev = {format_time(scales['tau_ev_s'])}, tau_re = {scales['tau_re_s']:.3g} s,"
        f" k_ev = {drop.k_ev:.4g}, C = {drop.C:.4g}, alpha = {drop.alpha:g}; Bond number {drop.bond_number:.3g}"
        f" (capillary length {format_length(drop.capillary_length)})"
    ]
    sources = drop.sources
    values = {
        "density": f"{drop.density:.5g} kg/m^3",
        "viscosity": f"{1e3 * drop.viscosity:.5g} mPa s",
        "surface_tension": f"{1e3 * drop.surface_tension:.5g} mN/m",
        "cutoff_length": format_length(drop.cutoff_length),
    }
    if drop.liquid is not None:
        lines.append(f"liquid: {drop.liquid} at {drop.temperature - 273.15:.4g} C")
    for name, value in values.items():
        lines.append(f"  {name.replace('_', ' ')} {value}: {sources.get(name, 'given')}")
    if "evaporation_rate" in sources:
        lines.append(f"  initial evaporation rate {drop.evaporation_rate:.4g} m^3/s: {sources['evaporation_rate']}")
        lines.append(f"  evaporation flux: {drop.as_attrs()['evaporation_flux_note']}")
    if drop.particles is not None:
        p = drop.particles
        lines.append(
            f"particles: {format_length(p.size)}, volume fraction {p.volume_fraction:.4g} (given {p.concentration}),"
            f" density {p.density:.5g} kg/m^3"
        )
    return lines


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
        rings = ring_table(ds) if drop is None else drop.ring_table(ds)
        return ds, rings, deposit_profile(ds, edges)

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
    si = drop is not None and args.units == "si"
    scales = drop.scales() if si else None
    if drop is not None:
        print("\n".join(format_drop(drop, ds)))
    print(format_ring_table(rings, scales))
    print(format_rings_summary(rings, scales))
    print(f"{ds.attrs['outcome_message']}")
    print(
        f"C = {scene.C:g} ({ds.attrs['C_source'] if drop is None else drop.sources['cutoff_length']});"
        f" computed in {1e3 * elapsed:.3g} ms"
        f" (the first call of this process, with its one-time loading of compiled code, {1e3 * first:.3g} ms)"
    )
    write_netcdf(ds, out / "run.nc")
    write_netcdf(rings, out / "rings.nc")
    write_netcdf(profile.to_dataset().assign_attrs(ds.attrs), out / "profile.nc")
    written = [out / "run.nc", out / "rings.nc", out / "profile.nc"]
    if drop is not None:  # SI files whatever --units says: the tables' units are the printout's choice
        write_netcdf(to_physical(ds), out / "run_si.nc")
        write_netcdf(to_physical(rings), out / "rings_si.nc")
        written += [out / "run_si.nc", out / "rings_si.nc"]
    if not args.no_figure:
        # imported here: matplotlib costs ~0.5 s of start-up, which --no-figure should not pay
        from reduced.plotting import plot_run

        plot_run(ds, rings, profile, out / "run.png", units="si" if si else "paper")
        written.append(out / "run.png")
    print("wrote " + ", ".join(str(p) for p in written))
    return 0


def add_units_argument(parser: argparse.ArgumentParser) -> None:
    """``--units si|paper``: how a drop in SI units is printed (and drawn)."""
    parser.add_argument(
        "--units",
        choices=("si", "paper"),
        default="si",
        help="a drop in SI units: its output in SI (mm or um, s or min, degrees; the default) or in the"
        " paper's units (R0, tau_ev, rad); a dimensionless scene is always in the paper's units",
    )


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
    add_units_argument(parser)
    parser.set_defaults(func=command)
