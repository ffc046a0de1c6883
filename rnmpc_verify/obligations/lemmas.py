"""Obligations of the results the theorems use: Property 1 (7), Lemma 1 (8), Lemma 2 (15)-(16)
and Remark 3.

Let f be the nominal map (5) and J, K the parts of (3) (:mod:`rnmpc_verify.model`), e = x - x_l,
L, V the costs (10a), (10b), c = lambda_min(Q), gamma = w_bar dt, L_f = 1 + u_bar dt,
r_i = gamma (L_f^i - 1)/(L_f - 1) the radius of B_i.
"""

from __future__ import annotations

import sympy as sp

from .. import model
from ..theory.lemma2 import stage_cost, terminal_cost
from .core import Exact, Outcome, arb_sign, fails, held, obligation

__all__: list[str] = []

_X, _Z, _TH = model.X_SYM
_U, _Q = model.U_SYM
_T1, _T2, _D = sp.symbols("theta1 theta2 d", real=True)
_A = sp.Matrix(sp.symbols("a1:4", real=True))
_B = sp.Matrix(sp.symbols("b1:4", real=True))
_I = sp.Symbol("i", integer=True, nonnegative=True)


def _psd_exact(m: sp.Matrix) -> bool:
    """A symmetric rational matrix is positive semidefinite: every principal minor >= 0 (exact)."""
    from itertools import combinations

    n = m.rows
    return all(
        m.extract(list(s), list(s)).det() >= 0 for k in range(1, n + 1) for s in combinations(range(n), k)
    )


# --------------------------------------------------------------------------- Property 1


@obligation("property1.difference", "Property 1", "(7)", for_all=True)
def p1_difference(ex: Exact) -> Outcome:
    """f(x1,u) - f(x2,u) = (x1 - x2) + dt (J(theta1,u) - J(theta2,u)), from the model (5)."""
    f = model.nominal_map().subs(model.DT_SYM, ex.dt)
    a, b = sp.symbols("p1 p2", real=True)
    f1 = f.subs({_X: _X + a, _Z: _Z + b, _TH: _T1}, simultaneous=True)
    f2 = f.subs(_TH, _T2)
    inc = ex.dt * (model.actuated().subs(_TH, _T1) - model.actuated().subs(_TH, _T2))
    res = sp.expand(f1 - f2 - sp.Matrix([a, b, _T1 - _T2]) - inc)
    if res == sp.zeros(3, 1):
        return held("the residual expands to 0 for every x, z, theta1, theta2, u, q")
    return fails(f"residual {res.T}", "f = x + J dt (Eq. 5)")


@obligation("property1.increment_norm", "Property 1", "(7)", for_all=True)
def p1_increment(ex: Exact) -> Outcome:
    """||J(theta1,u) - J(theta2,u)||^2 = 4 u^2 sin^2((theta1 - theta2)/2): the half-angle step."""
    inc = model.actuated().subs(_TH, _T1) - model.actuated().subs(_TH, _T2)
    sq = sum(e**2 for e in inc)
    res = sp.expand(sp.expand_trig(sq - 4 * _U**2 * sp.sin((_T1 - _T2) / 2) ** 2)).rewrite(sp.exp)
    # in exponentials the terms cancel on expansion alone; simplify (ten times the cost) only
    # where they do not
    res = sp.expand(res)
    if res != 0:
        res = sp.expand(sp.simplify(res))
    if res == 0:
        return held("the difference reduces to 0 (q's row of J is theta-free)")
    return fails(f"residual {res}", "J's pitch row independent of theta")


@obligation("property1.chord_arc", "Property 1", "(7)", for_all=True)
def p1_chord(ex: Exact) -> Outcome:
    """2|sin(d/2)| <= |d|: g(d) = d - 2 sin(d/2) has g(0) = 0 and g' = 1 - cos(d/2) >= 0."""
    g = _D - 2 * sp.sin(_D / 2)
    if g.subs(_D, 0) == 0 and sp.expand(sp.diff(g, _D) - (1 - sp.cos(_D / 2))) == 0:
        return held("g(0) = 0 and g' = 1 - cos(d/2) >= 0, g odd: |2 sin(d/2)| <= |d|")
    return fails("derivative identity does not reduce", "calculus")


