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


@pytest.mark.parametrize("rel", [1.0, -1.0])
def test_mutation_pitch_gain_across_the_deadbeat_boundary_flips_theorem1(rel):
    """-theta+ (z+ - z_l) <= 0 of Theorem 1 holds at k2 dt = -1 exactly (theta+ = theta_l); a
    relative step of FLIP_STEP_REL either way makes theta+ != theta_l and it is refuted, with a
    point that violates in exact arithmetic."""
    from rnmpc_verify.certify.checklist import forall_problems
    from rnmpc_verify.design import load_preset
    from rnmpc_verify.settings import FLIP_STEP_REL

    def verdict(design):
        (p,) = [p for cid, p in forall_problems(design, "literal")
                if "theta_l=0]" in p.name and "-theta+" in p.name]
        return p, decide(p, budget_s=2.0)

    d0 = load_preset()
    assert verdict(d0)[1].status == CERTIFIED
    p, d = verdict(d0.replace("terminal.k2", d0.terminal.k2 * (1 + rel * FLIP_STEP_REL)))
    assert d.status == REFUTED
    assert recheck_document(json.loads(json.dumps(d.evidence))).status == "verified"
    import sympy as sp

    env = {v: sp.Rational(d.evidence["point"][str(v)]) for v in p.variables}
    assert sp.N(p.objective.xreplace(env), 60) > 0
    assert all(sp.N(g.xreplace(env), 60) <= 0 for g in p.constraints)


def test_mutation_pitch_gain_flips_terminal_level():
    """V(x+) <= eps_f (Theorem 1) is certified for the preset and refuted for k2 = -2.5."""
    from rnmpc_verify.certify.checklist import forall_problems
    from rnmpc_verify.design import load_preset

    def status(design):
        (p,) = [p for cid, p in forall_problems(design, "literal")
                if "theta_l=0]" in p.name and "V(x+) <= eps_f" in p.name]
        return decide(p, budget_s=3.0).status

    d0 = load_preset()
    assert status(d0) == CERTIFIED
    assert status(d0.replace("terminal.k2", -2.5)) == REFUTED


def test_sos_certifies_a_preset_condition_independently_of_intervals():
    """V(x+) <= eps_f (Theorem 1, theta_l = 0): a degree-4 Putinar certificate after cos/sin
    substitution, re-checked exactly, agrees with the interval certificate."""
    from rnmpc_verify.certify.checklist import forall_problems
    from rnmpc_verify.certify.interval import interval_decide
    from rnmpc_verify.certify.sos import sos_decide
    from rnmpc_verify.design import load_preset

    (p,) = [p for cid, p in forall_problems(load_preset(), "literal")
            if "theta_l=0]" in p.name and "V(x+) <= eps_f" in p.name]
    s = sos_decide(p, budget_s=20.0)
    assert s.status == CERTIFIED, s.notes
    assert recheck_document(json.loads(json.dumps(s.evidence))).status == "verified"
    assert interval_decide(p, budget_s=5.0).status == CERTIFIED
