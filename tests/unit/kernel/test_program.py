"""The kernel's compiled enclosure (``kernel.arith.Program``) against a walk of the tree.

Property: on every tree and box, in both interval modes, the program's enclosure is the walk's
ball for ball (same midpoint and radius), and where the walk cannot prove an operation defined
the program cannot either; a tree that repeats its subtrees is one instruction per distinct
subtree (the work a leaf costs); a certificate of a claim whose tree repeats subtrees still
refuses a forged leaf.
"""

from __future__ import annotations

import functools
import random
from fractions import Fraction as F
from typing import Any

import pytest
import sympy as sp
from flint import arb, ctx

from rnmpc_verify.certify.interval import interval_decide
from rnmpc_verify.certify.problem import ForallProblem
from rnmpc_verify.kernel import arith
from rnmpc_verify.kernel.arith import Program, Undefined, arb_of, enclose
from rnmpc_verify.kernel.certs import check_interval
from rnmpc_verify.kernel.claims import Claim, tree_of

x, y = sp.symbols("x y", real=True)


def _walk(t: tuple, env: dict, mode: str) -> Any:
    """The recursive walk the program replaces (the kernel's enclose before compilation)."""
    head, ep = t[0], mode == "ep"
    if head == "S":
        return env[t[1]]
    if head == "Q":
        b = arb_of(t[1])
        return arith._ep(b, b) if ep else b
    if head in ("pi", "E"):
        b = arb.pi() if head == "pi" else arb(1).exp()
        return arith._ep(b, b) if ep else b
    kids = [_walk(c, env, mode) for c in t[1:]]
    if (head, ep) in arith._FOLD:
        out = functools.reduce(arith._FOLD[head, ep], kids)
    elif head == "Pow":
        ex = t[2]
        if ex[0] == "Q" and ex[1].denominator in (1, 2):
            out = arith._ep_pow(kids[0], ex[1]) if ep else arith._b_pow(kids[0], ex[1])
        else:
            base = kids[0][0].union(kids[0][1]) if ep else kids[0]
            yb = kids[1][0].union(kids[1][1]) if ep else kids[1]
            if not base > 0:
                raise Undefined("base")
            b = (yb * base.log()).exp()
            out = arith._ep(b, b) if ep else b
    else:
        out = arith._ep_fn(head, kids[0]) if ep else arith._b_fn(head, kids[0])
    return out if ep else arith._finite(out)


def _key(v: Any) -> tuple:
    parts = v if isinstance(v, tuple) else (v,)
    return tuple((p.mid().str(40), p.rad().str(10)) for p in parts)


def _random_expr(rng: random.Random, depth: int, shared: list[sp.Expr]) -> sp.Expr:
    """A random expression that reuses earlier subexpressions (as a plan's steps do)."""
    if depth == 0 or rng.random() < 0.2:
        leaf = rng.choice([x, y, sp.Rational(rng.randint(-9, 9), rng.randint(1, 7)), sp.pi])
        return rng.choice(shared) if shared and rng.random() < 0.4 else leaf
    a = _random_expr(rng, depth - 1, shared)
    b = _random_expr(rng, depth - 1, shared)
    op = rng.choice(["add", "mul", "sin", "cos", "sq", "max", "min", "abs", "div", "sqrt", "atan"])
    e = {
        "add": lambda: a + b,
        "mul": lambda: a * b,
        "sin": lambda: sp.sin(a),
        "cos": lambda: sp.cos(a),
        "sq": lambda: a**2,
        "max": lambda: sp.Max(a, b, evaluate=False),
        "min": lambda: sp.Min(a, b, evaluate=False),
        "abs": lambda: sp.Abs(a),
        "div": lambda: a / b,
        "sqrt": lambda: sp.sqrt(a),
        "atan": lambda: sp.atan(a),
    }[op]()
    if e.has(sp.I, sp.zoo, sp.nan, sp.oo):  # a constant folded outside the reals: not a claim
        return a
    shared.append(e)
    return e


def _boxes(rng: random.Random) -> list[dict[str, tuple[F, F]]]:
    out = []
    for _ in range(3):
        box = {}
        for v in ("x", "y"):
            a = F(rng.randint(-40, 40), 16)
            box[v] = (a, a + F(rng.randint(0, 24), 16))
        out.append(box)
    return out


def _env(box: dict[str, tuple[F, F]], mode: str) -> dict:
    return {
        v: (arb_of(a).lower(), arb_of(b).upper()) if mode == "ep" else arb_of(a).union(arb_of(b))
        for v, (a, b) in box.items()
    }


