"""Interval branch-and-bound over a ForallProblem with outward-rounded arithmetic (python-flint arb).

Claim checked: ``sup { objective(v) : v in box, g_j(v) <= 0 } <= 0``.

Symbols:

=========================  =========================================  ==========================
meaning                    paper / maths                              code
=========================  =========================================  ==========================
set S                      {v in box : g_j(v) <= 0}                   ``problem.box``, ``constraints``
relative coordinate        v_i = lo_i + t_i (hi_i - lo_i), t in [0,1]  leaf boxes (exact rationals)
natural interval ext.      F(B) contains f(B)                          :func:`_expr.compile_interval`
homogeneous reduction      f(t e, p) = t^d f(e, p), g_j(t e, p) =      :mod:`.homogeneity`
                           t^{d_j} g_j(e, p) for t > 0
=========================  =========================================  ==========================

A box is *settled* when the enclosure of the objective is certainly ``<= 0`` ("o") or the
enclosure of some constraint is certainly ``> 0`` (the box is proven outside S, "c<j>"); the same
with endpoint intervals at EP_PREC bits ("O", "C<j>"), which keep an endpoint at exactly 0 and
clamp sin/cos to [-1, 1]; or when the objective is provably monotone in some coordinates on the
box and its enclosure on the face where it is largest is ``<= 0`` ("m"; sound with constraints,
since sup over box & S <= sup over the box). Before bisection the box is cut by every constraint
``c v + d <= 0`` in a single variable (same set S). Boxes are never dropped for any other reason,
so a certificate is a complete bisection tree of settled leaves (written in preorder,
:func:`tree_text`); :func:`recheck_certificate` re-derives every leaf's box and enclosure from the
JSON alone.

Homogeneous reduction (why): the terminal-decrease condition (Eq. 20) is a quadratic form in the
errors, so it is *zero* at e = 0 and no interval enclosure of a box around the origin is ``<= 0``.
When the objective is positively homogeneous of degree d >= 1 in a group E of variables whose box
contains 0, and every constraint is positively homogeneous (degree >= 0) in E, every feasible
e != 0 is a positive multiple of a feasible point on a face of the E-box, with the same sign of the
objective; so it suffices to settle those faces (and f = 0 at e = 0). The group and degrees are
found and checked symbolically in :mod:`.homogeneity` and checked again in the re-check.
"""

from __future__ import annotations

import heapq
import itertools
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any

import sympy as sp
from flint import arb, ctx

from ..errors import CertificateError
from ..kernel.arith import float_up
from ._expr import arb_const, box_point, compile_interval, frac_str, point_sign, problem_to_json
from .homogeneity import find_homogeneity, verify_homogeneity
from .problem import CERTIFIED, PAIR_AGREES, REFUTED, UNDECIDED, Decision, ForallProblem, Status
from .work import BOXES_PER_SECOND, Wall, boxes

#: cell ends an engine keeps (a bound on its memory; past it the table starts afresh)
_POINTS_KEPT = 1 << 16

__all__ = [
    "tighten",
    "TIGHTEN_TO",
    "raise_room",
    "Raised",
    "RAISE_LEVELS",
    "interval_decide",
    "SearchTree",
    "find_homogeneity",
    "verify_homogeneity",
    "recheck_certificate",
    "IntervalEngine",
    "MAX_DEPTH",
    "tree_text",
    "OPEN",
]

METHOD = "interval_bnb"
#: a box is split at most this many times along one coordinate (width 2**-MAX_DEPTH of the root).
MAX_DEPTH = 40
#: working precision of the endpoint-interval fallback [bits].
EP_PREC = 128
_HALF = Fraction(1, 2)


def _split_char(dim: int, side: int) -> str:
    return chr(97 + 2 * dim + side) if dim < 13 else f"[{dim}.{side}]"


