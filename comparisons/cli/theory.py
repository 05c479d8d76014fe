"""``multiring theory``: the paper's analytic predictions for a scene, beside the simulated values."""

from __future__ import annotations

import argparse
import json
import math

from reduced import phase, ring_table, simulate, theory
from reduced.contract import check_range

from ..predict import format_value, json_safe
from .options import add_scene_arguments, drop_from_args, scene_from_args

#: the relative precision `theory` can be asked for: [lowest, highest]
TOLERANCE_RANGE = (1e-12, 0.5)


def rows(scene, tolerance: float) -> list[dict]:
    """Each analytic result of the paper with its simulated counterpart (NaN where none)."""
    theory.check_tolerance(tolerance)
    pred = theory.predictions(scene)
    rings = ring_table(simulate(scene))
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
            "name": "innermost ring radius R_S",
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
    scales = None if drop is None else drop.scales()
    table = rows(scene, args.tolerance)
    multiring = theory.multiring_possible(scene)
    if args.json:
        document = {"scene": scene.as_attrs(), "scales": scales, "multiring_possible": multiring, "results": table}
        print(json.dumps(json_safe(document), allow_nan=False))
        return 0
    print(f"scene: {scene}")
    print(f"multi-ring by Eq. 17: {'possible' if multiring else 'not possible'} at k_ev = {scene.k_ev:g}")
    width = max(len(r["name"]) for r in table)
    print(f"{'':7} {'':{width}}  {'analytic':<26} simulated")
    for r in table:
        analytic = format_value(r["analytic"], r["units"], args.tolerance, scales)
        simulated = format_value(r["simulated"], r["units"], args.tolerance, scales)
        print(f"{r['equation']:<7} {r['name']:<{width}}  {analytic:<26} {simulated if simulated != 'none' else '-'}")
    return 0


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
    parser.set_defaults(func=command)
