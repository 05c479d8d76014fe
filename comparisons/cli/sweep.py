"""``multiring sweep``: a model over a grid of scenes, streamed to a resumable store.

    multiring sweep --axis theta_r_ratio=0:1:200 --axis k_ev=log:1e-5:1e-1:200 --store map.nc
    multiring sweep --model thinfilm --n-cells 100 --axis theta_r=0.04:0.36:16 \
        --axis k_ev=log:1e-4:1e-2:16 --store film.nc

The reduced model runs by default; ``--model thinfilm`` runs the thin film
(`comparisons.agreement.ThinFilmSweepModel`) through the same engine and store, one scene a
task, the costliest first.

Bad input raises ValueError (the main command prints it on one line and exits with 2); an
unreachable dask scheduler is reported in one line with exit status 1, Ctrl-C with 130
(finished points are saved; the same command resumes). The axis syntax and the run options
are shared with ``multiring phase-diagram``, which can run a sweep itself.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

import reduced
from reduced.sweeps import make_grid
from reduced.sweeps.executors import check_address
from reduced.units import to_si
from thinfilm import ThinFilmNumerics

from ..agreement import COMPARISON_ANGLE, ConvergedThinFilmSweepModel, ThinFilmSweepModel
from .options import (
    ANGLE_FIELDS,
    DEFAULT_OUT,
    add_numerics_arguments,
    add_scene_arguments,
    drop_from_args,
    numerics_from_args,
    output_folder,
    scene_from_args,
)

AXIS_HELP = """\
An axis: NAME=SPEC, repeated for each axis (the grid is their outer product, in the
order given). NAME is a scene field (theta_0, theta_e, theta_r, k_ev, C, alpha,
friction) or theta_r_ratio (theta_r = ratio * theta_e) or theta_0_ratio. SPEC is
START:STOP:NUM (NUM values, evenly spaced, both ends included), log:START:STOP:NUM
(geometrically spaced) or a comma-separated list of values; angles (theta_0, theta_e,
theta_r) take units (10deg,15deg or 0:20deg:5), a bare number in rad.
Example: --axis theta_r_ratio=0:1:200 --axis k_ev=log:1e-5:1e-1:200"""


#: the most values one --axis may have (the whole grid is limited by --memory-limit)
MAX_AXIS_POINTS = 10**7


def parse_axis(text: str) -> tuple[str, np.ndarray | list]:
    """``NAME=SPEC`` as a name and its values (see `AXIS_HELP`)."""
    name, sep, spec = text.partition("=")
    name = name.strip()
    if not sep or not name or not spec.strip():
        raise ValueError(f"--axis {text!r} must read NAME=SPEC, e.g. k_ev=log:1e-5:1e-1:200")
    parts = spec.split(":")
    if name == "friction":
        return name, [v.strip() for v in spec.split(",")]
    try:
        value = _axis_value(name)
        if parts[0] == "log" and len(parts) == 4:
            start, stop, num = value(parts[1]), value(parts[2]), _count(parts[3], text)
            if not (start > 0 and stop > 0):
                raise ValueError(f"--axis {text!r}: a log axis needs START and STOP > 0")
            return name, np.geomspace(start, stop, num)
        if len(parts) == 3:
            return name, np.linspace(value(parts[0]), value(parts[1]), _count(parts[2], text))
        if len(parts) == 1:
            return name, np.array([value(v) for v in spec.split(",")])
    except ValueError as exc:
        if str(exc).startswith("--axis"):
            raise
        raise ValueError(f"--axis {text!r}: {exc}") from None
    raise ValueError(f"--axis {text!r}: SPEC must be START:STOP:NUM, log:START:STOP:NUM or v1,v2,...")


def _axis_value(name: str):
    """The reader of one value of axis `name`: an angle with units (10deg, 0.2rad) or a bare
    number in rad for theta_0, theta_e and theta_r, as their options take it; else a number."""
    if name in ANGLE_FIELDS:
        return lambda text: to_si(f"--axis {name}", text.strip(), "angle")
    return float


def _count(text: str, whole: str) -> int:
    try:
        num = int(text)
    except ValueError:
        raise ValueError(f"--axis {whole!r}: NUM={text!r} must be a whole number") from None
    if not 1 <= num <= MAX_AXIS_POINTS:
        raise ValueError(f"--axis {whole!r}: NUM={num} must be in [1, {MAX_AXIS_POINTS:.0e}]")
    return num


#: the models `multiring sweep` runs
MODELS = ("reduced", "thinfilm")


def add_model_options(parser: argparse.ArgumentParser) -> None:
    """--model and the thin film's settings a sweep of it takes."""
    group = parser.add_argument_group("model")
    group.add_argument("--model", choices=MODELS, default="reduced", help="the model to run (default: reduced)")
    film = {
        "n_cells": ThinFilmNumerics().n_cells,
        "volume_end": ThinFilmNumerics().volume_end,
        "angle": COMPARISON_ANGLE,
    }
    group.add_argument(
        "--n-cells", type=int, default=film["n_cells"], metavar="N", help="thin film: cells (default: %(default)s)"
    )
    group.add_argument(
        "--volume-end",
        type=float,
        default=film["volume_end"],
        metavar="V",
        help="thin film: stop at V/V0 = V at the latest (default: %(default)g)",
    )
    group.add_argument(
        "--angle", default=film["angle"], help="thin film: the angle driving the line, volume, fit or local"
        " (default: %(default)s)"
    )  # fmt: skip
    group.add_argument(
        "--target", type=float, default=None, metavar="E", help="thin film: refine each scene (thinfilm.converge,"
        " from --n-cells) until its ring radii's relative error estimates reach E, stored with the estimates"
    )  # fmt: skip
    group.add_argument(
        "--budget", type=float, default=60.0, metavar="S", help="with --target: CPU seconds a scene's levels may"
        " take (default: %(default)g)"
    )  # fmt: skip