def tighten_box(problem: ForallProblem) -> ForallProblem:
    """The problem with its box cut by every constraint c v + d <= 0 in one variable with
    rational c, d: the same set S, but a box edge now lies exactly on such a constraint, where
    an enclosure can settle a cell that only touches it. The rule is the kernel's
    (:func:`kernel.certs.tightened_box`), so the re-check derives the same root box."""
    from ..kernel.certs import tightened_box
    from ..kernel.claims import tree_of
    from ..kernel.expr import to_sympy

    trees = [(tree_of(a), tree_of(b)) for a, b in problem.box]
    cut = tightened_box([str(v) for v in problem.variables], trees, [tree_of(g) for g in problem.constraints])
    if cut == trees:
        return problem
    box = tuple((to_sympy(a), to_sympy(b)) for a, b in cut)
    return ForallProblem(
        name=problem.name,
        variables=problem.variables,
        box=box,
        objective=problem.objective,
        constraints=problem.constraints,
        description=problem.description,
    )


# --------------------------------------------------------------------------- the engine


@dataclass
class _Region:
    fixed: tuple[int, int] | None  # (dim, 0|1): coordinate fixed at its lower/upper bound
    root: list[tuple[Fraction, Fraction]]
    leaves: list[str]
    undecided: list[tuple[str, float, float]]  # path, upper bound, relative volume
    bounds: list[float] = field(default_factory=list)  # each leaf's proved bound (-inf: outside S)


@dataclass(frozen=True)
class SearchTree:
    """What a search leaves beside its evidence, in memory only (a document carries its tree
    alone): per region, the settled leaves ("path/reason") and the proved upper bound of each,
    in the same order (-inf for a leaf outside S), and the paths of the cells left open; the
    box-cut problem, its compiled enclosures and its homogeneity, and the cells every pass so
    far processed. A search at
    a lower target continues from it (:func:`interval_decide`'s ``start``): the leaves already
    under the target stay, the rest are split further, so a tightening pays only for the cells
    the first tree did not have."""

    problem: ForallProblem
    engine: IntervalEngine
    homog: Any
    leaves: tuple[tuple[str, ...], ...]
    bounds: tuple[tuple[float, ...], ...]
    open: tuple[tuple[str, ...], ...]
    boxes: int


def _steps(path: str) -> list[tuple[int, int]]:
    """The (coordinate, side) steps of a leaf path, in order (:func:`_split_char`'s)."""
    out: list[tuple[int, int]] = []
    i = 0
    while i < len(path):
        if path[i] == "[":
            j = path.index("]", i)
            d, side = (int(x) for x in path[i + 1 : j].split("."))
            i = j + 1
        else:
            d, side = divmod(ord(path[i]) - 97, 2)
            i += 1
        out.append((d, side))
    return out


def _cell(root: Sequence[tuple[Fraction, Fraction]], path: str) -> list[tuple[Fraction, Fraction]]:
    """The cell a leaf path names (the inverse of :func:`_split_char`'s steps from ``root``):
    after j halvings a coordinate spans [k, k + 1] / 2^j of its root interval (integers, the same
    fractions as halving the cell step by step)."""
    at: dict[int, tuple[int, int]] = {}  # coordinate -> (k, j)
    for d, side in _steps(path):
        k, depth = at.get(d, (0, 0))
        at[d] = (2 * k + side, depth + 1)
    tbox = list(root)
    for d, (k, depth) in at.items():
        a, b = root[d]
        w = (b - a) / (1 << depth)
        tbox[d] = (a + k * w, a + (k + 1) * w)
    return tbox


#: a cell the search left open, as a leaf of a sampled document's tree (never of a certificate)
OPEN = "?"


def tree_text(leaves: Sequence[str], open_paths: Sequence[str] = ()) -> str:
    """A region's bisection tree as a document carries it (the format :mod:`.kernel.certs`
    reads): its nodes in preorder, the lower half first, a split written as the index of its
    coordinate and a leaf as its reason (``OPEN`` for an open cell), one space between nodes.
    ``leaves`` are "path/reason" and with ``open_paths`` are the leaves of one complete tree.

    Why not the leaves' paths: a path repeats every ancestor, and the repaired preset's leaf
    lists were 11 of its document's 13 MB; the preorder text names each node once."""
    pairs = [(p, why) for p, _, why in (lf.rpartition("/") for lf in leaves)]
    pairs += [(p, OPEN) for p in open_paths]
    if not any("[" in p for p, _ in pairs):
        return _letters_tree_text(pairs)
    return _steps_tree_text(pairs)


