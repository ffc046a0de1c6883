"""sympy's ``srepr`` and ``str`` of an expression, each subexpression printed once.

Why: a claim's sympy expression is a DAG (a plan's step k holds step k-1's objects several
times), which sympy's printers walk as a tree: the leg switch's claims print 75 000 nodes from
6 300 distinct ones, and the ordering of every Add's terms is redone at each occurrence. These
printers remember the text of each non-atomic subexpression by identity (the memo keeps the
object, so an id is not reused while it is in the memo) and return exactly the text sympy's own
printer gives: a non-atomic expression's text does not depend on where it occurs (only a Float
at the top level prints differently, and atoms are never remembered).
"""

from __future__ import annotations

from typing import Any

import sympy as sp
from sympy.printing.repr import ReprPrinter
from sympy.printing.str import StrPrinter

__all__ = ["srepr", "sstr"]


class _Memo:
    _memo: dict[int, tuple[Any, str]]

    def _print(self, expr: Any, **kwargs: Any) -> str:
        if kwargs or not isinstance(expr, sp.Basic) or not expr.args:
            return super()._print(expr, **kwargs)  # type: ignore[misc]
        got = self._memo.get(id(expr))
        if got is not None and got[0] is expr:
            return got[1]
        text: str = super()._print(expr)  # type: ignore[misc]
        self._memo[id(expr)] = (expr, text)
        return text


class _Repr(_Memo, ReprPrinter):
    def __init__(self) -> None:
        super().__init__()
        self._memo = {}


class _Str(_Memo, StrPrinter):
    def __init__(self) -> None:
        super().__init__({"order": None})  # str(expr) is sstr(expr, order=None)
        self._memo = {}


def srepr(e: Any) -> str:
    """``sympy.srepr(e)``."""
    return str(_Repr().doprint(e))


def sstr(e: Any) -> str:
    """``str(e)`` of a sympy expression."""
    return str(_Str().doprint(e))
