"""Theorem 3, Eq. (35), the chain after (36) as executable obligations, and where it breaks.

Proof (seed-paper.txt): Delta J = J*_N(k) - J*_N(k-1) (36) <= J~_N(k) - J*_N(k-1) (optimality, given
the candidate (18) is feasible: Theorem 2) and
  J~_N(k) - J*_N(k-1)
    = sum_{i=0}^{N-2} [L(x^(k+i|k), u*(k+i|k-1)) - L(x^(k+i|k-1), u*(k+i|k-1))]
      + L(x^(k+N-1|k), kappa(x^(k+N-1|k))) - L(x^(k-1|k-1), u*(k-1|k-1))
      + V(x^(k+N|k)) - V(x^(k+N-1|k-1))
   <= sum_{i=0}^{N-2} L_c L_f^i gamma - L(x^(k-1|k-1), u*(k-1|k-1))
      + [L(x^(k+N-1|k), kappa) + V(x^(k+N|k)) - V(x^(k+N-1|k))]          (<= 0 by (17))
      + [V(x^(k+N-1|k)) - V(x^(k+N-1|k-1))]                               (<= L_v L_f^{N-1} gamma)
so "from Lemma 2 and Assumption 3"
  Delta J <= [L_c (L_f^{N-1} - 1)/(L_f - 1) + L_v L_f^{N-1}] gamma - c ||x(k-1) - x_l||^2,
and J* is an ISS-Lyapunov function [27]; the error converges to D of (35).

Checked below: the bookkeeping, the one-step mismatch K dt of norm <= gamma and its propagation
(L_f^i by Property 1; exactly 1 for the model, whose pitch the disturbance never reaches), the
stage-cost increments, the sum and the geometric-sum identity, the region D. The gaps, exhibited
exactly: the terminal step is (17) at x^(k+N-1|k), and (17) fails on Phi
(test_proof_eq20_21.py). In the chain's own situation (the previous plan ends at x_l on the first
leg, pitch 0) the shifted plan ends at e = (0, w dt, 0), off the cone of (22), where the bracket
equals q2 w^2 dt^2 > 0: the chain needs an extra non-negative term that (35) leaves out, so (35)
is not what the chain proves. With w = w_bar the point leaves Phi (gamma = 2 > eps) and (16),
(17) do not apply at all; the V mismatch there (2) exceeds the structural L_v gamma_R. On the
preset, D's radius (21701 m literal, 440 m structural) is far beyond the arrival radius R_d = 5 m
whatever eps is (mu >= 1600 m from the mission's start alone), and the literal D is larger than
the workspace bound mu: vacuous.
"""

from __future__ import annotations

import pytest
import sympy as sp

from rnmpc_verify import load_preset, model
from rnmpc_verify.theory import eq20, lemma2, theorem3
from rnmpc_verify.theory.common import mu_workspace
from rnmpc_verify.theory.eq23 import terminal_parameters
from rnmpc_verify.theory.lemma1 import tightening_radii

ex, ez, eth = lemma2.E_SYM
E = sp.Matrix(lemma2.E_SYM)
xs, zs, th = model.X_SYM
w, dt = model.W_SYM, model.DT_SYM
GAMMA, C, LC, LV, LF, N = (theorem3.GAMMA, theorem3.C, theorem3.LC, theorem3.LV, theorem3.LF,
                           theorem3.N)
I_ = sp.Symbol("i", integer=True, nonnegative=True)


def exact(v: float) -> sp.Rational:
    return sp.Rational(repr(float(v)))


def preset_weights() -> tuple[sp.Matrix, sp.Matrix, sp.Matrix]:
    return tuple(sp.Matrix(m.shape[0], m.shape[1], lambda i, j: exact(m[i, j]))
                 for m in load_preset().mpc.weights())


def preset_delta() -> sp.Expr:
    """Delta(e, theta) of (17)/(20) derived with the preset's weights, gains and dt."""
    d = load_preset()
    q, r, p = preset_weights()
    return eq20.decrease_expr(q, r, p).subs({eq20.K1: exact(d.terminal.k1),
                                              eq20.K2: exact(d.terminal.k2), dt: exact(d.mpc.dt)})


def generic_branch(total: sp.Expr) -> sp.Expr:
    """The L_f != 1 branch of a sum sympy evaluated as a Piecewise."""
    folded = sp.piecewise_fold(total)
    assert isinstance(folded, sp.Piecewise)
    return next(expr for expr, cond in folded.args if cond == sp.true)