def _steps_tree_text(pairs: list[tuple[str, str]]) -> str:
    """:func:`tree_text` of (path, reason) pairs, for any path (each step parsed)."""
    return _preorder(sorted((tuple(_steps(p)), why) for p, why in pairs), lambda step: str(step[0]))


#: a letter step's node in a tree text: the index of the coordinate it halves
_LETTER_NODE = {chr(97 + i): str(i // 2) for i in range(26)}


def _letters_tree_text(pairs: list[tuple[str, str]]) -> str:
    """:func:`tree_text` for paths of letters only (coordinates 0-12): a letter's code is
    97 + 2 d + side, so the strings sort as their (d, side) steps do and share the same prefixes,
    and neither the steps nor their tuples are built (why: on the repaired preset the steps were
    a sixth of ``check``, the tightening writing each tree again per round)."""
    return _preorder(sorted(pairs), _LETTER_NODE.__getitem__)


def _preorder(leaves: Sequence[tuple[Sequence[Any], str]], node: Callable[[Any], str]) -> str:
    """The tree text of sorted (steps, reason) leaves: each leaf's steps below the node where it
    leaves the previous leaf's path (``node`` writes a step's split), then its reason."""
    out: list[str] = []
    prev: Sequence[Any] | None = None
    for steps, why in leaves:
        k = 0
        if prev is not None:
            while prev[k] == steps[k]:
                k += 1
            k += 1
        out.extend([node(step) for step in steps[k:]])
        out.append(why)
        prev = steps
    return " ".join(out)


class IntervalEngine:
    """Compiled enclosures of one problem: ``evaluate(tbox) -> (objective, [constraints])``."""

    def __init__(self, problem: ForallProblem) -> None:
        self.problem = problem
        self.n = len(problem.variables)
        self.fn: Callable[..., list[arb]] = compile_interval(
            [problem.objective, *problem.constraints], problem.variables, "arb"
        )
        self.lo = [arb_const(a) for a, _ in problem.box]
        self.hi = [arb_const(b) for _, b in problem.box]
        for i, (a, b) in enumerate(zip(self.lo, self.hi, strict=False)):
            if not (a <= b):
                raise CertificateError(
                    f"{problem.name}: box of {problem.variables[i]} is empty or "
                    f"not provably ordered: [{problem.box[i][0]}, {problem.box[i][1]}]"
                )
        self.degenerate = [sp.sympify(a) == sp.sympify(b) for a, b in problem.box]
        # the fallbacks (endpoint intervals, monotonicity) are the kernel's own leaf checks:
        # every subexpression proved defined and continuous on the cell, or no leaf
        from ..kernel.certs import _Cells
        from ..kernel.claims import Claim, tree_of

        self.claim = Claim.of(problem)
        self.root = [(tree_of(a), tree_of(b)) for a, b in problem.box]
        self.cells = _Cells(self.root)
        # (precision, coordinate, t) -> box_point: a cell shares its ends with its neighbours
        # and parent, and the same arb operations give the same ball
        self._points: dict[tuple[int, int, int, int], arb] = {}

    def forget_points(self) -> None:
        """Empty the memos of cell ends (memory only: an end is computed again, the same ball)."""
        self._points.clear()
        self.cells.forget_points()

    def _point(self, d: int, t: Fraction) -> arb:
        key = (ctx.prec, d, t.numerator, t.denominator)  # a Fraction's own hash costs more
        got = self._points.get(key)
        if got is None:
            if len(self._points) > _POINTS_KEPT:
                self._points.clear()
            got = self._points[key] = box_point(self.lo[d], self.hi[d], t)
        return got

    def enclose(self, tbox: Sequence[tuple[Fraction, Fraction]]) -> list[arb]:
        out = []
        for d, (t0, t1) in enumerate(tbox):
            a = self._point(d, t0)
            out.append(a if t0 == t1 else a.union(self._point(d, t1)))
        return out

    def evaluate(self, tbox: Sequence[tuple[Fraction, Fraction]]) -> tuple[arb, list[arb]]:
        vals = self.fn(*self.enclose(tbox))
        return vals[0], vals[1:]

    def settle_endpoint(self, tbox: Sequence[tuple[Fraction, Fraction]]) -> tuple[str, float] | None:
        """Second opinion with endpoint intervals at EP_PREC bits ("C<j>" / "O" leaves, and the
        proved bound of the objective on the cell)."""
        from ..kernel.certs import settle_leaf

        for j in range(len(self.problem.constraints)):
            if settle_leaf(self.claim, self.root, list(tbox), f"C{j}", (EP_PREC,), self.cells) is not None:
                return f"C{j}", -float("inf")
        b = settle_leaf(self.claim, self.root, list(tbox), "O", (EP_PREC,), self.cells)
        return None if b is None else ("O", b)

    @staticmethod
    def settle(f: arb, gs: Sequence[arb], goal: arb | None = None) -> str | None:
        """Why the cell is settled: a constraint proved violated on it, or the objective proved
        <= ``goal`` (default 0) on it; None when neither is."""
        for j, g in enumerate(gs):
            if g > 0:
                return f"c{j}"
        if f <= (0 if goal is None else goal):
            return "o"
        return None

    def monotone_bound(self, tbox: Sequence[tuple[Fraction, Fraction]]) -> float | None:
        """Proved bound of max f over the cell by monotonicity (the kernel's "m" leaf: the
        objective and the partial derivatives used proved defined and continuous on the cell,
        each used partial of certain sign), or None."""
        from ..kernel.certs import settle_leaf

        return settle_leaf(self.claim, self.root, list(tbox), "m", (EP_PREC,), self.cells)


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
    # the ends are dyadic, at most MAX_DEPTH bits: each float and the difference are exact,
    # so this is float(b - a) without the Fraction arithmetic
    v = 1.0
    for d in free:
        a, b = tbox[d]
        v *= float(b) - float(a)
    return v


def _point_of(problem: ForallProblem, tbox: Sequence[tuple[Fraction, Fraction]]) -> list[Fraction] | None:
    """An exact rational point near the centre of ``tbox`` (None when a bound is irrational there)."""
    pt: list[Fraction] = []
    for (t0, t1), (lo, hi) in zip(tbox, problem.box, strict=False):
        lo, hi = sp.sympify(lo), sp.sympify(hi)
        t = (t0 + t1) * _HALF
        if lo.is_Rational and hi.is_Rational:
            v = sp.Rational(lo) + sp.Rational(t.numerator, t.denominator) * (
                sp.Rational(hi) - sp.Rational(lo)
            )
            pt.append(Fraction(int(v.p), int(v.q)))
        else:
            # rational inside the cell: rounding the real centre to 1e-12 stays inside unless the cell is tiny
            c = float(sp.N(lo + (hi - lo) * sp.Rational(t.numerator, t.denominator), 30))
            r = Fraction(c).limit_denominator(10**12)
            a = float(sp.N(lo + (hi - lo) * sp.Rational(t0.numerator, t0.denominator), 30))
            b = float(sp.N(lo + (hi - lo) * sp.Rational(t1.numerator, t1.denominator), 30))
            if not (a <= float(r) <= b):
                return None
            pt.append(r)
    return pt


def counterexample_evidence(
    problem: ForallProblem, point: Sequence[Fraction], method: str
) -> dict[str, Any] | None:
    """Counterexample evidence when ``point`` is certainly in S and certainly violates the claim."""
    vs = problem.variables
    for _v, p, (lo, hi) in zip(vs, point, problem.box, strict=False):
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
        "point": {str(v): frac_str(p) for v, p in zip(vs, point, strict=False)},
        "point_float": {str(v): float(p) for v, p in zip(vs, point, strict=False)},
        "inequality": f"{problem.objective} <= 0",
        "lhs": txt,
        "lhs_float": _value_float(problem, point, txt),
        "rhs": "0",
        "constraints_at_point": cons,
    }


def _value_float(problem: ForallProblem, point: Sequence[Fraction], txt: str) -> float:
    """The objective's value at the point as a float: the exact rational rounded, else the
    midpoint of the kernel's enclosure (why: the text of a wide ball keeps too few digits)."""
    from ..kernel.arith import sign_at
    from ..kernel.claims import tree_of

    try:
        t = tree_of(problem.objective)
    except CertificateError:  # outside the kernel's grammar (e.g. Piecewise): the text's value
        return _float_of(txt)
    _, exact, ball = sign_at(t, [str(v) for v in problem.variables], list(point))
    if exact is not None:  # past the float range: the largest float of its sign, as kernel.arith rounds
        if abs(exact) > sys.float_info.max:
            return sys.float_info.max if exact > 0 else -sys.float_info.max
        return float(exact)
    return float(ball.mid()) if ball is not None else _float_of(txt)


def _float_of(txt: str) -> float:
    try:
        return float(Fraction(txt))
    except ValueError:
        return float(arb(txt.split("+/-")[0].strip(" [")).mid()) if "+/-" in txt else float(txt)


def interval_decide(
    problem: ForallProblem,
    budget_s: float = 5.0,
    max_boxes: int = 400_000,
    reduce: bool = True,
    target: float = 0.0,
    start: Decision | None = None,
) -> Decision:
    """Branch and bound over at most ``work.boxes(budget_s)`` cells (and ``max_boxes``): certified,
    refuted (a cell centre violates) or inconclusive (the undecided boxes and their share of the set
    are reported). The cell count, not the wall clock, ends the search, so the answer is the same
    under any load; the wall clock only caps it at ``max(WALL_CAP * budget_s, WALL_FLOOR_S)``.

    ``target`` <= 0: a cell settles on the objective only where it is proved <= target, so a
    certificate proves sup <= target (a margin's tightening, :func:`tighten`).

    ``start``: an earlier decision of the same problem (its :class:`SearchTree`), continued at
    this target: its leaves proved <= target stay, its other leaves and open cells are searched
    again, so this pass processes only cells beyond the earlier tree (counted from 0)."""
    if not (target <= 0):
        raise ValueError(f"target must be <= 0, got {target!r}")
    grown: SearchTree | None = None if start is None else start.tree
    if start is not None and grown is None:
        raise ValueError(f"{problem.name}: the decision to continue has no search tree")
    goal = arb(target)
    t_start = time.perf_counter()
    wall = Wall(budget_s)
    max_boxes = min(max_boxes, boxes(budget_s))
    original = problem
    problem = tighten_box(problem) if grown is None else grown.problem
    eng = IntervalEngine(problem) if grown is None else grown.engine
    n = eng.n
    free_all = [d for d in range(n) if not eng.degenerate[d]]
    homog = (find_homogeneity(problem) if reduce else None) if grown is None else grown.homog
    base = [
        (Fraction(0), Fraction(1)) if not eng.degenerate[d] else (Fraction(0), Fraction(0)) for d in range(n)
    ]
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
    sup_bound = -float("inf")
    if grown is None or start is None:
        for ri, reg in enumerate(regions):
            heapq.heappush(heap, (0.0, next(tie), ri, "", reg.root))
    else:
        if len(grown.leaves) != len(regions) or len(grown.bounds) != len(regions):
            raise ValueError(f"{problem.name}: the search tree does not match the problem's regions")
        for ri, (reg, leaves, bounds, open_) in enumerate(
            zip(regions, grown.leaves, grown.bounds, grown.open, strict=True)
        ):
            free = [d for d in free_all if reg.fixed is None or d != reg.fixed[0]]
            again = list(open_)
            for leaf, kept in zip(leaves, bounds, strict=True):
                if kept <= target:
                    reg.leaves.append(leaf)
                    reg.bounds.append(kept)
                    sup_bound = max(sup_bound, kept)
                else:
                    again.append(leaf.rpartition("/")[0])
            for path in again:
                tbox = _cell(reg.root, path)
                heapq.heappush(heap, (-_volume(tbox, free), next(tie), ri, path, tbox))
    n_boxes = 0
    gate = _Gate()
    refuted: dict[str, Any] | None = None
    tried_points = 0
    while heap:
        if n_boxes >= max_boxes or wall.over():
            break
        _, _, ri, path, tbox = heapq.heappop(heap)
        reg = regions[ri]
        free = [d for d in free_all if reg.fixed is None or d != reg.fixed[0]]
        n_boxes += 1
        f, gs = eng.evaluate(tbox)
        why = eng.settle(f, gs, goal)
        if why is not None:
            reg.leaves.append(f"{path}/{why}")
            reg.bounds.append(float_up(f) if why == "o" else -float("inf"))
            if why == "o":
                sup_bound = max(sup_bound, reg.bounds[-1])
            continue
        # the fallbacks cost several arb enclosures each: where they keep failing (a zero set no
        # test can settle) try them on one cell in 16 only, so plain bisection keeps its pace
        if gate.try_now():
            settled = eng.settle_endpoint(tbox)
            why, bound = None, -float("inf")
            if settled is not None and settled[1] <= target:
                why, bound = settled
            else:
                mb = eng.monotone_bound(tbox)
                if mb is not None and mb <= target:
                    why, bound = "m", mb
            gate.record(why is not None)
            if why is not None:
                sup_bound = max(sup_bound, bound)
                reg.leaves.append(f"{path}/{why}")
                reg.bounds.append(bound)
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
        if w <= Fraction(1, 2**MAX_DEPTH):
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
    eng.forget_points()  # a decision kept for a continuation keeps its engine, not its memos
    if refuted is not None:
        return Decision(
            status=REFUTED,
            method=METHOD,
            evidence=refuted,
            max_found=refuted["lhs_float"],
            undecided_fraction=0.0,
            elapsed_s=elapsed,
            notes=(f"interval search hit a violating cell after {n_boxes} boxes",),
        )
    for _, _, ri, path, tbox in heap:
        reg = regions[ri]
        free = [d for d in free_all if reg.fixed is None or d != reg.fixed[0]]
        reg.undecided.append((path, float("inf"), _volume(tbox, free)))
    und = sum(v for reg in regions for _, _, v in reg.undecided) / max(len(regions), 1)
    ub_und = max((u for reg in regions for _, u, _ in reg.undecided), default=-float("inf"))
    status: Status = CERTIFIED if not any(reg.undecided for reg in regions) else UNDECIDED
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
        "reduction": None
        if homog is None
        else {
            "type": "homogeneous",
            "variables": [str(v) for v in homog[0]],
            "degree": homog[1],
            "constraint_degrees": list(homog[2]),
        },
        "regions": [
            {
                "fixed": None if r.fixed is None else [r.fixed[0], r.fixed[1]],
                "tree": tree_text(r.leaves, [p for p, _, _ in r.undecided]),
            }
            for r in regions
        ],
        "boxes_processed": n_boxes if grown is None else grown.boxes + n_boxes,
        "undecided": [
            {"region": ri, "path": p, "upper_bound": (u if u != float("inf") else None)}
            for ri, r in enumerate(regions)
            for p, u, _ in r.undecided[:200]
        ],
        "undecided_count": sum(len(r.undecided) for r in regions),
        "undecided_fraction": und,
    }
    if status == UNDECIDED:
        evidence["note"] = "partial interval proof: the listed boxes were not settled"
    # the count, not the seconds: notes go into the check document, which is the same on any load
    notes = [f"{n_boxes} of {max_boxes} boxes"]
    notes += [f"stopped by the wall-clock cap after {n_boxes} of {max_boxes} cells"] if wall.hit else []
    if homog is not None:
        notes.append(
            f"homogeneous of degree {homog[1]} in {', '.join(map(str, homog[0]))}: {len(regions)} faces"
        )
    tree = SearchTree(
        problem,
        eng,
        homog,
        tuple(tuple(r.leaves) for r in regions),
        tuple(tuple(r.bounds) for r in regions),
        tuple(tuple(p for p, _, _ in r.undecided) for r in regions),
        n_boxes if grown is None else grown.boxes + n_boxes,
    )
    return Decision(
        status=status,
        method=METHOD,
        evidence=evidence,
        sup_bound=(sup_bound if status == CERTIFIED else max(sup_bound, ub_und)),
        max_found=None,
        undecided_fraction=(0.0 if status == CERTIFIED else und),
        elapsed_s=elapsed,
        notes=tuple(notes),
        tree=tree,
    )


