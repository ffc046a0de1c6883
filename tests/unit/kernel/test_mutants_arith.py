"""The kernel's arithmetic (``kernel.arith``) against exact ranges: every enclosure contains the
true range of its expression over the box (soundness) and, where the operation is monotone or
its range is known in closed form, not much more (a mutant that widens a bound, or swaps ends,
loses proofs the certificates rely on); every operation outside its domain is Undefined, never
bounded. Written to kill mutmut's mutants of arith.py (``.ci/mutation arith``); each group of
cases says why the mutated forms are wrong.
"""

from __future__ import annotations

import math
import sys
from fractions import Fraction as F

import mpmath
import pytest
import sympy as sp
from flint import arb, ctx

from rnmpc_verify.errors import CertificateError
from rnmpc_verify.kernel import arith
from rnmpc_verify.kernel.arith import (
    NotPolynomial,
    Undefined,
    arb_of,
    const_enclosure,
    enclose,
    exact_value,
    float_down,
    float_up,
    poly_mul,
    polynomial,
    sign_at,
)
from rnmpc_verify.kernel.claims import tree_of

x, y = sp.symbols("x y", real=True)
mpmath.mp.dps = 40
TOL = 1e-12


def _env(box: tuple[F, F], mode: str) -> dict:
    lo, hi = arb_of(box[0]), arb_of(box[1])
    return {"x": (lo, hi) if mode == "ep" else lo.union(hi)}


def _ends(v: object, mode: str) -> tuple[float, float]:
    if mode == "ep":
        lo, hi = v  # type: ignore[misc]
        return float(lo.lower()), float(hi.upper())
    return float(v.lower()), float(v.upper())  # type: ignore[attr-defined]


def _range(e: sp.Expr, box: tuple[F, F]) -> tuple[float, float]:
    """The true range over the box, from a fine grid, the ends and the cases' kinks 0 and 1
    (mpmath, 40 digits)."""
    f = sp.lambdify(x, e, "mpmath")
    a, b = (
        mpmath.mpf(box[0].numerator) / box[0].denominator,
        mpmath.mpf(box[1].numerator) / box[1].denominator,
    )
    pts = [a + (b - a) * k / 100 for k in range(101)] + [mpmath.mpf(v) for v in (0, 1) if a <= v <= b]
    vals = [f(p) for p in pts]
    return float(min(vals)), float(max(vals))


#: (expression, box, slack): the enclosure in each mode lies within slack (absolute) of the range
#: (1e-12 where the enclosure of a monotone or closed-form operation is its range)
CASES = [
    (x**2, (F(-1), F(2)), TOL),  # an even power across 0: [0, 4], never below 0
    (x**2, (F(-3), F(-1)), TOL),  # all negative: the ends swap, [1, 9]
    (x**2, (F(1), F(3)), TOL),
    (x**4, (F(-2), F(1)), TOL),
    (x**3, (F(-1), F(2)), TOL),  # odd: the ends map to the ends
    (1 / x, (F(1), F(2)), TOL),
    (1 / x, (F(-2), F(-1)), TOL),
    (x**-2, (F(1), F(2)), TOL),
    (x**-3, (F(-5), F(-4)), TOL),
    (sp.sqrt(x), (F(1), F(4)), TOL),
    (sp.sqrt(x), (F(0), F(4)), TOL),  # sqrt's argument >= 0 is enough (ep: the end 0 is exact)
    (x ** sp.Rational(3, 2), (F(1), F(4)), TOL),
    (x ** sp.Rational(-1, 2), (F(1), F(4)), TOL),
    (x ** sp.Rational(1, 3), (F(1), F(8)), 1e-7),  # a general power: exp(y log x), as a ball
    (sp.exp(x), (F(-1), F(2)), TOL),
    (sp.atan(x), (F(-1), F(2)), TOL),
    (sp.log(x), (F(1, 2), F(3)), TOL),
    (sp.sin(x), (F(0), F(1)), 1e-7),  # through a ball
    (sp.cos(x), (F(0), F(1)), 1e-7),  # through a ball
    (sp.tan(x), (F(0), F(1)), 1e-7),  # through a ball
    (sp.Abs(x), (F(-1), F(2)), TOL),
    (sp.Abs(x), (F(-3), F(-1)), TOL),
    (sp.Abs(x), (F(1), F(3)), TOL),
    (sp.Max(x, 1), (F(0), F(2)), TOL),
    (sp.Min(x, 1), (F(0), F(2)), TOL),
    (3 * x - 1, (F(-1), F(2)), TOL),
    (x + sp.pi, (F(0), F(1)), TOL),
    (x * sp.E, (F(0), F(1)), TOL),
]


