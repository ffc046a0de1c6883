"""``recheck`` (``kernel.recheck``) on check documents of conditions registered for the test:
the cases no document of the paper preset has, each a way a wrong kernel would print a false
answer. Written to kill mutmut's mutants of recheck.py (``.ci/mutation kernel``).

- a claim that holds over a premise that fails ("not established"), and the line that says so;
- a closed form that claims nothing (inconclusive), and a closed conclusion of a for-all
  condition whose exact margin terms refute it;
- a certificate whose every leaf lies outside S (``sup_bound`` "-inf");
- a problem left open although the document's own counterexample refutes the same statement
  under another reading's name (a "twin": the claim fails, and a kernel that missed it would
  verify an open "inconclusive" over a refuted statement);
- two designs re-checked in one process (the rebuilt claims are remembered by design hash).

The conditions are cheap (one variable, constant closed forms), so a document of all of them in
every reading is written by the real checklist in about a second; it is computed once per
process (a module-level cache, as test_mutants_recheck.py's).
"""

from __future__ import annotations

import copy
import json
from collections.abc import Iterator
from contextlib import ExitStack, contextmanager
from dataclasses import dataclass
from typing import Any

import pytest
import sympy as sp

from rnmpc_verify.certify.problem import ForallProblem
from rnmpc_verify.kernel.recheck import REJECTED, VERIFIED, Line, RecheckReport, recheck_check_document
from rnmpc_verify.settings import READINGS
from rnmpc_verify.theory import registry
from rnmpc_verify.theory.common import ReadingResult
from rnmpc_verify.theory.condition import Condition, ForallCondition, ReadingContext
from rnmpc_verify.theory.units import MarginUnit

ONE = MarginUnit("1", "the number 1")
x = sp.Symbol("x", real=True)
UNIT = ((sp.Integer(0), sp.Integer(1)),)


@dataclass(frozen=True)
class _Closed(Condition):
    """A closed form of one constant exact term: holds for 1, fails for -1; no term for an
    inconclusive one."""

    verdict: str = "holds"
    term: int = 1

    def evaluate(self, ctx: ReadingContext) -> ReadingResult:
        margin = None if self.verdict == "inconclusive" else float(self.term)
        return ReadingResult(
            self.verdict,
            {"term": float(self.term)},
            margin,
            {"kind": "closed_form", "argument": "a constant"},
        )

    def exact_margins(self, ctx: ReadingContext) -> list[Any] | None:
        return None if self.verdict == "inconclusive" else [sp.Integer(self.term)]


@dataclass(frozen=True)
class _Twins(ForallCondition):
    """Two problems per reading, stated alike in every reading under the reading's own name and
    description: x <= 1/2 on [0, 1] (false: refuted at x = 1) and x <= 0 where x >= 2 (S is
    empty: certified with sup_bound "-inf")."""

    def problems(self, ctx: ReadingContext) -> list[ForallProblem]:
        r = ctx.reading
        return [
            ForallProblem(
                f"{self.id}[{r}]: x <= 1/2", (x,), UNIT, x - sp.Rational(1, 2), (), f"x <= 1/2 ({r})"
            ),
            ForallProblem(
                f"{self.id}[{r}]: S is empty", (x,), UNIT, x, (2 - x,), f"x <= 0 where x >= 2 ({r})"
            ),
        ]


@dataclass(frozen=True)
class _Empty(ForallCondition):
    """x <= 2 on [0, 1] (certified, bound -1) and x <= 0 where x >= 2 (certified, -inf): holds,
    with the margin 1 = -max(-1, -inf)."""

    def problems(self, ctx: ReadingContext) -> list[ForallProblem]:
        r = ctx.reading
        return [
            ForallProblem(f"{self.id}[{r}]: x <= 2", (x,), UNIT, x - 2, (), "x <= 2"),
            ForallProblem(f"{self.id}[{r}]: S is empty", (x,), UNIT, x, (2 - x,), "x <= 0 where x >= 2"),
        ]


