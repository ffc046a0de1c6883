"""Work budgets: a decision is the same on a loaded or slow machine (certify/work.py)."""

from __future__ import annotations

import time

import pytest
import sympy as sp

from rnmpc_verify.certify import decide, work
from rnmpc_verify.certify.interval import interval_decide

from certify_cases import CASES

#: -(x - e^y)^2 <= 0 is true and tight on a whole curve: bisection cannot finish, so every run
#: spends its whole cell budget, and the answer must not depend on how fast the cells went.
TIGHT = CASES["curve_zero"].problem
_REAL_CLOCK = time.perf_counter


class SlowClock:
    """perf_counter as seen on a machine ``factor`` times slower than this one."""

    def __init__(self, factor: float) -> None:
        self.t0 = _REAL_CLOCK()
        self.factor = factor

    def __call__(self) -> float:
        return self.t0 + self.factor * (_REAL_CLOCK() - self.t0)


def _run(budget_s: float) -> tuple[str, int]:
    d = interval_decide(TIGHT, budget_s=budget_s)
    return d.status, d.evidence["boxes_processed"]


def test_interval_search_spends_cells_not_seconds():
    status, n = _run(0.05)
    assert status == "inconclusive"
    assert n == work.boxes(0.05)


@pytest.mark.parametrize("factor", [5.0, 1000.0])
def test_a_slow_machine_gives_the_same_answer(monkeypatch, factor):
    """Nothing but the safety cap reads the clock: with the cap lifted, any slowdown gives the
    same decision (the cap itself is tested below)."""
    monkeypatch.setattr(work, "WALL_CAP", float("inf"))
    fast = decide(TIGHT, budget_s=0.1)
    monkeypatch.setattr(work.time, "perf_counter", SlowClock(factor))
    slow = decide(TIGHT, budget_s=0.1)
    assert (slow.status, slow.sup_bound, slow.undecided_fraction) == (
        fast.status,
        fast.sup_bound,
        fast.undecided_fraction,
    )
    assert slow.evidence["interval"] == fast.evidence["interval"]


def test_the_wall_cap_stops_a_far_slower_machine_and_says_so(monkeypatch):
    monkeypatch.setattr(work.time, "perf_counter", SlowClock(1e6))
    d = interval_decide(TIGHT, budget_s=0.05)
    assert d.status == "inconclusive"
    assert d.evidence["boxes_processed"] < work.boxes(0.05)
    assert any("wall-clock cap" in n for n in d.notes)


def test_the_wall_cap_of_a_small_share_is_a_hang_guard(monkeypatch):
    """A problem's share can be 0.05 s; 30 times that (1.5 s) passed on a loaded 2-core machine before
    the counted work was done, and the check differed from a quiet run's (issue 22). The cap never
    comes before WALL_FLOOR_S."""
    now = [1000.0]
    monkeypatch.setattr(work.time, "perf_counter", lambda: now[0])
    wall = work.Wall(0.05)
    now[0] += 60.0
    assert not wall.over()
    now[0] += work.WALL_FLOOR_S
    assert wall.over() and wall.hit
