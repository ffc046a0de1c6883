"""The kernel's expression grammar (``kernel.expr``) at its edges: every limit accepts its
largest allowed value and refuses the next one with the exception and the message a document's
writer sees (exit 2, naming the field and the limit), every construct of the grammar reads to
the tree it denotes, and the exact-size bound is the one the module states. Written to kill
mutmut's mutants of expr.py (``.ci/mutation kernel``): a limit off by one lets a document past
a bound the kernel promises, a wrong tree proves a sign of another expression.
"""

from __future__ import annotations

from fractions import Fraction
from typing import Any

import pytest
import sympy as sp

from rnmpc_verify.errors import CertificateError
from rnmpc_verify.kernel import expr
from rnmpc_verify.kernel.expr import (
    GrammarError,
    LimitError,
    basic,
    distinct_names,
    parse,
    parse_rational,
    to_sympy,
    tree_of,
    value_bits,
    variables_of,
)

X = "Symbol('x', real=True)"
x = sp.Symbol("x", real=True)


@pytest.fixture(autouse=True)
def _fresh_memo() -> None:
    """Trees are remembered by text; a mutant must read its texts itself (mutmut forks each
    mutant from a process that parsed them with the real grammar)."""
    expr._READ.clear()


def _nest(k: int) -> str:
    return "sin(" * k + "pi" + ")" * k


def _tree_nest(k: int) -> tuple:
    t: tuple = ("pi",)
    for _ in range(k):
        t = ("sin", t)
    return t


# --------------------------------------------------------------------------- constructs


@pytest.mark.parametrize(
    "text, tree",
    [
        ("pi", ("pi",)),
        ("E", ("E",)),
        (X, ("S", "x")),
        ("Integer(7)", ("Q", Fraction(7))),
        ("Integer(-7)", ("Q", Fraction(-7))),
        ("Rational(-3, 4)", ("Q", Fraction(-3, 4))),
        ("Rational(6, 4)", ("Q", Fraction(3, 2))),
        ("Float('0.1', precision=53)", ("Q", Fraction(0.1))),
        ("Float('-2.5e-3', precision=53)", ("Q", Fraction(-2.5e-3))),
        (f"Add({X}, pi, E)", ("Add", ("S", "x"), ("pi",), ("E",))),
        (f"Mul(Integer(2), {X})", ("Mul", ("Q", Fraction(2)), ("S", "x"))),
        (f"Max({X}, Integer(0))", ("Max", ("S", "x"), ("Q", Fraction(0)))),
        (f"Min({X}, Integer(0))", ("Min", ("S", "x"), ("Q", Fraction(0)))),
        (f"Pow({X}, Integer(-2))", ("Pow", ("S", "x"), ("Q", Fraction(-2)))),
        (f"Pow({X}, Rational(1, 2))", ("Pow", ("S", "x"), ("Q", Fraction(1, 2)))),
        *[(f"{f}({X})", (f, ("S", "x"))) for f in ("sin", "cos", "tan", "atan", "exp", "log", "Abs")],
    ],
)
def test_each_construct_reads_to_the_tree_it_denotes(text: str, tree: tuple) -> None:
    """A head, a literal or a sign read wrong is another expression: its proofs are of it."""
    assert parse(text) == tree
    assert parse(text) == tree  # and the remembered tree is the same one