@dataclass(frozen=True)
class _FloatConclusion(ForallCondition):
    """A for-all condition that concludes "holds" by a closed form of floats (as property1's
    does when the engines leave its problem open), although its exact term is -1."""

    def problems(self, ctx: ReadingContext) -> list[ForallProblem]:
        return [ForallProblem(f"{self.id}[{ctx.reading}]: x <= 2", (x,), UNIT, x - 2, (), "x <= 2")]

    def conclude(
        self, ctx: ReadingContext, verdict: str, margin: float | None, evidence: dict, counts: dict
    ) -> ReadingResult:
        ev = {"kind": "closed_form", "argument": "1e-17 >= 0 in floats", "engines": evidence}
        return ReadingResult("holds", {**self.values(ctx), **counts}, 1e-17, ev)

    def exact_margins(self, ctx: ReadingContext) -> list[Any] | None:
        return [sp.Integer(-1)]


CONDITIONS = (
    _Closed(
        "dummy.fails", "Fails", "(0)", "-1 >= 0", readings=READINGS, margin_unit=ONE, verdict="fails", term=-1
    ),
    _Closed("dummy.rests", "Rests", "(0)", "1 >= 0", ("dummy.fails",), READINGS, margin_unit=ONE),
    _Closed("dummy.open", "Open", "(0)", "?", readings=READINGS, margin_unit=ONE, verdict="inconclusive"),
    _Twins("dummy.twins", "Twins", "(0)", "x <= 1/2", readings=READINGS, margin_unit=ONE),
    _Empty("dummy.empty", "Empty", "(0)", "x <= 2", readings=READINGS, margin_unit=ONE),
)
IDS = [c.id for c in CONDITIONS]
FLOATS = (_FloatConclusion("dummy.floats", "Floats", "(0)", "x <= 2", readings=READINGS, margin_unit=ONE),)
TWIN = "dummy.twins[{}]: x <= 1/2"

_DOCS: dict[Any, dict[str, Any]] = {}


@contextmanager
def dummies(conds: tuple[Condition, ...] = CONDITIONS) -> Iterator[None]:
    with ExitStack() as stack:
        for c in conds:
            stack.enter_context(registry.registered(c))
        yield


def written(
    design: Any = None, open_twin: str | None = None, conds: tuple[Condition, ...] = CONDITIONS
) -> dict[str, Any]:
    """The check document the checklist writes for the dummies (every reading) on ``design``
    (the paper preset); ``open_twin``: the reading whose x <= 1/2 problem the writer leaves
    open (a forged decision: the other readings refute the same statement)."""
    from rnmpc_verify.certify import aggregate
    from rnmpc_verify.certify.checklist import run_checklist
    from rnmpc_verify.certify.problem import Decision
    from rnmpc_verify.design import load_preset

    design = load_preset() if design is None else design
    key = (design.source, open_twin, conds)
    if key not in _DOCS:
        real = aggregate.decide_once
        mp = pytest.MonkeyPatch()

        def forged(problem: ForallProblem, budget_s: float, seen: dict, decider: Any = None) -> Decision:
            if problem.name == TWIN.format(open_twin):
                return Decision(
                    "inconclusive", "falsification", {"kind": "sampled", "method": "falsification"}
                )
            return (
                real(problem, budget_s, seen) if decider is None else real(problem, budget_s, seen, decider)
            )

        if open_twin is not None:
            mp.setattr(aggregate, "decide_once", forged)
        try:
            with dummies(conds):
                ids = [c.id for c in conds]
                doc = run_checklist(design, readings=READINGS, fixes=False, conditions=ids).to_json()
        finally:
            mp.undo()
        _DOCS[key] = json.loads(json.dumps(doc, allow_nan=False))
    return copy.deepcopy(_DOCS[key])


def run(d: dict[str, Any], conds: tuple[Condition, ...] = CONDITIONS) -> RecheckReport:
    with dummies(conds):
        return recheck_check_document(d, scope=frozenset(c.id for c in conds))


def line(rep: RecheckReport, cid: str, r: str) -> Line:
    hits = [x for x in rep.lines if x.condition == cid and x.reading == r]
    assert len(hits) == 1, rep.render()
    return hits[0]


