"""The checklist: every registered condition of the paper (:mod:`..theory.registry`) for a design,
in each reading, with its verdict, a one-line summary and, where it fails, what would make it hold.

Closed-form conditions evaluate on a :class:`~..theory.condition.ReadingContext`; every for-all
statement over a set is a :class:`ForallProblem` of its condition, decided only through
:func:`rnmpc_verify.certify.decide`, whose evidence is embedded verbatim. The fix search lives in
:mod:`.fixsearch`.
"""

from __future__ import annotations

from collections.abc import Callable, Collection
from dataclasses import replace
from typing import Any

from ..design import Design
from ..progress import Step
from ..settings import EULER_READINGS, FAILS, FIX_CHECK_BUDGET_S, HOLDS, INCONCLUSIVE, EvidenceKind
from ..theory import dependencies, registry
from ..theory.common import ReadingResult, check_reading
from ..theory.condition import Condition as ConditionSpec
from ..theory.condition import ForallCondition, ReadingContext
from ..theory.exact import exact_deg, legs_exact
from . import decide  # looked up at call time: tests substitute a deterministic decider
from .aggregate import decide_condition
from .problem import ForallProblem
from .results import Checklist, Condition

__all__ = [
    "run_checklist",
    "verdicts",
    "established",
    "Checklist",
    "Condition",
    "ConditionSpec",
    "forall_problems",
    "closed_form",
    "FORALL_IDS",
    "SPECS",
    "legs_exact",
    "exact_deg",
]

SPECS = registry.conditions()  # the built-in conditions (the registry may hold more)
FORALL_IDS = tuple(c.id for c in SPECS if c.forall)


def forall_problems(design: Design, reading: str) -> list[tuple[str, ForallProblem]]:
    """(condition id, problem) for every for-all condition of the registry in ``reading``."""
    ctx = ReadingContext(design, reading)
    return [
        (c.id, p)
        for c in registry.conditions(design.formulation.kind)
        if isinstance(c, ForallCondition) and reading in c.readings
        for p in c.problems(ctx)
    ]


def closed_form(design: Design, cid: str, reading: str) -> ReadingResult:
    """Evaluate one closed-form condition of the registry."""
    cond = registry.get(cid)
    if cond.forall:
        raise KeyError(f"{cid} is not a closed-form condition")
    return ReadingContext(design, reading).result(cond)  # its verdict settled exactly


Tell = Callable[[str], None]


def _evaluate(
    cond: ConditionSpec,
    ctx: ReadingContext,
    budget: float,
    seen: dict[Any, Any],
    tell: Tell,
    variant: bool = False,
    verdicts_only: bool = False,
) -> ReadingResult:
    if not isinstance(cond, ForallCondition):
        return ctx.result(cond)
    if variant:  # a fix's re-check reads the verdict only: a closed form that proves it is enough
        shortcut = cond.settles(ctx)
        if shortcut is not None:
            return shortcut
    probs = cond.problems(ctx)
    share = budget / max(len(probs), 1)
    if cond.engine_budget_s is not None:
        share = min(share, cond.engine_budget_s)
    # a condition of many problems may ask for a per-problem floor (path following's)
    share = max(share, getattr(cond, "problem_budget_s", 0.0))
    # where only the verdict is read, a refuted problem settles a condition that fails on one
    stop = verdicts_only and cond.fails_on_refutation()
    return decide_condition(
        cond, ctx, probs, share, seen, decide, tell, stop_at_refutation=stop, tighten=not verdicts_only
    )


def verdicts(
    design: Design,
    readings: tuple[str, ...],
    budget: float,
    seen: dict[Any, Any],
    tell: Tell,
    only: set[tuple[str, str]] | None = None,
    scope: set[str] | None = None,
    verdicts_only: bool = False,
) -> tuple[dict[str, dict[str, ReadingResult]], dict[str, ReadingContext]]:
    """Every registered condition (or the (id, reading) pairs in ``only``: a fix's variant, whose
    evaluation errors become inconclusive results; or the ids in ``scope``, as a check) on
    ``design``. ``verdicts_only`` (a variant whose results are read for their verdicts alone)
    stops a for-all condition at its first refuted problem."""
    kind = design.formulation.kind
    per: dict[str, dict[str, ReadingResult]] = {c.id: {} for c in registry.conditions(kind)}
    ctxs = {r: ReadingContext(design, r) for r in readings}
    # for a display: the for-all statements (condition, reading) are the long work, counted
    n_forall = sum(
        c.forall and r in c.readings and (scope is None or c.id in scope)
        for r in readings
        for c in registry.conditions(kind)
    )
    k = 0
    for r in readings:
        for cond in registry.conditions(kind):
            if scope is not None and cond.id not in scope:
                continue
            if r in cond.readings and (only is None or (cond.id, r) in only):
                if only is None:
                    if cond.forall:
                        tell(Step("conditions", k, n_forall, f"[{r}] {cond.id}", unit="for-all statements"))
                        k += 1
                    per[cond.id][r] = _evaluate(cond, ctxs[r], budget, seen, tell)
                    continue
                try:  # a fix's variant: a failure to evaluate leaves it unsettled, said so
                    per[cond.id][r] = _evaluate(
                        cond, ctxs[r], budget, seen, tell, variant=True, verdicts_only=verdicts_only
                    )
                except Exception as exc:  # noqa: BLE001
                    per[cond.id][r] = ReadingResult(
                        INCONCLUSIVE, {"error": repr(exc)}, None, {"kind": EvidenceKind.SAMPLED}
                    )
    return per, ctxs


