"""``multiring theory``: the paper's analytic predictions for a scene, beside the simulated values."""

from __future__ import annotations

import argparse
import json
import math

from reduced import phase, ring_table, simulate, theory
from reduced.contract import check_range
from reduced.units import format_length

from ..predict import drop_scales, format_value, json_safe
from .options import add_scene_arguments, drop_from_args, scene_from_args
from .run import add_units_argument

#: the row of the innermost ring radius, the one the particle rule applies to
R_S_ROW = "innermost ring radius R_S"
#: the relative precision `theory` can be asked for: [lowest, highest]
TOLERANCE_RANGE = (1e-12, 0.5)


def rows(scene, tolerance: float, drop=None) -> list[dict]:
    """Each analytic result of the paper with its simulated counterpart (NaN where none); given
    `drop` (a `reduced.PhysicalDrop` of `scene`), the simulated rings are those its particles make
    visible (`reduced.PhysicalDrop.ring_table`)."""
    theory.check_tolerance(tolerance)
    pred = theory.predictions(scene)
    rings = ring_table(simulate(scene)) if drop is None else drop.ring_table(simulate(scene))
    visible = rings.radius_pin.values[rings.visible.values == 1]
    first_spacing = float(visible[0] - visible[1]) if visible.size >= 2 else math.nan
    eq_r_s = "Eq. 20" if scene.theta_r > scene.theta_c else "Eq. 21"
    return [
        {
            "name": "ring spacing at r = R0",
            "equation": "Eq. 15",
            "analytic": pred["ring_spacing_at_R0"],
            "simulated": first_spacing,
            "units": "R0",
        },
        {
            "name": "critical k_ev (multi-ring below)",
            "equation": "Eq. 17",
            "analytic": pred["critical_k_ev"],
            "simulated": phase.simulated_critical_k_ev(scene, rtol=tolerance / 10),
            "units": "1",
        },
        {
            "name": R_S_ROW,
            "equation": eq_r_s,
            "analytic": pred["innermost_ring_radius"],
            "simulated": float(rings.innermost_ring_radius),
            "units": "R0",
        },
        {
            "name": "g(theta_R)",
            "equation": "Eq. 19",
            "analytic": pred["g_at_theta_r"],
            "simulated": math.nan,
            "units": "R0",
        },
        {
            "name": "theta_c = theta_e/sqrt(2)",
            "equation": "Eq. 19",
            "analytic": pred["theta_c"],
            "simulated": math.nan,
            "units": "rad",
        },  # fmt: skip
        {
            "name": "alpha needed to pin at R0",
            "equation": "Eq. 16",
            "analytic": pred["alpha_pinning_threshold"],
            "simulated": math.nan,
            "units": "1",
        },
    ]


def command(args: argparse.Namespace) -> int:
    """Print the paper's analytic predictions for a scene next to the simulated values."""
    # the simulated critical k_ev is bisected to tolerance/10: below TOLERANCE_RANGE's floor the
    # integrator's own rounding, not the tolerance, would decide when the search stops
    check_range("--tolerance", args.tolerance, *TOLERANCE_RANGE)
    scene = scene_from_args(args)
    drop = drop_from_args(args)
    scales = None if drop is None else drop_scales(drop)
    table = rows(scene, args.tolerance, drop)
    multiring = theory.multiring_possible(scene)
    if args.json:
        document = {"scene": scene.as_attrs(), "scales": scales, "multiring_possible": multiring, "results": table}
        print(json.dumps(json_safe(document), allow_nan=False))
        return 0
    shown = scales if args.units == "si" else None
    if shown:
        print(
            f"drop: R0 = {format_value(1.0, 'R0', args.tolerance, shown)}, theta_0 = {math.degrees(scene.theta_0):.4g}"
            f" deg, theta_e = {math.degrees(scene.theta_e):.4g} deg, theta_R = {math.degrees(scene.theta_r):.4g} deg,"
            f" k_ev = {scene.k_ev:.4g}, C = {scene.C:.4g}, alpha = {scene.alpha:g} ({scene.friction} friction)"
        )
    else:
        print(f"scene: {scene}")
    print(f"multi-ring by Eq. 17: {'possible' if multiring else 'not possible'} at k_ev = {scene.k_ev:.4g}")
    width = max(len(r["name"]) for r in table)
    # the particle rule is for the deposit's R_S; g(theta_R) and the spacing are the formulas' lengths
    plain = None if shown is None else {**shown, "particle_size_m": None}
    cells = [
        tuple(
            format_value(r[key], r["units"], args.tolerance, shown if r["name"] == R_S_ROW else plain)
            for key in ("analytic", "simulated")
        )
        for r in table
    ]
    column = max(26, *(len(a) + 2 for a, _ in cells))
    print(f"{'':7} {'':{width}}  {'analytic':<{column}} simulated")
    for r, (analytic, simulated) in zip(table, cells, strict=True):
        print(
            f"{r['equation']:<7} {r['name']:<{width}}  {analytic:<{column}} {simulated if simulated != 'none' else '-'}"
        )
    note = _below_particle_note(table, shown, args.tolerance)
    if note:
        print(note)
    return 0


def _below_particle_note(table: list[dict], scales: dict | None, tolerance: float) -> str:
    """Where R_S is below the particle size: the radii the formula and the model give, said apart."""
    if not scales or scales.get("particle_size_m") is None:
        return ""
    size = scales["particle_size_m"]
    r_s = next(r for r in table if r["name"] == R_S_ROW)
    plain = {**scales, "particle_size_m": None}
    below = [
        f"{format_value(r_s[key], 'R0', tolerance, plain)} by the {label}"
        for key, label in (("analytic", "formula"), ("simulated", "model"))
        if math.isfinite(r_s[key]) and r_s[key] * scales["R0_m"] < size
    ]
    if not below:
        return ""
    return f"R_S without the particle rule: {', '.join(below)}; below one particle ({format_length(size)})"


def register(subparsers) -> None:
    """Add ``theory``."""
    parser = subparsers.add_parser(
        "theory",
        help="the paper's analytic predictions for a scene (Eqs. 15-21), beside the simulated values",
        description="Print the analytic predictions of Wu, Man & Doi for a scene next to the reduced model's"
        " simulated values, rounded to --tolerance.",
    )
    add_scene_arguments(parser)
    parser.add_argument(
        "--tolerance",
        type=float,
        default=1e-3,
        help="relative precision of the values printed, in [1e-12, 0.5] (default: %(default)g)",
    )
    parser.add_argument("--json", action="store_true", help="print the results as one JSON object")
    add_units_argument(parser)
    parser.set_defaults(func=command)
