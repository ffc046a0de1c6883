"""What every condition of the paper provides, and the derived quantities it reads.

A :class:`Condition` is one result of the paper (its id, title, equation, dependencies and
readings) with its checks: :meth:`Condition.evaluate` for a closed form, or
:meth:`ForallCondition.problems` for the for-all statements it poses (exact sympy data, built
from the design alone, so that a re-check can rebuild them), the design keys a fix search may
vary, and a one-line :meth:`Condition.summary` of a result. Each theory module defines its
conditions near its end; :mod:`.registry` lists them in the order of the JSON contract.

:class:`ReadingContext` computes each derived quantity of a design in one reading once:
L_f (7), the radii of (8) and Remark 3, the cost constants of (15)-(16), the terms of (34) and
the terminal parameters eps, eps_f of (23). Conditions read them from it.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from contextvars import ContextVar
from dataclasses import dataclass, replace
from functools import cached_property, wraps
from typing import TYPE_CHECKING, Any, ClassVar, TypeVar

import sympy as sp

from ..design import Design
from ..settings import EULER_READINGS, FAILS, HOLDS, INCONCLUSIVE
from .common import ReadingResult, check_reading
from .monotone import Monotone
from .units import MarginUnit

if TYPE_CHECKING:
    from ..certify.problem import ForallProblem
    from .eq23 import TerminalParameters
    from .lemma1 import TighteningRadii
    from .lemma2 import CostConstants
    from .theorem2 import FeasibilityTerms

__all__ = [
    "ReadingContext",
    "Condition",
    "ForallCondition",
    "FIX_PARAMETERS",
    "num",
    "per_context",
    "settled",
    "found_room",
]

#: the design keys a single-parameter fix may vary (weights: scaled as a whole).
FIX_PARAMETERS = (
    "limits.heave_max",
    "mpc.dt",
    "mpc.horizon",
    "terminal.epsilon",
    "terminal.k1",
    "terminal.k2",
    "mpc.Q",
    "mpc.R",
    "mpc.P",
)


def found_room(evidence: dict[str, Any], names: set[str] | None = None) -> float | None:
    """-max ``max_found`` over the evidence's problems (those named in ``names``, default all):
    the room the engines saw (an upper bound on the true room); None when a problem has none."""
    found: list[float] = []
    for e in evidence.get("problems", []):
        if isinstance(e, dict) and (names is None or e.get("name") in names):
            x = e.get("max_found")
            if not isinstance(x, (int, float)) or isinstance(x, bool):
                return None
            found.append(float(x))
    return -max(found) if found else None


def num(v: Any) -> str:
    """A number for a one-line summary (4 significant digits; None as '-')."""
    if v is None:
        return "-"
    try:
        return f"{float(v):.4g}"
    except (TypeError, ValueError):
        return str(v)


_ACTIVE: ContextVar[ReadingContext | None] = ContextVar("rnmpc_verify_reading_context", default=None)
F = TypeVar("F", bound=Callable[..., Any])


def per_context(fn: F) -> F:
    """Memoise ``fn(design, reading)`` in the :class:`ReadingContext` that is computing, for
    that context's own Design object only; outside a context every call computes (no cache
    outlives its context)."""

    @wraps(fn)
    def wrapper(design: Design, reading: str, *args: Any, **kwargs: Any) -> Any:
        ctx = _ACTIVE.get()
        if ctx is None or args or kwargs or design is not ctx.design:
            return fn(design, reading, *args, **kwargs)
        key = (fn.__module__, fn.__qualname__, reading)
        if key not in ctx._memo:
            ctx._memo[key] = fn(design, reading)
        return ctx._memo[key]

    return wrapper  # type: ignore[return-value]  # wraps keeps fn's signature; F is fn's type


class ReadingContext:
    """A design in one reading, with its derived quantities computed once (on first use).

    While it computes (a property, :meth:`result`, :meth:`active`), the theory functions marked
    :func:`per_context` (radii, cost constants, the terms of (34), eps and eps_f) are computed
    once for its design, however often the closed forms call each other.
    """

    def __init__(self, design: Design, reading: str) -> None:
        self.design = design
        self.reading = check_reading(reading)
        self._results: dict[str, ReadingResult] = {}
        self._floats: dict[str, ReadingResult] = {}
        self._memo: dict[tuple[str, str, str], Any] = {}

    @contextmanager
    def active(self) -> Iterator[ReadingContext]:
        token = _ACTIVE.set(self)
        try:
            yield self
        finally:
            _ACTIVE.reset(token)

    @cached_property
    def lipschitz(self) -> float:
        """L_f of (7) in this reading."""
        from .property1 import lipschitz

        with self.active():
            return lipschitz(self.design, self.reading)

    @cached_property
    def radii(self) -> TighteningRadii:
        """The tightening radii of (8) / Remark 3."""
        from .lemma1 import tightening_radii

        with self.active():
            return tightening_radii(self.design, self.reading)

    @cached_property
    def cost(self) -> CostConstants:
        """c, L_c, L_v, lambda(P) of (15)-(16)."""
        from .lemma2 import cost_constants

        with self.active():
            return cost_constants(self.design, self.reading)

    @cached_property
    def feasibility(self) -> FeasibilityTerms:
        """The terms of (34)."""
        from .theorem2 import feasibility_terms

        with self.active():
            return feasibility_terms(self.design, self.reading)

    @cached_property
    def terminal(self) -> TerminalParameters:
        """eps, eps_f of (22)-(23): the design's, a choice, or the fallback."""
        from .eq23 import terminal_parameters

        with self.active():
            return terminal_parameters(self.design, self.reading)

    @property
    def gamma(self) -> float:
        """gamma = w_bar dt, Eq. (4)."""
        return self.design.gamma

    def terminal_json(self) -> dict[str, Any]:
        tp = self.terminal
        return {
            "epsilon": tp.epsilon,
            "epsilon_f": tp.epsilon_f,
            "admissible": tp.admissible,
            "reason": tp.reason,
            "interval": list(tp.interval) if tp.interval else None,
            "bounds": [b.to_json() for b in tp.bounds],
        }

    def float_result(self, cond: Condition) -> ReadingResult:
        """``cond.evaluate(self)`` as the floats decide it, once per context (the fix search
        bisects on it: its resolution, 1e-9 relative, is far coarser than a tie)."""
        if cond.id not in self._floats:
            with self.active():
                self._floats[cond.id] = cond.evaluate(self)
        return self._floats[cond.id]

    def result(self, cond: Condition) -> ReadingResult:
        """A closed form's result, once per context, its verdict settled from its exact margin
        terms (:func:`settled`); an exact margin is its own pair (certified and found alike)."""
        if cond.id not in self._results:
            res = self.float_result(cond)
            with self.active():
                res = settled(cond, self, res)
            if res.margin_found is None and res.margin is not None:
                res = replace(res, margin_found=res.margin)
            self._results[cond.id] = cond.with_unit(self, res)
        return self._results[cond.id]


