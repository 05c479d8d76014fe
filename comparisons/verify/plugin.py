"""The pytest plugin: ``pytest --multiring-model=package.module:function`` runs the suite on a model.

Registered as the ``pytest11`` entry point ``multiring``. With the option, the session
gets one test per case and quantity (``multiring-verify::fig2::ring_radii``), each failing
with a message that names the case, the value, the reference with its source and
uncertainty, and the tolerance. The model runs once per case, in a worker process with the
time limit ``--multiring-timeout``. Without the option the plugin adds nothing; the
helper for a user's own tests is `comparisons.verify.assert_case`.

The suite's modules are imported only when the option is given, so that installing this
package does not slow down every pytest run.
"""

from __future__ import annotations

import importlib

import pytest


def pytest_addoption(parser):
    group = parser.getgroup("multiring", "verification of a drying-drop model (multiring verify)")
    group.addoption(
        "--multiring-model",
        default=None,
        metavar="MODULE:FUNCTION",
        help="run the multiring benchmark cases on this model (or reduced, thinfilm, scipy)",
    )
    group.addoption("--multiring-cases", default=None, metavar="CASES", help="comma-separated cases (default: all)")
    group.addoption("--multiring-class", default=None, metavar="CLASS", help="model class: cap or film")
    group.addoption("--multiring-timeout", default=300.0, type=float, metavar="S", help="time limit per case")


class VerifyItem(pytest.Item):
    """One case and quantity of the suite for the model given on the command line."""

    def __init__(self, *, case, quantity, session_state, **kwargs):
        super().__init__(**kwargs)
        self.case, self.quantity, self.state = case, quantity, session_state

    def runtest(self):
        rows = self.state.rows(self.case)
        row = next(r for r in rows if r.quantity == self.quantity)
        if row.verdict == self.state.runner.NOT_PROVIDED_VERDICT:
            pytest.skip(f"{self.case}/{self.quantity}: {row.reason}")
        if row.verdict != self.state.runner.PASS:
            raise VerifyFailure(row.message())

    def repr_failure(self, excinfo, style=None):
        if isinstance(excinfo.value, VerifyFailure):
            return str(excinfo.value)
        return super().repr_failure(excinfo, style)

    def reportinfo(self):
        return self.path, None, f"multiring-verify::{self.case}::{self.quantity}"


class VerifyFailure(AssertionError):
    """A failed check; its message is the report."""


class _State:
    """The runner and the rows of the cases run so far (each case runs once)."""

    def __init__(self, config):
        self.runner = importlib.import_module("comparisons.verify.runner")
        self.spec = config.getoption("--multiring-model")
        self.worker = self.runner.Runner(self.spec, config.getoption("--multiring-timeout"))
        self.references = self.runner.load_references()
        info = self.worker.start()
        self.model_class = self.runner.model_class_of(
            info if "problem" not in info else {}, config.getoption("--multiring-class")
        )
        self._rows = {}

    def rows(self, case):
        if case not in self._rows:
            measured = self.worker.run(case, self.model_class)
            self._rows[case] = self.runner.score(measured, case, self.model_class, self.references)
        return self._rows[case]


def pytest_collection_modifyitems(session, config, items):
    if not config.getoption("--multiring-model"):
        return
    state = _State(config)
    config.add_cleanup(state.worker.close)
    cases_module = importlib.import_module("comparisons.verify.cases")
    chosen = config.getoption("--multiring-cases")
    names = [n.strip() for n in chosen.split(",")] if chosen else list(cases_module.CASES)
    for name in names:
        case = cases_module.case(name)
        for check in case.checks.get(state.model_class, ()):
            items.append(VerifyItem.from_parent(session, name=f"multiring-verify[{name}-{check.quantity}]",
                                                case=name, quantity=check.quantity, session_state=state))  # fmt: skip
