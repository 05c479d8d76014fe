"""The ``multiring`` command: one entry point over every subcommand, one file each.

Each module of this package adds one subcommand with ``register(subparsers)`` and runs it
with a function set as ``func``; the options shared by several subcommands (the scene, the
integrators' settings) are defined once, in `comparisons.cli.options`. Bad input raises
ValueError, which `main` prints as one line with exit status 2.

A command line that names a subcommand imports that subcommand's module only: some of
them load the thin film, scipy.optimize or scipy.ndimage (~0.5 s together), which
``multiring run`` should not wait for. ``multiring --help`` imports them all. The models
themselves (numpy, numba, xarray: ~1 s) are imported once `main` has set its Ctrl-C handler,
so an interruption while they load is one line too.
"""

from __future__ import annotations

import _thread
import argparse
import difflib
import gc
import importlib
import os
import re
import signal
import sys
import time
import warnings

#: exit statuses, as ``multiring --help`` lists them
EXIT_RUN_FAILED = 1  # a run could not finish, or a dask scheduler did not answer
EXIT_BAD_INPUT = 2  # bad input: one line naming the argument
EXIT_STORE = 3  # a file or store that cannot be read or written (damaged, full disk, in use)
EXIT_WORKER_DIED = 4  # a worker process of a sweep died; finished points are saved
EXIT_INTERRUPTED = 130  # Ctrl-C; finished points are saved

EXIT_CODES_HELP = (
    "exit status: 0 done; 1 a run failed or a scheduler did not answer; 2 bad input; 3 a file or store"
    " cannot be read or written (damaged, full disk, read-only, in use by another sweep); 4 a sweep's worker"
    " died; 130 interrupted. A sweep keeps every finished point: run the same command again to resume."
)

#: the subcommands, in the order of --help: name -> its module in this package
SUBCOMMANDS = {
    "run": "run",
    "theory": "theory",
    "paper": "paper",
    "sweep": "sweep",
    "phase-diagram": "phase_diagram",
    "thinfilm": "thinfilm",
    "report": "report",
    "predict": "predict",
    "fit": "fit",
    "verify": "verify",
}


class OneLineParser(argparse.ArgumentParser):
    """Reports a usage error in one line and exits with status 2."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The parser of the multiring command: with subcommand `command` only if that names one, else with all."""
    from reduced import __version__  # imported here: see the module docstring

    parser = OneLineParser(
        prog="multiring",
        description="Multi-ring deposits of drying drops (Wu, Man & Doi): the reduced Onsager model, "
        "a thin-film check and their comparison. Units: lengths in R0, volumes in V0, times in tau_ev.",
        epilog=EXIT_CODES_HELP,
    )
    parser.add_argument("--version", action="version", version=f"multiring {__version__}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", required=True, parser_class=OneLineParser)
    for name in [command] if command in SUBCOMMANDS else SUBCOMMANDS:
        importlib.import_module(f"{__name__}.{SUBCOMMANDS[name]}").register(subparsers)
    parser.subcommands = subparsers.choices  # name -> its parser, for the unknown options' suggestions
    return parser


def _named_command(argv: list[str]) -> str | None:
    """The subcommand a command line names: its first word that is not an option (the
    options before a subcommand take no value), or None."""
    return next((word for word in argv if not word.startswith("-")), None)


def _run_failures() -> tuple[type[Exception], ...]:
    """The errors of a model run that could not finish, for exit status 1.

    The thin film's error only once a command has imported the thin film: importing it for
    this alone would cost every command ~0.5 s (py-pde and scipy), and a command that has
    not imported it cannot raise its error.
    """
    from reduced import SimulationError  # imported here: see the module docstring

    solver = sys.modules.get("thinfilm.solver")
    return (SimulationError,) if solver is None else (SimulationError, solver.ThinFilmError)


#: a number in a warning's text: warnings that differ only in numbers have one cause
_NUMBER = re.compile(r"[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?")