#: sqrt over [0, 4] as a ball: its radius is rounded up, so its end 0 is not kept (ep's point)
PAIRS = [
    (*c, m)
    for c in CASES
    for m in ("ball", "ep")
    if not (m == "ball" and c[1][0] == 0 and c[0].has(sp.sqrt(x)))
]


@pytest.mark.parametrize(
    ("e", "box", "slack", "mode"), PAIRS, ids=[f"{c[0]}@{c[1][0]},{c[1][1]}-{c[3]}" for c in PAIRS]
)
def test_each_operation_encloses_its_range_and_not_more(
    e: sp.Expr, box: tuple[F, F], slack: float, mode: str
) -> None:
    """Mutants of an operation's enclosure (a wrong end, a swapped min/max, a dropped sign rule,
    a wrong constant): the result must contain the true range over the box (else a certificate
    proves a false bound) and, in endpoint mode, lie within 1e-12 of it (1e-7 where it goes
    through a ball): a monotone or closed-form operation is enclosed by its range, and a wider
    one loses the proofs the certificates need. A ball (mid-radius) may be wider, never by
    more than 1.5 times the range's width on each side."""
    lo, hi = _ends(enclose(tree_of(e), _env(box, mode), mode), mode)
    t_lo, t_hi = _range(e, box)
    if mode == "ball":  # mid-radius: a power of a wide ball is wider than the range; not 4 times
        slack = 1.5 * (t_hi - t_lo) + 1e-7 * (1 + max(abs(t_lo), abs(t_hi)))
    assert lo <= t_lo + 1e-15 and hi >= t_hi - 1e-15, (lo, hi, t_lo, t_hi)
    assert lo >= t_lo - slack and hi <= t_hi + slack, (lo, hi, t_lo, t_hi)


@pytest.mark.parametrize("mode", ["ball", "ep"])
def test_an_even_power_next_to_zero_keeps_its_sign(mode: str) -> None:
    """Mutants of the even-power rule: x^2 over [-1, 1] is >= 0 exactly (its lower end is 0, not
    a negative number from x * x = [-1, 1]); a certificate of x^2 + c >= 0 at c = 0 needs it.
    As a ball it is within a radius rounding of that."""
    v = enclose(tree_of(x**2), _env((F(-1), F(1)), mode), mode)
    if mode == "ep":
        assert v[0] >= 0
    else:  # the union of 0 and 1 as a ball: its radius rounded up, the lower end -1e-9, not -1
        assert v.lower() > -1e-8 and v.upper() < 1 + 1e-8


def test_an_endpoint_interval_keeps_an_end_at_zero_exact() -> None:
    """ep mode's point: an end at 0 stays exactly 0 through products and powers."""
    lo, hi = enclose(tree_of(x * x**2), {"x": (arb(0), arb(2))}, "ep")
    assert lo == 0 and hi == 8
    lo, hi = enclose(tree_of(sp.Abs(x)), {"x": (arb(-2), arb(0))}, "ep")
    assert lo == 0 and hi == 2


def test_sin_and_cos_are_clamped_to_minus_one_one() -> None:
    """ep mode clamps sin and cos to [-1, 1] (a ball over a wide interval is wider than that)."""
    for f in (sp.sin, sp.cos):
        lo, hi = enclose(tree_of(f(x)), {"x": (arb(-10), arb(10))}, "ep")
        assert lo == -1 and hi == 1


UNDEFINED = [
    (1 / x, (F(-1), F(1))),  # a divisor across 0
    (x**-2, (F(-1), F(1))),
    (sp.sqrt(x), (F(-1), F(4))),  # sqrt of a negative
    (x ** sp.Rational(-1, 2), (F(0), F(4))),  # 1/sqrt needs > 0
    (sp.log(x), (F(0), F(1))),  # log at 0
    (sp.log(x), (F(-1), F(1))),
    (sp.tan(x), (F(1), F(2))),  # tan's pole pi/2
    (x ** sp.Rational(1, 3), (F(0), F(1))),  # exp(y log x) needs x > 0
]


