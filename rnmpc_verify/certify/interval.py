"""Interval branch-and-bound over a ForallProblem with outward-rounded arithmetic (python-flint arb).

Claim checked: ``sup { objective(v) : v in box, g_j(v) <= 0 } <= 0``.

Symbols:

=========================  =========================================  ==========================
meaning                    paper / maths                              code
=========================  =========================================  ==========================
set S                      {v in box : g_j(v) <= 0}                   ``problem.box``, ``constraints``
relative coordinate        v_i = lo_i + t_i (hi_i - lo_i), t in [0,1]  leaf boxes (exact rationals)
natural interval ext.      F(B) contains f(B)                          :func:`_expr.compile_interval`
homogeneous reduction      f(t e, p) = t^d f(e, p), g_j(t e, p) =      :func:`find_homogeneity`
                           t^{d_j} g_j(e, p) for t > 0
=========================  =========================================  ==========================

A box is *settled* when the enclosure of the objective is certainly ``<= 0`` ("o") or the
enclosure of some constraint is certainly ``> 0`` (the box is proven outside S, "c<j>"); the same
with endpoint intervals at EP_PREC bits ("O", "C<j>"), which keep an endpoint at exactly 0 and
clamp sin/cos to [-1, 1]; or when the objective is provably monotone in some coordinates on the
box and its enclosure on the face where it is largest is ``<= 0`` ("m"; sound with constraints,
since sup over box & S <= sup over the box). Before bisection the box is cut by every constraint
``c v + d <= 0`` in a single variable (same set S). Boxes are never dropped for any other reason, so a certificate is the list of settled leaves of a complete
bisection tree, each leaf named by its bisection path; :func:`recheck_certificate` re-derives every
leaf's box and enclosure from the JSON alone.

Homogeneous reduction (why): the terminal-decrease condition (Eq. 20) is a quadratic form in the
errors, so it is *zero* at e = 0 and no interval enclosure of a box around the origin is ``<= 0``.
When the objective is positively homogeneous of degree d >= 1 in a group E of variables whose box
contains 0, and every constraint is positively homogeneous (degree >= 0) in E, every feasible
e != 0 is a positive multiple of a feasible point on a face of the E-box, with the same sign of the
objective; so it suffices to settle those faces (and f = 0 at e = 0). The degrees are checked
symbolically, both here and in the re-check.
"""

from __future__ import annotations

import heapq
import itertools
import random
import time
from dataclasses import dataclass
from fractions import Fraction
from typing import Any, Callable, Sequence

import sympy as sp
from flint import arb, ctx

from ..errors import CertificateError
from ._expr import EP, arb_const, box_point, compile_interval, frac_str, point_sign, problem_to_json
from .problem import CERTIFIED, REFUTED, UNDECIDED, Decision, ForallProblem

__all__ = [
    "interval_decide",
    "find_homogeneity",
    "verify_homogeneity",
    "recheck_certificate",
    "IntervalEngine",
    "MAX_DEPTH",
]

METHOD = "interval_bnb"
#: a box is split at most this many times along one coordinate (width 2**-MAX_DEPTH of the root).
MAX_DEPTH = 40
#: working precision of the endpoint-interval fallback [bits].
EP_PREC = 128
_HALF = Fraction(1, 2)


def _split_char(dim: int, side: int) -> str:
    return chr(97 + 2 * dim + side) if dim < 13 else f"[{dim}.{side}]"


