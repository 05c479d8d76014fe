"""``multiring predict``: answer a question with the cheapest model valid for the scene."""

from __future__ import annotations

import argparse
import json

from ..predict import QUESTIONS, drop_scales, json_safe, predict
from .options import add_out_argument, add_scene_arguments, drop_from_args, output_folder, scene_from_args
from .run import add_units_argument


def command(args: argparse.Namespace) -> int:
    """Answer the question (or all of them) and say which model answered and why; every value,
    unrounded, goes to ``predict.json`` in args.out."""
    scene = scene_from_args(args)
    drop = drop_from_args(args)
    out = output_folder(args.out)
    scales = None if drop is None else drop_scales(drop)
    questions = list(QUESTIONS) if args.question == "all" else [args.question]
    answers = [predict(scene, q, args.tolerance, thin_film_cells=args.n_cells, drop=drop) for q in questions]
    document = {"scene": scene.as_attrs(), "scales": scales, "answers": [a.as_dict() for a in answers]}
    text = json.dumps(json_safe(document), allow_nan=False)
    path = out / "predict.json"
    path.write_text(text + "\n")
    if args.json:
        print(text)
        return 0
    for answer in answers:
        print(answer.summary(scales if args.units == "si" else None))
    print(f"wrote {path} (every value, unrounded)")
    return 0


def register(subparsers) -> None:
    """Add ``predict``."""
    parser = subparsers.add_parser(
        "predict",
        help="answer a question with the cheapest model valid for the scene",
        description="Answer a question about a scene with the cheapest valid model (analytic formula, reduced "
        "model or thin film) and say which model answered and why; values are rounded to the tolerance. "
        "Questions: " + "; ".join(f"{k}: {v}" for k, v in QUESTIONS.items()),
    )
    add_scene_arguments(parser)
    parser.add_argument("--question", default="all", choices=["all", *QUESTIONS], help="what to answer (default: all)")
    parser.add_argument(
        "--tolerance", type=float, default=1e-2, help="relative tolerance of the answer (default: %(default)g)"
    )
    parser.add_argument(
        "--n-cells", type=int, default=100, help="thin-film cells if it is needed (default: %(default)s)"
    )
    parser.add_argument("--json", action="store_true", help="print the answers as one JSON object")
    add_out_argument(parser)
    add_units_argument(parser)
    parser.set_defaults(func=command)