@pytest.mark.parametrize(
    "text",
    [
        "Symbol(Integer(1), real=True)",  # a name is a string literal
        "Symbol('1x', real=True)",  # ... and an identifier
        "Symbol('x', 'y', real=True)",
        "Symbol('x', real=False)",
        "Symbol('x', real=True, positive=True)",
        "Integer(+1)",
        "Integer(True)",
        "Integer(1.0)",
        "Integer(1, 2)",
        "Integer(x=1)",
        "Rational(1, -3)",
        "Rational(1, 0)",
        "Rational(1)",
        "Float('1.0')",
        "Float('1.0', precision=52)",
        "Float(1.0, precision=53)",
        "Float('1.0', '2', precision=53)",
        "Add(pi, pi, k=1)",
        "sin(pi, pi)",
        "Pow(pi)",
        "Pow(pi, pi, pi)",
        f"Pow(Integer(2), Add({X}, Integer(1)))",
        "foo(pi)",
        "x",
        "Integer",
        "pi.real",
        "Integer(1)(2)",
        "1 + 2",
        "Pow(Integer(2), Pow(Integer(0), Integer(-1)))",  # an exponent's 1/0
        "Integer(1",
        "Integer(\x00)",
    ],
)
def test_outside_the_grammar_is_a_grammar_error(text: str) -> None:
    """Malformed text is refused as malformed (GrammarError, exit 2), never read as something else."""
    with pytest.raises(GrammarError):
        parse(text)


def test_the_field_names_the_expression_in_every_refusal() -> None:
    with pytest.raises(GrammarError, match=r"^problem\.objective: unknown name 'x'"):
        parse("x", "problem.objective")
    with pytest.raises(GrammarError, match=r"^expression: an expression is a string, got int"):
        parse(3)
    with pytest.raises(GrammarError, match=r"^f: a variable exponent is not in the grammar"):
        parse(f"Pow(Integer(2), {X})", "f")
    with pytest.raises(GrammarError, match=r"^f: division by zero in an exponent"):
        parse("Pow(Integer(2), Pow(Integer(0), Integer(-1)))", "f")
    with pytest.raises(GrammarError, match=r"^f: not an expression of the grammar \(SyntaxError\)"):
        parse("Integer(1", "f")


def test_literal_refusals_say_what_was_expected() -> None:
    with pytest.raises(GrammarError, match=r"^f: expected an integer literal$"):
        parse("Integer(True)", "f")
    with pytest.raises(GrammarError, match=r"^f: expected a string literal$"):
        parse("Symbol(Integer(1), real=True)", "f")
    with pytest.raises(GrammarError, match=r"^f: expected a string literal$"):
        parse("Float(1.0, precision=53)", "f")


def test_sibling_calls_under_deep_nesting_are_counted_by_depth() -> None:
    """Each level closes a call before it opens the next (Add(sin(pi), Add(sin(pi), ...))): the
    depth is the levels still open, 300 here, refused as a limit before Python's parser (whose own
    limit of 200 nested parentheses would call it a syntax error) sees it."""
    text = "Add(sin(pi), " * 300 + "pi" + ")" * 300
    with pytest.raises(LimitError, match=r"^f: nested deeper than 60$"):
        parse(text, "f")
    text = "Add(" + "sin(pi), " * 400 + _nest(300) + ")"
    with pytest.raises(LimitError, match=r"^f: nested deeper than 60$"):
        parse(text, "f")


def test_a_text_read_twice_gives_the_same_tree() -> None:
    """The memo of trees by text returns what the text denotes, not a placeholder."""
    t = f"Add({X}, Integer(3))"
    first = parse(t)
    assert parse(t) == first == ("Add", ("S", "x"), ("Q", Fraction(3)))
    assert t in expr._READ


def test_the_memo_keeps_long_texts_within_its_character_budget(monkeypatch: pytest.MonkeyPatch) -> None:
    """A text longer than 8192 characters is remembered too (the repaired preset's leg-switch
    claims are up to 73 000), and the memo stops taking texts at _READ_CHARS characters in all;
    emptied, it counts again from 0."""
    long = "Add(" + ", ".join(f"Integer({k})" for k in range(1200)) + ")"
    assert len(long) > 8192
    parse(long)
    assert long in expr._READ and expr._read_chars[0] == len(long)
    monkeypatch.setattr(expr, "_READ_CHARS", len(long) + 20)
    short = f"Add({X}, Integer(7))"  # 39 characters: past the 20 left
    assert len(short) == 39
    parse(short)
    assert short not in expr._READ and expr._read_chars[0] == len(long)
    fits = "Integer(12345678901)"  # 20 characters: exactly the budget left
    assert len(fits) == 20
    parse(fits)
    assert fits in expr._READ and expr._read_chars[0] == len(long) + 20
    expr._READ.clear()
    parse(short)
    assert short in expr._READ and expr._read_chars[0] == len(short)
    monkeypatch.setattr(expr, "_READ_MAX", 1)
    parse(fits)  # a second text past the count limit
    assert fits not in expr._READ and expr._read_chars[0] == len(short)


