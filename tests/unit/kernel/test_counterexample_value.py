"""A refutation reports the violation its counterexample proves, never a float seen elsewhere."""

from __future__ import annotations

from fractions import Fraction

import sympy as sp

from rnmpc_verify.certify.falsify import falsify, proved_value
from rnmpc_verify.certify.problem import REFUTED, ForallProblem
from rnmpc_verify.kernel.arith import sign_at
from rnmpc_verify.kernel.claims import tree_of

X, Y = sp.symbols("x y", real=True)


def _value(problem: ForallProblem, point: dict[str, str]) -> tuple[Fraction | None, object]:
    names = [str(v) for v in problem.variables]
    _, exact, ball = sign_at(tree_of(problem.objective), names, [Fraction(point[n]) for n in names])
    return exact, ball


def test_max_found_is_the_counterexamples_value_rounded_down() -> None:
    """Property: max_found <= the exact value at the reported point (rational and irrational
    objectives, one with a pole on the box where floats at other samples blow up)."""
    cases = [
        ForallProblem("lin", (X, Y), ((sp.Integer(0), sp.Integer(1)),) * 2, X + Y - sp.Rational(1, 3)),
        ForallProblem("trig", (X,), ((sp.Integer(0), sp.Integer(3)),), sp.sin(X) + sp.sqrt(2) / 10),
        ForallProblem("pole", (X,), ((sp.Rational(3, 2), sp.Rational(17, 10)),), sp.tan(X) - 1),
    ]
    for p in cases:
        d = falsify(p, budget_s=0.5, local=False)
        assert d.status == REFUTED, p.name
        exact, ball = _value(p, d.evidence["point"])
        assert d.max_found == proved_value(d.evidence)
        if exact is not None:
            assert Fraction(d.max_found) <= exact < Fraction(d.max_found) + abs(exact) * Fraction(1, 2**50)
        else:
            assert d.max_found <= ball.lower()  # type: ignore[attr-defined]
            assert abs(d.max_found - float(ball.mid())) <= 1e-12 * abs(d.max_found)  # type: ignore[attr-defined]