@pytest.mark.parametrize("mode", ["ball", "ep"])
@pytest.mark.parametrize(("e", "box"), UNDEFINED, ids=[f"{c[0]}@{c[1][0]},{c[1][1]}" for c in UNDEFINED])
def test_an_operation_outside_its_domain_is_undefined(e: sp.Expr, box: tuple[F, F], mode: str) -> None:
    """Mutants of a domain check (> for >=, a dropped check): outside the domain where the
    operation is defined and continuous the enclosure is refused, never a bound (a branch-and-
    bound leaf relies on continuity)."""
    with pytest.raises(Undefined):
        enclose(tree_of(e), _env(box, mode), mode)


def test_a_name_outside_the_problem_is_refused() -> None:
    with pytest.raises(CertificateError, match="'y'"):
        enclose(tree_of(x + y), {"x": arb(1)}, "ball")


def test_a_non_finite_enclosure_is_undefined() -> None:
    """exp of a huge number is not a finite float bound: refused, not returned as inf."""
    with pytest.raises(Undefined):
        enclose(tree_of(1 / x), {"x": arb(0)}, "ball")
    with pytest.raises(Undefined):
        arith._finite(arb("inf"))  # noqa: SLF001


def test_constants() -> None:
    assert const_enclosure(tree_of(sp.pi)).contains(arb.pi())
    assert abs(float(const_enclosure(tree_of(sp.E))) - math.e) < 1e-15
    assert const_enclosure(tree_of(sp.Rational(1, 3))).contains(arb(1) / 3)


# --------------------------------------------------------------------------- exact values


def test_exact_value_is_rational_or_none() -> None:
    """Mutants of exact_value: the value at a rational point is exact (sums, products, integer
    powers, max, min, abs) and None where the grammar gives no rational (sin, a root)."""
    env = {"x": F(-3, 2), "y": F(2)}
    cases = {
        x + y: F(1, 2),
        x * y: F(-3),
        x**2: F(9, 4),
        x**-1: F(-2, 3),
        sp.Max(x, y): F(2),
        sp.Min(x, y): F(-3, 2),
        sp.Abs(x): F(3, 2),
        3 * x - y + 7: F(1, 2),
    }
    for e, v in cases.items():
        assert exact_value(tree_of(e), env) == v, e
    for e in (sp.sin(x), sp.sqrt(y), x + sp.pi, sp.sqrt(y) * x):
        assert exact_value(tree_of(e), env) is None, e
    with pytest.raises(Undefined):
        exact_value(tree_of(1 / x), {"x": F(0)})
    assert exact_value(tree_of(x**0), {"x": F(0)}) == 1


def test_sign_at_a_point() -> None:
    """Mutants of sign_at: exact where rational (with the value), else proved by arb at rising
    precision (with the enclosure), None where undefined; the context precision is restored."""
    old = ctx.prec
    t = tree_of(x**2 - 2)
    assert sign_at(t, ["x"], [F(3, 2)]) == (1, F(1, 4), None)
    assert sign_at(t, ["x"], [F(1)]) == (-1, F(-1), None)
    assert sign_at(tree_of(x**2 - 1), ["x"], [F(1)]) == (0, F(0), None)
    s, v, b = sign_at(tree_of(sp.sqrt(x) - 1), ["x"], [F(2)])
    assert s == 1 and v is None and b is not None and b > 0
    s, v, b = sign_at(tree_of(sp.sqrt(x) - 2), ["x"], [F(2)])
    assert s == -1 and v is None and b is not None and b < 0
    # sqrt(2) - p/q with |.| < 1e-30: 64 bits do not decide, 256 do
    q = F(14142135623730950488016887242096, 10**31)
    assert sign_at(tree_of(sp.sqrt(x) - sp.Rational(q.numerator, q.denominator)), ["x"], [F(2)])[0] == 1
    assert sign_at(tree_of(sp.sqrt(x)), ["x"], [F(-1)]) == (None, None, None)
    assert ctx.prec == old


def test_sign_at_an_exact_irrational_zero() -> None:
    """A non-rational form whose enclosure is exactly 0 (0 * pi) is 0; one that only contains 0
    at every precision (sqrt 2 + sqrt 3 - sqrt(5 + 2 sqrt 6) as balls) is not decided."""
    assert sign_at(tree_of(sp.Mul(x, sp.pi, evaluate=False)), ["x"], [F(0)]) == (0, F(0), None)
    s, v, _ = sign_at(tree_of(sp.sqrt(x) + sp.sqrt(3) - sp.sqrt(5 + 2 * sp.sqrt(6))), ["x"], [F(2)])
    assert s is None and v is None


