"""Obligations of Theorem 3 (ISS, (35)) and the Delta J chain after (36).

Chain (seed paper): Delta J = J*(k) - J*(k-1) <= J~(k) - J*(k-1)
  = sum_{i<=N-2} [L(x^(k+i|k), u*(k+i|k-1)) - L(x^(k+i|k-1), u*(k+i|k-1))]
    - L(x^(k-1|k-1), u*(k-1|k-1))
    + [L(x^(k+N-1|k), kappa) + V(x^(k+N|k)) - V(x^(k+N-1|k))]            (<= 0 by (17))
    + [V(x^(k+N-1|k)) - V(x^(k+N-1|k-1))]                                 (<= L_v L_f^{N-1} gamma)
  <= [L_c (L_f^{N-1} - 1)/(L_f - 1) + L_v L_f^{N-1}] gamma - c ||x(k-1) - x_l||^2.
"""

from __future__ import annotations

import sympy as sp

from ..theory import eq20
from ..theory import theorem3 as th3
from .core import Exact, Outcome, arb_sign, fails, held, obligation, to_arb
from .theorem1 import delta
from .theorem2 import shifted_end

__all__: list[str] = []

_I = sp.Symbol("i", integer=True, nonnegative=True)


@obligation("theorem3.bookkeeping", "Theorem 3", "(36)", for_all=True)
def t3_book(ex: Exact) -> Outcome:
    """J~(k) - J*(k-1) regroups exactly into the chain's terms after (36) (stages paired by (18))."""
    n = ex.N
    a = sp.symbols(f"A0:{n}")  # L(x^(k+i|k), u~(k+i|k))
    b = sp.symbols(f"B0:{n}")  # L(x^(k-1+j|k-1), u*(k-1+j|k-1))
    v_new, v_old, v_mid = sp.symbols("V_new V_old V_mid")
    chain = sum(a[i] - b[i + 1] for i in range(n - 1)) - b[0] + a[n - 1] + (v_new - v_mid) + (v_mid - v_old)
    if sp.expand(sum(a) + v_new - sum(b) - v_old - chain) == 0:
        return held(f"the regrouping is an identity for N = {n}")
    return fails("the regrouping does not reduce", "the shift (18)")


@obligation("theorem3.stage_domain", "Theorem 3", "(15)")
def t3_domain(ex: Exact) -> Outcome:
    """(15) bounds each stage increment only where ||x^ - x_l|| <= mu; the OCP keeps x^ there."""
    (x0, x1), (z0, z1) = ex.workspace
    legs = list(zip(ex.waypoints, ex.leg_pitches(), strict=False))
    mu2 = None
    for (xl, zl), thl in legs:  # mu^2 of the workspace: the toolkit's mu, recomputed exactly
        dx, dz = max(abs(xl - x0), abs(x1 - xl)), max(abs(zl - z0), abs(z1 - zl))
        m = dx**2 + dz**2 + (ex.theta_bar + abs(thl)) ** 2
        mu2 = m if mu2 is None or arb_sign(m - mu2) == 1 else mu2
    step = ex.u_max * ex.dt
    for x in (x0, x1):
        for z in (z0, z1):
            for th in (ex.theta_bar, -ex.theta_bar):
                xn, zn = x + step * sp.cos(th), z - step * sp.sin(th)
                for (xl, zl), thl in legs:
                    e2 = (xn - xl) ** 2 + (zn - zl) ** 2 + (th - thl) ** 2
                    if arb_sign(e2 - mu2) == 1:
                        return fails(
                            f"from the workspace corner ({x}, {z}) at pitch {th}, one step at "
                            f"u_bar gives a predicted state with ||x^ - x_l||^2 = "
                            f"{float(to_arb(e2).mid()):.6g} > mu^2 = "
                            f"{float(to_arb(mu2).mid()):.6g}: (9) has no workspace constraint",
                            "predictions kept where ||x - x_l|| <= mu (a workspace row in X)",
                            {"state": (x, z, th), "x_hat_1": (xn, zn, th)},
                        )
    return fails(
        "(9) has no workspace constraint, so nothing keeps the predictions within mu of "
        "x_l (no exhibit among the workspace corners)",
        "predictions kept where ||x - x_l|| <= mu (a workspace row in X)",
    )


