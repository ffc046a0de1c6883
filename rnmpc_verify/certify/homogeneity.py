"""Positive homogeneity of a for-all problem in a group of variables (the interval engine's reduction).

When the objective is positively homogeneous of degree d >= 1 in a group E of variables whose box
contains 0 (f(t e, p) = t^d f(e, p) for t > 0) and every constraint is positively homogeneous of
degree >= 0 in E, the claim reduces to the faces of the E-box (:mod:`.interval`). The group and the
degrees are guessed numerically here and then checked twice: structurally by the kernel
(:func:`kernel.certs.homogeneous_ok`, what the re-check accepts) and symbolically (e(t v_E) -
t^d e(v_E) == 0, and f = 0 at e = 0).
"""

from __future__ import annotations

import functools
import itertools
import math
import random
from collections.abc import Callable, Sequence

import sympy as sp
from flint import arb

from ..errors import CertificateError
from ._expr import compile_interval
from .problem import ForallProblem

__all__ = ["find_homogeneity", "verify_homogeneity"]


def _is_zero(e: sp.Expr) -> bool:
    e = sp.expand(e)
    if e == 0:
        return True
    # a nonzero value at a random rational point settles it without a (slow) simplify
    rng = random.Random(7)
    for _ in range(3):
        env = {v: sp.Rational(rng.randint(-97, 97), rng.randint(50, 99)) for v in e.free_symbols}
        x = _value(e, env)
        if x is None or abs(x) > 1e-12:
            return False
    return sp.simplify(e) == 0


@functools.lru_cache(maxsize=64)
def _compiled(e: sp.Expr, variables: tuple[sp.Symbol, ...]) -> Callable[..., list[arb]]:
    return compile_interval([e], variables, "arb")


def _value(e: sp.Expr, env: dict[sp.Symbol, sp.Rational]) -> float | None:
    """e at a rational point, through its compiled arb enclosure (None where it is not finite).

    Why not ``sp.N(e.xreplace(env))``: xreplace rebuilds every node, and sympy's Max/Min
    constructors then compare their numeric arguments by evalf, which takes minutes on nested
    Max/Min (the homogeneity search made decide overrun its budget by that much)."""
    vs = tuple(sorted(e.free_symbols, key=str))
    try:
        ball = _compiled(e, vs)(*(arb(int(env[v].p)) / int(env[v].q) for v in vs))[0]
    except (CertificateError, ZeroDivisionError, ValueError):
        return None
    return float(ball.mid()) if ball.is_finite() else None


def _degree_guess(
    e: sp.Expr, group: Sequence[sp.Symbol], others: Sequence[sp.Symbol], rng: random.Random
) -> int | None:
    """Numerical guess of the positive-homogeneity degree of ``e`` in ``group`` (None: not homogeneous)."""
    if not (e.free_symbols & set(group)):
        return 0
    for _ in range(4):
        env = {v: sp.Rational(rng.randint(-90, 90), rng.randint(60, 97)) for v in (*group, *others)}
        v1 = _value(e, env)
        v2 = _value(e, {**env, **{v: 2 * env[v] for v in group}})
        if v1 is None or v2 is None:
            return None
        if abs(v1) > 1e-9:
            ratio = abs(v2 / v1)
            d = round(math.log2(ratio)) if ratio > 0 else None
            return d if d is not None and 0 <= d <= 8 else None
    return None


def _numeric_homogeneous(e: sp.Expr, group: Sequence[sp.Symbol], d: int, rng: random.Random) -> bool:
    """Cheap filter before the symbolic check: e(3 v_E, p) = 3^d e(v_E, p) at two random points."""
    e = sp.sympify(e)
    for _ in range(2):
        env = {v: sp.Rational(rng.randint(-90, 90), rng.randint(60, 97)) for v in e.free_symbols}
        a = _value(e, env)
        b = _value(e, {**env, **{v: 3 * env[v] for v in group if v in env}})
        if a is None or b is None or abs(b - 3**d * a) > 1e-9 * (1 + abs(b)):
            return False
    return True


def verify_homogeneity(
    problem: ForallProblem, group: Sequence[sp.Symbol], degree: int, constraint_degrees: Sequence[int]
) -> str | None:
    """None when the objective/constraints are positively homogeneous as claimed, else the reason."""
    if not degree >= 1:
        return f"objective degree {degree} must be >= 1"
    from ..kernel.certs import homogeneous_ok
    from ..kernel.claims import tree_of

    why = (
        homogeneous_ok(
            [tree_of(e) for e in (problem.objective, *problem.constraints)],
            [int(degree), *map(int, constraint_degrees)],
            [str(v) for v in problem.variables],
            [str(v) for v in group],
        )
        if len(constraint_degrees) == len(problem.constraints)
        else "one degree per constraint"
    )
    if why is not None:  # what the kernel cannot verify is not used
        return why
    vs = list(problem.variables)
    for v in group:
        if v not in vs:
            return f"{v} is not a problem variable"
        lo, hi = problem.box[vs.index(v)]
        if not (sp.sympify(lo) <= 0 and sp.sympify(hi) >= 0):
            return f"the box of {v} must contain 0"
    if len(constraint_degrees) != len(problem.constraints):
        return "one degree per constraint is required"
    # f(t e) = t^d f(e) says nothing at e = 0 itself: f(0, p) = 0 is checked separately
    at0 = sp.sympify(problem.objective).xreplace({v: sp.Integer(0) for v in group})
    if at0.has(sp.nan, sp.zoo, sp.oo, -sp.oo) or not _is_zero(at0):
        return f"objective is not 0 at {list(group)} = 0"
    t = sp.Dummy("t", positive=True)
    scale = {v: t * v for v in group}
    pairs = [(problem.objective, degree), *zip(problem.constraints, constraint_degrees, strict=False)]
    for e, d in pairs:
        if not (int(d) >= 0):
            return f"degree {d} must be >= 0"
        e = sp.sympify(e)
        if not _is_zero(e.xreplace(scale) - t ** int(d) * e):
            return f"{e} is not positively homogeneous of degree {d} in {list(group)}"
    return None


def find_homogeneity(problem: ForallProblem) -> tuple[tuple[sp.Symbol, ...], int, tuple[int, ...]] | None:
    """The largest variable group in which the problem is positively homogeneous (or None)."""
    vs = list(problem.variables)
    cand = [
        v
        for v, (lo, hi) in zip(vs, problem.box, strict=False)
        if sp.sympify(lo) <= 0 <= sp.sympify(hi) and problem.objective.has(v)
    ]
    rng = random.Random(1)
    tried = 0
    for size in range(len(cand), 0, -1):
        for group in itertools.combinations(cand, size):
            tried += 1
            if tried > 24:
                return None
            others = [v for v in vs if v not in group]
            d = _degree_guess(problem.objective, group, others, rng)
            if d is None or d < 1:
                continue
            guesses = [_degree_guess(g, group, others, rng) for g in problem.constraints]
            if any(x is None for x in guesses):
                continue
            degs = [x for x in guesses if x is not None]  # all of them, narrowed to int
            exprs = [(problem.objective, d), *zip(problem.constraints, degs, strict=False)]
            if not all(_numeric_homogeneous(e, group, k, rng) for e, k in exprs):
                continue
            if verify_homogeneity(problem, group, d, degs) is None:
                return tuple(group), d, tuple(int(x) for x in degs)
    return None
