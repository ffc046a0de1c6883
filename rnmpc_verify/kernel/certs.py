"""Checks of the two kinds of proof a document may carry, against a claim the kernel rebuilt.

Claim: ``objective(v) <= 0`` for every v of the box with every constraint ``<= 0``.

* Interval branch and bound (``interval_bnb``): the root box is the claim's box cut by every
  constraint ``c v + d <= 0`` in one variable with rational c, d (:func:`tightened_box`, the same
  set S; the engine calls this function too). Optionally the claim is reduced to faces of a
  group E of variables in which every expression is a polynomial positively homogeneous of the
  stated degree (checked exactly, coefficient by coefficient). Each region is one complete
  bisection tree of its root, written in preorder, the lower half first, with one space between
  nodes: a split as the index of the coordinate it halves, a leaf as its reason (so a tree that
  ends early or goes on after its last leaf is refused). Each leaf's cell is enclosed outward
  from its exact rational corners and settled by one reason: ``o``/``O`` objective <= 0 on the cell, ``c<j>``/
  ``C<j>`` constraint j > 0 on the cell (no point of S), ``m`` the objective is proved defined,
  continuous and monotone (a defined, continuous partial derivative of certain sign) in some
  coordinates, and <= 0 on the face where it is largest. Enclosures are tried as arb balls and
  as endpoint intervals, at the document's precision and higher; each is a proof on its own.
* Counterexample: an exact rational point in the box, every constraint certainly <= 0 and the
  objective certainly > 0 (exact rational arithmetic, else arb).

A proved upper bound of the objective over S comes back with every certificate (for the
margin): the largest proved upper bound over the leaves, rounded up to a float.
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

from flint import arb, ctx

from ..errors import CertificateError
from .arith import (
    NotPolynomial,
    Undefined,
    arb_of,
    const_enclosure,
    enclose,
    float_up,
    polynomial,
    program,
    sign_at,
)
from .expr import LimitError, distinct_names, parse_rational

__all__ = [
    "Verdict",
    "tightened_box",
    "check_interval",
    "check_counterexample",
    "settle_leaf",
    "homogeneous_ok",
    "MAX_LEAVES",
    "MAX_PATH",
    "MAX_TREE_CHARS",
    "MAX_WORK",
    "Work",
    "tree_size",
    "work_size",
]

#: leaves of one interval certificate: the repaired preset's largest has 54 211 (the leg switch's
#: rate claim at step 4 of pair 6->7; at 20 000 its own check document was refused). A document's
#: whole cost is bounded by MAX_WORK, stated before any leaf is enclosed.
MAX_LEAVES = 100_000
#: bisection steps from the root to one leaf.
MAX_PATH = 400
#: characters of one region's tree: its 2 MAX_LEAVES - 1 nodes, each at most 7 characters and a
#: space (checked before the tree is read)
MAX_TREE_CHARS = 16 * MAX_LEAVES
#: enclosure work of one document's certificates (:class:`Work`). A unit is one operation of a
#: compiled expression (:func:`work_size`; about 2 us at 128 bits, so the limit is a few minutes
#: of work at most): the repaired preset's document states 70 million (774 745 cells of the leg
#: switch's 110 claims; counted as nodes of the trees as written, 730 million).
MAX_WORK = 100_000_000
#: the precision one unit of work pays for (the engines' endpoint precision): a leaf enclosed
#: at 4 096 bits costs 32 units per node.
WORK_PRECISION = 128
_HALF = Fraction(1, 2)
#: a coordinate or constraint index: ASCII digits only (``int`` also reads '²' or '٣').
_DIGITS = re.compile(r"[0-9]+", re.ASCII)


@dataclass(frozen=True)
class Verdict:
    """Outcome of one check: ``ok``, why, and the proved bounds it yields."""

    ok: bool
    message: str
    sup_bound: float | None = None  # certificate: sup objective over S <= this
    lhs: tuple[arb, arb] | None = None  # counterexample: the objective lies in [lo, hi]


def _le(a: tuple, b: tuple) -> bool | None:
    """Certain truth of a <= b for constant trees (exact for rationals), None when unknown."""
    if a[0] == "Q" and b[0] == "Q":
        return a[1] <= b[1]
    d = const_enclosure(b) - const_enclosure(a)
    return True if d >= 0 else False if d < 0 else None


def tightened_box(
    names: Sequence[str], box: Sequence[tuple[tuple, tuple]], constraints: Sequence[tuple]
) -> list[tuple[tuple, tuple]]:
    """The box cut by every constraint c v + d <= 0 in one variable (c, d rational, c != 0)."""
    out = list(box)
    for g in constraints:
        from .expr import variables_of

        vs = variables_of(g)
        if len(vs) != 1:
            continue
        (v,) = vs
        if v not in names:
            continue
        try:
            p = polynomial(g, [v])
        except NotPolynomial:
            continue
        if not p or max(m[0] for m in p) != 1:
            continue
        c, d = p.get((1,), Fraction(0)), p.get((0,), Fraction(0))
        bound = ("Q", -d / c)
        i = list(names).index(v)
        lo, hi = out[i]
        if c > 0 and _le(bound, hi) is True and _le(hi, bound) is False and _le(lo, bound):
            out[i] = (lo, bound)
        elif c < 0 and _le(lo, bound) is True and _le(bound, lo) is False and _le(bound, hi):
            out[i] = (bound, hi)
    return out


def _hdeg(t: tuple, group: frozenset[str]) -> int | None:
    """The degree of positive homogeneity of ``t`` in ``group``, read off its structure: e(s v_E)
    = s^d e(v_E) for every s > 0 (None when the structure does not show one). Sums and Max/Min
    need equal degrees, products add them, Abs keeps it (|s a| = s |a|), an integer power
    n >= 0 multiplies it, and every other function needs an argument free of the group."""
    head = t[0]
    if head == "S":
        return 1 if t[1] in group else 0
    if head in ("Q", "pi", "E"):
        return 0
    maybe = [_hdeg(c, group) for c in t[1:]]
    kids = [k for k in maybe if k is not None]
    if len(kids) != len(maybe):
        return None
    if head in ("Add", "Max", "Min"):
        return kids[0] if len(set(kids)) == 1 else None
    if head == "Mul":
        return sum(kids)
    if head == "Pow":
        e = t[2]
        if kids[0] == 0:
            return 0
        if e[0] == "Q" and e[1].denominator == 1 and e[1] >= 0:
            return kids[0] * int(e[1])
        return None
    if head == "Abs":
        return kids[0]
    return 0 if kids[0] == 0 else None


def homogeneous_ok(
    exprs: Sequence[tuple], degrees: Sequence[int], names: Sequence[str], group: Sequence[str]
) -> str | None:
    """None when every expression is positively homogeneous of its stated degree in ``group``
    by :func:`_hdeg` (so an objective of degree >= 1 is 0 at v_E = 0), else the reason."""
    g = frozenset(group)
    for e, d in zip(exprs, degrees, strict=False):
        if _hdeg(e, g) != d:
            return f"an expression is not structurally homogeneous of degree {d} in {sorted(g)}"
    return None


# --------------------------------------------------------------------------- leaves


#: the reason of a leaf the search left open (a sampled document's tree; never a certificate's)
_OPEN = "?"


def _path_text(steps: Sequence[tuple[int, int]]) -> str:
    """A leaf's steps as the engine names its cells: "a" + 2 d + side for d < 13, else [d.side]."""
    return "".join(chr(97 + 2 * d + s) if d < 13 else f"[{d}.{s}]" for d, s in steps)


