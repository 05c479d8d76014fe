"""Section 5: `multiring predict`'s choice of the cheapest valid model for each question."""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

from reduced import Scene

from .. import predict
from . import html
from .progress import stage, update
from .settings import ReportSettings
from .text import fmt

TITLE = "5. Model no more than a scene needs"
ANCHOR = "predict"
#: (scene, tolerance) of the questions asked
PREDICT_CASES = ((Scene(), 1e-2), (Scene(k_ev=0.01, theta_r=0.3), 1e-2), (Scene(k_ev=0.01, theta_r=0.3), 1e-3))
#: the thin film's grid where a question needs it
THIN_FILM_CELLS = 50


def _answer_text(answer) -> str:
    if isinstance(answer, np.ndarray):  # a list of radii: the first four, as a person writes them
        shown = ", ".join(f"{float(x):.4g}" for x in np.ravel(answer)[:4])
        return shown + (f", ... ({answer.size} in all)" if answer.size > 4 else "")
    if isinstance(answer, float):
        return f"{answer:.6g}"
    return str(answer)


def compute_choice(settings: ReportSettings, progress=None) -> xr.Dataset:
    """`predict.predict` for every question but the deposit profile, over `PREDICT_CASES` (dim ``case``).

    The answers differ in kind (a flag, a radius, a list of radii), so each is kept as the
    text the table shows.
    """
    questions = [q for q in predict.QUESTIONS if q != "deposit_profile"]
    bar = stage(progress, "model choice", len(PREDICT_CASES) * len(questions), "questions")
    rows = []
    for scene, tol in PREDICT_CASES:
        for question in questions:
            p = predict.predict(scene, question, tol, thin_film_cells=THIN_FILM_CELLS)
            rows.append(
                (scene.theta_r, scene.k_ev, tol, question, _answer_text(p.answer), p.model, p.seconds, p.reason)
            )
            update(bar)
    theta_r, k_ev, tol, question, answer, model, seconds, reason = (list(column) for column in zip(*rows))
    case = ("case",)
    return xr.Dataset(
        {
            "theta_r": (case, np.array(theta_r, dtype=float), {"units": "rad"}),
            "k_ev": (case, np.array(k_ev, dtype=float), {"units": "1"}),
            "tolerance": (case, np.array(tol, dtype=float), {"units": "1", "long_name": "relative tolerance asked"}),
            "question": (case, np.array(question, dtype=str), {"long_name": "what was asked (predict.QUESTIONS)"}),
            "answer": (case, np.array(answer, dtype=str), {"long_name": "the answer, as the table prints it"}),
            "model": (case, np.array(model, dtype=str), {"long_name": "the cheapest model valid for the question"}),
            "seconds": (case, np.array(seconds, dtype=float), {"units": "s", "long_name": "cost of the answer"}),
            "reason": (case, np.array(reason, dtype=str), {"long_name": "why that model"}),
        },
        attrs={"thin_film_cells": THIN_FILM_CELLS},
    )


def draw_choice(ds: xr.Dataset) -> dict:
    """Section 5 is a table: no figure."""
    return {}


def _conclusion(ds: xr.Dataset) -> str:
    models = [str(m) for m in ds.model.values]
    costs = [fmt(float(s)) for s in ds.seconds.values]  # the costs as the table states them
    by_model = {"reduced": [], "thinfilm": []}
    for model, cost in zip(models, costs):
        key = "thinfilm" if model.startswith("thinfilm") else "reduced" if model == "reduced" else None
        if key is not None:
            by_model[key].append(float(cost) if cost not in ("-", "inf") else math.nan)
    formulas = sum(m.startswith("Eq.") for m in models)
    parts = [f"{formulas} of the {len(models)} questions are answered by a formula at no cost"]
    for key, name in (("reduced", "the reduced model"), ("thinfilm", "the thin film")):
        if by_model[key]:
            parts.append(f"{len(by_model[key])} by {name} (at most {fmt(max(by_model[key]), '.2g')} s)")
    return (
        ", ".join(parts) + ": a question costs a thin-film run only where the reduced model's estimated error is above "
        "the tolerance."
    )


def html_choice(ds: xr.Dataset, figure_paths: dict) -> str:
    """Section 5 as HTML: the questions, their answers and models, and what follows."""
    rows = [
        [
            f"theta_R={float(ds.theta_r[i])}, k_ev={float(ds.k_ev[i]):g}",
            float(ds.tolerance[i]),
            str(ds.question.values[i]),
            str(ds.answer.values[i]),
            str(ds.model.values[i]),
            fmt(float(ds.seconds[i])),
            str(ds.reason.values[i]),
        ]
        for i in range(ds.sizes["case"])
    ]
    return "".join(
        [
            html.heading(TITLE, ANCHOR),
            "<p><code>multiring predict</code> answers with the cheapest model valid for the scene and tolerance:</p>",
            html.table(["scene", "tolerance", "question", "answer", "model", "cost (s)", "why"], rows),
            html.conclusion(_conclusion(ds)),
        ]
    )


def findings_choice(ds: xr.Dataset) -> dict:
    """Section 5 adds nothing to the page's opening list."""
    return {}


def numbers_choice(ds: xr.Dataset) -> dict:
    """Section 5 states no number of its own in ``numbers.json``."""
    return {}