def test_chain_bookkeeping() -> None:
    """J~(k) - J*(k-1) regroups exactly into the chain's terms: J*(k-1)'s stage j = i+1 (time
    k-1+j = k+i, input u*(k+i|k-1)) is paired with J~(k)'s stage i, which has the same input by
    (18), so (15) applies to each increment; J*(k-1)'s stage 0 is left over (Lemma 2's lower
    bound), and V(x^(k+N-1|k)) is added and subtracted."""
    n = load_preset().mpc.horizon
    a = sp.symbols(f"A0:{n}")  # L(x^(k+i|k), u~(k+i|k))
    b = sp.symbols(f"B0:{n}")  # L(x^(k-1+j|k-1), u*(k-1+j|k-1))
    v_new, v_old, v_mid = sp.symbols("V_new V_old V_mid")
    j_cand = sum(a) + v_new
    j_prev = sum(b) + v_old
    chain = (sum(a[i] - b[i + 1] for i in range(n - 1)) - b[0] + a[n - 1]
             + (v_new - v_mid) + (v_mid - v_old))
    assert sp.expand(j_cand - j_prev - chain) == 0


def test_shifted_plans_differ_by_one_disturbance_step() -> None:
    """x^(k|k) - x^(k|k-1) = x_k - f(x_{k-1}, u) = K dt, of norm |w| dt <= gamma; with the same
    inputs afterwards Property 1 gives ||delta_i|| <= L_f^i gamma = 2 * 21^i on the preset. For
    the model the propagation is exact and the factor is 1: a mismatch with no pitch part
    (K has none) is carried unchanged, f(x + delta, u) - f(x, u) = delta."""
    kdt = model.euler_step() - model.nominal_map()
    assert sp.simplify(kdt - model.underactuated() * dt) == sp.zeros(3, 1)
    assert sp.simplify(sum(e**2 for e in kdt) - (w * dt) ** 2) == 0
    d1, d2 = sp.symbols("d1 d2", real=True)
    f = model.nominal_map()
    shifted = f.subs({xs: xs + d1, zs: zs + d2}, simultaneous=True)
    assert sp.expand(shifted - f) == sp.Matrix([d1, d2, 0])
    d = load_preset()
    lit = tightening_radii(d, "literal").growth
    assert [exact(g) * exact(d.gamma) for g in lit] == [2 * 21**i for i in range(d.mpc.horizon + 1)]
    assert all(g == 1 for g in tightening_radii(d, "structural").growth)


def test_terminal_step_is_the_left_side_of_17() -> None:
    """L(x^, kappa(x^)) + V(f(x^, kappa)) - V(x^) at x^ = x^(k+N-1|k) (x^(k+N|k) = f(x^, kappa) by
    (18)) is exactly Delta(e) of (17)/(20) at e = x^ - x_l."""
    q, r, p = lemma2.weight_symbols()
    term = (lemma2.stage_cost(q, r, E, eq20.kappa()) + lemma2.terminal_cost(p, eq20.next_error())
            - lemma2.terminal_cost(p, E))
    assert sp.expand(term - eq20.decrease_expr(q, r, p)) == 0


def _chain_situation(w_dt: sp.Expr) -> dict[sp.Symbol, sp.Expr]:
    """The previous plan ends at x_l of leg 1 (theta_l = 0) at pitch 0, and w acts at pitch 0:
    the shifted plan ends at e = K dt = (0, w dt, 0) (carried unchanged, see above)."""
    d = load_preset()
    assert d.mission.reference_pitches()[0] == 0
    kdt = (model.underactuated() * dt).subs({th: 0})
    assert sp.simplify(kdt - sp.Matrix([0, w * dt, 0])) == sp.zeros(3, 1)
    e = kdt.subs(w * dt, w_dt)
    return {ex: e[0], ez: e[1], eth: e[2], th: 0}


def test_terminal_step_is_positive_in_the_chains_own_situation() -> None:
    """x_l is in X_terminal (V = 0 <= eps_f; (22) read as 2|e_z| <= |e_x|, x - x_l <= 0, theta = 0).
    With |w| dt = eps the shifted end point e = (0, eps, 0) is in Phi but off the cone, and the
    bracket the chain bounds by 0 equals q2 eps^2 = 3/50 eps^2 > 0 (exact, preset): Delta J's
    bound gains a term (35) omits."""
    d = load_preset()
    eps = exact(terminal_parameters(d, "literal").epsilon)
    sub = _chain_situation(eps)
    assert sum(sub[s] ** 2 for s in lemma2.E_SYM) == eps**2  # on the boundary of Phi
    assert 2 * abs(sub[ez]) > abs(sub[ex])  # off the cone of (22)
    value = preset_delta().subs(sub)
    assert value == sp.Rational(3, 50) * eps**2 and value > 0


def test_V_mismatch_bound_needs_the_point_in_phi() -> None:
    """(16): |V(x^(k+N-1|k)) - V(x^(k+N-1|k-1))| <= L_v ||delta_{N-1}|| <= L_v L_f^{N-1} gamma,
    with L_v = 2 eps lambda_max(P), only for both points in Phi. In the situation above with
    w = w_bar: e = (0, 2, 0), ||e|| = 2 > eps (outside Phi), and the mismatch V(e) - V(0) = 2
    exceeds the structural bound L_v gamma_R = 2 eps (the literal 2 eps 21^4 hides it)."""
    d = load_preset()
    _, _, p = preset_weights()
    eps = exact(terminal_parameters(d, "structural").epsilon)
    gamma = exact(d.gamma)
    sub = _chain_situation(gamma)
    e = sp.Matrix([sub[s] for s in lemma2.E_SYM])
    assert (e.T * e)[0] > eps**2
    mismatch = lemma2.terminal_cost(p, e) - lemma2.terminal_cost(p, sp.zeros(3, 1))
    lv = 2 * eps * max(p.eigenvals())
    assert lemma2.cost_constants(d, "structural").L_v(float(eps)) == pytest.approx(float(lv))
    g = exact(tightening_radii(d, "structural").growth[d.mpc.horizon - 1])
    assert mismatch == 2 and mismatch > lv * g * gamma


