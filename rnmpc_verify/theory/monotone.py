"""A condition that can only be lost as a design key grows, and the certified rates that say so.

A parameter box (``rnmpc-verify check --box KEY=LO:HI``, :mod:`rnmpc_verify.box`) proves a
condition for every value of ``KEY`` in [LO, HI] from a check at the box's upper end when the
condition declares a :class:`Monotone` for ``KEY``: its statement reads the key only through the
quantities ``rates`` returns (exact sympy expressions in the key's symbol, every other file value
exact), and it is *implied* by the same statement with every one of those quantities larger (the
``argument``, a proof in words, stated where the condition is). :func:`certify_rates` proves,
in outward-rounded arithmetic (the re-check kernel's :func:`..kernel.margins.term_sign`), that
each quantity's derivative in the key is >= 0 over the box: so on the box a value a <= b has
every quantity at a at most its value at b, and the statement at b implies the statement at a.
Holds at b then holds on [LO, b]; a refuted claim at a (an exact counterexample) is refuted on
[a, HI] (the contrapositive).

``applies`` says where the argument does not cover a design (e.g. a terminal set synthesised
from the key by an SDP moves with it), ``fixed`` what the box holds at the values of its upper
end (the leg switch's switching points, which a sampled search picks per design).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import sympy as sp

if TYPE_CHECKING:
    from ..design import Design

__all__ = ["Monotone", "Rate", "certify_rates", "KEY_SYMBOLS", "key_symbol"]


@dataclass(frozen=True)
class Rate:
    """One quantity the statement reads the key through: ``name`` and its exact expression."""

    name: str
    expr: sp.Expr


@dataclass(frozen=True)
class Monotone:
    """The condition can only be lost as ``key`` grows (the module docstring)."""

    key: str
    argument: str
    rates: Callable[[Design, sp.Symbol], tuple[Rate, ...]]
    #: why the argument does not cover ``design`` (None: it does)
    applies: Callable[[Design], str | None] = lambda design: None
    #: what the box holds at its upper end's values, in words ("" where nothing is)
    fixed: str = ""


def key_symbol(key: str) -> sp.Symbol:
    """The symbol a key's rates are written in (the theory's own symbol where it has one)."""
    return KEY_SYMBOLS[key]


def _symbols() -> dict[str, sp.Symbol]:
    from .common import W_MAX

    return {"limits.heave_max": W_MAX}


KEY_SYMBOLS: dict[str, sp.Symbol] = _symbols()


def certify_rates(
    mono: Monotone, design: Design, lo: sp.Rational, hi: sp.Rational
) -> tuple[bool, tuple[str, ...]]:
    """(every rate's derivative proved >= 0 on [lo, hi], one line per rate saying how)."""
    from ..kernel.margins import Term, term_sign

    sym = key_symbol(mono.key)
    lines: list[str] = []
    ok = True
    for rate in mono.rates(design, sym):
        d = sp.diff(rate.expr, sym)
        if d.free_symbols - {sym}:
            ok = False
            lines.append(f"{rate.name}: d/d{sym} = {sp.sstr(d)} reads other symbols: not proved")
            continue
        s = term_sign(Term(d, over=(sym, lo, hi)) if sym in d.free_symbols else Term(d))
        good = s is not None and s >= 0
        ok = ok and good
        lines.append(
            f"{rate.name} = {sp.sstr(rate.expr)}: d/d{sym} = {sp.sstr(d)} "
            + (">= 0 on the box (arb)" if good else "not proved >= 0 on the box")
        )
    return ok, tuple(lines)
