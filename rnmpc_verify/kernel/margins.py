"""A closed form's verdict settled from its exact margin terms, in outward-rounded arithmetic.

A term (``Condition.exact_margins``: a sympy constant, or ``theory.exact_terms.Margin``) holds
when its value is >= 0 (> 0 when strict); the condition holds when every term does and fails
when one does not. A term's sign is proved: a rational value exactly, any other constant by an
arb enclosure at rising precision (an eigenvalue ``CRootOf`` enclosed by sympy's exact real-root
isolation), an infimum over an interval by bisection (every piece's enclosure > 0, or one
piece's < 0). A value that is exactly 0 is proved so only where it reduces to the rational 0;
a sign that cannot be proved leaves the verdict unsettled. No float decides anything here.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import sympy as sp
from flint import arb, ctx, fmpq, fmpq_mat, fmpz_poly

from .arith import Undefined, enclose
from .expr import tree_of

__all__ = ["Term", "term_sign", "settle", "symmetric_eigen_balls", "PRECISIONS", "MAX_PIECES"]

#: working precisions (bits) of the enclosures, tried in turn.
PRECISIONS = (64, 256, 1024)
#: pieces of an interval bisected before an infimum's sign is given up.
MAX_PIECES = 4096


@dataclass(frozen=True)
class Term:
    """A margin term: the expression, strict or not, the interval of an infimum, a label."""

    value: Any
    strict: bool = False
    over: tuple[Any, Any, Any] | None = None
    label: str = ""

    @staticmethod
    def of(x: Any) -> Term:
        if isinstance(x, sp.Basic):
            return Term(x)
        return Term(x.value, bool(x.strict), x.over, str(x.label))


def _real_root_balls(fp: fmpz_poly) -> list[arb] | None:
    """The real roots of ``fp`` in increasing order, each repeated by its multiplicity, as arb
    balls at ``ctx.prec``: from arb's certified isolation (real roots come with an exact zero
    imaginary part); None unless every other root is provably off the real line and the real
    balls provably apart, so that the k-th ball is the k-th real root."""
    roots: list[tuple[Any, int]] = list(fp.complex_roots())  # type: ignore[arg-type]
    found = [(c.real, m) for c, m in roots if c.imag.is_zero()]
    found.sort(key=lambda cm: cm[0].mid())
    if not all(not c.imag.contains(0) for c, _ in roots if not c.imag.is_zero()):
        return None
    if not all(a < b for (a, _), (b, _) in zip(found, found[1:], strict=False)):
        return None
    return [c for c, m in found for _ in range(m)]


def _narrow(ball: arb, prec: int) -> bool:
    """As narrow as sympy's isolation at ``prec`` would give, 2^-(prec - 8) (relative past 1):
    arb isolates to about 53 bits whatever ``ctx.prec`` asks for some polynomials."""
    return bool(ball.rad() <= arb(2) ** (8 - prec) * max(arb(1), abs(ball.mid())))


@lru_cache(maxsize=1024)
def _root_ball(r: Any, prec: int) -> arb:
    """An arb ball around a real ``CRootOf`` (at ``ctx.prec = prec``, which every caller sets
    first): from arb's certified isolation of its integer polynomial (:func:`_real_root_balls`)
    where it applies and is narrow enough for ``prec``, else from sympy's exact isolating interval
    (as narrow as ``prec`` asks). Remembered: the isolation was most of a fix search's time, one
    eigenvalue isolated again for each of a thousand variants."""
    poly = r.poly
    if poly.domain == sp.ZZ:
        real_balls = _real_root_balls(fmpz_poly([int(c) for c in reversed(poly.all_coeffs())]))
        if real_balls is not None:
            if r.index >= len(real_balls):  # not a real root (a symmetric matrix has none)
                raise Undefined("an eigenvalue is not real")
            if _narrow(real_balls[r.index], prec):
                return real_balls[r.index]
    ivs = sp.Poly(poly.as_expr(), poly.gen).intervals(eps=sp.Rational(1, 2 ** (prec - 8)))
    real = [iv for iv, mult in ivs for _ in range(mult)]
    if r.index >= len(real):  # not a real root (a symmetric matrix has none)
        raise Undefined("an eigenvalue is not real")
    a, b = (fmpq(int(v.p), int(v.q)) for v in real[r.index])
    return arb(a).union(arb(b))


@lru_cache(maxsize=256)
def symmetric_eigen_balls(rows: tuple[tuple[Any, ...], ...], prec: int) -> tuple[arb, ...] | None:
    """The eigenvalues of the exact symmetric matrix ``rows`` (sympy rationals), smallest first,
    as arb balls at ``prec`` bits, from the exact characteristic polynomial (flint); None where
    the isolation does not certify them all real, ordered and narrow."""
    old = ctx.prec
    try:
        ctx.prec = prec
        n = len(rows)
        m = fmpq_mat(n, n, [fmpq(int(v.p), int(v.q)) for row in rows for v in row])
        balls = _real_root_balls(m.charpoly().numer())
        if balls is None or len(balls) != n or not all(_narrow(b, prec) for b in balls):
            return None
        return tuple(balls)
    finally:
        ctx.prec = old


def _tree(e: sp.Expr) -> tuple[tuple, dict[str, Any]]:
    roots = sorted(e.atoms(sp.CRootOf), key=sp.default_sort_key)
    names = {r: sp.Symbol(f"rootof{i}", real=True) for i, r in enumerate(roots)}
    return tree_of(e.xreplace(names), "margin"), {str(names[r]): r for r in roots}


def _const_sign(e: sp.Expr) -> int | None:
    if e.is_Rational:
        return (int(e.p) > 0) - (int(e.p) < 0)
    t, roots = _tree(e)
    for prec in PRECISIONS:
        ctx.prec = prec
        try:
            x = enclose(t, {n: _root_ball(r, prec) for n, r in roots.items()}, "ball")
        except Undefined:
            return None
        if x > 0 or x < 0:
            return 1 if x > 0 else -1
    return None


def _inf_sign(e: sp.Expr, over: tuple[Any, Any, Any]) -> int | None:
    """+1: e > 0 on the whole interval; -1: e < 0 at some point of it; None: not proved."""
    sym, lo_e, hi_e = over
    t, roots = _tree(e.xreplace({sym: sp.Symbol("over_var", real=True)}))
    for prec in PRECISIONS[:2]:
        ctx.prec = prec
        try:
            env = {n: _root_ball(r, prec) for n, r in roots.items()}
            lo, hi = (enclose(tree_of(b, "margin"), {}, "ball") for b in (lo_e, hi_e))
        except Undefined:
            return None
        pieces, todo = 0, [(lo, hi)]
        while todo and pieces < MAX_PIECES:
            a, b = todo.pop()
            pieces += 1
            try:
                x = enclose(t, {**env, "over_var": a.union(b)}, "ball")
            except Undefined:
                x = None
            if x is not None and x > 0:
                continue
            if x is not None and x < 0:  # the piece meets the interval (it holds an inner point)
                return -1
            m = arb(a.union(b).mid())
            todo += [(a, m), (m, b)]
        if not todo:
            return 1
    return None


def term_sign(term: Term) -> int | None:
    """The proved sign of a term's value (0: exactly 0), None when it is not proved."""
    old = ctx.prec
    try:
        e = sp.Integer(term.value) if isinstance(term.value, int) else term.value
        if term.over is not None and term.over[0] in e.free_symbols:
            return _inf_sign(e, term.over)
        return _const_sign(e)
    except (Undefined, ValueError, TypeError, ArithmeticError):  # outside the grammar or its limits
        return None
    finally:
        ctx.prec = old


def settle(terms: list[Any]) -> tuple[str | None, str]:
    """(the verdict the terms prove, "holds" / "fails", or None; what was proved)."""
    if not terms:
        return None, "no exact margin term"
    unsettled, zeros = [], 0
    for x in terms:
        term = Term.of(x)
        s = term_sign(term)
        name = term.label or "a margin term"
        if s is None:
            unsettled.append(name)
        elif s < 0 or (s == 0 and term.strict):
            return "fails", f"{name}: exact value {'= 0' if s == 0 else '< 0'}"
        zeros += s == 0
    if unsettled:
        return None, f"the sign of {unsettled[0]} could not be proved"
    how = f">= 0, {zeros} = 0 exactly" if zeros else "> 0"
    return "holds", f"every exact term {how} ({len(terms)} terms)"
