"""Obligations of Theorem 1 (terminal invariance) with (19)-(23).

Proof as printed: with kappa of (19), the left side Delta of (17) equals (20); (21) and (22) make
(20) <= 0 at x in Phi, so V(x+) <= V(x) - L(x, kappa) <= (lambda_P - c) eps^2 <= eps_f, hence x+
is in X_subterminal, and so (the proof says) in X_terminal = X_subterminal intersected with (22).

Let e = x - x_l = (e_x, e_z, e_theta), theta the absolute pitch, Delta the derived left side of
(17) (:func:`rnmpc_verify.theory.eq20.decrease_expr`) with the design's weights, gains and dt,
theta_T the pitch bound of (22).
"""

from __future__ import annotations

import sympy as sp

from ..theory import eq20
from ..theory.common import pythagoras
from ..theory.lemma2 import E_SYM, stage_cost, terminal_cost
from .core import Exact, Outcome, arb_sign, fails, held, not_applicable, obligation, to_arb

__all__: list[str] = []

_EX, _EZ, _ETH = E_SYM
_E = sp.Matrix(E_SYM)
_TH = eq20.THETA
_C, _S = sp.symbols("C S", real=True)


def delta(ex: Exact) -> sp.Expr:
    """Delta(e, theta) of (17), derived from the model with the design's exact constants."""
    return sp.expand(eq20.decrease_expr(ex.Q, ex.R, ex.P).subs(ex.subs()))


def coefficient(expr: sp.Expr, name: str) -> sp.Expr:
    return eq20.coefficients(expr)[name]


@obligation("theorem1.eq20", "Theorem 1", "(20)")
def t1_eq20(ex: Exact) -> Outcome:
    """Delta = V(f(x,kappa)) - V(x) + L(x,kappa) equals the printed (20) for the design's weights."""
    q, r = (ex.Q[0, 0], ex.Q[1, 1], ex.Q[2, 2]), (ex.R[0, 0], ex.R[1, 1])
    printed = eq20.printed_expr(q, r, ex.dt).subs(ex.subs())
    res = pythagoras(delta(ex) - printed)
    if res == 0:
        return held("derived minus printed reduces to 0 (sin^2 = 1 - cos^2)")
    return fails(
        f"derived - printed = {sp.factor(res)} (not identically 0)",
        "P = diag(1/2, 1/2, 1/2) and diagonal Q, R (the form (20) is computed for)",
    )


def _first(ex: Exact, cos: sp.Expr) -> sp.Expr:
    """First condition of (21) at cos(theta) = ``cos``."""
    k1, dt = ex.k1, ex.dt
    return sp.Rational(1, 2) * k1**2 * dt**2 + ex.Q[0, 0] + ex.R[0, 0] * k1**2 + cos * dt * k1 + ex.Q[1, 1]


@obligation("theorem1.eq21_first", "Theorem 1", "(21) first")
def t1_first(ex: Exact) -> Outcome:
    """k1^2 dt^2/2 + q1 + r1 k1^2 + cos(theta) dt k1 + q2 <= 0 for all |theta| <= theta_T."""
    # affine in cos(theta); cos ranges over [cos(theta_T), 1] on |theta| <= theta_T < pi
    for cos in (sp.cos(ex.theta_t), sp.Integer(1)):
        val = _first(ex, cos)
        s = arb_sign(val)
        if s is None:
            return fails(f"sign at cos = {cos} undecided", "a decidable bound")
        if s > 0:
            return fails(
                f"first = {sp.nsimplify(val)} > 0 at cos(theta) = {cos}",
                "gains k1 making (21) hold at the worst pitch of (22)",
                {"cos_theta": cos, "first": val},
            )
    return held(f"first <= 0 at both ends cos = {sp.cos(ex.theta_t)} and 1 of its affine range")


@obligation("theorem1.eq21_second", "Theorem 1", "(21) second")
def t1_second(ex: Exact) -> Outcome:
    """k2^2 dt^2/2 + q3 + r2 k2^2 + dt k2 <= 0, exactly."""
    k2, dt = ex.k2, ex.dt
    val = sp.Rational(1, 2) * k2**2 * dt**2 + ex.Q[2, 2] + ex.R[1, 1] * k2**2 + dt * k2
    if val <= 0:
        return held(f"second = {val} <= 0")
    return fails(f"second = {val} > 0", "a gain k2 making (21) hold", {"second": val})


