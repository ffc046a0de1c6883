"""Soundness of the certificate engines on random small polynomial / trig statements."""

from __future__ import annotations

import numpy as np
import sympy as sp
from hypothesis import given, settings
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


# --------------------------------------------------------------------------- poles, discontinuities

z = sp.Symbol("z", real=True)


@st.composite
def singular_statements(draw):
    """Objectives with poles and discontinuities (tan, 1/z, sqrt near 0, Abs, Piecewise,
    atan o tan) on a random box, often one that contains the singular point."""
    lo = sp.Rational(draw(st.integers(-40, 40)), 20)
    hi = lo + sp.Rational(draw(st.integers(1, 40)), 20)
    atoms = [sp.tan(z), 1 / z, sp.sqrt(z - lo), sp.Abs(z - sp.Rational(1, 3)),
             sp.Piecewise((z, z < 1), (z - 2, True)), sp.atan(sp.tan(z)), 1 / (z - sp.pi / 2),
             sp.tan(z) ** 2 + 1]
    picks = draw(st.lists(st.sampled_from(atoms), min_size=1, max_size=3))
    obj = sum(sp.Rational(draw(st.integers(-4, 4)), 2) * a for a in picks)
    obj = obj - sp.Rational(draw(st.integers(-20, 20)), 4)
    return ForallProblem("singular", (z,), ((lo, hi),), obj)


def _exact_samples_never_violate(p: ForallProblem, n: int = 10_000) -> bool:
    """n rational points of the box (both ends included), each evaluated exactly or in arb
    by the kernel: none where the objective is certainly > 0. Points where it is undefined
    (a pole) are not points of the claim."""
    from fractions import Fraction

    from rnmpc_verify.kernel.arith import Undefined, sign_at
    from rnmpc_verify.kernel.claims import tree_of

    try:
        t = tree_of(p.objective)
    except Exception:  # noqa: BLE001 - outside the grammar (Piecewise): evaluate with sympy
        t = None
    lo, hi = (Fraction(int(b.p), int(b.q)) for b in p.box[0])
    for k in range(n + 1):
        pt = lo + (hi - lo) * Fraction(k, n)
        if t is not None:
            try:
                s, _, _ = sign_at(t, ["z"], [pt])
            except Undefined:
                continue
            if s == 1:
                return False
        else:
            v = p.objective.xreplace({z: sp.Rational(pt.numerator, pt.denominator)})
            if v.is_real and v.is_finite and bool(sp.N(v, 30) > 0):
                return False
    return True


@settings(max_examples=max(4, settings().max_examples // 5))
@given(singular_statements())
def test_certified_survives_exact_samples_across_poles(p):
    """Property: whatever the chain or the interval engine alone certifies on a box with poles
    or jumps survives 10 000 exact samples (a fifth of the profile's examples: each is slow)."""
    from rnmpc_verify.certify import decide
    from rnmpc_verify.errors import CertificateError

    try:
        iv = interval_decide(p, budget_s=0.3)
    except CertificateError:  # no interval extension (Piecewise): nothing certified
        iv = None
    for d in (iv, decide(p, budget_s=0.6)):
        if d is not None and d.status == CERTIFIED:
            assert _exact_samples_never_violate(p), (p.objective, p.box, d.method)


def test_issue_attacks_are_not_certified():
    """tan(x) <= 0 and atan(tan x) - 1.5707963 <= 0 on [3/2, 17/10] (a pole inside), and
    cos(x) - cos_x <= 0 with a problem variable named like the SOS substitution."""
    from rnmpc_verify.certify import decide

    w = sp.Symbol("x", real=True)
    box = ((sp.Rational(3, 2), sp.Rational(17, 10)),)
    for obj in (sp.tan(w), sp.atan(sp.tan(w)) - sp.Rational(15707963, 10 ** 7)):
        p = ForallProblem("pole", (w,), box, obj)
        assert interval_decide(p, budget_s=1.0).status != CERTIFIED
        assert decide(p, budget_s=1.0).status != CERTIFIED
    cx = sp.Symbol("cos_x", real=True)
    p = ForallProblem("capture", (w, cx), ((-1, 1), (-5, 5)), sp.cos(w) - cx)
    assert sos_decide(p, budget_s=3.0).status != CERTIFIED
    assert decide(p, budget_s=1.0).status != CERTIFIED
