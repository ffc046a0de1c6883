"""The verdict of a for-all condition from the decisions of its problems, and the memo that
decides a mathematically identical problem once (the two readings often pose the same one)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from typing import TYPE_CHECKING, Any

from ..settings import FAILS, HOLDS, INCONCLUSIVE, EvidenceKind
from . import decide
from .problem import CERTIFIED, REFUTED, Decision, ForallProblem

if TYPE_CHECKING:
    from ..theory.common import ReadingResult
    from ..theory.condition import ForallCondition, ReadingContext

__all__ = ["aggregate", "decide_once", "decide_condition", "decide_alone"]


def aggregate(decisions: list[tuple[ForallProblem, Decision]]) -> tuple[str, float | None, dict[str, Any]]:
    """Refuted if any problem is, holds if all are certified (margin -max sup), else open."""
    if not decisions:
        return (
            INCONCLUSIVE,
            None,
            {"kind": EvidenceKind.SAMPLED, "problems": [], "note": "no problem could be stated (no eps)"},
        )
    refuted = [d for _, d in decisions if d.status == REFUTED]
    certified = [d for _, d in decisions if d.status == CERTIFIED]
    margin: float | None = None
    if refuted:
        verdict, kind = FAILS, EvidenceKind.COUNTEREXAMPLE
        found = [d.max_found for d in refuted if d.max_found is not None]
        margin = -max(found) if found else None
    elif len(certified) == len(decisions):
        verdict, kind = HOLDS, EvidenceKind.CERTIFICATE
        sups = [d.sup_bound for d in certified if d.sup_bound is not None]
        margin = -max(sups) if len(sups) == len(certified) else None
    else:
        verdict, kind = INCONCLUSIVE, EvidenceKind.SAMPLED
    return (
        verdict,
        margin,
        {
            "kind": kind,
            "problems": [
                {
                    "name": p.name,
                    "description": p.description,
                    "status": d.status,
                    "method": d.method,
                    "notes": list(d.notes),
                    "max_found": d.max_found,
                    "sup_bound": d.sup_bound,
                    "elapsed_s": d.elapsed_s,
                    "evidence": d.evidence,
                }
                for p, d in decisions
            ],
        },
    )


def decide_once(
    problem: ForallProblem, budget_s: float, seen: dict[Any, Any], decider: Callable[..., Decision] = decide
) -> Decision:
    """``decider(problem)`` (the engine chain :func:`decide` unless a caller substitutes one),
    reusing the decision of a mathematically identical problem (same variables, box, objective
    and constraints; only the name differs between readings)."""
    key = (problem.variables, problem.box, problem.objective, problem.constraints)
    if key not in seen:
        seen[key] = (decider(problem, budget_s=budget_s), problem.name)
    d, first = seen[key]
    if first != problem.name:
        return replace(d, notes=d.notes + (f"decided as {first} (identical)",))
    return d


def decide_condition(
    cond: ForallCondition,
    ctx: ReadingContext,
    probs: list[ForallProblem],
    share: float,
    seen: dict[Any, Any],
    decider: Callable[..., Decision],
    tell: Callable[[str], None] | None = None,
    stop_at_refutation: bool = False,
    tighten: bool = True,
) -> ReadingResult:
    """A for-all condition in one reading from its problems ``probs``: each decided once
    (:func:`decide_once`) with ``share`` seconds of work, the decisions aggregated and counted,
    the condition's conclusion. ``stop_at_refutation``: the problems after the first refuted
    one are left undecided (a caller reading the verdict alone, of a condition that fails on
    any refutation: its counts and margin then cover the problems decided). ``tighten``: the
    margin's certificates are tightened (:func:`_tightened`; a caller reading verdicts alone
    leaves them as first proved: no verdict changes)."""
    decisions = []
    for i, p in enumerate(probs, 1):
        if tell is not None:
            tell(f"[{ctx.reading}] {cond.id}: problem {i}/{len(probs)} (budget {share:.2g} s)")
        decisions.append((p, decide_once(p, share, seen, decider)))
        if stop_at_refutation and decisions[-1][1].status == REFUTED:
            break
    raised = None
    if tighten:
        decisions, raised = _tightened(cond, decisions, share, seen, tell)
    verdict, margin, evidence = aggregate(decisions)
    if raised is not None:
        evidence["tightening"] = raised
    counts = {
        "problems": len(probs),
        "refuted": sum(d.status == REFUTED for _, d in decisions),
        "certified": sum(d.status == CERTIFIED for _, d in decisions),
    }
    return cond.decided(ctx, verdict, margin, evidence, counts)


#: decide_alone's decisions, by statement (identical ones decided once), bounded
_ALONE: dict[Any, Any] = {}


def decide_alone(design: Any, cid: str, reading: str, budget_s: float | None = None) -> ReadingResult:
    """For-all condition ``cid`` decided on its own, as the checklist decides it: each problem by
    :func:`decide` within ``budget_s`` (default: the path-following problem budget), then the
    condition's conclusion (for a caller that needs one condition's values, not a check)."""
    from ..pathfollow.condition import PROBLEM_BUDGET_S
    from ..theory import registry
    from ..theory.condition import ForallCondition, ReadingContext

    cond = registry.get(cid)
    if not isinstance(cond, ForallCondition):
        raise KeyError(f"{cid} is not a for-all condition")
    ctx = ReadingContext(design, reading)
    if len(_ALONE) > 256:
        _ALONE.clear()
    share = PROBLEM_BUDGET_S if budget_s is None else budget_s
    return decide_condition(cond, ctx, cond.problems(ctx), share, _ALONE, decide)


def _tightened(
    cond: ForallCondition,
    decisions: list[tuple[ForallProblem, Decision]],
    share: float,
    seen: dict[Any, Any],
    tell: Callable[[str], None] | None,
) -> tuple[list[tuple[ForallProblem, Decision]], dict[str, Any] | None]:
    """The condition's margin as a pair that agrees: where every problem its margin is read
    from (:meth:`ForallCondition.margin_problems`) is certified, each certificate whose bound
    is far above the largest value found on any of them is tightened towards it
    (:func:`.interval.tighten`, ``share`` of work each), or, for a condition with
    ``tighten_work``, the least certified room over them is raised within that many cells
    (:func:`.interval.raise_room`; what it did is returned, for the evidence). A tightened
    decision is memoised, so a condition posing the same problem reuses it."""
    from .interval import raise_room, tighten

    names = set(cond.margin_problems([p.name for p, _ in decisions]))
    mine = [(p, d) for p, d in decisions if p.name in names]
    if not mine or any(d.status != CERTIFIED or d.max_found is None for _, d in mine):
        return decisions, None
    worst = max(float(d.max_found) for _, d in mine if d.max_found is not None)
    if not (worst < 0):
        return decisions, None
    if cond.tighten_work > 0:
        # once per statement set: a condition asked again (the same memo) gets the same margin,
        # not a second climb from where the first one ended
        rkey = ("raise_room", tuple((p.variables, p.box, p.objective, p.constraints) for p, _ in mine))
        if rkey not in seen:
            if tell is not None:
                tell(f"{cond.id}: raising the least certified room towards {-worst:.3g}")
            seen[rkey] = raise_room(
                [p for p, _ in mine], [d for _, d in mine], -worst, cond.tighten_work, tell
            )
        raised = seen[rkey]
        new = {p.name: d for (p, _), d in zip(mine, raised.decisions, strict=True)}
        for p, _ in mine:
            key = (p.variables, p.box, p.objective, p.constraints)
            if key in seen and seen[key][1] == p.name:
                seen[key] = (new[p.name], p.name)
        return [(p, new.get(p.name, d)) for p, d in decisions], raised.to_json()
    out = []
    for p, d in decisions:
        if p.name in names and d.method == "interval_bnb" and "tightened" not in " ".join(d.notes):
            if tell is not None:
                tell(f"{cond.id}: tightening {p.name} towards {worst:.3g}")
            d = tighten(p, d, worst, share)
            key = (p.variables, p.box, p.objective, p.constraints)
            if key in seen and seen[key][1] == p.name:
                seen[key] = (d, p.name)
        out.append((p, d))
    return out, None
