"""Exact serialisation and rigorous evaluation of the sympy expressions of a ForallProblem.

Every engine and the re-checker go through this module, so that what a certificate claims and
what ``recheck`` verifies are computed by the same (small) code:

* :func:`problem_to_json` / :func:`problem_from_json` — the problem as ``srepr`` strings and exact
  box bounds; reading goes through the kernel's grammar (``kernel.expr``), never ``eval``.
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
from collections.abc import Callable, Sequence
from fractions import Fraction
from typing import Any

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
    "EP",
]

# --------------------------------------------------------------------------- serialisation


def problem_to_json(p: ForallProblem) -> dict[str, Any]:
    """The problem, exactly: symbols, box bounds and expressions as ``srepr`` strings."""
    from ..kernel.claims import problem_json

    return problem_json(p)


def problem_from_json(doc: dict[str, Any]) -> ForallProblem:
    """The problem a JSON section states, read with the kernel's grammar (never evaluated)."""
    from ..kernel.expr import parse, to_sympy

    if not isinstance(doc, dict):
        raise CertificateError("problem section must be an object")
    try:
        variables = tuple(to_sympy(parse(v, "problem.variables")) for v in doc["variables"])
        box = tuple(
            (to_sympy(parse(a, "problem.box")), to_sympy(parse(b, "problem.box"))) for a, b in doc["box"]
        )
        objective = to_sympy(parse(doc["objective"], "problem.objective"))
        constraints = tuple(to_sympy(parse(g, "problem.constraints")) for g in doc.get("constraints", []))
    except (KeyError, TypeError, ValueError) as exc:
        if isinstance(exc, CertificateError):
            raise
        raise CertificateError(f"problem section malformed: {exc!r}") from exc
    if not all(isinstance(v, sp.Symbol) for v in variables):
        raise CertificateError("problem variables must be symbols")
    try:
        return ForallProblem(
            name=str(doc.get("name", "")),
            variables=variables,
            box=box,
            objective=objective,
            constraints=constraints,
            description=str(doc.get("description", "")),
        )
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
    return fmpq(
        int(r.numerator if isinstance(r, Fraction) else r.p),
        int(r.denominator if isinstance(r, Fraction) else r.q),
    )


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
            return (lo**n).union(hi**n)
        return x**n

    @staticmethod
    def pow_gen(x: arb, y: arb) -> arb:
        return x**y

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
        return x**n

    def pow_gen(self, x: Any, y: Any) -> Any:
        return x**y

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


class EP:
    """Endpoint interval [lo, hi] with exact arb endpoints, every bound rounded outward.

    Slower than arb's midpoint-radius balls but exact where they are not: an endpoint at 0 stays
    at 0 (x in [-1, 0] gives x * (1 - cos t) <= 0 exactly), and sin/cos are clamped to [-1, 1].
    Used as the fallback enclosure of the branch and bound.
    """

    __slots__ = ("lo", "hi")

    def __init__(self, lo: arb, hi: arb) -> None:
        self.lo = lo
        self.hi = hi

    @staticmethod
    def point(x: arb) -> EP:
        return EP(x.lower(), x.upper())

    @staticmethod
    def _c(x: Any) -> EP:
        if isinstance(x, EP):
            return x
        return EP.point(arb(x))

    def ball(self) -> arb:
        return self.lo.union(self.hi)

    def lower(self) -> arb:
        return self.lo

    def upper(self) -> arb:
        return self.hi

    def __add__(self, o: Any) -> EP:
        o = EP._c(o)
        return EP((self.lo + o.lo).lower(), (self.hi + o.hi).upper())

    __radd__ = __add__

    def __neg__(self) -> EP:
        return EP(-self.hi, -self.lo)

    def __sub__(self, o: Any) -> EP:
        return self + (-EP._c(o))

    def __rsub__(self, o: Any) -> EP:
        return EP._c(o) + (-self)

    def __mul__(self, o: Any) -> EP:
        o = EP._c(o)
        ps = [self.lo * o.lo, self.lo * o.hi, self.hi * o.lo, self.hi * o.hi]
        lo = ps[0].lower()
        hi = ps[0].upper()
        for q in ps[1:]:
            lo = lo.min(q.lower())
            hi = hi.max(q.upper())
        return EP(lo, hi)

    __rmul__ = __mul__

    def recip(self) -> EP:
        if self.lo <= 0 <= self.hi:
            raise ZeroDivisionError("interval contains 0")
        a, b = 1 / self.hi, 1 / self.lo
        return EP(a.lower(), b.upper())

    def __truediv__(self, o: Any) -> EP:
        return self * EP._c(o).recip()

    def __rtruediv__(self, o: Any) -> EP:
        return EP._c(o) * self.recip()

    def __le__(self, o: Any) -> bool:
        return bool(self.hi <= EP._c(o).lo)

    def __lt__(self, o: Any) -> bool:
        return bool(self.hi < EP._c(o).lo)

    def __ge__(self, o: Any) -> bool:
        return bool(self.lo >= EP._c(o).hi)

    def __gt__(self, o: Any) -> bool:
        return bool(self.lo > EP._c(o).hi)

    def __repr__(self) -> str:
        return f"[{self.lo.str(10)}, {self.hi.str(10)}]"


