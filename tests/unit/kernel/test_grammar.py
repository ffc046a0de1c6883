"""The kernel's grammar, limits and directed rounding on small known cases."""

from __future__ import annotations

from fractions import Fraction

import pytest
import sympy as sp
from flint import arb

from rnmpc_verify.kernel.arith import Undefined, enclose, float_down, float_up, sign_at
from rnmpc_verify.kernel.expr import GrammarError, LimitError, parse, parse_rational, to_sympy

x = sp.Symbol("x", real=True)


@pytest.mark.parametrize("e", [x ** 2 * sp.sin(x) - sp.Rational(3, 7), sp.sqrt(x ** 2 + 1) - sp.pi / 4,
                               sp.Max(x, sp.atan(x)) + sp.Abs(x) * sp.exp(-x), sp.Float(0.06) * x])
def test_srepr_round_trip(e: sp.Expr) -> None:
    assert to_sympy(parse(sp.srepr(e))) == e.xreplace({f: sp.Rational(f) for f in e.atoms(sp.Float)})


@pytest.mark.parametrize("text", [
    "__import__('os')", "Symbol('x', real=True).__class__", "(lambda: 1)()", "S('x')",
    "sin('x')", "Symbol('x', positive=True)", "Symbol('x')", "Dummy('x', real=True)",
    "Add(Integer(1))", "Integer(1) + Integer(2)", "Integer('1')", "Rational(1, 0)",
    "Pow(Symbol('x', real=True), Symbol('x', real=True))", "Float('1', precision=200)"])
def test_outside_the_grammar(text: str) -> None:
    with pytest.raises(GrammarError):
        parse(text)


@pytest.mark.parametrize("text", [
    "Pow(Integer(10), Integer(1000000000))", "Integer(" + "9" * 1000 + ")",
    "Float('1e1000000000', precision=53)", "sin(" * 100 + "pi" + ")" * 100, "Integer(1)" + " " * 300000])
def test_over_a_limit(text: str) -> None:
    with pytest.raises((LimitError, GrammarError)):
        parse(text)
    with pytest.raises(LimitError):
        parse_rational("1e1000000000", "point")


def test_directed_conversion_brackets_the_ball() -> None:
    b = arb(2).sqrt()
    lo, hi = float_down(b), float_up(b)
    assert Fraction(lo) <= Fraction(1.4142135623730950488) <= Fraction(hi) and lo < hi
    third = arb(1) / 3
    assert Fraction(float_up(third)) > Fraction(1, 3) > Fraction(float_down(third))


def test_pole_and_domain_are_undefined_not_bounded() -> None:
    t = parse(sp.srepr(sp.tan(x) ** 2 + 1))
    cell = arb("1.6") .union(arb("1.5"))
    for mode, env in (("ball", {"x": cell}), ("ep", {"x": (arb("1.5"), arb("1.6"))})):
        with pytest.raises(Undefined):
            enclose(t, env, mode)
    with pytest.raises(Undefined):
        enclose(parse(sp.srepr(sp.log(x))), {"x": arb(0).union(arb(1))}, "ball")
    assert sign_at(parse(sp.srepr(x ** 2 - 2)), ["x"], [Fraction(3, 2)])[0] == 1
