"""The ``multiring`` command: one entry point over every subcommand, one file each.

Each module of this package adds one subcommand with ``register(subparsers)`` and runs it
with a function set as ``func``; the options shared by several subcommands (the scene, the
integrators' settings) are defined once, in `comparisons.cli.options`. Bad input raises
ValueError, which `main` prints as one line with exit status 2.
"""

from __future__ import annotations

import argparse
import os
import sys
import warnings

from reduced import SimulationError, __version__

from . import paper, phase_diagram, predict, report, run, sweep, theory, thinfilm

#: the subcommands, in the order of --help
SUBCOMMANDS = (run, theory, paper, sweep, phase_diagram, thinfilm, report, predict)


class OneLineParser(argparse.ArgumentParser):
    """Reports a usage error in one line and exits with status 2."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    """The parser of the multiring command with every subcommand."""
    parser = OneLineParser(
        prog="multiring",
        description="Multi-ring deposits of drying drops (Wu, Man & Doi): the reduced Onsager model, "
        "a thin-film check and their comparison. Units: lengths in R0, volumes in V0, times in tau_ev.",
    )
    parser.add_argument("--version", action="version", version=f"multiring {__version__}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", required=True, parser_class=OneLineParser)
    for module in SUBCOMMANDS:
        module.register(subparsers)
    return parser


def main(argv=None) -> int:
    """Run the multiring command; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)

    shown = set()

    def one_line(message, category, filename, lineno, file=None, line=None):
        # a warning of the model (the line creeps, say) is one line, without source location,
        # and once: the same warning from the drop and from its run is one warning
        if str(message) not in shown:
            shown.add(str(message))
            print(f"multiring {args.command}: warning: {message}", file=sys.stderr)

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("always", UserWarning)
            warnings.showwarning = one_line
            return int(args.func(args) or 0)
    except BrokenPipeError:
        # the reader went away (``multiring run | head``): no traceback, and nothing more to say
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141
    except ValueError as err:
        print(f"multiring {args.command}: error: {err}", file=sys.stderr)
        return 2
    except SimulationError as err:
        print(f"multiring {args.command}: run failed: {err}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"multiring {args.command}: interrupted", file=sys.stderr)
        return 130