def _in_22(ex: Exact, e: tuple[sp.Expr, sp.Expr, sp.Expr], theta: sp.Expr) -> bool:
    """e, theta satisfy (22) (exact or arb-certain)."""
    ex_, ez, _ = e
    checks = (4 * ez**2 - ex_**2, -theta * ez, ex_, theta**2 - ex.theta_t**2)
    return all(arb_sign(g) in (-1, 0) for g in checks)


@obligation("theorem1.cross_term", "Theorem 1", "(20), (22)")
def t1_cross(ex: Exact) -> Outcome:
    """On (22) the e_x e_z term -sin(theta) k1 dt e_x e_z of (20) is <= 0 (k1 < 0, theta_T < pi)."""
    cross = coefficient(delta(ex), "xz")
    a = sp.simplify(cross / sp.sin(_TH))
    if _TH in a.free_symbols:
        return fails(f"the e_x e_z coefficient {cross} is not a multiple of sin(theta)", "diagonal P")
    if not (arb_sign(sp.pi - ex.theta_t) == 1):
        return fails("theta_T >= pi: sin(theta) may have the opposite sign of theta", "theta_T < pi")
    # on (22): sin(theta) e_z >= 0 (same sign as theta e_z), e_x <= 0: cross = a sin e_z e_x
    if a >= 0:
        return held(
            f"coefficient = {a} sin(theta) with {a} >= 0; sin(theta) e_z >= 0 and "
            "e_x <= 0 on (22), so the term is <= 0"
        )
    t = (ex.epsilon or sp.Rational(1, 10)) / 4
    e = (-2 * t, t, sp.Integer(0))
    theta = ex.theta_t
    val = cross.subs({_TH: theta, _EX: e[0], _EZ: e[1]})
    return fails(
        f"coefficient = {a} sin(theta) with {a} < 0: at the exhibit the term is {val} > 0",
        "k1 < 0 (Eq. 19): -k1 dt > 0",
        {"e": e, "theta": theta, "term": val, "in_22": _in_22(ex, e, theta)},
    )


@obligation("theorem1.cone", "Theorem 1", "(21), (22)")
def t1_cone(ex: Exact) -> Outcome:
    """On the cone 2|e_z| <= |e_x| of (22), q2 e_z^2 <= q2 e_x^2 (q2 >= 0): (21) absorbs q2 e_z^2."""
    q2 = coefficient(delta(ex), "zz")
    if sp.expand(q2 - ex.Q[1, 1]) != 0:
        return fails(
            f"the e_z^2 coefficient of Delta is {q2}, not q2 = {ex.Q[1, 1]}", "the e_z^2 term of (20)"
        )
    s = sp.Symbol("s", nonnegative=True)
    ezr = sp.Symbol("e_z", real=True)
    # e_x^2 = 4 e_z^2 + s on the cone: q2 e_z^2 - q2 e_x^2 = -q2 (3 e_z^2 + s)
    slack = sp.expand(q2 * ezr**2 - q2 * (4 * ezr**2 + s))
    if q2 >= 0 and sp.expand(slack + q2 * (3 * ezr**2 + s)) == 0:
        return held(f"q2 (e_z^2 - e_x^2) = -q2 (3 e_z^2 + s) <= 0 with q2 = {q2}, s >= 0")
    return fails(f"q2 = {q2} < 0", "q2 >= 0 (Q positive semidefinite)")


@obligation("theorem1.no_theta_cross_terms", "Theorem 1", "(20)")
def t1_theta_cross(ex: Exact) -> Outcome:
    """Delta has no e_x e_theta, e_z e_theta terms, which (21)-(22) would not control."""
    d = delta(ex)
    bad = {n: coefficient(d, n) for n in ("xt", "zt") if coefficient(d, n) != 0}
    if not bad:
        return held("the e_x e_theta and e_z e_theta coefficients are 0")
    return fails(
        f"Delta has e_theta cross terms {bad}", "diagonal weights Q, R, P", {k: v for k, v in bad.items()}
    )


