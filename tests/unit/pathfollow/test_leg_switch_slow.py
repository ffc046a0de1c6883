"""The leg switch on real missions (minutes: excluded from the default run)."""

from __future__ import annotations

import pytest

from rnmpc_verify import load_preset
from rnmpc_verify.certify.aggregate import decide_alone
from rnmpc_verify.settings import HOLDS

pytestmark = pytest.mark.slow


def test_collinear_legs_switch_trivially() -> None:
    d = (load_preset().replace("mission.waypoints", [[1600.0, 1300.0], [3000.0, 1300.0]])
         .replace("formulation.kind", "path_following").replace("formulation.corridor", 35.0))
    r = decide_alone(d, "pathfollow.leg_switch", "structural")
    assert r.verdict == HOLDS and r.values["pairs"][0]["status"] == "certified"


def test_preset_switch_holds_only_with_every_claim_certified() -> None:
    """Preset mission, corridor 35 m, u_r = 18 m/s (repair's first screened candidate)."""
    d = (load_preset().replace("formulation.kind", "path_following")
         .replace("formulation.corridor", 35.0).replace("formulation.cruise_speed", 18.0))
    r = decide_alone(d, "pathfollow.leg_switch", "structural")
    every = [e["status"] for e in r.evidence["problems"]]
    assert (r.verdict == HOLDS) == (bool(every) and all(s == "certified" for s in every)
                                    and all(p["status"] == "certified" for p in r.values["pairs"]))


def test_preset_repair_writes_a_design_whose_evidence_rechecks(tmp_path) -> None:
    """rnmpc-verify repair on the preset: repaired.toml holds everywhere, check.json re-checks
    with the path-following claims rebuilt from the design, and every change has its reason."""
    import json

    from rnmpc_verify.kernel.recheck import VERIFIED, recheck_path
    from rnmpc_verify.pathfollow.repair import repair, write_repair

    res = repair(load_preset())
    assert res.ok and res.checklist.exit_code == 0
    write_repair(res, tmp_path)
    changes = json.loads((tmp_path / "changes.json").read_text())
    assert changes["repaired"] is True and all(c["reason"] for c in changes["changes"])
    rep = recheck_path(tmp_path / "check.json")
    pf = [x for x in rep.lines if x.condition.startswith("pathfollow.")]
    # one line per (condition, reading) of the document: every path-following condition re-checked
    doc = json.loads((tmp_path / "check.json").read_text())
    wanted = {(c["id"], r) for c in doc["conditions"] for r in c["readings"]}
    assert {(x.condition, x.reading) for x in pf} == wanted and len(pf) == len(wanted) >= 8
    assert rep.exit_code == 0 and all(x.status == VERIFIED for x in pf)
    assert all("for-all problem" in x.rebuilt or x.rebuilt == "closed form" for x in pf)
    assert any("for-all problem" in x.rebuilt for x in pf)
