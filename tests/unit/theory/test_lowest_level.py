"""(23)'s lowest level eps_f = beta eps^2 as a float at or above the exact value: the signs taken
from the weights' eigenvalue balls give the float the exact terms alone give."""

from __future__ import annotations

import math

import sympy as sp
from flint import arb, ctx
from hypothesis import given, settings
from hypothesis import strategies as st

import rnmpc_verify as rv
from rnmpc_verify.kernel.margins import Term, term_sign
from rnmpc_verify.theory import eq23
from rnmpc_verify.theory.exact_terms import cost


def _exact_only(design, reading: str, eps: float, beta: float) -> float:
    """The lowest level by the kernel's exact signs alone (the code before the balls)."""
    f = beta * eps * eps
    if not (math.isfinite(f) and f > 0):
        return f
    exact = cost(design, reading).beta * sp.Rational(eps) ** 2
    for _ in range(8):
        s = term_sign(Term(sp.Rational(f) - exact))
        if s is not None and s >= 0:
            return f
        f = math.nextafter(f, math.inf)
    return f


def _weights(draw_p, draw_q):
    p = [[draw_p[0], draw_p[3], 0.0], [draw_p[3], draw_p[1], 0.0], [0.0, 0.0, draw_p[2]]]
    q = [draw_q[0], draw_q[1], draw_q[2]]
    return p, q


positive = st.floats(0.05, 50.0, allow_nan=False).map(lambda v: round(v, 4))


@settings(max_examples=25, deadline=None)
@given(
    st.tuples(positive, positive, positive, st.floats(-0.02, 0.02).map(lambda v: round(v, 4))),
    st.tuples(positive, positive, positive),
    st.floats(1e-3, 10.0),
)
def test_the_balls_give_the_exact_float(pv, qv, eps):
    """On random weights (P with an off-diagonal entry, so its eigenvalues are CRootOf) and eps,
    the lowest level equals the exact-only search's, and the balls bracket the exact beta."""
    p, q = _weights(pv, qv)
    d = rv.load_preset().replace("mpc.P", p).replace("mpc.Q", q)
    beta_float = eq23.level_coefficients(d, "literal")[0]
    assert eq23._lowest_level(d, "literal", eps, beta_float) == _exact_only(d, "literal", eps, beta_float)
    balls = eq23._beta_balls(d.mpc.Q, d.mpc.P, 64)
    if balls is not None:
        exact = cost(d, "literal").beta
        old = ctx.prec
        try:
            ctx.prec = 200
            v = arb(str(sp.N(exact, 60))) + arb(0, arb(10) ** -50)
            assert not (balls[0] > v) and not (balls[1] < v)
        finally:
            ctx.prec = old


def test_the_paper_preset_and_a_rounding_tie():
    """The preset's eps, and eps = 1/64 - 1 ulp, where beta eps^2 rounds below the exact value."""
    d = rv.load_preset()
    beta_float = eq23.level_coefficients(d, "literal")[0]
    for eps in (d.terminal.epsilon or 0.5, math.nextafter(1 / 64, 0), 0.1, 3.0):
        assert eq23._lowest_level(d, "literal", eps, beta_float) == _exact_only(d, "literal", eps, beta_float)
