"""Formulas for display: sympy text to decimals and to presentation MathML.

The checklist keeps exact values (rationals such as ``-8575860843164467/140737488355328``) in
its JSON; a reader wants ``-60.94``. Three helpers, each safe on text read back from a file:

* :func:`parse` reads sympy's ``str`` form (``-4399*e_theta**2/10000 + e_x*sin(e_theta)``) with
  Python's own parser (``ast``) and builds the expression from a whitelist of operators and
  functions: nothing is evaluated, and text over :data:`MAX_TEXT` characters is refused.
* :func:`decimal_text` shows the numbers of such a text as decimals (the whole text as one
  number when it has no symbol left, e.g. ``-60.94 + pi/6`` becomes ``-60.42``).
* :func:`simplified` simplifies (``trigsimp``) and rounds an expression for display;
  :func:`mathml` renders one as presentation MathML (``sympy.mathml(..., printer="presentation")``),
  which browsers lay out natively, so the report stays one self-contained file.
"""

from __future__ import annotations

import ast
import operator
import re
from collections.abc import Callable
from functools import lru_cache
from typing import Any

import sympy as sp

__all__ = ["parse", "decimal_text", "simplified", "mathml", "safe_mathml", "inequality_parts", "MAX_TEXT"]

MAX_TEXT = 4000  # characters: longer text is shown as given, never parsed
MAX_OPS = 400  # sympy operations: larger expressions are not simplified
_FUNCS: dict[str, Callable[..., Any]] = {
    "sin": sp.sin,
    "cos": sp.cos,
    "tan": sp.tan,
    "atan": sp.atan,
    "asin": sp.asin,
    "acos": sp.acos,
    "exp": sp.exp,
    "log": sp.log,
    "sqrt": sp.sqrt,
    "Abs": sp.Abs,
    "Max": sp.Max,
    "Min": sp.Min,
    "sign": sp.sign,
}
_CONSTS = {"pi": sp.pi, "E": sp.E, "oo": sp.oo}
_BINOPS: dict[type, Callable[[Any, Any], Any]] = {
    ast.Add: operator.add,
    ast.Sub: operator.sub,
    ast.Mult: operator.mul,
    ast.Div: operator.truediv,
    ast.Pow: operator.pow,
}
_RATIONAL = re.compile(r"(?<![\w.])(-?\d+)/(\d+)(?![\w.])")


class _Refused(ValueError):
    pass


def _build(node: ast.AST) -> Any:
    if isinstance(node, ast.Expression):
        return _build(node.body)
    if (
        isinstance(node, ast.Constant)
        and isinstance(node.value, (int, float))
        and not isinstance(node.value, bool)
    ):
        return sp.Integer(node.value) if isinstance(node.value, int) else sp.Float(node.value)
    if isinstance(node, ast.Name):
        if node.id in _CONSTS:
            return _CONSTS[node.id]
        return sp.Symbol(node.id, real=True)
    if isinstance(node, ast.BinOp) and type(node.op) in _BINOPS:
        return _BINOPS[type(node.op)](_build(node.left), _build(node.right))
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
        v = _build(node.operand)
        return -v if isinstance(node.op, ast.USub) else v
    if (
        isinstance(node, ast.Call)
        and isinstance(node.func, ast.Name)
        and node.func.id in _FUNCS
        and not node.keywords
    ):
        return _FUNCS[node.func.id](*(_build(a) for a in node.args))
    raise _Refused(type(node).__name__)


@lru_cache(maxsize=512)
def parse(text: str) -> sp.Expr | None:
    """The sympy expression of sympy ``str`` text, or None when it is not one (or too long)."""
    if not isinstance(text, str) or len(text) > MAX_TEXT or not text.strip():
        return None
    try:
        tree = ast.parse(text.strip(), mode="eval")
        return sp.sympify(_build(tree)) if tree else None
    except (SyntaxError, _Refused, TypeError, ValueError, ZeroDivisionError, RecursionError):
        return None