# --------------------------------------------------------------------------- limits


def test_nesting_limit_is_sixty_exactly() -> None:
    """Depth MAX_DEPTH is accepted, one more is refused, and far deeper text is refused as
    a limit before Python's own parser (which would call it a syntax error) sees it."""
    assert expr.MAX_DEPTH == 60
    assert parse(_nest(60)) == _tree_nest(60)
    for k in (61, 150, 300, 5000):
        with pytest.raises(LimitError, match=r"^f: nested deeper than 60$"):
            parse(_nest(k), "f")


def test_siblings_are_not_nesting() -> None:
    """Parentheses that close do not add depth: a sum of 80 calls is two levels deep."""
    text = "Add(" + ", ".join(["sin(pi)"] * 80) + ")"
    assert parse(text) == ("Add", *[("sin", ("pi",))] * 80)
    text = "Add(" + ", ".join([_nest(30)] * 3) + ")"
    assert parse(text) == ("Add", *[_tree_nest(30)] * 3)


def test_node_limit_is_twenty_thousand_exactly() -> None:
    assert expr.MAX_NODES == 20_000
    ok = "Add(" + ",".join(["pi"] * (expr.MAX_NODES - 1)) + ")"
    assert len(parse(ok)) == expr.MAX_NODES
    over = "Add(" + ",".join(["pi"] * expr.MAX_NODES) + ")"
    with pytest.raises(LimitError, match=r"^f: more than 20000 nodes$"):
        parse(over, "f")


def test_text_limit_is_two_hundred_thousand_characters() -> None:
    assert expr.MAX_TEXT == 200_000
    assert parse("pi" + " " * (expr.MAX_TEXT - 2)) == ("pi",)
    with pytest.raises(LimitError, match=r"^f: 200001 characters is over the limit of 200000$"):
        parse("pi" + " " * (expr.MAX_TEXT - 1), "f")


def test_integer_limit_is_2048_bits() -> None:
    assert expr.MAX_INT_BITS == 2048
    big = 2**2048 - 1
    assert parse(f"Integer({big})") == ("Q", Fraction(big))
    assert parse(f"Integer({-big})") == ("Q", Fraction(-big))
    with pytest.raises(LimitError, match=r"^f: integer of 2049 bits is over the limit of 2048$"):
        parse(f"Integer({big + 1})", "f")
    with pytest.raises(LimitError, match="2049 bits"):
        parse(f"Rational(1, {big + 1})", "f")