# --------------------------------------------------------------------------- polynomials


def test_polynomial_coefficients() -> None:
    """Mutants of polynomial / poly_mul: the exact coefficient dict, zero terms dropped."""
    p = polynomial(tree_of((x + 2 * y) ** 2 - 4 * x * y + sp.Rational(1, 3)), ["x", "y"])
    assert p == {(2, 0): 1, (0, 2): 4, (0, 0): F(1, 3)}
    assert polynomial(tree_of(x - x), ["x"]) == {}
    assert polynomial(tree_of(sp.Integer(0)), ["x"]) == {}
    assert polynomial(tree_of(x**0 * 5), ["x"]) == {(0,): 5}
    assert polynomial(tree_of(y), ["x", "y"]) == {(0, 1): 1}
    assert poly_mul({(1,): F(2)}, {(1,): F(3), (0,): F(-1)}) == {(2,): 6, (1,): -2}
    assert poly_mul({(1,): F(1), (0,): F(1)}, {(1,): F(1), (0,): F(-1)}) == {(2,): 1, (0,): -1}


@pytest.mark.parametrize("e", [sp.sin(x), x**-1, sp.sqrt(x), x * y])
def test_not_a_polynomial(e: sp.Expr) -> None:
    with pytest.raises(NotPolynomial):
        polynomial(tree_of(e), ["x"])


def test_a_polynomial_past_the_term_limit_is_refused() -> None:
    from rnmpc_verify.kernel.expr import LimitError

    n = int(math.isqrt(arith.MAX_TERMS)) + 2
    a = {(i, 0): F(1) for i in range(n)}
    b = {(0, j): F(1) for j in range(n)}
    with pytest.raises(LimitError):
        poly_mul(a, b)
    k = int(math.isqrt(arith.MAX_TERMS))
    assert len(poly_mul({(i, 0): F(1) for i in range(k)}, {(0, j): F(1) for j in range(k)})) == k * k


# --------------------------------------------------------------------------- directed floats


def test_float_up_is_the_least_float_above_the_ball() -> None:
    """Mutants of float_up / float_down: the bound is a float >= every point of the ball and the
    least such float (its predecessor is below the ball's top); exact floats stay themselves;
    a non-finite ball is +inf (up) and -inf (down)."""
    for b in (arb(1) / 3, arb(2).sqrt(), -arb(2).sqrt(), arb(F(1, 10).numerator) / 10):
        up, down = float_up(b), float_down(b)
        assert arb(up) >= b.upper() and arb(math.nextafter(up, -math.inf)) < b.upper()
        assert arb(down) <= b.lower() and arb(math.nextafter(down, math.inf)) > b.lower()
    assert float_up(arb(3)) == 3.0 and float_down(arb(3)) == 3.0
    assert float_up(arb("inf")) == math.inf and float_down(arb("inf")) == -math.inf
    assert float_up(arb_of(F(1, 4))) == 0.25


# --------------------------------------------------------------------------- mutmut's survivors
# (``.ci/mutation arith``; the equivalent ones are recorded in tests/mutation/equivalent.md)


def _grammar(text: str) -> tuple:
    from rnmpc_verify.kernel.expr import parse

    return parse(text)


X0 = "Pow(Symbol('x', real=True), Integer(0))"  # x^0 as a document may spell it (sympy folds it)


@pytest.mark.parametrize(
    ("e", "box", "why"),
    [
        (1 / x, (F(-1), F(1)), "^a divisor is not proved nonzero on the box$"),
        (sp.sqrt(x), (F(-1), F(4)), "^a square root's argument is not proved >= 0 on the box$"),
        (sp.log(x), (F(-1), F(1)), "^a logarithm's argument is not proved > 0 on the box$"),
        (x ** sp.Rational(1, 3), (F(-1), F(1)), "^a power's base is not proved > 0 on the box$"),
    ],
)
@pytest.mark.parametrize("mode", ["ball", "ep"])
def test_undefined_names_what_was_not_proved(e: sp.Expr, box: tuple[F, F], why: str, mode: str) -> None:
    """Mutants of the refusals' texts: a rejected certificate reports which operation could not
    be proved defined on its box; that text is what a reader acts on."""
    with pytest.raises(Undefined, match=why):
        enclose(tree_of(e), _env(box, mode), mode)
    with pytest.raises(
        Undefined, match=r"^an enclosure is not finite \(a pole or an undefined value on the box\)$"
    ):
        arith._finite(arb("inf"))  # noqa: SLF001
    with pytest.raises(Undefined, match="^division by zero at the point$"):
        exact_value(tree_of(1 / x), {"x": F(0)})


