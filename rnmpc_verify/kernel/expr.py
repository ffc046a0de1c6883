"""The kernel's expression grammar: sympy ``srepr`` text read by ``ast.parse``, never evaluated.

Grammar (every other Python construct is refused)::

    expr   := Add(expr, ...) | Mul(expr, ...) | Pow(expr, expr) | Max(expr, ...) | Min(expr, ...)
            | sin(expr) | cos(expr) | tan(expr) | atan(expr) | exp(expr) | log(expr) | Abs(expr)
            | Integer(int) | Rational(int, int) | Float('decimal', precision=53)
            | Symbol('name', real=True) | pi | E

A variable exponent is refused; a constant one is bounded, |n| <= MAX_EXPONENT, whether it is a
literal or a rational-valued subexpression (``Pow(b, Mul(Integer(a), Integer(c)))`` is folded
exactly first, within the bit limit). The exact value of a tree is bounded before anything
computes it (:func:`value_bits`: the constant parts within MAX_VALUE_BITS at parse time; a
value at a point is computed exactly only within that bound, else enclosed in arb).

The tree it returns is made of tuples: ``("S", name)``, ``("Q", Fraction)``, ``("pi",)``,
``("E",)``, ``(head, child, ...)``. Variables carry no assumption beyond ``real``: a symbol with
any other assumption is refused, so nothing can be simplified on the strength of one. Every
limit below is checked before any arithmetic, and breaking one raises :class:`LimitError`
naming the field; anything else malformed raises :class:`GrammarError`.
"""

from __future__ import annotations

import ast
import re
from fractions import Fraction
from typing import Any

from ..errors import CertificateError

__all__ = [
    "GrammarError",
    "LimitError",
    "parse",
    "parse_rational",
    "variables_of",
    "distinct_names",
    "to_sympy",
    "basic",
    "tree_of",
    "MAX_TEXT",
    "MAX_DEPTH",
    "MAX_NODES",
    "MAX_INT_BITS",
    "MAX_EXPONENT",
    "MAX_VALUE_BITS",
    "value_bits",
    "FUNCTIONS",
]

#: characters in one expression string.
MAX_TEXT = 200_000
#: nesting depth of one expression tree.
MAX_DEPTH = 60
#: nodes in one expression tree.
MAX_NODES = 20_000
#: bits of any integer (numerator, denominator, coordinate).
MAX_INT_BITS = 2048
#: largest |n| of an integer exponent, and of a rational one's value and denominator (sympy's
#: root extraction of an integer runs for minutes on a denominator near 2^48).
MAX_EXPONENT = 64
#: bits (numerator and denominator) of an exact value the kernel computes or lets sympy fold.
MAX_VALUE_BITS = 1 << 20
#: digits of one rational literal "p" or "p/q" (bounds MAX_INT_BITS before conversion).
_MAX_DIGITS = 620

FUNCTIONS = ("sin", "cos", "tan", "atan", "exp", "log", "Abs")
_NARY = ("Add", "Mul", "Max", "Min")
_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]{0,63}\Z")
_DECIMAL = re.compile(r"-?[0-9]{1,40}(\.[0-9]{0,40})?(e-?[0-9]{1,3})?\Z")
_RATIONAL = re.compile(rf"-?[0-9]{{1,{_MAX_DIGITS}}}(/[0-9]{{1,{_MAX_DIGITS}}})?\Z")


class GrammarError(CertificateError):
    """Text that is not in the grammar (malformed input: exit 2)."""


class LimitError(CertificateError):
    """Input over a size limit (exit 2); the message names the field and the limit."""


def _int(value: Any, field: str) -> int:
    if type(value) is not int:
        raise GrammarError(f"{field}: expected an integer literal")
    if value.bit_length() > MAX_INT_BITS:
        raise LimitError(f"{field}: integer of {value.bit_length()} bits is over the limit of {MAX_INT_BITS}")
    return value


def _literal_int(node: ast.AST, field: str) -> int:
    neg = isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub)
    inner = node.operand if isinstance(node, ast.UnaryOp) and neg else node
    if not (isinstance(inner, ast.Constant) and type(inner.value) is int):
        raise GrammarError(f"{field}: expected an integer literal")
    v = _int(inner.value, field)
    return -v if neg else v


def _string(node: ast.AST, field: str) -> str:
    if not (isinstance(node, ast.Constant) and type(node.value) is str):
        raise GrammarError(f"{field}: expected a string literal")
    return node.value