@pytest.mark.parametrize(
    "exponent, ok",
    [
        ("Integer(64)", True),
        ("Integer(-64)", True),
        ("Integer(0)", True),
        ("Integer(65)", False),
        ("Integer(-65)", False),
        ("Rational(1, 64)", True),
        ("Rational(1, 65)", False),
        ("Rational(127, 2)", True),
        ("Rational(129, 2)", False),
        ("Rational(-129, 2)", False),
        ("Mul(Integer(8), Integer(8))", True),  # folded exactly: 64
        ("Mul(Integer(13), Integer(5))", False),  # 65
        ("Mul(Integer(130), Rational(1, 2))", False),
        ("Add(Integer(60), Integer(4))", True),
        ("Add(Integer(60), Integer(5))", False),
        ("Pow(Integer(2), Integer(6))", True),
        ("Pow(Integer(2), Integer(7))", False),
        ("Pow(Integer(-2), Integer(7))", False),  # -128
        ("Max(Integer(65), Integer(1))", False),
        ("Max(Integer(64), Integer(1))", True),
        ("Max(Integer(1), Integer(65))", False),  # the largest, wherever it stands
        ("Mul(Integer(65), Rational(1, 2))", True),  # 65/2: a product, not a quotient (2/65)
        ("Pow(Integer(2), Integer(-1))", True),  # 1/2: a negative power of a nonzero base
        ("Pow(Integer(0), Integer(0))", True),  # 0^0 = 1
        ("Min(Integer(65), Integer(1))", True),
        ("Min(Integer(65), Integer(66))", False),
        ("Abs(Integer(-65))", False),
        ("Abs(Integer(-64))", True),
        ("Pow(Integer(4), Rational(1, 2))", True),  # not rational by the grammar: not folded
        ("Add(pi, Integer(100))", True),  # irrational: not folded
        ("sin(Integer(100))", True),
    ],
)
def test_exponent_limit_on_its_exact_value(exponent: str, ok: bool) -> None:
    """|n| <= 64 and a denominator <= 64, on the exponent's exact value however it is written
    (sympy's root extraction of a long denominator runs for minutes)."""
    text = f"Pow({X}, {exponent})"
    if ok:
        assert parse(text)[0] == "Pow"
    else:
        with pytest.raises(
            LimitError, match=r"^f: exponent .* is over the limit \(\|n\| <= 64, denominator <= 64\)"
        ):
            parse(text, "f")


def test_a_long_exponent_is_refused_by_its_size() -> None:
    """An exponent folded to a value of 130 946 bits is named by its size: its decimal text would
    pass Python's 4300-digit limit of int-to-str (a ValueError, exit 3, before this was fixed)."""
    text = f"Pow({X}, Pow(Integer({2**2046}), Integer(64)))"
    with pytest.raises(LimitError, match=r"^f: exponent of 130946 bits is over the limit \(\|n\| <= 64"):
        parse(text, "f")


def test_an_exponent_over_the_limit_is_named_by_its_first_40_characters() -> None:
    with pytest.raises(LimitError, match=r"^f: exponent 1267650600228229401496703205376 is over the limit"):
        parse(f"Pow({X}, Mul(Integer({2**50}), Integer({2**50})))", "f")
    shown = str(2**200)[:40]
    with pytest.raises(LimitError, match=rf"^f: exponent {shown} is over the limit"):
        parse(f"Pow({X}, Mul(Integer({2**100}), Integer({2**100})))", "f")


def test_an_exponent_of_1024_bits_is_shown_and_one_of_1025_is_named_by_its_size() -> None:
    """The size cut is at 1024 bits (numerator and denominator counted, as ``_qbits`` counts):
    2**1022 is 1024 bits and is shown by its digits; 2**1023 is 1025 bits and is named by its
    size (a cut one bit lower or higher would show the other form)."""
    shown = str(2**1022)[:40]
    with pytest.raises(LimitError, match=rf"^f: exponent {shown} is over the limit"):
        parse(f"Pow({X}, Integer({2**1022}))", "f")
    with pytest.raises(LimitError, match=r"^f: exponent of 1025 bits is over the limit"):
        parse(f"Pow({X}, Integer({2**1023}))", "f")


LONG = "a" * 50