#: what an exact margin's construction or settlement may raise on an extreme design (its
#: verdict is then inconclusive, with the reason).
_EXACT_ERRORS = (ArithmeticError, ValueError, TypeError, RecursionError, MemoryError)


def settled(cond: Condition, ctx: ReadingContext, res: ReadingResult) -> ReadingResult:
    """``res`` with a closed form's verdict as its exact margin terms prove it.

    A float margin can round a value of -2e-16 to 0.0 (a false "holds") or a tie to a
    negative float: a closed form's holds / fails is therefore what the terms
    (:meth:`Condition.exact_margins`) prove when the re-check kernel settles them in
    outward-rounded arithmetic (:func:`..kernel.margins.settle`), the very test ``recheck``
    applies. Where the floats and the terms agree, ``res`` is returned unchanged; where the
    terms prove the other verdict it is theirs; where they prove neither (no term derived, a
    sign not proved within the kernel's precisions) the verdict is inconclusive. Either way
    ``values["exact_verdict"]`` says why. An inconclusive result claims nothing and is kept.
    """
    from dataclasses import replace

    from ..kernel.margins import settle

    if res.verdict not in (HOLDS, FAILS) or res.evidence.get("kind") != "closed_form":
        return res
    try:
        terms = cond.exact_margins(ctx)
        proved, how = (None, "no exact margin is derived") if terms is None else settle(terms)
    except _EXACT_ERRORS as exc:
        proved, how = None, f"its exact margin could not be built ({type(exc).__name__})"
    if proved == res.verdict:
        return res
    if proved is None:
        note = f"inconclusive: the floats say {res.verdict}, but exactly {how}"
        return replace(res, verdict=INCONCLUSIVE, values={**res.values, "exact_verdict": note})
    note = f"{proved}: the floats say {res.verdict} (round-off at the boundary); exactly {how}"
    return replace(res, verdict=proved, values={**res.values, "exact_verdict": note})


