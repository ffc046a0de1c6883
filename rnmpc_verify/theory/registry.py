"""The conditions of the paper, in the order of the JSON contract (DESIGN.md's stable ids).

The checklist, the console, the report and the re-check iterate :func:`conditions`; nothing
outside the conditions themselves dispatches on an id. :func:`registered` adds a condition for
the duration of a ``with`` block (a second formulation, or a test's dummy condition).
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

from ..pathfollow import registered as pathfollow_registered
from . import (
    assumption2,
    eq20,
    eq21,
    eq23,
    eq33,
    lemma1,
    lemma2,
    property1,
    remark3,
    theorem1,
    theorem2,
    theorem3,
)
from .condition import Condition

__all__ = ["conditions", "get", "ids", "registered", "register", "unregister"]

_CONDITIONS: list[Condition] = [
    property1.CONDITION,
    lemma1.CONDITION,
    remark3.CONDITION,
    lemma2.CONDITION,
    eq21.CONDITION,
    eq20.CONDITION,  # assumption3.terminal_decrease
    theorem1.CONDITION,
    assumption2.REGION,
    assumption2.INPUT,
    eq23.CONDITION,
    eq33.CONDITION,
    theorem2.CONDITION,
    theorem3.CONDITION,
    *pathfollow_registered.CONDITIONS,
]


def conditions(formulation: str = "paper") -> tuple[Condition, ...]:
    """Every registered condition of a formulation (a design's ``formulation.kind``), in
    contract order (extra ones last)."""
    return tuple(c for c in _CONDITIONS if c.formulation == formulation)


def ids(formulation: str = "paper") -> tuple[str, ...]:
    return tuple(c.id for c in conditions(formulation))


def get(cid: str) -> Condition:
    for c in _CONDITIONS:
        if c.id == cid:
            return c
    raise KeyError(f"no condition {cid!r}; conditions are {', '.join(c.id for c in _CONDITIONS)}")


def register(cond: Condition) -> None:
    """Append ``cond`` (its id must be new, its dependencies registered, its margin's unit
    declared: every human output prints a margin with its unit)."""
    every = [c.id for c in _CONDITIONS]
    if cond.id in every:
        raise ValueError(f"condition {cond.id!r} is already registered")
    if cond.margin_unit is None:
        raise ValueError(
            f"condition {cond.id!r} declares no margin_unit: give it a "
            "theory.units.MarginUnit(unit, quantity) in its module"
        )
    missing = [d for d in cond.depends_on if d not in every]
    if missing:
        raise ValueError(f"{cond.id}: unknown dependencies {missing}")
    _CONDITIONS.append(cond)


def unregister(cid: str) -> None:
    _CONDITIONS.remove(get(cid))


@contextmanager
def registered(cond: Condition) -> Iterator[Condition]:
    """``with registered(c):`` the registry includes ``c``; afterwards it does not."""
    register(cond)
    try:
        yield cond
    finally:
        unregister(cond.id)
