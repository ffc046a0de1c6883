"""Soundness of the certificate engines on random small polynomial / trig statements."""

from __future__ import annotations

import numpy as np
import sympy as sp
from hypothesis import given
from hypothesis import strategies as st

from rnmpc_verify.certify.falsify import falsify
from rnmpc_verify.certify.interval import interval_decide
from rnmpc_verify.certify.problem import CERTIFIED, REFUTED, ForallProblem
from rnmpc_verify.certify.sos import sos_applicable, sos_decide

x, y = sp.symbols("x y", real=True)
TERMS = [sp.Integer(1), x, y, x * y, x**2, y**2, x**2 * y, sp.sin(x), sp.cos(y), y * sp.sin(x), x * sp.cos(x)]

coef = st.fractions(min_value=-3, max_value=3, max_denominator=8)


@st.composite
def statements(draw):
    cs = draw(st.lists(coef, min_size=len(TERMS), max_size=len(TERMS)))
    obj = sum(sp.Rational(c.numerator, c.denominator) * t for c, t in zip(cs, TERMS))
    # shift so the claim is near its boundary (both answers occur)
    shift = sp.Rational(draw(st.integers(-12, 12)), 4)
    a = sp.Rational(draw(st.integers(1, 8)), 4)
    cons = ()
    if draw(st.booleans()):
        cons = (x**2 + y**2 - sp.Rational(draw(st.integers(1, 8)), 4),)
    return ForallProblem("random", (x, y), ((-a, a), (-a, a)), sp.expand(obj + shift), cons)


def _dense_max(p: ForallProblem) -> float:
    f = sp.lambdify((x, y), p.objective, "numpy")
    a = float(p.box[0][1])
    g = np.linspace(-a, a, 161)
    X, Y = np.meshgrid(g, g)
    rng = np.random.default_rng(0)
    X = np.concatenate([X.ravel(), rng.uniform(-a, a, 4000)])
    Y = np.concatenate([Y.ravel(), rng.uniform(-a, a, 4000)])
    feas = np.ones_like(X, dtype=bool)
    for c in p.constraints:
        feas &= sp.lambdify((x, y), c, "numpy")(X, Y) <= 0
    vals = np.broadcast_to(f(X, Y), X.shape)[feas]
    return float(vals.max()) if vals.size else -np.inf


def _exactly_violates(p: ForallProblem, point: dict[str, str]) -> bool:
    env = {v: sp.Rational(point[str(v)]) for v in p.variables}
    inside = all(sp.sympify(lo) <= env[v] <= sp.sympify(hi) for v, (lo, hi) in zip(p.variables, p.box))
    feasible = all(sp.N(c.xreplace(env), 50) <= 0 for c in p.constraints)
    return inside and feasible and bool(sp.N(p.objective.xreplace(env), 50) > 0)


@given(statements())
def test_certified_means_no_violation_and_refuted_means_exact_violation(p):
    """Property: an engine's 'certified' survives dense sampling and the other engines; its
    'refuted' point violates the claim in exact arithmetic."""
    iv = interval_decide(p, budget_s=0.4)
    fz = falsify(p, budget_s=0.4, n_random=500, n_starts=2)
    decisions = [iv, fz]
    if sos_applicable(p):
        decisions.append(sos_decide(p, budget_s=2.0))
    statuses = {d.status for d in decisions}
    assert not (CERTIFIED in statuses and REFUTED in statuses), [(d.method, d.status) for d in decisions]
    for d in decisions:
        if d.status == REFUTED:
            assert _exactly_violates(p, d.evidence["point"]), d.evidence
        if d.status == CERTIFIED:
            assert _dense_max(p) <= 1e-9, d.method


e1, e2, th = sp.symbols("e1 e2 theta", real=True)


@st.composite
def trig_quadratic_forms(draw):
    """Eq. (20)-like statements: quadratic forms in e with cos/sin(theta) coefficients, over a
    box and optional cone / half-space constraints (exercises the homogeneous reduction)."""
    def c():
        return sp.Rational(draw(st.integers(-8, 8)), 8)

    basis = [e1**2, e2**2, e1 * e2]
    obj = sum((c() - sp.Rational(1, 2) + c() * sp.cos(th) + c() * sp.sin(th)) * m for m in basis)
    cons = []
    if draw(st.booleans()):
        cons.append(4 * e2**2 - e1**2)
    if draw(st.booleans()):
        cons.append(e1)
    if draw(st.booleans()):
        cons.append(-th * e2)
    r = sp.Rational(draw(st.integers(1, 4)), 2)
    return ForallProblem("trig_quadratic", (e1, e2, th), ((-r, r), (-r, r), (-sp.pi / 4, sp.pi / 4)),
                         sp.expand(obj), tuple(cons))


def _dense_max3(p: ForallProblem) -> float:
    f = sp.lambdify(p.variables, p.objective, "numpy")
    r = float(p.box[0][1])
    rng = np.random.default_rng(1)
    n = 30000
    E1, E2 = rng.uniform(-r, r, n), rng.uniform(-r, r, n)
    # boundary-heavy: half of the points on the faces of the e-box, where a maximum of a form sits
    E1[: n // 4] = np.sign(E1[: n // 4]) * r
    E2[n // 4: n // 2] = np.sign(E2[n // 4: n // 2]) * r
    T = rng.uniform(-np.pi / 4, np.pi / 4, n)
    feas = np.ones(n, dtype=bool)
    for c in p.constraints:
        feas &= np.broadcast_to(sp.lambdify(p.variables, c, "numpy")(E1, E2, T), (n,)) <= 0
    vals = np.broadcast_to(f(E1, E2, T), (n,))[feas]
    return float(vals.max()) if vals.size else -np.inf


@given(trig_quadratic_forms())
def test_homogeneous_reduction_is_sound(p):
    """Property: on quadratic forms with trig coefficients, an interval 'certified' (through the
    homogeneous face reduction) survives boundary-heavy dense sampling and falsification; a
    'refuted' point violates exactly."""
    iv = interval_decide(p, budget_s=0.5)
    fz = falsify(p, budget_s=0.4, n_random=500, n_starts=2)
    assert not (iv.status == CERTIFIED and fz.status == REFUTED)
    for d in (iv, fz):
        if d.status == REFUTED:
            assert _exactly_violates(p, d.evidence["point"]), d.evidence
    if iv.status == CERTIFIED:
        assert _dense_max3(p) <= 1e-9
