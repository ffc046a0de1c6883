"""Eqs. (17), (19), (20): the local controller kappa and the terminal decrease expression.

Let e = (e_x, e_z, e_theta) = x - x_l (``lemma2.E_SYM``), theta the absolute pitch,
kappa(x) = K e with K = [[k1, 0, 0], [0, 0, k2]] (Eq. 19), e+ = f(x, kappa(x)) - x_l the nominal
next error, and Delta(x) = V(f(x, kappa(x))) - V(x) + L(x, kappa(x)) the left side of (17).

=====================  ===========================================  ==========================
paper                   meaning                                      code
=====================  ===========================================  ==========================
kappa (19)              local controller                             :func:`kappa`
x_{k+1} - x_l           nominal next error under kappa               :func:`next_error`
(20)                    Delta, derived from the model                :func:`decrease_expr`
(20) as printed         the paper's closed form                      :func:`printed_expr`
=====================  ===========================================  ==========================

The printed form holds for P = diag(1/2, 1/2, 1/2) and diagonal Q, R; :func:`identity_residual`
is the exact difference (zero for that P), so the claim is checked, not assumed.
"""

from __future__ import annotations

from functools import lru_cache

import sympy as sp

from .. import model
from .lemma2 import E_SYM, stage_cost, terminal_cost

__all__ = ["K1", "K2", "THETA", "kappa", "next_error", "decrease_expr", "printed_expr",
           "identity_residual", "coefficients"]

K1, K2 = sp.symbols("k1 k2", real=True)
THETA = model.X_SYM[2]
_XL = sp.symbols("x_l z_l theta_l", real=True)


def kappa() -> sp.Matrix:
    """kappa(x) = K (x - x_l), Eq. (19), in the error coordinates."""
    k = sp.Matrix([[K1, 0, 0], [0, 0, K2]])
    return k * sp.Matrix(E_SYM)


@lru_cache(maxsize=None)
def next_error() -> sp.Matrix:
    """e+ = f(x, kappa(x)) - x_l in terms of (e, theta), from the model's nominal map (5)."""
    xs, zs, th = model.X_SYM
    f = model.nominal_map()
    ex, ez, eth = E_SYM
    # state in terms of the error: x = x_l + e_x, z = z_l + e_z; theta stays absolute.
    u_law = kappa()
    f = f.subs({model.U_SYM[0]: u_law[0], model.U_SYM[1]: u_law[1]})
    f = f.subs({xs: _XL[0] + ex, zs: _XL[1] + ez}, simultaneous=True)
    e_next = f - sp.Matrix(_XL)
    # theta_l = theta - e_theta
    return sp.expand(e_next.subs(_XL[2], th - eth))


def decrease_expr(q: sp.Matrix, r: sp.Matrix, p: sp.Matrix) -> sp.Expr:
    """Delta = V(e+) - V(e) + L(e, kappa), derived (Eq. 17's left side)."""
    e = sp.Matrix(E_SYM)
    return sp.expand(terminal_cost(p, next_error()) - terminal_cost(p, e)
                     + stage_cost(q, r, e, kappa()))


def printed_expr(q: tuple[sp.Expr, sp.Expr, sp.Expr], r: tuple[sp.Expr, sp.Expr],
                 dt: sp.Expr = model.DT_SYM) -> sp.Expr:
    """Eq. (20) exactly as printed (q_i, r_i the diagonal weights)."""
    q1, q2, q3 = q
    r1, r2 = r
    ex, ez, eth = E_SYM
    half = sp.Rational(1, 2)
    return ((half * K1**2 * dt**2 + q1 + r1 * K1**2 + sp.cos(THETA) * dt * K1) * ex**2
            + (half * K2**2 * dt**2 + q3 + r2 * K2**2 + dt * K2) * eth**2
            - sp.sin(THETA) * K1 * dt * ex * ez + q2 * ez**2)


@lru_cache(maxsize=None)
def identity_residual() -> sp.Expr:
    """derived(P = I/2, Q, R diagonal) - printed, simplified; zero iff (20) is right."""
    qd = sp.symbols("q1 q2 q3", real=True)
    rd = sp.symbols("r1 r2", real=True)
    derived = decrease_expr(sp.diag(*qd), sp.diag(*rd), sp.eye(3) / 2)
    return sp.simplify(sp.trigsimp(sp.expand(derived - printed_expr(qd, rd))))


def coefficients(delta: sp.Expr) -> dict[str, sp.Expr]:
    """Coefficients of e_x^2, e_z^2, e_theta^2 and the cross terms of Delta (a quadratic form)."""
    ex, ez, eth = E_SYM
    poly = sp.Poly(delta, ex, ez, eth)
    names = {(2, 0, 0): "xx", (0, 2, 0): "zz", (0, 0, 2): "tt", (1, 1, 0): "xz",
             (1, 0, 1): "xt", (0, 1, 1): "zt"}
    out = {v: sp.Integer(0) for v in names.values()}
    for monom, coef in poly.terms():
        if monom not in names:
            raise ValueError(f"Delta is not a quadratic form in e: term {monom}")
        out[names[monom]] = sp.expand(coef)
    return out
