"""Formulas for display: a safe parser of sympy text, decimals, simplification, MathML."""

from __future__ import annotations

import sympy as sp

from rnmpc_verify.report.formulas import (
    decimal_text,
    inequality_parts,
    mathml,
    parse,
    safe_mathml,
    simplified,
)


def test_parse_builds_the_expression() -> None:
    e = parse("-4399*e_theta**2/10000 - e_x**2*cos(e_theta) + e_x*e_z*sin(e_theta) + 3*e_z**2/50")
    x, z, t = (sp.Symbol(n, real=True) for n in ("e_x", "e_z", "e_theta"))
    assert (
        sp.simplify(
            e
            - (
                -sp.Rational(4399, 10000) * t**2
                - x**2 * sp.cos(t)
                + x * z * sp.sin(t)
                + sp.Rational(3, 50) * z**2
            )
        )
        == 0
    )


def test_parse_refuses_anything_but_arithmetic() -> None:
    for text in (
        '__import__("os").system("true")',
        "(1).__class__",
        "open('f')",
        "lambda: 1",
        "x if y else z",
        "[1, 2]",
        "a.b",
        "f(x=1)",
        "1" * 5000,
    ):
        assert parse(text) is None, text


def test_simplified_in_decimals() -> None:
    e = parse("e_x**2*sin(e_theta)**2/2 + e_x**2*cos(e_theta)**2/2 - 4399*e_theta**2/10000")
    assert sp.sstr(simplified(e)) == "-0.4399*e_theta**2 + 0.5*e_x**2"


def test_decimal_text() -> None:
    assert decimal_text("-8575860843164467/140737488355328 + pi/6") == "-60.41"
    assert decimal_text("|theta| <= pi/4 on Phi") == "|theta| <= pi/4 on Phi"  # not one number
    assert (
        decimal_text("r = 39462558133348917753480739575025/5192296858534827628530496329220096")
        == "r = 0.0076"
    )


def test_inequality_parts() -> None:
    lhs, op, rhs = inequality_parts("3*e_z**2/50 - 1/2 <= 0")
    assert op == "<=" and rhs == 0 and lhs.free_symbols == {sp.Symbol("e_z", real=True)}
    assert inequality_parts("not a formula <= at all") is None


def test_mathml_is_presentation_and_safe() -> None:
    t = sp.Symbol("e_theta", real=True)
    m = mathml(sp.Le(t**2 / 3 + sp.cos(t), 0, evaluate=False))
    assert m.startswith("<math") and "<mfrac>" in m and "&#x2264;" in m
    assert safe_mathml(m) == m
    assert safe_mathml(mathml(sp.Matrix([[t, 1], [2, 3]]))) != ""
    for bad in (
        "<math><script>alert(1)</script></math>",
        '<math><mi onclick="x">a</mi></math>',
        "<math><mi>a</mi><img src=x onerror=alert(1)></math>",
        "<b>x</b>",
        "a < b",
    ):
        assert safe_mathml(bad) == "", bad
