"""``campaign --adversarial-heave``: the family's rows, the two CMA-ES searches as rows, the
summary's monitor counts and the report's monitor lines (a short repaired mission)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from rnmpc_verify.campaign.report import campaign_section, render_html, render_markdown
from rnmpc_verify.campaign.store import load_meta, load_rows
from rnmpc_verify.cli import main

PRESET = Path(__file__).resolve().parents[3] / "rnmpc_verify" / "presets" / "tase2024_repaired.toml"

# a LocalCluster and seven closed loops: left out of the default run (the family, the monitor and the
# summary's counts have fast tests of their own: test_campaign_adversarial.py, sim/test_monitor.py)
pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    text = [
        "waypoints = [[185.575, 1300.0], [703.245, 1193.981]]" if ln.startswith("waypoints =") else ln
        for ln in PRESET.read_text("utf-8").splitlines()
    ]
    toml = tmp_path_factory.mktemp("design") / "short_repaired.toml"
    toml.write_text("\n".join(text) + "\n", "utf-8")
    out = tmp_path_factory.mktemp("camp") / "adv"
    import io

    buf = io.StringIO()
    rc = main(
        ["campaign", str(toml), "--adversarial-heave", "--scenarios", "3", "--falsify", "2", "--segments", "4",
         "--workers", "1", "-o", str(out)],
        out=buf,
        err=io.StringIO(),
    )  # fmt: skip
    return out, rc, buf.getvalue()


def test_the_family_and_both_searches_are_rows(campaign):
    out, rc, text = campaign
    assert rc == 0
    rows = load_rows(out)
    assert [int(r["row"]) for r in rows] == list(range(7))
    assert [r["source"] for r in rows] == ["adversarial"] * 3 + ["falsify"] * 4
    assert [r["scn_heave_kind"] for r in rows[:3]] == ["held", "held", "feedback"]
    assert all(r["mon_applies"] and r["error"] == "" for r in rows)
    search = json.loads((out / "falsify.json").read_text("utf-8"))
    assert search["clearance"]["rows"] == [3, 4] and search["cross_track"]["rows"] == [5, 6]
    assert load_meta(out)["family"] == "adversarial_heave"
    assert "runs monitored" in text and "CMA-ES on 1 - max |e|/e_bar" in text


def test_the_summary_counts_what_the_rows_say(campaign):
    out = campaign[0]
    rows = load_rows(out)
    mon = json.loads((out / "summary.json").read_text("utf-8"))["monitor"]["rnmpc"]
    assert mon["monitored"] == len(rows)
    assert mon["|e| > e_bar"] == sum(r["mon_cross_track_slack_m"] < 0 for r in rows)
    assert mon["by_premise"]["tube"] == sum(r["mon_tube_slack_m"] < 0 for r in rows)
    # every negative slack of a row is an event of that row
    for r in rows:
        ev = json.loads(r["events_json"])["counts"].get("negative_slack", 0)
        assert ev == r["mon_negative"]


def test_the_report_lists_the_monitor(campaign, tmp_path):
    sec = campaign_section(campaign[0], tmp_path / "fig")
    md, page = render_markdown(sec), render_html(sec, {})
    assert "Run monitor" in md and "Run monitor" in page
    red = [m for m in sec.monitor if m.red]
    assert page.count('class="negative-slack"') == len(red) + len(sec.monitor_rows)
    assert sec.search and sec.family == "adversarial_heave"


def test_the_repaired_preset_keeps_every_bound_under_300_adversarial_profiles(tmp_path):
    """Issue 18's campaign: 250 family profiles and two CMA-ES searches of 30 runs on the repaired
    preset, 0 runs with clearance < d_min, |e| > e_bar, a premise slack < 0 or a late arrival
    (README: "Adversarial heave"; about 10 min of CPU on one core)."""
    import io

    out = tmp_path / "adv"
    rc = main(
        ["campaign", str(PRESET), "--adversarial-heave", "--scenarios", "250", "--falsify", "30",
         "--segments", "24", "--workers", "1", "-o", str(out)],
        out=io.StringIO(),
        err=io.StringIO(),
    )  # fmt: skip
    assert rc == 0
    mon = json.loads((out / "summary.json").read_text("utf-8"))["monitor"]["rnmpc"]
    assert mon["monitored"] == 310
    assert mon["any"] == 0, mon