def test_the_dummies_document_rechecks_line_by_line() -> None:
    """Every reading of every dummy is verified with the reason the kernel proved. A kernel that
    read the claim of a closed form that claims nothing (inconclusive) as a claim to settle
    would leave it unverified; one that read "-inf" as no number would reject an honest
    certificate of an empty S (or, reading it as +inf, the margin 1 of dummy.empty); one that
    lost "...; not established: rests on ..." would print a holding claim over a failing
    premise as if it held; and a document of all three readings is one of distinct readings."""
    d = written()
    assert d["readings"] == list(READINGS)
    rep = run(d)
    assert rep.exit_code == 0 and len(rep.lines) == 3 * len(CONDITIONS), rep.render()
    forall = "(every certificate and counterexample re-checked)"
    for r in READINGS:
        assert line(rep, "dummy.rests", r) == Line(
            "dummy.rests",
            r,
            VERIFIED,
            "closed form",
            "holds: every exact term > 0 (1 terms); not established: rests on dummy.fails (fails)",
        )
        assert line(rep, "dummy.open", r) == Line(
            "dummy.open", r, VERIFIED, "closed form", "inconclusive: nothing is claimed"
        )
        assert line(rep, "dummy.fails", r).message == "fails: a margin term: exact value < 0"
        assert line(rep, "dummy.twins", r) == Line(
            "dummy.twins", r, VERIFIED, "2 for-all problem(s)", f"fails: certified 1, refuted 1 {forall}"
        )
        assert line(rep, "dummy.empty", r) == Line(
            "dummy.empty", r, VERIFIED, "2 for-all problem(s)", f"holds: certified 2 {forall}"
        )
        empty = d["conditions"][IDS.index("dummy.empty")]["readings"][r]
        assert empty["evidence"]["problems"][1]["sup_bound"] == "-inf" and 0 < empty["margin"] <= 1


def test_a_holding_claim_over_a_failing_premise_that_says_it_holds_is_rejected() -> None:
    d = written()
    rd = d["conditions"][IDS.index("dummy.rests")]["readings"]["literal"]
    rd["verdict"], rd["rests_on"] = "holds", []
    rep = run(d)
    assert [(x.condition, x.reading, x.status) for x in rep.lines if x.status != VERIFIED] == [
        ("dummy.rests", "literal", REJECTED)
    ]
    assert line(rep, "dummy.rests", "literal").message == (
        "verdict (its dependencies applied) differs from the rebuilt claim: "
        "the rebuilt verdict is not established"
    )


def test_a_closed_conclusion_its_exact_terms_refute_is_rejected() -> None:
    """dummy.floats concludes "holds" from floats; its exact term -1 proves it fails: the line is
    rejected with both verdicts named (a kernel that dropped the reason would print a rejection
    no reader can check)."""
    rep = run(written(conds=FLOATS), FLOATS)
    assert len(rep.lines) == 3
    for r in READINGS:
        assert line(rep, "dummy.floats", r) == Line(
            "dummy.floats",
            r,
            REJECTED,
            "1 for-all problem(s)",
            "verdict holds, but exactly it fails: a margin term: exact value < 0",
        )


@pytest.mark.parametrize("reading", ["structural", "literal"])
def test_a_problem_left_open_whose_twin_is_refuted_fails(reading: str) -> None:
    """The writer left ``reading``'s x <= 1/2 open (inconclusive), while the document's own
    counterexample refutes the same statement under the other readings' names (and
    descriptions: the statement is the problem without them). The open claim is "fails": its
    line is rejected, naming both problems, and only it (a kernel that forgot refuted statements,
    or compared names or descriptions, would verify an "inconclusive" over a refuted
    statement)."""
    d = written(open_twin=reading)
    rd = d["conditions"][IDS.index("dummy.twins")]["readings"][reading]
    assert (rd["claim"], rd["evidence"]["problems"][0]["status"]) == ("inconclusive", "inconclusive")
    rep = run(d)
    bad = [x for x in rep.lines if x.status != VERIFIED]
    first = TWIN.format("literal" if reading != "literal" else "structural")  # the first refuted
    assert bad == [
        Line(
            "dummy.twins",
            reading,
            REJECTED,
            "2 for-all problem(s)",
            f"problem {TWIN.format(reading)!r} is left inconclusive, but the document's own "
            f"counterexample to {first!r} refutes the same statement: the claim fails",
        )
    ], rep.render()


def test_two_designs_are_rebuilt_apart_in_one_process() -> None:
    """The rebuilt claims are remembered by the design's hash: a document of another design
    re-checked next is rebuilt for its own design (a kernel that remembered them by anything
    less would compare the second document with the first design's claims: its eps, its
    values)."""
    from rnmpc_verify.design import load_preset

    other = load_preset().replace("terminal.k1", -1.5)
    a, b = written(), written(other)
    assert a["terminal_parameters"] != b["terminal_parameters"]
    for d in (a, b, a):
        rep = run(copy.deepcopy(d))
        assert rep.exit_code == 0, rep.render()