@obligation("property1.constant", "Property 1", "(7)")
def p1_constant(ex: Exact) -> Outcome:
    """|u| <= u_bar on U, so ||f(x1,u) - f(x2,u)|| <= (1 + u_bar dt)||x1 - x2|| = L_f ||.||."""
    # the step uses |u| <= u_bar for every u in U = [u_min, u_bar]
    if ex.u_min >= -ex.u_max:
        return held(
            f"U's surge lies in [{ex.u_min}, {ex.u_max}], |u| <= u_bar = {ex.u_max}; "
            f"L_f = 1 + u_bar dt = {ex.L_f}"
        )
    return fails(f"u = u_min = {ex.u_min} has |u| > u_bar", "|u| <= u_bar on U", {"u": ex.u_min})


# --------------------------------------------------------------------------- Lemma 1


@obligation("lemma1.plant_split", "Lemma 1", "(4), (8)", for_all=True)
def l1_split(ex: Exact) -> Outcome:
    """x_{k+1} = f(x_k, u_k) + K(x_k, w_k) dt with ||K dt|| = |w| dt <= gamma under Assumption 1."""
    diff = sp.expand(model.euler_step() - model.nominal_map() - model.underactuated() * model.DT_SYM)
    norm = sp.expand(
        sp.trigsimp(sum(e**2 for e in model.underactuated() * model.DT_SYM))
        - (model.W_SYM * model.DT_SYM) ** 2
    )
    if diff == sp.zeros(3, 1) and norm == 0:
        return held(
            f"the split is an identity and ||K dt||^2 = w^2 dt^2; sup over |w| <= "
            f"{ex.w_max} is gamma^2 = {ex.gamma**2}"
        )
    return fails(f"residuals {diff.T}, {norm}", "Eq. (4) = (5) + K dt")


@obligation("lemma1.recursion", "Lemma 1", "(8)", for_all=True)
def l1_recursion(ex: Exact) -> Outcome:
    """r_i = gamma (L_f^i - 1)/(L_f - 1) solves r_0 = 0, r_{i+1} = L_f r_i + gamma (design's L_f)."""
    lf, g = ex.L_f, ex.gamma
    if lf == 1:
        return fails("L_f = 1: the closed form divides by 0", "L_f > 1 (u_bar dt > 0)")
    r = g * (lf**_I - 1) / (lf - 1)
    step = sp.simplify(r.subs(_I, _I + 1) - lf * r - g)
    if r.subs(_I, 0) == 0 and step == 0:
        return held(f"r_0 = 0 and r_(i+1) - L_f r_i - gamma = 0 for every i (L_f = {lf}, gamma = {g})")
    return fails(f"residual {step}", "the recursion of (8)")


# --------------------------------------------------------------------------- Lemma 2


@obligation("lemma2.zero_at_target", "Lemma 2", "(10)", for_all=True)
def l2_zero(ex: Exact) -> Outcome:
    """L(x_l, 0) = 0 and V(x_l) = 0 for the design's weights."""
    z3, z2 = sp.zeros(3, 1), sp.zeros(2, 1)
    if stage_cost(ex.Q, ex.R, z3, z2) == 0 and terminal_cost(ex.P, z3) == 0:
        return held("both costs vanish at e = 0, u = 0")
    return fails("a cost is non-zero at the target", "quadratic costs")


@obligation("lemma2.lower_bound", "Lemma 2", "L >= c||x - x_l||^2")
def l2_lower(ex: Exact) -> Outcome:
    """L - c||e||^2 = e^T (Q - cI) e + u^T R u >= 0 with c = lambda_min(Q) > 0, R >= 0."""
    c = ex.lam_min(ex.Q)
    if not (c > 0):
        return fails(f"lambda_min(Q) = {c} <= 0", "Q positive definite")
    if not _psd_exact(ex.R):
        return fails("R is not positive semidefinite", "R >= 0")
    # Q - cI is PSD by definition of c; the lower bound is then attained at u = 0 along its kernel
    return held(f"c = lambda_min(Q) = {c}; Q - cI >= 0 and R >= 0 (principal minors)")


