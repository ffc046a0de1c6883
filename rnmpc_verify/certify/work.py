"""Work budgets: a decision's budget, given in seconds, is spent as counts of work.

A for-all decision must not depend on how loaded the machine is: the same design gives the same
verdict, margin and evidence on every machine, so a document re-checks and a golden answer stays
golden. A budget of ``b`` seconds is therefore converted, at nominal rates measured on the 2-core
reference machine, into a number of branch-and-bound cells and SDP Gram entries; falsification
does a fixed number of samples and local starts. The wall clock only caps a run at
:data:`WALL_CAP` times its budget (at least :data:`WALL_FLOOR_S`), a safety net for a machine far
slower than nominal (a run that reaches it says so in its notes).
"""

from __future__ import annotations

import math
import time
from typing import Final

__all__ = [
    "BOXES_PER_SECOND",
    "SDP_ENTRIES_PER_SECOND",
    "STARTS_PER_SECOND",
    "WALL_CAP",
    "WALL_FLOOR_S",
    "boxes",
    "local_starts",
    "sdp_entries",
    "Wall",
]

#: interval branch-and-bound cells per second of budget (nominal; preset problems run 1-2.5 k/s).
BOXES_PER_SECOND: Final = 2000
#: SDP Gram entries per second of budget that Clarabel solves (measured: 1372 entries in ~2 s).
SDP_ENTRIES_PER_SECOND: Final = 700
#: local optimisation starts per second of budget a falsification may run (one IPOPT start ~25 ms).
STARTS_PER_SECOND: Final = 40
#: the wall clock stops a decision only past this multiple of its budget (30 was reached by a check
#: run at nice 10 on a 2-core machine with a dozen busy processes: 21 600 cells took over 324 s) ...
WALL_CAP: Final = 100.0
#: ... and never before this many seconds: a problem's share of a condition's budget can be a
#: fraction of a second, and a multiple of that passes on a loaded 2-core machine before the counted work
#: is done (the check then differed from a quiet run's). The cap is a hang guard, not a budget.
WALL_FLOOR_S: Final = 120.0


def boxes(budget_s: float) -> int:
    """The number of branch-and-bound cells a budget of ``budget_s`` seconds buys (at least 1)."""
    return max(1, math.ceil(budget_s * BOXES_PER_SECOND))


def local_starts(budget_s: float) -> int:
    """The number of local optimisation starts a falsification budget of ``budget_s`` buys."""
    return math.floor(budget_s * STARTS_PER_SECOND)


def sdp_entries(budget_s: float) -> float:
    """The SDP size (Gram entries, summed over the solves) a budget of ``budget_s`` seconds buys."""
    return SDP_ENTRIES_PER_SECOND * budget_s


class Wall:
    """The safety cap: ``Wall(b).over()`` is true once max(WALL_CAP * b, WALL_FLOOR_S) seconds have
    passed (read from the module at construction, so a test may lower either)."""

    def __init__(self, budget_s: float) -> None:
        self.deadline = time.perf_counter() + max(WALL_CAP * budget_s, WALL_FLOOR_S)
        self.hit = False

    def over(self) -> bool:
        if time.perf_counter() > self.deadline:
            self.hit = True
        return self.hit
