"""What a closed-loop run's outcome is called, in one place for every command that runs one.

``simulate``, ``simulate --from DIR --row K``, ``compare`` and the campaign summary name a run
by the same words: ``collision`` (the clearance went below 0: the hull touched the seabed),
``below d_min`` (clearance < d_min of Eq. 9e), ``input bound broken``, ``pitch bound broken``
and ``incomplete`` (a waypoint not reached). A run with none of these is ``ok``.

The control deadline (a controller call whose solve took longer than the sampling time dt) is
a *measurement* of wall time on the machine that ran it: it is reported beside the outcome,
never part of it, and it changes no trajectory, verdict or exit status.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

__all__ = ["RunOutcome", "run_outcome", "COLLISION", "BELOW_D_MIN", "deadline_misses"]

COLLISION = "collision"
BELOW_D_MIN = "below d_min"


@dataclass(frozen=True)
class RunOutcome:
    """``problems``: the names of what the run broke, worst first (empty: ok)."""

    problems: tuple[str, ...]
    details: tuple[str, ...]

    @property
    def ok(self) -> bool:
        return not self.problems

    @property
    def collision(self) -> bool:
        return COLLISION in self.problems

    def sentence(self) -> str:
        if self.ok:
            return "outcome: ok (completed, clearance >= d_min, inputs and pitch within their bounds)"
        return "outcome: " + "; ".join(self.details)


def _num(v: Any) -> float | None:
    return float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else None


def run_outcome(metrics: Mapping[str, Any], completed: bool) -> RunOutcome:
    """The outcome of a run from its metrics (``Metrics.to_dict()`` or a campaign row's
    ``metrics_json``) and whether it reached every waypoint."""
    probs: list[str] = []
    words: list[str] = []
    clear, d_min = _num(metrics.get("min_clearance")), _num(metrics.get("d_min"))
    end = str(metrics.get("end_reason") or "")
    if (clear is not None and clear < 0) or end == COLLISION:
        probs.append(COLLISION)
        shown = "" if clear is None else f": min clearance {clear:.3f} m < 0"
        words.append(f"collision{shown}")
    if clear is not None and d_min is not None and clear < d_min:
        probs.append(BELOW_D_MIN)
        words.append(f"below d_min: min clearance {clear:.3f} m < d_min = {d_min:.3f} m")
    n_in = metrics.get("input_violations")
    if isinstance(n_in, int) and n_in > 0:
        probs.append("input bound broken")
        words.append(f"input bound broken at {n_in} control steps")
    t_pitch = _num(metrics.get("time_pitch_violation"))
    if t_pitch is not None and t_pitch > 0:
        probs.append("pitch bound broken")
        words.append(f"pitch bound broken for {t_pitch:.2f} s")
    if not completed:
        probs.append("incomplete")
        words.append(f"incomplete: ended {end or 'early'}")
    return RunOutcome(tuple(probs), tuple(words))


def deadline_misses(metrics: Mapping[str, Any]) -> int | None:
    """Controller calls whose measured solve time exceeded dt (None: not measured)."""
    solver = metrics.get("solver")
    got = solver.get("deadline_misses") if isinstance(solver, Mapping) else None
    return got if isinstance(got, int) else None
