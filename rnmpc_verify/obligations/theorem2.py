"""Obligations of Theorem 2 (recursive feasibility, (34), proof deferred to [26]).

The argument of [26] (DIGEST.md section 5): given an optimal plan at k-1, the shifted candidate
(18) u(k+i|k) = u*(k+i|k-1), i <= N-2, completed by kappa at i = N-1, is feasible at k. Its
states differ from the old plan's by delta_i (the one-step disturbance K dt propagated by f);
the old states lie in X_{i+1} and X_{i+1} (+) B(L_f^i gamma) lies in X_i (Remark 3); the last
state x^(k+N-1|k) must be in Phi (so kappa is admissible and Theorem 1 applies) and its
successor in X_terminal; (34) is the margin that makes V's mismatch fit.

Let x_T = x^(k+N-1|k-1) (the old terminal state, in X_terminal), delta = x^(k+N-1|k) - x_T.
"""

from __future__ import annotations

import sympy as sp

from .. import model
from .core import Exact, Outcome, arb_sign, fails, held, not_applicable, obligation, to_arb

__all__: list[str] = []

_X, _Z, _TH = model.X_SYM


def shifted_end(ex: Exact) -> tuple[sp.Expr, tuple[sp.Expr, sp.Expr, sp.Expr]] | None:
    """The chain's own situation: the old plan ends at x_l of leg 1 (e = 0, in X_terminal) at
    pitch theta_1, and one heave step w dt = min(gamma, eps/2) acts there; delta = K dt is
    carried unchanged by f (theorem2.shifted_states). Returns (theta, e) or None when gamma = 0."""
    eps = ex.epsilon
    if ex.gamma == 0 or eps is None:
        return None
    theta = ex.leg_pitches()[0]
    wdt = min(ex.gamma, eps / 2)
    kdt = model.underactuated().subs({_TH: theta, model.W_SYM: wdt / ex.dt, model.DT_SYM: ex.dt})
    return theta, (kdt[0], kdt[1], kdt[2])


@obligation("theorem2.shifted_states", "Theorem 2", "(18), Remark 3", for_all=True)
def t2_shifted(ex: Exact) -> Outcome:
    """Shifted states differ from the old plan's by K dt carried by f: <= L_f^i gamma, in X_i (18)."""
    kdt = model.euler_step() - model.nominal_map()
    if sp.expand(kdt - model.underactuated() * model.DT_SYM) != sp.zeros(3, 1):
        return fails("x_k - f(x_{k-1}, u) is not K dt", "the plant (4)")
    d1, d2 = sp.symbols("d1 d2", real=True)
    f = model.nominal_map()
    moved = sp.expand(f.subs({_X: _X + d1, _Z: _Z + d2}, simultaneous=True) - f)
    if moved != sp.Matrix([d1, d2, 0]):
        return fails(f"f(x + delta, u) - f(x, u) = {moved.T}, not delta", "f affine in position")
    if not (ex.L_f >= 1):
        return fails(f"L_f = {ex.L_f} < 1", "L_f >= 1")
    return held(
        "K dt has no pitch part and f carries a position offset unchanged, so "
        f"||delta_i|| = ||K dt|| <= gamma = {ex.gamma} <= L_f^i gamma"
    )


