"""Dependencies decide verdicts: a condition holds only when its own claim is proved and every
condition it depends on holds in the same reading.

A theorem of the paper (or of the path-following formulation) is proved *from* the conditions in
its ``depends_on``: Theorem 2's recursive feasibility uses Lemma 1's radii, the terminal level of
(23), ...; a path-following ISS bound uses recursive feasibility. When such a premise fails or is
undecided, the dependent claim may still be certified as stated, but the result it stands for is
not: its verdict is ``not established``, with the premises that do not hold (``rests_on``), and
its own claim's verdict kept beside it. A failed or undecided own claim keeps its verdict.

The checklist applies :func:`settle` to the results it computed, and the re-check kernel to the
verdicts it rebuilt, so that a document claiming ``holds`` over a failing premise is rejected.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import Protocol

from ..settings import HOLDS, NOT_ESTABLISHED

__all__ = ["settle", "closure", "NOT_CHECKED"]

#: the verdict of a premise that was not checked in a reading (not requested, or not one of
#: its readings): a dependent cannot rest on it.
NOT_CHECKED = "not checked"


class _Spec(Protocol):
    @property
    def id(self) -> str: ...

    @property
    def depends_on(self) -> tuple[str, ...]: ...


def settle(
    specs: Iterable[_Spec], own: Mapping[tuple[str, str], str]
) -> dict[tuple[str, str], tuple[str, tuple[dict[str, str], ...]]]:
    """For every (condition id, reading) in ``own`` (the own claims' verdicts): the verdict with
    its dependencies applied, and the premises of ``depends_on`` that do not hold in that reading
    (each {"condition", "verdict"}, the premise's own verdict after its dependencies).

    ``specs`` gives each condition's ``depends_on``; they are settled premises first, whatever
    their order (a dependency cycle is an error: no condition can rest on itself)."""
    deps = {s.id: tuple(s.depends_on) for s in specs}
    out: dict[tuple[str, str], tuple[str, tuple[dict[str, str], ...]]] = {}
    busy: set[tuple[str, str]] = set()

    def final(key: tuple[str, str]) -> str:
        if key not in own:
            return NOT_CHECKED
        if key not in out:
            if key in busy:
                raise ValueError(f"{key[0]}: its dependencies form a cycle")
            busy.add(key)
            cid, reading = key
            missing = tuple(
                {"condition": d, "verdict": v}
                for d in deps.get(cid, ())
                if (v := final((d, reading))) != HOLDS
            )
            verdict = own[key]
            out[key] = (NOT_ESTABLISHED if verdict == HOLDS and missing else verdict, missing)
            busy.discard(key)
        return out[key][0]

    for key in own:
        final(key)
    return out


def closure(specs: Iterable[_Spec], ids: Iterable[str]) -> tuple[str, ...]:
    """``ids`` with every condition they rest on, transitively, in the order of ``specs`` (what a
    verdict of ``ids`` needs decided: :func:`settle` settles a premise first)."""
    specs = tuple(specs)
    deps = {s.id: tuple(s.depends_on) for s in specs}
    todo, need = list(ids), set()
    while todo:
        cid = todo.pop()
        if cid not in need:
            need.add(cid)
            todo += deps.get(cid, ())
    return tuple(s.id for s in specs if s.id in need)
