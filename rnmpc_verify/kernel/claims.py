"""Claim binding: what a design claims, rebuilt by the toolkit's theory, never read from a document.

:func:`rebuild` is the one adapter between the kernel and the code that states conditions: for
a validated design and a reading it lists every condition (in the order of the JSON contract)
with its rebuilt reading — the closed form's result, or each for-all problem as a
:class:`Claim` (variables, box, constraints, objective as kernel trees). The theory is sympy
only; nothing here imports a solver or a certificate engine. :func:`exact_margin` gives a closed
form's margin as exact terms, for :mod:`.margins` to settle in outward-rounded arithmetic.
"""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass, field
from typing import Any

import sympy as sp

from .expr import basic, parse, tree_of

__all__ = [
    "basic",
    "Claim",
    "RebuiltCondition",
    "rebuild",
    "rebuild_cached",
    "problem_json",
    "tree_of",
    "exact_margin",
    "CLAIM_TEXT",
]

CLAIM_TEXT = "objective <= 0 for every point of the box where every constraint is <= 0"


def problem_json(p: Any) -> dict[str, Any]:
    """A for-all problem exactly: symbols, box bounds and expressions as ``srepr`` strings
    (and as ``str``, for a reader)."""

    def form(text: Any) -> dict[str, Any]:
        return {
            "variables": [text(basic(v)) for v in p.variables],
            "box": [[text(basic(a)), text(basic(b))] for a, b in p.box],
            "objective": text(basic(p.objective)),
            "constraints": [text(basic(g)) for g in p.constraints],
        }

    from .printing import srepr, sstr  # sympy's texts, each shared subexpression printed once

    return {
        "name": p.name,
        "description": p.description,
        "claim": CLAIM_TEXT,
        **form(srepr),
        "readable": form(sstr),
    }


@dataclass
class Claim:
    """One rebuilt for-all problem: the sympy statement and its kernel trees."""

    problem: Any
    json: dict[str, Any]
    names: tuple[str, ...]
    box: tuple[tuple[tuple, tuple], ...]
    objective: tuple
    constraints: tuple[tuple, ...]
    _grads: Any = field(default=False, repr=False)

    @property
    def name(self) -> str:
        return self.problem.name

    @staticmethod
    def of(problem: Any, memo: dict | None = None) -> Claim:
        """The claim of ``problem``; ``memo`` shares the work between identical statements
        (the readings state many of the same problems under two names)."""
        key = (problem.variables, problem.box, problem.objective, problem.constraints)
        if memo is not None and key in memo:
            c = memo[key]
            j = dict(c.json, name=problem.name, description=problem.description)
            return Claim(problem, j, c.names, c.box, c.objective, c.constraints)
        c = Claim.stated(problem_json(problem), problem)
        if memo is not None:
            memo[key] = c
        return c

    @staticmethod
    def stated(j: dict[str, Any], problem: Any) -> Claim:
        """The claim of ``problem`` whose JSON is ``j``; a document's own statement (``problem``
        read from ``j`` by the grammar) where a proof is checked alone, bound to no condition."""
        return Claim(
            problem,
            j,
            tuple(str(v) for v in problem.variables),
            tuple((parse(a, "problem.box"), parse(b, "problem.box")) for a, b in j["box"]),
            parse(j["objective"], "problem.objective"),
            tuple(parse(g, "problem.constraints") for g in j["constraints"]),
        )

    def gradients(self) -> list[tuple[int, tuple]] | None:
        """(index, tree of d objective / d v) for each variable, None when one is outside the
        grammar (e.g. the derivative of Abs): then no monotonicity argument is accepted."""
        if self._grads is False:
            grads: list[tuple[int, tuple]] = []
            out: list[tuple[int, tuple]] | None = grads
            for i, v in enumerate(self.problem.variables):
                if not self.problem.objective.has(v):
                    continue
                try:
                    grads.append((i, tree_of(sp.diff(self.problem.objective, v))))
                except Exception:  # noqa: BLE001 - outside the grammar: no monotone test
                    out = None
                    break
            self._grads = out
        return self._grads


@dataclass(frozen=True)
class RebuiltCondition:
    """One registered condition in one reading, as the toolkit states it for the design."""

    id: str
    cond: Any  # theory.condition.Condition (the registry's)
    ctx: Any  # theory.condition.ReadingContext
    spec: dict[str, Any]  # title, equation, statement, depends_on
    closed: Any = None  # closed form: theory.common.ReadingResult
    claims: tuple[Claim, ...] = ()  # for-all: one Claim per problem


#: rebuilt claims of the last few designs, keyed by the sha256 of the design file, the reading,
#: the toolkit version and the registry's ids (a pure function of those; bounded).
_REBUILT: OrderedDict[tuple[Any, ...], list[RebuiltCondition]] = OrderedDict()
_REBUILT_MAX = 4


def rebuild_cached(
    design: Any, sha: str, reading: str, memo: dict | None = None, scope: frozenset[str] | None = None
) -> list[RebuiltCondition]:
    """:func:`rebuild`, remembered for the last few (design sha256, reading, scope) triples."""
    from .. import __version__
    from ..theory import registry

    key = (sha, reading, __version__, registry.ids(design.formulation.kind), scope)
    if key not in _REBUILT:
        _REBUILT[key] = rebuild(design, reading, memo, scope)
        while len(_REBUILT) > _REBUILT_MAX:
            _REBUILT.popitem(last=False)
    _REBUILT.move_to_end(key)
    return _REBUILT[key]


def rebuild(
    design: Any, reading: str, memo: dict | None = None, scope: frozenset[str] | None = None
) -> list[RebuiltCondition]:
    """Every registered condition of ``reading`` for ``design`` (or those in ``scope``), in the
    registry's order (a newly registered condition is bound with no edit here)."""
    from ..theory import registry
    from ..theory.condition import ForallCondition, ReadingContext

    ctx = ReadingContext(design, reading)
    out = []
    for cond in registry.conditions(design.formulation.kind):  # the design's formulation's
        if reading not in cond.readings or (scope is not None and cond.id not in scope):
            continue
        spec = {
            "title": cond.title,
            "equation": cond.equation,
            "statement": cond.statement,
            "depends_on": list(cond.depends_on),
        }
        if isinstance(cond, ForallCondition):  # the conditions whose ``forall`` is set
            claims = tuple(Claim.of(p, memo) for p in cond.problems(ctx))
            out.append(RebuiltCondition(cond.id, cond, ctx, spec, claims=claims))
        else:
            out.append(RebuiltCondition(cond.id, cond, ctx, spec, closed=ctx.result(cond)))
    return out


def exact_margin(rc: RebuiltCondition | None) -> list[Any] | None:
    """The condition's own exact margin terms (``Condition.exact_margins``: sympy constants or
    ``theory.exact_terms.Margin``), None where none is derived or nothing is rebuilt."""
    return None if rc is None else rc.cond.exact_margins(rc.ctx)
