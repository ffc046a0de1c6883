"""The adversarial campaign's rows in the report: grouped by heave profile (held, state feedback,
bang-bang, sinusoid, random piecewise constant, the two CMA-ES searches by their rows), each group's
least slacks, and every row listed, a broken one marked (issue 18: "its rows are in the report")."""

from __future__ import annotations

import json
import math

from rnmpc_verify.campaign import report as camp
from rnmpc_verify.campaign.cli import monitor_counts, row_violations

D_MIN = 7.0


def _row(i: int, kind: str, **kw: object) -> dict:
    r = {
        "row": i,
        "controller": "rnmpc",
        "source": "adversarial",
        "scn_heave_kind": kind,
        "scn_heave_amplitude": 2.0,
        "scn_heave_sign": 1.0,
        "scn_heave_period": 0.0,
        "scn_heave_phase": 0.0,
        "scn_heave_law": "",
        "scn_heave_values": [],
        "scn_heave_segment": 0.0,
        "min_clearance": 50.0 + i,
        "mon_applies": True,
        "mon_max_cross_track_ratio": 0.5,
        "mon_cross_track_slack_m": 17.0,
        "mon_tube_slack_m": 0.03,
        "mon_switch_slack": 0.01,
        "mon_progress_slack_m": 0.2,
        "mon_terrain_reach_slack_m": 24.0,
        "mon_arrival_slack_s": 99.0,
        "end_reason": "completed",
        "error": "",
        "metrics_json": json.dumps({"d_min": D_MIN}),
    }
    r.update(kw)
    return r


ROWS = [
    _row(0, "held"),
    _row(1, "held", scn_heave_sign=-1.0, end_reason="last_waypoint_missed"),
    _row(2, "feedback", scn_heave_law="against_pitch_rate"),
    _row(3, "square", scn_heave_period=2.0, mon_tube_slack_m=-0.5),
    _row(4, "square", scn_heave_period=40.0, scn_heave_sign=-1.0, mon_max_cross_track_ratio=0.9),
    _row(5, "sinusoid", scn_heave_period=10.0, scn_heave_phase=1.5),
    _row(6, "piecewise", scn_heave_segment=3.5, scn_heave_values=[1.0, -2.0]),
    _row(7, "piecewise", source="falsify", scn_heave_segment=10.0, scn_heave_values=[0.5] * 4),
    _row(8, "piecewise", source="falsify", scn_heave_segment=10.0, scn_heave_values=[0.5] * 4, min_clearance=3.0),
    _row(9, "piecewise", source="falsify", scn_heave_segment=10.0, scn_heave_values=[0.5] * 4,
         mon_arrival_slack_s=math.nan),
]  # fmt: skip
SEARCH = {"clearance": {"rows": [7, 8]}, "cross_track": {"rows": [9, 9]}}


def _tables():
    labels = camp._profile_labels(ROWS, SEARCH)
    return labels, camp._profile_lines(ROWS, labels), camp._row_lines(ROWS, labels)


def test_every_family_of_the_issue_is_its_own_group_and_the_searches_are_named_by_their_rows() -> None:
    labels, groups, _ = _tables()
    assert [g.profile for g in groups] == [
        "held", "state feedback", "bang-bang", "sinusoid", "random piecewise constant",
        "CMA-ES on clearance", "CMA-ES on max |e|/e_bar",
    ]  # fmt: skip
    assert [g.runs for g in groups] == [2, 1, 2, 1, 1, 2, 1]
    assert labels[1][1] == "held -2 m/s" and labels[4][1] == "bang-bang, period 40 s, first -w_bar"
    assert labels[7][1] == "CMA-ES on clearance, 4 segments of 10.0 s"
    assert labels[2][1] == "state feedback w_k = -A sign(q_k), A = 2 m/s"


def test_a_group_shows_its_least_slack_and_its_largest_cross_track_ratio() -> None:
    _, groups, _ = _tables()
    bang = groups[2]
    cols = [c for c, _ in camp._SLACK_COLUMNS]
    assert bang.slacks[cols.index("mon_tube_slack_m")] == "-0.5000"
    assert bang.slacks[cols.index("mon_max_cross_track_ratio")] == "0.9000"
    assert bang.slacks[cols.index("min_clearance")] == "53.00"
    assert bang.negative == 1
    held = groups[0]
    assert held.negative == 0 and held.incomplete == 1
    # a value no row of the group has is "-", not a number
    assert groups[6].slacks[cols.index("mon_arrival_slack_s")] == "-"


def test_clearance_below_d_min_breaks_a_row_like_a_negative_slack() -> None:
    _, groups, lines = _tables()
    assert [r.row for r in lines if r.negative] == [3, 8]
    assert groups[5].negative == 1
    assert row_violations(ROWS[8])[0] == ["clearance < d_min"]
    assert row_violations(ROWS[3]) == (["premise slack < 0"], ["tube"])


def test_the_monitor_counts_the_same_rows_the_tables_mark() -> None:
    c = monitor_counts(ROWS)["rnmpc"]
    assert c["any"] == 2 and c["by_premise"]["tube"] == 1 and c["clearance < d_min"] == 1
    assert c["arrival checked"] == len(ROWS) - 1


def test_every_row_is_in_the_markdown_and_the_html_and_the_broken_ones_are_marked() -> None:
    _, groups, lines = _tables()
    sec = camp.CampaignSection(
        title="Campaign c", campaign_id="c", rows=len(ROWS), errors=0, retried=0, confidence=0.95,
        distribution=(), specifications=(), statistics=(), falsifier=(), throughput="-", worst_rows=(),
        figures=(), family="adversarial_heave", profiles=groups, row_lines=lines,
    )  # fmt: skip
    md = camp.render_markdown(sec)
    assert f"### Every row ({len(ROWS)})" in md
    body = md.split("### Every row")[1]
    assert sum(ln.startswith("| ") for ln in body.splitlines()) == len(ROWS) + 1  # + the header
    assert "**3**" in body and "**8**" in body and "**4**" not in body
    page = camp.render_html(sec, {})
    # two groups and two rows are broken; the monitor's own class is not reused
    assert page.count('class="broken-row"') == 4
    assert 'class="negative-slack"' not in page
    assert page.count("<tr") == 1 + len(groups) + 1 + len(ROWS) + 1  # + the (empty) statistics header


def test_a_random_campaign_has_no_profile_tables() -> None:
    sec = camp.CampaignSection(
        title="Campaign c", campaign_id="c", rows=1, errors=0, retried=0, confidence=0.95,
        distribution=(), specifications=(), statistics=(), falsifier=(), throughput="-", worst_rows=(),
        figures=(),
    )  # fmt: skip
    assert "Heave profiles" not in camp.render_markdown(sec)
    assert "Heave profiles" not in camp.render_html(sec, {})


def test_a_search_row_without_its_record_is_not_taken_for_a_family_profile() -> None:
    """A campaign stopped before falsify.json was written: its CMA-ES rows (source "falsify",
    heave kind "piecewise") are not counted as the family's random piecewise-constant profiles."""
    labels = camp._profile_labels(ROWS, {"clearance": {"rows": [7, 7]}})
    assert labels[7][0] == "CMA-ES on clearance"
    assert labels[8][0] == labels[9][0] == "CMA-ES, search not recorded"
    assert labels[6][0] == "random piecewise constant"
