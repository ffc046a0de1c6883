"""No condition flagged "no design can" holds for any drawn design.

A flag of scope "claim" says the condition's own inequality cannot hold under its premises: its
verdict is never ``holds``. A flag of scope "conclusion" (Theorem 3: held heave drifts the
position, so no ISS with respect to x_l) says the result cannot hold: its own inequality may,
but then a condition it rests on (``depends_on``, followed to the end) does not hold in the same
reading. The flag is asked of each condition on each drawn design, whatever the checklist shows.

Two designs by default (each a full checklist); ``-m nightly`` draws RNMPC_NIGHTLY_NDC (200).
"""

from __future__ import annotations

import os

import pytest
from hypothesis import HealthCheck, given, settings

from rnmpc_verify.certify.checklist import run_checklist
from rnmpc_verify.settings import HOLDS
from rnmpc_verify.testing import designs
from rnmpc_verify.theory.condition import ReadingContext

VARY = (
    "limits.heave_max",
    "limits.surge_min",
    "limits.surge_max",
    "limits.pitch_max_deg",
    "mpc.dt",
    "mpc.horizon",
    "mpc.Q",
    "mpc.P",
    "terminal.k1",
    "terminal.k2",
)


def _established(per: dict, cid: str, reading: str, deps: dict) -> bool:
    """Own claim holds and every condition it rests on is established (same reading)."""
    if per[cid][reading].verdict != HOLDS:
        return False
    return all(_established(per, d, reading, deps) for d in deps[cid] if d in per)


def _check(design) -> None:
    chk = run_checklist(design, budget_s=0.05, fixes=False)
    per = {c.id: c.readings for c in chk.conditions}
    deps = {c.id: c.spec.depends_on for c in chk.conditions}
    for c in chk.conditions:
        for r, res in c.readings.items():
            tag = c.spec.no_design_can(ReadingContext(design, r))
            if tag is None:
                continue
            assert tag.get("premises") and tag.get("scope") in ("claim", "conclusion"), (c.id, tag)
            if tag["scope"] == "claim":
                assert res.verdict != HOLDS, (c.id, r, tag, design.raw)
            else:
                assert not _established(per, c.id, r, deps), (c.id, r, tag, design.raw)


@settings(max_examples=2, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(designs(vary=VARY))
def test_no_flagged_condition_holds(design) -> None:
    """Property: a condition flagged "no design can" under premises the design meets never
    holds (scope claim), or never holds with every condition it rests on (scope conclusion)."""
    _check(design)


def test_the_issue_design_with_iss_inequality_holding() -> None:
    """heave_max = 2.584e-4: (35) holds in the structural reading (the issue's margin 4e-5), the
    design still lies in the drift premises, and a condition Theorem 3 rests on fails."""
    from rnmpc_verify import load_preset
    from rnmpc_verify.theory import registry

    d = load_preset().replace("limits.heave_max", 2.584e-4)
    assert registry.get("theorem3.iss_region").no_design_can(ReadingContext(d, "structural"))
    _check(d)


@pytest.mark.slow
@pytest.mark.nightly
@settings(
    max_examples=int(os.environ.get("RNMPC_NIGHTLY_NDC", "200")),
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
)
@given(designs(vary=VARY))
def test_no_flagged_condition_holds_nightly(design) -> None:
    """Property: as above, over many more designs."""
    _check(design)