# --------------------------------------------------------------------------- re-check


def recheck_certificate(doc: dict[str, Any], problem: ForallProblem) -> tuple[bool, str]:
    """Re-verify an interval certificate of ``problem`` with the kernel (``kernel.certs``)."""
    from ..kernel.certs import check_interval
    from ..kernel.claims import Claim

    v = check_interval(doc, Claim.of(problem), "certificate")
    return v.ok, v.message


#: a tightened certificate proves sup <= TIGHTEN_TO * (the largest value found): a certified room
#: within 5 % of the room found in the objective's own units
TIGHTEN_TO = 0.95
#: cells of one tightening pass: its leaves stay under the kernel's certificate limit
#: (kernel.certs.MAX_LEAVES)
TIGHTEN_MAX_BOXES = 15_000


def tighten(problem: ForallProblem, decision: Decision, max_found: float, budget_s: float) -> Decision:
    """``decision`` (a certified one) with its sup bound tightened towards ``max_found`` (the
    largest objective value any engine found, < 0): a second branch and bound that settles a
    cell only where the objective is proved <= TIGHTEN_TO * max_found. The tighter certificate
    replaces the first only when it settles every cell within ``budget_s`` of work (and
    TIGHTEN_MAX_BOXES cells); otherwise the first stands, with a note saying so."""
    from dataclasses import replace

    sb = decision.sup_bound
    if decision.status != CERTIFIED or sb is None or not (max_found < 0):
        return decision
    target = TIGHTEN_TO * max_found
    if sb <= target:
        return decision
    tight = interval_decide(problem, budget_s=budget_s, max_boxes=TIGHTEN_MAX_BOXES, target=target)
    if tight.status == CERTIFIED and tight.sup_bound is not None and tight.sup_bound < sb:
        note = (
            f"tightened: sup <= {tight.sup_bound:.6g} (first bound {sb:.6g}; largest found {max_found:.6g})"
        )
        return replace(
            tight,
            max_found=decision.max_found,
            elapsed_s=decision.elapsed_s + tight.elapsed_s,
            notes=decision.notes + tight.notes + (note,),
        )
    note = f"not tightened: sup <= {target:.6g} not settled in {TIGHTEN_MAX_BOXES} cells of work"
    return replace(decision, notes=decision.notes + (note,))


