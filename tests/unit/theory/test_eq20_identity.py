"""Eq. (20): the terminal decrease derived from the model equals the paper's printed form."""

from __future__ import annotations

import sympy as sp

from rnmpc_verify.theory import eq20


def test_printed_form_is_the_derived_one_exactly() -> None:
    """Exact: derived V(f(x,kappa)) - V(x) + L(x,kappa) with P = I/2 minus (20) simplifies to 0."""
    assert eq20.identity_residual() == 0


def test_printed_form_needs_p_one_half() -> None:
    """The printed form bakes in P = I/2: with P = I the difference is not zero."""
    q = sp.symbols("q1 q2 q3", real=True)
    r = sp.symbols("r1 r2", real=True)
    diff = sp.simplify(sp.trigsimp(eq20.decrease_expr(sp.diag(*q), sp.diag(*r), sp.eye(3))
                                   - eq20.printed_expr(q, r)))
    assert diff != 0


def test_next_error_from_the_model() -> None:
    ex, ez, eth = eq20.E_SYM
    e = eq20.next_error()
    dt, th = sp.Symbol("Delta_t", positive=True), eq20.THETA
    assert sp.simplify(e[0] - ex * (1 + eq20.K1 * sp.cos(th) * dt)) == 0
    assert sp.simplify(e[1] - (ez - eq20.K1 * ex * sp.sin(th) * dt)) == 0
    assert sp.simplify(e[2] - eth * (1 + eq20.K2 * dt)) == 0


def test_ez_coefficient_is_q2_whatever_the_gains() -> None:
    """The e_z^2 coefficient of (20) is q2: Assumption 3 cannot hold on a ball (checklist fix)."""
    q, r, p = (sp.Matrix(3, 3, lambda i, j: sp.Symbol(f"{n}{min(i, j) + 1}{max(i, j) + 1}"))
               for n in ("q", "r", "p"))
    co = eq20.coefficients(eq20.decrease_expr(q, r[:2, :2], p))
    assert sp.simplify(co["zz"] - q[1, 1]) == 0