#: set by the first Ctrl-C of a ``multiring`` process (see `_on_interrupt`)
_interrupted = False


def _on_interrupt(signum, frame):
    """The first Ctrl-C raises KeyboardInterrupt where the command is (it saves what finished and
    says so); a second one, while it does, ends the process at once, with the same status."""
    global _interrupted
    if _interrupted:
        os.write(2, b"multiring: interrupted\n")
        os._exit(EXIT_INTERRUPTED)
    _interrupted = True
    raise KeyboardInterrupt


def _on_unraisable(unraisable) -> None:
    """A Ctrl-C that landed in a finaliser or a weakref callback, where Python ignores exceptions
    (it printed "Exception ignored in ..." with a traceback, and the command went on): raised
    again, so that it reaches the command; any other unraisable error as Python reports it."""
    global _interrupted
    if issubclass(unraisable.exc_type, KeyboardInterrupt) and _interrupted:
        # delivered again by another thread once this hook has returned (raised in the hook
        # itself, or while it waits for a thread to start, Python would ignore it once more)
        _interrupted = False
        _thread.start_new_thread(_interrupt_main_soon, ())
        return
    sys.__unraisablehook__(unraisable)


def _interrupt_main_soon() -> None:
    """Ctrl-C for the main thread, a moment from now (`_on_unraisable`)."""
    time.sleep(0.01)
    _thread.interrupt_main(signal.SIGINT)


def _on_late_interrupt(signum, frame):
    """A Ctrl-C after the command has returned, while the interpreter shuts down: no traceback."""
    os.write(2, b"multiring: interrupted\n")
    os._exit(EXIT_INTERRUPTED)


def main(argv=None) -> int:
    """Run the multiring command; returns the exit status.

    Without `argv`, the command line is the process's own (``sys.argv``), as the ``multiring``
    script and ``python -m comparisons.cli`` call it, and the process ends with the command:
    then Ctrl-C ends any command with status 130 and one line (`_on_interrupt`).
    """
    global _interrupted
    if argv is not None:
        return _command(list(argv))
    _interrupted = False
    signal.signal(signal.SIGINT, _on_interrupt)
    sys.unraisablehook = _on_unraisable
    try:
        code = _command(sys.argv[1:])
    except KeyboardInterrupt:  # between the command's own handlers (while importing, say)
        print("multiring: interrupted", file=sys.stderr)
        code = EXIT_INTERRUPTED
    finally:
        signal.signal(signal.SIGINT, _on_late_interrupt)
        # The process ends now: the cycle collector's passes at exit over the ~250k objects of
        # numba, xarray and matplotlib (~0.4 s of ``multiring run``) would free only what the
        # end of the process frees anyway. Frozen, they are left out; every file is closed.
        gc.freeze()
    if code == EXIT_INTERRUPTED:
        # ended here: an interrupt that landed inside an import can leave the interpreter to
        # end the process by SIGINT itself (status -2, seen 1 in 6 times) instead of 130
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(code)
    return code


