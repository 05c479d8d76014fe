"""Subcommands ``report`` and ``predict`` of the multiring command."""

from __future__ import annotations

import argparse
import pathlib


def report_command(args: argparse.Namespace) -> int:
    from .report import build_report

    path = build_report(pathlib.Path(args.out), quick=args.quick, progress=not args.no_progress)
    print(f"wrote {path}")
    return 0


def predict_command(args: argparse.Namespace) -> int:
    from reduced.cli import scene_from_args

    from .predict import QUESTIONS, predict

    scene = scene_from_args(args)
    questions = list(QUESTIONS) if args.question == "all" else [args.question]
    for question in questions:
        print(predict(scene, question, args.tolerance, thin_film_cells=args.n_cells).summary())
    return 0


def register(subparsers) -> None:
    """Add ``report`` and ``predict``."""
    from reduced.cli import add_scene_arguments

    from .predict import QUESTIONS

    rep = subparsers.add_parser(
        "report", help="validation report (HTML): the models side by side, cost and accuracy, failures",
        description="Compute the validation report and write index.html with its figures into --out.",
    )
    rep.add_argument("--out", default="multiring-report", help="output folder (default: %(default)s)")
    rep.add_argument("--quick", action="store_true", help="coarse settings (about 2 minutes instead of about 15)")
    rep.add_argument("--no-progress", action="store_true", help="no progress bar")
    rep.set_defaults(func=report_command)

    pred = subparsers.add_parser(
        "predict", help="answer a question with the cheapest model valid for the scene",
        description="Answer a question about a scene with the cheapest valid model (analytic formula, reduced "
        "model or thin film) and say which model answered and why. Questions: "
        + "; ".join(f"{k}: {v}" for k, v in QUESTIONS.items()),
    )
    add_scene_arguments(pred)
    pred.add_argument("--question", default="all", choices=["all", *QUESTIONS], help="what to answer (default: all)")
    pred.add_argument("--tolerance", type=float, default=1e-2, help="relative tolerance of the answer (default: %(default)g)")
    pred.add_argument("--n-cells", type=int, default=100, help="thin-film cells if it is needed (default: %(default)s)")
    pred.set_defaults(func=predict_command)