@dataclass(frozen=True)
class Condition:
    """One result of the paper, decided in closed form (override :meth:`evaluate`).

    ``margin_unit`` is the unit of its margin and the quantity it is measured on (every
    registered condition declares one; :meth:`unit` may refine it per reading or result);
    ``fix_parameters`` are the design keys a single-parameter fix search may vary;
    :meth:`no_fix_reason` says why none can help where that is known exactly, and
    :meth:`no_design_can` flags a condition that no design of the paper's formulation satisfies.
    """

    id: str
    title: str
    equation: str
    statement: str
    depends_on: tuple[str, ...] = ()
    readings: tuple[str, ...] = EULER_READINGS  # the sampled reading where a condition declares it
    fix_parameters: tuple[str, ...] = FIX_PARAMETERS
    formulation: str = "paper"  # the [formulation] kind whose designs it applies to
    margin_unit: MarginUnit | None = None
    #: the keys it can only be lost as they grow, with the argument (:mod:`.monotone`): what a
    #: parameter box (rnmpc_verify.box) proves it from at the box's upper end
    monotone: tuple[Monotone, ...] = ()

    forall: ClassVar[bool] = False

    def monotone_in(self, key: str) -> Monotone | None:
        """Its :class:`.monotone.Monotone` declaration for ``key``, or None."""
        return next((m for m in self.monotone if m.key == key), None)

    def unit(self, ctx: ReadingContext, result: ReadingResult) -> MarginUnit | None:
        """The unit of ``result``'s margin in ``ctx``'s reading (default: the declared one)."""
        return self.margin_unit

    def with_unit(self, ctx: ReadingContext, result: ReadingResult) -> ReadingResult:
        """``result`` with its margin's unit, quantity and relative bound (the checklist and the
        re-check both reach every result through here)."""
        u = self.unit(ctx, result)
        if u is None:
            return result
        return replace(
            result,
            margin_unit=u.unit,
            margin_quantity=u.quantity,
            margin_relative_to=u.relative_to[0] if u.relative_to else None,
        )

    def evaluate(self, ctx: ReadingContext) -> ReadingResult:
        """The closed form in floats; callers read :meth:`ReadingContext.result`, whose verdict
        is settled exactly (:func:`settled`)."""
        raise NotImplementedError(f"{self.id} has no closed form")

    def fix_judge(self, ctx: ReadingContext) -> tuple[bool, float | None] | None:
        """(holds, margin) of the condition on ``ctx``'s design, for the fix search (in floats:
        the value it offers is then settled exactly); None when only the certificate engines
        can tell."""
        res = ctx.float_result(self)
        return res.verdict == HOLDS, res.margin

    def no_fix_reason(self, ctx: ReadingContext) -> str | None:
        """Why no value of any fix parameter can make it hold (an exact argument), or None."""
        return None

    def boundary(self, ctx: ReadingContext, param: str) -> tuple[list[sp.Expr], sp.Symbol] | None:
        """Margin expressions with every value exact except ``param``'s symbol (for an exact
        fix), or None."""
        return None

    def exact_margins(self, ctx: ReadingContext) -> list[Any] | None:
        """The verdict's inequalities as exact terms: sympy constants (holds needs >= 0) or
        :class:`.exact_terms.Margin` (strict, or an infimum over an interval); the condition
        holds when every term does. The re-check kernel proves each sign in arb; None: not
        derived, so the kernel leaves a holds/fails verdict unverified."""
        return None

    def no_design_can(self, ctx: ReadingContext) -> dict[str, Any] | None:
        """{"scope", "premises", "reason", "obligation"} when no design of the paper's
        formulation that meets ``premises`` satisfies it: ``scope`` "claim" (its own inequality
        cannot hold) or "conclusion" (the result's conclusion cannot, so one of the conditions it
        rests on fails wherever its own inequality holds)."""
        return None

    def summary(self, result: ReadingResult) -> str:
        """One line: why the verdict is what it is."""
        ev = result.evidence
        if "inequality" in ev and not isinstance(ev.get("lhs"), (dict, list)):
            return (
                f"{ev['inequality']}: {num(ev.get('lhs'))} vs {num(ev.get('rhs'))} "
                f"(margin {num(result.margin)})"
            )
        return f"{result.verdict}: {ev.get('kind', '?')}, margin {num(result.margin)}"


