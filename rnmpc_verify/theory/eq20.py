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

from functools import cache

import sympy as sp

from .. import model
from .common import is_zero
from .lemma2 import E_SYM, stage_cost, terminal_cost

__all__ = [
    "K1",
    "K2",
    "THETA",
    "kappa",
    "next_error",
    "decrease_expr",
    "printed_expr",
    "identity_residual",
    "coefficients",
]

K1, K2 = sp.symbols("k1 k2", real=True)
THETA = model.X_SYM[2]
_XL = sp.symbols("x_l z_l theta_l", real=True)


def kappa() -> sp.Matrix:
    """kappa(x) = K (x - x_l), Eq. (19), in the error coordinates."""
    k = sp.Matrix([[K1, 0, 0], [0, 0, K2]])
    return k * sp.Matrix(E_SYM)


@cache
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
    return sp.expand(terminal_cost(p, next_error()) - terminal_cost(p, e) + stage_cost(q, r, e, kappa()))


def printed_expr(
    q: tuple[sp.Expr, sp.Expr, sp.Expr], r: tuple[sp.Expr, sp.Expr], dt: sp.Expr = model.DT_SYM
) -> sp.Expr:
    """Eq. (20) exactly as printed (q_i, r_i the diagonal weights)."""
    q1, q2, q3 = q
    r1, r2 = r
    ex, ez, eth = E_SYM
    half = sp.Rational(1, 2)
    return (
        (half * K1**2 * dt**2 + q1 + r1 * K1**2 + sp.cos(THETA) * dt * K1) * ex**2
        + (half * K2**2 * dt**2 + q3 + r2 * K2**2 + dt * K2) * eth**2
        - sp.sin(THETA) * K1 * dt * ex * ez
        + q2 * ez**2
    )


@cache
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
    names = {
        (2, 0, 0): "xx",
        (0, 2, 0): "zz",
        (0, 0, 2): "tt",
        (1, 1, 0): "xz",
        (1, 0, 1): "xt",
        (0, 1, 1): "zt",
    }
    out = {v: sp.Integer(0) for v in names.values()}
    for monom, coef in poly.terms():
        if monom not in names:
            raise ValueError(f"Delta is not a quadratic form in e: term {monom}")
        out[names[monom]] = sp.expand(coef)
    return out


# --------------------------------------------------------------------------- the condition

from dataclasses import dataclass  # noqa: E402
from typing import Any  # noqa: E402

from .condition import FIX_PARAMETERS, ForallCondition, ReadingContext  # noqa: E402
from .units import MarginUnit  # noqa: E402


@cache
def decrease_zz(reading: str) -> sp.Expr:
    """The e_z^2 coefficient of Delta (20) in the reading, with symbolic weights and gains."""
    from .lemma2 import weight_symbols

    q, r, p = weight_symbols()
    if reading == "literal":
        delta = printed_expr((q[0, 0], q[1, 1], q[2, 2]), (r[0, 0], r[1, 1]))
    else:
        delta = decrease_expr(q, r, p)
    return coefficients(delta)["zz"]


def _zz_is_q22(reading: str) -> bool:
    """Exactly: the e_z^2 coefficient of (20) is Q[1][1] whatever k1, k2, dt, P, R, theta."""
    q22 = sp.Symbol("q22", real=True)
    zz = decrease_zz(reading)
    return zz.free_symbols <= {q22} and is_zero(zz - q22)


_ZZ_REASON = (
    "the e_z^2 coefficient of (20) is Q[1][1] > 0 whatever k1, k2, dt, P, R, eps "
    "(e_z enters the nominal error update only additively), so Delta = Q[1][1] e^2 > 0 "
    "at x = x_l + (0, e, 0) for every e != 0 in Phi"
)


@dataclass(frozen=True)
class _Assumption3(ForallCondition):
    """(17) on Phi with the derived (structural) or printed (literal) Delta of (20), one problem
    per distinct leg pitch theta_l."""

    def problems(self, ctx: ReadingContext) -> list:
        from ..certify.problem import ForallProblem
        from .exact import matrix_exact, terminal_frame

        fr = terminal_frame(ctx)
        if fr is None:
            return []
        qm, rm, pm = (matrix_exact(m) for m in (ctx.design.mpc.Q, ctx.design.mpc.R, ctx.design.mpc.P))
        if ctx.reading == "literal":
            delta = printed_expr((qm[0, 0], qm[1, 1], qm[2, 2]), (rm[0, 0], rm[1, 1]))
        else:
            delta = decrease_expr(qm, rm, pm)
        delta = delta.subs(fr.gains)
        return [
            ForallProblem(
                name=f"{self.id}[{ctx.reading}, theta_l={sp.sstr(thl)}]",
                variables=fr.variables,
                box=fr.box,
                objective=sp.expand(delta.subs({THETA: thl + fr.variables[2]})),
                constraints=(fr.ball,),
                description="V(f(x,kappa)) - V(x) + L(x,kappa) <= 0 on Phi (Eq. 17)",
            )
            for thl in fr.legs
        ]

    def no_fix_reason(self, ctx: ReadingContext) -> str | None:
        return f"no value of this parameter can: {_ZZ_REASON}" if _zz_is_q22(ctx.reading) else None

    def no_design_can(self, ctx: ReadingContext) -> dict[str, Any] | None:
        if ctx.terminal.epsilon is None or not _zz_is_q22(ctx.reading):
            return None
        return {
            "scope": "claim",
            "premises": "eps > 0",
            "reason": f"{_ZZ_REASON}; Q is positive definite",
            "obligation": "proofs/test_proof_eq20_21.py::test_assumption3_fails_on_the_ball_phi_off_the_cone",
        }


CONDITION = _Assumption3(
    "assumption3.terminal_decrease",
    "Terminal decrease on Phi",
    "(17), (20)",
    "V(f(x,kappa(x))) - V(x) + L(x,kappa(x)) <= 0 for all x in Phi",
    depends_on=("eq21.terminal_gains",),
    fix_parameters=FIX_PARAMETERS,
    margin_unit=MarginUnit("1", "-max over Phi of V(f(x,kappa)) - V(x) + L(x,kappa) (a cost)"),
)
__all__ += ["CONDITION", "decrease_zz"]
