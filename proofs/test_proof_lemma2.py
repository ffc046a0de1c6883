"""Lemma 2, Eqs. (15)-(16), the paper's proof as executable obligations.

Proof (seed-paper.txt, after Lemma 2): L(x, u) = (x - x_l)^T Q (x - x_l) + u^T R u, "obviously"
L(x_l, 0) = 0, and L >= lambda(Q) ||x - x_l||^2 = c ||x - x_l||^2. For (15), with x1, x2 in X and
the same u in U,
  L(x1, u) - L(x2, u) = (x1 - x_l)^T Q (x1 - x_l) - (x1 - x_l)^T Q (x2 - x_l)
                        + (x1 - x_l)^T Q (x2 - x_l) - (x2 - x_l)^T Q (x2 - x_l)
                      <= (||x1 - x_l|| + ||x2 - x_l||) lambda(Q) ||x1 - x2||,
and ||x_i - x_l|| <= mu ("the real ocean space is finite") gives L_c = 2 mu lambda(Q). (16)
"similarly": L_v = 2 eps lambda_P on Phi = {||x - x_l|| <= eps}.

Each step is checked below with lemma2's stage_cost / terminal_cost; the bars lost in the dump
are read as c = lambda_min(Q), L_c = 2 mu lambda_max(Q), L_v = 2 eps lambda_max(P) (DIGEST.md),
and the constants are shown tight. The input part of L cancels in (15) only because both sides
use the same u; the last (15) test shows that a change of input is not covered by L_c (the chain
after (36) pairs the same inputs, see test_proof_theorem3.py).
"""

from __future__ import annotations

import pytest
import sympy as sp

from rnmpc_verify import load_preset, model
from rnmpc_verify.theory import lemma2
from rnmpc_verify.theory.common import mu_workspace

E = sp.Matrix(lemma2.E_SYM)
U = sp.Matrix(model.U_SYM)
A = sp.Matrix(sp.symbols("a1:4", real=True))
B = sp.Matrix(sp.symbols("b1:4", real=True))
MU, EPS, T = sp.symbols("mu epsilon t", positive=True)


def preset_weights() -> tuple[sp.Matrix, sp.Matrix, sp.Matrix]:
    """Q, R, P of the preset as exact rationals of the decimals in the file (0.06 -> 3/50)."""
    return tuple(sp.Matrix(m.shape[0], m.shape[1], lambda i, j: sp.Rational(repr(float(m[i, j]))))
                 for m in load_preset().mpc.weights())


def lagrange_gap(a: sp.Matrix, b: sp.Matrix) -> sp.Expr:
    """||a||^2 ||b||^2 - (a.b)^2, to be compared with the sum of squares of Lagrange's identity."""
    return (a.T * a)[0] * (b.T * b)[0] - (a.T * b)[0] ** 2


def test_costs_vanish_at_the_target() -> None:
    """L(x_l, 0) = 0 and V(x_l) = 0: e = x - x_l = 0, u = 0, for any weights."""
    q, r, p = lemma2.weight_symbols()
    assert lemma2.stage_cost(q, r, sp.zeros(3, 1), sp.zeros(2, 1)) == 0
    assert lemma2.terminal_cost(p, sp.zeros(3, 1)) == 0


def test_lower_bound_splits_into_two_quadratic_forms() -> None:
    """L - c||e||^2 = e^T (Q - c I) e + u^T R u, for every symmetric Q and every c."""
    q, r, _ = lemma2.weight_symbols()
    c = sp.Symbol("c", positive=True)
    lhs = lemma2.stage_cost(q, r, E, U) - c * (E.T * E)[0]
    rhs = (E.T * (q - c * sp.eye(3)) * E)[0] + (U.T * r * U)[0]
    assert sp.expand(lhs - rhs) == 0


def test_lower_bound_holds_with_c_the_smallest_eigenvalue_and_R_dropped() -> None:
    """Diagonal Q = c I + diag(s), s >= 0, R = diag(r) > 0: L - c||e||^2 is a sum of
    non-negative terms (R's term among them, dropped by the bound); on the preset c = 3/50 and
    Q - c I = 0 (the bound is attained at u = 0), R > 0."""
    c = sp.Symbol("c", positive=True)
    s = sp.symbols("s1:4", nonnegative=True)
    rr = sp.symbols("r1:3", positive=True)
    q = sp.diag(*[c + si for si in s])
    gap = sp.expand(lemma2.stage_cost(q, sp.diag(*rr), E, U) - c * (E.T * E)[0])
    assert gap.is_nonnegative
    assert sp.expand((U.T * sp.diag(*rr) * U)[0]).is_nonnegative

    qp, rp, _ = preset_weights()
    c_exact = min(qp.eigenvals())
    assert c_exact == sp.Rational(3, 50)
    assert all(ev >= 0 for ev in (qp - c_exact * sp.eye(3)).eigenvals())
    assert all(ev > 0 for ev in rp.eigenvals())
    cc = lemma2.cost_constants(load_preset(), "literal")
    assert cc.c == pytest.approx(float(c_exact), rel=1e-15)


