"""Progress of long work, as data: a :class:`Step` says which phase is running and how far it is.

The long computations (the checklist, its fix search, ``repair``, a campaign) take a
``progress(message: str)`` callback. A :class:`Step` *is* such a message (a ``str``), so any
callback that prints text keeps working, and carries the phase, the count done and the total
for a display that draws bars and estimates (:mod:`.report.console_progress`). Computation
never waits for or reads a display.
"""

from __future__ import annotations

__all__ = ["Step"]


class Step(str):
    """A progress message with its phase and counts: ``Step("check", 3, 26, "[literal] ...")``
    reads as its text, and ``step.phase``, ``step.done``, ``step.total``, ``step.unit`` say that
    3 of the phase's 26 units (``unit``, e.g. "statements") are done."""

    phase: str
    done: int
    total: int | None
    unit: str

    def __new__(cls, phase: str, done: int, total: int | None, message: str, unit: str = "") -> Step:
        self = super().__new__(cls, message)
        self.phase, self.done, self.total, self.unit = phase, done, total, unit
        return self