def established(kind: str, per: dict[str, dict[str, ReadingResult]]) -> dict[str, dict[str, ReadingResult]]:
    """``per`` (own claims' results) with the dependency rule applied (:mod:`..theory.dependencies`):
    a proved claim over a premise that does not hold in the same reading is not established."""
    own = {(cid, r): res.verdict for cid, rs in per.items() for r, res in rs.items()}
    settled = dependencies.settle(registry.conditions(kind), own)
    return {
        cid: {
            r: replace(res, verdict=settled[cid, r][0], claim=res.verdict, rests_on=settled[cid, r][1])
            for r, res in rs.items()
        }
        for cid, rs in per.items()
    }


def run_checklist(
    design: Design,
    readings: tuple[str, ...] = EULER_READINGS,  # the sampled reading on request (READINGS)
    budget_s: float | None = None,
    fixes: bool = True,
    progress: Callable[[str], None] | None = None,
    conditions: Collection[str] | None = None,
    seen: dict[Any, Any] | None = None,
) -> Checklist:
    """Check every registered condition for ``design`` in each of ``readings``.

    ``budget_s`` is the time budget per for-all condition (split over its problems), default
    :data:`settings.DEFAULT_BUDGET_S`. ``fixes`` computes the "what would make it hold" answer
    for every failing condition (:mod:`.fixsearch`). ``progress(message)`` is called before each
    stage of the long work (each for-all problem and each fix search), for a display.
    ``conditions`` limits the checklist to those ids and every condition they rest on
    (:func:`..theory.dependencies.closure`); the others are left out of it. ``seen`` holds the
    decisions by statement (:func:`.aggregate.decide_once`): a caller checking several variants
    of one design passes one, so a problem no variant changes is decided once.
    """
    from ..settings import DEFAULT_BUDGET_S
    from .fixsearch import FixSearch

    tell: Tell = progress if progress is not None else (lambda message: None)
    readings = tuple(check_reading(r) for r in readings)
    if not readings:
        raise ValueError("run_checklist needs at least one reading")
    budget = DEFAULT_BUDGET_S if budget_s is None else budget_s
    if not (budget > 0):
        raise ValueError(f"budget_s must be > 0, got {budget_s!r}")
    if seen is None:
        seen = {}  # identical statements in both readings are decided once
    specs = registry.conditions(design.formulation.kind)
    scope = None if conditions is None else set(dependencies.closure(specs, conditions))
    per, ctxs = verdicts(design, readings, budget, seen, tell, scope=scope)
    if scope is not None:
        per = {cid: rs for cid, rs in per.items() if cid in scope}
    n_forall = sum(c.forall for c in specs if c.id in per for _ in per[c.id])
    tell(Step("conditions", n_forall, n_forall, "every condition decided", unit="for-all statements"))
    if fixes:

        def recheck(variant: Design, only: set[tuple[str, str]]) -> dict[str, dict[str, Any]]:
            return verdicts(variant, readings, FIX_CHECK_BUDGET_S, seen, lambda m: None, only)[0]

        def recheck_verdicts(variant: Design, only: set[tuple[str, str]]) -> dict[str, dict[str, Any]]:
            quiet = lambda m: None  # noqa: E731
            return verdicts(variant, readings, FIX_CHECK_BUDGET_S, seen, quiet, only, verdicts_only=True)[0]

        search = FixSearch(design, per, recheck, recheck_verdicts)
        todo = [
            (cond, r)
            for cond in specs
            if cond.id in per
            for r, res in per[cond.id].items()
            if res.verdict == FAILS or (not cond.forall and res.verdict != HOLDS)
        ]
        for i, (cond, r) in enumerate(todo):
            tell(Step("fixes", i, len(todo), f"[{r}] {cond.id}: what would make it hold", unit="failures"))
            res = per[cond.id][r]
            per[cond.id][r] = replace(res, fix=tuple(search.fixes(cond, ctxs[r])))
        tell(Step("fixes", len(todo), len(todo), "the most useful change", unit="failures"))
        advice = search.most_useful(per)
    else:
        advice = None
    per = established(design.formulation.kind, per)
    conds = []
    for cond in registry.conditions(design.formulation.kind):
        if cond.id not in per:
            continue
        flags = [cond.no_design_can(ctxs[r]) for r in per[cond.id]]
        held = any(res.verdict == HOLDS for res in per[cond.id].values())
        flag = flags[0] if flags and all(flags) and not held else None
        conds.append(Condition(cond, per[cond.id], flag))
    return Checklist(design, readings, tuple(conds), {r: ctxs[r].terminal_json() for r in readings}, advice)