def test_15_difference_is_the_papers_split_and_has_no_input() -> None:
    """L(x1,u) - L(x2,u) = e1^T Q (e1 - e2) + (e1 - e2)^T Q e2 = (e1 + e2)^T Q (e1 - e2) for a
    symmetric Q (e_i = x_i - x_l); the input part u^T R u cancels because u is the same."""
    q, r, _ = lemma2.weight_symbols()
    diff = lemma2.stage_cost(q, r, A, U) - lemma2.stage_cost(q, r, B, U)
    paper = (A.T * q * (A - B))[0] + ((A - B).T * q * B)[0]
    assert sp.expand(diff - paper) == 0
    assert sp.expand(diff - ((A + B).T * q * (A - B))[0]) == 0
    assert not (set(model.U_SYM) & sp.expand(diff).free_symbols)


def test_15_cauchy_schwarz_step() -> None:
    """|a^T Q b| <= ||a|| lambda_max(Q) ||b||. On the preset Q = lambda I (3/50 I), so it is
    |a.b| <= ||a|| ||b||: Lagrange's identity writes the gap as a sum of squares."""
    qp, _, _ = preset_weights()
    lam = max(qp.eigenvals())
    assert qp == lam * sp.eye(3)
    squares = sum((A[i] * B[j] - A[j] * B[i]) ** 2 for i in range(3) for j in range(i + 1, 3))
    assert sp.expand(lagrange_gap(A, B) - squares) == 0


def test_15_constant_is_2_mu_lambda_max_Q_and_tight() -> None:
    """On ||e|| <= mu: |L(e1,u) - L(e2,u)| <= ||e1 + e2|| lambda_max ||e1 - e2|| <= 2 mu lambda_max
    ||e1 - e2||. Tight: e1 = mu v, e2 = (mu - t) v (v the top unit eigenvector) give the ratio
    lambda_max (2 mu - t) -> 2 mu lambda_max. lemma2's L_c is that constant with mu from the
    workspace (the paper leaves mu unknown)."""
    design = load_preset()
    qp, rp, _ = preset_weights()
    lam = max(qp.eigenvals())
    v = sp.Matrix([1, 0, 0])  # an eigenvector of lam for the preset's Q = lam I
    assert qp * v == lam * v
    e1, e2 = MU * v, (MU - T) * v
    ratio = (lemma2.stage_cost(qp, rp, e1, U) - lemma2.stage_cost(qp, rp, e2, U)) / T
    assert sp.simplify(ratio - lam * (2 * MU - T)) == 0
    assert sp.limit(ratio, T, 0) == 2 * MU * lam
    cc = lemma2.cost_constants(design, "literal")
    assert cc.lc_per_mu == pytest.approx(float(2 * lam), rel=1e-14)
    assert cc.mu == mu_workspace(design)
    assert cc.L_c == pytest.approx(float(2 * lam) * mu_workspace(design), rel=1e-14)


def test_15_is_in_x_only_a_change_of_input_is_not_covered() -> None:
    """(15) is uniform in u but not Lipschitz in u: x1 = x2 and u1 = (1, 0) != u2 = 0 give
    L(x, u1) - L(x, u2) = r1 = 1/10000 > 0 = L_c ||x1 - x2||. Nothing is lost where the paper
    uses (15) (same inputs), but the two terms of the chain after (36) with different inputs
    need (17) and the lower bound instead."""
    qp, rp, _ = preset_weights()
    diff = (lemma2.stage_cost(qp, rp, A, sp.Matrix([1, 0]))
            - lemma2.stage_cost(qp, rp, A, sp.zeros(2, 1)))
    assert diff == sp.Rational(1, 10000)
    assert diff > 0


def test_16_constant_is_2_eps_lambda_max_P_and_tight() -> None:
    """V(e1) - V(e2) = (e1 + e2)^T P (e1 - e2); on Phi, ||e1 + e2|| <= 2 eps, so L_v = 2 eps
    lambda_max(P), attained in the limit as for (15). Preset: P = I/2, L_v = eps."""
    _, _, p = lemma2.weight_symbols()
    diff = lemma2.terminal_cost(p, A) - lemma2.terminal_cost(p, B)
    assert sp.expand(diff - ((A + B).T * p * (A - B))[0]) == 0
    _, _, pp = preset_weights()
    lam = max(pp.eigenvals())
    assert pp == lam * sp.eye(3) and lam == sp.Rational(1, 2)
    v = sp.Matrix([0, 1, 0])
    ratio = (lemma2.terminal_cost(pp, EPS * v) - lemma2.terminal_cost(pp, (EPS - T) * v)) / T
    assert sp.limit(ratio, T, 0) == 2 * EPS * lam
    cc = lemma2.cost_constants(load_preset(), "literal")
    assert cc.lv_per_eps == pytest.approx(float(2 * lam), rel=1e-14)
