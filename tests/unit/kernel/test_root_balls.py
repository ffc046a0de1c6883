"""The eigenvalue balls of the exact margins (``kernel.margins._root_ball``): arb's certified root
isolation where it applies, sympy's exact isolating interval otherwise. Both must hold the root
that sympy's ``CRootOf`` index names (real roots in increasing order, repeated roots counted)."""

from __future__ import annotations

import pytest
import sympy as sp
from flint import arb, ctx
from hypothesis import given
from hypothesis import strategies as st

from rnmpc_verify.kernel import margins
from rnmpc_verify.kernel.arith import Undefined

X = sp.Symbol("x")


def _ball(r: sp.CRootOf, prec: int) -> arb:
    old = ctx.prec
    try:
        ctx.prec = prec
        margins._root_ball.cache_clear()
        return margins._root_ball(r, prec)
    finally:
        ctx.prec = old


def _holds(ball: arb, r: sp.CRootOf) -> bool:
    """The ball meets sympy's own 80-digit value of the root (its rounding included), and is
    narrow."""
    old = ctx.prec
    try:
        ctx.prec = 320
        v = arb(str(sp.N(r, 80))) + arb(0, arb(10) ** -70)
        return bool(ball.overlaps(v)) and float(ball.rad()) < 2.0**-40 * (1 + abs(float(v.mid())))
    finally:
        ctx.prec = old


def _sympy_ball(r: sp.CRootOf, prec: int) -> arb:
    """The fallback route alone: the same root of the polynomial over QQ (no fmpz_poly)."""

    class _R:
        index = r.index
        poly = sp.PurePoly(r.poly.as_expr(), r.poly.gen, domain="QQ")

    old = ctx.prec
    try:
        ctx.prec = prec
        return margins._root_ball.__wrapped__(_R, prec)
    finally:
        ctx.prec = old


@pytest.mark.parametrize("prec", [64, 256])
@pytest.mark.parametrize(
    "poly",
    [
        (X - 1) * (X - 2) * (X - 3),
        (X - 1) ** 2 * (X - 3) * (X**2 + 1),  # a double root and a complex pair
        X**3 - X - 1,  # one real root, two complex
        48510000 * X**3 - 6051261165390 * X**2 + 7700480565610159 * X - 23810283099950755,
        (X - sp.Rational(1, 3)) * (X - sp.Rational(1, 3) - sp.Rational(1, 10**30)) * (X + 5),  # close pair
    ],
)
def test_every_real_root_by_index(poly, prec):
    """Each real root's ball (both routes) holds the root its index names, the repeated and the
    nearly equal ones included; an index past the real roots is not real (Undefined)."""
    p = sp.Poly(poly, X)
    n_real = len(p.real_roots())
    for k in range(p.degree()):
        r = sp.CRootOf(poly, k)
        if not isinstance(r, sp.CRootOf):  # sympy gave a rational: no ball needed
            continue
        if k >= n_real:
            with pytest.raises(Undefined):
                _ball(r, prec)
            with pytest.raises(Undefined):
                _sympy_ball(r, prec)
            continue
        assert _holds(_ball(r, prec), r), (poly, k)
        assert _holds(_sympy_ball(r, prec), r), (poly, k)


@given(
    st.lists(st.integers(-10**6, 10**6), min_size=6, max_size=6),
    st.integers(0, 2),
)
def test_an_eigenvalue_of_a_symmetric_matrix(entries, k):
    """The eigenvalues of random exact symmetric 3x3 matrices (the weights' charpolys): the ball
    holds the k-th smallest, as sympy's CRootOf index names it."""
    a, b, c, d, e, f = (sp.Rational(v, 1000) for v in entries)
    m = sp.Matrix([[a, b, c], [b, d, e], [c, e, f]])
    r = sp.CRootOf(m.charpoly(X).as_expr(), k)
    if isinstance(r, sp.CRootOf):
        assert _holds(_ball(r, 64), r)


@pytest.mark.parametrize("prec", [64, 256, 1024])
@pytest.mark.parametrize(
    "poly",
    [
        (X - 1) * (X - 2) * (X - 3),
        X**3 - X - 1,  # complex roots of imaginary part about 0.56
        (X**3 - X - 1) * (X**2 + 1),  # and a complex pair at exactly +-i
        (X**2 - 2) ** 2 * (X - 5),  # a double irrational root
        48510000 * X**3 - 6051261165390 * X**2 + 7700480565610159 * X - 23810283099950755,
    ],
)
def test_the_ball_comes_from_arb_and_is_as_narrow_as_asked(poly, prec, monkeypatch):
    """Where arb's isolation certifies the real roots (these polynomials), the ball is arb's,
    without sympy's isolation (the fix search's speed rests on it), and as narrow as ``prec``
    asks, 2^-(prec - 8) relative past 1 (a wider ball would prove fewer signs)."""

    def no_sympy(*a, **k):
        raise AssertionError("sympy's isolation was used")

    monkeypatch.setattr(sp.Poly, "intervals", no_sympy)
    p = sp.Poly(poly, X)
    for k in range(len(p.real_roots())):
        r = sp.CRootOf(poly, k)
        if not isinstance(r, sp.CRootOf):
            continue
        ball = _ball(r, prec)
        assert _holds(ball, r)
        old = ctx.prec
        try:
            ctx.prec = prec + 64
            assert ball.rad() <= arb(2) ** (8 - prec) * max(arb(1), abs(ball.mid())), (poly, k, prec)
        finally:
            ctx.prec = old
