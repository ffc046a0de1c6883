"""Exact serialisation and rigorous evaluation of the sympy expressions of a ForallProblem.

Every engine and the re-checker go through this module, so that what a certificate claims and
what ``recheck`` verifies are computed by the same (small) code:

* :func:`problem_to_json` / :func:`problem_from_json` — the problem as ``srepr`` strings and exact
  box bounds; parsing uses a whitelist of sympy constructors, never a bare ``eval``.
* :func:`compile_interval` — one sympy expression list turned, once, into a Python function over
  interval values: python-flint ``arb`` balls (outward rounded, the sound backend) or mpmath's
  ``iv`` intervals (used only as the benchmark's reference).
* :func:`point_sign` — the certain sign of an expression at an exact rational point: exact
  rational arithmetic when the expression is rational, else ``arb`` at rising precision.
* :func:`box_point` — the exact value ``lo + t (hi - lo)`` of a relative coordinate ``t``.

Floats inside expressions (design numbers) are taken at their exact binary value, which is the
number the design file denotes after parsing; nothing is rounded silently.
"""

from __future__ import annotations

import itertools
from fractions import Fraction
from typing import Any, Callable, Sequence

import sympy as sp
from flint import arb, ctx, fmpq

from ..errors import CertificateError
from .problem import ForallProblem

__all__ = [
    "problem_to_json",
    "problem_from_json",
    "compile_interval",
    "arb_const",
    "arb_hull",
    "point_sign",
    "box_point",
    "frac_str",
    "parse_frac",
]

# --------------------------------------------------------------------------- serialisation

_SAFE = {name: getattr(sp, name) for name in (
    "Symbol", "Dummy", "Integer", "Rational", "Float", "Add", "Mul", "Pow", "sin", "cos", "tan",
    "atan", "exp", "log", "Abs", "Max", "Min", "sqrt", "pi", "E",
    "Tuple", "oo", "S")}
_SAFE["true"] = True
_SAFE["false"] = False


def _parse(text: str) -> sp.Expr:
    if not isinstance(text, str) or "__" in text or "lambda" in text:
        raise CertificateError(f"expression {text!r} is not a sympy srepr string")
    try:
        return eval(text, {"__builtins__": {}}, dict(_SAFE))  # noqa: S307 - whitelisted names only
    except Exception as exc:  # noqa: BLE001 - any parse failure is a malformed document
        raise CertificateError(f"cannot parse expression {text[:80]!r}: {exc}") from exc


def problem_to_json(p: ForallProblem) -> dict[str, Any]:
    """The problem, exactly: symbols, box bounds and expressions as ``srepr`` strings."""
    return {
        "name": p.name,
        "description": p.description,
        "claim": "objective <= 0 for every point of the box where every constraint is <= 0",
        "variables": [sp.srepr(v) for v in p.variables],
        "box": [[sp.srepr(sp.sympify(a)), sp.srepr(sp.sympify(b))] for a, b in p.box],
        "objective": sp.srepr(sp.sympify(p.objective)),
        "constraints": [sp.srepr(sp.sympify(g)) for g in p.constraints],
        "readable": {
            "variables": [str(v) for v in p.variables],
            "box": [[str(a), str(b)] for a, b in p.box],
            "objective": str(p.objective),
            "constraints": [str(g) for g in p.constraints],
        },
    }


def problem_from_json(doc: dict[str, Any]) -> ForallProblem:
    try:
        variables = tuple(_parse(v) for v in doc["variables"])
        box = tuple((_parse(a), _parse(b)) for a, b in doc["box"])
        objective = _parse(doc["objective"])
        constraints = tuple(_parse(g) for g in doc.get("constraints", []))
    except (KeyError, TypeError, ValueError) as exc:
        if isinstance(exc, CertificateError):
            raise
        raise CertificateError(f"problem section malformed: {exc!r}") from exc
    if not all(isinstance(v, sp.Symbol) for v in variables):
        raise CertificateError("problem variables must be sympy Symbols")
    try:
        return ForallProblem(name=str(doc.get("name", "")), variables=variables, box=box,
                             objective=objective, constraints=constraints,
                             description=str(doc.get("description", "")))
    except ValueError as exc:
        raise CertificateError(str(exc)) from exc


def frac_str(x: Fraction) -> str:
    return f"{x.numerator}/{x.denominator}" if x.denominator != 1 else str(x.numerator)


