"""``multiring report``: the validation report (HTML) of the reduced model against the thin film."""

from __future__ import annotations

import argparse
from pathlib import Path

from .options import add_out_argument, output_folder


def command(args: argparse.Namespace) -> int:
    """Compute the report and write it into --out."""
    # imported here: the report pulls in matplotlib and the thin film, which the other
    # commands should not pay for at start-up
    from ..report import build_report

    result = build_report(
        output_folder(args.out), quick=args.quick, progress=not args.no_progress, map_store=args.map_store
    )
    print(f"wrote {result.path}")
    return 0


def register(subparsers) -> None:
    """Add ``report``."""
    parser = subparsers.add_parser(
        "report",
        help="validation report (HTML): the models side by side, cost and accuracy, failures",
        description="Compute the validation report and write index.html with its figures into --out.",
    )
    add_out_argument(parser)
    parser.add_argument(
        "--quick",
        action="store_true",
        help="coarse settings: 8 x 8 maps, about 1.5 minutes on two cores (the full report several times as long)",
    )
    parser.add_argument(
        "--map-store",
        type=Path,
        default=None,
        metavar="PATH",
        help="a sweep store (netCDF) of the validity map's thin films: a finished one is read, not run again;"
        " an interrupted one resumes; else the map is written to it (e.g. from `multiring sweep --model thinfilm`"
        " or an earlier report with the same settings)",
    )
    parser.add_argument(
        "--no-progress",
        action="store_true",
        help="no progress: neither the stage bars nor, when piped, the stage lines",
    )
    parser.set_defaults(func=command)
