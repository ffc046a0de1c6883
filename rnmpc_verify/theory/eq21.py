"""Eq. (21): the gain conditions on k1, k2 that make (20) non-positive on the terminal set.

Let a_xx(theta), a_zz, a_tt, a_xz(theta) denote the coefficients of e_x^2, e_z^2, e_theta^2 and
e_x e_z in Delta = V(f(x,kappa)) - V(x) + L(x,kappa) (:mod:`.eq20`), theta_T the pitch bound of
(22) (``terminal.pitch_max``).

===================================================  ==========================  ==============
paper                                                 meaning                     code
===================================================  ==========================  ==============
1/2 k1^2 dt^2 + q1 + r1 k1^2 + cos(theta) dt k1 + q2  first condition, <= 0        ``first``
1/2 k2^2 dt^2 + q3 + r2 k2^2 + dt k2                  second condition, <= 0       ``second``
worst theta                                           argmax over |theta|<=theta_T ``theta_worst``
===================================================  ==========================  ==============

The conditions depend on theta through cos(theta), so they must hold at the worst pitch of the
terminal region; the maximiser is found from the stationary points of the first condition on
[-theta_T, theta_T] and the end points (for k1 < 0 it is |theta| = theta_T, cos = cos(pi/4)).

Literal reading: the printed formulas with q_i, r_i the diagonal weights (the printed form
assumes P = I/2). Structural reading: the coefficients of the Delta derived from the model with
the design's P, Q, R; the cone 2|e_z| <= |e_x| of (22) bounds a_zz e_z^2 by a_zz e_x^2 / 4
(the paper uses the weaker |e_z| <= |e_x|); the cross term -sin(theta) k1 dt e_x e_z is
non-positive under (22)'s sign conditions when k1 < 0 (part of the verdict). Cross terms in
e_theta (non-diagonal weights) are not covered by (21): the structural verdict is then
inconclusive.
"""

from __future__ import annotations

import math
from functools import cache
from typing import Any

import numpy as np
import sympy as sp

from ..design import Design
from ..lambdified import lambdify
from ..settings import FAILS, HOLDS, INCONCLUSIVE
from .common import DT, ReadingResult, check_reading
from .eq20 import K1, K2, THETA, coefficients, decrease_expr, printed_expr
from .lemma2 import weight_args, weight_symbols, weight_values

__all__ = ["evaluate", "symbolic"]


@cache
def symbolic(reading: str) -> tuple[sp.Expr, sp.Expr, dict[str, sp.Expr]]:
    """(first, second, coefficients) as expressions in the weights, gains, dt and theta."""
    q, r, p = weight_symbols()
    if reading == "literal":
        qd = (q[0, 0], q[1, 1], q[2, 2])
        co = coefficients(printed_expr(qd, (r[0, 0], r[1, 1])))
        return co["xx"] + co["zz"], co["tt"], co
    co = coefficients(decrease_expr(q, r, p))
    return co["xx"] + co["zz"] / 4, co["tt"], co


_C, _S = sp.symbols("c s", real=True)


@cache
def _compiled(reading: str) -> tuple[Any, ...]:
    """Lambdified first/second/cross terms, and first as a polynomial in (cos, sin) whose
    coefficients are lambdified (for the exact stationary points, see :func:`_worst`)."""
    first, second, co = symbolic(reading)
    args = (*weight_args(), K1, K2, DT, THETA)
    fn = lambda e: lambdify(args, e, modules="math")  # noqa: E731
    poly = sp.Poly(sp.expand(sp.expand_trig(first)).subs({sp.cos(THETA): _C, sp.sin(THETA): _S}), _C, _S)
    if THETA in poly.free_symbols or poly.total_degree() > 2:
        raise ValueError("(21) is not a quadratic trig polynomial in theta")
    terms = [(m, fn(c)) for m, c in poly.terms()]
    return fn(first), fn(second), fn(co["xt"]), fn(co["zt"]), terms


