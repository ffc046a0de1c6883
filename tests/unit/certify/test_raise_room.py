"""Margins that mean what they say, within a fixed work: an interval search continues its own tree
at a lower target (nothing searched twice), and the least certified room over a condition's
claims is raised level by level towards the least room found, within a count of cells (never
time); every raised certificate is one the kernel re-checks, and no verdict changes."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import pytest
import sympy as sp

from rnmpc_verify import load_preset
from rnmpc_verify.certify import interval
from rnmpc_verify.certify.aggregate import decide_condition
from rnmpc_verify.certify.interval import RAISE_LEVELS, interval_decide, raise_room
from rnmpc_verify.certify.problem import CERTIFIED, PAIR_AGREES, Decision, ForallProblem
from rnmpc_verify.kernel.certs import check_interval
from rnmpc_verify.kernel.claims import Claim
from rnmpc_verify.pathfollow.conditions import LEG_SWITCH
from rnmpc_verify.settings import HOLDS
from rnmpc_verify.theory.common import ReadingResult
from rnmpc_verify.theory.condition import ForallCondition, ReadingContext
from rnmpc_verify.theory.units import MarginUnit

X, Y = sp.symbols("x y", real=True)
_BOX = ((sp.Integer(-1), sp.Integer(1)), (sp.Integer(-1), sp.Integer(1)))
_DISC = (X**2 + Y**2 - 1,)


def _claim(name: str, c: sp.Expr) -> ForallProblem:
    # sup of x + y/2 - c over the unit disc is sqrt(5)/2 - c
    return ForallProblem(name=name, variables=(X, Y), box=_BOX, objective=X + Y / 2 - c, constraints=_DISC)


_C = (sp.Rational(13, 10), sp.Rational(16, 10), sp.Rational(2))
#: true rooms c - sqrt(5)/2: 0.18, 0.48, 0.88
CLAIMS = [_claim(f"c{i}", c) for i, c in enumerate(_C)]
SUP = [math.sqrt(5) / 2 - float(c) for c in _C]


def _first(p: ForallProblem, sup: float) -> Decision:
    """The first proof (target 0, the first bound that sufficed) with what a search would see."""
    d = interval_decide(p, budget_s=5.0)
    assert d.status == CERTIFIED
    return replace(d, max_found=sup - 1e-3)


def _rechecks(p: ForallProblem, d: Decision) -> bool:
    v = check_interval(d.evidence, Claim.of(p), "t", d.sup_bound)
    return v.ok and v.sup_bound is not None and v.sup_bound <= d.sup_bound


def test_a_search_continues_its_own_tree_at_a_lower_target() -> None:
    p, sup = CLAIMS[0], SUP[0]
    first = _first(p, sup)
    target = 0.9 * (sup - 1e-3)
    assert first.sup_bound is not None and first.sup_bound > target  # the first bound has less room
    grown = interval_decide(p, budget_s=20.0, target=target, start=first)
    fresh = interval_decide(p, budget_s=20.0, target=target)
    assert grown.status == fresh.status == CERTIFIED
    assert grown.sup_bound is not None and sup <= grown.sup_bound <= target
    assert _rechecks(p, grown)
    # only the cells beyond the first tree are searched: fewer than a search from the root
    new = grown.tree.boxes - first.tree.boxes
    assert 0 < new < fresh.evidence["boxes_processed"]
    assert grown.evidence["boxes_processed"] == grown.tree.boxes


def test_the_least_room_is_raised_to_agree_within_the_work_and_rechecks() -> None:
    firsts = [_first(p, s) for p, s in zip(CLAIMS, SUP, strict=True)]
    found = -max(d.max_found for d in firsts if d.max_found is not None)
    least = min(-float(d.sup_bound) for d in firsts if d.sup_bound is not None)
    assert least < PAIR_AGREES * found  # the first bounds do not agree with the room found
    r = raise_room(CLAIMS, firsts, found, work=200_000)
    assert r.stopped == "agreed" and r.level == pytest.approx(RAISE_LEVELS[-1] * found)
    rooms = [-float(d.sup_bound) for d in r.decisions if d.sup_bound is not None]
    assert min(rooms) >= PAIR_AGREES * found and 0 < r.spent <= r.work
    assert all(d.status == CERTIFIED for d in r.decisions)
    assert all(_rechecks(p, d) for p, d in zip(CLAIMS, r.decisions, strict=True))
    # the same work gives the same certificates (counted cells, not time)
    again = raise_room(CLAIMS, firsts, found, work=200_000)
    assert [d.sup_bound for d in again.decisions] == [d.sup_bound for d in r.decisions]
    assert [d.evidence["regions"] for d in again.decisions] == [d.evidence["regions"] for d in r.decisions]


def test_a_small_work_stops_short_keeps_every_claim_certified_and_never_lowers_the_room() -> None:
    firsts = [_first(p, s) for p, s in zip(CLAIMS, SUP, strict=True)]
    found = -max(d.max_found for d in firsts if d.max_found is not None)
    full = raise_room(CLAIMS, firsts, found, work=200_000)
    least = min(-float(d.sup_bound) for d in firsts if d.sup_bound is not None)
    for work in (1, full.spent // 3, full.spent - 1):
        r = raise_room(CLAIMS, firsts, found, work=work)
        assert r.stopped == "work" and r.spent <= work
        assert all(
            d.status == CERTIFIED and _rechecks(p, d) for p, d in zip(CLAIMS, r.decisions, strict=True)
        )
        assert min(-float(d.sup_bound) for d in r.decisions if d.sup_bound is not None) >= least
        assert r.level is None or r.level < full.level


def _leaf_count(d: Decision) -> int:
    """The leaves of a certificate's trees, read off the document (a complete tree of t nodes has
    (t + 1) / 2 leaves)."""
    assert d.status == CERTIFIED
    return sum((len(x["tree"].split(" ")) + 1) // 2 for x in d.evidence["regions"])


def test_a_certificate_at_its_leaf_limit_stops_the_climb(monkeypatch: pytest.MonkeyPatch) -> None:
    firsts = [_first(p, s) for p, s in zip(CLAIMS, SUP, strict=True)]
    found = -max(d.max_found for d in firsts if d.max_found is not None)
    leaves = max(_leaf_count(d) for d in firsts)
    monkeypatch.setattr(interval, "RAISE_MAX_LEAVES", leaves + 2)
    r = raise_room(CLAIMS, firsts, found, work=200_000)
    assert r.stopped == "leaves"
    assert all(_leaf_count(d) <= leaves + 2 for d in r.decisions)
    assert all(_leaf_count(d) == sum(map(len, d.tree.leaves)) for d in (*firsts, *r.decisions))


def test_the_recheck_work_the_certificates_add_stops_the_climb(monkeypatch: pytest.MonkeyPatch) -> None:
    from rnmpc_verify.kernel.certs import work_size
    from rnmpc_verify.kernel.shape import nominal_work

    firsts = [_first(p, s) for p, s in zip(CLAIMS, SUP, strict=True)]
    found = -max(d.max_found for d in firsts if d.max_found is not None)
    limit = 40 * interval._leaf_work(firsts[0])
    monkeypatch.setattr(interval, "RAISE_RECHECK_WORK", limit)
    r = raise_room(CLAIMS, firsts, found, work=200_000)
    assert r.stopped == "recheck"

    def stated(p: ForallProblem, d: Decision) -> int:  # what recheck's prescan counts
        c = Claim.of(p)
        return nominal_work(d.evidence, work_size(c.objective) + sum(work_size(g) for g in c.constraints))

    more = sum(stated(p, d) - stated(p, f) for p, d, f in zip(CLAIMS, r.decisions, firsts, strict=True))
    assert 0 < more <= limit


@dataclass(frozen=True)
class _Least(ForallCondition):
    """A condition whose margin is the least room over all its claims."""

    def margin_problems(self, names: Any) -> tuple[str, ...]:
        return tuple(names)

    def values(self, ctx: ReadingContext) -> dict[str, Any]:
        return {}


def test_a_condition_with_tighten_work_raises_its_margin_once_and_keeps_its_verdict() -> None:
    sups = dict(zip((p.name for p in CLAIMS), SUP, strict=True))

    def decider(problem: ForallProblem, budget_s: float = 5.0) -> Decision:
        return _first(problem, sups[problem.name])

    cond = _Least(
        "t.least", "least room", "-", "-", tighten_work=200_000, margin_unit=MarginUnit("1", "room")
    )
    ctx = ReadingContext(load_preset(), "literal")
    seen: dict[Any, Any] = {}
    plain = decide_condition(cond, ctx, CLAIMS, 5.0, {}, decider, tighten=False)
    raised = decide_condition(cond, ctx, CLAIMS, 5.0, seen, decider)
    assert plain.verdict == raised.verdict == HOLDS
    assert plain.margin is not None and raised.margin is not None and raised.margin_found is not None
    assert plain.margin < PAIR_AGREES * raised.margin_found <= raised.margin <= raised.margin_found
    assert raised.evidence["tightening"]["stopped"] == "agreed"
    # asked again with the same memo: the same margin, not a second climb
    assert decide_condition(cond, ctx, CLAIMS, 5.0, seen, decider).margin == raised.margin


def test_the_leg_switch_says_when_its_room_is_a_bound_only() -> None:
    ev = {"kind": "certificate", "problems": [], "tightening": {"stopped": "work", "work": 150_000}}
    short = ReadingResult(HOLDS, {}, 0.069, ev, margin_found=0.138)
    text = LEG_SWITCH.summary(short)
    assert "the room is >= 0.069" in text and "not within 10 %" in text and "150000 cells" in text
    agreed = ReadingResult(HOLDS, {}, 0.125, {**ev, "tightening": {"stopped": "agreed"}}, margin_found=0.138)
    assert "not within" not in LEG_SWITCH.summary(agreed)


def test_a_pair_is_a_bound_only_below_nine_tenths_of_the_room_found() -> None:
    """The one predicate behind "the certified side is a bound only" (check's summary, prove's
    margin line): at 0.9 of the room found the pair agrees; just below it, it does not; with no
    room found there is nothing to disagree with."""
    from rnmpc_verify.certify.problem import bound_only

    assert bound_only(0.0690, 0.138)  # the repaired leg switch's pair
    assert not bound_only(0.9, 1.0) and bound_only(0.8999999, 1.0)
    assert not bound_only(7.19e-7, None)
    assert not bound_only(0.5, 0.5) and not bound_only(1.0, 0.5)
