"""Theorem 2, Eq. (34), on the preset: no eps admissible for Assumption 2 satisfies (34).

With eps_f at its lowest value (lambda_P - c) eps^2 (Theorem 1) and L_v = 2 eps lambda_P
(Lemma 2), the right side of (34) is c eps / (2 lambda_P g), increasing in eps; kappa(Phi) in U
forces eps <= q_bar / |k2|. The obligation: c q_bar / (2 lambda_P g) < gamma, exactly, with
g = L_f^{N-1} = 21^4 (literal) and g = 1 (structural).
"""

from __future__ import annotations

import sympy as sp

c, lam_p, gamma = sp.Rational(6, 100), sp.Rational(1, 2), sp.Integer(2)
q_bar = 5 * sp.pi / 180  # k2 = -1


def rhs_max(g: sp.Expr) -> sp.Expr:
    eps = sp.Symbol("epsilon", positive=True)
    eps_f = (lam_p - c) * eps**2
    rhs = (lam_p * eps**2 - eps_f) / (2 * eps * lam_p * g)
    assert sp.simplify(sp.diff(rhs, eps)) > 0  # increasing: the largest eps is the best
    return rhs.subs(eps, q_bar)


def test_literal_reading_is_infeasible() -> None:
    assert sp.N(rhs_max(sp.Integer(21) ** 4) - gamma, 30) < 0


def test_structural_reading_is_infeasible_too() -> None:
    assert sp.N(rhs_max(sp.Integer(1)) - gamma, 30) < 0
