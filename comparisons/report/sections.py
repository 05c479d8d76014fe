"""The report's sections, in order: each a name and the three functions that make it.

A section computes a Dataset from the settings (the only step that runs a model), draws
figures from that Dataset and writes its HTML from the Dataset and the figures' paths;
`findings` and `numbers` read the same Dataset for the page's opening conclusions and for
``numbers.json``. The driver (`comparisons.report.build_report`) calls them in that order.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

from . import choice, cost, deposits, failures, fit, profile, rings


@dataclasses.dataclass(frozen=True, kw_only=True)
class Section:
    """One section of the report.

    `name` is the stem of its data file (``<name>.nc``); `compute(settings, progress)`
    returns the Dataset, `draw(ds)` a dict figure name -> matplotlib Figure (saved as
    ``<figure name>.png``), `html(ds, figure_paths)` the section's markup, `findings(ds)`
    the sentences (by key) it adds to the page's conclusions, `numbers(ds)` its entries of
    ``numbers.json``.
    """

    name: str
    title: str
    anchor: str
    compute: Callable
    draw: Callable
    html: Callable
    findings: Callable
    numbers: Callable

    @classmethod
    def of(cls, module, name: str) -> Section:
        """The section whose functions are ``compute_<name>`` ... ``numbers_<name>`` of `module`."""
        return cls(
            name=name,
            title=module.TITLE,
            anchor=module.ANCHOR,
            **{job: getattr(module, f"{job}_{name}") for job in ("compute", "draw", "html", "findings", "numbers")},
        )


SECTIONS = tuple(
    Section.of(module, name)
    for module, name in (
        (rings, "rings"),
        (profile, "profile"),
        (cost, "cost"),
        (failures, "failures"),
        (choice, "choice"),
        (fit, "fit"),
        (deposits, "deposits"),
    )
)
#: the order of the conclusions the page opens with, by the key a section's `findings` gives them
FINDINGS_ORDER = ("rings", "validity", "speed", "failures", "alpha", "deposits", "fit", "theta_r_zero")

if len({s.anchor for s in SECTIONS}) != len(SECTIONS):
    raise ValueError(f"two sections share an anchor: {[s.anchor for s in SECTIONS]}")
