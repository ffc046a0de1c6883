"""The display of long work on stderr: rich bars in a terminal, timestamped lines elsewhere.

:class:`ProgressDisplay` is the one display of ``check``, ``report``, ``repair`` and
``campaign``. It takes the producers' callbacks as they are: ``display(message)`` (a
:class:`~rnmpc_verify.progress.Step` carries its phase, count and total; any other text updates
the current phase) and ``display.stage(name, seconds)`` (a report stage starts with ``None``
and ends with its duration). In a terminal each phase is a rich bar with its count ("3/26
for-all statements", "2/12 candidates", "40/80 scenarios"), the elapsed time and an estimate of
the time left; when stderr is not a terminal (CI, nohup, a pipe) each step is one line
``2026-12-20T17:02:11Z check: 3/26 for-all statements, about 40 s left: [literal] ...``, with
free text at most every :data:`QUIET_S` seconds, so a log shows progress without flooding.

Only the display reads the wall clock (for its estimates); nothing it shows feeds back.
"""

from __future__ import annotations

import sys
import time
from datetime import UTC, datetime
from typing import Any, TextIO

from ..progress import Step

__all__ = ["ProgressDisplay", "QUIET_S", "STAGE_LABELS"]

#: the least time between two free-text lines when stderr is not a terminal [s]
QUIET_S = 5.0

STAGE_LABELS = {
    "checklist": "checking the conditions",
    "recheck": "re-checking the evidence",
    "comparison": "running RNMPC vs DVA",
    "campaign": "reading the campaign",
    "atlas": "re-checking the atlas",
    "repaired": "running the paper vs the repaired design",
    "proofs": "checking the proofs' steps",
    "writing": "writing the report",
}


def _stamp() -> str:
    return datetime.now(UTC).strftime("%Y-%m-%dT%H:%M:%SZ")


def _left(seconds: float) -> str:
    if seconds < 90:
        return f"about {seconds:.0f} s left"
    if seconds < 5400:
        return f"about {seconds / 60:.0f} min left"
    return f"about {seconds / 3600:.1f} h left"


class ProgressDisplay:
    """See the module docstring. Use as a context manager around the work."""

    def __init__(self, title: str, stream: TextIO | None = None, terminal: bool | None = None) -> None:
        self.title = title
        self.stream = stream if stream is not None else sys.stderr
        isatty = getattr(self.stream, "isatty", None)
        self.terminal = bool(isatty and isatty()) if terminal is None else terminal
        self._bars: Any = None
        self._tasks: dict[str, Any] = {}
        self._phase = title
        self._started: dict[str, tuple[float, int]] = {}  # phase -> (time, done) at its first step
        self._last_line = 0.0
        self._stage_label: str | None = None

    # ---- context
    def __enter__(self) -> ProgressDisplay:
        if self.terminal:
            from rich.console import Console
            from rich.progress import (
                BarColumn,
                Progress,
                SpinnerColumn,
                TextColumn,
                TimeElapsedColumn,
                TimeRemainingColumn,
            )

            self._bars = Progress(
                SpinnerColumn(),
                TextColumn("{task.description}"),
                BarColumn(),
                TextColumn("{task.fields[count]}"),
                TimeElapsedColumn(),
                TextColumn("left"),
                TimeRemainingColumn(),
                console=Console(file=self.stream, highlight=False, force_terminal=True),
                transient=True,
            )
            self._bars.start()
        return self

    def __exit__(self, *exc: Any) -> None:
        if self._bars is not None:
            self._bars.stop()
            self._bars = None

    # ---- the producers' callbacks
    def __call__(self, message: str) -> None:
        if isinstance(message, Step):
            self.count(message.phase, message.done, message.total, message.unit, str(message))
        else:
            self._text(self._phase, str(message))

    def stage(self, name: str, seconds: float | None) -> None:
        """A report stage starts (``seconds`` None) or ends (its duration)."""
        label = STAGE_LABELS.get(name, name)
        if seconds is None:
            self._stage_label = label
            self._phase = label
            if self.terminal:
                self._task(label, None, "")
            else:
                self._line(f"{label} ...")
            return
        if self._bars is not None and label in self._tasks:
            self._bars.remove_task(self._tasks.pop(label))
        if name != "writing":  # its end is the command's last line
            self._print(f"{label}: done in {seconds:.1f} s")

    def count(self, phase: str, done: int, total: int | None, unit: str = "", message: str = "") -> None:
        """``done`` of ``total`` units of ``phase`` (a campaign's rows, say), with a note."""
        self._phase = phase
        first = self._started.setdefault(phase, (time.monotonic(), done))
        shown = f"{done}/{total} {unit}".strip() if total is not None else f"{done} {unit}".strip()
        if self.terminal:
            self._task(phase, total, shown, message)
            self._bars.update(self._tasks[phase], completed=done, total=total, count=shown)
            return
        est = ""
        if total is not None and done > first[1] and done < total:
            rate = (time.monotonic() - first[0]) / (done - first[1])
            est = f", {_left(rate * (total - done))}"
        self._line(f"{phase}: {shown}{est}" + (f": {message}" if message and message != phase else ""))

    # ---- drawing
    def _task(self, phase: str, total: int | None, count: str, message: str = "") -> None:
        from rich.markup import escape

        desc = escape(f"{phase}: {message}" if message and message != phase else phase)
        if phase not in self._tasks:
            self._tasks[phase] = self._bars.add_task(desc, total=total, count=count)
        else:
            self._bars.update(self._tasks[phase], description=desc)

    def _text(self, phase: str, message: str) -> None:
        if self.terminal:
            if phase not in self._tasks:
                self._task(phase, None, "")
            from rich.markup import escape

            self._bars.update(self._tasks[phase], description=escape(f"{phase}: {message}"))
            return
        if time.monotonic() - self._last_line >= QUIET_S:
            self._line(f"{phase}: {message}")

    def _line(self, text: str) -> None:
        self._last_line = time.monotonic()
        self.stream.write(f"{_stamp()} {self.title}: {text}\n")
        self.stream.flush()

    def _print(self, text: str) -> None:
        if self._bars is not None:
            self._bars.console.print(text, markup=False)
        else:
            self._line(text)
