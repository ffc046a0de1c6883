"""What every condition of the path-following formulation provides (``formulation =
"path_following"``), beside :class:`..theory.condition.Condition`.

Each condition is one object in the module that states it, as the paper's are in ``theory``:
:mod:`.conditions` (terminal ingredients, recursive feasibility, ISS, leg switch),
:mod:`.progress`, :mod:`.terrain` and :mod:`.sensing`; :mod:`.registered` lists them in the
order of the JSON contract. A for-all entry (:class:`PathFollowingCondition`) states its
problems from the design alone (so ``recheck`` rebuilds and binds them like the paper's) and
concludes from the decided problems in its own :meth:`PathFollowingCondition.judge`; a closed
form (:class:`ClosedFormCondition`) evaluates in its module. Nothing here dispatches on an id.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from ..design import Design
from ..theory.common import ReadingResult
from ..theory.condition import Condition, ForallCondition, ReadingContext, num

if TYPE_CHECKING:
    from ..certify.problem import ForallProblem

__all__ = [
    "PathFollowingCondition",
    "ClosedFormCondition",
    "FORMULATION",
    "STRUCTURAL",
    "PROBLEM_BUDGET_S",
    "SWITCH_BUDGET_S",
    "SWITCH_TIGHTEN_WORK",
]

#: the ``[formulation] kind`` whose designs these conditions apply to
FORMULATION = "path_following"
#: the readings of a condition that uses the formulation's own tightening, the structural bound
#: r_i = i gamma: the paper prints none for it, so the literal reading does not apply (the
#: tightening of :mod:`.conditions` still computes Remark 3's radii for comparison)
STRUCTURAL = ("structural",)
#: engine work budget per for-all problem [s at nominal rates, certify.work]: the leg-switch
#: claims settle in under 4000 cells (2 s) and decrease_sector's SOS needs the SDP share after
#: the interval's; a claim that cannot be decided costs the whole budget.
PROBLEM_BUDGET_S = 20.0
#: the leg-switch claims' budget, for a plan that enters T ~ D with little room (no step with
#: legswitch.ENTRY_ROOM): on the preset's lifted legs an entry at step 3 with 0.014 of sampled room
#: was not settled by 20 s of work and was by 80 s (measured; entering at step 4 it needs ~1 600 cells)
SWITCH_BUDGET_S = 100.0
#: cells the leg switch's margin tightening may spend in all (certify.interval.raise_room): the
#: least certified room over its claims raised towards the least room found, a level at a time.
#: On the repaired preset (109 claims, first proofs 753 000 cells, least room found 0.138) 0.1 of
#: it is certified after 26 000 cells, 0.25 after 72 000, 0.5 after 182 000; 0.75 is not reached
#: by the claim with the least room (pair 3->4, the rate at step 0) within the 90 000 leaves a
#: certificate may have (measured), so more work would buy nothing there
SWITCH_TIGHTEN_WORK = 200_000


@dataclass(frozen=True)
class PathFollowingCondition(ForallCondition):
    """A for-all entry: :meth:`problems` states its claims, :meth:`judge` concludes from the
    engines' decisions on them (``engines``: the aggregate evidence, one entry per problem)."""

    formulation: str = FORMULATION
    fix_parameters: tuple[str, ...] = ()  # repair (rnmpc-verify repair) is the fix
    #: engine time per problem [s]; the checklist gives at least this much (its per-condition
    #: budget is sized for the paper's few problems)
    problem_budget_s: float = PROBLEM_BUDGET_S
    #: the problems the margin is read from, by name or name prefix (tightened until the
    #: margin's pair agrees)
    tighten: tuple[str, ...] = ()

    def problems(self, ctx: ReadingContext) -> list[ForallProblem]:
        raise NotImplementedError(f"{self.id} states no problems")

    def judge(
        self, design: Design, reading: str, engines: dict[str, Any], margin: float | None
    ) -> ReadingResult:
        """The reading's result from the decided problems (the statement's own closed form)."""
        raise NotImplementedError(f"{self.id} has no conclusion")

    def conclude(
        self,
        ctx: ReadingContext,
        verdict: str,
        margin: float | None,
        evidence: dict[str, Any],
        counts: dict[str, int],
    ) -> ReadingResult:
        res = self.judge(ctx.design, ctx.reading, evidence, margin)
        res.values.update(counts)
        return res

    def margin_problems(self, names: Sequence[str]) -> tuple[str, ...]:
        # a prefix names a family (the leg switch's claims: one per pair and plan step)
        return tuple(n for n in names if any(n.startswith(t) for t in self.tighten))

    def summary(self, result: ReadingResult) -> str:
        v: dict[str, Any] = result.values
        if v.get("blocking"):
            return f"{result.verdict}: {v['blocking']}"
        kind = result.evidence.get("kind", "?")
        if result.verdict == "holds":
            # holds is proved from the certified claims; the aggregate's evidence kind ("sampled"
            # where a problem only searched for counterexamples stays open: terminal_ingredients'
            # decrease, implied by the certified sector claims) is not how it was proved
            how = "proved from certified claims"
            if kind == "closed_form":
                how = "closed form over certified claims"
            return f"holds: {how}, margin {num(result.margin)}"
        return f"{result.verdict}: {kind}, margin {num(result.margin)}"


@dataclass(frozen=True)
class ClosedFormCondition(Condition):
    """A closed-form entry, evaluated in its own module; no single-parameter fix applies (the
    repair changes the design as a whole)."""

    formulation: str = FORMULATION
    fix_parameters: tuple[str, ...] = ()
    #: the module's ``evaluate(design, reading)`` and ``exact_margins(design, reading)``
    decide: Callable[[Design, str], ReadingResult] | None = None
    margins: Callable[[Design, str], list[Any] | None] | None = None

    def evaluate(self, ctx: ReadingContext) -> ReadingResult:
        if self.decide is None:
            raise TypeError(f"{self.id}: a closed-form condition needs its module's evaluate (decide=)")
        return self.decide(ctx.design, ctx.reading)

    def exact_margins(self, ctx: ReadingContext) -> list[Any] | None:
        return None if self.margins is None else self.margins(ctx.design, ctx.reading)

    def fix_judge(self, ctx: ReadingContext) -> tuple[bool, float | None] | None:
        return None
