"""``kernel.arith.float_up`` is the least float >= every point of a ball: its fast path (a normal
result, ``float`` of the mantissa scaled by ``ldexp``) gives the float the exact rational gives,
at every precision, sign and exponent, across the subnormal and the overflow ends."""

from __future__ import annotations

import math
import random
import sys
from fractions import Fraction

import pytest
from flint import arb, arf, ctx, fmpq, fmpz

from rnmpc_verify.kernel.arith import float_down, float_up


def _reference(x: arb) -> float:
    """The least float >= the ball's exact upper end, by exact rationals alone."""
    if not x.is_finite():
        return math.inf
    man, exp = (int(v) for v in x.upper().man_exp())
    if man == 0:
        return 0.0
    exact = Fraction(man) * Fraction(2) ** exp
    if exact > Fraction(sys.float_info.max):
        return math.inf
    if exact < -Fraction(sys.float_info.max):
        return -sys.float_info.max
    f = float(exact) if abs(exact) >= Fraction(math.ulp(0.0)) / 2 else (0.0 if exact < 0 else 0.0)
    while Fraction(f) < exact:
        f = math.nextafter(f, math.inf)
    while Fraction(math.nextafter(f, -math.inf)) >= exact:
        f = math.nextafter(f, -math.inf)
    return f


def _ball(m: int, e: int) -> arb:
    return arb(fmpz(m) * fmpz(2) ** e) if e >= 0 else arb(fmpq(m, 2**-e))


def _same(a: float, b: float) -> bool:
    return a == b and (a != 0 or math.copysign(1, a) == math.copysign(1, b) or b == 0)


@pytest.fixture
def precision():
    old = ctx.prec
    yield
    ctx.prec = old


@pytest.mark.parametrize("prec", [53, 64, 120, 300, 1100, 4100])
def test_float_up_is_the_least_float_above_on_random_balls(prec, precision):
    ctx.prec = prec
    rng = random.Random(prec)
    for _ in range(3000 if prec < 1000 else 300):
        e = rng.randint(-1140, 1100)
        m = rng.getrandbits(rng.randint(1, prec)) * rng.choice([1, -1]) or 1
        x = _ball(m, e)
        if rng.random() < 0.5:
            x = x + arb(0, _ball(1, e + rng.randint(-60, 5)))
        assert _same(float_up(x), _reference(x)), x


@pytest.mark.parametrize("e", [*range(-1135, -1005, 3), *range(960, 1030)])
@pytest.mark.parametrize(
    "m", [1, 3, 2**53 - 1, 2**53 + 1, 2**54 - 1, 2**60 + 7, -1, -(2**53 + 1), -(2**54 - 1), -(2**60 + 7)]
)
def test_float_up_at_the_ends_of_the_normal_range(m, e, precision):
    ctx.prec = 128
    x = _ball(m, e)
    assert _same(float_up(x), _reference(x)), (m, e)
    assert _same(float_down(-x), -_reference(x)), (m, e)


@pytest.mark.parametrize("prec", [1023, 1024, 1100, 4096 * 4])
def test_float_up_of_a_ball_with_a_mantissa_wider_than_a_float_converts(prec, precision):
    """At the kernel's highest precisions a ball's upper end carries a mantissa of 1024 bits or
    more, which float() cannot convert: the exact path answers (a found crash, not a verdict)."""
    ctx.prec = prec
    wide = [arb(arf((2**1024 - 1, -1024))), arb(arf((-(2**1024 - 1), -1030))), arb(arf((2**1100 - 1, -1100)))]
    thirds = [arb(fmpq(1, 3)), arb(fmpq(-2, 7)), arb(fmpq(1, 3)) * _ball(1, 900), arb(fmpq(1, 3)) * _ball(1, -1050)]
    for x in wide + thirds:
        assert _same(float_up(x), _reference(x)), (prec, x)
        assert _same(float_down(x), -_reference(-x)), (prec, x)