class _EpOps:
    """Primitives over :class:`EP` (monotone functions use their endpoints)."""

    name = "endpoint"

    @staticmethod
    def const(r: Fraction | sp.Rational) -> EP:
        return EP.point(arb(_q(r)))

    pi = staticmethod(lambda: EP.point(arb.pi()))
    e = staticmethod(lambda: EP.point(arb(1).exp()))

    @staticmethod
    def pow_int(x: EP, n: int) -> EP:
        if n == 0:
            return EP.point(arb(1))
        if n < 0:
            return _EpOps.pow_int(x, -n).recip()
        if n % 2 == 1:
            return EP((x.lo**n).lower(), (x.hi**n).upper())
        if x.lo >= 0:
            return EP((x.lo**n).lower(), (x.hi**n).upper())
        if x.hi <= 0:
            return EP((x.hi**n).lower(), (x.lo**n).upper())
        m = (-x.lo).max(x.hi)
        return EP(arb(0), (m**n).upper())

    @staticmethod
    def pow_gen(x: EP, y: EP) -> EP:
        return EP.point(x.ball() ** y.ball())

    @staticmethod
    def _mono(f: Callable[[arb], arb], x: EP) -> EP:
        return EP(f(x.lo).lower(), f(x.hi).upper())

    sqrt = staticmethod(lambda x: _EpOps._mono(lambda v: v.sqrt(), x))
    atan = staticmethod(lambda x: _EpOps._mono(lambda v: v.atan(), x))
    exp = staticmethod(lambda x: _EpOps._mono(lambda v: v.exp(), x))
    log = staticmethod(lambda x: _EpOps._mono(lambda v: v.log(), x))

    @staticmethod
    def _clamp(b: arb) -> EP:
        one = arb(1)
        return EP(b.lower().max(-one), b.upper().min(one))

    @staticmethod
    def sin(x: EP) -> EP:
        return _EpOps._clamp(x.ball().sin())

    @staticmethod
    def cos(x: EP) -> EP:
        return _EpOps._clamp(x.ball().cos())

    @staticmethod
    def tan(x: EP) -> EP:
        return EP.point(x.ball().tan())

    @staticmethod
    def abs(x: EP) -> EP:
        if x.lo >= 0:
            return x
        if x.hi <= 0:
            return -x
        return EP(arb(0), (-x.lo).max(x.hi))

    @staticmethod
    def max(*xs: EP) -> EP:
        lo, hi = xs[0].lo, xs[0].hi
        for y in xs[1:]:
            lo, hi = lo.max(y.lo), hi.max(y.hi)
        return EP(lo, hi)

    @staticmethod
    def min(*xs: EP) -> EP:
        lo, hi = xs[0].lo, xs[0].hi
        for y in xs[1:]:
            lo, hi = lo.min(y.lo), hi.min(y.hi)
        return EP(lo, hi)


_UNARY = {
    sp.sin: "sin",
    sp.cos: "cos",
    sp.tan: "tan",
    sp.atan: "atan",
    sp.exp: "exp",
    sp.log: "log",
    sp.Abs: "abs",
}


def compile_interval(
    exprs: Sequence[sp.Expr], variables: Sequence[sp.Symbol], backend: str = "arb"
) -> Callable[..., list[Any]]:
    """Compile ``exprs`` into ``fn(*intervals) -> [interval, ...]`` (common subexpressions shared).

    Integer powers use the even-power rule (a square is never negative), so an enclosure near zero
    keeps its sign; every other operation is the backend's own outward-rounded one.
    """
    ops: Any = {"arb": _ArbOps, "endpoint": _EpOps}.get(backend) or _IvOps()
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
    src = (
        f"def _fn({args}):\n"
        + "\n".join(lines)
        + ("\n" if lines else "")
        + f"    return [{', '.join(outs)}]\n"
    )
    env: dict[str, Any] = {"_ops": ops, **consts}
    exec(compile(src, "<certify-interval>", "exec"), env)  # noqa: S102 - generated from the sympy tree
    fn = env["_fn"]
    fn.source = src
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


def point_sign(
    e: sp.Expr, variables: Sequence[sp.Symbol], point: Sequence[Fraction]
) -> tuple[int | None, str]:
    """Certain sign of ``e`` at the exact rational ``point`` (None when it cannot be settled).

    Returns ``(sign, value_text)``; ``value_text`` is the exact value when rational, otherwise an
    arb enclosure that the sign was read from.
    """
    env = {v: sp.Rational(p.numerator, p.denominator) for v, p in zip(variables, point, strict=False)}
    e = sp.sympify(e)
    e_exact = e.xreplace({f: sp.Rational(f) for f in e.atoms(sp.Float)})
    val = e_exact.xreplace(env)
    if val.is_Rational:
        r = sp.Rational(val)
        return (1 if r > 0 else -1 if r < 0 else 0), str(r)
    try:
        fn = compile_interval([e], tuple(variables), "arb")
    except CertificateError as exc:  # no rigorous evaluation: the sign stays unknown
        return None, str(exc)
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
