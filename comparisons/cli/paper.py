"""``multiring paper``: redraw the paper's Figs. 2-6 from simulations."""

from __future__ import annotations

import argparse
import time

from .. import paper
from .options import add_out_argument, output_folder


def command(args: argparse.Namespace) -> int:
    """Redraw the paper's Figs. 2-6."""
    start = time.perf_counter()
    paths = paper.draw_all(output_folder(args.out), progress=not args.no_progress, fmt=args.format)
    for path in paths:
        print(f"wrote {path}")
    print(f"done in {time.perf_counter() - start:.1f} s")
    return 0


def register(subparsers) -> None:
    """Add ``paper``."""
    parser = subparsers.add_parser(
        "paper",
        help="redraw the paper's Figs. 2-6",
        description="Redraw Figs. 2-6 of Wu, Man & Doi with the captions' parameters (C = 10 assumed); each"
        " figure is saved beside a netCDF file of the data it draws.",
    )
    add_out_argument(parser)
    parser.add_argument(
        "--format", choices=paper.FORMATS, default="png", help="figure file format (default: %(default)s)"
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.set_defaults(func=command)