@pytest.mark.parametrize(
    "text, error, message",
    [
        (LONG, GrammarError, "f: unknown name '" + "a" * 40 + "'"),
        ("1 + 2", GrammarError, "f: BinOp is not in the expression grammar"),
        (
            "Symbol('x', real=foo)",
            GrammarError,
            "f: a symbol is Symbol('name', real=True) and carries no other assumption",
        ),
        ("Symbol('1x', real=True)", GrammarError, "f: symbol name '1x' is not an identifier"),
        (
            "Symbol('1" + "x" * 49 + "', real=True)",
            GrammarError,
            "f: symbol name '1" + "x" * 39 + "' is not an identifier",
        ),
        ("Rational(1.0, 2)", GrammarError, "f: expected an integer literal"),
        ("Rational(1, 2.0)", GrammarError, "f: expected an integer literal"),
        ("Rational(1, 0)", GrammarError, "f: a rational's denominator must be positive"),
        ("Float('1.0', precision=p)", GrammarError, "f: a float is Float('decimal', precision=53)"),
        ("Float('1.0')", GrammarError, "f: a float is Float('decimal', precision=53)"),
        (
            "Float('" + "1" * 50 + "', precision=53)",
            LimitError,
            "f: float literal '" + "1" * 40 + "' is not a bounded decimal",
        ),
        (
            "Float('" + "9" * 40 + "e999', precision=53)",
            LimitError,
            "f: float literal '" + "9" * 40 + "' is not finite",
        ),
        (LONG + "(pi, k=1)", GrammarError, "f: " + "a" * 40 + " takes no keyword arguments"),
        (LONG + "(pi)", GrammarError, "f: " + "a" * 40 + " with 1 arguments is not in the grammar"),
        ("sin(pi, pi)", GrammarError, "f: sin with 2 arguments is not in the grammar"),
        ("Add(pi)", GrammarError, "f: Add with 1 arguments is not in the grammar"),
    ],
)
def test_each_refusal_says_why(text: str, error: type, message: str) -> None:
    """What the writer of a document reads (exit 2, one line): the field, the construct, the rule."""
    with pytest.raises(error) as got:
        parse(text, "f")
    assert str(got.value) == message


def test_a_denominator_of_one_is_a_rational() -> None:
    assert parse("Rational(3, 1)") == ("Q", Fraction(3))


@pytest.mark.parametrize(
    "wrap",
    [
        lambda t: f"Add(pi, {t})",  # n-ary heads
        lambda t: f"Pow({t}, Integer(1))",  # a power's base
        lambda t: f"Pow(pi, {t})",  # a power's (constant) exponent
    ],
)
def test_depth_counts_one_per_level_under_every_head(wrap: Any) -> None:
    """40 levels are within MAX_DEPTH = 60 whichever head nests them (a level counted twice would
    refuse them at 31)."""
    t = "pi"
    for _ in range(40):
        t = wrap(t)
    assert parse(t)[0] in ("Add", "Pow")


def test_an_exponent_of_exactly_two_to_the_twenty_bits_is_folded() -> None:
    """The exponent's exact-size bound is the same 2^20 bits: at 2^20 it is folded (and then
    refused as an exponent over 64), past it refused before folding."""
    ok = _pows([2048] * 8)
    with pytest.raises(LimitError, match=r"^f: exponent of \d+ bits is over the limit \(\|n\| <= 64"):
        parse(f"Pow({X}, {ok})", "f")


def _pows(widths: list[int]) -> str:
    """A product of Pow(m, 64) factors whose value_bits are 64 times each width."""
    return "Mul(" + ", ".join(f"Pow(Integer({2 ** (w - 2)}), Integer(64))" for w in widths) + ")"


def test_exact_value_limit_is_two_to_the_twenty_bits() -> None:
    """A constant's exact value is bounded (value_bits) before sympy or the kernel folds it:
    exactly 2^20 bits pass, two more are refused, naming the bound."""
    assert expr.MAX_VALUE_BITS == 1 << 20
    ok = _pows([2048] * 8)  # 8 x 64 x 2048 = 2^20
    assert value_bits(parse(ok), {}) == 1 << 20
    with pytest.raises(
        LimitError, match=r"^f: its exact value may need 1048578 bits, over the limit of 1048576$"
    ):
        parse(f"Mul({ok}, Integer(1))", "f")
    # in an exponent the same bound is checked before the exponent is folded
    with pytest.raises(
        LimitError, match=r"^f: an exponent's exact value may need 1048578 bits, over 1048576$"
    ):
        parse(f"Pow({X}, Mul({ok}, Integer(1)))", "f")


