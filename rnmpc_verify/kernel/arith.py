"""Exact and outward-rounded arithmetic over the kernel's expression trees (:mod:`.expr`).

* :func:`enclose` — an enclosure of a tree over a box, in one of two interval types over
  python-flint ``arb`` (both outward rounded): ``"ball"`` (arb midpoint-radius balls) and
  ``"ep"`` (endpoint intervals whose ends are exact arb numbers: an end at 0 stays at 0, and
  sin/cos are clamped to [-1, 1]). Every operation first proves its argument inside the domain
  where it is defined and continuous (a divisor, tan's cosine away from 0, log's argument > 0,
  sqrt's >= 0) and every result finite; otherwise :class:`Undefined` is raised. So an
  enclosure that comes back proves each subexpression defined and continuous on the whole box,
  which is what the monotonicity argument of a branch-and-bound leaf needs. A tree is compiled
  once (:class:`Program`: one instruction per distinct subtree) and run on every box.
* :func:`exact_value` — the exact rational value of a tree at a rational point (None when the
  value is not rational by the grammar, e.g. it involves sin or pi).
* :func:`sign_at` — the certain sign at a rational point: exact, else arb at rising precision.
* :func:`polynomial` — a tree as a dict monomial -> Fraction (rational polynomials only).
* :func:`float_up` / :func:`float_down` — directed conversion of an exact arb number to float.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Mapping, Sequence
from fractions import Fraction
from typing import Any

from flint import arb, ctx, fmpq

from ..errors import CertificateError
from .expr import MAX_VALUE_BITS, value_bits

__all__ = [
    "Undefined",
    "NotPolynomial",
    "enclose",
    "Program",
    "program",
    "exact_value",
    "sign_at",
    "polynomial",
    "poly_mul",
    "float_up",
    "float_down",
    "arb_of",
    "const_enclosure",
    "MAX_TERMS",
    "MAX_DEGREE",
    "degree_bound",
]

#: terms of one expanded polynomial.
MAX_TERMS = 20_000
#: total degree of a polynomial the kernel expands (a tree's degree is bounded before that).
MAX_DEGREE = 64


class Undefined(CertificateError):
    """An operation could not be proved defined and continuous on the box."""


class NotPolynomial(Exception):
    """The tree is not a polynomial with rational coefficients in the given variables."""


def arb_of(q: Fraction) -> arb:
    return arb(fmpq(q.numerator, q.denominator))


#: binary exponents a float can hold (with margin): outside them a bound is the extreme float.
_FLOAT_TOP, _FLOAT_BOTTOM = 1025, -1080
#: 2^(size-1) <= |x| < 2^size with size in this range: |x| and its nearest float lie in
#: [2^-1022, 2^1023], where floats are normal and a scaling by a power of 2 is exact
_NORMAL_LO, _NORMAL_HI = -1020, 1023
#: the widest mantissa float() converts without overflow (its nearest float at most 2^1023)
_MAN_BITS = 1023


def float_up(x: arb) -> float:
    """The least float >= every point of the ball x (``float(arb)`` rounds to nearest, which is
    not a bound), from its exact upper end; a magnitude past the float range (either way) gives
    the extreme float on the safe side, never an OverflowError."""
    if not x.is_finite():
        return math.inf
    man, exp = (int(v) for v in x.upper().man_exp())
    if man == 0:
        return 0.0
    size = exp + man.bit_length()  # 2^(size-1) <= |upper| < 2^size
    beyond = math.inf if man > 0 else -sys.float_info.max  # past the float range, on the safe side
    if size >= _FLOAT_TOP:  # |upper| >= 2^1024
        return beyond
    if size < _FLOAT_BOTTOM:
        return math.ulp(0.0) if man > 0 else -0.0
    if _NORMAL_LO <= size <= _NORMAL_HI and man.bit_length() <= _MAN_BITS:
        # the float nearest man is float(man), and scaling by 2^exp is exact where the result is
        # a normal float: the same float as the Fraction's below, without building it (a mantissa
        # of 1024 bits or more, at a precision that high, overflows float(): the Fraction path)
        f = float(man)
        r = math.ldexp(f, exp)
        return math.nextafter(r, math.inf) if int(f) < man else r
    exact = Fraction(man) * (Fraction(2) ** exp)
    try:
        f = float(exact)
    except OverflowError:  # between the largest float's rounding midpoint and 2^1024
        return beyond
    return math.nextafter(f, math.inf) if Fraction(f) < exact else f


def float_down(x: arb) -> float:
    return -float_up(-x)


def _finite(x: arb) -> arb:
    if not x.is_finite():
        raise Undefined("an enclosure is not finite (a pole or an undefined value on the box)")
    return x


# --------------------------------------------------------------------------- balls


def _b_nonzero(x: arb) -> arb:
    if not (x > 0 or x < 0):
        raise Undefined("a divisor is not proved nonzero on the box")
    return x


def _b_pow(x: arb, e: Fraction) -> arb:
    if e.denominator == 2:
        if not (x >= 0 if e > 0 else x > 0):
            raise Undefined("a square root's argument is not proved >= 0 on the box")
        r = x.sqrt()
        return _b_pow(r, Fraction(e.numerator)) if e.numerator != 1 else r
    n = int(e)
    if n == 0:
        return arb(1)
    if n < 0:
        return 1 / _b_nonzero(_b_pow(x, Fraction(-n)))
    if n % 2 == 0:  # an even power is never negative (keeps the sign next to 0)
        return (x.abs_lower() ** n).union(x.abs_upper() ** n)
    return x**n


def _b_fn(name: str, x: arb) -> arb:
    if name in ("sin", "cos", "atan", "exp"):  # defined and continuous everywhere
        return getattr(x, name)()
    if name == "tan":
        _b_nonzero(x.cos())
        return x.tan()
    if name == "log":
        if not x > 0:
            raise Undefined("a logarithm's argument is not proved > 0 on the box")
        return x.log()
    if name == "Abs":
        return x.abs_lower().union(x.abs_upper())
    raise Undefined(f"no enclosure for {name}")


# --------------------------------------------------------------------------- endpoint intervals

EP = tuple  # (lo, hi): exact arb numbers, lo <= hi


def _ep(lo: arb, hi: arb) -> EP:
    return (_finite(lo.lower()), _finite(hi.upper()))


def _ep_mul(a: EP, b: EP) -> EP:
    ps = [a[0] * b[0], a[0] * b[1], a[1] * b[0], a[1] * b[1]]
    lo, hi = ps[0].lower(), ps[0].upper()
    for p in ps[1:]:
        lo, hi = lo.min(p.lower()), hi.max(p.upper())
    return _ep(lo, hi)


def _ep_recip(a: EP) -> EP:
    if not (a[0] > 0 or a[1] < 0):
        raise Undefined("a divisor is not proved nonzero on the box")
    return _ep(1 / a[1], 1 / a[0])


def _ep_pow(a: EP, e: Fraction) -> EP:
    lo, hi = a
    if e.denominator == 2:
        if not (lo >= 0 if e > 0 else lo > 0):
            raise Undefined("a square root's argument is not proved >= 0 on the box")
        r = _ep(lo.sqrt(), hi.sqrt())
        return _ep_pow(r, Fraction(e.numerator)) if e.numerator != 1 else r
    n = int(e)
    if n == 0:
        return (arb(1), arb(1))
    if n < 0:
        return _ep_recip(_ep_pow(a, Fraction(-n)))
    if n % 2 == 1 or lo >= 0:
        return _ep(lo**n, hi**n)
    if hi <= 0:
        return _ep(hi**n, lo**n)
    return _ep(arb(0), (-lo).max(hi) ** n)


def _ep_fn(name: str, a: EP) -> EP:
    lo, hi = a
    if name in ("sin", "cos", "tan"):
        b = _b_fn(name, lo.union(hi))
        if name == "tan":
            return _ep(b, b)
        one = arb(1)
        return _ep(b.lower().max(-one), b.upper().min(one))
    if name == "log" and not lo > 0:
        raise Undefined("a logarithm's argument is not proved > 0 on the box")
    if name in ("atan", "exp", "log"):  # increasing: the ends map to the ends
        return _ep(_b_fn(name, lo), _b_fn(name, hi))
    if name == "Abs":
        if lo >= 0:
            return a
        if hi <= 0:
            return (-hi, -lo)
        return (arb(0), (-lo).max(hi))
    raise Undefined(f"no enclosure for {name}")


# --------------------------------------------------------------------------- the evaluator


#: the n-ary heads, folded pairwise: (head, endpoint mode) -> the pair's enclosure.
_FOLD = {
    ("Add", False): lambda a, b: a + b,
    ("Add", True): lambda a, b: _ep(a[0] + b[0], a[1] + b[1]),
    ("Mul", False): lambda a, b: a * b,
    ("Mul", True): _ep_mul,
    ("Max", False): lambda a, b: a.max(b),
    ("Max", True): lambda a, b: (a[0].max(b[0]), a[1].max(b[1])),
    ("Min", False): lambda a, b: a.min(b),
    ("Min", True): lambda a, b: (a[0].min(b[0]), a[1].min(b[1])),
}


def const_enclosure(t: tuple) -> arb:
    """A ball enclosing a constant tree (a box bound such as pi/4)."""
    return enclose(t, {}, "ball")


def enclose(t: tuple, env: Mapping[str, Any], mode: str = "ball") -> Any:
    """Enclosure of ``t`` over ``env`` (name -> arb ball, or (lo, hi) in mode "ep"): the value of
    :func:`program` ``(t)``, every node's enclosure the one its children's give."""
    return program(t).run(env, mode)


class Program:
    """A tree compiled once into a straight-line program over its distinct subtrees.

    Why: a certificate encloses the same few trees on thousands of leaves, and a claim's tree
    repeats its subtrees (a plan's step k holds step k-1 several times: 3 727 nodes, 226 distinct).
    Each distinct subtree is one instruction, enclosed once per evaluation from its children's
    enclosures by the same operations and in the same order as a walk of the tree, so the
    enclosure is exactly the walk's, at a fraction of the work; an operation that cannot be
    proved defined raises :class:`Undefined` as the walk would (every node of the tree is an
    instruction). Constants are rounded once per precision."""

    __slots__ = ("ops", "consts", "cost", "_cval", "_plans")

    def __init__(self, t: tuple) -> None:
        # ops[i] = (head, child indices, payload); children precede their parents
        self.ops: list[tuple[str, tuple[int, ...], Any]] = []
        self.consts: list[tuple[int, tuple]] = []  # (instruction, constant leaf)
        self._cval: dict[tuple[int, bool], list[tuple[int, Any]]] = {}
        self._plans: dict[bool, list[tuple[int, int, tuple[int, ...], Any]]] = {}
        index: dict[Any, int] = {}
        seen: dict[int, int] = {}  # id(subtree) -> instruction (shared objects, the fast path)

        def go(u: tuple) -> int:
            got = seen.get(id(u))
            if got is not None:
                return got
            head = u[0]
            if head == "S":
                key: Any = ("S", u[1])
                kids: tuple[int, ...] = ()
                payload: Any = u[1]
            elif head in ("Q", "pi", "E"):
                key, kids, payload = u, (), None
            elif head == "Pow" and u[2][0] == "Q" and u[2][1].denominator in (1, 2):
                kids = (go(u[1]),)
                key, payload = ("Pow", kids, u[2][1]), u[2][1]
            else:
                kids = tuple(go(c) for c in u[1:])
                key, payload = (head, kids), None
            i = index.get(key)
            if i is None:
                i = index[key] = len(self.ops)
                self.ops.append((head, kids, payload))
                if head in ("Q", "pi", "E"):
                    self.consts.append((i, u))
            seen[id(u)] = i
            return i

        go(t)
        # ``seen`` keys are ids of subtrees of t, alive as long as t is; they are not kept
        #: the operations one run performs: an instruction of k children folds k - 1 times (its
        #: children counted where they are computed), every other one operates once
        self.cost = sum(max(1, len(kids)) for _, kids, _ in self.ops)

    def _constants(self, ep: bool) -> list[tuple[int, Any]]:
        key = (ctx.prec, ep)
        got = self._cval.get(key)
        if got is None:
            got = []
            for i, u in self.consts:
                b = arb_of(u[1]) if u[0] == "Q" else arb.pi() if u[0] == "pi" else arb(1).exp()
                got.append((i, _ep(b, b) if ep else b))
            self._cval[key] = got
        return got

    def _plan(self, ep: bool) -> list[tuple[int, int, tuple[int, ...], Any]]:
        """(instruction, kind, children, operation) of every non-constant instruction, with the
        mode's operation resolved once: kind 0 a variable (operation: its name), 1 an n-ary fold,
        2 an integer or half-integer power, 3 a constant power, 4 a function (its name)."""
        got = self._plans.get(ep)
        if got is None:
            got = []
            for i, (head, kids, payload) in enumerate(self.ops):
                if head == "S":
                    got.append((i, 0, kids, payload))
                elif not kids:
                    continue
                elif (head, ep) in _FOLD:
                    got.append((i, 1, kids, _FOLD[head, ep]))
                elif head == "Pow":
                    got.append((i, 2, kids, payload) if payload is not None else (i, 3, kids, None))
                else:
                    got.append((i, 4, kids, head))
            self._plans[ep] = got
        return got

    def run(self, env: Mapping[str, Any], mode: str = "ball") -> Any:
        """The enclosure of the tree over ``env`` (see :func:`enclose`)."""
        ep = mode == "ep"
        vals: list[Any] = [None] * len(self.ops)
        for i, v in self._constants(ep):
            vals[i] = v
        for i, kind, kids, op in self._plan(ep):
            if kind == 0:
                try:
                    vals[i] = env[op]
                except KeyError:
                    raise CertificateError(
                        f"expression uses {op!r}, which is not a problem variable"
                    ) from None
                continue
            if kind == 1:
                out = vals[kids[0]]
                for k in kids[1:]:
                    out = op(out, vals[k])
            elif kind == 2:
                out = _ep_pow(vals[kids[0]], op) if ep else _b_pow(vals[kids[0]], op)
            elif kind == 3:  # constant exponent: x^y = exp(y log x), x > 0
                x, y = vals[kids[0]], vals[kids[1]]
                base = x[0].union(x[1]) if ep else x
                yb = y[0].union(y[1]) if ep else y
                if not base > 0:
                    raise Undefined("a power's base is not proved > 0 on the box")
                b = (yb * base.log()).exp()
                out = _ep(b, b) if ep else b
            else:
                out = _ep_fn(op, vals[kids[0]]) if ep else _b_fn(op, vals[kids[0]])
            vals[i] = out if ep else _finite(out)
        return vals[-1]


#: compiled programs of the trees enclosed lately, by identity (a tree is a value: the same
#: object is the same tree; the entry keeps it alive, so its id is not reused while cached)
_PROGRAMS: dict[int, tuple[tuple, Program]] = {}
_PROGRAMS_MAX = 4096


def program(t: tuple) -> Program:
    """The compiled :class:`Program` of tree ``t`` (compiled on first use, then reused)."""
    got = _PROGRAMS.get(id(t))
    if got is not None and got[0] is t:
        return got[1]
    if len(_PROGRAMS) >= _PROGRAMS_MAX:
        _PROGRAMS.clear()
    p = Program(t)
    _PROGRAMS[id(t)] = (t, p)
    return p


def exact_value(t: tuple, env: Mapping[str, Fraction]) -> Fraction | None:
    """The exact value at a rational point, or None when it is not rational by the grammar or
    its size could pass MAX_VALUE_BITS (bounded before it is computed; arb encloses it then)."""
    sizes = {n: q.numerator.bit_length() + q.denominator.bit_length() for n, q in env.items()}
    bits = value_bits(t, sizes)
    return None if bits is None or bits > MAX_VALUE_BITS else _exact(t, env)


def _exact(t: tuple, env: Mapping[str, Fraction]) -> Fraction | None:
    head = t[0]
    if head == "S":
        return env[t[1]]
    if head == "Q":
        return t[1]
    if head not in ("Add", "Mul", "Pow", "Max", "Min", "Abs"):
        return None
    got = [_exact(c, env) for c in t[1:]]
    vals = [v for v in got if v is not None]
    if len(vals) != len(got):
        return None
    if head == "Add":
        return sum(vals, Fraction(0))
    if head == "Mul":
        return math.prod(vals, start=Fraction(1))
    if head == "Pow":
        base, e = vals
        if e.denominator != 1:
            return None
        if base == 0 and e < 0:
            raise Undefined("division by zero at the point")
        return base ** int(e)
    return max(vals) if head == "Max" else min(vals) if head == "Min" else abs(vals[0])


def sign_at(
    t: tuple,
    names: Sequence[str],
    point: Sequence[Fraction],
) -> tuple[int | None, Fraction | None, arb | None]:
    """(certain sign or None, exact value or None, enclosure or None) of ``t`` at ``point``."""
    env = dict(zip(names, point, strict=False))
    v = exact_value(t, env)
    if v is not None:
        return (1 if v > 0 else -1 if v < 0 else 0), v, None
    old = ctx.prec
    x = None
    try:
        for prec in (64, 256, 1024):
            ctx.prec = prec
            try:
                x = enclose(t, {n: arb_of(p) for n, p in env.items()}, "ball")
            except Undefined:
                return None, None, None
            if x > 0:
                return 1, None, x
            if x < 0:
                return -1, None, x
            if x.is_exact() and x.is_zero():
                return 0, Fraction(0), None
        return None, None, x
    finally:
        ctx.prec = old


def poly_mul(p: dict, q: dict) -> dict:
    """The product of two polynomials {exponents: coefficient} (at most MAX_TERMS terms, and at
    most 50 MAX_TERMS term products: refused before they are formed)."""
    if len(p) * len(q) > 50 * MAX_TERMS:
        from .expr import LimitError

        raise LimitError(f"a product of polynomials of {len(p)} and {len(q)} terms is over the limit")
    out: dict = {}
    for a, x in p.items():
        for b, y in q.items():
            m = tuple(i + j for i, j in zip(a, b, strict=False))
            out[m] = out.get(m, Fraction(0)) + x * y
    if len(out) > MAX_TERMS:
        from .expr import LimitError

        raise LimitError(f"a polynomial has more than {MAX_TERMS} terms")
    return {m: c for m, c in out.items() if c}


def degree_bound(t: tuple) -> int | None:
    """An upper bound of the total degree of ``t`` read off its structure (a sum: the largest,
    a product: the sum, a power n >= 0: n times), None when it is not a polynomial's tree."""
    head = t[0]
    if head == "Q":
        return 0
    if head == "S":
        return 1
    if head == "Pow":
        e = t[2]
        if not (e[0] == "Q" and e[1].denominator == 1 and e[1] >= 0):
            return None
        b = degree_bound(t[1])
        return None if b is None else b * int(e[1])
    if head not in ("Add", "Mul"):
        return None
    got = [degree_bound(c) for c in t[1:]]
    kids = [k for k in got if k is not None]
    if len(kids) != len(got):
        return None
    return max(kids) if head == "Add" else sum(kids)


def polynomial(
    t: tuple, names: Sequence[str], max_degree: int = MAX_DEGREE
) -> dict[tuple[int, ...], Fraction]:
    """``t`` as {exponents: coefficient} over ``names``; NotPolynomial when it is not one, or
    when its degree may pass ``max_degree`` or its coefficients MAX_VALUE_BITS (both bounded
    from the tree before anything is expanded)."""
    deg = degree_bound(t)
    if deg is None or deg > max_degree:
        raise NotPolynomial(f"degree {deg} over {max_degree}" if deg is not None else t[0])
    bits = value_bits(t, {})
    if bits is None or bits > MAX_VALUE_BITS:
        raise NotPolynomial("coefficients over the bit limit")
    index = {n: i for i, n in enumerate(names)}
    n = len(names)

    def go(u: tuple) -> dict:
        head = u[0]
        if head == "Q":
            return {(0,) * n: u[1]} if u[1] else {}
        if head == "S":
            if u[1] not in index:
                raise NotPolynomial(u[1])
            e = [0] * n
            e[index[u[1]]] = 1
            return {tuple(e): Fraction(1)}
        if head == "Add":
            out: dict = {}
            for c in u[1:]:
                for m, x in go(c).items():
                    out[m] = out.get(m, Fraction(0)) + x
            return {m: c for m, c in out.items() if c}
        if head == "Mul":
            out = {(0,) * n: Fraction(1)}
            for c in u[1:]:
                out = poly_mul(out, go(c))
            return out
        if head == "Pow" and u[2][0] == "Q" and u[2][1].denominator == 1 and u[2][1] >= 0:
            base, out = go(u[1]), {(0,) * n: Fraction(1)}
            for _ in range(int(u[2][1])):
                out = poly_mul(out, base)
            return out
        raise NotPolynomial(head)

    return go(t)
