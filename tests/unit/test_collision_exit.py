"""Issue 23 item 5: a run that collides or goes below d_min makes every command that runs it exit 1
and say "collision" -- `campaign` (its summary's outcome counts) and `report` (its comparison runs and
its repaired section's runs), each after writing its output."""

from __future__ import annotations

import io
import json
from pathlib import Path

from rnmpc_verify.campaign.cli import _collision_status
from rnmpc_verify.report.runs import report_collisions

REPORT = Path(__file__).resolve().parents[2] / "reports" / "tase2024" / "report.json"


def _counts(collision: int, below: int) -> dict[str, int]:
    return {"rows": 5, "collision": collision, "below d_min": below, "incomplete": 3}


def test_a_campaign_with_a_colliding_or_too_close_row_exits_1_and_says_collision() -> None:
    for collision, below in ((1, 1), (0, 2)):
        out = io.StringIO()
        assert _collision_status({"rnmpc": _counts(0, 0), "dva": _counts(collision, below)}, out) == 1
        (line,) = out.getvalue().splitlines()
        assert line.startswith("collision: dva:") and f"{collision} of 5 rows collide" in line
    out = io.StringIO()
    assert _collision_status({"rnmpc": _counts(0, 0)}, out) == 0 and out.getvalue() == ""


def test_the_reference_reports_paper_run_below_d_min_is_named() -> None:
    """The committed report: the paper formulation under held +w_bar passes 1.78 m from the wreck,
    below d_min = 7 m; the comparison's runs and the repaired design keep d_min."""
    (line,) = report_collisions(json.loads(REPORT.read_text("utf-8")))
    assert line.startswith("collision: repaired section, paper: below d_min")


def test_a_colliding_comparison_run_is_named_and_a_clean_report_has_none() -> None:
    met = {"min_clearance": -0.5, "d_min": 7.0, "end_reason": "collision", "completion_time": None}
    ok = {"min_clearance": 9.0, "d_min": 7.0, "end_reason": "completed", "completion_time": 200.0}
    doc = {"comparison": {"runs": [{"metrics": {"rnmpc": ok, "dva": met}}]}, "repaired": None}
    (line,) = report_collisions(doc)
    assert line.startswith("collision: comparison run 1, dva: collision")
    assert report_collisions({"comparison": {"runs": [{"metrics": {"rnmpc": ok}}]}}) == ()
