"""Theorem 1, the proof's steps as obligations, and the step it does not prove.

Proof: with (21) and (22) at x, (20) <= 0, so V(x+) <= V(x) - L(x, kappa) <= (lambda_P - c) eps^2
<= eps_f, hence x+ in X_subterminal. It needs, but does not show, that x+ also satisfies (22) (the
other half of X_terminal); the last test exhibits a state of Phi and (22) whose successor leaves
the cone of (22), with exact arithmetic on the preset.
"""

from __future__ import annotations

import sympy as sp

from rnmpc_verify import load_preset
from rnmpc_verify.theory import eq20
from rnmpc_verify.theory.eq23 import terminal_parameters

ex, ez, eth = eq20.E_SYM
th = eq20.THETA
k1, k2, dt = eq20.K1, eq20.K2, sp.Symbol("Delta_t", positive=True)


def test_step1_expression_is_eq20() -> None:
    assert eq20.identity_residual() == 0


def test_step2_cross_term_is_nonpositive_under_22() -> None:
    """-sin(theta) k1 dt e_x e_z = (-k1 dt) * (sin(theta) e_z) * e_x: a positive factor (k1 < 0),
    a non-negative one (theta e_z >= 0 and |theta| < pi give sin(theta) e_z >= 0) and e_x <= 0."""
    cross = eq20.coefficients(eq20.decrease_expr(sp.eye(3), sp.eye(2), sp.eye(3) / 2))["xz"]
    assert sp.simplify(cross - (-k1 * dt) * sp.sin(th)) == 0
    a, s, e = sp.Symbol("a", positive=True), sp.Symbol("s", nonnegative=True), \
        sp.Symbol("e", nonpositive=True)
    assert (a * s * e).is_nonpositive


def test_step3_cone_bounds_the_ez_term() -> None:
    """With e_x^2 = 4 e_z^2 + s (s >= 0, the cone of (22)), q2 e_z^2 - q2 e_x^2 <= 0."""
    q2 = sp.Symbol("q2", positive=True)
    s = sp.Symbol("s", nonnegative=True)
    ezr = sp.Symbol("e_z", real=True)
    assert sp.expand(q2 * ezr**2 - q2 * (4 * ezr**2 + s)).is_nonpositive


def test_gap_successor_leaves_the_cone() -> None:
    """Preset, theta_l = 0: e = (-1/25, 0, 1/20) is in Phi (||e||^2 = 41/10000 <= eps^2) and
    satisfies (22); its successor has 4 e_z+^2 > e_x+^2."""
    d = load_preset()
    eps = sp.Rational(terminal_parameters(d, "literal").epsilon)
    point = {ex: sp.Rational(-1, 25), ez: 0, eth: sp.Rational(1, 20)}
    assert sum(v**2 for v in point.values()) <= eps**2
    theta = point[eth]  # theta_l = 0
    assert 4 * point[ez] ** 2 - point[ex] ** 2 <= 0 and -theta * point[ez] <= 0
    assert point[ex] <= 0 and theta**2 <= sp.pi**2 / 16
    e_next = eq20.next_error().subs({k1: -1, k2: -1, dt: 1, th: theta}).subs(point)
    lhs, rhs = 4 * e_next[1] ** 2, e_next[0] ** 2
    assert sp.N(lhs - rhs, 50) > 0