def _num(x: Any, digits: int) -> str:
    v = float(x)
    return "0" if v == 0 else f"{v:.{digits}g}"


def decimal_text(text: str, digits: int = 4) -> str:
    """``text`` with its exact numbers shown as decimals; text that is not a formula unchanged."""
    if not _RATIONAL.search(text) and "pi" not in text:
        return text
    e = parse(text)
    if e is not None and not e.free_symbols and e.is_number and e.is_finite:
        return _num(e, digits)
    return _RATIONAL.sub(lambda m: _num(int(m.group(1)) / int(m.group(2)), digits), text)


def _pythagoras(e: sp.Expr) -> sp.Expr:
    """``sin(a)**2`` replaced by ``1 - cos(a)**2`` and expanded: sums such as
    ``x**2 sin(t)**2/2 + x**2 cos(t)**2/2`` collapse to ``x**2/2`` (``trigsimp`` does this too,
    but takes a second per expression)."""
    return sp.expand(
        e.replace(
            lambda t: t.is_Pow and t.base.func == sp.sin and t.exp.is_Integer and t.exp >= 2,
            lambda t: (
                (1 - sp.cos(t.base.args[0]) ** 2) ** (t.exp // 2) * sp.sin(t.base.args[0]) ** (t.exp % 2)
            ),
        )
    )


def simplified(e: sp.Expr, digits: int = 4) -> sp.Expr:
    """``e`` simplified (expanded, sin^2 + cos^2 = 1) with its numbers rounded to ``digits``."""
    if sp.count_ops(e) <= MAX_OPS:
        try:
            e = _pythagoras(e) if e.has(sp.sin) else sp.expand(e)
        except (TypeError, ValueError, RecursionError):  # keep the expression as it came
            pass
    return e.xreplace(
        {n: sp.Float(n, digits) for n in e.atoms(sp.Number) if not n.is_Integer or abs(int(n)) >= 10**digits}
    )


def mathml(e: Any) -> str:
    """Presentation MathML of ``e``, wrapped in a ``<math>`` element."""
    body = sp.mathml(e, printer="presentation")
    return f'<math xmlns="http://www.w3.org/1998/Math/MathML" display="inline">{body}</math>'


def inequality_parts(text: str) -> tuple[sp.Expr, str, sp.Expr] | None:
    """``"lhs <= rhs"`` as (lhs, operator, rhs) expressions, or None."""
    for op in ("<=", ">=", "<", ">", "=="):
        if op in text:
            left, _, right = text.partition(op)
            lhs, rhs = parse(left), parse(right)
            if lhs is not None and rhs is not None:
                return lhs, op, rhs
            return None
    return None


_TAGS = frozenset(
    "math mrow mi mn mo ms msup msub msubsup mfrac msqrt mroot mfenced mtable mtr mtd "
    "mtext mspace mover munder munderover mstyle mpadded mphantom semantics".split()
)
_ATTRS = frozenset(
    "xmlns display mathvariant fence separators open close stretchy linethickness "
    "columnalign lspace rspace form accent".split()
)
_TAG = re.compile(r"<(/?)([A-Za-z][\w:-]*)((?:\s+[\w:-]+\s*=\s*\"[^\"<>]*\")*)\s*(/?)>")
_ATTR = re.compile(r"([\w:-]+)\s*=")


def safe_mathml(text: str) -> str:
    """``text`` when it is MathML made only of presentation elements and layout attributes (what
    :func:`mathml` writes), else "": a report document read back from a file cannot smuggle
    markup into the HTML through its formulas."""
    if not isinstance(text, str) or not text.startswith("<math") or len(text) > 20 * MAX_TEXT:
        return ""
    rest = _TAG.sub("", text)
    if "<" in rest or ">" in rest:
        return ""
    for m in _TAG.finditer(text):
        if m.group(2) not in _TAGS or any(a not in _ATTRS for a in _ATTR.findall(m.group(3))):
            return ""
    return text