def test_products_of_intervals_take_every_end_product() -> None:
    """Mutants of the endpoint product (a wrong pair of ends, lower for upper): [a, b] [c, d] is
    [min, max] of the four end products, whatever the signs."""
    xy = tree_of(x * y)
    cases = [
        ((-1, 2), (-3, 4), (-6, 8)),
        ((1, 2), (-3, -1), (-6, -1)),
        ((-2, -1), (-3, -1), (1, 6)),
        ((-2, -1), (1, 3), (-6, -1)),
        ((1, 2), (3, 4), (3, 8)),
        ((-1, 2), (1, 3), (-3, 6)),
    ]
    for (a, b), (c, d), want in cases:
        lo, hi = enclose(xy, {"x": (arb(a), arb(b)), "y": (arb(c), arb(d))}, "ep")
        assert (lo, hi) == (arb(want[0]), arb(want[1])), (a, b, c, d)


@pytest.mark.parametrize(
    ("e", "box", "want"),
    [
        (x**2, (F(1, 2), F(2)), (F(1, 4), F(4))),  # 0 < lo < 1: the ends map to the ends
        (sp.Abs(x), (F(1, 2), F(2)), (F(1, 2), F(2))),
        (sp.Abs(x), (F(-3), F(1, 2)), (F(0), F(3))),  # across 0, hi < 1
        (sp.Abs(x), (F(-1, 2), F(3)), (F(0), F(3))),
    ],
)
def test_endpoint_powers_and_abs_near_zero_and_one(e: sp.Expr, box: tuple[F, F], want: tuple[F, F]) -> None:
    """Mutants of the endpoint sign rules that compare with 1 instead of 0, or negate the wrong
    end: the exact range, end for end."""
    lo, hi = enclose(tree_of(e), _env(box, "ep"), "ep")
    assert (lo, hi) == (arb_of(want[0]), arb_of(want[1]))


def test_a_divisor_across_zero_with_a_small_upper_end_is_undefined() -> None:
    """Mutant: the endpoint divisor test comparing its upper end with 1: [-1, 1/2] holds 0."""
    with pytest.raises(Undefined):
        enclose(tree_of(1 / x), _env((F(-1), F(1, 2)), "ep"), "ep")


def test_square_root_at_zero_and_general_powers_at_zero() -> None:
    """Mutants of the domains at 0: sqrt(0) = 0 is defined (>= 0 suffices; x^(1/2) at the exact
    point 0), 1/sqrt(0) is not, and x^(1/3) = exp(log(x)/3) needs x > 0, so not at 0."""
    assert enclose(tree_of(sp.sqrt(x)), {"x": arb(0)}, "ball") == 0
    assert enclose(tree_of(x ** sp.Rational(3, 2)), {"x": arb(0)}, "ball") == 0
    with pytest.raises(Undefined):
        enclose(tree_of(x ** sp.Rational(-1, 2)), {"x": arb(0)}, "ball")
    with pytest.raises(Undefined):
        enclose(tree_of(x ** sp.Rational(1, 3)), {"x": arb(0)}, "ball")
    with pytest.raises(Undefined):
        enclose(tree_of(x ** sp.Rational(1, 3)), {"x": (arb(0), arb(1))}, "ep")


def test_the_zeroth_power_is_one() -> None:
    """Mutants of x^0 (as a document may spell it): 1 in both modes, exactly, even at x = 0, and
    the constant polynomial 1."""
    t = _grammar(X0)
    assert enclose(t, {"x": arb(-2).union(arb(3))}, "ball") == 1
    assert enclose(t, {"x": (arb(-2), arb(3))}, "ep") == (arb(1), arb(1))
    assert exact_value(t, {"x": F(0)}) == 1
    assert polynomial(t, ["x"]) == {(0,): 1}


def test_float_up_rounds_a_ball_just_above_a_float_upward() -> None:
    """Mutants of float_up's last step (the nextafter dropped or given wrong arguments): 1/3 at
    200 bits has its top end just above the float nearest it (0.333...31 < 1/3), so the bound is
    the next float up."""
    old = ctx.prec
    try:
        ctx.prec = 200
        b = arb(1) / 3
        up = float_up(b)
        assert F(up) > F(1, 3) and F(math.nextafter(up, -math.inf)) < F(1, 3)
        assert up == math.nextafter(1 / 3, math.inf)
    finally:
        ctx.prec = old


