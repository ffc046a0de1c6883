"""Falsification of a ForallProblem: corner and random sampling, then multi-start local maximisation
of the violation with CasADi/IPOPT.

Symbols: the claim is ``objective(v) <= 0`` on ``S = {v in box : g_j(v) <= 0}``; the search
maximises ``objective`` over S. Floating-point optimisers only *propose* points: a point becomes a
counterexample only after it is turned into exact rationals inside the box and re-checked by
:func:`interval.counterexample_evidence` (exact rational arithmetic, or arb balls whose sign is
certain). A search that finds nothing leaves the condition inconclusive, never certified.
A refutation reports the counterexample's own value as ``max_found``, rounded down (a proved
lower bound of the violation), never a float seen elsewhere in the search.
"""

from __future__ import annotations

import itertools
import math
import sys
import time
from collections.abc import Sequence
from fractions import Fraction
from functools import lru_cache
from typing import Any

import numpy as np
import sympy as sp

from ..lambdified import lambdify
from .interval import counterexample_evidence
from .problem import REFUTED, UNDECIDED, Decision, ForallProblem
from .work import Wall, local_starts

__all__ = ["falsify", "sample_points", "exact_candidates", "proved_value"]

METHOD = "falsification"


def _bounds(problem: ForallProblem) -> tuple[np.ndarray, np.ndarray]:
    lo = np.array([float(sp.N(a, 20)) for a, _ in problem.box])
    hi = np.array([float(sp.N(b, 20)) for _, b in problem.box])
    return lo, hi


def float_constants(e: sp.Basic) -> sp.Basic:
    """``e`` with every constant subexpression a Float (17 digits), Min/Max/Piecewise arguments
    included, which ``evalf`` leaves exact: numpy cannot take sqrt of an int beyond int64 (an
    exact irrational coefficient such as sqrt(a^2 + 4) with a a long decimal), nor a huge
    rational."""
    if isinstance(e, sp.Expr) and not e.free_symbols and e.is_number and not e.is_Float:
        v = e.evalf(17)
        return v if v.is_Float else e
    if e.is_Atom or not e.args:
        return e
    args = [float_constants(a) for a in e.args]
    if isinstance(e, (sp.Min, sp.Max)):
        # not re-simplified: the arguments' order and redundancy change no float a max or a min
        # takes, and sympy's lattice simplification was most of the time on clipped inputs
        return e.func(*args, evaluate=False)
    return e.func(*args)


def _numeric(problem: ForallProblem) -> tuple[Any, list[Any]]:
    # Only proposals come from here; every counterexample is re-checked exactly.
    return _lambdified(tuple(problem.variables), problem.objective, tuple(problem.constraints))


@lru_cache(maxsize=256)
def _lambdified(vs: tuple[Any, ...], objective: Any, constraints: tuple[Any, ...]) -> tuple[Any, list[Any]]:
    """The float functions of one statement, built once: the samples and the local starts of a
    falsification, and a fix's variant whose statement is unchanged, share them."""
    f = lambdify(vs, float_constants(objective), "numpy")
    gs = [lambdify(vs, float_constants(g), "numpy") for g in constraints]
    return f, gs


