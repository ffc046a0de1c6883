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


# --------------------------------------------------------------------------- mutmut's survivors
# (``.ci/mutation margins``; the equivalent ones are recorded in tests/mutation/equivalent.md)

Y = sp.Symbol("y")
#: the real root of y^3 - y - 1 (the plastic number, 1.3247...): sympy keeps it a CRootOf
PLASTIC = sp.CRootOf(Y**3 - Y - 1, 0)


def test_an_eigenvalue_inside_an_infimum_is_enclosed() -> None:
    """Mutants: the roots' balls of an infimum term built from the wrong arguments (None for the
    root, or for the precision). An eigenvalue (a CRootOf) enters the infimum terms of (21)
    and the like; its ball must come from its isolating interval: 1.3247... - x > 0 on [0, 1]."""
    assert isinstance(PLASTIC, sp.CRootOf)
    assert term_sign(_over(PLASTIC - X)) == 1
    assert term_sign(_over(X - PLASTIC)) == -1


def test_a_complex_root_has_no_sign() -> None:
    """Mutant: ``r.index > len(real)`` for ``>=``. A CRootOf whose index is past the real roots
    is not real (the cubic has one real root: index 1 is complex); its sign is not proved, and
    the kernel must say so, not raise (an IndexError escaping term_sign)."""
    assert term_sign(Term(sp.CRootOf(Y**3 - Y - 1, 1) - 1)) is None


def test_an_enclosure_that_is_exactly_zero_is_not_a_sign() -> None:
    """Mutants: ``x >= 0 or x < 0`` / ``x > 0 or x <= 0`` as the test that a constant's ball
    has a sign. 0 * pi (unevaluated: not sympy's rational 0) has the exact ball 0, which is
    >= 0 and <= 0; the mutants then return -1 ('fails' for a term whose value is 0, which holds
    a >= 0 condition). Only the rational 0 is proved 0."""
    zero = sp.Mul(0, sp.pi, evaluate=False)
    assert not zero.is_Rational
    assert term_sign(Term(zero)) is None


def test_a_piece_undefined_at_first_is_split_not_given_up() -> None:
    """Mutant: an Undefined piece marked with ``x = ""`` instead of None. sqrt(x (x - 1) + 1/2)
    is defined on [0, 1] (the argument is >= 1/4), but its enclosure over the whole interval
    is not ([-1/2, 1/2] under the root); the piece must be split like any undecided one, and
    the pieces prove the term > 0."""
    assert term_sign(_over(sp.sqrt(X * (X - 1) + sp.Rational(1, 2)))) == 1


def test_an_infimum_touching_zero_is_not_positive() -> None:
    """Mutant: a piece accepted when its ball is >= 0 (not > 0). 0 * x (unevaluated) on [0, 1]
    has the exact ball 0 on every piece: >= 0, but the value is 0, so a strict term 0 * x > 0
    does not hold; the mutant accepts every piece, proves it > 0 and the strict term 'holds'.
    (x itself on [0, 1] touches 0 at x = 0 and is not proved > 0 either.)"""
    zero = sp.Mul(0, X, evaluate=False)
    assert X in zero.free_symbols
    got, _ = settle([_over(zero, strict=True)])
    assert got != "holds"
    assert term_sign(_over(zero)) != 1
    assert term_sign(_over(X)) != 1


def test_an_infimum_that_is_zero_everywhere_does_not_fail() -> None:
    """Mutant: a piece taken as a counterexample when its ball is <= 0 (not < 0). min(x, 0) is 0
    on [0, 1], so a >= 0 term holds there; the mutant finds the ball [0, 0] <= 0 and fails it."""
    e = sp.Min(X, 0)
    assert term_sign(_over(e)) != -1
    assert settle([_over(e)])[0] != "fails"


def test_python_integers_are_exact_terms() -> None:
    """Mutants: an ``int`` value not turned into a sympy Integer (or turned from None). Callers
    build Term(0) and the like from plain ints: -2 < 0, 0 = 0 and 3 > 0 exactly, never an exception."""
    assert [term_sign(Term(v)) for v in (-2, 0, 3)] == [-1, 0, 1]


def test_what_settle_says_it_proved() -> None:
    """Mutants of settle's account (the zero count starting at 1, counting the wrong terms,
    '= 0' for '< 0', the default name): the text is the evidence a reader checks, so it must
    say what was proved -- how many terms, how many exactly 0, which one failed and how."""
    assert settle([]) == (None, "no exact margin term")
    assert settle([Term(1), Term(2)]) == ("holds", "every exact term > 0 (2 terms)")
    assert settle([Term(0), Term(1), Term(0)]) == ("holds", "every exact term >= 0, 2 = 0 exactly (3 terms)")
    assert settle([Term(-1)]) == ("fails", "a margin term: exact value < 0")
    assert settle([Term(1), Term(0, strict=True, label="k")]) == ("fails", "k: exact value = 0")
    got, how = settle([Term(DENESTED_ZERO)])
    assert got is None and how == "the sign of a margin term could not be proved"