def _parse_path(path: str) -> list[tuple[int, int]]:
    out: list[tuple[int, int]] = []
    i = 0
    while i < len(path):
        ch = path[i]
        if ch == "[":
            j = path.index("]", i)
            d, s = path[i + 1:j].split(".")
            out.append((int(d), int(s)))
            i = j + 1
        else:
            k = ord(ch) - 97
            if not 0 <= k < 26:
                raise CertificateError(f"bad character {ch!r} in leaf path {path!r}")
            out.append((k // 2, k % 2))
            i += 1
    return out


def _box_from_path(root: list[tuple[Fraction, Fraction]], steps: Sequence[tuple[int, int]]) -> list[tuple[Fraction, Fraction]]:
    box = list(root)
    for d, side in steps:
        a, b = box[d]
        if a == b:
            raise CertificateError(f"leaf splits coordinate {d}, which is fixed in its region")
        m = (a + b) * _HALF
        box[d] = (a, m) if side == 0 else (m, b)
    return box


# --------------------------------------------------------------------------- homogeneity

def _is_zero(e: sp.Expr) -> bool:
    e = sp.expand(e)
    if e == 0:
        return True
    # a nonzero value at a random rational point settles it without a (slow) simplify
    rng = random.Random(7)
    for _ in range(3):
        env = {v: sp.Rational(rng.randint(-97, 97), rng.randint(50, 99)) for v in e.free_symbols}
        if abs(complex(sp.N(e.xreplace(env), 30))) > 1e-12:
            return False
    return sp.simplify(e) == 0


def _degree_guess(e: sp.Expr, group: Sequence[sp.Symbol], others: Sequence[sp.Symbol], rng: random.Random) -> int | None:
    """Numerical guess of the positive-homogeneity degree of ``e`` in ``group`` (None: not homogeneous)."""
    if not (e.free_symbols & set(group)):
        return 0
    for _ in range(4):
        env = {v: sp.Rational(rng.randint(-90, 90), rng.randint(60, 97)) for v in (*group, *others)}
        v1 = complex(sp.N(e.xreplace(env), 30))
        v2 = complex(sp.N(e.xreplace({**env, **{v: 2 * env[v] for v in group}}), 30))
        if abs(v1) > 1e-9:
            import math
            ratio = abs(v2 / v1)
            d = round(math.log2(ratio)) if ratio > 0 else None
            return d if d is not None and 0 <= d <= 8 else None
    return None


def _numeric_homogeneous(e: sp.Expr, group: Sequence[sp.Symbol], d: int, rng: random.Random) -> bool:
    """Cheap filter before the symbolic check: e(3 v_E, p) = 3^d e(v_E, p) at two random points."""
    e = sp.sympify(e)
    for _ in range(2):
        env = {v: sp.Rational(rng.randint(-90, 90), rng.randint(60, 97)) for v in e.free_symbols}
        a = complex(sp.N(e.xreplace(env), 30))
        b = complex(sp.N(e.xreplace({**env, **{v: 3 * env[v] for v in group if v in env}}), 30))
        if abs(b - 3 ** d * a) > 1e-9 * (1 + abs(b)):
            return False
    return True


def verify_homogeneity(problem: ForallProblem, group: Sequence[sp.Symbol], degree: int,
                       constraint_degrees: Sequence[int]) -> str | None:
    """None when the objective/constraints are positively homogeneous as claimed, else the reason."""
    if not degree >= 1:
        return f"objective degree {degree} must be >= 1"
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
    pairs = [(problem.objective, degree), *zip(problem.constraints, constraint_degrees)]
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
    cand = [v for v, (lo, hi) in zip(vs, problem.box) if sp.sympify(lo) <= 0 <= sp.sympify(hi)
            and problem.objective.has(v)]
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
            degs = [_degree_guess(g, group, others, rng) for g in problem.constraints]
            if any(x is None for x in degs):
                continue
            exprs = [(problem.objective, d), *zip(problem.constraints, degs)]
            if not all(_numeric_homogeneous(e, group, k, rng) for e, k in exprs):
                continue
            if verify_homogeneity(problem, group, d, degs) is None:
                return tuple(group), d, tuple(int(x) for x in degs)
    return None


def tighten_box(problem: ForallProblem) -> ForallProblem:
    """The problem with its box cut by every constraint of the form c v + d <= 0 (one variable,
    linear, exact): the same set S, but a box edge now lies exactly on such a constraint, where
    an enclosure can settle a cell that only touches it. Deterministic, so the re-check redoes it."""
    box = [(sp.sympify(a), sp.sympify(b)) for a, b in problem.box]
    vs = list(problem.variables)
    for g in problem.constraints:
        g = sp.sympify(g)
        if len(g.free_symbols) != 1 or g.has(sp.Float):
            continue
        (v,) = g.free_symbols
        if v not in vs or not g.is_polynomial(v):
            continue
        poly = sp.Poly(g, v)
        if poly.degree() != 1:
            continue
        c, d = poly.all_coeffs()
        if not (c.is_number and d.is_number) or c == 0:
            continue
        bound = sp.nsimplify(-d / c) if (-d / c).is_Rational else -d / c
        i = vs.index(v)
        lo, hi = box[i]
        try:
            if bool(c > 0) and bool(bound < hi) and bool(bound >= lo):
                box[i] = (lo, bound)
            elif bool(c < 0) and bool(bound > lo) and bool(bound <= hi):
                box[i] = (bound, hi)
        except TypeError:  # sympy could not order the two numbers: leave the box as it is
            continue
    if all(a == b for a, b in zip(box, problem.box)):
        return problem
    return ForallProblem(name=problem.name, variables=problem.variables, box=tuple(box),
                         objective=problem.objective, constraints=problem.constraints,
                         description=problem.description)


# --------------------------------------------------------------------------- the engine

@dataclass
class _Region:
    fixed: tuple[int, int] | None  # (dim, 0|1): coordinate fixed at its lower/upper bound
    root: list[tuple[Fraction, Fraction]]
    leaves: list[str]
    undecided: list[tuple[str, float, float]]  # path, upper bound, relative volume


class IntervalEngine:
    """Compiled enclosures of one problem: ``evaluate(tbox) -> (objective, [constraints])``."""

    def __init__(self, problem: ForallProblem) -> None:
        self.problem = problem
        self.n = len(problem.variables)
        self.fn: Callable[..., list[arb]] = compile_interval(
            [problem.objective, *problem.constraints], problem.variables, "arb")
        self.lo = [arb_const(a) for a, _ in problem.box]
        self.hi = [arb_const(b) for _, b in problem.box]
        for i, (a, b) in enumerate(zip(self.lo, self.hi)):
            if not (a <= b):
                raise CertificateError(f"{problem.name}: box of {problem.variables[i]} is empty or "
                                       f"not provably ordered: [{problem.box[i][0]}, {problem.box[i][1]}]")
        self.degenerate = [sp.sympify(a) == sp.sympify(b) for a, b in problem.box]
        old = ctx.prec
        ctx.prec = max(old, EP_PREC)  # constants and box bounds of the fallback at its precision
        try:
            self.fn_ep: Callable[..., list[Any]] = compile_interval(
                [problem.objective, *problem.constraints], problem.variables, "endpoint")
            self.lo_ep = [arb_const(a) for a, _ in problem.box]
            self.hi_ep = [arb_const(b) for _, b in problem.box]
        finally:
            ctx.prec = old
        # monotonicity test (why: a maximum on the boundary of the box, e.g. at a corner or on a
        # constraint's plane, is never settled by an enclosure of the whole cell). Sound with
        # constraints too: sup over cell & S <= sup over the cell <= sup over the moved face.
        self.mono_vars = [i for i, v in enumerate(problem.variables)
                          if problem.objective.has(v) and not self.degenerate[i]]
        self.grad: Callable[..., list[Any]] | None = None
        if self.mono_vars:
            ctx.prec = max(old, EP_PREC)
            try:
                self.grad = compile_interval([sp.diff(problem.objective, problem.variables[i])
                                              for i in self.mono_vars], problem.variables, "endpoint")
            except CertificateError:  # e.g. d|x|/dx = sign(x): no monotonicity test
                self.grad = None
            finally:
                ctx.prec = old

    def _ep_args(self, tbox: Sequence[tuple[Fraction, Fraction]]) -> list[EP]:
        args = []
        for (t0, t1), lo, hi in zip(tbox, self.lo_ep, self.hi_ep):
            a = box_point(lo, hi, t0)
            b = a if t0 == t1 else box_point(lo, hi, t1)
            args.append(EP(a.lower(), b.upper()))
        return args

    def enclose(self, tbox: Sequence[tuple[Fraction, Fraction]]) -> list[arb]:
        out = []
        for (t0, t1), lo, hi in zip(tbox, self.lo, self.hi):
            a = box_point(lo, hi, t0)
            out.append(a if t0 == t1 else a.union(box_point(lo, hi, t1)))
        return out

    def evaluate(self, tbox: Sequence[tuple[Fraction, Fraction]]) -> tuple[arb, list[arb]]:
        vals = self.fn(*self.enclose(tbox))
        return vals[0], vals[1:]

    def settle_endpoint(self, tbox: Sequence[tuple[Fraction, Fraction]]) -> str | None:
        """Second opinion with endpoint intervals at EP_PREC bits ("O" / "C<j>" leaves)."""
        old = ctx.prec
        ctx.prec = max(old, EP_PREC)
        try:
            try:
                vals = self.fn_ep(*self._ep_args(tbox))
            except ZeroDivisionError:
                return None
        finally:
            ctx.prec = old
        for j, g in enumerate(vals[1:]):
            if g > 0:
                return f"C{j}"
        if vals[0] <= 0:
            return "O"
        return None

    @staticmethod
    def settle(f: arb, gs: Sequence[arb]) -> str | None:
        for j, g in enumerate(gs):
            if g > 0:
                return f"c{j}"
        if f <= 0:
            return "o"
        return None

    def monotone_bound(self, tbox: Sequence[tuple[Fraction, Fraction]]) -> EP | None:
        """Endpoint enclosure of max f over the cell after moving every coordinate along which f
        is provably monotone to the end where f is largest (None when none is monotone)."""
        if self.grad is None:
            return None
        old = ctx.prec
        ctx.prec = max(old, EP_PREC)
        try:
            try:
                ds = self.grad(*self._ep_args(tbox))
            except ZeroDivisionError:
                return None
            moved = list(tbox)
            any_moved = False
            for i, d in zip(self.mono_vars, ds):
                t0, t1 = tbox[i]
                if t0 == t1:
                    continue
                if d >= 0:
                    moved[i] = (t1, t1)
                    any_moved = True
                elif d <= 0:
                    moved[i] = (t0, t0)
                    any_moved = True
            if not any_moved:
                return None
            try:
                return self.fn_ep(*self._ep_args(moved))[0]
            except ZeroDivisionError:
                return None
        finally:
            ctx.prec = old


class _Gate:
    """Adaptive use of the expensive fallbacks: always while they succeed often, else 1 in 16."""

    def __init__(self) -> None:
        self.tries = 0
        self.wins = 0
        self.skipped = 0

    def try_now(self) -> bool:
        if self.tries < 32 or 16 * (self.wins + 1) >= self.tries:
            return True
        self.skipped += 1
        return self.skipped % 16 == 0

    def record(self, won: bool) -> None:
        self.tries += 1
        self.wins += int(won)


def _volume(tbox: Sequence[tuple[Fraction, Fraction]], free: Sequence[int]) -> float:
    v = 1.0
    for d in free:
        a, b = tbox[d]
        v *= float(b - a)
    return v


def _point_of(problem: ForallProblem, tbox: Sequence[tuple[Fraction, Fraction]]) -> list[Fraction] | None:
    """An exact rational point near the centre of ``tbox`` (None when a bound is irrational there)."""
    pt: list[Fraction] = []
    for (t0, t1), (lo, hi) in zip(tbox, problem.box):
        lo, hi = sp.sympify(lo), sp.sympify(hi)
        t = (t0 + t1) * _HALF
        if lo.is_Rational and hi.is_Rational:
            v = sp.Rational(lo) + sp.Rational(t.numerator, t.denominator) * (sp.Rational(hi) - sp.Rational(lo))
            pt.append(Fraction(int(v.p), int(v.q)))
        else:
            # rational inside the cell: rounding the real centre to 1e-12 stays inside unless the cell is tiny
            c = float(sp.N(lo + (hi - lo) * sp.Rational(t.numerator, t.denominator), 30))
            r = Fraction(c).limit_denominator(10 ** 12)
            a = float(sp.N(lo + (hi - lo) * sp.Rational(t0.numerator, t0.denominator), 30))
            b = float(sp.N(lo + (hi - lo) * sp.Rational(t1.numerator, t1.denominator), 30))
            if not (a <= float(r) <= b):
                return None
            pt.append(r)
    return pt


def counterexample_evidence(problem: ForallProblem, point: Sequence[Fraction], method: str) -> dict[str, Any] | None:
    """Counterexample evidence when ``point`` is certainly in S and certainly violates the claim."""
    vs = problem.variables
    for v, p, (lo, hi) in zip(vs, point, problem.box):
        pr = sp.Rational(p.numerator, p.denominator)
        if not (bool(pr >= sp.sympify(lo)) and bool(pr <= sp.sympify(hi))):
            return None
    cons = []
    for j, g in enumerate(problem.constraints):
        s, txt = point_sign(g, vs, point)
        if s is None or s > 0:
            return None
        cons.append({"index": j, "constraint": f"{g} <= 0", "value": txt})
    s, txt = point_sign(problem.objective, vs, point)
    if s is None or s <= 0:
        return None
    return {
        "kind": "counterexample",
        "method": method,
        "problem": problem_to_json(problem),
        "point": {str(v): frac_str(p) for v, p in zip(vs, point)},
        "point_float": {str(v): float(p) for v, p in zip(vs, point)},
        "inequality": f"{problem.objective} <= 0",
        "lhs": txt,
        "lhs_float": _float_of(txt),
        "rhs": "0",
        "constraints_at_point": cons,
    }


def _float_of(txt: str) -> float:
    try:
        return float(Fraction(txt))
    except ValueError:
        return float(arb(txt.split("+/-")[0].strip(" [")).mid()) if "+/-" in txt else float(txt)


def interval_decide(problem: ForallProblem, budget_s: float = 5.0, max_boxes: int = 400_000,
                    reduce: bool = True) -> Decision:
    """Branch and bound within ``budget_s`` seconds: certified, refuted (a cell centre violates) or
    inconclusive (the undecided boxes and their share of the set are reported)."""
    t_start = time.perf_counter()
    deadline = t_start + budget_s
    original, problem = problem, tighten_box(problem)
    eng = IntervalEngine(problem)
    n = eng.n
    free_all = [d for d in range(n) if not eng.degenerate[d]]
    homog = find_homogeneity(problem) if reduce else None
    base = [(Fraction(0), Fraction(1)) if not eng.degenerate[d] else (Fraction(0), Fraction(0)) for d in range(n)]
    regions: list[_Region] = []
    if homog is None:
        regions.append(_Region(None, base, [], []))
    else:
        group, _, _ = homog
        for v in group:
            d = problem.variables.index(v)
            lo, hi = (sp.sympify(x) for x in problem.box[d])
            for side, present in ((0, bool(lo < 0)), (1, bool(hi > 0))):
                if present:
                    root = list(base)
                    root[d] = (Fraction(side), Fraction(side))
                    regions.append(_Region((d, side), root, [], []))
    heap: list[tuple[float, int, int, str, list[tuple[Fraction, Fraction]]]] = []
    tie = itertools.count()
    for ri, reg in enumerate(regions):
        heapq.heappush(heap, (0.0, next(tie), ri, "", reg.root))
    n_boxes = 0
    gate = _Gate()
    sup_bound = -float("inf")
    refuted: dict[str, Any] | None = None
    tried_points = 0
    while heap:
        if time.perf_counter() > deadline or n_boxes >= max_boxes:
            break
        _, _, ri, path, tbox = heapq.heappop(heap)
        reg = regions[ri]
        free = [d for d in free_all if reg.fixed is None or d != reg.fixed[0]]
        n_boxes += 1
        f, gs = eng.evaluate(tbox)
        why = eng.settle(f, gs)
        if why is not None:
            reg.leaves.append(f"{path}/{why}")
            if why == "o":
                sup_bound = max(sup_bound, float(f.upper()))
            continue
        # the fallbacks cost several arb enclosures each: where they keep failing (a zero set no
        # test can settle) try them on one cell in 16 only, so plain bisection keeps its pace
        if gate.try_now():
            why = eng.settle_endpoint(tbox)
            if why is None:
                mb = eng.monotone_bound(tbox)
                if mb is not None and mb <= 0:
                    why = "m"
                    sup_bound = max(sup_bound, float(mb.upper()))
            gate.record(why is not None)
            if why is not None:
                reg.leaves.append(f"{path}/{why}")
                continue
        ub = float(f.upper())
        # a cell whose every constraint is certainly satisfied and whose centre violates refutes
        if tried_points < 200 and all(g <= 0 for g in gs) and ub > 0:
            tried_points += 1
            pt = _point_of(problem, tbox)
            if pt is not None:
                fc = eng.fn(*[arb(x.numerator) / x.denominator for x in pt])[0]
                if fc > 0:
                    refuted = counterexample_evidence(original, pt, METHOD)
                    if refuted is not None:
                        break
        widths = [(tbox[d][1] - tbox[d][0], -d) for d in free]
        if not widths:
            reg.undecided.append((path, ub, _volume(tbox, free)))
            continue
        w, negd = max(widths)
        if w <= Fraction(1, 2 ** MAX_DEPTH):
            reg.undecided.append((path, ub, _volume(tbox, free)))
            continue
        d = -negd
        a, b = tbox[d]
        m = (a + b) * _HALF
        for side, iv in ((0, (a, m)), (1, (m, b))):
            child = list(tbox)
            child[d] = iv
            # largest cells first: the settled share of the set grows evenly under a time budget
            heapq.heappush(heap, (-_volume(child, free), next(tie), ri, path + _split_char(d, side), child))
    elapsed = time.perf_counter() - t_start
    if refuted is not None:
        return Decision(status=REFUTED, method=METHOD, evidence=refuted,
                        max_found=refuted["lhs_float"], undecided_fraction=0.0, elapsed_s=elapsed,
                        notes=(f"interval search hit a violating cell after {n_boxes} boxes",))
    for _, _, ri, path, tbox in heap:
        reg = regions[ri]
        free = [d for d in free_all if reg.fixed is None or d != reg.fixed[0]]
        reg.undecided.append((path, float("inf"), _volume(tbox, free)))
    und = sum(v for reg in regions for _, _, v in reg.undecided) / max(len(regions), 1)
    ub_und = max((u for reg in regions for _, u, _ in reg.undecided), default=-float("inf"))
    status = CERTIFIED if not any(reg.undecided for reg in regions) else UNDECIDED
    if homog is not None:
        # f(0) = 0 by homogeneity: the supremum over S is at least 0 wherever e = 0 is feasible
        sup_bound = max(sup_bound, 0.0)
    evidence = {
        "kind": "certificate" if status == CERTIFIED else "sampled",
        "method": METHOD,
        "problem": problem_to_json(original),
        "precision_bits": int(ctx.prec),
        "endpoint_precision_bits": EP_PREC,
        "box_tightened": [[str(a), str(b)] for a, b in problem.box] if problem is not original else None,
        "reduction": None if homog is None else {
            "type": "homogeneous", "variables": [str(v) for v in homog[0]], "degree": homog[1],
            "constraint_degrees": list(homog[2])},
        "regions": [{"fixed": None if r.fixed is None else [r.fixed[0], r.fixed[1]],
                     "leaves": r.leaves} for r in regions],
        "boxes_processed": n_boxes,
        "undecided": [{"region": ri, "path": p, "upper_bound": (u if u != float("inf") else None)}
                      for ri, r in enumerate(regions) for p, u, _ in r.undecided[:200]],
        "undecided_count": sum(len(r.undecided) for r in regions),
        "undecided_fraction": und,
    }
    if status == UNDECIDED:
        evidence["note"] = "partial interval proof: the listed boxes were not settled"
    notes = [f"{n_boxes} boxes in {elapsed:.2f} s"]
    if homog is not None:
        notes.append(f"homogeneous of degree {homog[1]} in {', '.join(map(str, homog[0]))}: "
                     f"{len(regions)} faces")
    return Decision(
        status=status, method=METHOD, evidence=evidence,
        sup_bound=(sup_bound if status == CERTIFIED else max(sup_bound, ub_und)),
        max_found=None, undecided_fraction=(0.0 if status == CERTIFIED else und),
        elapsed_s=elapsed, notes=tuple(notes))


# --------------------------------------------------------------------------- re-check

def _complete(leaves: set[str], paths: list[list[tuple[int, int]]], names: list[str]) -> str | None:
    """None when the leaf paths form a complete bisection tree from the root, else the gap."""
    by_prefix: dict[str, str] = {}
    for name, steps in zip(names, paths):
        prefix = ""
        for d, s in steps:
            nxt = prefix + _split_char(d, s)
            c = _split_char(d, 0)
            if prefix in by_prefix and by_prefix[prefix] != c:
                return f"node {prefix!r} is split along two coordinates"
            by_prefix[prefix] = c
            prefix = nxt
    stack = [""]
    while stack:
        p = stack.pop()
        if p in leaves:
            if p in by_prefix:
                return f"leaf {p!r} is also split further"
            continue
        if p not in by_prefix:
            return f"the tree has a gap at {p!r}"
        c0 = by_prefix[p]
        d = (ord(c0) - 97) // 2 if not c0.startswith("[") else int(c0[1:].split(".")[0])
        stack.extend((p + _split_char(d, 0), p + _split_char(d, 1)))
    return None


def recheck_certificate(doc: dict[str, Any], problem: ForallProblem) -> tuple[bool, str]:
    """Re-verify an interval certificate from its JSON: homogeneity, coverage and every leaf."""
    problem = tighten_box(problem)
    n = len(problem.variables)
    eng = IntervalEngine(problem)
    red = doc.get("reduction")
    base = [(Fraction(0), Fraction(1)) if not eng.degenerate[d] else (Fraction(0), Fraction(0)) for d in range(n)]
    regions = doc.get("regions")
    if not isinstance(regions, list) or not regions and red is None:
        return False, "no regions"
    required: set[tuple[int, int]] = set()
    if red is None:
        if len(regions) != 1 or regions[0].get("fixed") is not None:
            return False, "without a reduction the certificate must have one region, the whole box"
    else:
        if red.get("type") != "homogeneous":
            return False, f"unknown reduction {red.get('type')!r}"
        names = [str(v) for v in problem.variables]
        try:
            group = [problem.variables[names.index(v)] for v in red["variables"]]
        except ValueError:
            return False, "reduction names an unknown variable"
        why = verify_homogeneity(problem, group, int(red["degree"]), [int(x) for x in red["constraint_degrees"]])
        if why is not None:
            return False, f"homogeneous reduction does not hold: {why}"
        for v in group:
            d = problem.variables.index(v)
            lo, hi = (sp.sympify(x) for x in problem.box[d])
            if bool(lo < 0):
                required.add((d, 0))
            if bool(hi > 0):
                required.add((d, 1))
    have = set()
    old = ctx.prec
    prec = int(doc.get("precision_bits", 53))
    if not 16 <= prec <= 4096:
        raise CertificateError(f"precision_bits {prec} is outside [16, 4096]")
    ctx.prec = prec
    count = 0
    try:
        for reg in regions:
            fixed = reg.get("fixed")
            root = list(base)
            if fixed is not None:
                d, side = int(fixed[0]), int(fixed[1])
                if red is None or (d, side) not in required:
                    return False, f"region fixed at {fixed} is not a face the reduction needs"
                root[d] = (Fraction(side), Fraction(side))
                have.add((d, side))
            leaf_list = reg.get("leaves", [])
            names_, paths, reasons = [], [], []
            for item in leaf_list:
                path, _, why = str(item).rpartition("/")
                names_.append(path)
                paths.append(_parse_path(path))
                reasons.append(why)
            gap = _complete(set(names_), paths, names_)
            if gap is not None:
                return False, f"region {fixed}: {gap}"
            for path, steps, why in zip(names_, paths, reasons):
                tbox = _box_from_path(root, steps)
                f, gs = eng.evaluate(tbox)
                if why == "o":
                    ok = bool(f <= 0)
                elif why == "O" or (why.startswith("C") and why[1:].isdigit()):
                    ok = eng.settle_endpoint(tbox) == why
                elif why == "m":
                    mb = eng.monotone_bound(tbox)
                    ok = mb is not None and bool(mb <= 0)
                elif why.startswith("c") and why[1:].isdigit() and int(why[1:]) < len(gs):
                    ok = bool(gs[int(why[1:])] > 0)
                else:
                    return False, f"leaf {path!r}: unknown reason {why!r}"
                if not ok:
                    return False, f"leaf {path!r} ({why}) does not re-check: objective {f}, constraints {gs}"
                count += 1
    finally:
        ctx.prec = old
    if required - have:
        return False, f"faces {sorted(required - have)} are missing"
    return True, f"{count} interval leaves re-checked" + ("" if red is None else
                                                         f" on {len(regions)} faces of a homogeneous reduction")