def _stationary(terms: list[Any], values: tuple[float, ...]) -> list[float]:
    """theta with d/dtheta P(cos, sin) = 0, P of degree <= 2: with t = tan(theta/2) the
    derivative times (1 + t^2)^2 is a polynomial of degree <= 4 in t; its real roots."""
    from numpy.polynomial import polynomial as npp

    one_t2 = [1.0, 0.0, 1.0]
    c_num, s_num = [1.0, 0.0, -1.0], [0.0, 2.0]  # cos = (1-t^2)/(1+t^2), sin = 2t/(1+t^2)
    total = np.array([0.0])
    for (i, j), cf in terms:
        a = float(cf(*values))
        # d/dtheta c^i s^j = -i c^(i-1) s^(j+1) + j c^(i+1) s^(j-1); scale to (1+t^2)^2
        for coef, ci, sj in ((-i, i - 1, j + 1), (j, i + 1, j - 1)):
            if coef == 0 or ci < 0 or sj < 0:
                continue
            p = np.array([a * coef])
            for _ in range(ci):
                p = npp.polymul(p, c_num)
            for _ in range(sj):
                p = npp.polymul(p, s_num)
            for _ in range(2 - ci - sj):
                p = npp.polymul(p, one_t2)
            total = npp.polyadd(total, p)
    total = np.asarray(total, dtype=float)
    if not np.all(np.isfinite(total)):  # cannot happen for finite weights within the bounds
        return [float(v) for v in np.linspace(-np.pi / 2, np.pi / 2, 2001)]
    # A coefficient negligible against the largest only moves roots to |t| = |tan(theta/2)|
    # far beyond 1, outside |theta| <= theta_T < pi/2; dividing by a subnormal leading one
    # (a full P with a 1e-313 entry) overflowed np.roots.
    scale = float(np.max(np.abs(total))) if total.size else 0.0
    total = np.where(np.abs(total) <= 1e-13 * scale, 0.0, total)
    total = np.trim_zeros(total, "b")
    if total.size <= 1:
        return []
    roots = np.roots(total[::-1])
    return [float(2 * np.arctan(r.real)) for r in roots if abs(r.imag) < 1e-12]


def _args(design: Design, theta: float) -> tuple[float, ...]:
    t = design.terminal
    return (*weight_values(design), t.k1, t.k2, design.mpc.dt, theta)


def _worst(fn: Any, terms: list[Any], design: Design) -> tuple[float, float]:
    """max over |theta| <= theta_T of fn and the argmax (end points and stationary points)."""
    theta_t = design.terminal.pitch_max
    cands = [-theta_t, theta_t, 0.0]
    if terms:
        cands += [v for v in _stationary(terms, _args(design, 0.0)) if -theta_t <= v <= theta_t]
    return max((float(fn(*_args(design, c))), c) for c in cands)


def evaluate(design: Design, reading: str) -> ReadingResult:
    """eq21.terminal_gains: both conditions at the worst pitch, and k1, k2 < 0 (19)."""
    check_reading(reading)
    first, second, _ = symbolic(reading)
    f_first, f_second, f_xt, f_zt, terms = _compiled(reading)
    f1, th_w = _worst(f_first, terms, design)
    f2, _ = _worst(f_second, [], design)
    k1, k2 = design.terminal.k1, design.terminal.k2
    values: dict[str, Any] = {
        "first_at_worst_pitch": f1,
        "second": f2,
        "theta_worst": th_w,
        "cos_theta_worst": math.cos(th_w),
        "k1": k1,
        "k2": k2,
    }
    margin = min(-f1, -f2)
    verdict = HOLDS if (margin >= 0 and k1 < 0 and k2 < 0) else FAILS
    if reading == "structural":
        off = [
            name
            for name, fn in (("xt", f_xt), ("zt", f_zt))
            if any(
                abs(float(fn(*_args(design, th)))) > 0
                for th in (-design.terminal.pitch_max, 0.0, design.terminal.pitch_max)
            )
        ]
        values["cross_terms_in_e_theta"] = off
        if off:
            verdict = INCONCLUSIVE if verdict == HOLDS else verdict
    values["sign_ok"] = bool(k1 < 0 and k2 < 0)
    return ReadingResult(
        verdict,
        values,
        margin,
        {
            "kind": "closed_form",
            "inequality": "first <= 0 and second <= 0",
            "lhs": [f1, f2],
            "rhs": [0.0, 0.0],
        },
        {"first": first, "second": second},
    )


def margin_exprs(design: Design, reading: str, theta: float) -> tuple[sp.Expr, sp.Expr]:
    """(-first, -second) at pitch ``theta`` with k1, k2, dt and the weights symbolic."""
    first, second, _ = symbolic(reading)
    th = sp.nsimplify(theta, [sp.pi]) if theta else sp.Integer(0)
    return (-first.subs(THETA, th), -second.subs(THETA, th))


