"""The path-following guarantee's proof, step by step: the chain a design of ``[formulation]
kind = "path_following"`` claims, as obligations (``rnmpc-verify prove``).

========================================  ==================================================
step (its condition)                       rests on
========================================  ==================================================
pathfollow.terminal_ingredients            T invariant, K admissible, V decreasing on T
pathfollow.recursive_feasibility           terminal ingredients
pathfollow.iss                             recursive feasibility: |e_k| <= e_bar, Delta J
pathfollow.leg_switch                      recursive feasibility: a plan of leg l+1 from T_l
pathfollow.progress                        ISS and the leg switch: s_dot >= v_l > 0, arrival
pathfollow.terrain_clearance               ISS, the leg switch and progress: the reach clear
========================================  ==================================================

Each step is the condition of the same id (:data:`..pathfollow.registered.CHAIN`), decided as
``check`` decides it (its certificates, closed forms and exact margins, one checklist run in the
structural reading, the formulation's own tightening): no engine here proves anything anew. A
step is ``held`` only when its own claim holds and every step it rests on (its ``depends_on``,
all earlier in the chain) is held; a proved claim over a premise that is not held is
``not_established`` ("rests on X, which is ..."), never held; an own claim refuted is
``fails``, one left undecided ``not_established``.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Callable
from typing import Any

from ..certify.problem import bound_only
from ..design import Design
from ..settings import FAILS as VERDICT_FAILS
from ..settings import HOLDS
from .core import FAILS, HELD, NOT_ESTABLISHED, ObligationResult

__all__ = ["CHAIN_THEOREM", "chain_ids", "chain_results", "claims"]

#: the section of ``prove``'s output, and the ``theorem`` of each step
CHAIN_THEOREM = "Path following"
#: the reading the chain is decided in: the formulation's own tightening r_i = i gamma
READING = "structural"


def claims(design: Design) -> bool:
    """Whether ``design`` claims the path-following chain (its formulation is path following)."""
    from ..pathfollow.condition import FORMULATION

    return bool(design.formulation.kind == FORMULATION)


def chain_ids() -> tuple[str, ...]:
    from ..pathfollow.registered import CHAIN

    return tuple(c.id for c in CHAIN)


def _num(x: Any) -> str:
    return "-" if x is None else f"{float(x):.4g}"


def _problems(evidence: dict[str, Any]) -> list[dict[str, Any]]:
    """The decided problems behind a result (a closed form over certified claims keeps the
    engines' aggregate under ``engines``)."""
    probs = evidence.get("problems")
    if probs is None and isinstance(evidence.get("engines"), dict):
        probs = evidence["engines"].get("problems")
    return [p for p in probs or [] if isinstance(p, dict)]


def _evidence(res: Any) -> tuple[tuple[str, str], ...]:
    """What the step's verdict rests on, from the condition's own result: its decided claims
    (how many certified, by which method), its closed form, its exact settlement, its margin."""
    out: list[tuple[str, str]] = []
    probs = _problems(res.evidence)
    if probs:
        st = Counter(str(p.get("status")) for p in probs)
        how = Counter(str(p.get("method")) for p in probs if p.get("status") == "certified")
        methods = ", ".join(f"{m} {n}" for m, n in sorted(how.items()))
        text = f"{st.get('certified', 0)} of {len(probs)} certified"
        if st.get("refuted"):
            text += f", {st['refuted']} refuted"
        out.append(("claims", text + (f" ({methods})" if methods else "")))
    ev = res.evidence
    if ev.get("kind") == "closed_form" and "inequality" in ev and not isinstance(ev.get("lhs"), (dict, list)):
        out.append(("closed form", f"{ev['inequality']}: {_num(ev.get('lhs'))} vs {_num(ev.get('rhs'))}"))
    if res.values.get("exact_verdict"):
        out.append(("exact", str(res.values["exact_verdict"])))
    if res.margin is not None and math.isfinite(res.margin):
        unit = f" {res.margin_unit}" if res.margin_unit else ""
        pair = (
            f">= {_num(res.margin)}{unit}"
            if res.margin_found is None
            else f"[certified, found] = [{_num(res.margin)}, {_num(res.margin_found)}]{unit}"
        )
        short = bound_only(res.margin, res.margin_found)
        out.append(
            (
                "margin",
                pair
                + (f" ({res.margin_quantity})" if res.margin_quantity else "")
                + (
                    "; the certified side is a bound only: not within 10 % of the room found" if short else ""
                ),
            )
        )
    return tuple(out)


def chain_results(
    design: Design, checklist: Any = None, progress: Callable[[str], None] | None = None
) -> tuple[ObligationResult, ...]:
    """Every step of the chain for ``design``, in order. ``checklist``: a checklist of the design
    that already decided the chain in the structural reading (``check``'s, the report's), reused;
    else one is run for the chain's conditions alone (no fix search)."""
    from ..certify.checklist import run_checklist
    from ..pathfollow.registered import CHAIN

    ids = chain_ids()
    if checklist is None or not all(_has(checklist, cid) for cid in ids):
        checklist = run_checklist(design, readings=(READING,), fixes=False, progress=progress, conditions=ids)
    status: dict[str, str] = {}
    out: list[ObligationResult] = []
    for cond in CHAIN:
        res = checklist.condition(cond.id).readings[READING]
        own = res.own()
        summary = cond.summary(own)
        evidence = _evidence(own)
        missing = [d for d in cond.depends_on if status.get(d) != HELD]
        rests = tuple((d, status.get(d, "not checked")) for d in cond.depends_on)
        premise = None
        if own.verdict == VERDICT_FAILS:
            st, why = FAILS, summary
            premise = f"the condition's statement: {cond.statement}"
        elif own.verdict != HOLDS:
            st, why = NOT_ESTABLISHED, f"its own claim is not decided ({summary})"
            premise = "its claims decided (every one certified, or one refuted) within the budget"
        elif missing:
            names = ", ".join(f"{d}, which is {status.get(d, 'not checked')}" for d in missing)
            st, why = NOT_ESTABLISHED, f"its own claim holds ({summary}), but it rests on {names}"
            premise = " and ".join(f"{d} held" for d in missing)
        else:
            st, why = HELD, summary
        status[cond.id] = st
        out.append(
            ObligationResult(
                cond.id,
                CHAIN_THEOREM,
                cond.equation,
                cond.title,
                st,
                why,
                premise,
                (),
                evidence=evidence,
                rests_on=rests,
            )
        )
    return tuple(out)


def _has(checklist: Any, cid: str) -> bool:
    try:
        return READING in checklist.condition(cid).readings
    except KeyError:
        return False