def _lipschitz(ex: Exact, m: sp.Matrix, name: str) -> Outcome:
    """|a^T M b| <= lambda_max(M) ||a|| ||b||, via lambda_max^2 I - M^2 >= 0 and Cauchy-Schwarz."""
    lam = ex.lam_max(m)
    gap = sp.expand((_A.T * _A)[0] * (_B.T * _B)[0] - (_A.T * _B)[0] ** 2)
    squares = sum((_A[i] * _B[j] - _A[j] * _B[i]) ** 2 for i in range(3) for j in range(i + 1, 3))
    if sp.expand(gap - squares) != 0:
        return fails("Lagrange's identity does not reduce", "Cauchy-Schwarz")
    split = sp.expand(terminal_cost(m, _A) - terminal_cost(m, _B) - ((_A + _B).T * m * (_A - _B))[0])
    if split != 0:
        return fails(f"{name}(e1) - {name}(e2) != (e1 + e2)^T M (e1 - e2)", "M symmetric")
    eigs = ex.eigenvalues(m)
    if all(abs(e) <= lam for e in eigs):
        return held(
            f"{name}(e1) - {name}(e2) = (e1+e2)^T M (e1-e2), |.| <= lambda_max = {lam} "
            "times ||e1+e2|| ||e1-e2|| (Lagrange's identity, |eig| <= lambda_max)"
        )
    return fails(f"an eigenvalue of M exceeds lambda_max in modulus: {eigs}", "M >= 0")


@obligation("lemma2.stage_lipschitz", "Lemma 2", "(15)")
def l2_stage(ex: Exact) -> Outcome:
    """|L(x1,u) - L(x2,u)| <= 2 mu lambda_max(Q) ||x1 - x2|| on ||x_i - x_l|| <= mu."""
    return _lipschitz(ex, ex.Q, "L")


@obligation("lemma2.terminal_lipschitz", "Lemma 2", "(16)")
def l2_terminal(ex: Exact) -> Outcome:
    """|V(x1) - V(x2)| <= 2 eps lambda_max(P) ||x1 - x2|| on Phi."""
    return _lipschitz(ex, ex.P, "V")


@obligation("lemma2.eigen_order", "Lemma 2", "lambda(Q) < lambda(P)")
def l2_order(ex: Exact) -> Outcome:
    """The paper's weight ordering lambda_max(Q) < lambda_max(P), exactly."""
    lq, lp = ex.lam_max(ex.Q), ex.lam_max(ex.P)
    if lq < lp:
        return held(f"lambda_max(Q) = {lq} < lambda_max(P) = {lp}")
    return fails(f"lambda_max(Q) = {lq} >= lambda_max(P) = {lp}", "lambda(Q) < lambda(P)")


# --------------------------------------------------------------------------- Remark 3


@obligation("remark3.radii_step", "Remark 3", "B_i", for_all=True)
def r3_step(ex: Exact) -> Outcome:
    """r_{i+1} - r_i = L_f^i gamma: X_{i+1} (+) B(L_f^i gamma) lies in X_i (triangle inequality)."""
    lf, g = ex.L_f, ex.gamma
    if lf == 1:
        return fails("L_f = 1: r_i is undefined", "L_f > 1")
    r = g * (lf**_I - 1) / (lf - 1)
    if sp.simplify(r.subs(_I, _I + 1) - r - g * lf**_I) == 0:
        return held(f"r_(i+1) - r_i - L_f^i gamma = 0 for every i (L_f = {lf}, gamma = {g})")
    return fails("the step does not reduce", "the closed form of (8)")


@obligation("remark3.nonempty", "Remark 3", "X_i = X ~ B_i")
def r3_nonempty(ex: Exact) -> Outcome:
    """X_i is non-empty in pitch: r_i <= theta_bar for i = 1..N (the ball fits the pitch band)."""
    lf, g = ex.L_f, ex.gamma
    for i in range(1, ex.N + 1):
        r = g * sum(lf**j for j in range(i))
        s = arb_sign(ex.theta_bar - r)
        if s is None:
            return fails(f"sign of theta_bar - r_{i} undecided at the working precision", "a decidable bound")
        if s < 0:
            return fails(
                f"r_{i} = {r} > theta_bar = {ex.theta_bar}: no pitch theta has "
                f"|theta + t| <= theta_bar for all |t| <= r_{i}, so X_{i} is empty and "
                "(9d) has no feasible point",
                "gamma (L_f^i - 1)/(L_f - 1) <= theta_bar",
                {"i": i, "r_i": r},
            )
    return held(f"r_N = {g * sum(lf**j for j in range(ex.N))} <= theta_bar")