#: the bounded tightening's levels of certified room, as fractions of the least room found on the
#: margin's claims, climbed in order (:func:`raise_room`); the last is the pair [certified, found]
#: agreeing within 10 %
RAISE_LEVELS = (0.1, 0.25, 0.5, 0.75, PAIR_AGREES)
#: leaves a raised certificate may reach: the kernel refuses one past kernel.certs.MAX_LEAVES,
#: and every leaf is enclosed again by ``recheck``
RAISE_MAX_LEAVES = 90_000
#: enclosure work the raised certificates may add to their document, in the kernel's units
#: (kernel.shape.nominal_work: leaves x operations x precision): ``recheck`` refuses a document
#: stating more than kernel.certs.MAX_WORK in all (the repaired preset's states 70 million)
RAISE_RECHECK_WORK = 15_000_000


@dataclass(frozen=True)
class Raised:
    """What :func:`raise_room` did: the decisions (a claim's certificate replaced where it
    proved a level), the highest level of room proved on every claim (None: none above the
    first bounds), the cells spent of ``work``, and why the climb ended: ``agreed`` (the last
    level proved), ``work`` (the work ran out), ``leaves`` (a certificate reached
    RAISE_MAX_LEAVES), ``recheck`` (the certificates reached RAISE_RECHECK_WORK), ``depth`` (a
    cell reached MAX_DEPTH unsettled), ``wall`` (the hang guard of :class:`.work.Wall`) or
    ``untightenable`` (a claim below the level was not proved by an interval search)."""

    decisions: tuple[Decision, ...]
    level: float | None
    spent: int
    work: int
    stopped: str

    def to_json(self) -> dict[str, Any]:
        return {"level": self.level, "cells": self.spent, "work": self.work, "stopped": self.stopped}


