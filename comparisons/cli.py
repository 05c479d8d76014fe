"""The ``multiring`` command: one entry point over the subcommands of every layer."""

from __future__ import annotations

import argparse
import importlib
import sys

#: modules whose ``register(subparsers)`` adds subcommands, in the order of --help
SUBCOMMAND_MODULES = (
    "reduced.cli",
    "reduced.sweep_cli",
    "thinfilm.cli",
    "comparisons.report_cli",
)


class OneLineParser(argparse.ArgumentParser):
    """Reports a usage error in one line and exits with status 2."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    parser = OneLineParser(
        prog="multiring",
        description="Multi-ring deposits of drying drops (Wu, Man & Doi): the reduced Onsager model, "
        "a thin-film check and their comparison. Units: lengths in R0, volumes in V0, times in tau_ev.",
    )
    from reduced import __version__

    parser.add_argument("--version", action="version", version=f"multiring {__version__}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name in SUBCOMMAND_MODULES:
        try:
            module = importlib.import_module(name)
        except ModuleNotFoundError as err:
            if err.name != name:  # a real missing dependency inside the module
                raise
            continue
        module.register(subparsers)
    return parser


def main(argv=None) -> int:
    """Run the multiring command; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    from reduced import SimulationError

    try:
        return int(args.func(args) or 0)
    except ValueError as err:
        print(f"multiring {args.command}: error: {err}", file=sys.stderr)
        return 2
    except SimulationError as err:
        print(f"multiring {args.command}: run failed: {err}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"multiring {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
