"""``multiring phase-diagram``: ring count over two sweep axes with the Eq. 17 boundary.

multiring phase-diagram --store map.nc --output map.png
"""

from __future__ import annotations

import argparse
from pathlib import Path

from reduced.sweeps.store import journal_path, read_verified

from .options import DEFAULT_OUT, output_file, output_folder
from .sweep import AXIS_HELP, add_run_options, guarded, run_sweep


def command(args) -> int:
    """``multiring phase-diagram``: draw a store's ring count with the Eq. 17 boundary."""
    if args.output is None:
        args.output = output_folder(args.out) / "phase_diagram.png"
    output_file(args.output)
    if not 10 <= args.dpi <= 1200:
        raise ValueError(f"dpi={args.dpi:g} must be in [10, 1200]")
    if args.axis:
        ds, code = guarded(lambda: run_sweep(args))
        if ds is None:
            return code
    else:
        if args.store is None:
            raise ValueError("give --store PATH of a finished sweep, or --axis to run one")
        if not args.store.exists():
            if journal_path(args.store).exists():
                raise ValueError(
                    f"the sweep in {str(args.store)!r} is not finished; run `multiring sweep` with"
                    " the same axes to finish it"
                )
            raise ValueError(f"--store {str(args.store)!r} does not exist")
        ds = read_verified(args.store)
    at = {}
    for text in args.at:
        name, sep, value = text.partition("=")
        if not sep:
            raise ValueError(f"--at {text!r} must read NAME=VALUE")
        at[name.strip()] = value.strip() if name.strip() == "friction" else _float(value, text)
    # imported here: matplotlib costs ~0.5 s of start-up, which other commands should not pay
    from reduced.plotting import plot_phase_diagram

    ax = plot_phase_diagram(ds, x=args.x, y=args.y, **at)
    ax.figure.savefig(args.output, dpi=args.dpi)
    print(f"wrote {args.output}")
    return 0


def _float(value: str, text: str) -> float:
    try:
        return float(value)
    except ValueError:
        raise ValueError(f"--at {text!r}: {value!r} is not a number") from None


def register(subparsers) -> None:
    """Add ``phase-diagram``."""
    fmt = argparse.RawDescriptionHelpFormatter
    p = subparsers.add_parser(
        "phase-diagram",
        help="draw ring count over two sweep axes with the Eq. 17 boundary",
        description="Draw the ring count of a sweep (read from --store, or run with --axis)"
        " over two of its axes as a PNG, with the Eq. 17 multi-ring boundary over it.\n\n" + AXIS_HELP,
        formatter_class=fmt,
    )
    add_run_options(p, store_required=False)
    plot = p.add_argument_group("drawing")
    plot.add_argument(
        "--output",
        type=Path,
        default=None,
        metavar="PNG",
        help="image file to write (default: phase_diagram.png in --out)",
    )
    plot.add_argument(
        "--out", default=DEFAULT_OUT, help="output folder of the image unless --output names it (default: %(default)s)"
    )
    plot.add_argument("--x", default=None, metavar="AXIS", help="horizontal axis (default: the second axis)")
    plot.add_argument("--y", default=None, metavar="AXIS", help="vertical axis (default: the first axis)")
    plot.add_argument(
        "--at",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="value of another axis to cut at (nearest grid value; default its first)",
    )
    plot.add_argument("--dpi", type=float, default=150.0, help="resolution (default 150)")
    p.set_defaults(func=command)
