"""How a run ended: one vocabulary for the reduced model, the thin film, sweeps and reports.

Every result records its outcome as three attributes (`outcome_attrs`): the integer code
``outcome`` (an `Outcome` member, as netCDF stores it), ``outcome_name`` (the member's name
in lower case) and ``outcome_message`` (a sentence about this run: where and why it
stopped). Code that decides whether a result can be used asks ``Outcome(code).succeeded``
or `succeeded` on an array of codes, never compares integers.
"""

from __future__ import annotations

import enum

import numpy as np


class Outcome(enum.IntEnum):
    """The ways a run can end; each member carries a sentence (`message`)."""

    RAISED = -1
    COMPLETED = 0
    ACCUMULATED = 1
    MAX_STEPS = 2
    MAX_EVENTS = 3
    STEP_TOO_SMALL = 4
    NON_FINITE = 5
    INVARIANT_BROKEN = 6

    @property
    def message(self) -> str:
        """What the outcome means, in one sentence."""
        return _MESSAGES[self]

    @property
    def succeeded(self) -> bool:
        """Whether the run reached the end of drying (its result can be used)."""
        return self in (Outcome.COMPLETED, Outcome.ACCUMULATED)

    @property
    def label(self) -> str:
        """The member's name in lower case, as results record it in ``outcome_name``."""
        return self.name.lower()

    @classmethod
    def flag_attrs(cls) -> dict:
        """CF ``flag_values`` and ``flag_meanings`` of an outcome variable."""
        members = sorted(cls)
        return {
            "flag_values": np.array([int(m) for m in members], dtype=np.int8),
            "flag_meanings": " ".join(m.label for m in members),
        }


_MESSAGES = {
    Outcome.RAISED: "failed: the run raised an exception",
    Outcome.COMPLETED: "completed: the drop dried",
    Outcome.ACCUMULATED: "completed: the stick-slip switches accumulated at R_S, and the line slipped from there",
    Outcome.MAX_STEPS: "failed: the step limit (max_steps) was reached",
    Outcome.MAX_EVENTS: "failed: the switching-event limit (max_events) was reached",
    Outcome.STEP_TOO_SMALL: "failed: the step size fell below its floor",
    Outcome.NON_FINITE: "failed: the state became non-finite",
    Outcome.INVARIANT_BROKEN: (
        "failed: the solution broke an invariant of the model beyond the tolerance (the line advanced,"
        " or the angle rose above theta_e); tighten rtol"
    ),
}


def succeeded(codes) -> np.ndarray:
    """Elementwise `Outcome.succeeded` of an array of outcome codes."""
    codes = np.asarray(codes)
    return (codes == Outcome.COMPLETED) | (codes == Outcome.ACCUMULATED)


def outcome_attrs(outcome: Outcome, message: str | None = None) -> dict:
    """The three outcome attributes of a result; `message` defaults to the member's."""
    outcome = Outcome(outcome)
    return {
        "outcome": int(outcome),
        "outcome_name": outcome.label,
        "outcome_message": outcome.message if message is None else message,
    }