def _leaves(d: Decision) -> int:
    """Leaves a continuation of ``d`` starts from: its settled leaves and its open cells."""
    tree: SearchTree = d.tree
    return _settled(d) + sum(len(o) for o in tree.open)


def _settled(d: Decision) -> int:
    tree: SearchTree = d.tree
    return sum(len(r) for r in tree.leaves)


def _leaf_work(d: Decision) -> int:
    """The enclosure work one leaf of ``d``'s certificate states to ``recheck`` (the kernel's
    own count: the operations of the claim's expressions at the certificate's precision)."""
    from ..kernel.certs import work_size
    from ..kernel.shape import nominal_work

    claim = d.tree.engine.claim
    nodes = work_size(claim.objective) + sum(work_size(g) for g in claim.constraints)
    return nominal_work({**d.evidence, "regions": [{"tree": "o"}]}, nodes)


def raise_room(
    problems: Sequence[ForallProblem],
    decisions: Sequence[Decision],
    found: float,
    work: int,
    tell: Callable[[str], None] | None = None,
) -> Raised:
    """The least certified room over ``decisions`` (each certified, of the problem beside it:
    room = -sup_bound) raised towards ``found`` (the least room found on them, > 0) within
    ``work`` cells in all. For each level L = f * found, f in RAISE_LEVELS, every claim whose
    certified room is below L is searched again at target -L, continuing its own tree
    (:func:`interval_decide`'s ``start``: no cell is evaluated twice but the leaves the new
    target reopens), the claims with the least room found first; a level is proved when every
    claim reaches it, and the climb ends at the first level that is not (a claim's search left
    unfinished keeps its tree for nothing further). A claim keeps its first certificate until a
    search of it certifies, so at every stop the least room is certified. The same ``work``
    gives the same certificates on any machine: cells are counted, not time."""
    from dataclasses import replace

    first = list(decisions)
    ds = list(decisions)
    grown: dict[int, Decision] = {}
    added = [0] * len(ds)  # recheck work each claim's raised certificate adds to its first
    room = [-float(d.sup_bound) if d.sup_bound is not None else -float("inf") for d in ds]
    order = sorted(range(len(ds)), key=lambda i: (-float(ds[i].max_found or 0.0), i))
    spent, level_done, stopped = 0, None, "agreed"
    for frac in RAISE_LEVELS:
        level = frac * found
        for i in order:
            if room[i] >= level:
                continue
            base = grown.get(i, ds[i])
            if base.method != METHOD or base.tree is None:
                stopped = "untightenable"
                break
            # a certificate grows by at most one leaf a cell: each limit caps the cells
            unit = _leaf_work(base)
            room_left = RAISE_RECHECK_WORK - (sum(added) - added[i])
            caps = {
                "work": work - spent,
                "leaves": RAISE_MAX_LEAVES - _leaves(base),
                "recheck": _settled(first[i]) + room_left // max(unit, 1) - _leaves(base),
            }
            which = min(caps, key=lambda k: caps[k])
            cap = caps[which]
            if cap <= 0:
                stopped = which
                break
            if tell is not None:
                tell(f"tightening {problems[i].name} to room {level:.3g} ({spent} of {work} cells spent)")
            t = interval_decide(
                problems[i], budget_s=cap / BOXES_PER_SECOND, max_boxes=cap, target=-level, start=base
            )
            if t.tree is None:  # refuted: cannot happen to a certified claim; nothing to keep
                stopped = "untightenable"
                break
            spent += t.tree.boxes - base.tree.boxes
            grown[i] = t
            if t.status != CERTIFIED or t.sup_bound is None:
                used = t.tree.boxes - base.tree.boxes
                wall = any("wall-clock" in n for n in t.notes)
                stopped = which if used >= cap else "wall" if wall else "depth"
                break
            added[i] = (_settled(t) - _settled(first[i])) * unit
            sb0 = first[i].sup_bound
            ds[i] = replace(
                t,
                max_found=first[i].max_found,
                elapsed_s=first[i].elapsed_s + t.elapsed_s,
                notes=first[i].notes
                + (
                    f"tightened: sup <= {t.sup_bound:.6g} (first bound {sb0:.6g}; "
                    f"{t.tree.boxes} cells in all)",
                ),
            )
            room[i] = -t.sup_bound
        else:
            level_done = level
            continue
        break
    return Raised(tuple(ds), level_done, spent, work, stopped)