@pytest.mark.parametrize(
    "text, var_bits, bits",
    [
        ("Integer(5)", {}, 4),  # 3 bits over 1
        ("Rational(-3, 8)", {}, 6),
        (X, {}, 1),
        (X, {"x": 9}, 9),
        (X, {"x": 0}, 1),
        (X, {"y": 9}, 1),
        (f"Add({X}, Integer(5), Integer(5))", {"x": 3}, 3 + 4 + 4 + 3),
        (f"Mul({X}, Integer(5), Integer(5))", {"x": 3}, 11),
        (f"Max({X}, Integer(5))", {"x": 2}, 4),
        (f"Min({X}, Integer(5))", {"x": 7}, 7),
        ("Abs(Integer(-5))", {}, 4),
        (f"Pow({X}, Integer(3))", {"x": 5}, 15),
        (f"Pow({X}, Integer(-3))", {"x": 5}, 15),
        (f"Pow({X}, Integer(0))", {"x": 5}, 5),
        ("Pow(Integer(5), Mul(Integer(2), Integer(3)))", {}, 4 * 64),  # a folded exponent: |n| <= 64
        ("Pow(Integer(5), Rational(1, 2))", {}, None),
        ("Pow(Integer(5), Mul(pi, Integer(0)))", {}, None),
        ("Pow(pi, Integer(2))", {}, None),
        ("pi", {}, None),
        ("E", {}, None),
        ("sin(Integer(1))", {}, None),
        ("Add(Integer(1), pi)", {}, None),
        ("Mul(pi, Integer(1))", {}, None),
    ],
)
def test_value_bits_is_the_stated_bound(text: str, var_bits: dict, bits: int | None) -> None:
    """value_bits: a sum pays one bit per term, a product the sum, a power |n| times its base,
    Max/Min/Abs the largest; None where the value is not rational by the grammar."""
    assert value_bits(parse(text), var_bits) == bits


# --------------------------------------------------------------------------- floats


def test_float_literals_are_bounded_finite_decimals() -> None:
    for text in ("1e999", "-1e999"):
        with pytest.raises(LimitError, match=r"^f: float literal '.*' is not finite$"):
            parse(f"Float('{text}', precision=53)", "f")
    for text in ("1e1000", "nan", "inf", "1" * 41, "0x10", "1.5e+3"):
        with pytest.raises(LimitError, match=r"is not a bounded decimal$"):
            parse(f"Float('{text}', precision=53)", "f")
    assert parse("Float('1e308', precision=53)") == ("Q", Fraction(1e308))
    assert parse("Float('5.', precision=53)") == ("Q", Fraction(5))


# --------------------------------------------------------------------------- rationals


@pytest.mark.parametrize(
    "text, value",
    [
        ("5", Fraction(5)),
        ("-5", Fraction(-5)),
        ("1/3", Fraction(1, 3)),
        ("-6/4", Fraction(-3, 2)),
        ("3/1", Fraction(3)),
        ("0" * 620, Fraction(0)),
        ("0/7", Fraction(0)),
    ],
)
def test_parse_rational_reads_p_and_p_over_q(text: str, value: Fraction) -> None:
    assert parse_rational(text, "f") == value


def test_parse_rational_refusals() -> None:
    with pytest.raises(GrammarError, match=r"^pt: zero denominator$"):
        parse_rational("1/0", "pt")
    for bad in ("0" * 621, "1.5", "1e3", "+1", "1/-3", "²", "", "1/", 3, None):
        with pytest.raises(LimitError, match=r"^pt: .* is not a bounded rational 'p' or 'p/q'$"):
            parse_rational(bad, "pt")
    with pytest.raises(LimitError, match=r"^pt: '1\.5' is not a bounded rational 'p' or 'p/q'$"):
        parse_rational("1.5", "pt")
    with pytest.raises(LimitError, match=r"^pt: 'int' is not a bounded rational 'p' or 'p/q'$"):
        parse_rational(3, "pt")
    with pytest.raises(LimitError, match=r"^pt: '" + "9" * 39 + r"\.' is not a bounded rational"):
        parse_rational("9" * 39 + "." + "0" * 20, "pt")
    big = 2**2048
    with pytest.raises(LimitError, match=r"^pt: integer of 2049 bits is over the limit of 2048$"):
        parse_rational(str(big), "pt")
    with pytest.raises(LimitError, match=r"^pt: integer of 2049 bits"):
        parse_rational(f"1/{big}", "pt")
    assert parse_rational(str(big - 1), "pt") == big - 1
    assert parse_rational(f"{2 * (big - 1)}/2", "pt") == big - 1  # the reduced value is bounded


