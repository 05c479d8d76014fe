"""``multiring report``: the validation report (HTML) of the reduced model against the thin film, or of one drop."""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

from reduced import Scene

from .options import add_out_argument, add_scene_arguments, drop_from_args, option_flag, output_folder


def command(args: argparse.Namespace) -> int:
    """Compute the report (of the paper's scenes, or of the drop given) and write it into --out."""
    # imported here: the report pulls in matplotlib and the thin film, which the other
    # commands should not pay for at start-up
    from ..report import build_report
    from ..report.drop import build_drop_report

    drop = drop_from_args(args)
    out = output_folder(args.out)
    if drop is None:
        given = [f.name for f in dataclasses.fields(Scene) if getattr(args, f.name) is not None]
        if given:
            raise ValueError(
                f"{option_flag(given[0])}: the report of one drop takes it in SI units (--drop drop.toml, or --radius"
                " with --liquid and --humidity ...); without one, the report validates the paper's scenes"
            )
        result = build_report(out, quick=args.quick, progress=not args.no_progress, map_store=args.map_store)
        print(f"wrote {result.path}")
        return 0
    print(f"wrote {build_drop_report(drop, out, quick=args.quick)}")
    return 0


def register(subparsers) -> None:
    """Add ``report``."""
    parser = subparsers.add_parser(
        "report",
        help="validation report (HTML): the models side by side, cost and accuracy, failures; or of one drop",
        description="Compute the validation report and write index.html with its figures into --out. With a drop"
        " (--drop drop.toml, or the same options as run), the report of that drop: its rings in SI units, the thin"
        " film on the same drop (is the reduced model trusted for it?) and how much the rings depend on what the"
        " paper leaves open (the cut-off length, the stick friction).",
    )
    add_scene_arguments(parser)
    add_out_argument(parser)
    parser.add_argument(
        "--quick",
        action="store_true",
        help="coarse settings: 8 x 8 maps, about 1.5 minutes on two cores (the full report several times as long);"
        " for one drop, the film on 50 cells instead of 100",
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