def _reason_ok(why: str, n_con: int) -> bool:
    if why in ("o", "O", "m"):
        return True
    return (
        why[:1] in ("c", "C")
        and _DIGITS.fullmatch(why[1:]) is not None
        and len(why) < 8
        and int(why[1:]) < n_con
    )


Leaf = tuple[tuple[tuple[int, int], ...], list[tuple[int, int, int]], str]


def _tree_leaves(tokens: list[str], dy0: list[tuple[int, int, int]], n_con: int, w: str) -> list[Leaf] | str:
    """The leaves of a region's tree, read in preorder (the lower half first): each leaf's steps,
    its cell as dyadic integers per coordinate (a, b, k): [a / 2^k, b / 2^k] of the root (why: a
    step halves it, and integers do that without a Fraction per step), and its reason. A str:
    why ``tokens`` are not exactly one complete bisection tree of the root."""
    out: list[Leaf] = []
    stack: list[tuple[tuple[tuple[int, int], ...], list[tuple[int, int, int]]]] = [((), dy0)]
    n = len(dy0)
    i = 0
    while stack:
        if i == len(tokens):
            return f"the tree ends after {i} nodes, before it covers the box"
        steps, dy = stack.pop()
        tok = tokens[i]
        i += 1
        if tok[:1].isalpha() or tok == _OPEN:
            if tok == _OPEN:
                return f"leaf {_path_text(steps)!r} is a cell the search left open"
            if not _reason_ok(tok, n_con):
                return f"leaf {_path_text(steps)!r} has an unknown reason {tok[:12]!r}"
            out.append((steps, dy, tok))
            continue
        if not (_DIGITS.fullmatch(tok) and len(tok) < 4 and (tok == "0" or tok[0] != "0")):
            raise CertificateError(f"{w}.tree: bad node {tok[:12]!r} (node {i})")
        d = int(tok)
        if d >= n:
            raise CertificateError(f"{w}.tree: node {i} splits a coordinate the claim has not")
        if len(steps) >= MAX_PATH:
            raise LimitError(f"{w}.tree: a leaf deeper than {MAX_PATH} steps")
        a, b, k = dy[d]
        if a == b:
            return f"node {_path_text(steps)!r} splits a fixed coordinate"
        lo, hi = list(dy), list(dy)
        lo[d], hi[d] = (2 * a, a + b, k + 1), (a + b, 2 * b, k + 1)
        stack.append((steps + ((d, 1),), hi))
        stack.append((steps + ((d, 0),), lo))
    if i < len(tokens):
        return f"nodes after the tree is complete: {len(tokens) - i}"
    return out


