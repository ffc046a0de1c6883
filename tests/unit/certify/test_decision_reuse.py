"""Each distinct for-all problem is decided once per check, and the fix search asks the engines
only where its answer needs them. Work is counted in engine calls, never timed."""

from __future__ import annotations

from collections import Counter
from typing import Any

import pytest
import sympy as sp

from rnmpc_verify import load_preset
from rnmpc_verify.certify import checklist as cl
from rnmpc_verify.certify.aggregate import decide_condition
from rnmpc_verify.certify.problem import CERTIFIED, REFUTED, Decision, ForallProblem
from rnmpc_verify.settings import FAILS, HOLDS, READINGS
from rnmpc_verify.theory import registry
from rnmpc_verify.theory.condition import ForallCondition, ReadingContext

PRESET = load_preset()


def _key(p: ForallProblem) -> tuple[Any, ...]:
    return (p.variables, p.box, p.objective, p.constraints)


@pytest.fixture(scope="module")
def engine_calls() -> tuple[cl.Checklist, list[ForallProblem]]:
    """A whole check of the preset in every reading, fixes included, with each engine call
    recorded (the real engines, at a small budget)."""
    calls: list[ForallProblem] = []
    real = cl.decide

    def counted(problem: ForallProblem, budget_s: float = 5.0, **kw: Any) -> Decision:
        calls.append(problem)
        return real(problem, budget_s=budget_s, **kw)

    mp = pytest.MonkeyPatch()
    mp.setattr(cl, "decide", counted)
    try:
        chk = cl.run_checklist(PRESET, readings=READINGS, budget_s=0.05)
    finally:
        mp.undo()
    return chk, calls


def test_no_problem_is_decided_twice_in_one_check(engine_calls) -> None:
    _, calls = engine_calls
    twice = {p.name: n for p, n in Counter(calls).items() if n > 1}
    assert not twice
    by_content = Counter(_key(p) for p in calls)
    assert max(by_content.values()) == 1, "an identical statement (another reading's) was decided again"
    # the readings pose some statements alike: fewer calls than the problems posed
    posed = [p for r in READINGS for _, p in cl.forall_problems(PRESET, r)]
    assert len({_key(p) for p in posed}) < len(posed)


def test_the_fix_recheck_settles_property1_by_its_closed_form(engine_calls) -> None:
    """(7) holds on every dt the fix search offers by the exact sup ||df/dx||: its variants'
    re-checks take that and pose nothing to the engines (the old re-check decided property1's
    problem on each dt variant, in every reading)."""
    chk, calls = engine_calls
    lip = [p for p in calls if p.name.startswith("property1.lipschitz")]
    on_design = {
        _key(p) for r in READINGS for cid, p in cl.forall_problems(PRESET, r) if cid == "property1.lipschitz"
    }
    assert {_key(p) for p in lip} <= on_design  # the design's own problems, no variant's
    offered_dt = [
        f
        for c in chk.conditions
        for res in c.readings.values()
        for f in res.fix or ()
        if f.get("parameter") == "mpc.dt" and f.get("value") is not None
    ]
    assert offered_dt, "the preset's fix search offers a dt (the case this test is about)"
    for f in offered_dt:  # re-checked all the same: property1 is neither broken nor unsettled
        assert all(b["id"] != "property1.lipschitz" for b in f["breaks"] or [])
        assert all(u["id"] != "property1.lipschitz" for u in f["unsettled"] or [])


@pytest.mark.parametrize("reading", READINGS)
def test_property1_settles_as_the_engines_conclude(reading: str) -> None:
    cond = registry.get("property1.lipschitz")
    assert isinstance(cond, ForallCondition)
    ctx = ReadingContext(PRESET, reading)
    short = cond.settles(ctx)
    assert short is not None and short.verdict == HOLDS
    full = cl._evaluate(cond, ReadingContext(PRESET, reading), 0.05, {}, lambda m: None)
    assert full.verdict == short.verdict and full.margin == short.margin


def _problem(name: str) -> ForallProblem:
    x = sp.Symbol("x", real=True)
    shift = {"a": 2, "b": 0, "c": 3}[name]  # three distinct statements (the memo joins alike ones)
    return ForallProblem(name, (x,), ((sp.Integer(0), sp.Integer(1)),), x - shift)


def test_a_verdict_only_recheck_stops_at_the_first_refutation() -> None:
    cond = registry.get("assumption3.terminal_decrease")
    assert isinstance(cond, ForallCondition) and cond.fails_on_refutation()
    probs = [_problem("a"), _problem("b"), _problem("c")]
    asked: list[str] = []

    def decider(p: ForallProblem, budget_s: float) -> Decision:
        asked.append(p.name)
        status = REFUTED if p.name == "b" else CERTIFIED
        found = 0.5 if p.name == "b" else -1.0
        return Decision(status, "stub", {"kind": "sampled"}, sup_bound=-1.0, max_found=found)

    ctx = ReadingContext(PRESET, "literal")
    full = decide_condition(cond, ctx, probs, 0.01, {}, decider)
    assert asked == ["a", "b", "c"] and full.verdict == FAILS
    asked.clear()
    short = decide_condition(cond, ctx, probs, 0.01, {}, decider, stop_at_refutation=True)
    assert asked == ["a", "b"] and short.verdict == FAILS


def test_a_condition_with_its_own_conclusion_is_not_cut_short() -> None:
    from dataclasses import dataclass

    @dataclass(frozen=True)
    class Own(ForallCondition):
        def conclude(self, ctx, verdict, margin, evidence, counts):  # noqa: ANN001, ANN201
            return super().conclude(ctx, verdict, margin, evidence, counts)

    assert ForallCondition("x", "t", "()", "s").fails_on_refutation()
    assert not Own("x", "t", "()", "s").fails_on_refutation()
