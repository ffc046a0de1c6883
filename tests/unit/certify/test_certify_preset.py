"""The chain on the preset's for-all conditions (both readings): every certificate and
counterexample it returns re-checks from its JSON alone."""

from __future__ import annotations

import json

import pytest

from rnmpc_verify.certify import decide
from rnmpc_verify.certify.evidence import FAILED, SKIPPED, recheck_document
from rnmpc_verify.certify.problem import CERTIFIED, REFUTED, UNDECIDED


@pytest.mark.parametrize("reading", ["literal", "structural"])
def test_preset_conditions_decided_and_evidence_rechecks(reading):
    from rnmpc_verify.certify.checklist import forall_problems
    from rnmpc_verify.design import load_preset

    seen = set()
    for cid, problem in forall_problems(load_preset(), reading):
        d = decide(problem, budget_s=0.2)
        seen.add(d.status)
        doc = json.loads(json.dumps(d.evidence))  # what the check JSON embeds
        r = recheck_document(doc)
        assert r.status != FAILED, (problem.name, r.message)
        if d.status in (CERTIFIED, REFUTED):
            assert r.status == "verified", problem.name
        else:
            assert r.status == SKIPPED and 0 < d.undecided_fraction <= 1
    assert {CERTIFIED, REFUTED} <= seen
    assert seen <= {CERTIFIED, REFUTED, UNDECIDED}


def test_preset_terminal_decrease_over_phi_alone_is_refuted():
    """Assumption 3 over the ball Phi without (22): the q2 e_z^2 term makes it fail (DIGEST 3.5)."""
    from rnmpc_verify.certify.checklist import forall_problems
    from rnmpc_verify.design import load_preset

    probs = [p for cid, p in forall_problems(load_preset(), "literal") if cid == "assumption3.terminal_decrease"]
    d = decide(probs[0], budget_s=1.0)
    assert d.status == REFUTED
    assert d.evidence["lhs_float"] > 0
