"""Running a model on the cases: each in a worker process with a time limit, scored against the references.

A bad model gets a verdict, not a crash: a path that does not import, a model that raises,
returns something that is not a result in the schema, returns NaNs, dies, or runs past the
per-case time limit fails that case with the reason; the other cases run. The worker is a
fresh Python process (``spawn``): a model that hangs is ended by the parent, which then
starts a new worker for the next case.
"""

from __future__ import annotations

import dataclasses
import importlib
import inspect
import math
import multiprocessing
import os
import time
import traceback
import warnings

import numpy as np

from .cases import CASES
from .models import NAMED_MODELS
from .protocol import MODEL_CLASSES, NOT_PROVIDED, read_quantity, schema_problems
from .references import load_references

PASS, FAIL, NOT_PROVIDED_VERDICT, NO_REFERENCE = "pass", "FAIL", NOT_PROVIDED, "no reference"
#: the default per-case time limit (s of wall time)
TIMEOUT = 300.0
#: a run faster than this (CPU s) is repeated up to `REPEATS` times (for at most
#: `REPEAT_BUDGET` s together), and the least CPU time kept
FAST_RUN = 2.0
REPEATS = 5
REPEAT_BUDGET = 1.0


class ModelPathError(ValueError):
    """A model path that is not of the form ``package.module:function`` (or a known name)."""


def model_path(spec: str) -> str:
    """The ``package.module:function`` of a model given by path or by name (`NAMED_MODELS`)."""
    spec = NAMED_MODELS.get(spec, spec)
    module, sep, function = spec.partition(":")
    if not sep or not module or not function.isidentifier():
        raise ModelPathError(f"model={spec!r} must be package.module:function or one of {', '.join(NAMED_MODELS)}")
    return spec


def load_model(spec: str):
    """Import the callable `spec` names; an ImportError or AttributeError says why not."""
    module, _, function = model_path(spec).partition(":")
    model = getattr(importlib.import_module(module), function)
    if not callable(model):
        raise TypeError(f"{spec} is a {type(model).__name__}, not a callable")
    return model


def takes_resolution(model) -> bool:
    """Whether the model accepts a ``resolution`` keyword."""
    try:
        parameters = inspect.signature(model).parameters.values()
    except (TypeError, ValueError):
        return False
    return any(p.name == "resolution" or p.kind is inspect.Parameter.VAR_KEYWORD for p in parameters)


def _one_line(err: BaseException) -> str:
    text = str(err).strip().splitlines()
    return f"{type(err).__name__}: {text[0] if text else ''}".rstrip(": ")


def measure(ds, case_name: str, model_class: str) -> dict:
    """The quantities a case checks for a class, read from a result: name -> (values or None, problem)."""
    problems = schema_problems(ds)
    if problems:
        return {"problem": "wrong schema: " + "; ".join(problems)}
    values = {}
    for check in CASES[case_name].checks[model_class]:
        value, problem = read_quantity(ds, check.quantity, check.params)
        values[check.quantity] = (None if value is None else value.tolist(), problem)
    return {"values": values}


def evaluate(model, case_name: str, model_class: str, resolution=None) -> dict:
    """Run `model` on a case and measure it; a raising model gives ``{"problem": ...}``."""
    scene = CASES[case_name].scene

    def run():
        return model(scene) if resolution is None else model(scene, resolution=resolution)

    start = time.process_time()
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            ds = run()
            cpu = time.process_time() - start
            # a fast model's CPU time is the least of a few repeats (as timeit measures): one
            # run of a millisecond is mostly the machine's noise, and a worker's first run
            # also loads the compiled code (0.5 s of the reduced model's first case)
            spent = 0.0
            for _ in range(REPEATS if cpu < FAST_RUN else 0):
                again = time.process_time()
                run()
                cpu = min(cpu, time.process_time() - again)
                spent += time.process_time() - again
                if spent > REPEAT_BUDGET:
                    break
    except Exception as err:  # noqa: BLE001 - any error of a user's model is a verdict
        where = traceback.extract_tb(err.__traceback__)[-1]
        return {"problem": f"the model raised {_one_line(err)} ({os.path.basename(where.filename)}:{where.lineno})",
                "cpu_time": time.process_time() - start}  # fmt: skip
    try:
        result = measure(ds, case_name, model_class)
    except Exception as err:  # noqa: BLE001 - a result the readers cannot parse
        result = {"problem": f"wrong schema: reading the result raised {_one_line(err)}"}
    result["cpu_time"] = cpu
    result["warnings"] = sorted({str(w.message).splitlines()[0] for w in caught})
    return result