# --------------------------------------------------------------------------- the 2026-12-21 re-run


def _q(a: arb) -> F:
    """The exact rational value of an exact arb number (an endpoint)."""
    man, exp = (int(v) for v in a.man_exp())
    return F(man) * F(2) ** exp


S_X, S_Y = ("S", "x"), ("S", "y")


@pytest.mark.parametrize(
    "box",
    [(F(1, 7), F(1, 3)), (F(-1, 3), F(-1, 7))],
    ids=["positive", "negative"],
)
def test_an_endpoint_product_of_inexact_ends_contains_every_product(box: tuple[F, F]) -> None:
    """Mutants of ``_ep_mul``'s ends (the first product's upper end as the low start, its lower
    end as the high start, a later product's upper end for the low end or its lower end for the
    high one): x * y over [1/7, 1/3]^2 and [-1/3, -1/7]^2 from balls of 1/3 and 1/7, whose
    products are inexact balls. The least and the greatest product sit at the first and at the
    last corner, in either order, and the enclosure must hold both exactly: each mutant ends
    the interval inside one of them (a false bound a certificate would prove)."""
    lo, hi = arb_of(box[0]), arb_of(box[1])
    got = enclose(("Mul", S_X, S_Y), {"x": (lo, hi), "y": (lo, hi)}, "ep")
    corners = [a * b for a in box for b in box]
    assert _q(got[0]) <= min(corners)
    assert _q(got[1]) >= max(corners)


def test_sin_and_cos_of_a_wide_box_are_clamped_to_exactly_one() -> None:
    """``_ep_fn``'s clamp at 2 for 1: the ball sine of [0, 10] is [+/- 1.01], whose ends are past
    +-1; the endpoint interval is [-1, 1] exactly (the docstring's sin/cos clamped to [-1, 1])."""
    for fn in ("sin", "cos"):
        got = enclose((fn, S_X), {"x": (arb(0), arb(10))}, "ep")
        assert _q(got[0]) == -1 and _q(got[1]) == 1


def test_degree_bound_reads_each_node_as_its_docstring_says() -> None:
    """Mutants of ``degree_bound`` (a variable of degree 2, a constant of degree 1, a sum as a
    sum or a product as a max, the exponent's degree for the base's, the first child left out,
    a non-polynomial power or a non-polynomial base given a degree, every tree refused): the
    bound decides whether a polynomial is expanded at all (MAX_DEGREE), so a bound too low lets a
    huge expansion start and one too high (or None) refuses a polynomial the certificate needs."""
    db = arith.degree_bound
    assert db(("Q", F(3))) == 0
    assert db(S_X) == 1
    assert db(("Add", S_X, S_Y)) == 1
    assert db(("Mul", S_X, S_Y)) == 2
    assert db(("Add", S_X, ("Mul", S_X, S_Y))) == 2
    assert db(("Mul", ("Q", F(2)), S_X, S_Y)) == 2
    assert db(("Pow", S_X, ("Q", F(3)))) == 3
    assert db(("Pow", ("Add", S_X, ("Mul", S_X, S_Y)), ("Q", F(3)))) == 6
    assert db(("Pow", S_X, ("Q", F(1, 2)))) is None  # not an integer power
    assert db(("Pow", S_X, ("Q", F(-1)))) is None  # a reciprocal
    assert db(("Pow", ("sin", S_X), ("Q", F(2)))) is None  # the base is no polynomial
    assert db(("Add", S_X, ("sin", S_X))) is None


def test_polynomial_expands_up_to_its_degree_limit_exactly() -> None:
    """``polynomial``'s degree test ``>=`` for ``>``: a degree equal to the limit is allowed
    (x^64 at MAX_DEGREE 64, x^3 at max_degree 3); one past it is refused."""
    assert polynomial(("Pow", S_X, ("Q", F(64))), ["x"]) == {(64,): F(1)}
    assert polynomial(("Pow", S_X, ("Q", F(3))), ["x"], max_degree=3) == {(3,): F(1)}
    with pytest.raises(NotPolynomial):
        polynomial(("Pow", S_X, ("Q", F(4))), ["x"], max_degree=3)


