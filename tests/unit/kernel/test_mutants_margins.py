"""Semantic mutants of the exact-margin kernel (``kernel.margins``) that the other tests let live.

Each test names the wrong kernel it catches and why that kernel is wrong; each fails with that
mutant applied and passes on the real code. They use the public ``Term`` / ``term_sign`` /
``settle`` only, so a refactor of the kernel's insides keeps them.
"""

from __future__ import annotations

import sympy as sp

from rnmpc_verify.kernel.margins import Term, settle, term_sign

X = sp.Symbol("x", real=True)
#: exactly 0 (sqrt(5 + 2 sqrt 6) = sqrt 2 + sqrt 3), a form sympy does not reduce
DENESTED_ZERO = sp.sqrt(2) + sp.sqrt(3) - sp.sqrt(5 + 2 * sp.sqrt(6))


def _over(e: sp.Expr, lo: int = 0, hi: int = 1, strict: bool = False) -> Term:
    return Term(e, strict=strict, over=(X, sp.Integer(lo), sp.Integer(hi)), label="inf")


# --------------------------------------------------------------------------- the infimum's bisection


def test_an_infimum_negative_on_the_left_half_is_never_proved_positive() -> None:
    """Mutant: the bisection keeps only the right half (m, b) of an undecided piece. Then it
    only ever looks at [1/2, 1], where x - 3/10 > 0, and proves the term > 0 on [0, 1]:
    'holds' for a term that is -3/10 at x = 0. The real bisection never says 'holds' here
    (it proves the sign < 0, or leaves it unproved)."""
    e = X - sp.Rational(3, 10)
    assert term_sign(_over(e)) != 1
    assert settle([_over(e)])[0] != "holds"


def test_an_infimum_negative_on_the_right_half_fails() -> None:
    """Mutant: the bisection keeps only the left half (a, m). Then it proves 3/10 - x > 0 on
    [0, 1/4] and stops: 'holds' for a term that is -7/10 at x = 1. The real bisection finds
    the piece [1/2, 1], whose enclosure is < 0, and the term fails."""
    e = sp.Rational(3, 10) - X
    assert term_sign(_over(e)) == -1
    assert settle([_over(e)])[0] == "fails"


def test_an_infimum_positive_everywhere_is_proved_by_pieces() -> None:
    """The honest side of the same bisection: x (x - 1) + 251/1000 = (x - 1/2)^2 + 1/1000 > 0
    on [0, 1], but its ball over the whole interval is [-0.749, 0.251] (x and x - 1 enclosed
    apart): only pieces prove it. A term that touches 0 at an inner point (x = 1/2) stays
    undecided, never 'holds' and never 'fails'."""
    e = X * (X - 1) + sp.Rational(251, 1000)
    assert term_sign(_over(e)) == 1
    assert term_sign(_over((X - sp.Rational(1, 2)) ** 2)) is None


# --------------------------------------------------------------------------- a constant's sign


def test_a_constant_sign_is_read_from_the_enclosure_not_its_midpoint() -> None:
    """Mutant: a constant's sign taken from the ball's midpoint (``x.mid() > 0``) instead of the
    whole ball. sqrt 2 + sqrt 3 - sqrt(5 + 2 sqrt 6) -+ 10^-30 are -10^-30 and +10^-30: at 64
    bits both balls contain 0 and their midpoints are the same rounding noise (about 1e-19),
    one sign for both, so a midpoint reading gets one of the two wrong. The real kernel goes on
    to 256 bits, where each ball excludes 0, and proves both signs."""
    below, above = DENESTED_ZERO - sp.Rational(1, 10**30), DENESTED_ZERO + sp.Rational(1, 10**30)
    assert term_sign(Term(below)) == -1
    assert term_sign(Term(above)) == 1
    assert settle([Term(below, label="c")])[0] == "fails"
    assert settle([Term(above, label="c")])[0] == "holds"


def test_an_irrational_exact_zero_is_never_proved_a_sign() -> None:
    """Mutant (the same): the exact 0 sqrt 2 + sqrt 3 - sqrt(5 + 2 sqrt 6) has balls that always
    contain 0, with a non-zero midpoint; a midpoint sign 'proves' it > 0 (or < 0). The kernel
    proves a 0 only where it reduces to the rational 0, so this sign is not proved and the
    verdict is left unsettled."""
    assert term_sign(Term(DENESTED_ZERO)) is None
    got, how = settle([Term(DENESTED_ZERO, label="z")])
    assert got is None and "z" in how


def test_a_rational_zero_is_exactly_zero_and_fails_only_a_strict_term() -> None:
    """The rational 0 is proved 0 exactly: a >= term holds, a strict one fails."""
    assert term_sign(Term(sp.Integer(0))) == 0
    assert settle([Term(sp.Integer(0))])[0] == "holds"
    assert settle([Term(sp.Integer(0), strict=True)])[0] == "fails"