def _command(argv: list[str]) -> int:
    """Run the subcommand `argv` names; its errors become one line on stderr and an exit status."""
    name = _named_command(argv)
    try:
        parser = build_parser(name)
        args, unknown = parser.parse_known_args(_joined_negative_values(argv))
        if unknown:
            return _unknown_options(parser, args.command, unknown)
    except KeyboardInterrupt:
        print(f"multiring{f' {name}' if name in SUBCOMMANDS else ''}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except SystemExit as exit_:  # argparse's one-line error (status 2), --help or --version (0)
        return exit_.code

    from reduced.sweeps import StoreError, WorkerDiedError  # imported here: see the module docstring

    seen: dict[tuple, set] = {}

    def one_line(message, category, filename, lineno, file=None, line=None):
        # a warning of the model (the line creeps, say) is one line, without source location,
        # and once per cause: the same text again is not repeated, the same warning with other
        # numbers (another run's k_ev) is counted, and the count said once at the end
        cause = (category, _NUMBER.sub("#", str(message)))
        if cause not in seen:
            print(f"multiring {args.command}: warning: {message}", file=sys.stderr)
        seen.setdefault(cause, set()).add(str(message))

    def say_repeats():
        for (category, _), texts in seen.items():
            if len(texts) > 1:
                more = f"{len(texts) - 1} more time{'s' if len(texts) > 2 else ''}"
                print(f"multiring {args.command}: ({category.__name__} {more}, with other numbers)", file=sys.stderr)

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("always", UserWarning)
            warnings.showwarning = one_line
            try:
                return int(args.func(args) or 0)
            finally:
                say_repeats()
    except KeyboardInterrupt:
        print(f"multiring {args.command}: interrupted; what finished is saved", file=sys.stderr)
        return EXIT_INTERRUPTED
    except SystemError:
        # compiled code (numba) that an interruption reaches turns the KeyboardInterrupt into a
        # SystemError "returned a result with an exception set"; any other one is a bug, shown
        if not _interrupted:
            raise
        print(f"multiring {args.command}: interrupted; what finished is saved", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:
        # the reader went away (``multiring run | head``): no traceback, and nothing more to say
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141
    except (ValueError, TypeError) as err:
        print(f"multiring {args.command}: error: {err}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except ArithmeticError as err:
        # a number a user gave that overflows on the way (every known case is a range error
        # before this; this keeps an unforeseen one to one line with the input named)
        print(f"multiring {args.command}: error: a number given is out of range ({err})", file=sys.stderr)
        return EXIT_BAD_INPUT
    except _run_failures() as err:
        print(f"multiring {args.command}: run failed: {err}", file=sys.stderr)
        return EXIT_RUN_FAILED
    except ConnectionError as err:
        print(f"multiring {args.command}: {err}", file=sys.stderr)
        return EXIT_RUN_FAILED
    except StoreError as err:
        print(f"multiring {args.command}: {err}", file=sys.stderr)
        return EXIT_STORE
    except WorkerDiedError as err:
        print(f"multiring {args.command}: {err}", file=sys.stderr)
        return EXIT_WORKER_DIED
    except OSError as err:  # a file or folder the command cannot read or write
        where = f" ({err.filename})" if err.filename else ""
        print(f"multiring {args.command}: {err.strerror or err}{where}", file=sys.stderr)
        return EXIT_STORE
    except MemoryError:
        print(f"multiring {args.command}: out of memory; ask for a smaller grid or fewer bins", file=sys.stderr)
        return EXIT_BAD_INPUT


def _unknown_options(parser: argparse.ArgumentParser, command: str, unknown: list[str]) -> int:
    """One line naming the subcommand, the first unknown option and the nearest known one; status 2."""
    known = sorted(set(re.findall(r"--[a-z0-9][a-z0-9-]*", parser.subcommands[command].format_help())))
    word = unknown[0].split("=", 1)[0]
    # compared without the leading "--", which every option shares
    nearest = difflib.get_close_matches(word.lstrip("-"), [o[2:] for o in known], n=1, cutoff=0.7)
    hint = f"; did you mean --{nearest[0]}?" if nearest else f"; see multiring {command} --help"
    what = "option" if word.startswith("-") else "argument"
    print(f"multiring {command}: error: unknown {what} {word}{hint}", file=sys.stderr)
    return EXIT_BAD_INPUT


def _joined_negative_values(argv: list[str]) -> list[str]:
    """``--radius -1mm`` as ``--radius=-1mm``: argparse reads a word that starts with "-" and is not
    a plain negative number as an option, so a negative quantity with units would be "expected one
    argument" instead of the range error the option's own check gives."""
    joined: list[str] = []
    for word in argv:
        previous = joined[-1] if joined else ""
        negative = len(word) > 1 and word[0] == "-" and word[1] in "0123456789."
        if negative and previous.startswith("--") and "=" not in previous and previous != "--":
            joined[-1] = f"{previous}={word}"
        else:
            joined.append(word)
    return joined
