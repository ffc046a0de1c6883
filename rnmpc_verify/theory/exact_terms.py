"""Exact derived constants of a design, for the exact margins of the closed forms
(:meth:`.condition.Condition.exact_margins`, settled by the re-check kernel in outward-rounded
arithmetic).

Every file decimal is the rational it denotes (:func:`.exact.exact_decimal`), angles are exact
multiples of pi, eigenvalues are ``CRootOf`` of the exact characteristic polynomial (sympy
returns a rational where the root is one), and the eps, eps_f that (23) chose are the exact
binary values of the floats the checklist reports (as for the for-all problems,
:func:`.exact.terminal_frame`). The symbols follow the modules they mirror: the radii of (8) and
Remark 3 (:mod:`.lemma1`), c, L_c, L_v of (15)-(16) (:mod:`.lemma2`), the terms of (34)
(:mod:`.theorem2`) and the bounds on eps of (23) (:mod:`.eq23`).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache, cached_property, lru_cache
from typing import TYPE_CHECKING

import sympy as sp

from ..design import Design
from .exact import exact_decimal, exact_deg, legs_exact, matrix_exact

if TYPE_CHECKING:
    from .condition import ReadingContext

__all__ = [
    "Margin",
    "eig",
    "sigma_max",
    "ExactRadii",
    "radii",
    "ExactCost",
    "cost",
    "mu",
    "worst_leg",
    "chosen",
    "ExactFeasibility",
    "feasibility",
    "epsilon_bounds",
]

_X = sp.Symbol("x", real=True)


@dataclass(frozen=True)
class Margin:
    """One term of an exact margin; the condition holds when every term does.

    ``value`` is a real constant (it may contain ``CRootOf`` eigenvalues); the term holds when
    value >= 0, or > 0 when ``strict``. With ``over = (symbol, lo, hi)`` the term's value is
    the infimum of ``value`` over symbol in [lo, hi].
    """

    value: sp.Expr
    strict: bool = False
    over: tuple[sp.Symbol, sp.Expr, sp.Expr] | None = None
    label: str = ""


def eig(m: sp.Matrix, k: int) -> sp.Expr:
    """The k-th smallest eigenvalue of an exact symmetric matrix (k = -1: the largest)."""
    if m.is_diagonal():  # the diagonal itself (why: a charpoly costs ~20 ms each)
        return sorted(m[i, i] for i in range(m.rows))[k]
    return sp.CRootOf(m.charpoly(_X).as_expr(), k % m.rows)


def sigma_max(m: sp.Matrix) -> sp.Expr:
    """The largest singular value, sqrt(lambda_max(M^T M))."""
    return sp.sqrt(eig(m.T * m, -1))


@dataclass(frozen=True)
class ExactRadii:
    """Step-i radii (position, pitch) and growth g_i, i = 0..N, of :func:`.lemma1.tightening_radii`."""

    position: tuple[sp.Expr, ...]
    pitch: tuple[sp.Expr, ...]
    growth: tuple[sp.Expr, ...]


def _geometric(gam: sp.Expr, a: sp.Expr, n: int) -> tuple[tuple[sp.Expr, ...], tuple[sp.Expr, ...]]:
    """(gam sum_{j<i} a^j, a^i) for i = 0..n."""
    pw = tuple(a**i for i in range(n + 1))
    if a == 1:
        return tuple(gam * i for i in range(n + 1)), pw
    return tuple(gam * (a**i - 1) / (a - 1) for i in range(n + 1)), pw


def radii(design: Design, reading: str) -> ExactRadii:
    """The radii of (8) (literal: gamma (L_f^i - 1)/(L_f - 1)) or of the structural bound
    (gamma_R sum_{j<i} a^j; pitch 0 when the disturbance does not reach theta), or of the sampled
    one (gamma_s sum_{j<i} a^j, the vehicle's held-input flow, pitch 0), exactly."""
    from .common import DT, W_MAX, exact_subs
    from .lemma1 import disturbance_structure
    from .property1 import exact_env, exact_lipschitz

    env = exact_env(design)
    n = design.mpc.horizon
    if reading == "literal":
        pos, pw = _geometric(env[W_MAX] * env[DT], exact_lipschitz(design, "literal"), n)
        return ExactRadii(pos, pos, pw)
    st = disturbance_structure()
    if reading == "sampled":  # gamma_s sum_{j<i} a^j, theta unreached (lemma1.sampled_gamma_expr)
        from .common import Q_MAX
        from .lemma1 import sampled_gamma_expr

        q_bar = exact_deg(design.raw["limits"]["pitch_rate_max_deg"])
        gam_s = exact_subs(sampled_gamma_expr(), env | {Q_MAX: q_bar})
        pos, pw = _geometric(gam_s, exact_subs(st.a_norm, env), n)
        return ExactRadii(pos, tuple(sp.Integer(0) for _ in pos), pw)
    pos, pw = _geometric(exact_subs(W_MAX * st.g_norm, env), exact_subs(st.a_norm, env), n)
    pitch = pos if 2 in st.reached else tuple(sp.Integer(0) for _ in pos)
    return ExactRadii(pos, pitch, pw)


@cache
def _reached() -> tuple[int, ...]:
    from .lemma1 import disturbance_structure

    return disturbance_structure().reached


@dataclass(frozen=True)
class ExactCost:
    """c, lambda_max(Q), lambda_max(P), lambda_min(P), L_c / mu, L_v / eps
    (:func:`.lemma2.cost_constants`)."""

    c: sp.Expr
    lam_q_max: sp.Expr
    lam_p_max: sp.Expr
    lam_p_min: sp.Expr
    lc_per_mu: sp.Expr
    lv_per_eps: sp.Expr

    def alpha(self, reading: str) -> sp.Expr:
        """The level coefficient of Phi in (34) and the upper end of (23)."""
        return self.lam_p_max if reading == "literal" else self.lam_p_min

    @cached_property  # the constants are shared per weights (_cost); the fix search asks often
    def beta(self) -> sp.Expr:
        """The lower end of (23): max(lambda_max(P) - c, 0)."""
        return sp.Max(self.lam_p_max - self.c, 0)


def cost(design: Design, reading: str) -> ExactCost:
    return _cost(design.mpc.Q, design.mpc.P, reading)


@lru_cache(maxsize=64)
def _cost(qf: tuple[tuple[float, ...], ...], pf: tuple[tuple[float, ...], ...], reading: str) -> ExactCost:
    q, p = matrix_exact(qf), matrix_exact(pf)
    gl, gv = 2 * q, 2 * p  # the gradients' operators, grad L = 2 Q e, grad V = 2 P e
    if reading != "literal":  # |grad . d| over unit d in the reached directions
        cols = list(_reached())
        gl, gv = gl.extract(list(range(3)), cols), gv.extract(list(range(3)), cols)
    return ExactCost(eig(q, 0), eig(q, -1), eig(p, -1), eig(p, 0), sigma_max(gl), sigma_max(gv))


def worst_leg(design: Design) -> sp.Expr:
    """max_l |theta_l| of Eq. (1), exactly."""
    return sp.Max(*(sp.Abs(t) for t in legs_exact(design)))


def mu(design: Design) -> sp.Expr:
    """mu of Lemma 2 (:func:`.common.mu_workspace`), exactly."""
    raw = design.raw["mission"]
    (x0, x1), (z0, z1) = ((exact_decimal(a), exact_decimal(b)) for a, b in raw["workspace"])
    th = exact_deg(design.raw["limits"]["pitch_max_deg"])
    pts = [raw["start"][:2], *raw["waypoints"]]
    out = []
    for (xa, za), (xl, zl) in zip(pts, pts[1:], strict=False):
        xl, zl = exact_decimal(xl), exact_decimal(zl)
        thl = -sp.atan((zl - exact_decimal(za)) / (xl - exact_decimal(xa)))
        dx, dz = sp.Max(abs(xl - x0), abs(x1 - xl)), sp.Max(abs(zl - z0), abs(z1 - zl))
        out.append(sp.sqrt(dx**2 + dz**2 + (th + sp.Abs(thl)) ** 2))
    return sp.Max(*out)


def chosen(ctx: ReadingContext) -> tuple[sp.Rational, sp.Rational] | None:
    """(eps, eps_f) of (23) for ``ctx`` as exact binary values; None without eps."""
    tp = ctx.terminal
    if tp.epsilon is None or tp.epsilon_f is None:
        return None
    return sp.Rational(tp.epsilon), sp.Rational(tp.epsilon_f)


@dataclass(frozen=True)
class ExactFeasibility:
    """(34) as alpha eps^2 - eps_f >= gamma L_v g, L_v = lv_coef eps
    (:func:`.theorem2.feasibility_terms`)."""

    alpha: sp.Expr
    beta: sp.Expr
    gamma: sp.Expr
    lv_coef: sp.Expr
    g: sp.Expr

    def margins(self, eps: sp.Expr, eps_f: sp.Expr) -> list[Margin]:
        """(34) at (eps, eps_f), times its positive denominator L_v g."""
        return [
            Margin(self.lv_coef * eps * self.g, strict=True, label="L_v g_{N-1} > 0"),
            Margin(self.alpha * eps**2 - eps_f - self.gamma * self.lv_coef * eps * self.g, label="(34)"),
        ]


def feasibility(design: Design, reading: str) -> ExactFeasibility:
    cc, tr = cost(design, reading), radii(design, reading)
    n = design.mpc.horizon
    return ExactFeasibility(cc.alpha(reading), cc.beta, tr.position[1], cc.lv_per_eps, tr.growth[n - 1])


def epsilon_bounds(design: Design, reading: str) -> tuple[list[sp.Expr], list[sp.Expr], list[Margin]]:
    """(lower bounds, upper bounds on eps, side conditions) of :func:`.eq23.epsilon_bounds`:
    (34) at eps_f = beta eps^2 (a bound only when alpha > beta), kappa(Phi) in U, Phi in X, and
    (23) non-empty."""
    ft = feasibility(design, reading)
    raw, t = design.raw, design.terminal
    side = [Margin(ft.alpha - ft.beta, label="(23) non-empty: upper >= lower coefficient")]
    lows = [ft.gamma * ft.lv_coef * ft.g / (ft.alpha - ft.beta)]  # used where alpha > beta
    highs = []
    if t.k2 != 0:
        highs.append(exact_deg(raw["limits"]["pitch_rate_max_deg"]) / abs(exact_decimal(t.k2)))
    if t.k1 != 0:
        highs.append(exact_decimal(design.limits.surge_max) / abs(exact_decimal(t.k1)))
    highs.append(exact_deg(raw["limits"]["pitch_max_deg"]) - worst_leg(design))
    return lows, highs, side
