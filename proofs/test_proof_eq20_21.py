"""Eqs. (20)-(21) and Assumption 3, the paper's derivation as executable obligations.

Derivation (seed-paper.txt, after (19)): with kappa(x) = K (x - x_l), K = [[k1,0,0],[0,0,k2]],
k1, k2 < 0 and P = diag{0.5, 0.5, 0.5}, "we calculate"
  V(f(x, kappa)) - V(x) + L(x, kappa)
    = (1/2 k1^2 dt^2 + q1 + r1 k1^2 + cos(theta) dt k1) e_x^2
      + (1/2 k2^2 dt^2 + q3 + r2 k2^2 + dt k2) e_theta^2 - sin(theta) k1 dt e_x e_z + q2 e_z^2 (20),
then selects gains with
  1/2 k1^2 dt^2 + q1 + r1 k1^2 + cos(theta) dt k1 + q2 <= 0,
  1/2 k2^2 dt^2 + q3 + r2 k2^2 + dt k2 <= 0                                           (21)
and the terminal inequalities (22), and concludes "(20) can satisfy Assumption 3", which
asks (17) V(f(x, kappa)) - V(x) + L(x, kappa) <= 0 for all x in Phi = {||x - x_l|| <= eps}.

Checked below: (20) is derived from the model (eq20.decrease_expr) and equals the printed form
exactly for P = I/2 only (other P change the e_x^2 and cross coefficients and, off the diagonal,
add e_theta cross terms (21) does not cover); (21) are the e_x^2 (with q2 e_z^2 moved over by the
cone) and e_theta^2 coefficients, worst at |theta| = pi/4 for k1 < 0, and hold on the preset
there. Assumption 3 on the ball Phi is refuted: the e_z^2 coefficient of (20) is q2 > 0 whatever
the gains, so (17) fails at every e = (0, e_z, 0) != 0 of Phi, off the cone of (22); the preset
exhibit is exact. (17) can hold at best on Phi intersected with (22), which is what Theorem 1
uses; test_proof_theorem3.py follows the consequence into the chain after (36).
"""

from __future__ import annotations

import math

import pytest
import sympy as sp

from rnmpc_verify import load_preset, model
from rnmpc_verify.theory import eq20, eq21, lemma2
from rnmpc_verify.theory.common import pythagoras
from rnmpc_verify.theory.eq23 import terminal_parameters

ex, ez, eth = lemma2.E_SYM
E = sp.Matrix(lemma2.E_SYM)
th, k1, k2, dt = eq20.THETA, eq20.K1, eq20.K2, model.DT_SYM
u, q = model.U_SYM
_C, _S = sp.symbols("C S", real=True)


def preset_subs() -> dict[sp.Symbol, sp.Rational]:
    """The preset's weights (exact decimals), gains and dt for the symbols of eq20/eq21."""
    d = load_preset()
    out = {s: sp.Rational(repr(v)) for s, v in zip(lemma2.weight_args(), lemma2.weight_values(d))}
    out.update({k1: sp.Rational(repr(d.terminal.k1)), k2: sp.Rational(repr(d.terminal.k2)),
                dt: sp.Rational(repr(d.mpc.dt))})
    return out


def test_next_error_is_the_model_step_under_kappa() -> None:
    """e+ = e + dt J(theta, kappa(e)) with J of (3): the only model fact (20) uses."""
    step = E + dt * model.actuated().subs({u: k1 * ex, q: k2 * eth})
    assert sp.expand(eq20.next_error() - step) == sp.zeros(3, 1)


def test_20_is_the_derived_decrease_for_P_half_identity() -> None:
    """For P = I/2: V(e+) - V(e) = dt e.J + dt^2/2 ||J||^2, and with L added it equals the
    printed (20) exactly (for symbolic diagonal Q, R, gains, dt and theta)."""
    j = model.actuated().subs({u: k1 * ex, q: k2 * eth})
    half = sp.eye(3) / 2
    dv = lemma2.terminal_cost(half, eq20.next_error()) - lemma2.terminal_cost(half, E)
    assert sp.expand(dv - dt * (E.T * j)[0] - dt**2 / 2 * (j.T * j)[0]) == 0
    assert eq20.identity_residual() == 0


def test_20_changes_with_P_and_holds_only_at_P_half_identity() -> None:
    """Delta is affine in P: Delta(P) - Delta(I/2) = V_{P - I/2}(e+) - V_{P - I/2}(e). For
    diagonal P the printed (20) is exact iff p1 = p2 = p3 = 1/2 (the residual's coefficients,
    as a polynomial in cos, sin, dt, k1, k2 after sin^2 = 1 - cos^2, vanish only there); the
    preset's P is I/2."""
    qd, rd = sp.symbols("q1:4", real=True), sp.symbols("r1:3", real=True)
    p = sp.symbols("p1:4", real=True)
    pm = sp.diag(*p)
    d_p = eq20.decrease_expr(sp.diag(*qd), sp.diag(*rd), pm)
    d_half = eq20.decrease_expr(sp.diag(*qd), sp.diag(*rd), sp.eye(3) / 2)
    shift = pm - sp.eye(3) / 2
    assert sp.expand(d_p - d_half - lemma2.terminal_cost(shift, eq20.next_error())
                     + lemma2.terminal_cost(shift, E)) == 0
    # sin^2 = 1 - cos^2 first, so that the coefficients in (cos, sin) are unique
    resid = pythagoras(d_p - eq20.printed_expr(qd, rd)).subs({sp.cos(th): _C, sp.sin(th): _S})
    coeffs = sp.Poly(resid, ex, ez, eth, _C, _S, dt, k1, k2).coeffs()
    assert sp.solve(coeffs, p, dict=True) == [{pi: sp.Rational(1, 2) for pi in p}]
    _, _, pp = load_preset().mpc.weights()
    assert sp.Matrix(3, 3, lambda i, j: sp.Rational(repr(float(pp[i, j])))) == sp.eye(3) / 2


