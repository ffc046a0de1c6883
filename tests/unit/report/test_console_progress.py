"""Progress on long work: the checklist and repair say which phase runs and how far it is
(:class:`rnmpc_verify.progress.Step`); the display draws rich bars with counts and an estimate in
a terminal and writes timestamped lines when stderr is not one. No test reads the clock: the
display's clock is replaced where its behaviour depends on it."""

from __future__ import annotations

import io
import re

import pytest

from rnmpc_verify import load_preset
from rnmpc_verify.progress import Step
from rnmpc_verify.report import console_progress as cp

STAMP = r"\d{4}-\d\d-\d\dT\d\d:\d\d:\d\dZ"


class _Clock:
    def __init__(self) -> None:
        self.now = 1000.0

    def __call__(self) -> float:
        return self.now


@pytest.fixture
def clock(monkeypatch: pytest.MonkeyPatch) -> _Clock:
    c = _Clock()
    monkeypatch.setattr(cp.time, "monotonic", c)
    return c


def test_a_step_is_its_text() -> None:
    s = Step("conditions", 3, 26, "[literal] eq20", unit="for-all statements")
    assert s == "[literal] eq20" and isinstance(s, str)
    assert (s.phase, s.done, s.total, s.unit) == ("conditions", 3, 26, "for-all statements")


def test_plain_lines_are_timestamped_with_counts_and_an_estimate(clock: _Clock) -> None:
    buf = io.StringIO()
    with cp.ProgressDisplay("check", stream=buf, terminal=False) as d:
        d(Step("conditions", 0, 4, "[literal] a", unit="for-all statements"))
        clock.now += 10
        d(Step("conditions", 1, 4, "[literal] b", unit="for-all statements"))
        clock.now += 10
        d(Step("conditions", 2, 4, "[literal] c", unit="for-all statements"))
    lines = buf.getvalue().splitlines()
    assert len(lines) == 3
    assert all(re.match(rf"{STAMP} check: conditions: \d/4 for-all statements", ln) for ln in lines)
    assert "about 30 s left" in lines[1] and "about 20 s left" in lines[2]  # 10 s per statement


def test_free_text_is_quiet_between_steps(clock: _Clock) -> None:
    buf = io.StringIO()
    d = cp.ProgressDisplay("repair", stream=buf, terminal=False)
    d("problem 1/8")
    d("problem 2/8")  # within QUIET_S of the last line: left out
    clock.now += cp.QUIET_S
    d("problem 3/8")
    text = buf.getvalue()
    assert "problem 1/8" in text and "problem 2/8" not in text and "problem 3/8" in text


def test_report_stages_start_and_end_as_lines(clock: _Clock) -> None:
    buf = io.StringIO()
    d = cp.ProgressDisplay("report", stream=buf, terminal=False)
    for stage in ("checklist", "campaign", "repaired", "proofs"):
        d.stage(stage, None)
        d.stage(stage, 1.5)
    text = buf.getvalue()
    for label in ("checking the conditions", "reading the campaign", "repaired design", "proofs"):
        assert f"{label} ..." in text or label in text
    assert text.count("done in 1.5 s") == 4


def test_a_terminal_gets_a_bar_with_the_count() -> None:
    buf = io.StringIO()
    with cp.ProgressDisplay("campaign", stream=buf, terminal=True) as d:
        d.count("scenarios", 3, 8, "rows")
        d("[literal] markup-looking text")
    out = buf.getvalue()
    assert "3/8 rows" in out and "scenarios" in out
    assert not re.search(STAMP, out)  # bars, not log lines


def test_the_checklist_counts_its_for_all_statements_and_fixes() -> None:
    from rnmpc_verify.certify.checklist import run_checklist

    seen: list[str] = []
    run_checklist(load_preset(), budget_s=0.05, fixes=True, progress=seen.append)
    steps = [s for s in seen if isinstance(s, Step)]
    cond = [s for s in steps if s.phase == "conditions"]
    fixes = [s for s in steps if s.phase == "fixes"]
    assert cond and [s.done for s in cond] == list(range(cond[0].total + 1))
    assert cond[0].total == 10 and cond[-1].done == cond[-1].total
    assert fixes and fixes[-1].done == fixes[-1].total > 0


def test_repair_counts_its_candidates(monkeypatch: pytest.MonkeyPatch) -> None:
    from rnmpc_verify.pathfollow import repair as rp

    monkeypatch.setattr(rp, "_screen", lambda d: (None, "screened out (test)"))
    seen: list[str] = []
    res = rp.repair(load_preset(), progress=seen.append)
    steps = [s for s in seen if isinstance(s, Step) and s.phase == "repair"]
    n = len(rp.CORRIDORS) * len(rp.SPEED_FACTORS)
    assert not res.ok and [s.done for s in steps] == list(range(n)) and {s.total for s in steps} == {n}