# --------------------------------------------------------------------------- helpers


def test_distinct_names() -> None:
    assert distinct_names((x, sp.Symbol("y", real=True)), "f") == ["x", "y"]
    with pytest.raises(GrammarError, match=r"^f: 'x' is listed twice$"):
        distinct_names(["x", "y", "x"], "f")
    with pytest.raises(GrammarError, match=r"^f: 'y' is listed twice$"):
        distinct_names(["x", "y", "y", "z"], "f")
    long = "v" * 50
    with pytest.raises(GrammarError, match=r"^f: '" + "v" * 40 + r"' is listed twice$"):
        distinct_names([long, long], "f")


def test_variables_of() -> None:
    assert variables_of(parse(f"Add({X}, Mul(Symbol('y', real=True), pi), Integer(1))")) == {"x", "y"}
    assert variables_of(parse("Integer(1)")) == set()
    assert variables_of(("S", "z")) == {"z"}


@pytest.mark.parametrize(
    "e",
    [
        x + 1,
        x * sp.pi - sp.E,
        sp.Max(x, 0),
        sp.Min(x, -1),
        sp.Pow(x, 3),
        sp.sin(x),
        sp.cos(x),
        sp.tan(x),
        sp.atan(x),
        sp.exp(x),
        sp.log(x),
        sp.Abs(x),
        sp.Rational(-2, 3),
    ],
)
def test_to_sympy_inverts_tree_of(e: sp.Expr) -> None:
    assert to_sympy(tree_of(e)) == e


def test_to_sympy_refuses_what_is_not_a_head() -> None:
    with pytest.raises(GrammarError, match=r"^foo is not a head of the grammar$"):
        to_sympy(("foo", ("pi",)))
    with pytest.raises(GrammarError, match=r"^" + "a" * 40 + " is not a head of the grammar$"):
        to_sympy(("a" * 50,))
    with pytest.raises(
        GrammarError, match=r"^Max: sympy cannot build it \(The argument 'I' is not comparable\.\)$"
    ):
        to_sympy(("Max", ("Pow", ("Q", Fraction(-1)), ("Q", Fraction(1, 2))), ("Q", Fraction(0))))
    with pytest.raises(GrammarError, match=r"^Max: sympy cannot build it"):
        to_sympy(("Max", ("Pow", ("Q", Fraction(-1)), ("Q", Fraction(1, 2))), ("Q", Fraction(0))))


def test_basic_converts_numbers_only() -> None:
    assert basic(Fraction(3, 4)) == sp.Rational(3, 4) and isinstance(basic(Fraction(3, 4)), sp.Rational)
    assert basic(5) == sp.Integer(5) and isinstance(basic(5), sp.Integer)
    assert basic(x) is x
    for bad, name in ((True, "bool"), ("x", "str"), (1.5, "float")):
        with pytest.raises(CertificateError, match=rf"^not a sympy expression: {name}$"):
            basic(bad)


def test_tree_of_names_its_field() -> None:
    with pytest.raises(GrammarError, match=r"^expression: a symbol is Symbol"):
        tree_of(sp.Symbol("x"))
    with pytest.raises(GrammarError, match=r"^margin: a symbol is Symbol"):
        tree_of(sp.Symbol("x", positive=True), "margin")
    assert tree_of(Fraction(1, 2)) == ("Q", Fraction(1, 2))