@obligation("theorem1.level_chain", "Theorem 1", "(23)")
def t1_level(ex: Exact) -> Outcome:
    """V(x+) = V(x) - L(x,kappa) + Delta <= (lambda_P - c) eps^2 <= eps_f on Phi where Delta <= 0."""
    eps, eps_f = ex.epsilon, ex.epsilon_f
    if eps is None or eps_f is None:
        return not_applicable("no eps, eps_f exist for the design (eq23): Phi is undefined")
    e_next = eq20.next_error().subs(ex.subs())
    ident = sp.expand(
        terminal_cost(ex.P, e_next)
        - terminal_cost(ex.P, _E)
        + stage_cost(ex.Q, ex.R, _E, eq20.kappa().subs(ex.subs()))
        - delta(ex)
    )
    if ident != 0:
        return fails(f"V(x+) - V(x) + L - Delta = {ident}", "the definition of Delta (17)")
    lam_p, c = ex.lam_max(ex.P), ex.lam_min(ex.Q)
    beta = lam_p - c
    if not (beta >= 0):
        return fails(
            f"lambda_P - c = {beta} < 0: (lambda_P - c)||e||^2 <= (lambda_P - c) eps^2 reverses",
            "lambda_P >= c",
        )
    lower = beta * eps**2
    if lower <= eps_f:
        return held(f"V - L <= (lambda_P - c)||e||^2 <= {beta} eps^2 = {lower} <= eps_f = {eps_f}")
    return fails(
        f"(lambda_P - c) eps^2 = {lower} > eps_f = {eps_f} (exact binary values of the "
        f"floats; excess {lower - eps_f})",
        "eps_f >= (lambda_P - c) eps^2 (23)",
        {"epsilon": eps, "epsilon_f": eps_f},
    )


@obligation("theorem1.terminal_in_phi", "Theorem 1", "(23), Assumption 2")
def t1_inside(ex: Exact) -> Outcome:
    """X_subterminal = {V <= eps_f} lies in Phi = {||e|| <= eps}: eps_f <= lambda_min(P) eps^2."""
    eps, eps_f = ex.epsilon, ex.epsilon_f
    if eps is None or eps_f is None:
        return not_applicable("no eps, eps_f exist for the design (eq23)")
    lam = ex.lam_min(ex.P)
    if eps_f <= lam * eps**2:
        return held(f"eps_f = {eps_f} <= lambda_min(P) eps^2 = {lam * eps**2}")
    return fails(
        f"eps_f = {eps_f} > lambda_min(P) eps^2 = {lam * eps**2}: a point of "
        "{V <= eps_f} along P's smallest eigenvector lies outside Phi",
        "eps_f <= lambda_min(P) eps^2 (the printed lambda_P eps^2 suffices only for P = lambda I)",
    )


def _successor(ex: Exact, e: tuple[sp.Expr, ...], theta: sp.Expr) -> sp.Matrix:
    return (
        eq20.next_error()
        .subs(ex.subs())
        .subs({_EX: e[0], _EZ: e[1], _ETH: e[2], _TH: theta}, simultaneous=True)
    )


@obligation("theorem1.successor_in_22", "Theorem 1", "(22), (23)")
def t1_successor(ex: Exact) -> Outcome:
    """x in Phi and (22) => x+ = f(x, kappa(x)) satisfies (22), the half of X_terminal (23)."""
    eps = ex.epsilon
    if eps is None:
        return not_applicable("no eps exists for the design (eq23)")
    for leg, th_l in enumerate(ex.leg_pitches()):
        for frac in (sp.Rational(1, 2), sp.Rational(1, 4), sp.Rational(-1, 4), sp.Rational(1, 16)):
            e_th = frac * eps
            theta = th_l + e_th
            sgn = arb_sign(theta)
            if not sgn:
                continue
            a = eps / 4
            e = (-a, sgn * a / 2, e_th)  # on the cone's edge, theta e_z >= 0, e_x <= 0
            if not (sum(v**2 for v in e) <= eps**2 and _in_22(ex, e, theta)):
                continue
            n = _successor(ex, e, theta)
            g = 4 * n[1] ** 2 - n[0] ** 2
            if arb_sign(g) == 1:
                return fails(
                    f"x in Phi and (22) on leg {leg}, but x+ has 4 e_z+^2 - e_x+^2 = "
                    f"{float(to_arb(g).mid()):.6g} > 0 (arb-certain): x+ leaves the "
                    "cone of (22), so x+ is not in X_terminal",
                    "an argument that kappa keeps (22) invariant",
                    {"leg": leg, "e": e, "theta": theta},
                )
    return fails(
        "the proof gives no argument that x+ satisfies (22); no counterexample among the exhibits tried",
        "an argument that kappa keeps (22) invariant",
    )