#: cell ends a :class:`_Cells` keeps (a bound on its memory; past it the table starts afresh)
_POINTS_KEPT = 1 << 16


class _Cells:
    """Cells of one region in absolute coordinates, enclosed at a given precision."""

    def __init__(self, root: Sequence[tuple[tuple, tuple]]) -> None:
        self.root = root
        self._ends: dict[int, list[tuple[arb, arb]]] = {}  # precision -> the root's ends
        # (precision, coordinate, t) -> lo + t (hi - lo): neighbouring cells share their ends, and
        # the same arb operations give the same ball, so a repeat is looked up, not recomputed
        self._points: dict[tuple[int, int, int, int], arb] = {}

    def ends(self) -> list[tuple[arb, arb]]:
        """The root box's ends enclosed at the current precision (once per precision)."""
        got = self._ends.get(ctx.prec)
        if got is None:
            got = self._ends[ctx.prec] = [(const_enclosure(a), const_enclosure(b)) for a, b in self.root]
        return got

    def forget_points(self) -> None:
        """Empty the memo of cell ends (memory only)."""
        self._points.clear()

    def point(self, i: int, t: Fraction) -> arb:
        """lo_i + t (hi_i - lo_i) at the current precision (the root's ends at t = 0 and 1)."""
        lo, hi = self.ends()[i]
        if t == 0:
            return lo
        if t == 1:
            return hi
        key = (ctx.prec, i, t.numerator, t.denominator)  # a Fraction's own hash costs more
        got = self._points.get(key)
        if got is None:
            if len(self._points) > _POINTS_KEPT:
                self._points.clear()
            got = self._points[key] = lo + arb_of(t) * (hi - lo)
        return got

    def env(self, names: Sequence[str], tbox: Sequence[tuple[Fraction, Fraction]], mode: str) -> dict:
        out = {}
        for i, (n, (t0, t1)) in enumerate(zip(names, tbox, strict=False)):
            a, b = self.point(i, t0), self.point(i, t1)
            out[n] = (a.lower(), b.upper()) if mode == "ep" else a.union(b)
        return out


def _upper(x: Any) -> arb:
    return x[1] if isinstance(x, tuple) else x.upper()


class Work:
    """Enclosure work a re-check may spend, in units of one expression node enclosed once at up
    to WORK_PRECISION bits (a wider precision counts in proportion): a document is refused with
    a LimitError once its certificates need more (what a leaf costs is counted before it is
    enclosed, so the refusal comes within the bound)."""

    def __init__(self, units: int = MAX_WORK) -> None:
        self.limit = self.left = units

    def spend(self, units: int, where: str) -> None:
        self.left -= units
        if self.left < 0:
            raise LimitError(
                f"{where}: the certificates need more than {self.limit} units of enclosure work "
                "(leaves x operations of the compiled expressions x precision / "
                f"{WORK_PRECISION} bits, every retry counted)"
            )