def test_20_off_diagonal_weights_add_e_theta_cross_terms() -> None:
    """With a full P (or Q), Delta has e_z e_theta and e_x e_theta terms that (21)-(22) do not
    control; they vanish when the off-diagonal weights do."""
    _, _, co = eq21.symbolic("structural")
    q_s, r_s, p_s = lemma2.weight_symbols()
    off = {m[i, j]: 0 for m in (q_s, r_s, p_s) for i in range(m.rows) for j in range(i + 1, m.cols)}
    for name in ("xt", "zt"):
        assert sp.expand(co[name]) != 0
        assert sp.expand(co[name].subs(off)) == 0


def test_21_collects_the_coefficients_once_the_cone_moves_q2_over() -> None:
    """(20) = first e_x^2 + second e_theta^2 + cross e_x e_z + q2 (e_z^2 - e_x^2); with the cone
    read as |e_z| <= |e_x| (e_x^2 = e_z^2 + s, s >= 0; (22) gives the stronger 2|e_z| <= |e_x|)
    the last term is <= 0, the cross term is <= 0 by (22) (test_proof_theorem1), so (21) makes
    (20) <= 0 on (22)."""
    first, second, co = eq21.symbolic("literal")
    q2 = co["zz"]
    q_s = lemma2.weight_symbols()[0]
    assert q2 == q_s[1, 1]
    r_s = lemma2.weight_symbols()[1]
    printed = eq20.printed_expr((q_s[0, 0], q_s[1, 1], q_s[2, 2]), (r_s[0, 0], r_s[1, 1]))
    assert sp.expand(printed - (first * ex**2 + second * eth**2 + co["xz"] * ex * ez
                                + q2 * (ez**2 - ex**2))) == 0
    qpos, s = sp.Symbol("q2", positive=True), sp.Symbol("s", nonnegative=True)
    assert sp.expand(qpos * (ez**2 - (ez**2 + s))).is_nonpositive


def test_21_worst_pitch_is_the_edge_of_22_for_negative_k1() -> None:
    """first(theta) is even, and d first/d theta = (-k1 dt) sin(theta): a positive factor for
    k1 < 0 times sin(theta), so first grows with |theta| and its max over |theta| <= pi/4 is at
    |theta| = pi/4 (cos = sqrt(2)/2). eq21 finds the same pitch."""
    first, _, _ = eq21.symbolic("literal")
    assert sp.expand(first.subs(th, -th) - first) == 0
    factor = sp.simplify(sp.diff(first, th) / sp.sin(th))
    kneg = sp.Symbol("kneg", negative=True)
    assert factor.subs(k1, kneg).is_positive
    res = eq21.evaluate(load_preset(), "literal")
    assert abs(res.values["theta_worst"]) == pytest.approx(math.pi / 4, rel=1e-15)


@pytest.mark.parametrize("reading", ["literal", "structural"])
def test_21_holds_on_the_preset_at_the_worst_pitch(reading: str) -> None:
    """Exact values at theta = pi/4: literal first = 6201/10000 - sqrt(2)/2 < 0 (as
    (6201/10000)^2 < 1/2), second = -4399/10000; structural first uses q2/4 (the 2|e_z| <= |e_x|
    cone) with the preset's P, still < 0."""
    first, second, _ = eq21.symbolic(reading)
    sub = preset_subs()
    f1 = sp.expand(first.subs(sub).subs(th, sp.pi / 4))
    f2 = sp.expand(second.subs(sub))
    if reading == "literal":
        assert f1 == sp.Rational(6201, 10000) - sp.sqrt(2) / 2
        assert sp.Rational(6201, 10000) ** 2 < sp.Rational(1, 2)
    assert f2 == sp.Rational(-4399, 10000)
    assert sp.N(f1, 50) < 0 and f2 < 0
    res = eq21.evaluate(load_preset(), reading)
    assert res.values["first_at_worst_pitch"] == pytest.approx(float(f1), rel=1e-12)
    assert res.values["second"] == pytest.approx(float(f2), rel=1e-12)


def test_assumption3_fails_on_the_ball_phi_off_the_cone() -> None:
    """The e_z^2 coefficient of the derived Delta is q2 for every P, gain and dt (e_z+ = e_z -
    dt k1 e_x sin(theta): V's e_z^2 terms cancel), so Delta(0, e_z, 0) = q2 e_z^2 > 0. Preset
    exhibit, exact: e = (0, eps, 0) with eps the eps the toolkit uses (||e|| = eps, so e in Phi;
    2|e_z| > |e_x| = 0, so e is off the cone of (22)) gives Delta = 3/50 eps^2 > 0."""
    q_s, r_s, p_s = lemma2.weight_symbols()
    _, _, co = eq21.symbolic("structural")
    assert sp.expand(co["zz"] - q_s[1, 1]) == 0

    d = load_preset()
    delta = eq20.decrease_expr(q_s, r_s, p_s).subs(preset_subs())
    on_axis = sp.expand(delta.subs({ex: 0, eth: 0}))
    assert on_axis == sp.Rational(3, 50) * ez**2  # theta-free: any pitch, any leg
    eps = sp.Rational(terminal_parameters(d, "literal").epsilon)
    point = {ex: 0, ez: eps, eth: 0}
    assert sum(v**2 for v in point.values()) <= eps**2
    assert 2 * abs(point[ez]) > abs(point[ex])
    value = delta.subs(point)
    assert value == sp.Rational(3, 50) * eps**2 and value > 0