def model_from_args(args):
    """The model `--model` names: None for the reduced one, else the thin film's `SweepModel`."""
    if getattr(args, "model", "reduced") == "reduced":
        if getattr(args, "target", None) is not None:
            raise ValueError(f"--target {args.target:g} refines the thin film: give it with --model thinfilm")
        return None
    if getattr(args, "target", None) is not None:
        return ConvergedThinFilmSweepModel(
            args.target, n_cells=args.n_cells, angle=args.angle, budget=args.budget, volume_end=args.volume_end
        )
    return ThinFilmSweepModel(n_cells=args.n_cells, angle=args.angle, volume_end=args.volume_end)


def add_run_options(parser: argparse.ArgumentParser, store_required: bool) -> None:
    """The axes, the scene and numerics, and how to run and store a sweep."""
    parser.add_argument(
        "--axis",
        action="append",
        default=[],
        metavar="NAME=SPEC",
        help="an axis, repeated for each (see above; e.g. k_ev=log:1e-5:1e-1:200)",
    )
    add_scene_arguments(parser)
    add_numerics_arguments(parser)
    run = parser.add_argument_group("running")
    run.add_argument(
        "--store",
        type=Path,
        required=store_required,
        metavar="PATH",
        help="netCDF file the results stream to; run the same command again to resume an"
        " interrupted sweep (saved points are not run again)",
    )
    run.add_argument("--workers", type=int, default=None, metavar="N", help="local processes (default: all cores)")
    run.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="run on a dask.distributed cluster at this scheduler address, e.g. tcp://host:8786",
    )
    run.add_argument(
        "--timeout",
        type=float,
        default=10.0,
        metavar="S",
        help="seconds to wait for the scheduler to answer (default 10)",
    )
    run.add_argument(
        "--max-rings",
        default="128",
        metavar="N",
        help="keep the N outermost rings per point in the ring table, 'none' for all (default 128);"
        " ring_count is always complete",
    )
    run.add_argument(
        "--memory-limit",
        type=float,
        default=4.0,
        metavar="GIB",
        help="the most memory (GiB) the results may take; a larger sweep is refused before it starts (default 4)",
    )
    run.add_argument("--no-progress", action="store_true", help="no progress bar")


def _max_rings(text: str):
    if text.strip().lower() == "none":
        return None
    try:
        return int(text)
    except ValueError:
        raise ValueError(f"--max-rings {text!r} must be a whole number or 'none'") from None


def run_sweep(args):
    """Run the sweep the options describe (see `add_run_options`)."""
    if not args.axis:
        raise ValueError("give at least one --axis NAME=SPEC, e.g. --axis k_ev=log:1e-5:1e-1:50")
    axes = dict(parse_axis(a) for a in args.axis)
    if len(axes) != len(args.axis):
        raise ValueError("an axis is given twice: " + ", ".join(args.axis))
    if args.scheduler is not None:
        check_address(args.scheduler)
    if args.no_progress or not sys.stderr.isatty():  # no bar: one line for the stage instead
        points = make_grid(scene_from_args(args), axes).size  # (validates every point first)
        where = f" into {args.store}" if args.store else ""
        model = getattr(args, "model", "reduced")
        print(f"multiring {args.command}: sweeping {points} {model} scenes{where} ...", file=sys.stderr, flush=True)
    drop = drop_from_args(args)
    model = model_from_args(args)
    return reduced.sweep(
        scene_from_args(args),
        numerics=numerics_from_args(args) if model is None else None,
        model=model,
        store=args.store,
        workers=args.workers,
        scheduler=args.scheduler,
        timeout=args.timeout,
        max_rings=_max_rings(args.max_rings),
        memory_limit=args.memory_limit * 2**30,
        attrs=None if drop is None else drop.as_attrs(),
        progress=False if args.no_progress else None,
        **axes,
    )


def guarded(run):
    """Run a sweep; an interruption is one line (the main command reports the other errors)."""
    try:
        return run(), 0
    except KeyboardInterrupt:
        print("multiring: interrupted; finished points are saved, run the same command to resume", file=sys.stderr)
        return None, 130


def command(args) -> int:
    """``multiring sweep``: run a sweep into a store."""
    if args.store is None:  # the store in --out, as every command writes there
        args.store = output_folder(args.out) / "sweep.nc"
    ds, code = guarded(lambda: run_sweep(args))
    if ds is None:
        return code
    failed = int((~reduced.contract.succeeded(ds["outcome"])).sum())
    print(f"{ds['outcome'].size} {ds.attrs['model']} scenes in {args.store} ({failed} failed runs)")
    return 0


def register(subparsers) -> None:
    """Add ``sweep``."""
    fmt = argparse.RawDescriptionHelpFormatter
    p = subparsers.add_parser(
        "sweep",
        help="run a model (reduced or thin film) over a grid of scenes into a netCDF store",
        description="Run a model (the reduced one, or --model thinfilm) at every point of a grid of scenes, in"
        " parallel,"
        " streaming results to a netCDF store; an interrupted sweep resumes when run again.\n\n" + AXIS_HELP,
        formatter_class=fmt,
    )
    add_model_options(p)
    add_run_options(p, store_required=False)
    p.add_argument(
        "--out",
        default=DEFAULT_OUT,
        help="output folder: the store is %(default)s/sweep.nc unless --store names it (default: %(default)s)",
    )
    p.set_defaults(func=command)