def tree_size(t: tuple) -> int:
    """Nodes of an expression tree."""
    return 1 + sum(tree_size(c) for c in t[1:] if isinstance(c, tuple))


def work_size(t: tuple) -> int:
    """The work units of one enclosure of ``t``: the operations its compiled program performs
    (:attr:`.arith.Program.cost`; at most twice the tree's nodes, and far fewer where the tree
    repeats subtrees)."""
    return program(t).cost


def _settle(
    claim: Any,
    cells: _Cells,
    tbox: list,
    why: str,
    grads: list | None,
    precs: Sequence[int],
    need: float = -math.inf,
    work: tuple[Work, int, str] | None = None,
) -> float | None:
    """A proved upper bound of the objective on the cell (-inf for a cell outside S) when the
    leaf's reason re-checks at one of ``precs``; None when it does not. Every enclosure that
    proves the reason is a valid bound: the first one <= ``need`` is returned, else the least
    of them (why: the others cost time and tighten nothing the caller needs)."""
    old = ctx.prec
    best: float | None = None
    try:
        for prec in precs:
            ctx.prec = prec
            for mode in ("ball", "ep"):
                if work is not None:  # (budget, nodes this reason encloses, where)
                    work[0].spend(work[1] * max(1, -(-prec // WORK_PRECISION)), work[2])
                try:
                    env = cells.env(claim.names, tbox, mode)
                    b: float | None = None
                    if why[0] in "cC":
                        g = enclose(claim.constraints[int(why[1:])], env, mode)
                        if (g[0] > 0) if mode == "ep" else (g > 0):
                            return -math.inf
                    elif why in ("o", "O"):
                        f = enclose(claim.objective, env, mode)
                        if _upper(f) <= 0:
                            b = float_up(_upper(f))
                    elif why == "m" and grads is not None and mode == "ep":
                        b = _monotone(claim, cells, tbox, grads)
                    if b is not None:
                        best = b if best is None else min(best, b)
                        if best <= need:
                            return best
                except Undefined:
                    continue
        return best
    finally:
        ctx.prec = old


def settle_leaf(
    claim: Any,
    root: Sequence[tuple[tuple, tuple]],
    tbox: list,
    why: str,
    precs: Sequence[int],
    cells: _Cells | None = None,
) -> float | None:
    """The proved bound of one leaf (see :func:`_settle`); the engine settles its fallback
    leaves with this, so what it certifies is what the kernel re-checks. ``cells``: the
    engine's own :class:`_Cells` of ``root`` (kept across its leaves), else a new one."""
    if cells is None:
        cells = _Cells(root)
    return _settle(claim, cells, tbox, why, claim.gradients() if why == "m" else None, precs)


def _monotone(claim: Any, cells: _Cells, tbox: list, grads: list) -> float | None:
    env = cells.env(claim.names, tbox, "ep")
    enclose(claim.objective, env, "ep")  # the objective itself defined and continuous on the cell
    moved = list(tbox)
    any_moved = False
    for i, g in grads:
        t0, t1 = tbox[i]
        if t0 == t1:
            continue
        d = enclose(g, env, "ep")  # Undefined unless defined and continuous on the cell
        if d[0] >= 0:
            moved[i], any_moved = (t1, t1), True
        elif d[1] <= 0:
            moved[i], any_moved = (t0, t0), True
    if not any_moved:
        return None
    f = enclose(claim.objective, cells.env(claim.names, moved, "ep"), "ep")
    return float_up(f[1]) if f[1] <= 0 else None


def _int_field(doc: dict, key: str, lo: int, hi: int, default: int, where: str) -> int:
    v = doc.get(key, default)
    if type(v) is not int or not lo <= v <= hi:
        raise LimitError(f"{where}.{key}: an integer in [{lo}, {hi}]")
    return v


def _faces(red: Any, claim: Any, names: list[str], root: list) -> set[tuple[int, int]] | str:
    """The faces (coordinate, side) a homogeneous reduction must settle, or why it is refused:
    the degrees checked structurally (:func:`homogeneous_ok`), every group box holding 0; a
    face where the box ends at 0 itself is not needed."""
    if not isinstance(red, dict) or red.get("type") != "homogeneous":
        return "unknown reduction"
    group, deg, cdeg = red.get("variables"), red.get("degree"), red.get("constraint_degrees")
    if not (
        isinstance(group, list)
        and all(g in names for g in group)
        and group
        and type(deg) is int
        and 1 <= deg <= 8
        and isinstance(cdeg, list)
        and len(cdeg) == len(claim.constraints)
        and all(type(x) is int and 0 <= x <= 8 for x in cdeg)
    ):
        return "the reduction names unknown variables or bad degrees"
    why = homogeneous_ok([claim.objective, *claim.constraints], [deg, *cdeg], names, group)
    if why is not None:
        return f"homogeneous reduction does not hold: {why}"
    required: set[tuple[int, int]] = set()
    zero = ("Q", Fraction(0))
    for g in group:
        d = names.index(g)
        lo, hi = root[d]
        if _le(lo, zero) is not True or _le(zero, hi) is not True:
            return f"the box of {g} does not contain 0"
        for side, strict in ((0, _le(zero, lo)), (1, _le(hi, zero))):
            if strict is None:
                return f"cannot decide whether a face of {g} is needed"
            if not strict:
                required.add((d, side))
    return required


def check_interval(
    doc: dict[str, Any], claim: Any, where: str, need: float = -math.inf, work: Work | None = None
) -> Verdict:
    """Re-check an interval certificate against ``claim`` (see the module docstring). A leaf's
    bound is tightened only until it is <= ``need`` (the bound the caller must prove); the
    enclosures are paid from ``work`` (a fresh :class:`Work` when None)."""
    work = Work() if work is None else work
    names = distinct_names(claim.names, f"{where}.problem.variables")
    n = len(names)
    prec = _int_field(doc, "precision_bits", 16, 4096, 53, where)
    ep_prec = _int_field(doc, "endpoint_precision_bits", 16, 4096, 128, where)
    precs = sorted({prec, max(prec, ep_prec), 4 * max(prec, ep_prec)})
    root = tightened_box(names, claim.box, claim.constraints)
    for lo, hi in root:
        if _le(lo, hi) is not True:
            return Verdict(False, "the claim's box is empty or not provably ordered")
    fixed_coord = [lo == hi for lo, hi in root]
    regions, red = doc.get("regions"), doc.get("reduction")
    if not isinstance(regions, list) or not regions:
        return Verdict(False, "no regions")
    if red is None:
        if len(regions) != 1 or not isinstance(regions[0], dict) or regions[0].get("fixed") is not None:
            return Verdict(False, "without a reduction the certificate has one region, the whole box")
        required: set[tuple[int, int]] = set()
    else:
        faces = _faces(red, claim, names, root)
        if isinstance(faces, str):
            return Verdict(False, faces)
        required = faces
    n_obj = work_size(claim.objective)
    n_con = [work_size(g) for g in claim.constraints]
    n_mono: list[int] = []

    def cost(why: str) -> int:
        """Nodes one enclosure of this leaf's reason evaluates."""
        if why[0] in "cC":
            return n_con[int(why[1:])]
        if why == "m":  # the objective twice and every gradient once
            if not n_mono:
                n_mono.append(2 * n_obj + sum(work_size(g) for _, g in claim.gradients() or []))
            return n_mono[0]
        return n_obj

    total, sup, have = 0, -math.inf, set()
    cells = _Cells(root)
    for k, reg in enumerate(regions):
        w = f"{where}.regions[{k}]"
        if not isinstance(reg, dict) or not isinstance(reg.get("tree"), str):
            raise CertificateError(f"{w}: a region is an object with a tree (a string)")
        fixed = reg.get("fixed")
        base = [
            (Fraction(0), Fraction(0)) if fixed_coord[d] else (Fraction(0), Fraction(1)) for d in range(n)
        ]
        if fixed is not None:
            if not (
                isinstance(fixed, list)
                and len(fixed) == 2
                and all(type(x) is int for x in fixed)
                and (fixed[0], fixed[1]) in required
            ):
                return Verdict(False, f"region {k} is not a face the reduction needs")
            base[fixed[0]] = (Fraction(fixed[1]),) * 2
            have.add((fixed[0], fixed[1]))
        text = reg["tree"]
        if len(text) > MAX_TREE_CHARS:
            raise LimitError(f"{w}.tree: more than {MAX_TREE_CHARS} characters")
        tokens = text.split(" ")
        total += (len(tokens) + 1) // 2  # the leaves of a complete tree of these nodes
        if total > MAX_LEAVES:
            raise LimitError(f"{where}.regions: more than {MAX_LEAVES} leaves")
        leaves = _tree_leaves(tokens, [(int(lo), int(hi), 0) for lo, hi in base], len(claim.constraints), w)
        if isinstance(leaves, str):
            return Verdict(False, f"{w}: the tree is not a certificate of the box: {leaves}")
        for steps, dy, why in leaves:
            tbox = [(Fraction(a, 1 << k), Fraction(b, 1 << k)) for a, b, k in dy]
            grads = claim.gradients() if why == "m" else None
            bound = _settle(claim, cells, tbox, why, grads, precs, need, (work, cost(why), w))
            if bound is None:
                return Verdict(False, f"{w}: leaf {_path_text(steps)!r} ({why}) does not re-check")
            sup = max(sup, bound)
    if required - have:
        return Verdict(False, f"faces {sorted(required - have)} of the reduction are missing")
    if red is not None:
        sup = max(sup, 0.0)  # f = 0 at e = 0
    return Verdict(
        True,
        f"{total} interval leaves re-checked"
        + ("" if red is None else f" on {len(regions)} faces of a homogeneous reduction"),
        sup_bound=sup,
    )


def _float(q: Fraction) -> float | None:
    try:
        return float(q)
    except OverflowError:
        return None


def _nth(texts: Any, j: int) -> Any:
    return texts[j] if isinstance(texts, list) and j < len(texts) else None


def _shows(entry: Any, j: int, text: str | None, exact: Fraction | None) -> bool:
    """A constraints_at_point entry states constraint j, its text and (when exact) its value."""
    if not isinstance(entry, dict) or entry.get("index") != j:
        return False
    if text is not None and entry.get("constraint") != f"{text} <= 0":
        return False
    return exact is None or entry.get("value") == str(exact)


def check_counterexample(doc: dict[str, Any], claim: Any, where: str) -> Verdict:
    """Re-check a counterexample point against ``claim`` exactly."""
    names = distinct_names(claim.names, f"{where}.problem.variables")
    pt = doc.get("point")
    if not isinstance(pt, dict) or sorted(pt) != sorted(names):
        raise CertificateError(f"{where}.point: gives every variable {names} exactly")
    point = [parse_rational(pt[v], f"{where}.point.{v}") for v in names]
    for v, p, (lo, hi) in zip(names, point, claim.box, strict=False):
        if _le(lo, ("Q", p)) is not True or _le(("Q", p), hi) is not True:
            return Verdict(False, f"the point's {v} is not certainly in the box")
    shown = doc.get("point_float")
    if shown is not None and (
        not isinstance(shown, dict)
        or any(shown.get(v) != _float(p) for v, p in zip(names, point, strict=False))
    ):
        return Verdict(False, "point_float is not the point")
    readable = claim.json.get("readable") if isinstance(claim.json.get("readable"), dict) else {}
    shown_cons = doc.get("constraints_at_point", [])
    if not isinstance(shown_cons, list) or len(shown_cons) not in (0, len(claim.constraints)):
        return Verdict(False, "constraints_at_point does not list the claim's constraints")
    for j, g in enumerate(claim.constraints):
        s, exact_g, _ = sign_at(g, names, point)
        if s is None or s > 0:
            return Verdict(False, f"constraint {j} is not certainly <= 0 at the point")
        if shown_cons and not _shows(shown_cons[j], j, _nth(readable.get("constraints"), j), exact_g):
            return Verdict(
                False, f"constraints_at_point[{j}] is not constraint {j} and its value at the point"
            )
    s, exact, ball = sign_at(claim.objective, names, point)
    if s is None or s <= 0:
        return Verdict(False, "the objective is not certainly > 0 at the point")
    # what a reader sees beside the proof: the inequality, its right side, the exact value
    text_ok = doc.get("inequality") in (
        None,
        f"{readable['objective']} <= 0" if "objective" in readable else None,
    )
    if (
        not text_ok
        or doc.get("rhs", "0") != "0"
        or (exact is not None and doc.get("lhs", str(exact)) != str(exact))
    ):
        return Verdict(False, "the counterexample's inequality, lhs or rhs is not the claim's and its value")
    if exact is not None:
        lhs, text = (arb_of(exact), arb_of(exact)), str(exact)
    elif ball is not None:
        lhs, text = (ball.lower(), ball.upper()), ball.str(20, radius=True)
    else:  # sign_at gives a sign only with a value or an enclosure
        return Verdict(False, "the objective has no value at the point")
    return Verdict(True, f"violated: objective = {text} > 0 at the point", lhs=lhs)