def test_the_bit_limits_admit_a_value_of_exactly_max_value_bits() -> None:
    """``exact_value`` and ``polynomial`` at the bit limit (``>=`` for ``>``; the sizes as
    numerator minus denominator bits; the limit dropped): a point or a coefficient of exactly
    MAX_VALUE_BITS bits is computed exactly; one bit more is left to arb (exact_value None) or
    refused (NotPolynomial), before any exact arithmetic of that size starts."""
    from rnmpc_verify.kernel.expr import MAX_VALUE_BITS as M

    at = F(2 ** (M - 2))  # M - 1 bits of numerator, 1 of denominator
    assert at.numerator.bit_length() + at.denominator.bit_length() == M
    assert exact_value(S_X, {"x": at}) == at
    assert polynomial(("Q", at), ["x"]) == {(0,): at}
    past = F(1, 2**M)  # 1 + (M + 1) bits: over, though its numerator is small
    assert exact_value(S_X, {"x": past}) is None
    with pytest.raises(NotPolynomial):
        polynomial(("Q", F(2 ** (M - 1))), ["x"])


def test_float_up_at_the_ends_of_the_float_range() -> None:
    """Mutants of ``float_up``'s range tests: 0 is 0.0 (not 1.0); a magnitude past the float range
    is +inf above and -max below (never the wrong sign, never an OverflowError: the size is the
    exponent plus the mantissa's bits, so a 53-bit mantissa times 2^1000 is past the range); a
    magnitude below it is the least subnormal above 0 and -0.0 below (an upper bound must be
    >= the value: -1.0 is not, and 2.2e-16 is not the least float); the lower bound of a tiny
    positive value is +0.0, printed "0.0", not a negative zero."""
    assert float_up(arb(0)) == 0.0
    big, tiny = arb(2) ** 2000, arb(2) ** -2000
    assert float_up(big) == math.inf
    assert float_up(-big) == -sys.float_info.max
    assert float_up(arb(2**53 - 1) * arb(2) ** 1000) == math.inf
    assert float_up(tiny) == math.ulp(0.0)
    neg = float_up(-tiny)
    assert neg == 0.0 and math.copysign(1.0, neg) == -1.0
    assert repr(float_down(tiny)) == "0.0"
    assert float_down(-tiny) == -math.ulp(0.0)


def test_poly_mul_limits_at_their_edges(monkeypatch: pytest.MonkeyPatch) -> None:
    """Mutants of ``poly_mul``'s two limits (a quotient for the product of the sizes, ``>=`` for
    ``>``, 51 for 50, the messages dropped), with MAX_TERMS set to 200 for the test: 100 x 100
    term products (exactly 50 MAX_TERMS) are formed, 100 x 101 are refused before any is; a
    result of exactly MAX_TERMS terms is kept, one of 300 refused; each refusal says which."""
    from rnmpc_verify.kernel.expr import LimitError

    monkeypatch.setattr(arith, "MAX_TERMS", 200)
    p = {(i,): F(1) for i in range(100)}
    assert len(poly_mul(p, p)) == 199
    with pytest.raises(LimitError, match="a product of polynomials of 100 and 101 terms"):
        poly_mul(p, {(i,): F(1) for i in range(101)})
    assert len(poly_mul(p, {(0,): F(1), (101,): F(1)})) == 200
    with pytest.raises(LimitError, match="a polynomial has more than 200 terms"):
        poly_mul(p, {(0,): F(1), (100,): F(1), (201,): F(1)})