def parse_frac(s: Any) -> Fraction:
    try:
        return Fraction(str(s))
    except (ValueError, ZeroDivisionError) as exc:
        raise CertificateError(f"not a rational number: {s!r}") from exc


# --------------------------------------------------------------------------- interval compilation

def _q(r: sp.Rational | Fraction) -> fmpq:
    return fmpq(int(r.numerator if isinstance(r, Fraction) else r.p),
                int(r.denominator if isinstance(r, Fraction) else r.q))


def arb_const(e: sp.Expr) -> arb:
    """An arb ball enclosing the constant sympy expression ``e``."""
    f = compile_interval([sp.sympify(e)], (), "arb")
    return f()[0]


def arb_hull(a: arb, b: arb) -> arb:
    return a.union(b)


class _ArbOps:
    """Interval primitives over arb; squares and Abs keep their sign information."""

    name = "arb"

    @staticmethod
    def const(r: Fraction | sp.Rational) -> arb:
        return arb(_q(r))

    pi = staticmethod(lambda: arb.pi())
    e = staticmethod(lambda: arb(1).exp())

    @staticmethod
    def pow_int(x: arb, n: int) -> arb:
        if n == 0:
            return arb(1)
        if n < 0:
            return 1 / _ArbOps.pow_int(x, -n)
        if n % 2 == 0:
            lo, hi = x.abs_lower(), x.abs_upper()
            return (lo ** n).union(hi ** n)
        return x ** n

    @staticmethod
    def pow_gen(x: arb, y: arb) -> arb:
        return x ** y

    sqrt = staticmethod(lambda x: x.sqrt())
    sin = staticmethod(lambda x: x.sin())
    cos = staticmethod(lambda x: x.cos())
    tan = staticmethod(lambda x: x.tan())
    atan = staticmethod(lambda x: x.atan())
    exp = staticmethod(lambda x: x.exp())
    log = staticmethod(lambda x: x.log())

    @staticmethod
    def abs(x: arb) -> arb:
        return x.abs_lower().union(x.abs_upper())

    @staticmethod
    def max(*xs: arb) -> arb:
        out = xs[0]
        for y in xs[1:]:
            out = out.max(y)
        return out

    @staticmethod
    def min(*xs: arb) -> arb:
        out = xs[0]
        for y in xs[1:]:
            out = out.min(y)
        return out


class _IvOps:
    """The same primitives over mpmath.iv (the benchmark's reference implementation)."""

    name = "mpmath_iv"

    def __init__(self) -> None:
        import mpmath

        self.iv = mpmath.iv

    def const(self, r: Fraction | sp.Rational) -> Any:
        p, q = (r.numerator, r.denominator) if isinstance(r, Fraction) else (r.p, r.q)
        return self.iv.mpf(p) / q

    def pi(self) -> Any:
        return self.iv.pi

    def e(self) -> Any:
        return self.iv.e

    def pow_int(self, x: Any, n: int) -> Any:
        return x ** n

    def pow_gen(self, x: Any, y: Any) -> Any:
        return x ** y

    def sqrt(self, x: Any) -> Any:
        return self.iv.sqrt(x)

    def sin(self, x: Any) -> Any:
        return self.iv.sin(x)

    def cos(self, x: Any) -> Any:
        return self.iv.cos(x)

    def tan(self, x: Any) -> Any:
        return self.iv.tan(x)

    def atan(self, x: Any) -> Any:
        return self.iv.atan(x)

    def exp(self, x: Any) -> Any:
        return self.iv.exp(x)

    def log(self, x: Any) -> Any:
        return self.iv.log(x)

    def abs(self, x: Any) -> Any:
        return abs(x)

    def max(self, *xs: Any) -> Any:
        lo = max(x.a for x in xs)
        hi = max(x.b for x in xs)
        return self.iv.mpf([lo, hi])

    def min(self, *xs: Any) -> Any:
        lo = min(x.a for x in xs)
        hi = min(x.b for x in xs)
        return self.iv.mpf([lo, hi])


_UNARY = {sp.sin: "sin", sp.cos: "cos", sp.tan: "tan", sp.atan: "atan", sp.exp: "exp",
          sp.log: "log", sp.Abs: "abs"}


