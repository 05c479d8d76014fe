"""Progress over a command's named stages: a bar on a terminal, one line per stage when piped.

A bar written into a log is noise, and a piped run that says nothing for a minute looks
hung; so a command that runs in stages reports each stage the way its output is read::

    stages = Stages("paper", total=5)
    for name in names:
        stages.start(name)          # terminal: "multiring paper 2/5: fig3_patterns" on the bar
        ...                         # piped:    "multiring paper 2/5: fig3_patterns ..." on stderr
    stages.close()
"""

from __future__ import annotations

import sys

from tqdm.auto import tqdm


def on_terminal(stream=None) -> bool:
    """Whether `stream` (default: stderr) is a terminal."""
    stream = sys.stderr if stream is None else stream
    return bool(getattr(stream, "isatty", lambda: False)())


class Stages:
    """Counts the stages of command `command` out of `total` on stderr.

    `enabled=False` is silent (``--no-progress``); otherwise a terminal gets one tqdm bar
    whose description names the stage and its number, and anything else one line per stage.
    """

    def __init__(self, command: str, total: int, enabled: bool = True, stream=None):
        self.command, self.total, self.count = command, int(total), 0
        self.stream = sys.stderr if stream is None else stream
        self.enabled = enabled
        self.bar = None
        if enabled and on_terminal(self.stream):
            self.bar = tqdm(total=self.total, desc=f"multiring {command}", unit="stage", file=self.stream, leave=False)

    def label(self, name: str) -> str:
        """'multiring COMMAND i/total: name' for the stage now starting."""
        return f"multiring {self.command} {self.count}/{self.total}: {name}"

    def start(self, name: str) -> None:
        """Stage `name` begins (the previous one, if any, is done)."""
        if self.count and self.bar is not None:
            self.bar.update(1)
        self.count += 1
        if not self.enabled:
            return
        if self.bar is not None:
            self.bar.set_description_str(self.label(name))
        else:
            print(f"{self.label(name)} ...", file=self.stream, flush=True)

    def close(self) -> None:
        """The last stage is done."""
        if self.bar is not None:
            self.bar.update(self.total - self.bar.n)
            self.bar.close()
            self.bar = None
