"""The leg switch on real missions (minutes: excluded from the default run)."""

from __future__ import annotations

import pytest

from rnmpc_verify import load_preset
from rnmpc_verify.pathfollow import conditions as cond
from rnmpc_verify.settings import HOLDS

pytestmark = pytest.mark.slow


def test_collinear_legs_switch_trivially() -> None:
    d = (load_preset().replace("mission.waypoints", [[1600.0, 1300.0], [3000.0, 1300.0]])
         .replace("formulation.kind", "path_following").replace("formulation.corridor", 35.0))
    r = cond.evaluate(d, "pathfollow.leg_switch", "structural")
    assert r.verdict == HOLDS and r.values["pairs"][0]["status"] == "certified"


def test_preset_switch_holds_only_with_every_claim_certified() -> None:
    """Preset mission, corridor 35 m, u_r = 18 m/s (repair's first screened candidate)."""
    d = (load_preset().replace("formulation.kind", "path_following")
         .replace("formulation.corridor", 35.0).replace("formulation.cruise_speed", 18.0))
    r = cond.evaluate(d, "pathfollow.leg_switch", "structural")
    every = [e["status"] for e in r.evidence["problems"]]
    assert (r.verdict == HOLDS) == (bool(every) and all(s == "certified" for s in every)
                                    and all(p["status"] == "certified" for p in r.values["pairs"]))