def compile_interval(exprs: Sequence[sp.Expr], variables: Sequence[sp.Symbol],
                     backend: str = "arb") -> Callable[..., list[Any]]:
    """Compile ``exprs`` into ``fn(*intervals) -> [interval, ...]`` (common subexpressions shared).

    Integer powers use the even-power rule (a square is never negative), so an enclosure near zero
    keeps its sign; every other operation is the backend's own outward-rounded one.
    """
    ops: Any = _ArbOps if backend == "arb" else _IvOps()
    exprs = [sp.sympify(e) for e in exprs]
    replacements, reduced = sp.cse(exprs, optimizations=None)
    lines: list[str] = []
    consts: dict[str, Any] = {}
    names: dict[sp.Expr, str] = {v: f"v{i}" for i, v in enumerate(variables)}
    counter = itertools.count()

    def const(value: Any) -> str:
        key = f"c{next(counter)}"
        consts[key] = value
        return key

    def go(e: sp.Expr) -> str:
        if e in names:
            return names[e]
        if e.is_Symbol:
            raise CertificateError(f"expression uses {e}, which is not a problem variable")
        if e.is_Rational:
            return const(ops.const(sp.Rational(e)))
        if e.is_Float:
            return const(ops.const(sp.Rational(e)))
        if e is sp.pi:
            return const(ops.pi())
        if e is sp.E:
            return const(ops.e())
        if e.is_Add:
            return "(" + " + ".join(go(a) for a in e.args) + ")"
        if e.is_Mul:
            return "(" + " * ".join(go(a) for a in e.args) + ")"
        if e.is_Pow:
            base, ex = e.args
            if ex.is_Integer:
                return f"_ops.pow_int({go(base)}, {int(ex)})"
            if ex == sp.Rational(1, 2):
                return f"_ops.sqrt({go(base)})"
            if ex == sp.Rational(-1, 2):
                return f"(1 / _ops.sqrt({go(base)}))"
            return f"_ops.pow_gen({go(base)}, {go(ex)})"
        if e.func in _UNARY:
            return f"_ops.{_UNARY[e.func]}({go(e.args[0])})"
        if isinstance(e, (sp.Max, sp.Min)):
            fn = "max" if isinstance(e, sp.Max) else "min"
            return f"_ops.{fn}(" + ", ".join(go(a) for a in e.args) + ")"
        raise CertificateError(f"interval arithmetic does not support {e.func.__name__} in {e}")

    for sym, sub in replacements:
        code = go(sub)
        name = f"t{len(lines)}"
        lines.append(f"    {name} = {code}")
        names[sym] = name
    outs = [go(e) for e in reduced]
    args = ", ".join(f"v{i}" for i in range(len(variables)))
    src = f"def _fn({args}):\n" + "\n".join(lines) + ("\n" if lines else "") + \
        f"    return [{', '.join(outs)}]\n"
    env: dict[str, Any] = {"_ops": ops, **consts}
    exec(compile(src, "<certify-interval>", "exec"), env)  # noqa: S102 - generated from the sympy tree
    fn = env["_fn"]
    fn.source = src  # type: ignore[attr-defined]
    return fn


# --------------------------------------------------------------------------- exact points

def box_point(lo: arb, hi: arb, t: Fraction) -> arb:
    """Enclosure of lo + t (hi - lo); exact endpoints when t is 0 or 1."""
    if t == 0:
        return lo
    if t == 1:
        return hi
    tq = arb(_q(t))
    return lo + tq * (hi - lo)


def point_sign(e: sp.Expr, variables: Sequence[sp.Symbol], point: Sequence[Fraction]) -> tuple[int | None, str]:
    """Certain sign of ``e`` at the exact rational ``point`` (None when it cannot be settled).

    Returns ``(sign, value_text)``; ``value_text`` is the exact value when rational, otherwise an
    arb enclosure that the sign was read from.
    """
    env = {v: sp.Rational(p.numerator, p.denominator) for v, p in zip(variables, point)}
    e = sp.sympify(e)
    e_exact = e.xreplace({f: sp.Rational(f) for f in e.atoms(sp.Float)})
    val = e_exact.xreplace(env)
    if val.is_Rational:
        r = sp.Rational(val)
        return (1 if r > 0 else -1 if r < 0 else 0), str(r)
    fn = compile_interval([e], tuple(variables), "arb")
    old = ctx.prec
    try:
        for prec in (64, 256, 1024):
            ctx.prec = prec
            x = fn(*[arb(_q(p)) for p in point])[0]
            if x > 0:
                return 1, x.str(20, radius=True)
            if x < 0:
                return -1, x.str(20, radius=True)
            if x.is_exact() and x.is_zero():
                return 0, "0"
        return None, x.str(20, radius=True)
    finally:
        ctx.prec = old