@obligation("theorem2.kappa_in_U", "Theorem 2", "(14), (19), Assumption 2")
def t2_kappa(ex: Exact) -> Outcome:
    """The candidate's last input kappa(x) = K(x - x_l) lies in U for every x in Phi."""
    eps = ex.epsilon
    if eps is None:
        return not_applicable("no eps exists for the design (eq23)")
    k1, k2 = ex.k1, ex.k2
    # over ||e|| <= eps: u = k1 e_x ranges over [-|k1| eps, |k1| eps], q over [-|k2| eps, |k2| eps]
    if not (abs(k1) * eps <= ex.u_max):
        return fails(
            f"|k1| eps = {abs(k1) * eps} > u_bar", "eps <= u_bar/|k1|", {"e": (sp.sign(k1) * eps, 0, 0)}
        )
    if arb_sign(ex.q_max - abs(k2) * eps) == -1:
        return fails(
            f"|k2| eps = {abs(k2) * eps} > q_bar = {ex.q_max}",
            "eps <= q_bar/|k2|",
            {"e": (0, 0, sp.sign(k2) * eps)},
        )
    low = -abs(k1) * eps
    if low >= ex.u_min:
        return held("|u| <= |k1| eps, |q| <= |k2| eps inside U, and -|k1| eps >= u_min")
    e = (-sp.sign(k1) * eps, 0, 0) if k1 != 0 else (0, 0, 0)
    return fails(
        f"e = {e} in Phi gives u = k1 e_x = {low} < u_min = {ex.u_min}",
        "kappa(Phi) in U: u >= u_min (the sign half of (22), x - x_l <= 0, is not part of Phi)",
        {"e": e, "u": low},
    )


@obligation("theorem2.shifted_end_in_phi", "Theorem 2", "(16), Assumption 2")
def t2_end_phi(ex: Exact) -> Outcome:
    """x^(k+N-1|k) = x_T + delta lies in Phi for every x_T in X_subterminal and ||delta|| <= gamma."""
    eps, eps_f = ex.epsilon, ex.epsilon_f
    if eps is None or eps_f is None:
        return not_applicable("no eps, eps_f exist for the design (eq23)")
    lam = ex.lam_min(ex.P)
    if ex.gamma > eps:
        theta = ex.leg_pitches()[0]
        e = model.underactuated().subs({_TH: theta, model.W_SYM: ex.w_max}) * ex.dt
        return fails(
            f"x_T = x_l (in X_terminal) and delta = K dt at w = w_bar give ||e|| = "
            f"gamma = {ex.gamma} > eps = {eps}: the point leaves Phi, where (16) and "
            "kappa's admissibility no longer apply",
            "gamma <= eps - sup_{X_subterminal} ||e|| (no such margin in (34))",
            {"e": tuple(e), "theta": theta},
        )
    # sup ||x_T - x_l|| over {V <= eps_f} is sqrt(eps_f/lambda_min(P)): compare squares
    room = eps - ex.gamma
    if eps_f / lam <= room**2:
        return held(f"sqrt(eps_f/lambda_min(P)) + gamma <= eps: {eps_f / lam} <= {room**2}")
    return fails(
        f"sup ||x_T - x_l|| + gamma = sqrt({eps_f / lam}) + {ex.gamma} > eps = {eps}",
        "a margin eps - sqrt(eps_f/lambda_min(P)) >= gamma",
    )


@obligation("theorem2.shifted_end_in_22", "Theorem 2", "(22), Theorem 1")
def t2_end_22(ex: Exact) -> Outcome:
    """Theorem 1 applies at x^(k+N-1|k): the shifted end point satisfies (22)."""
    sit = shifted_end(ex)
    if sit is None:
        if ex.epsilon is None:
            return not_applicable("no eps exists for the design (eq23)")
        return held("gamma = 0: the shifted end point is the old terminal state, in X_terminal")
    theta, e = sit
    g = (4 * e[1] ** 2 - e[0] ** 2, -theta * e[1], e[0], theta**2 - ex.theta_t**2)
    names = ("2|e_z| <= |e_x|", "-theta e_z <= 0", "e_x <= 0", "|theta| <= theta_T")
    for name, gi in zip(names, g, strict=False):
        if arb_sign(gi) == 1:
            eps = ex.epsilon
            assert eps is not None  # shifted_end returned a situation, so eps exists
            return fails(
                f"old plan ends at x_l (in X_terminal) on leg 1; one heave step "
                f"w dt = {min(ex.gamma, eps / 2)} moves it to e = K dt, which "
                f"breaks {name} ({float(to_arb(gi).mid()):.6g} > 0): Theorem 1 does "
                "not cover the candidate's last step",
                "X_terminal robust to one disturbance step (an inner set, as [26] has with alpha_v < alpha)",
                {"e": e, "theta": theta},
            )
    return fails(
        "the exhibit tried satisfies (22), but nothing in the proof shows it for every shifted end point",
        "X_terminal robust to one disturbance step",
    )


