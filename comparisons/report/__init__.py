"""The validation report: both models side by side, cost against accuracy, where methods fail.

`build_report(out, quick=...)` makes each section of `SECTIONS` in turn: it computes the
section's Dataset with the functions of `comparisons.agreement`, `comparisons.reduced_methods`,
`comparisons.thinfilm_methods`, `comparisons.fit_methods` and `comparisons.predict` (the
code paths the tests assert) and saves it as ``<section>.nc``, draws its figures from that
Dataset alone as PNG files beside it, and writes its HTML from the Dataset and the figures.
``index.html`` opens with the conclusions the sections' Datasets give, then a table of
contents; each section ends with the sentence that follows from its charts, and the
package versions close it. ``numbers.json`` holds every number the report states. The
result is a `ReportResult`: the page's path, those numbers and each section's Dataset.
"""

from __future__ import annotations

import dataclasses
import json
import pathlib
import resource
import time

from reduced.contract import write_netcdf
from reduced.plotting import pyplot

from . import page
from .progress import ReportProgress
from .sections import FINDINGS_ORDER, SECTIONS, Section
from .settings import RING_TOLERANCE, SPEED_ACCURACY, ReportSettings

__all__ = [
    "RING_TOLERANCE",
    "SECTIONS",
    "SPEED_ACCURACY",
    "ReportProgress",
    "ReportResult",
    "ReportSettings",
    "Section",
    "build_report",
    "write_section",
]


@dataclasses.dataclass(frozen=True)
class ReportResult:
    """What `build_report` made: the page, the numbers it states, and each section's Dataset."""

    path: pathlib.Path
    numbers: dict
    data: dict


def write_section(section: Section, ds, out: pathlib.Path) -> str:
    """Save a section's Dataset as ``<name>.nc`` and its figures as PNG files in `out`; its HTML."""
    write_netcdf(ds, out / f"{section.name}.nc")
    plt = pyplot()
    paths = {}
    for name, fig in section.draw(ds).items():
        paths[name] = f"{name}.png"
        fig.savefig(out / paths[name], dpi=110)
        plt.close(fig)
    return section.html(ds, paths)


def _cpu_seconds() -> float:
    """CPU seconds of this process and of its children that have ended (a sweep's worker processes)."""
    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    return time.process_time() + children.ru_utime + children.ru_stime


def build_report(out, quick: bool = False, progress: bool = True, map_store=None) -> ReportResult:
    """Compute the report and write ``index.html``, its figures, their data and ``numbers.json`` into `out`.

    `progress`: on a terminal a bar per stage, piped one line per stage on stderr
    (`ReportProgress`); False is silent. `map_store`: the validity map's sweep store
    (`ReportSettings.map_store`).
    """
    out = pathlib.Path(out)
    out.mkdir(parents=True, exist_ok=True)
    settings = ReportSettings.quick() if quick else ReportSettings.full()
    if map_store is not None:
        settings = dataclasses.replace(settings, map_store=str(map_store))
    start, cpu_start = time.perf_counter(), _cpu_seconds()
    stages = ReportProgress(enabled=progress)
    data, bodies = {}, []
    try:
        for section in SECTIONS:
            data[section.name] = section.compute(settings, stages)
            bodies.append(write_section(section, data[section.name], out))
    finally:
        stages.close()
    seconds, cpu_seconds = time.perf_counter() - start, _cpu_seconds() - cpu_start
    found = {key: text for section in SECTIONS for key, text in section.findings(data[section.name]).items()}
    findings = [found[key] for key in FINDINGS_ORDER if key in found]
    numbers = {key: value for section in SECTIONS for key, value in section.numbers(data[section.name]).items()}
    numbers.update(seconds=seconds, cpu_seconds=cpu_seconds, summary=" ".join(findings))
    toc = [(section.anchor, section.title) for section in SECTIONS]
    (out / "index.html").write_text(page.page(findings, toc, bodies, seconds, quick, cpu_seconds))
    (out / "numbers.json").write_text(json.dumps(numbers, indent=1, allow_nan=True))
    return ReportResult(out / "index.html", numbers, data)