def test_program_compiles_a_tree_once_and_keeps_at_most_its_limit(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """Mutants of ``program``'s cache (never read, read under another key, stored as None or
    under another key, the identity test inverted or on the wrong field, the limit one past
    _PROGRAMS_MAX): the same tree object gets the same compiled program (a certificate encloses
    one tree on thousands of leaves); the cache is emptied when it holds _PROGRAMS_MAX."""
    t = ("Add", S_X, ("Q", F(1)))
    assert arith.program(t) is arith.program(t)
    monkeypatch.setattr(arith, "_PROGRAMS", {})
    monkeypatch.setattr(arith, "_PROGRAMS_MAX", 2)
    trees = [("Add", S_X, ("Q", F(k))) for k in range(3)]
    for u in trees[:2]:
        arith.program(u)
    assert len(arith._PROGRAMS) == 2
    arith.program(trees[2])
    assert len(arith._PROGRAMS) == 1


class _Counted(tuple):
    """A tree node that counts its reads (how often the compiler visits it)."""

    reads = 0

    def __getitem__(self, k):  # type: ignore[no-untyped-def]
        _Counted.reads += 1
        return super().__getitem__(k)


def test_a_program_has_one_instruction_per_distinct_subtree_and_its_cost() -> None:
    """Mutants of ``Program.__init__``: the structural index never read (equal subtrees become
    separate instructions), the identity memo never read or written (a shared subtree is walked
    again at each use: a chain of 16 doublings is 2^16 walks, not 17 visits), ``cost`` None or
    counting a leaf as 2. x + x from two equal leaf objects is two instructions, cost 3 (the leaf
    1, the sum's one fold counted as its 2 children)."""
    t = ("Add", tuple(["S", "x"]), tuple(["S", "x"]))
    assert t[1] is not t[2]
    p = arith.Program(t)
    assert len(p.ops) == 2
    assert p.cost == 3
    assert arith.Program(("Add", S_X, S_Y, ("Q", F(1)))).cost == 1 + 1 + 1 + 3
    u = _Counted(("S", "x"))
    for _ in range(16):
        u = _Counted(("Add", u, u))
    _Counted.reads = 0
    q = arith.Program(u)
    assert len(q.ops) == 17
    assert _Counted.reads < 200


def test_a_program_rounds_its_constants_and_plans_once() -> None:
    """Mutants of ``_constants`` and ``_plan``'s memos (never read, read under None, stored as
    None): a program's constants are rounded once per precision and mode, and its plan resolved
    once per mode, then reused (the docstring's 'Constants are rounded once per precision')."""
    p = arith.Program(("Add", S_X, ("pi",), ("Q", F(1, 3))))
    for ep in (False, True):
        assert p._constants(ep) is p._constants(ep)
        assert p._plan(ep) is p._plan(ep)


def test_a_general_power_uses_both_ends_of_an_inexact_exponent() -> None:
    """``Program.run``'s constant power in endpoint mode with the exponent's upper end for both:
    the exponent 1/3 + c - c (c = 10^6/3, a constant tree) is 1/3, and its endpoint interval is
    about [1/3 - w, 1/3 + w] with w near 2e-10 (each c rounded outward, the product widened).
    1000^(1/3) = 10 must lie in the enclosure; from the upper end alone it is 10 * 1000^w, about
    10 + 1e-8, with a radius of about 5e-14, which misses 10: a false bound."""
    c = ("Q", F(10**6, 3))
    e = ("Add", ("Q", F(1, 3)), c, ("Mul", ("Q", F(-1)), c))
    lo, hi = enclose(("Pow", S_X, e), {"x": (arb(1000), arb(1000))}, "ep")
    assert _q(lo) <= 10 <= _q(hi)
    ball = enclose(("Pow", S_X, e), {"x": arb(1000)}, "ball")
    assert ball.contains(10)


def test_a_ball_enclosure_that_is_not_finite_is_undefined() -> None:
    """``Program.run`` skipping ``_finite`` in ball mode: an infinite ball is > 0 in arb, so x + 1
    with x = [+/- inf] would 'prove' a sign; every result must be finite or Undefined."""
    inf = arb("inf")
    assert inf > 0
    with pytest.raises(Undefined, match="not finite"):
        enclose(("Add", S_X, ("Q", F(1))), {"x": inf}, "ball")


def test_float_up_never_overflows_near_2_to_the_1024() -> None:
    """An upper end of 2^1024 <= |u| < 2^1025 (size 1025), or between the largest float's rounding
    midpoint and 2^1024, is past the float range: the safe extreme (+inf above, -max below zero,
    so float_down gives -inf and +max), never an OverflowError (found by mutant float_up 10)."""
    import sys

    from flint import arb

    from rnmpc_verify.kernel.arith import float_down, float_up

    big = sys.float_info.max
    for x in (arb(2) ** 1024, arb(3) * arb(2) ** 1023, arb(2) ** 1025):
        assert float_up(x) == math.inf and float_down(-x) == -math.inf
        assert float_up(-x) == -big and float_down(x) == big
    near = arb(2) ** 1024 - arb(2) ** 969  # above max + ulp/2: float() of it overflows
    assert float_up(near) == math.inf and float_down(-near) == -math.inf
    assert float_up(arb(big)) == big and float_up(arb(2) ** 1023) == 2.0**1023
