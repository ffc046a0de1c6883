"""The committed evidence of issue 18's campaign: `reports/campaigns/repaired_adversarial` ran the
committed repaired preset under >= 300 admissible adversarial heave profiles of every family the
issue names, none of its rows breaks a bound or a premise, and the committed report of the
repaired design (`reports/tase2024_repaired`) lists every one of those rows under that design."""

from __future__ import annotations

import collections
import json
from pathlib import Path

import pytest

from rnmpc_verify.campaign.cli import row_violations
from rnmpc_verify.campaign.runner import design_digest
from rnmpc_verify.campaign.store import load_meta, load_rows
from rnmpc_verify.design import load_design

ROOT = Path(__file__).resolve().parents[3]
CAMPAIGN = ROOT / "reports" / "campaigns" / "repaired_adversarial"
REPORT = ROOT / "reports" / "tase2024_repaired"
PRESET = ROOT / "rnmpc_verify" / "presets" / "tase2024_repaired.toml"


@pytest.fixture(scope="module")
def rows() -> list[dict]:
    return load_rows(CAMPAIGN)


def test_the_campaign_ran_the_committed_repaired_preset() -> None:
    meta = load_meta(CAMPAIGN)
    assert meta["family"] == "adversarial_heave"
    assert meta["design_sha256"] == design_digest(load_design(PRESET).raw)


def test_every_family_of_the_issue_is_there_and_at_least_300_profiles(rows) -> None:
    assert len(rows) >= 300 and all(r["mon_applies"] and not r["error"] for r in rows)
    kinds = collections.Counter(r["scn_heave_kind"] for r in rows if r["source"] == "adversarial")
    assert set(kinds) == {"held", "feedback", "square", "sinusoid", "piecewise"}
    laws = {r["scn_heave_law"] for r in rows if r["scn_heave_kind"] == "feedback"}
    assert laws == {"against_pitch_rate", "along_cross_track"}
    held = sorted(float(r["scn_heave_sign"]) for r in rows if r["scn_heave_kind"] == "held")
    assert held == [-1.0, 1.0]
    periods = [float(r["scn_heave_period"]) for r in rows if r["scn_heave_kind"] == "square"]
    assert min(periods) == 2.0 and max(periods) == 40.0
    search = json.loads((CAMPAIGN / "falsify.json").read_text("utf-8"))
    assert set(search) == {"clearance", "cross_track"}
    assert all(s["rows"][1] - s["rows"][0] + 1 >= 30 for s in search.values())
    # every profile is admissible: |w(t)| <= w_bar at every instant
    w_bar = load_design(PRESET).limits.heave_max
    assert all(float(r["heave_peak"]) <= w_bar * (1 + 1e-12) for r in rows)


def test_no_row_breaks_a_bound_or_a_premise(rows) -> None:
    broken = [(r["row"], row_violations(r)) for r in rows if row_violations(r)[0]]
    assert broken == []
    summary = json.loads((CAMPAIGN / "summary.json").read_text("utf-8"))
    assert summary["monitor"]["rnmpc"]["any"] == 0 and summary["rows"] == len(rows)


def test_the_committed_report_lists_every_row_of_the_campaign(rows) -> None:
    doc = json.loads((REPORT / "report.json").read_text("utf-8"))
    sec = doc["campaign"]
    assert sec["campaign_id"] == load_meta(CAMPAIGN)["campaign_id"]
    assert [r["row"] for r in sec["row_lines"]] == sorted(int(r["row"]) for r in rows)
    assert not any(r["negative"] for r in sec["row_lines"])
    assert sum(p["runs"] for p in sec["profiles"]) == len(rows)
    assert doc["checklist"]["design"]["source"].endswith("tase2024_repaired.toml")
    assert f"Every row ({len(rows)})" in (REPORT / "report.md").read_text("utf-8")


@pytest.mark.slow
def test_the_committed_report_evidence_rechecks() -> None:
    """Every claim of the committed repaired report's evidence rebuilt from its design and
    verified (about 2 min of CPU: the leg switch's certificates)."""
    from rnmpc_verify.kernel.recheck import recheck_path

    rep = recheck_path(REPORT / "evidence.json")
    assert rep.exit_code == 0, [x for x in rep.lines if x.status != "verified"]