def _rhs(ex: Exact, eps: sp.Expr, eps_f: sp.Expr) -> sp.Expr:
    """(lambda_P eps^2 - eps_f) / (L_v L_f^{N-1}) with L_v = 2 eps lambda_P."""
    lam = ex.lam_max(ex.P)
    return (lam * eps**2 - eps_f) / (2 * eps * lam * ex.L_f ** (ex.N - 1))


@obligation("theorem2.eq34", "Theorem 2", "(34)")
def t2_eq34(ex: Exact) -> Outcome:
    """gamma <= (lambda_P eps^2 - eps_f) / (L_v L_f^{N-1}) at the design's eps, eps_f."""
    eps, eps_f = ex.epsilon, ex.epsilon_f
    if eps is None or eps_f is None:
        return not_applicable("no eps, eps_f exist for the design (eq23)")
    rhs = _rhs(ex, eps, eps_f)
    if ex.gamma <= rhs:
        return held(f"gamma = {ex.gamma} <= {rhs}")
    return fails(
        f"gamma = {ex.gamma} > right side {float(rhs):.6g} (exact {rhs})",
        "a disturbance bound within the terminal margin (34)",
        {"epsilon": eps, "epsilon_f": eps_f},
    )


@obligation("theorem2.eq34_satisfiable", "Theorem 2", "(23), (34)")
def t2_sat(ex: Exact) -> Outcome:
    """(34) holds for some eps within Assumption 2's magnitude bounds and eps_f in (23)."""
    lam, c = ex.lam_max(ex.P), ex.lam_min(ex.Q)
    caps = [ex.theta_bar - max(abs(t) for t in ex.leg_pitches())]
    if ex.k2 != 0:
        caps.append(ex.q_max / abs(ex.k2))
    if ex.k1 != 0:
        caps.append(ex.u_max / abs(ex.k1))
    e_max = caps[0]
    for cap in caps[1:]:
        s = arb_sign(cap - e_max)
        if s is None:
            return fails("cannot order the bounds on eps", "a decidable bound")
        if s < 0:
            e_max = cap
    # eps_f at its lowest (23) value (lambda_P - c) eps^2 makes the right side c eps/(2 lambda_P g),
    # increasing in eps: the largest admissible eps is the best case
    best = c * e_max / (2 * lam * ex.L_f ** (ex.N - 1))
    s = arb_sign(best - ex.gamma)
    if s is None:
        return fails("sign undecided at the working precision", "a decidable bound")
    if s >= 0:
        return held(
            f"at eps = {e_max} (the largest eps with |kappa| within U's magnitudes and "
            f"Phi within theta_bar): c eps/(2 lambda_P L_f^(N-1)) >= gamma = {ex.gamma}"
        )
    return fails(
        f"even at the largest admissible eps = {e_max} the right side is "
        f"{float(to_arb(best).mid()):.6g} < gamma = {ex.gamma}: no eps satisfies (34)",
        "gamma <= c eps_max / (2 lambda_P L_f^(N-1))",
        {"epsilon_max": e_max, "rhs_max": best},
    )


@obligation("theorem2.fixed_target", "Theorem 2", "premise of [26]")
def t2_target(ex: Exact) -> Outcome:
    """[26] proves feasibility for a fixed target x_l and a fixed X; here x_l and X change."""
    n = len(ex.waypoints)
    why = [
        "X changes while the vehicle moves: the sonar adds obstacle circles (26)-(29) to (32), "
        "and a candidate feasible for the old X need not be for the new one"
    ]
    if n > 1:
        why.insert(
            0,
            f"x_l switches {n - 1} times (at each waypoint reached): the candidate (18) "
            "is built for the old target",
        )
    return fails("; ".join(why), "a fixed x_l and X, or an argument across each change", {"waypoints": n})
