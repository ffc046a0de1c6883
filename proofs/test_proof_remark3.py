"""Remark 3, the tightened sets X_i = X ~ B_i, as executable obligations.

Remark 3 (seed-paper.txt, from [26]): "given X for actual system, X_i = X ~ B_i for actuated
system can be defined, where B_i := {x in R^3 : ||x|| <= gamma (L_f^i - 1)/(L_f - 1)}". The proofs
of [26] (DIGEST.md section 5) use it through the nesting X_{i+1} (+) B(L_f^i gamma) subset X_i:
the shifted predictions at k and k-1 differ by at most L_f^i gamma, which is the step between the
radii of B_{i+1} and B_i.

Checked below: the radii step is r_{i+1} - r_i = L_f^i gamma exactly (lemma1.radius_expr); the
nesting follows from the triangle inequality (itself from Lagrange's identity); the preset's
numbers. The gap, exhibited exactly: on the preset's literal reading r_1 = gamma = 2 > pi/4 =
theta_bar, so X_1 is empty in pitch (and so empty), (9d) cannot hold at i = 1, and the OCP has no
feasible point at any state: the nesting holds only as the empty set inside the empty set, and
Theorem 2's hypothesis "a feasible solution at the initial time" is never met. The structural
reading (the pitch is not reached by the disturbance) does not tighten the pitch at all.
"""

from __future__ import annotations

import pytest
import sympy as sp

from rnmpc_verify import load_preset
from rnmpc_verify.settings import FAILS
from rnmpc_verify.theory import property1, remark3
from rnmpc_verify.theory.common import gamma_expr
from rnmpc_verify.theory.lemma1 import radius_expr, tightening_radii

B = sp.Matrix(sp.symbols("b1:4", real=True))
C = sp.Matrix(sp.symbols("c1:4", real=True))


def _syms() -> dict[str, sp.Symbol]:
    return {s.name: s for s in radius_expr().free_symbols}


def test_radii_step_is_L_f_to_the_i_gamma() -> None:
    """r_{i+1} - r_i = gamma (L_f^{i+1} - L_f^i)/(L_f - 1) = gamma L_f^i, with gamma = w_bar dt
    derived from the model (common.gamma_expr)."""
    r, s = radius_expr(), _syms()
    i, lf = s["i"], s["L_f"]
    assert sp.simplify(r.subs(i, i + 1) - r - gamma_expr() * lf**i) == 0
    assert r.subs(i, 0) == 0  # B_0 = {0}: X_0 = X


def test_triangle_inequality_from_lagrange() -> None:
    """(||b|| + ||c||)^2 - ||b + c||^2 = 2 (||b|| ||c|| - b.c), and ||b||^2 ||c||^2 - (b.c)^2 is
    a sum of squares, so b.c <= ||b|| ||c|| and ||b + c|| <= ||b|| + ||c||."""
    dot = (B.T * C)[0]
    bb, cc = (B.T * B)[0], (C.T * C)[0]
    gap = (sp.sqrt(bb) + sp.sqrt(cc)) ** 2 - ((B + C).T * (B + C))[0]
    assert sp.expand(gap - 2 * (sp.sqrt(bb) * sp.sqrt(cc) - dot)) == 0
    lagrange = (B.T * B)[0] * (C.T * C)[0] - dot**2
    squares = sum((B[i] * C[j] - B[j] * C[i]) ** 2 for i in range(3) for j in range(i + 1, 3))
    assert sp.expand(lagrange - squares) == 0


def test_nesting_X_next_plus_step_ball_inside_X_i() -> None:
    """y in X ~ B_{i+1}, ||b|| <= L_f^i gamma: for every ||c|| <= r_i, ||b + c|| <= ||b|| + ||c||
    <= L_f^i gamma + r_i = r_{i+1}, so y + b + c in X, i.e. y + b in X ~ B_i = X_i. The slack
    r_{i+1} - ||b|| - ||c|| is a sum of two non-negative terms."""
    s = _syms()
    i, lf = s["i"], s["L_f"]
    r = radius_expr()
    slack_b, slack_c = sp.symbols("slack_b slack_c", nonnegative=True)
    norm_b = gamma_expr() * lf**i - slack_b
    norm_c = r - slack_c
    total = r.subs(i, i + 1) - norm_b - norm_c
    assert sp.simplify(total - slack_b - slack_c) == 0
    assert (slack_b + slack_c).is_nonnegative


def test_preset_radii_and_steps() -> None:
    """Preset, literal: L_f = 21, gamma = 2; r_i = 0, 2, 44, 926, 19448, 408410 and the steps
    r_{i+1} - r_i = 2 * 21^i, exactly (the floats are integers)."""
    d = load_preset()
    lf = property1.lipschitz_exact(d, "literal")
    w_bar, dt = sp.Rational(d.limits.heave_max), sp.Rational(d.mpc.dt)
    assert lf == 21 and w_bar * dt == 2
    r = tightening_radii(d, "literal").position
    s = _syms()
    for n in range(d.mpc.horizon + 1):
        exact = radius_expr().subs({s["i"]: n, s["L_f"]: lf, s["w_bar"]: w_bar, s["Delta_t"]: dt})
        assert sp.Rational(r[n]) == exact
    for n in range(d.mpc.horizon):
        assert sp.Rational(r[n + 1]) - sp.Rational(r[n]) == sp.Rational(d.gamma) * lf**n


def test_literal_X1_is_empty_in_pitch() -> None:
    """X ~ B in pitch: theta must satisfy |theta + y| <= theta_bar for every y = (0, 0, t), |t| <=
    r, the ball's pitch axis. The two ends give theta_bar - theta - r >= 0 and theta_bar + theta -
    r >= 0, whose sum is 2 (theta_bar - r) >= 0. Preset, literal: r_1 = gamma = 2 and theta_bar =
    pi/4, and pi/4 - 2 < 0 exactly, so no theta is left: X_1 is empty; remark3 reports the same."""
    d = load_preset()
    th_bar = sp.pi / 4
    assert d.limits.pitch_max == pytest.approx(float(th_bar), rel=1e-15)
    r1 = sp.Rational(tightening_radii(d, "literal").pitch[1])
    assert r1 == 2
    theta = sp.Symbol("theta", real=True)
    assert sp.expand((th_bar - theta - r1) + (th_bar + theta - r1) - 2 * (th_bar - r1)) == 0
    assert (th_bar - r1).is_negative
    res = remark3.evaluate(d, "literal")
    assert res.values["pitch_empty_from_step"] == 1
    assert res.verdict == FAILS


def test_structural_reading_leaves_the_pitch_untightened() -> None:
    """The disturbance does not reach theta (lemma1), so its tightening radius is 0 at every
    step and X_i keeps |theta| <= pi/4; every leg's reference pitch fits."""
    d = load_preset()
    tr = tightening_radii(d, "structural")
    assert all(v == 0 for v in tr.pitch)
    res = remark3.evaluate(d, "structural")
    assert res.values["pitch_empty_from_step"] is None
    assert all(p >= res.values["worst_leg_pitch"] for p in res.values["pitch_bound_tightened"])
