"""``multiring theory``: the paper's analytic predictions for a scene (Eqs. 15-21)."""

from __future__ import annotations

import argparse
import math

from reduced import theory

from .options import add_scene_arguments, scene_from_args


def command(args: argparse.Namespace) -> int:
    """Print the paper's analytic predictions for a scene."""
    scene = scene_from_args(args)
    pred = theory.predictions(scene)
    possible = "possible" if pred["multiring_possible"] else "not possible"
    which = "Eq. 20, theta_R > theta_c" if scene.theta_r > scene.theta_c else "Eq. 21, theta_R <= theta_c"
    r_s = pred["innermost_ring_radius"]
    rows = [
        f"scene: {scene}",
        f"Eq. 15  ring spacing at r = R0:        Delta L = {pred['ring_spacing_at_R0']:.6g} R0"
        " (Delta L = r [1 - (theta_R/theta_e)^(1/3)])",
        f"Eq. 17  critical k_ev:                 {pred['critical_k_ev']:.6g} (multi-ring {possible} at"
        f" k_ev = {scene.k_ev:g})",
        f"        theta_c = theta_e/sqrt(2):     {pred['theta_c']:.6g} rad",
        f"Eq. 19  g(theta_R):                    {pred['g_at_theta_r']:.6g} R0",
        f"        innermost ring radius R_S:     {r_s:.6g} R0 ({which})"
        if not math.isnan(r_s)
        else "        innermost ring radius R_S:     none (no second ring by Eq. 17)",
        f"Eq. 16  alpha needed to pin at R0:     {pred['alpha_pinning_threshold']:.6g} (alpha = {scene.alpha:g})",
    ]
    print("\n".join(rows))
    return 0


def register(subparsers) -> None:
    """Add ``theory``."""
    parser = subparsers.add_parser(
        "theory",
        help="the paper's analytic predictions for a scene (Eqs. 15-21)",
        description="Print the analytic predictions of Wu, Man & Doi for a scene.",
    )
    add_scene_arguments(parser)
    parser.set_defaults(func=command)