def test_sum_gives_the_coefficient_of_35_and_D() -> None:
    """sum_{i<=N-2} L_c L_f^i gamma + L_v L_f^{N-1} gamma = c * rho_D^2 of (35) (L_f != 1), and
    the bound Delta J <= that - c||e||^2 is negative exactly outside D = {||e||^2 <= rho_D^2}."""
    stages = generic_branch(sp.Sum(LC * LF**I_ * GAMMA, (I_, 0, N - 2)).doit())
    coef = stages + LV * LF ** (N - 1) * GAMMA
    assert sp.simplify(coef - C * theorem3.symbolic()) == 0
    r2 = sp.Symbol("r2", positive=True)
    sol = sp.solve(coef - C * r2, r2)
    assert len(sol) == 1 and sp.simplify(sol[0] - theorem3.symbolic()) == 0


def test_geometric_sum_identity() -> None:
    """sum_{i<N-1} L_f^i = (L_f^{N-1} - 1)/(L_f - 1) exactly: the closed form S(n) = (L_f^n - 1)/
    (L_f - 1) has S(0) = 0 and S(n+1) - S(n) = L_f^n; sympy's sum agrees; preset: 1 + 21 + 441 +
    9261 = 9724 = (21^4 - 1)/20, and theorem3 uses S = 9724."""
    n = sp.Symbol("n", integer=True, nonnegative=True)
    closed = (LF**n - 1) / (LF - 1)
    assert closed.subs(n, 0) == 0
    assert sp.simplify(closed.subs(n, n + 1) - closed - LF**n) == 0
    branch = generic_branch(sp.Sum(LF**I_, (I_, 0, N - 2)).doit())
    assert sp.simplify(branch - (LF ** (N - 1) - 1) / (LF - 1)) == 0
    d = load_preset()
    lf, h = sp.Integer(21), d.mpc.horizon
    assert sum(lf**i for i in range(h - 1)) == (lf ** (h - 1) - 1) / (lf - 1) == 9724
    eps = terminal_parameters(d, "literal").epsilon
    assert theorem3.radius(d, "literal", eps)["S"] == 9724


@pytest.mark.parametrize("reading", ["literal", "structural"])
def test_region_D_on_the_preset_versus_the_arrival_radius(reading: str) -> None:
    """rho_D^2 = (gamma/c)[2 mu lambda_max(Q) S + 2 eps lambda_max(P) g_{N-1}], exact with the
    toolkit's mu (workspace) and eps (its fallback: no admissible eps exists, Theorem 2). rho_D >
    R_d = 5 m; even the L_c term alone exceeds R_d^2 for every mu >= 1600 m, the distance of
    the mission's start from the first waypoint, whatever eps. Literal: rho_D > mu (vacuous)."""
    d = load_preset()
    q, _, p = preset_weights()
    c, lam_q, lam_p = min(q.eigenvals()), max(q.eigenvals()), max(p.eigenvals())
    tr = tightening_radii(d, reading)
    g = [exact(v) for v in tr.growth]
    h = d.mpc.horizon
    s, gamma = sum(g[:h - 1]), exact(tr.position[1])
    eps_f = terminal_parameters(d, reading).epsilon
    eps, mu = sp.Rational(eps_f), sp.Rational(mu_workspace(d))
    rho2 = gamma / c * (2 * mu * lam_q * s + 2 * eps * lam_p * g[h - 1])
    v = theorem3.radius(d, reading, eps_f)
    assert v["radius_sq"] == pytest.approx(float(rho2), rel=1e-12)
    rd = exact(d.mission.arrival_radius)
    assert rho2 > rd**2

    (x0, z0, th0), (x1, z1) = d.mission.start, d.mission.waypoints[0]
    start_err = sp.Matrix([exact(x0) - exact(x1), exact(z0) - exact(z1),
                           exact(th0) - exact(d.mission.reference_pitches()[0])])
    mu_min = sp.sqrt((start_err.T * start_err)[0])
    assert mu_min == 1600 and mu >= mu_min
    lc_alone = gamma / c * 2 * mu_min * lam_q * s  # rho_D^2 >= this for every eps >= 0
    assert lc_alone == (38896 if reading == "literal" else 16) * 1600
    assert lc_alone > rd**2
    if reading == "literal":
        assert rho2 > mu**2
    else:
        assert rd**2 < rho2 < mu**2
