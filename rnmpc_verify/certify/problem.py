"""The one interface between conditions and certificate engines.

A for-all condition is stated as a :class:`ForallProblem`: the claim that
``objective(v) <= 0`` for every ``v`` in ``S = {v in box : g_j(v) <= 0 for all j}``.
Every engine (sampling, falsification, interval branch-and-bound, SOS) takes one and returns a
:class:`Decision`. Bounds are exact sympy numbers so that a re-check can be exact.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Final, Literal

import sympy as sp

__all__ = [
    "ForallProblem",
    "Decision",
    "CERTIFIED",
    "REFUTED",
    "UNDECIDED",
    "Status",
    "PAIR_AGREES",
    "bound_only",
]

#: a margin's pair [certified, found] agrees when the certified room is at least this share of
#: the room found (within 10 %); short of it the certified side is a bound only
PAIR_AGREES: Final = 0.9


def bound_only(certified: float, found: float | None) -> bool:
    """Whether a margin pair [certified, found] does not agree within 10 %: its certified side is a
    bound only (no found side: nothing to agree with, the margin is printed as ">= certified")."""
    return found is not None and certified < PAIR_AGREES * found


# Final so that mypy reads each as its Literal, the type of Decision.status
CERTIFIED: Final = "certified"
REFUTED: Final = "refuted"
UNDECIDED: Final = "inconclusive"
Status = Literal["certified", "refuted", "inconclusive"]


@dataclass(frozen=True)
class ForallProblem:
    """Claim: for all v in box with every constraint g_j(v) <= 0, objective(v) <= 0."""

    name: str
    variables: tuple[sp.Symbol, ...]
    box: tuple[tuple[sp.Expr, sp.Expr], ...]  # (lo, hi) per variable, exact (Rational, pi/4, ...)
    objective: sp.Expr
    constraints: tuple[sp.Expr, ...] = ()
    description: str = ""

    def __post_init__(self) -> None:
        if len(self.box) != len(self.variables):
            raise ValueError(
                f"{self.name}: box has {len(self.box)} intervals for {len(self.variables)} variables"
            )


@dataclass(frozen=True)
class Decision:
    """What an engine (or the chain of engines) concluded about a ForallProblem.

    ``evidence`` is JSON-ready and self-contained: ``{"kind": "certificate" | "counterexample" |
    "sampled", "method": ..., ...}``; a counterexample carries the point, the violated inequality
    and both sides' values. ``sup_bound`` is an upper bound on sup objective over S when the
    method proves one (certified: sup_bound <= 0), ``max_found`` the largest objective value seen.
    """

    status: Status
    method: str
    evidence: dict[str, Any]
    sup_bound: float | None = None
    max_found: float | None = None
    undecided_fraction: float = 1.0
    elapsed_s: float = 0.0
    notes: tuple[str, ...] = field(default_factory=tuple)
    #: the interval search's tree, kept in memory only (never in a document): each leaf's proved
    #: bound and the open cells, from which a search at a lower target continues
    #: (:func:`.interval.interval_decide`'s ``start``); None for every other engine
    tree: Any = field(default=None, compare=False, repr=False)