@dataclass(frozen=True)
class ForallCondition(Condition):
    """A condition stated as for-all problems over a set (decided by the certificate engines).

    ``engine_budget_s`` caps the engines' time per problem (a closed form may settle it in
    :meth:`conclude`); ``fix_parameters`` is empty unless :meth:`fix_judge` has an exact margin.
    """

    fix_parameters: tuple[str, ...] = ()
    engine_budget_s: float | None = None
    #: cells the margin's tightening may spend in all (certify.interval.raise_room: the least
    #: certified room over :meth:`margin_problems` raised level by level towards the least room
    #: found); 0: each of those certificates tightened once towards the largest value found
    #: (certify.interval.tighten)
    tighten_work: int = 0

    forall: ClassVar[bool] = True

    def problems(self, ctx: ReadingContext) -> list[ForallProblem]:
        raise NotImplementedError

    def values(self, ctx: ReadingContext) -> dict[str, Any]:
        tp = ctx.terminal
        return {"epsilon": tp.epsilon, "epsilon_f": tp.epsilon_f}

    def conclude(
        self,
        ctx: ReadingContext,
        verdict: str,
        margin: float | None,
        evidence: dict[str, Any],
        counts: dict[str, int],
    ) -> ReadingResult:
        """The reading's result from the engines' aggregate verdict (override to add a closed
        form that settles what the engines leave open)."""
        return ReadingResult(verdict, {**self.values(ctx), **counts}, margin, evidence)

    def settles(self, ctx: ReadingContext) -> ReadingResult | None:
        """A result whose verdict is *holds* proved without the engines (a closed form that the
        engines' answer cannot overturn), or None. The fix search's re-check of a variant, which
        reads only verdicts, takes it instead of deciding the problems."""
        return None

    def fails_on_refutation(self) -> bool:
        """Whether one refuted problem makes the condition fail whatever the others are: true of
        the aggregate's own conclusion (a refutation is exact); a condition that overrides
        :meth:`conclude` says so itself."""
        return type(self).conclude is ForallCondition.conclude

    def margin_problems(self, names: Sequence[str]) -> tuple[str, ...]:
        """Those of the condition's problem ``names`` whose certified bounds the margin is read
        from: their certificates are tightened towards the largest value found on them, so that
        the margin's pair [certified, found] agrees (certify.aggregate); () leaves every
        certificate as first proved."""
        return ()

    def decided(
        self,
        ctx: ReadingContext,
        verdict: str,
        margin: float | None,
        evidence: dict[str, Any],
        counts: dict[str, int],
    ) -> ReadingResult:
        """:meth:`conclude`, with the margin's pair completed where the conclusion left it open:
        an exact closed form's room is its own upper bound; a certified one's upper bound is the
        largest value the engines found, -max over the problems of ``max_found`` (the checklist
        and the re-check both call this, on the same evidence)."""
        res = self.conclude(ctx, verdict, margin, evidence, counts)
        if res.verdict != HOLDS or res.margin is None or res.margin_found is not None:
            return self.with_unit(ctx, res)
        if res.evidence.get("kind") == "closed_form":
            return self.with_unit(ctx, replace(res, margin_found=res.margin))
        return self.with_unit(ctx, replace(res, margin_found=found_room(res.evidence)))

    def fix_judge(self, ctx: ReadingContext) -> tuple[bool, float | None] | None:
        return None

    def summary(self, result: ReadingResult) -> str:
        v = result.values
        n, ref, cert = v.get("problems", 0), v.get("refuted", 0), v.get("certified", 0)
        if result.verdict == FAILS:
            return f"refuted: a counterexample violates {ref} of {n} statements"
        if result.verdict == HOLDS:
            return f"certified: all {n} statements proved on the whole set"
        if not n:
            return "no statement could be posed: " + str(result.evidence.get("note", ""))
        return f"undecided: {cert} of {n} statements certified, none refuted, within the budget"