def _serve(conn, spec: str) -> None:
    """The worker: load the model, then evaluate (case, class, resolution) requests until None."""
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, 1)  # a model's prints and progress bars would run into the table
    os.dup2(devnull, 2)
    try:
        model = load_model(spec)
    except Exception as err:  # noqa: BLE001 - an import error is a verdict
        conn.send({"problem": f"the model does not import: {_one_line(err)}"})
        return
    conn.send({"model_class": getattr(model, "model_class", None), "resolution": takes_resolution(model)})
    while True:
        request = conn.recv()
        if request is None:
            return
        conn.send(evaluate(model, *request))


class Runner:
    """A model in a worker process: `run` evaluates one case under the time limit."""

    def __init__(self, spec: str, timeout: float = TIMEOUT):
        self.spec = model_path(spec)
        self.timeout = float(timeout)
        self._process = None
        self._conn = None
        self.info = None  # what the worker said when it started

    def _start(self) -> dict:
        context = multiprocessing.get_context("spawn")
        parent, child = context.Pipe()
        self._process = context.Process(target=_serve, args=(child, self.spec), daemon=True)
        self._process.start()
        child.close()
        self._conn = parent
        if not parent.poll(max(self.timeout, 60.0)):
            self.close()
            return {"problem": "the model's module took longer than the time limit to import"}
        try:
            self.info = parent.recv()
        except EOFError:
            self.close()
            return {"problem": "the worker process died while importing the model"}
        if "problem" in self.info:
            self.close()
        return self.info

    def start(self) -> dict:
        """Start the worker if it is not running; what it says about the model."""
        if self._process is not None and self._process.is_alive():
            return self.info
        return self._start()

    def run(self, case_name: str, model_class: str, resolution=None) -> dict:
        """The measured quantities of one case, or ``{"problem": reason}``."""
        info = self.start()
        if "problem" in info:
            return dict(info)
        if resolution is not None and not info["resolution"]:
            return {"problem": "the model takes no resolution keyword"}
        self._conn.send((case_name, model_class, resolution))
        if not self._conn.poll(self.timeout):
            self.close()
            return {"problem": f"timed out: no result within the time limit of {self.timeout:g} s"}
        try:
            return self._conn.recv()
        except EOFError:
            code = self._process.exitcode
            self.close()
            return {"problem": f"the model's process died (exit code {code})"}

    def close(self) -> None:
        """End the worker."""
        if self._process is None:
            return
        try:
            if self._process.is_alive():
                self._conn.send(None)
                self._process.join(1.0)
        except (OSError, EOFError, BrokenPipeError):
            pass
        if self._process.is_alive():
            self._process.terminate()
            self._process.join(5.0)
        if self._process.is_alive():
            self._process.kill()
            self._process.join()
        self._conn.close()
        self._process = self._conn = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


@dataclasses.dataclass
class Row:
    """One line of the verdict: a case's quantity for a model."""

    case: str
    quantity: str
    model_class: str
    verdict: str
    value: list | None = None
    reference: list | None = None
    uncertainty: float = math.nan
    error: float = math.nan
    tolerance: float = math.nan
    digits: float = math.nan
    cpu_time: float = math.nan
    source: str = ""
    reason: str = ""
    resolution: float | None = None
    warnings: list = dataclasses.field(default_factory=list)  #: what the model warned while it ran

    def message(self) -> str:
        """One sentence for a failure: the case, the quantity, value against reference and tolerance."""
        if self.verdict == FAIL and self.value is None:
            return f"{self.case}/{self.quantity}: {self.reason}"
        return (
            f"{self.case}/{self.quantity}: {_fmt(self.value)} against the reference {_fmt(self.reference)}"
            f" +- {self.uncertainty:.2g} ({self.source}); error {self.error:.3g} "
            f"{'>' if self.verdict == FAIL else '<='} tolerance {self.tolerance:.3g}"
        )


def _fmt(values) -> str:
    if values is None:
        return "-"
    text = ", ".join(f"{v:.10g}" for v in values)
    return text if len(values) == 1 else f"[{text}]"


def significant_digits(value, reference, uncertainty: float) -> float:
    """Significant correct digits (as the IVP test set scores them): -log10 of the largest relative error.

    Where a reference component is zero the absolute error counts; the digits are capped
    by what the reference itself supports (its uncertainty) and at 16.
    """
    value, reference = np.asarray(value, float), np.asarray(reference, float)
    scale = np.where(reference != 0.0, np.abs(reference), 1.0)
    relative = float(np.max(np.abs(value - reference) / scale))
    supported = float(np.max(uncertainty / scale)) if uncertainty > 0 else 1e-16
    return float(min(-math.log10(max(relative, 1e-16)), -math.log10(max(supported, 1e-16))))