# --------------------------------------------------------------------------- the condition

from dataclasses import dataclass  # noqa: E402

from .condition import Condition, ReadingContext, num  # noqa: E402
from .exact import exact_decimal  # noqa: E402
from .units import MarginUnit  # noqa: E402

_SCALE = sp.Symbol("s", positive=True)


@dataclass(frozen=True)
class _Eq21(Condition):
    def evaluate(self, ctx: ReadingContext) -> ReadingResult:
        return evaluate(ctx.design, ctx.reading)

    def boundary(self, ctx: ReadingContext, param: str) -> tuple[list[sp.Expr], sp.Symbol] | None:
        """(21)'s margins at the worst pitch with every value exact but ``param`` (a gain, dt, or
        a scale s of one weight matrix)."""
        d = ctx.design
        exprs = margin_exprs(d, ctx.reading, ctx.result(self).values["theta_worst"])
        qs, rs, ps = weight_symbols()
        values: dict[sp.Symbol, sp.Expr] = {
            DT: exact_decimal(d.mpc.dt),
            K1: exact_decimal(d.terminal.k1),
            K2: exact_decimal(d.terminal.k2),
        }
        mats = {"mpc.Q": (qs, d.mpc.Q), "mpc.R": (rs, d.mpc.R), "mpc.P": (ps, d.mpc.P)}
        for key, (sym, m) in mats.items():
            f = _SCALE if key == param else 1
            for i in range(sym.rows):
                for j in range(sym.cols):
                    values[sym[i, j]] = f * exact_decimal(m[i][j])
        target = {"mpc.dt": DT, "terminal.k1": K1, "terminal.k2": K2}
        if param in target:
            values.pop(target[param])
            return [e.subs(values) for e in exprs], target[param]
        if param in mats:
            return [e.subs(values) for e in exprs], _SCALE
        return None

    def exact_margins(self, ctx: ReadingContext) -> list[Any]:
        """-first >= 0 and -second >= 0 at every pitch |theta| <= theta_T (an infimum over the
        interval, not at the float argmax), and k1, k2 < 0, with every value exact."""
        from .exact import exact_deg
        from .exact_terms import Margin

        d = ctx.design
        qs, rs, ps = weight_symbols()
        values: dict[sp.Symbol, sp.Expr] = {
            DT: exact_decimal(d.mpc.dt),
            K1: exact_decimal(d.terminal.k1),
            K2: exact_decimal(d.terminal.k2),
        }
        for sym, m in ((qs, d.mpc.Q), (rs, d.mpc.R), (ps, d.mpc.P)):
            cells = [(i, j) for i in range(sym.rows) for j in range(sym.cols)]
            values.update({sym[i, j]: exact_decimal(m[i][j]) for i, j in cells})
        th_t = exact_deg(d.raw["terminal"]["pitch_max_deg"])
        out = []
        for e, label in zip(symbolic(ctx.reading)[:2], ("first", "second"), strict=True):
            e = -e.subs(values)
            over = (THETA, -th_t, th_t) if THETA in e.free_symbols else None
            out.append(Margin(e, over=over, label=f"(21) {label} <= 0 for |theta| <= theta_T"))
        return out + [
            Margin(-values[K1], strict=True, label="k1 < 0"),
            Margin(-values[K2], strict=True, label="k2 < 0"),
        ]

    def summary(self, result: ReadingResult) -> str:
        v = result.values
        deg = 180 / math.pi * v["theta_worst"]
        why = (
            f"first {num(v['first_at_worst_pitch'])}, second {num(v['second'])} at the worst "
            f"pitch {num(deg)} deg (both must be <= 0)"
        )
        if not v.get("sign_ok"):
            return why + "; k1, k2 < 0 of (19) fails"
        if v.get("cross_terms_in_e_theta"):
            return why + "; e_theta cross terms that (21) does not cover"
        return why


CONDITION = _Eq21(
    "eq21.terminal_gains",
    "Terminal gain conditions at the worst pitch",
    "(21)",
    "both conditions of (21) <= 0 for |theta| <= pi/4, and k1, k2 < 0",
    margin_unit=MarginUnit(
        "1",
        "least of -first and -second of (21) at the worst pitch (coefficients of the cost "
        "decrease (20) per squared error)",
    ),
)
__all__ += ["CONDITION", "margin_exprs"]
