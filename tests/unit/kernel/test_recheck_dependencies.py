"""Dependencies decide verdicts, in the checklist and in the re-check: a condition whose own claim
is proved but whose premise fails is "not established" (exit 1), and a document that calls it
"holds" is rejected, because the kernel applies the rule to the verdicts it rebuilt itself."""

from __future__ import annotations

import copy
import io
import json
from dataclasses import dataclass
from typing import Any

import sympy as sp

from rnmpc_verify.cli import main
from rnmpc_verify.kernel.recheck import recheck_check_document
from rnmpc_verify.theory import registry
from rnmpc_verify.theory.common import ReadingResult
from rnmpc_verify.theory.condition import Condition, ReadingContext
from rnmpc_verify.theory.units import MarginUnit

PREMISE = "theorem2.recursive_feasibility"  # fails on the preset, in both readings


ONE = MarginUnit("1", "the number 1")


@dataclass(frozen=True)
class _Proved(Condition):
    """A closed form proved exactly (1 >= 0) that rests on a failing premise."""

    def evaluate(self, ctx: ReadingContext) -> ReadingResult:
        return ReadingResult("holds", {"one": 1.0}, 1.0, {"kind": "closed_form", "argument": "1 >= 0"})

    def exact_margins(self, ctx: ReadingContext) -> list[Any] | None:
        return [sp.Integer(1)]


def _check(cond: Condition) -> tuple[int, dict[str, Any]]:
    out = io.StringIO()
    argv = ["check", "--format", "json", "--reading", "structural", "--budget", "0.05"]
    rc = main(argv, out, io.StringIO())
    return rc, json.loads(out.getvalue())


def test_a_proved_claim_over_a_failing_premise_is_not_established_and_a_forged_holds_is_rejected() -> None:
    cond = _Proved("dummy.rests_on_failing", "Proved", "(0)", "1 >= 0", depends_on=(PREMISE,), margin_unit=ONE)
    with registry.registered(cond):
        rc, doc = _check(cond)
        r = doc["conditions"][-1]["readings"]["structural"]
        assert rc == 1
        assert (r["verdict"], r["claim"]) == ("not established", "holds")
        assert r["rests_on"] == [{"condition": PREMISE, "verdict": "fails"}]
        honest = recheck_check_document(copy.deepcopy(doc))
        mine = [x for x in honest.lines if x.condition == cond.id]
        assert [x.status for x in mine] == ["verified"], honest.render()
        assert "not established" in mine[0].message and PREMISE in mine[0].message
        # the forgery: the same document saying it holds, resting on nothing
        r["verdict"], r["rests_on"] = "holds", []
        forged = recheck_check_document(doc)
    bad = [x for x in forged.lines if x.status == "rejected"]
    assert forged.exit_code == 1 and [x.condition for x in bad] == [cond.id], forged.render()
    assert "not established" in bad[0].message


def test_a_premise_that_holds_leaves_the_verdict_holds() -> None:
    cond = _Proved(
        "dummy.rests_on_holding", "Proved", "(0)", "1 >= 0", depends_on=("property1.lipschitz",), margin_unit=ONE
    )
    with registry.registered(cond):
        _, doc = _check(cond)
        r = doc["conditions"][-1]["readings"]["structural"]
        assert (r["verdict"], r["claim"], r["rests_on"]) == ("holds", "holds", [])
        rep = recheck_check_document(copy.deepcopy(doc))
        assert [x.status for x in rep.lines if x.condition == cond.id] == ["verified"], rep.render()
        # a forged "not established" is as wrong as a forged "holds"
        r["verdict"] = "not established"
        r["rests_on"] = [{"condition": "property1.lipschitz", "verdict": "fails"}]
        rep = recheck_check_document(doc)
    assert [x.status for x in rep.lines if x.condition == cond.id] == ["rejected"], rep.render()
