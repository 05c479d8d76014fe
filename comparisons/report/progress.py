"""The report's stages on stderr, with a bar for the runs of each."""

from __future__ import annotations

import sys

from tqdm.auto import tqdm

from ..progress import Stages


class ReportProgress:
    """The report's stages (`comparisons.progress.Stages`) and a bar for the runs of each.

    On a terminal the stage bar names the stage and its size ("multiring report 3/10:
    validity map [64 runs]") and a second bar counts its runs; piped, each stage is one
    line on stderr and nothing else is written; disabled, nothing at all.
    """

    #: the stages of the report, in order
    NAMES = (
        "ring positions",
        "parabolic profile",
        "validity map",
        "reduced integrators",
        "thin-film grid and tolerance",
        "failure map",
        "explicit Euler and stick friction",
        "model choice",
        "identifiability map",
        "whole deposits",
    )

    def __init__(self, enabled: bool = True):
        self.stages = Stages("report", total=len(self.NAMES), enabled=enabled)
        self.bar = None

    def stage(self, name: str, runs: int, unit: str = "runs"):
        """Start stage `name` of `runs` steps; returns the object its steps `update`."""
        if name not in self.NAMES or self.NAMES.index(name) != self.stages.count:
            expected = self.NAMES[self.stages.count] if self.stages.count < len(self.NAMES) else None
            raise ValueError(f"stage {name!r} out of order: the next stage is {expected!r} (of {self.NAMES})")
        self._close_bar()
        self.stages.start(f"{name} [{runs} {unit if runs != 1 else unit.rstrip('s')}]")
        if self.stages.bar is not None:
            self.bar = tqdm(total=runs, desc=name, unit=unit.rstrip("s"), leave=False, file=sys.stderr)
            return self.bar
        return None

    def _close_bar(self):
        if self.bar is not None:
            self.bar.close()
            self.bar = None

    def close(self):
        self._close_bar()
        self.stages.close()


def stage(progress: ReportProgress | None, name: str, runs: int, unit: str = "runs"):
    """`progress.stage(...)`, or None when a section is computed on its own (no progress)."""
    return None if progress is None else progress.stage(name, runs, unit)


def update(bar) -> None:
    """One step of a stage's bar, if it has one."""
    if bar is not None:
        bar.update()