@pytest.mark.parametrize("seed", range(60))
def test_program_is_the_walk(seed: int) -> None:
    """Ball for ball the walk's enclosure, or Undefined where the walk's is (both modes, two
    precisions): the compiled form changes the work, not the proof."""
    rng = random.Random(seed)
    shared: list[sp.Expr] = []
    e = _random_expr(rng, 6, shared)
    t = tree_of(e)
    old = ctx.prec
    try:
        for prec in (53, 128):
            ctx.prec = prec
            for box in _boxes(rng):
                for mode in ("ball", "ep"):
                    env = _env(box, mode)
                    try:
                        want: Any = _key(_walk(t, env, mode))
                    except Undefined:
                        want = Undefined
                    try:
                        got: Any = _key(enclose(t, env, mode))
                    except Undefined:
                        got = Undefined
                    assert got == want, (sp.srepr(e), box, mode, prec)
    finally:
        ctx.prec = old


def _plan_like(n: int) -> sp.Expr:
    """n steps of a saturated law, each step's state used three times by the next."""
    e, p = x, y
    for _ in range(n):
        v = sp.Rational(1, 100) * e - p
        q = sp.Min(sp.Max(v, -sp.Rational(1, 10), evaluate=False), sp.Rational(1, 10), evaluate=False)
        e, p = e - 20 * sp.sin(p), p + q
    return (sp.Rational(1, 100) * e - p) ** 2


def test_one_instruction_per_distinct_subtree() -> None:
    """The work of one enclosure: the distinct subtrees, not the tree's nodes (which double per
    step of a plan)."""
    t = tree_of(_plan_like(6))
    seen: set[tuple] = set()

    def nodes(u: tuple) -> int:
        seen.add(u)
        return 1 + sum(nodes(c) for c in u[1:] if isinstance(c, tuple))

    size = nodes(t)
    prog = Program(t)
    assert len(prog.ops) <= len(seen) < size / 10


def test_forged_leaf_of_a_shared_tree_is_refused() -> None:
    """A certificate of a claim with repeated subtrees re-checks; the same certificate with one
    constraint leaf relabelled "objective <= 0" where the objective is not, or with a leaf
    dropped, is refused."""
    ell = x**2 / 4 + 100 * y**2 - 1
    f = _plan_like(3) - sp.Rational(1, 2) + 3 * ell  # <= 0 on S, > 0 in the box's corners
    prob = ForallProblem(
        name="shared",
        variables=(x, y),
        box=((sp.Integer(-2), sp.Integer(2)), (-sp.Rational(1, 10), sp.Rational(1, 10))),
        objective=f,
        constraints=(ell,),
        description="a plan-like claim",
    )
    d = interval_decide(prob, budget_s=20.0)
    assert d.status == "certified"
    claim = Claim.of(prob)
    ev = d.evidence
    assert check_interval(ev, claim, "doc").ok
    # a leaf proved outside S, relabelled: its cell's objective bound is not <= 0 there
    forged_any = False
    for i, reg in enumerate(ev["regions"]):
        tokens = reg["tree"].split(" ")
        for k, tok in enumerate(tokens):
            if tok == "c0":
                bad = {**ev, "regions": [dict(r) for r in ev["regions"]]}
                bad["regions"][i]["tree"] = " ".join([*tokens[:k], "o", *tokens[k + 1 :]])
                v = check_interval(bad, claim, "doc")
                if not v.ok:
                    forged_any = True
                    assert "(o) does not re-check" in v.message
                    break
        if forged_any:
            break
    assert forged_any, "no constraint leaf whose relabelling the kernel refuses"
    # the first leaf dropped: the nodes after it are read one place early, and the tree is no cover
    dropped = {**ev, "regions": [dict(r) for r in ev["regions"]]}
    tokens = ev["regions"][0]["tree"].split(" ")
    k = next(k for k, tok in enumerate(tokens) if not tok.isdigit())
    dropped["regions"][0]["tree"] = " ".join(tokens[:k] + tokens[k + 1 :])
    v = check_interval(dropped, claim, "doc")
    assert not v.ok and "the tree is not a certificate of the box" in v.message, v.message


def test_claim_texts_are_sympys() -> None:
    """The kernel's printers (each shared subexpression once) give sympy's own srepr and str,
    Floats at the top level and nested included."""
    from rnmpc_verify.kernel.printing import srepr, sstr

    e = _plan_like(4)
    for expr in (e, e + sp.Float(0.5) * x, sp.Float(0.25), sp.Max(e, x * sp.Float(1.5), evaluate=False), x):
        assert srepr(expr) == sp.srepr(expr)
        assert sstr(expr) == str(expr)


def test_work_counts_the_compiled_operations() -> None:
    """A leaf's work is what its enclosure does: the compiled program's operations, so a plan's
    claim (whose tree doubles per step) is not refused for the size of its tree as written."""
    from rnmpc_verify.kernel.certs import tree_size, work_size

    t = tree_of(_plan_like(6))
    assert work_size(t) == Program(t).cost
    assert 10 * work_size(t) < tree_size(t)
    flat = tree_of(x + 2 * y + sp.sin(x * y))  # no repeated subtree: at most twice its nodes
    assert work_size(flat) <= 2 * tree_size(flat)
