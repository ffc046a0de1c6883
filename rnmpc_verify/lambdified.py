"""sympy's ``lambdify`` without its docstring.

``sp.lambdify`` prints the whole expression with ``str`` for the generated function's docstring,
which was a third of each call on the for-all statements the falsifier and the closed forms
compile (and a check compiles hundreds). The generated code, its namespace and so every value
it computes are sympy's own; only ``__doc__`` is shorter.
"""

from __future__ import annotations

from typing import Any

import sympy as sp

__all__ = ["lambdify"]


def lambdify(args: Any, expr: Any, modules: Any = None) -> Any:
    """``sp.lambdify(args, expr, modules)`` with the docstring's expression left out."""
    return sp.lambdify(args, expr, modules=modules, docstring_limit=0)
