"""Stage progress: one line per stage when piped, a bar on a terminal, nothing when disabled."""

from __future__ import annotations

import io

from comparisons.progress import Stages


class Terminal(io.StringIO):
    def isatty(self):
        return True


def test_a_piped_run_prints_one_line_per_stage_with_its_number_and_total():
    stream = io.StringIO()
    stages = Stages("paper", total=3, stream=stream)
    for name in ("fig2", "fig3", "fig4"):
        stages.start(name)
    stages.close()
    assert stream.getvalue().splitlines() == [
        "multiring paper 1/3: fig2 ...",
        "multiring paper 2/3: fig3 ...",
        "multiring paper 3/3: fig4 ...",
    ]


def test_a_terminal_gets_a_bar_that_names_the_stage():
    stream = Terminal()
    stages = Stages("paper", total=2, stream=stream)
    assert stages.bar is not None
    stages.start("fig2")
    stages.start("fig5")
    assert "multiring paper 2/2: fig5" in stream.getvalue()
    assert stages.bar.n == 1
    stages.close()
    assert stages.bar is None


def test_disabled_progress_is_silent():
    stream = Terminal()
    stages = Stages("paper", total=2, enabled=False, stream=stream)
    stages.start("fig2")
    stages.close()
    assert stream.getvalue() == ""