class _Reader:
    def __init__(self, field: str) -> None:
        self.field = field
        self.nodes = 0

    def read(self, node: ast.AST, depth: int) -> tuple:
        self.nodes += 1
        if self.nodes > MAX_NODES:
            raise LimitError(f"{self.field}: more than {MAX_NODES} nodes")
        if depth > MAX_DEPTH:
            raise LimitError(f"{self.field}: nested deeper than {MAX_DEPTH}")
        f = self.field
        if isinstance(node, ast.Name):
            if node.id == "pi":
                return ("pi",)
            if node.id == "E":
                return ("E",)
            raise GrammarError(f"{f}: unknown name {node.id[:40]!r}")
        if not (isinstance(node, ast.Call) and isinstance(node.func, ast.Name)):
            raise GrammarError(f"{f}: {type(node).__name__} is not in the expression grammar")
        head, args, kw = node.func.id, node.args, node.keywords
        if head == "Symbol":
            if len(args) != 1 or [(k.arg, type(k.value), getattr(k.value, "value", None)) for k in kw] != [
                ("real", ast.Constant, True)
            ]:
                raise GrammarError(
                    f"{f}: a symbol is Symbol('name', real=True) and carries no other assumption"
                )
            name = _string(args[0], f)
            if not _NAME.match(name):
                raise GrammarError(f"{f}: symbol name {name[:40]!r} is not an identifier")
            return ("S", name)
        if head == "Integer" and len(args) == 1 and not kw:
            return ("Q", Fraction(_literal_int(args[0], f)))
        if head == "Rational" and len(args) == 2 and not kw:
            p, q = _literal_int(args[0], f), _literal_int(args[1], f)
            if q <= 0:
                raise GrammarError(f"{f}: a rational's denominator must be positive")
            return ("Q", Fraction(p, q))
        if head == "Float":
            if len(args) != 1 or [(k.arg, getattr(k.value, "value", None)) for k in kw] != [
                ("precision", 53)
            ]:
                raise GrammarError(f"{f}: a float is Float('decimal', precision=53)")
            text = _string(args[0], f)
            if not _DECIMAL.match(text):
                raise LimitError(f"{f}: float literal {text[:40]!r} is not a bounded decimal")
            x = float(text)
            if x != x or x in (float("inf"), float("-inf")):
                raise LimitError(f"{f}: float literal {text[:40]!r} is not finite")
            return ("Q", Fraction(x))  # the exact binary value the 53-bit float denotes
        if kw:
            raise GrammarError(f"{f}: {head[:40]} takes no keyword arguments")
        if head in _NARY and len(args) >= 2:
            return (head, *(self.read(a, depth + 1) for a in args))
        if head in FUNCTIONS and len(args) == 1:
            return (head, self.read(args[0], depth + 1))
        if head == "Pow" and len(args) == 2:
            base = self.read(args[0], depth + 1)
            ex = self.read(args[1], depth + 1)
            if variables_of(ex):
                raise GrammarError(f"{f}: a variable exponent is not in the grammar")
            e = _fold(ex, f)
            if e is not None and (
                (e.denominator == 1 and abs(e.numerator) > MAX_EXPONENT)
                or (e.denominator > 1 and (abs(e) > MAX_EXPONENT or e.denominator > MAX_EXPONENT))
            ):
                # a long value is named by its size: str() of an integer past 4300 digits raises
                shown = str(e) if _qbits(e) <= 1024 else f"of {_qbits(e)} bits"
                raise LimitError(
                    f"{f}: exponent {shown[:40]} is over the limit "
                    f"(|n| <= {MAX_EXPONENT}, denominator <= {MAX_EXPONENT})"
                )
            return ("Pow", base, ex)
        raise GrammarError(f"{f}: {head[:40]} with {len(args)} arguments is not in the grammar")


#: trees of texts read before (a tree is a pure function of its text, limits included; a
#: document repeats its problems in the prescan, the evidence and the rebuilt claims); at most
#: _READ_MAX texts of _READ_CHARS characters in all, so it stays bounded (the repaired preset's
#: leg-switch claims are texts of up to 73 000 characters, 1.4 million in all).
_READ: dict[str, tuple] = {}
_READ_MAX, _READ_CHARS = 4096, 1 << 23
_read_chars = [0]