@obligation("theorem3.terminal_bracket", "Theorem 3", "(17), (36)")
def t3_bracket(ex: Exact) -> Outcome:
    """The bracket L(x^, kappa) + V(f(x^, kappa)) - V(x^) at x^ = x^(k+N-1|k) is <= 0 by (17)."""
    sit = shifted_end(ex)
    if sit is None:
        if ex.epsilon is None:
            return fails(
                "no eps exists for the design: Phi and (17) are undefined", "Assumption 2 (an admissible eps)"
            )
        # gamma = 0: x^(k+N-1|k) is the old terminal state, in Phi and (22), where the bracket
        # is (20) <= 0 exactly when Theorem 1's steps for (20) <= 0 hold
        from . import theorem1 as t1

        steps = (t1.t1_eq20, t1.t1_first, t1.t1_second, t1.t1_cross, t1.t1_cone, t1.t1_theta_cross)
        bad = [f.__name__ for f in steps if f(ex).status != "held"]
        if not bad:
            return held(
                "gamma = 0: the shifted end point is the old terminal state, in Phi and "
                "(22), where Theorem 1's steps give (20) <= 0"
            )
        return fails(
            f"gamma = 0, but (20) <= 0 on Phi and (22) is not shown ({', '.join(bad)})",
            "Theorem 1's steps for (20) <= 0",
        )
    theta, e = sit
    from ..theory.lemma2 import E_SYM

    val = delta(ex).subs(
        {E_SYM[0]: e[0], E_SYM[1]: e[1], E_SYM[2]: e[2], eq20.THETA: theta}, simultaneous=True
    )
    s = arb_sign(val)
    if s == 1:
        return fails(
            f"in the chain's own situation (old plan ends at x_l, one heave step) the "
            f"bracket equals Delta(e) = {float(to_arb(val).mid()):.6g} > 0: (17) fails "
            "at the shifted end point, which is in Phi but off the cone of (22)",
            "(17) on all of Phi (Assumption 3); (20) gives it only on (22)",
            {"e": e, "theta": theta, "bracket": sp.nsimplify(val)},
        )
    if s is None:
        return fails("sign of the bracket undecided", "a decidable bound")
    return fails(
        "the bracket is <= 0 at the exhibit tried, but (17) is not shown at every "
        "shifted end point (they need not satisfy (22))",
        "(17) on all of Phi (Assumption 3)",
    )


@obligation("theorem3.coefficient", "Theorem 3", "(35)", for_all=True)
def t3_coef(ex: Exact) -> Outcome:
    """sum_{i<=N-2} L_c L_f^i gamma + L_v L_f^{N-1} gamma = c rho_D^2 of (35) (geometric sum)."""
    lf = ex.L_f
    if lf == 1:
        return fails("L_f = 1: (35) divides by L_f - 1 = 0", "L_f > 1")
    lc, lv, c = sp.symbols("L_c L_v c", positive=True)
    n = ex.N
    lhs = sum(lc * lf**i * ex.gamma for i in range(n - 1)) + lv * lf ** (n - 1) * ex.gamma
    printed = th3.symbolic().subs(
        {th3.GAMMA: ex.gamma, th3.LF: lf, th3.N: n, th3.LC: lc, th3.LV: lv, th3.C: c}
    )
    if sp.simplify(lhs - c * printed) == 0:
        return held(f"identity for N = {n}, L_f = {lf}: sum L_f^i = {(lf ** (n - 1) - 1) / (lf - 1)}")
    return fails(f"residual {sp.simplify(lhs - c * printed)}", "the geometric sum")