def score(measured: dict, case_name: str, model_class: str, references: dict, resolution=None) -> list[Row]:
    """The rows of one case: every quantity's verdict against its reference."""
    case = CASES[case_name]
    stored = references.get("cases", {}).get(case_name, {}).get(model_class, {})
    cpu = float(measured.get("cpu_time", math.nan))
    rows = []
    for check in case.checks[model_class]:
        row = Row(case_name, check.quantity, model_class, FAIL, cpu_time=cpu, resolution=resolution,
                  warnings=list(measured.get("warnings", [])))  # fmt: skip
        ref = stored.get(check.quantity)
        if ref is not None:
            row.reference, row.uncertainty, row.source = ref["value"], float(ref["uncertainty"]), ref["source"]
            row.tolerance = check.tolerance(row.reference)
        if "problem" in measured:
            row.reason = measured["problem"]
            rows.append(row)
            continue
        value, problem = measured["values"][check.quantity]
        row.value = value
        if value is None:
            row.verdict = NOT_PROVIDED_VERDICT if problem.startswith(NOT_PROVIDED) else FAIL
            row.reason = problem
        elif ref is None:
            row.verdict, row.reason = NO_REFERENCE, "the data file holds no reference for this quantity"
        elif len(value) != len(row.reference):
            row.reason = f"{len(value)} values, the reference has {len(row.reference)}"
        else:
            row.error = float(np.max(np.abs(np.subtract(value, row.reference))))
            row.digits = significant_digits(value, row.reference, row.uncertainty)
            row.verdict = PASS if row.error <= row.tolerance else FAIL
        rows.append(row)
    return rows


def model_class_of(info: dict, requested: str | None) -> str:
    """The class to verify a model as: asked for, else the model's own ``model_class``, else "cap"."""
    chosen = requested or info.get("model_class") or "cap"
    if chosen not in MODEL_CLASSES:
        raise ValueError(f"model_class={chosen!r} must be one of {', '.join(MODEL_CLASSES)}")
    return chosen


def verify(spec: str, cases=None, *, model_class=None, references=None, timeout=TIMEOUT, resolutions=None,
           progress=None) -> dict:  # fmt: skip
    """Run a model on the cases (all by default) and score it: ``{"model", "model_class", "rows", "problem"}``.

    `resolutions` (a list of refinement factors) runs every case at each, for the
    work-precision diagram and the observed order; without it each case runs once, as
    the model runs by default. Cases that do not apply to the model's class are skipped.
    """
    references = load_references() if references is None else references
    names = list(CASES) if cases is None else list(cases)
    for name in names:
        if name not in CASES:
            raise ValueError(f"case={name!r} must be one of {', '.join(CASES)}")
    rows = []
    with Runner(spec, timeout) as runner:
        info = runner.start()
        chosen = model_class_of(info if "problem" not in info else {}, model_class)
        for name in names:
            if chosen not in CASES[name].checks:
                continue
            for resolution in resolutions or [None]:
                if progress is not None:
                    progress(name, resolution)
                rows += score(runner.run(name, chosen, resolution), name, chosen, references, resolution)
    return {"model": spec, "model_class": chosen, "rows": rows, "problem": info.get("problem", "")}


class CaseFailure(AssertionError):
    """A result that misses a case's references: the message names each quantity, reference and tolerance."""


def assert_case(ds, case_name: str, model_class: str = "cap", *, references=None) -> list[Row]:
    """Check a result of your own model against a case; raise `CaseFailure` naming every failed quantity.

    Returns the rows (a quantity the result cannot give is "not provided", not a failure).
    """
    if case_name not in CASES:
        raise ValueError(f"case={case_name!r} must be one of {', '.join(CASES)}")
    if model_class not in CASES[case_name].checks:
        raise ValueError(f"case {case_name!r} has no references for model_class={model_class!r}")
    references = load_references() if references is None else references
    try:
        measured = measure(ds, case_name, model_class)
    except Exception as err:  # noqa: BLE001 - a result the readers cannot parse
        measured = {"problem": f"wrong schema: reading the result raised {_one_line(err)}"}
    rows = score(measured, case_name, model_class, references)
    failed = [row.message() for row in rows if row.verdict == FAIL]
    if failed:
        raise CaseFailure("\n".join(failed))
    return rows