def parse(text: Any, field: str = "expression") -> tuple:
    """The tree of one srepr string (see the module's grammar), within every limit."""
    if not isinstance(text, str):
        raise GrammarError(f"{field}: an expression is a string, got {type(text).__name__}")
    tree = _READ.get(text)
    if tree is None:
        tree = _parse(text, field)
        if not _READ:  # emptied (testing.caches clears it): its count starts again
            _read_chars[0] = 0
        if len(_READ) < _READ_MAX and _read_chars[0] + len(text) <= _READ_CHARS:
            _READ[text] = tree
            _read_chars[0] += len(text)
    return tree


def _parse(text: str, field: str) -> tuple:
    if len(text) > MAX_TEXT:
        raise LimitError(f"{field}: {len(text)} characters is over the limit of {MAX_TEXT}")
    depth = level = 0
    for ch in text:  # before ast.parse, whose own recursion is not ours to bound
        if ch == "(":
            level += 1
            depth = max(depth, level)
        elif ch == ")":
            level -= 1
    if depth > MAX_DEPTH:
        raise LimitError(f"{field}: nested deeper than {MAX_DEPTH}")
    try:
        tree = ast.parse(text, mode="eval")
    except (SyntaxError, ValueError, MemoryError, RecursionError) as exc:
        raise GrammarError(f"{field}: not an expression of the grammar ({type(exc).__name__})") from None
    out = _Reader(field).read(tree.body, 0)
    bits = value_bits(out, {})
    if bits is not None and bits > MAX_VALUE_BITS:  # what sympy or the exact evaluation would build
        raise LimitError(f"{field}: its exact value may need {bits} bits, over the limit of {MAX_VALUE_BITS}")
    return out


def _qbits(q: Fraction) -> int:
    return q.numerator.bit_length() + q.denominator.bit_length()


def value_bits(t: tuple, var_bits: dict[str, int]) -> int | None:
    """An upper bound of the bits (numerator and denominator) of the exact value of ``t``, a
    variable ``v`` counted as ``var_bits[v]`` bits (1 when not given); None when the value is not
    rational by the grammar (pi, E, a function, a non-integer power). Checked before any exact
    arithmetic: a sum of fractions needs at most the sum of their sizes and one bit per term, a
    product the sum, an integer power |n| times its base's."""
    head = t[0]
    if head == "Q":
        return _qbits(t[1])
    if head == "S":
        return max(1, var_bits.get(t[1], 1))
    if head == "Pow":
        b = value_bits(t[1], var_bits)
        ex = t[2]
        if ex[0] != "Q":  # a constant tree: rational only if it is, at most |MAX_EXPONENT| then
            return None if b is None or value_bits(ex, var_bits) is None else b * MAX_EXPONENT
        if b is None or ex[1].denominator != 1:
            return None
        return b * max(1, abs(ex[1].numerator))
    if head not in ("Add", "Mul", "Max", "Min", "Abs"):
        return None
    kids = [value_bits(c, var_bits) for c in t[1:]]
    known = [k for k in kids if k is not None]
    if len(known) != len(kids):
        return None
    if head in ("Max", "Min", "Abs"):
        return max(known)
    return sum(known) + (len(known) if head == "Add" else 0)


def _fold(t: tuple, field: str) -> Fraction | None:
    """The exact value of a constant tree, None when it is not rational by the grammar (its size
    bounded by :func:`value_bits` before it is computed)."""
    bits = value_bits(t, {})
    if bits is None or variables_of(t):
        return None
    if bits > MAX_VALUE_BITS:
        raise LimitError(f"{field}: an exponent's exact value may need {bits} bits, over {MAX_VALUE_BITS}")

    def go(u: tuple) -> Fraction | None:
        head = u[0]
        if head == "Q":
            return u[1]
        if head not in ("Add", "Mul", "Pow", "Max", "Min", "Abs"):
            return None
        got = [go(c) for c in u[1:]]
        vals = [v for v in got if v is not None]
        if len(vals) != len(got):
            return None
        if head == "Add":
            return sum(vals, Fraction(0))
        if head == "Mul":
            out = Fraction(1)
            for v in vals:
                out *= v
            return out
        if head == "Pow":
            if vals[1].denominator != 1:
                return None  # b^(p/q): not rational by the grammar
            if vals[0] == 0 and vals[1] < 0:
                raise GrammarError(f"{field}: division by zero in an exponent")
            return vals[0] ** int(vals[1])
        return max(vals) if head == "Max" else min(vals) if head == "Min" else abs(vals[0])

    return go(t)


