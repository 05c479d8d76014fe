"""``multiring verify``: run a model (ours or yours) on the benchmark cases and give it a verdict."""

from __future__ import annotations

import argparse
import sys

from ..verify import CASES, MODEL_CLASSES, NAMED_MODELS, html_page, json_report, regenerate, table
from ..verify import references as stored
from ..verify.protocol import describe
from ..verify.report import summary
from ..verify.runner import FAIL, TIMEOUT, verify
from .options import add_out_argument, output_folder


def _names(text: str) -> list[str]:
    names = [n.strip() for n in text.split(",") if n.strip()]
    for name in names:
        if name not in CASES:
            raise ValueError(f"--cases {name!r} must be among {', '.join(CASES)}")
    return names


def _resolutions(text: str) -> list[float]:
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        raise ValueError(f"--resolutions {text!r} must be numbers separated by commas, e.g. 1,2,4") from None
    if len(values) < 2 or any(not v > 0 for v in values):
        raise ValueError(f"--resolutions {text!r} must be two or more refinement factors > 0, e.g. 1,2,4")
    return sorted(values)


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "verify",
        help="run a model on the benchmark cases and score it against the references",
        description="Run a model of a drying drop (a callable scene -> xarray.Dataset in the project's result "
        "schema, see comparisons.verify.protocol) on the benchmark cases; print a table, write verify.json and "
        "verify.html. Exit status 1 if a check fails.",
    )
    parser.add_argument(
        "--model",
        default="reduced",
        help=f"package.module:function, or one of {', '.join(NAMED_MODELS)} (default: reduced)",
    )
    parser.add_argument(
        "--cases", type=_names, default=None, help=f"comma-separated cases (default: all of {', '.join(CASES)})"
    )
    parser.add_argument(
        "--model-class",
        choices=tuple(MODEL_CLASSES),
        default=None,
        help="the class of references to check (default: the model's model_class, else cap)",
    )
    parser.add_argument("--timeout", type=float, default=TIMEOUT, help="time limit per case, s (default: %(default)s)")
    parser.add_argument(
        "--resolutions",
        type=_resolutions,
        default=None,
        help="refinement factors passed as resolution=..., e.g. 1,2,4: work-precision and the observed order",
    )
    parser.add_argument(
        "--list", action="store_true", help="list the cases and the quantities (with the variables each needs)"
    )
    parser.add_argument(
        "--regenerate",
        action="store_true",
        help="make the references again and report every change beyond the stated uncertainty",
    )
    parser.add_argument("--skip-film", action="store_true", help="with --regenerate: keep the film references")
    parser.add_argument("--references", default=None, help="the references file (default: the package's)")
    add_out_argument(parser)
    parser.set_defaults(func=command)


def regenerate_command(args) -> int:
    """Make the references again; report changes beyond the uncertainty; write the file."""
    old = stored.load_references(args.references)
    classes = ("cap",) if args.skip_film else ("cap", "film")
    new = regenerate(args.cases, classes, progress=lambda n, c: print(f"  {n} ({c}) ...", file=sys.stderr))
    moved = stored.changes(old, new)
    for line in moved + stored.tolerance_problems(new):
        print(line)
    stored.write_references(stored.merge(old, new), args.references)
    where = args.references or stored.default_path()
    print(f"{len(moved)} reference(s) moved beyond their uncertainty; written to {where}")
    return 1 if moved else 0


def list_command() -> int:
    """Print the cases (classes, description, checked quantities) and the protocol's quantities."""
    for case in CASES.values():
        print(f"{case.name}: {case.description}")
        for model_class, checks in case.checks.items():
            print(f"  {model_class}: {', '.join(c.quantity for c in checks)}")
    print()
    print(describe())
    return 0


def command(args: argparse.Namespace) -> int:
    if args.list:
        return list_command()
    if args.regenerate:
        return regenerate_command(args)
    if args.timeout <= 0:
        raise ValueError(f"--timeout {args.timeout!r} must be > 0 (s)")
    out = output_folder(args.out)
    references = stored.load_references(args.references)
    result = verify(args.model, args.cases, model_class=args.model_class, references=references,
                    timeout=args.timeout, resolutions=args.resolutions,
                    progress=lambda n, r: print(f"multiring verify: {n}" + ("" if r is None else f" at {r:g}"),
                                                file=sys.stderr, flush=True))  # fmt: skip
    print(table(result["rows"]))
    (out / "verify.json").write_text(json_report(result))
    (out / "verify.html").write_text(html_page(result))
    print(summary(result))
    print(f"wrote {out / 'verify.json'} and {out / 'verify.html'}")
    return 1 if any(row.verdict == FAIL for row in result["rows"]) else 0