def sample_points(
    problem: ForallProblem, n_random: int, seed: int = 0
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Corners, face centres and uniform samples: ``(points, objective, max constraint)``."""
    lo, hi = _bounds(problem)
    n = len(lo)
    rng = np.random.default_rng(seed)
    parts = []
    if n <= 10:
        parts.append(np.array(list(itertools.product(*zip(lo, hi, strict=False)))))
    mid = (lo + hi) / 2
    faces = []
    for i in range(n):
        for b in (lo[i], hi[i]):
            p = mid.copy()
            p[i] = b
            faces.append(p)
    parts.append(np.array(faces + [mid]))
    parts.append(lo + (hi - lo) * rng.random((n_random, n)))
    pts = np.vstack(parts)
    f, gs = _numeric(problem)
    cols = [pts[:, i] for i in range(n)]
    with np.errstate(all="ignore"):
        vals = np.broadcast_to(np.asarray(f(*cols), dtype=float), (len(pts),)).copy()
        gmax = np.full(len(pts), -np.inf)
        for g in gs:
            gmax = np.maximum(gmax, np.broadcast_to(np.asarray(g(*cols), dtype=float), (len(pts),)))
    return pts, vals, gmax


def _clip_rational(problem: ForallProblem, x: Sequence[float] | np.ndarray) -> list[Fraction]:
    """Exact rational point inside the box nearest to the float point ``x``."""
    out = []
    for xi, (a, b) in zip(x, problem.box, strict=False):
        a, b = sp.sympify(a), sp.sympify(b)
        r = Fraction(float(xi))
        rs = sp.Rational(r.numerator, r.denominator)
        if bool(rs < a):
            r = _rational_inside(a, up=True)
        elif bool(rs > b):
            r = _rational_inside(b, up=False)
        out.append(r)
    return out


def _rational_inside(bound: sp.Expr, up: bool) -> Fraction:
    if bound.is_Rational:
        return Fraction(int(bound.p), int(bound.q))
    v = float(sp.N(bound, 30))
    r = Fraction(v)
    step = Fraction(1, 2**50) * max(1, abs(int(v)) + 1)
    while (
        (bool(sp.Rational(r.numerator, r.denominator) < bound))
        if up
        else (bool(sp.Rational(r.numerator, r.denominator) > bound))
    ):
        r = r + step if up else r - step
    return r


def exact_candidates(
    problem: ForallProblem, x: np.ndarray, anchor: np.ndarray | None
) -> list[list[Fraction]]:
    """Rational versions of ``x``: as is, rounded, and pulled slightly toward an interior ``anchor``
    (an optimiser's point often sits exactly on a constraint, where the exact sign can go either way)."""
    cands = [_clip_rational(problem, x)]
    cands.append(_clip_rational(problem, [float(Fraction(float(v)).limit_denominator(10**9)) for v in x]))
    if anchor is not None:
        for lam in (1e-9, 1e-6, 1e-3, 1e-2):
            cands.append(_clip_rational(problem, (1 - lam) * x + lam * anchor))
    return cands


def _casadi_starts(problem: ForallProblem, starts: np.ndarray, wall: Wall) -> list[tuple[float, np.ndarray]]:
    import casadi as ca

    from ..model import sympy_to_casadi

    n = len(problem.variables)
    lo, hi = _bounds(problem)
    v = ca.SX.sym("v", n)
    env = {s: v[i] for i, s in enumerate(problem.variables)}
    f = sympy_to_casadi(problem.objective, env)
    g = (
        ca.vertcat(*[sympy_to_casadi(c, env) for c in problem.constraints])
        if problem.constraints
        else ca.SX(0, 1)
    )
    nlp = {"x": v, "f": -f, "g": g}
    opts: dict[str, Any] = {
        "ipopt.print_level": 0,
        "print_time": 0,
        "ipopt.sb": "yes",
        "ipopt.max_iter": 200,
        "ipopt.tol": 1e-10,
    }
    solver = ca.nlpsol("falsify", "ipopt", nlp, opts)
    ng = len(problem.constraints)
    out = []
    for x0 in starts:
        if wall.over():
            break
        try:
            sol = solver(x0=x0, lbx=lo, ubx=hi, lbg=-np.inf * np.ones(ng), ubg=np.zeros(ng))
        except RuntimeError:
            continue
        x = np.clip(np.array(sol["x"]).ravel(), lo, hi)
        out.append(x)
    if not out:
        return []
    # the optimiser's own value is not used: re-evaluate at the clipped point, feasible points only
    fn, gs = _numeric(problem)
    res = []
    for x in out:
        with np.errstate(all="ignore"):
            gval = max((float(g(*x)) for g in gs), default=-np.inf)
            val = float(fn(*x))
        res.append((val if gval <= 0 else -np.inf, x))
    return res


def falsify(
    problem: ForallProblem,
    budget_s: float = 2.0,
    n_random: int = 4000,
    n_starts: int = 8,
    seed: int = 0,
    local: bool = True,
) -> Decision:
    """Search for a violation; refuted only with an exactly re-checked point.

    The work is fixed (``n_random`` samples, ``n_starts`` local starts), so the answer does not
    depend on load; the wall clock caps the starts at ``max(WALL_CAP * budget_s, WALL_FLOOR_S)``."""
    t0 = time.perf_counter()
    wall = Wall(budget_s)
    pts, vals, gmax = sample_points(problem, n_random, seed)
    feas = gmax <= 0
    score = np.where(feas, vals, -np.inf)
    order = np.argsort(-score)
    interior = np.where(gmax < -1e-6)[0]
    anchor = pts[interior[np.argmin(np.abs(vals[interior]))]] if len(interior) else None
    max_found = float(score[order[0]]) if feas.any() else None
    tried = 0

    def attempt(x: np.ndarray) -> dict[str, Any] | None:
        nonlocal tried
        for cand in exact_candidates(problem, x, anchor):
            tried += 1
            ev = counterexample_evidence(problem, cand, METHOD)
            if ev is not None:
                return ev
        return None

    for k in order[:5]:
        if np.isfinite(score[k]) and score[k] > 0:
            ev = attempt(pts[k])
            if ev is not None:
                return _refuted(ev, t0, "sampling")
    n_local = 0
    n_starts = min(n_starts, local_starts(budget_s))
    if local and n_starts > 0 and not wall.over():
        rng = np.random.default_rng(seed + 1)
        lo, hi = _bounds(problem)
        top = [pts[k] for k in order[: max(1, n_starts // 2)] if np.isfinite(score[k])]
        rand = list(lo + (hi - lo) * rng.random((n_starts - len(top), len(lo))))
        try:
            results = _casadi_starts(problem, np.array(top + rand), wall)
        except (TypeError, NotImplementedError, RuntimeError) as exc:  # CasADi cannot express or solve it
            results = []
            note = f"local search skipped: {exc}"
        else:
            note = ""
        n_local = len(results)
        results.sort(key=lambda r: -r[0])
        for val, x in results:
            if val > 0:
                ev = attempt(x)
                if ev is not None:
                    return _refuted(ev, t0, "local optimisation")
        finite = [v for v, _ in results if np.isfinite(v)]
        if finite and (max_found is None or max(finite) > max_found):
            max_found = max(finite)
    else:
        note = ""
    evidence = {
        "kind": "sampled",
        "method": METHOD,
        "samples": int(len(pts)),
        "feasible_samples": int(feas.sum()),
        "local_starts": n_local,
        "max_found": max_found,
        "exact_checks": tried,
    }
    notes = ["falsification cannot certify a for-all statement"]
    if note:
        notes.append(note)
    return Decision(
        status=UNDECIDED,
        method=METHOD,
        evidence=evidence,
        max_found=max_found,
        undecided_fraction=1.0,
        elapsed_s=time.perf_counter() - t0,
        notes=tuple(notes),
    )


def proved_value(ev: dict[str, Any]) -> float:
    """The objective at a counterexample's exact point, rounded down, from the value its check
    proved (``lhs``): the exact rational, else the lower end of its arb ball (an enclosure, so
    the violation is at least this)."""
    from flint import arb, ctx

    from ..kernel.arith import float_down

    txt = ev["lhs"]
    if "+/-" not in txt:
        q = Fraction(txt)
        if abs(q) > sys.float_info.max:  # past the float range: the largest float below q
            return sys.float_info.max if q > 0 else -math.inf
        f = float(q)
        return float(np.nextafter(f, -np.inf)) if Fraction(f) > q else f
    old = ctx.prec
    try:
        ctx.prec = 128  # the text's digits, read outward
        return float_down(arb(txt).lower())
    finally:
        ctx.prec = old


def _refuted(ev: dict[str, Any], t0: float, how: str) -> Decision:
    ev["found_by"] = how
    return Decision(
        status=REFUTED,
        method=METHOD,
        evidence=ev,
        max_found=proved_value(ev),
        undecided_fraction=0.0,
        elapsed_s=time.perf_counter() - t0,
        notes=(f"counterexample found by {how}, re-checked exactly",),
    )