def parse_rational(text: Any, field: str) -> Fraction:
    """An exact rational written "p" or "p/q" (decimal digits only, bounded size)."""
    if not isinstance(text, str) or not _RATIONAL.match(text):
        shown = text[:40] if isinstance(text, str) else type(text).__name__
        raise LimitError(f"{field}: {shown!r} is not a bounded rational 'p' or 'p/q'")
    num, _, den = text.partition("/")
    q = int(den) if den else 1
    if q == 0:
        raise GrammarError(f"{field}: zero denominator")
    v = Fraction(int(num), q)
    _int(v.numerator, field)
    _int(v.denominator, field)
    return v


def distinct_names(names: Any, field: str) -> list[str]:
    """``names`` as a list, each once: a cell or a point maps a name to one value, so a name
    listed twice would let its second box stand for the first (GrammarError)."""
    out = [str(v) for v in names]
    if len(set(out)) != len(out):
        twice = next(v for v in out if out.count(v) > 1)
        raise GrammarError(f"{field}: {twice[:40]!r} is listed twice")
    return out


def variables_of(t: tuple) -> set[str]:
    if t[0] == "S":
        return {t[1]}
    out: set[str] = set()
    for c in t[1:]:
        if isinstance(c, tuple):
            out |= variables_of(c)
    return out


def to_sympy(t: tuple) -> Any:
    """The sympy expression of a tree (built from whitelisted constructors, within the limits)."""
    import sympy as sp

    head = t[0]
    if head == "S":
        return sp.Symbol(t[1], real=True)
    if head == "Q":
        return sp.Rational(t[1].numerator, t[1].denominator)
    if head == "pi":
        return sp.pi
    if head == "E":
        return sp.E
    if head not in ("Pow", *_NARY, *FUNCTIONS):
        raise GrammarError(f"{str(head)[:40]} is not a head of the grammar")
    args = [to_sympy(c) for c in t[1:]]
    if head in _PERIODIC and not _has_symbol(t[1]) and not _moderate(t[1]):
        raise LimitError(
            f"{head}: a constant argument beyond 2^{_PERIODIC_BITS} in magnitude (sympy would reduce it "
            "modulo pi with as many digits of pi, which never ends for tan(exp(10^300)))"
        )
    try:
        return getattr(sp, head)(*args)  # each head names its sympy class
    # e.g. Max over a non-real argument: sympy refuses it; or atan(tan(n)) for a huge n, whose
    # relational TypeError sympy's cache wrapper turns into an AttributeError; or mpmath's
    # recursion for the digits of pi a huge argument asks for
    except (ValueError, TypeError, AttributeError, RecursionError) as e:
        raise GrammarError(f"{head}: sympy cannot build it ({str(e)[:80]})") from None


#: sympy reduces a periodic function's constant argument modulo pi, with digits of pi in
#: proportion to the argument's size: such an argument is bounded before sympy sees it
_PERIODIC = ("sin", "cos", "tan")
_PERIODIC_BITS = 64


def _has_symbol(t: tuple) -> bool:
    return t[0] == "S" or any(isinstance(c, tuple) and _has_symbol(c) for c in t[1:])


def _moderate(t: tuple) -> bool:
    """Whether a constant tree's value is proved finite and below 2^64 in magnitude (the
    kernel's own ball arithmetic: no sympy, no digits of pi beyond the ball's precision)."""
    from flint import arb

    from .arith import enclose

    try:
        v = enclose(t, {}, "ball")
    except (CertificateError, ValueError, ArithmeticError):  # Undefined (a pole, an overflow) included
        return False
    return bool(v.is_finite() and abs(v) < arb(2) ** _PERIODIC_BITS)


def basic(x: Any) -> Any:
    """A sympy number or expression from the theory (a Python int or Fraction converted; no
    string is ever turned into an expression)."""
    import sympy as sp

    if isinstance(x, sp.Basic):
        return x
    if isinstance(x, Fraction):
        return sp.Rational(x.numerator, x.denominator)
    if isinstance(x, int) and not isinstance(x, bool):
        return sp.Integer(x)
    raise CertificateError(f"not a sympy expression: {type(x).__name__}")


def tree_of(e: Any, field_name: str = "expression") -> tuple:
    """The kernel tree of a sympy expression (through its srepr text and the grammar)."""
    from .printing import srepr  # sympy's srepr text, each shared subexpression printed once

    return parse(srepr(basic(e)), field_name)
