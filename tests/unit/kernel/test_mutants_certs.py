"""The kernel's certificate checks (``kernel.certs``) on small hand-built claims: an honest
interval certificate or counterexample is accepted with the bound or value it proves, and each
way a certificate can be wrong (a bisection tree that ends early, goes on after its last leaf
or is not written as one, a leaf whose reason does not hold, a face missing, a point outside
the box, a text that is not the claim's) is refused with the reason a reader sees. Written to
kill mutmut's mutants of certs.py (``.ci/mutation kernel``): the kernel is the trusted part, so
a mutant that accepts one of these is a hole.
"""

from __future__ import annotations

import math
from fractions import Fraction
from types import SimpleNamespace
from typing import Any

import pytest
import sympy as sp
from kernel_docs import tree_of as leaf_tree

from rnmpc_verify.errors import CertificateError
from rnmpc_verify.kernel import certs
from rnmpc_verify.kernel.certs import (
    Work,
    check_counterexample,
    check_interval,
    homogeneous_ok,
    settle_leaf,
    tightened_box,
    tree_size,
    work_size,
)
from rnmpc_verify.kernel.claims import Claim, tree_of
from rnmpc_verify.kernel.expr import LimitError

x, y, z = sp.symbols("x y z", real=True)
R = sp.Rational
Q0, Q1 = ("Q", Fraction(0)), ("Q", Fraction(1))


def claim(vs: list, box: list, f: Any, cons: tuple = (), name: str = "p") -> Claim:
    return Claim.of(
        SimpleNamespace(
            name=name,
            description="d",
            variables=tuple(vs),
            box=tuple(box),
            objective=f,
            constraints=tuple(cons),
        )
    )


def interval(tree: str | list[str], **kw: Any) -> dict[str, Any]:
    """A certificate of one region: ``tree`` as written, or a list of leaves named as the engine
    names its cells ("aa/o") made into one (``kernel_docs.tree_of``: "0 0 o ...")."""
    text = tree if isinstance(tree, str) else leaf_tree(tree)
    return {"method": "interval_bnb", "regions": [{"tree": text}], **kw}


def balanced(depth: int) -> str:
    """The complete tree of 2^depth leaves 'o', every split halving coordinate 0."""
    out = "o"
    for _ in range(depth):
        out = f"0 {out} {out}"
    return out


#: x - 3/10 <= 0 on {x in [0, 1] : x^2 - 1/25 <= 0}: the root does not settle, three leaves do
SPLIT = claim([x], [(0, 1)], x - R(3, 10), (x**2 - R(1, 25),))
SPLIT_LEAVES = ["aa/o", "ab/c0", "b/c0"]


# --------------------------------------------------------------------------- tightened box


@pytest.mark.parametrize(
    "g, box",
    [
        (x - R(1, 4), (0, R(1, 4))),  # c > 0: an upper end
        (2 * x - 1, (0, R(1, 2))),
        (R(1, 4) - x, (R(1, 4), 1)),  # c < 0: a lower end
        (1 - 2 * x, (R(1, 2), 1)),
        (x - 2, (0, 1)),  # the cut lies beyond the box: kept
        (x + 1, (0, 1)),  # ... or leaves it empty: kept (no empty box is made)
        (-x - 1, (0, 1)),
        (x - 1, (0, 1)),  # at the end: no change
        (-x, (0, 1)),
        (x**2 - R(1, 4), (0, 1)),  # not linear
        (x - sp.pi / 4, (0, 1)),  # not rational
        (x * y - R(1, 4), (0, 1)),  # two variables
        (z - R(1, 4), (0, 1)),  # not a variable of the claim
        (sp.Integer(-1), (0, 1)),  # no variable
    ],
)
def test_tightened_box_cuts_by_one_variable_linear_constraints(g: Any, box: tuple) -> None:
    """The root box is S's box: a wrong cut certifies a set that is not S (or drops part of it)."""
    c = claim([x, y], [(0, 1), (-1, 1)], x, (g,))
    got = tightened_box(c.names, c.box, c.constraints)
    assert got[0] == (tree_of(box[0]), tree_of(box[1]))
    assert got[1] == (tree_of(-1), tree_of(1))


def test_tightened_box_of_the_second_variable_and_irrational_ends() -> None:
    c = claim([x, y], [(0, 1), (0, sp.pi)], x, (y - 3, 2 - y))
    assert tightened_box(c.names, c.box, c.constraints)[1] == (tree_of(2), tree_of(3))
    c = claim([x], [(0, sp.pi)], x, (x - 4,))  # 4 > pi: no cut
    assert tightened_box(c.names, c.box, c.constraints)[0] == (Q0, tree_of(sp.pi))
    c = claim([x], [(-sp.pi, sp.pi)], x, (x - 3, -x - 3))
    assert tightened_box(c.names, c.box, c.constraints)[0] == (tree_of(-3), tree_of(3))


# --------------------------------------------------------------------------- homogeneity


@pytest.mark.parametrize(
    "e, d",
    [
        (x, 1),
        (z, 0),
        (sp.Integer(3), 0),
        (sp.pi * x, 1),
        (sp.E * x, 1),  # E is a constant, as pi
        (x + y, 1),
        (x * y, 2),
        (x * y * z, 2),
        (x**3, 3),
        (x**2 * y + y**3, 3),
        (sp.Abs(x) * y, 2),
        (sp.Max(x, y), 1),
        (sp.Min(x, 2 * y), 1),
        (sp.sin(z) * x, 1),
        (z**-1 * x, 1),
        (sp.Pow(z, R(1, 2)), 0),
        (x + 1, None),
        (x**2 + y, None),
        (sp.Max(x, 1), None),
        (sp.sin(x), None),
        (sp.exp(x) * y, None),
        (x**-1, None),
        (sp.Pow(x, R(1, 2)), None),
        (sp.Abs(x + 1), None),
    ],
)
def test_homogeneous_degree_is_read_off_the_structure(e: Any, d: int | None) -> None:
    """The reduction to faces is sound only for an expression positively homogeneous of its
    stated degree: a degree read wrong certifies the faces of another claim."""
    t = tree_of(e)
    degrees = [0, 1, 2, 3] if d is None else [d]
    for k in degrees:
        got = homogeneous_ok([t], [k], ["x", "y", "z"], ["x", "y"])
        if k == d:
            assert got is None
        else:
            assert got == f"an expression is not structurally homogeneous of degree {k} in ['x', 'y']"


def test_a_zeroth_power_is_of_degree_zero() -> None:
    """A document's own statement may write x^0 (sympy never does): (s x)^0 = x^0, degree 0."""
    from rnmpc_verify.kernel.expr import parse

    t = parse("Pow(Symbol('x', real=True), Integer(0))")
    assert homogeneous_ok([t], [0], ["x"], ["x"]) is None
    assert homogeneous_ok([parse("Pow(Symbol('x', real=True), Integer(1))")], [1], ["x"], ["x"]) is None


def test_homogeneous_ok_checks_every_expression() -> None:
    ts = [tree_of(x * y), tree_of(x + y)]
    assert homogeneous_ok(ts, [2, 1], ["x", "y"], ["y", "x"]) is None
    assert homogeneous_ok(ts, [2, 2], ["x", "y"], ["x", "y"]) is not None
    assert homogeneous_ok(ts, [1, 1], ["x", "y"], ["x", "y"]) is not None


# --------------------------------------------------------------------------- interval certificates


def test_an_honest_split_certificate_proves_its_bound() -> None:
    assert leaf_tree(SPLIT_LEAVES) == "0 0 o c0 c0"
    v = check_interval(interval(SPLIT_LEAVES), SPLIT, "w")
    assert v.ok and v.message == "3 interval leaves re-checked"
    # the proved sup over S is the 'aa' leaf's: 1/4 - 3/10, rounded up (never below it)
    assert Fraction(v.sup_bound) >= Fraction(-1, 20) and v.sup_bound == pytest.approx(-0.05, abs=1e-15)
    assert v.lhs is None


def test_the_root_leaf_alone_and_a_cut_box() -> None:
    c = claim([x], [(0, 1)], x - 2)
    v = check_interval(interval(["/o"]), c, "w")
    assert v.ok and v.sup_bound == -1.0 and v.message == "1 interval leaves re-checked"
    # the constraint x - 1/4 <= 0 cuts the root box to [0, 1/4], where x - 1/2 <= -1/4
    c = claim([x], [(0, 1)], x - R(1, 2), (x - R(1, 4),))
    v = check_interval(interval(["/o"]), c, "w")
    assert v.ok and v.sup_bound == -0.25
    # ... and 1/4 - x <= 0 cuts it to [1/4, 1], where x - 2 <= -1 still
    c = claim([x], [(0, 1)], x - 2, (R(1, 4) - x,))
    assert check_interval(interval(["/o"]), c, "w").sup_bound == -1.0


def test_a_cell_outside_s_bounds_nothing() -> None:
    c = claim([x], [(0, 1)], x - 5, (x**2 + 1,))
    v = check_interval(interval(["/c0"]), c, "w")
    assert v.ok and v.sup_bound == -math.inf
    v = check_interval(interval(["/C0"]), c, "w")
    assert v.ok and v.sup_bound == -math.inf


def test_the_second_coordinate_and_upper_halves() -> None:
    """x + y - 3/2 <= 0 on [0,1]^2 with x^2 + y^2 - 1/4 <= 0: leaves along both coordinates."""
    c = claim([x, y], [(0, 1), (0, 1)], x + y - R(3, 2), (x**2 + y**2 - R(1, 4),))
    v = check_interval(interval(["ac/o", "ad/o", "bc/o", "bd/c0"]), c, "w")
    assert v.ok and v.message == "4 interval leaves re-checked"
    assert v.sup_bound == 0.0
    v = check_interval(interval(["ac/o", "ad/c0", "bc/c0", "bd/c0"]), c, "w")
    assert v.ok is False and v.message == "w.regions[0]: leaf 'ad' (c0) does not re-check"
    # the same tree with the last leaf claimed by the objective: x + y - 3/2 <= 1/2 there
    v = check_interval(interval(["ac/o", "ad/o", "bc/o", "bd/o"]), c, "w")
    assert v.ok is False and v.message == "w.regions[0]: leaf 'bd' (o) does not re-check"


def test_leaves_past_the_thirteenth_coordinate() -> None:
    """Coordinates 13 and above are written [d.s]."""
    vs = sp.symbols("v0:14", real=True)
    c = claim(list(vs), [(0, 1)] * 14, vs[13] - R(3, 4), (vs[13] ** 2 - R(1, 9),))
    v = check_interval(interval(["[13.0]/o", "[13.1]/c0"]), c, "w")
    assert v.ok and v.sup_bound == -0.25
    v = check_interval(interval(["[13.0]/c0", "[13.1]/o"]), c, "w")
    assert v.ok is False and "leaf '[13.0]' (c0) does not re-check" in v.message


#: the message of a tree that is not one complete bisection tree of the box
NOT_A_TREE = "w.regions[0]: the tree is not a certificate of the box: "


@pytest.mark.parametrize(
    "tree, message",
    [
        # a tree that ends before it covers the box (the nodes read so far counted)
        ("0 0 o c0", NOT_A_TREE + "the tree ends after 4 nodes, before it covers the box"),
        ("0 o", NOT_A_TREE + "the tree ends after 2 nodes, before it covers the box"),
        ("0", NOT_A_TREE + "the tree ends after 1 nodes, before it covers the box"),
        ("0 0 o o", NOT_A_TREE + "the tree ends after 4 nodes, before it covers the box"),
        # ... or goes on after its last leaf
        ("0 0 o c0 c0 c0", NOT_A_TREE + "nodes after the tree is complete: 1"),
        ("0 o c0 o", NOT_A_TREE + "nodes after the tree is complete: 1"),
        ("o o", NOT_A_TREE + "nodes after the tree is complete: 1"),
        ("c0 0 o o", NOT_A_TREE + "nodes after the tree is complete: 3"),
        ("0 c0 c0 0 o o", NOT_A_TREE + "nodes after the tree is complete: 3"),
        ("0 0 o c0 c0 ", NOT_A_TREE + "nodes after the tree is complete: 1"),  # a trailing space
        # an open cell is no proof
        ("0 0 o ? c0", NOT_A_TREE + "leaf 'ab' is a cell the search left open"),
        ("?", NOT_A_TREE + "leaf '' is a cell the search left open"),
        ("0 0 o c0 ?", NOT_A_TREE + "leaf 'b' is a cell the search left open"),
        # a reason the kernel does not know
        ("0 0 x c0 c0", NOT_A_TREE + "leaf 'aa' has an unknown reason 'x'"),
        ("0 0 o c1 c0", NOT_A_TREE + "leaf 'ab' has an unknown reason 'c1'"),  # one constraint
        ("0 0 o C1 c0", NOT_A_TREE + "leaf 'ab' has an unknown reason 'C1'"),
        ("0 0 o c c0", NOT_A_TREE + "leaf 'ab' has an unknown reason 'c'"),
        ("0 0 o c² c0", NOT_A_TREE + "leaf 'ab' has an unknown reason 'c²'"),
        ("0 0 o c٠ c0", NOT_A_TREE + "leaf 'ab' has an unknown reason 'c٠'"),  # int reads it 0
        ("0 0 o c0000000 c0", NOT_A_TREE + "leaf 'ab' has an unknown reason 'c0000000'"),
        ("0 0 o c-0 c0", NOT_A_TREE + "leaf 'ab' has an unknown reason 'c-0'"),
        ("0 0 o c+0 c0", NOT_A_TREE + "leaf 'ab' has an unknown reason 'c+0'"),
        ("0 0 o d0 c0", NOT_A_TREE + "leaf 'ab' has an unknown reason 'd0'"),
        ("0 0 o M c0", NOT_A_TREE + "leaf 'ab' has an unknown reason 'M'"),
        ("0 0 o oo c0", NOT_A_TREE + "leaf 'ab' has an unknown reason 'oo'"),
        ("0 0 o o/x c0", NOT_A_TREE + "leaf 'ab' has an unknown reason 'o/x'"),
        ("0 0 o é c0", NOT_A_TREE + "leaf 'ab' has an unknown reason 'é'"),
        ("0 0 o c0 x", NOT_A_TREE + "leaf 'b' has an unknown reason 'x'"),
        # a complete tree whose leaf does not re-check
        ("o", "w.regions[0]: leaf '' (o) does not re-check"),
        ("0 0 c0 c0 c0", "w.regions[0]: leaf 'aa' (c0) does not re-check"),
        ("0 0 m m c0", "w.regions[0]: leaf 'ab' (m) does not re-check"),
        ("0 0 o c0 o", "w.regions[0]: leaf 'b' (o) does not re-check"),
    ],
)
def test_a_wrong_tree_or_reason_is_refused(tree: str, message: str) -> None:
    v = check_interval(interval(tree), SPLIT, "w")
    assert v.ok is False and v.message == message and v.sup_bound is None


def test_reasons_with_leading_zeros_and_c_upper() -> None:
    assert check_interval(interval(["aa/o", "ab/c00", "b/C0"]), SPLIT, "w").ok
    assert check_interval(interval(["aa/O", "ab/c0000", "b/c0"]), SPLIT, "w").ok
    assert check_interval(interval("0 0 o c000000 C000000"), SPLIT, "w").ok  # 7 characters: the most


def test_a_truncated_tree_is_refused_before_its_leaves_are_enclosed() -> None:
    """The whole tree is read before any leaf is enclosed: a tree that ends early (or goes on)
    costs no work, even where its first leaf would not re-check."""
    w = Work(0)
    v = check_interval(interval("0 0 c0 c0"), SPLIT, "w", work=w)
    assert v.message == NOT_A_TREE + "the tree ends after 4 nodes, before it covers the box" and w.left == 0
    v = check_interval(interval("0 0 c0 c0 c0 o"), SPLIT, "w", work=w)
    assert v.message == NOT_A_TREE + "nodes after the tree is complete: 1" and w.left == 0


@pytest.mark.parametrize(
    "tree, node, shown",
    [
        ("", 1, ""),  # an empty tree: one empty node
        ("0 0 o  c0 c0", 4, ""),  # a double space
        (" 0 0 o c0 c0", 1, ""),  # a leading space
        ("0 o ", 3, ""),  # a trailing space before the tree is complete
        ("01 o o", 1, "01"),  # not canonical: no leading zero
        ("0 00 o o c0", 2, "00"),
        ("0 0 o c0 013", 5, "013"),
        ("1000 o o", 1, "1000"),  # at most 3 digits
        ("0 0001 o o c0", 2, "0001"),
        ("² o o", 1, "²"),  # a digit int() reads, not ASCII
        ("٣ o o", 1, "٣"),
        ("½ o o", 1, "½"),  # numeric, neither a digit nor a letter
        ("-0 o o", 1, "-0"),
        ("+0 o o", 1, "+0"),
        ("0.0 o o", 1, "0.0"),
        ("0_0 o o", 1, "0_0"),
        ("0 0 o c0 ??", 5, "??"),
        ("0 [13.0] o o c0", 2, "[13.0]"),
        ("0 " + "1" * 20, 2, "1" * 12),  # shown to 12 characters
    ],
)
def test_a_malformed_node_is_a_document_error(tree: str, node: int, shown: str) -> None:
    with pytest.raises(CertificateError) as got:
        check_interval(interval(tree), SPLIT, "w")
    assert str(got.value) == f"w.regions[0].tree: bad node {shown!r} (node {node})"


@pytest.mark.parametrize(
    "tree, node",
    [("1 o o", 1), ("0 o 1 o o", 3), ("0 0 o c0 2", 5), ("100 o o", 1), ("999 o o", 1)],
)
def test_a_node_splits_a_coordinate_of_the_claim(tree: str, node: int) -> None:
    with pytest.raises(CertificateError) as got:
        check_interval(interval(tree), SPLIT, "w")  # one variable
    assert str(got.value) == f"w.regions[0].tree: node {node} splits a coordinate the claim has not"


def test_coordinates_past_the_thirteenth_are_nodes_of_two_digits() -> None:
    vs = sp.symbols("v0:14", real=True)
    c = claim(list(vs), [(0, 1)] * 14, vs[13] - R(3, 4), (vs[13] ** 2 - R(1, 9),))
    assert check_interval(interval("13 o c0"), c, "w").ok
    for bad in ("14 o c0", "130 o c0"):
        with pytest.raises(CertificateError, match=r"^w\.regions\[0\]\.tree: node 1 splits a coordinate"):
            check_interval(interval(bad), c, "w")
    with pytest.raises(CertificateError, match=r"^w\.regions\[0\]\.tree: bad node '013' \(node 1\)$"):
        check_interval(interval("013 o c0"), c, "w")


def test_leaves_are_named_by_their_steps_past_the_thirteenth_coordinate() -> None:
    """A refused leaf or node is named as the engine names its cell: "a" + 2 d + side for
    d < 13, [d.side] from 13 on, the steps from the root in order."""
    vs = sp.symbols("v0:15", real=True)
    c = claim(list(vs), [(0, 1)] * 14 + [(0, 0)], vs[13] - 3)  # v14 fixed
    v = check_interval(interval("13 o 14 o o"), c, "w")
    assert v.message == NOT_A_TREE + "node '[13.1]' splits a fixed coordinate"
    v = check_interval(interval("13 12 o x o"), c, "w")
    assert v.message == NOT_A_TREE + "leaf '[13.0]z' has an unknown reason 'x'"
    v = check_interval(interval("0 13 o 13 ? o o"), c, "w")
    assert v.message == NOT_A_TREE + "leaf 'a[13.1][13.0]' is a cell the search left open"
    c = claim(list(vs), [(0, 1)] * 14 + [(0, 0)], vs[13] + vs[0] - R(3, 2))
    v = check_interval(interval("13 1 o o 0 o o"), c, "w")
    assert v.message == "w.regions[0]: leaf '[13.1]b' (o) does not re-check"
    assert check_interval(interval("13 1 o o 0 o c0"), c, "w").message == (
        NOT_A_TREE + "leaf '[13.1]b' has an unknown reason 'c0'"
    )


def test_leaves_are_read_lower_half_first() -> None:
    """In preorder a split's lower half comes first: the same nodes read the other way round are
    a certificate of the mirror image, refused where its cells do not hold."""
    assert check_interval(interval("0 0 o c0 c0"), SPLIT, "w").ok
    # the mirror image of the honest tree (a certificate if the upper half were read first)
    v = check_interval(interval("0 c0 0 c0 o"), SPLIT, "w")
    assert v.message == "w.regions[0]: leaf 'a' (c0) does not re-check"
    v = check_interval(interval("0 c0 0 o c0"), SPLIT, "w")
    assert v.message == "w.regions[0]: leaf 'a' (c0) does not re-check"
    v = check_interval(interval("0 0 c0 o c0"), SPLIT, "w")
    assert v.message == "w.regions[0]: leaf 'aa' (c0) does not re-check"
    # two coordinates: x + y - 3/2 <= 0 with x^2 + y^2 - 1/4 <= 0
    c = claim([x, y], [(0, 1), (0, 1)], x + y - R(3, 2), (x**2 + y**2 - R(1, 4),))
    assert check_interval(interval("0 1 o o 1 o c0"), c, "w").ok
    assert check_interval(interval("1 0 o o 0 o c0"), c, "w").ok  # y halved first: the same cells
    v = check_interval(interval("0 1 c0 o 1 o o"), c, "w")
    assert v.message == "w.regions[0]: leaf 'ac' (c0) does not re-check"
    v = check_interval(interval("1 0 o o 0 c0 o"), c, "w")
    assert v.message == "w.regions[0]: leaf 'da' (c0) does not re-check"


def test_leaf_and_path_limits() -> None:
    """At most MAX_LEAVES leaves (counted from the nodes, before the tree is read), MAX_PATH
    steps to a leaf, MAX_TREE_CHARS characters of a tree."""
    assert (certs.MAX_LEAVES, certs.MAX_PATH, certs.MAX_TREE_CHARS) == (100_000, 400, 1_600_000)
    # 200 000 nodes are at most 100 000 leaves: read (and refused, the tree being complete at once)
    v = check_interval(interval(" ".join(["o"] * 200_000)), SPLIT, "w")
    assert v.ok is False and v.message == NOT_A_TREE + "nodes after the tree is complete: 199999"
    with pytest.raises(LimitError) as got:
        check_interval(interval(" ".join(["o"] * 200_001)), SPLIT, "w")
    assert str(got.value) == "w.regions: more than 100000 leaves"
    # a complete tree of 2^17 leaves is refused before any of them is enclosed
    with pytest.raises(LimitError, match=r"^w\.regions: more than 100000 leaves$"):
        check_interval(interval(balanced(17)), claim([x], [(0, 1)], x - 2), "w", work=Work(0))
    # counted over every region: three honest faces, then one of 99 998 leaves
    many = hom(FACES)
    many["regions"][3]["tree"] = " ".join(["o"] * (2 * 99_998 - 1))
    with pytest.raises(LimitError, match=r"^w\.regions: more than 100000 leaves$"):
        check_interval(many, HOM, "w")
    many["regions"][3]["tree"] = " ".join(["o"] * (2 * 99_997 - 1))
    assert check_interval(many, HOM, "w").message == (
        "w.regions[3]: the tree is not a certificate of the box: nodes after the tree is complete: 199992"
    )
    # MAX_PATH splits from the root to a leaf, and no more
    c = claim([x], [(0, 1)], x - 2)
    v = check_interval(interval(" ".join(["0"] * 400 + ["o"] * 401)), c, "w")
    assert v.ok and v.message == "401 interval leaves re-checked"
    with pytest.raises(LimitError) as got:
        check_interval(interval(" ".join(["0"] * 401 + ["o"] * 402)), c, "w", work=Work(0))
    assert str(got.value) == "w.regions[0].tree: a leaf deeper than 400 steps"
    with pytest.raises(LimitError, match=r"^w\.regions\[0\]\.tree: a leaf deeper than 400 steps$"):
        check_interval(interval("0 o " * 401 + "o"), c, "w")  # along the upper halves
    # a tree's characters are bounded before it is split into nodes
    v = check_interval(interval("o " + "x" * (1_600_000 - 2)), c, "w")
    assert v.message == NOT_A_TREE + "nodes after the tree is complete: 1"
    with pytest.raises(LimitError) as got:
        check_interval(interval("o " + "x" * (1_600_000 - 1)), c, "w")
    assert str(got.value) == "w.regions[0].tree: more than 1600000 characters"
    with pytest.raises(LimitError, match=r"^w\.regions\[0\]\.tree: more than 1600000 characters$"):
        check_interval(interval(" ".join(["o"] * 800_001)), c, "w")  # before the leaves are counted


@pytest.mark.parametrize(
    "doc, message",
    [
        ({"regions": []}, "no regions"),
        ({}, "no regions"),
        ({"regions": {"tree": "o"}}, "no regions"),
        (
            {"regions": [{"tree": "o"}, {"tree": "o"}]},
            "without a reduction the certificate has one region, the whole box",
        ),
        (
            {"regions": [{"tree": "o", "fixed": [0, 0]}]},
            "without a reduction the certificate has one region, the whole box",
        ),
        ({"regions": ["o"]}, "without a reduction the certificate has one region, the whole box"),
    ],
)
def test_regions_without_a_reduction(doc: dict, message: str) -> None:
    v = check_interval(doc, claim([x], [(0, 1)], x - 2), "w")
    assert v.ok is False and v.message == message


@pytest.mark.parametrize("region", [{"leaves": ["/o"]}, {"tree": ["o"]}, {"tree": None}, {"tree": 0}, {}])
def test_a_region_is_an_object_with_a_tree(region: dict) -> None:
    with pytest.raises(CertificateError) as got:
        check_interval({"regions": [region]}, SPLIT, "w")
    assert str(got.value) == "w.regions[0]: a region is an object with a tree (a string)"
    faces = hom(FACES)  # a face's region too, and past the first
    faces["regions"][2] = region
    with pytest.raises(
        CertificateError, match=r"^w\.regions\[2\]: a region is an object with a tree \(a string\)$"
    ):
        check_interval(faces, HOM, "w")
    faces["regions"][2] = "o"
    with pytest.raises(CertificateError, match=r"^w\.regions\[2\]: a region is an object with a tree"):
        check_interval(faces, HOM, "w")


def test_an_empty_or_unordered_box_proves_nothing() -> None:
    for box in [(1, 0), (sp.pi, 3)]:
        v = check_interval(interval(["/o"]), claim([x], [box], x - 9), "w")
        assert v.ok is False and v.message == "the claim's box is empty or not provably ordered"


def test_a_fixed_coordinate_is_never_split() -> None:
    c = claim([x, y], [(R(1, 2), R(1, 2)), (0, 1)], x + y - 2)
    v = check_interval(interval(["/o"]), c, "w")
    assert v.ok and v.sup_bound == -0.5
    v = check_interval(interval(["a/o", "b/o"]), c, "w")
    assert v.ok is False and v.message == (
        "w.regions[0]: the tree is not a certificate of the box: node '' splits a fixed coordinate"
    )
    v = check_interval(interval("1 o 0 o o"), c, "w")
    assert v.ok is False and v.message == (
        "w.regions[0]: the tree is not a certificate of the box: node 'd' splits a fixed coordinate"
    )
    assert check_interval(interval(["c/o", "d/o"]), c, "w").ok


@pytest.mark.parametrize("key", ["precision_bits", "endpoint_precision_bits"])
def test_precision_fields_are_bounded_integers(key: str) -> None:
    c = claim([x], [(0, 1)], x - 2)
    for ok in (16, 4096):
        assert check_interval(interval(["/o"], **{key: ok}), c, "w").ok
    for bad in (15, 4097, True, 64.0, "64"):
        with pytest.raises(LimitError, match=rf"^w\.{key}: an integer in \[16, 4096\]$"):
            check_interval(interval(["/o"], **{key: bad}), c, "w")


def test_the_precisions_tried_and_the_work_they_cost() -> None:
    """A leaf's reason is tried as balls and as endpoints at the document's precision, the
    endpoint precision and four times it; each try is paid before it runs, one unit per node
    per 128 bits (rounded up). With no bound to reach every try runs: 53, 128 and 512 bits cost
    (1 + 1 + 4) x 2 x the objective's operations."""
    c = claim([x], [(0, 1)], x - 2)
    n = work_size(c.objective)
    assert n == work_size(tree_of(x - 2)) and n >= 1
    need = (1 + 1 + 4) * 2 * n
    w = Work(need)
    assert check_interval(interval(["/o"]), c, "w", work=w).ok and w.left == 0
    with pytest.raises(LimitError, match=r"^w\.regions\[0\]: the certificates need more than"):
        check_interval(interval(["/o"]), c, "w", work=Work(need - 1))
    # precision 200, endpoint 300: 200 (2 units), 300 (3), 1200 (10)
    w = Work(10**6)
    check_interval(interval(["/o"], precision_bits=200, endpoint_precision_bits=300), c, "w", work=w)
    assert 10**6 - w.left == (2 + 3 + 10) * 2 * n
    # endpoint precision below the precision: the precision, then four times it
    w = Work(10**6)
    check_interval(interval(["/o"], precision_bits=256, endpoint_precision_bits=16), c, "w", work=w)
    assert 10**6 - w.left == (2 + 8) * 2 * n


def test_a_bound_to_reach_stops_at_the_first_proof() -> None:
    c = claim([x], [(0, 1)], x - 2)
    w = Work(10**6)
    v = check_interval(interval(["/o"]), c, "w", need=-0.5, work=w)
    assert v.ok and -1.0 <= v.sup_bound <= -0.5 and 10**6 - w.left == work_size(c.objective)
    # a constraint reason settles at once (the cell is outside S)
    c = claim([x], [(0, 1)], x - 2, (x + 1,))
    w = Work(10**6)
    assert check_interval(interval(["/c0"]), c, "w", work=w).sup_bound == -math.inf
    assert 10**6 - w.left == work_size(c.constraints[0])


def test_a_monotone_leaf_costs_the_objective_twice_and_each_gradient() -> None:
    c = claim([x, y], [(0, 1), (0, 1)], x * y - 2)
    w = Work(10**6)
    v = check_interval(interval(["/m"]), c, "w", need=0.0, work=w)
    assert v.ok and v.sup_bound == -1.0
    grads = sum(work_size(g) for _, g in c.gradients())
    # tried as balls first (no monotone argument there), then as endpoints: twice the cost
    assert 10**6 - w.left == 2 * (2 * work_size(c.objective) + grads)


def test_the_work_budget() -> None:
    w = Work(5)
    assert (w.limit, w.left) == (5, 5)
    w.spend(5, "here")
    assert w.left == 0
    with pytest.raises(LimitError, match=r"^here: the certificates need more than 5 units of enclosure work"):
        w.spend(1, "here")
    assert Work().limit == Work().left == 100_000_000


def test_tree_and_work_sizes() -> None:
    assert tree_size(Q1) == 1
    assert tree_size(tree_of(x + 1)) == 3
    assert tree_size(tree_of(x * (x + 1))) == 5
    assert tree_size(tree_of(sp.sin(x) + sp.sin(x))) == 4  # sympy folds it to 2 sin(x)


# --------------------------------------------------------------------------- monotone leaves


def test_a_monotone_reason_settles_at_the_face_where_the_objective_is_largest() -> None:
    """d/dx (x - 2) = 1 >= 0: the largest value is at x = 1; d/dx (-x - 1/2) <= 0: at x = 0."""
    root = [(Q0, Q1)]
    full = [(Fraction(0), Fraction(1))]
    assert settle_leaf(claim([x], [(0, 1)], x - 2), root, full, "m", [53]) == -1.0
    assert settle_leaf(claim([x], [(0, 1)], -x - R(1, 2)), root, full, "m", [53]) == -0.5
    # on the cell [1/2, 1] of [0, 1]
    half = [(Fraction(1, 2), Fraction(1))]
    assert settle_leaf(claim([x], [(0, 1)], -x), root, half, "m", [53]) == -0.5
    assert settle_leaf(claim([x], [(0, 1)], x - 2), root, half, "m", [53]) == -1.0
    # a gradient of both signs moves nothing: not proved
    assert settle_leaf(claim([x], [(-1, 1)], x**2 - 2), [(tree_of(-1), Q1)], full, "m", [53]) is None
    # positive at the largest face: not proved
    assert settle_leaf(claim([x], [(0, 1)], x - R(1, 2)), root, full, "m", [53]) is None
    # a derivative outside the grammar (Abs): no monotone argument
    c = claim([x], [(0, 1)], sp.Abs(x) - 2)
    assert c.gradients() is None
    assert settle_leaf(c, root, full, "m", [53]) is None


def test_a_monotone_reason_never_moves_along_a_gradient_of_both_signs() -> None:
    """x^2/2 - x/4 on [0, 1]: d/dx = x - 1/4 takes both signs, so the largest value is not at a
    face the gradient names; moving to x = 0 (value 0) would 'prove' a claim false at x = 1."""
    root = [(Q0, Q1)]
    full = [(Fraction(0), Fraction(1))]
    assert settle_leaf(claim([x], [(0, 1)], x**2 / 2 - x / 4), root, full, "m", [53]) is None
    # a gradient whose upper end is exactly 0 is non-increasing: the largest value is at x = 0
    assert settle_leaf(claim([x], [(0, 1)], -(x**2)), root, full, "m", [53]) == 0.0
    # a largest value of exactly 0 is <= 0: proved, with the bound 0
    assert settle_leaf(claim([x], [(0, 1)], x - 1), root, full, "m", [53]) == 0.0


def test_a_degree_one_reduction() -> None:
    c = claim([x, y], [(-1, 1), (-1, 1)], -sp.Abs(x) - sp.Abs(y))
    v = check_interval(hom(FACES, degree=1), c, "w")
    assert v.ok and v.sup_bound == 0.0, v.message


def test_a_monotone_reason_with_a_fixed_coordinate_and_a_free_one() -> None:
    """The fixed coordinate (t0 == t1) is not moved; the free one is."""
    c = claim([x, y], [(R(1, 2), R(1, 2)), (0, 1)], x * y - 1)
    root = [(tree_of(R(1, 2)), tree_of(R(1, 2))), (Q0, Q1)]
    tbox = [(Fraction(0), Fraction(0)), (Fraction(0), Fraction(1))]
    assert settle_leaf(c, root, tbox, "m", [53]) == -0.5
    # y unused by the objective: no gradient of it is taken
    c = claim([x, y], [(0, 1), (0, 1)], x - 2)
    full = [(Fraction(0), Fraction(1))] * 2
    assert c.gradients() == [(0, tree_of(sp.Integer(1)))]
    assert settle_leaf(c, [(Q0, Q1)] * 2, full, "m", [53]) == -1.0


def test_settle_leaf_reasons() -> None:
    c = SPLIT
    root = [(Q0, Q1)]
    assert settle_leaf(c, root, [(Fraction(0), Fraction(1, 4))], "o", [53]) == pytest.approx(-0.05)
    assert settle_leaf(c, root, [(Fraction(0), Fraction(1, 2))], "o", [53]) is None
    assert settle_leaf(c, root, [(Fraction(1, 2), Fraction(1))], "c0", [53]) == -math.inf
    assert settle_leaf(c, root, [(Fraction(0), Fraction(1, 4))], "c0", [53]) is None
    # an Undefined enclosure (log of 0) is no proof
    c = claim([x], [(0, 1)], sp.log(x) - 10)
    assert settle_leaf(c, root, [(Fraction(0), Fraction(1))], "o", [53]) is None
    assert settle_leaf(c, root, [(Fraction(1, 2), Fraction(1))], "o", [53]) == pytest.approx(-10.0)


def test_the_precision_is_restored() -> None:
    from flint import ctx

    old = ctx.prec
    settle_leaf(SPLIT, [(Q0, Q1)], [(Fraction(0), Fraction(1))], "o", [300])
    assert ctx.prec == old


def test_ends_at_a_cells_inner_points_are_the_roots_affine_image() -> None:
    """A cell [t0, t1] of the root [lo, hi] is [lo + t0 (hi - lo), lo + t1 (hi - lo)]: the
    leaf 'b' of [2, 6] is [4, 6], where x - 4 >= 0 and x - 6 <= 0."""
    c = claim([x], [(2, 6)], 4 - x)
    c = claim([x], [(2, 6)], 4 - x, ((R(9, 2) - x) ** 3,))
    v = check_interval(interval(["a/c0", "b/o"]), c, "w")
    assert v.ok and v.sup_bound == 0.0
    assert check_interval(interval(["b/o", "a/O"]), c, "w").ok is False
    assert check_interval(interval(["b/c0", "a/c0"]), c, "w").ok is False
    c = claim([x], [(2, 6)], x - 6)
    v = check_interval(interval(["a/o", "b/o"]), c, "w")
    assert v.ok and v.sup_bound == 0.0
    v = check_interval(interval(["a/o", "ba/o", "bb/o"]), claim([x], [(2, 6)], x - 7), "w")
    assert v.ok and v.sup_bound == -1.0


# --------------------------------------------------------------------------- reductions


HOM = claim([x, y], [(-1, 1), (-1, 1)], -(x**2) - y**2)
FACES = [[0, 0], [0, 1], [1, 0], [1, 1]]


def hom(faces: list, **red: Any) -> dict[str, Any]:
    r = {"type": "homogeneous", "variables": ["x", "y"], "degree": 2, "constraint_degrees": [], **red}
    return {"regions": [{"fixed": f, "tree": "o"} for f in faces], "reduction": r}


def test_an_honest_homogeneous_reduction() -> None:
    """-(x^2 + y^2) <= 0 by its four faces: each face's bound <= -1, and the bound is 0 (f = 0
    at the origin)."""
    v = check_interval(hom(FACES), HOM, "w")
    assert v.ok and v.message == "4 interval leaves re-checked on 4 faces of a homogeneous reduction"
    assert v.sup_bound == 0.0


def test_faces_where_the_box_ends_at_zero_are_not_needed() -> None:
    c = claim([x, y], [(0, 1), (-1, 0)], -(x**2) - y**2)
    v = check_interval(hom([[0, 1], [1, 0]]), c, "w")
    assert v.ok and v.sup_bound == 0.0
    v = check_interval(hom([[0, 1], [1, 0], [0, 0]]), c, "w")
    assert v.ok is False and v.message == "region 2 is not a face the reduction needs"
    v = check_interval(hom([[0, 1], [1, 0], [1, 1]]), c, "w")
    assert v.ok is False and v.message == "region 2 is not a face the reduction needs"


@pytest.mark.parametrize(
    "faces, red, message",
    [
        (FACES[:3], {}, "faces [(1, 1)] of the reduction are missing"),
        (FACES[1:], {}, "faces [(0, 0)] of the reduction are missing"),
        ([[0, 0], [0, 0], [1, 0], [1, 1]], {}, "faces [(0, 1)] of the reduction are missing"),
        ([*FACES, [2, 0]], {}, "region 4 is not a face the reduction needs"),
        ([[0, 0, 1], *FACES], {}, "region 0 is not a face the reduction needs"),
        ([[0], *FACES], {}, "region 0 is not a face the reduction needs"),
        ([[0.0, 0], *FACES], {}, "region 0 is not a face the reduction needs"),
        ([(0, 0), *FACES], {}, "region 0 is not a face the reduction needs"),
        (FACES, {"type": "linear"}, "unknown reduction"),
        (FACES, {"variables": ["x", "w"]}, "the reduction names unknown variables or bad degrees"),
        (FACES, {"variables": []}, "the reduction names unknown variables or bad degrees"),
        (FACES, {"variables": "xy"}, "the reduction names unknown variables or bad degrees"),
        (FACES, {"degree": 0}, "the reduction names unknown variables or bad degrees"),
        (FACES, {"degree": 9}, "the reduction names unknown variables or bad degrees"),
        (FACES, {"degree": 2.0}, "the reduction names unknown variables or bad degrees"),
        (FACES, {"constraint_degrees": [0]}, "the reduction names unknown variables or bad degrees"),
        (FACES, {"constraint_degrees": None}, "the reduction names unknown variables or bad degrees"),
        (
            FACES,
            {"degree": 3},
            "homogeneous reduction does not hold: an expression is not "
            "structurally homogeneous of degree 3 in ['x', 'y']",
        ),
        (
            FACES,
            {"variables": ["x"]},
            "homogeneous reduction does not hold: an expression is not "
            "structurally homogeneous of degree 2 in ['x']",
        ),
    ],
)
def test_a_wrong_reduction_is_refused(faces: list, red: dict, message: str) -> None:
    v = check_interval(hom(faces, **red), HOM, "w")
    assert v.ok is False and v.message == message


def test_reduction_degree_bounds_and_constraint_degrees() -> None:
    c = claim([x, y], [(-1, 1), (-1, 1)], -(x**8) - y**8, (x**2 - y**2 - 4,))
    red = {"degree": 8}
    assert not check_interval(hom(FACES, **red), c, "w").ok  # one constraint degree per constraint
    c = claim([x, y], [(-1, 1), (-1, 1)], -(x**8) - y**8, (x * y * y * y * y * y * y * y - 4 * x**8,))
    v = check_interval(hom(FACES, degree=8, constraint_degrees=[8]), c, "w")
    assert v.ok, v.message
    c = claim([x, y], [(-1, 1), (-1, 1)], -x - y + (x**2 + y**2) ** 0 * 0, (-x,))
    assert (
        check_interval(hom(FACES, degree=1, constraint_degrees=[1]), c, "w").ok is False
    )  # -x - y > 0 somewhere
    c = claim([x, y], [(-1, 1), (-1, 1)], -(x**2) - y**2, (sp.Integer(-1),))
    assert check_interval(hom(FACES, constraint_degrees=[0]), c, "w").ok
    assert check_interval(hom(FACES, constraint_degrees=[9]), c, "w").message == (
        "the reduction names unknown variables or bad degrees"
    )


def test_a_group_box_must_hold_zero() -> None:
    c = claim([x, y], [(R(1, 2), 1), (-1, 1)], -(x**2) - y**2)
    v = check_interval(hom(FACES), c, "w")
    assert v.ok is False and v.message == "the box of x does not contain 0"
    c = claim([x, y], [(-1, 1), (-1, -R(1, 2))], -(x**2) - y**2)
    assert check_interval(hom(FACES), c, "w").message == "the box of y does not contain 0"


def test_a_face_region_is_a_tree_on_the_face() -> None:
    """A face region's fixed coordinate cannot be split; its other coordinates can."""
    d = hom(FACES)
    d["regions"][0]["tree"] = "0 o o"
    v = check_interval(d, HOM, "w")
    assert v.ok is False and v.message == (
        "w.regions[0]: the tree is not a certificate of the box: node '' splits a fixed coordinate"
    )
    d["regions"][0]["tree"] = "1 0 o o o"  # below a split of y
    v = check_interval(d, HOM, "w")
    assert v.ok is False and v.message == (
        "w.regions[0]: the tree is not a certificate of the box: node 'c' splits a fixed coordinate"
    )
    d["regions"][0]["tree"] = "1 o 0 o o"
    assert check_interval(d, HOM, "w").message == (
        "w.regions[0]: the tree is not a certificate of the box: node 'd' splits a fixed coordinate"
    )
    d["regions"][1]["tree"] = "0 o o"  # the face x = 1: x fixed there too
    d["regions"][0]["tree"] = "o"
    assert check_interval(d, HOM, "w").message == (
        "w.regions[1]: the tree is not a certificate of the box: node '' splits a fixed coordinate"
    )
    d["regions"][1]["tree"] = "o"
    d["regions"][0]["tree"] = leaf_tree(["c/o", "d/o"])
    v = check_interval(d, HOM, "w")
    assert v.ok and v.message == "5 interval leaves re-checked on 4 faces of a homogeneous reduction"


# --------------------------------------------------------------------------- counterexamples


#: x - 1/2 <= 0 on {x in [0, 1] : x^2 - 1 <= 0} is false: x = 3/4 gives 1/4 > 0
CE = claim([x], [(0, 1)], x - R(1, 2), (x**2 - 1,))


def test_an_honest_counterexample_proves_its_exact_value() -> None:
    v = check_counterexample({"point": {"x": "3/4"}}, CE, "w")
    assert v.ok and v.message == "violated: objective = 1/4 > 0 at the point"
    assert v.lhs is not None and [Fraction(str(b.mid())) for b in v.lhs] == [Fraction(1, 4)] * 2
    assert all(b.rad() == 0 for b in v.lhs)
    assert v.sup_bound is None
    full = {
        "point": {"x": "3/4"},
        "point_float": {"x": 0.75},
        "constraints_at_point": [{"index": 0, "constraint": "x**2 - 1 <= 0", "value": "-7/16"}],
        "inequality": "x - 1/2 <= 0",
        "lhs": "1/4",
        "rhs": "0",
    }
    assert check_counterexample(full, CE, "w").ok
    # the box's ends are in the box
    assert check_counterexample({"point": {"x": "1"}}, CE, "w").ok


def test_a_counterexample_with_an_irrational_value_is_enclosed() -> None:
    c = claim([x], [(0, 1)], x - sp.pi / 8)
    v = check_counterexample({"point": {"x": "1/2"}}, c, "w")
    assert v.ok and v.message == "violated: objective = [0.1073009183012758452 +/- 2.77e-20] > 0 at the point"
    lo, hi = v.lhs
    assert lo < hi  # the enclosure's two ends, not one of them twice
    assert float(lo) <= 0.10730091830127584 <= float(hi) and float(hi) - float(lo) < 1e-15
    assert check_counterexample({"point": {"x": "1/2"}, "lhs": "nonsense"}, c, "w").ok  # no exact value
    v = check_counterexample({"point": {"x": "3/8"}}, c, "w")
    assert v.ok is False and v.message == "the objective is not certainly > 0 at the point"


@pytest.mark.parametrize(
    "doc, message",
    [
        ({"point": {"x": "1/4"}}, "the objective is not certainly > 0 at the point"),
        ({"point": {"x": "1/2"}}, "the objective is not certainly > 0 at the point"),
        ({"point": {"x": "2"}}, "the point's x is not certainly in the box"),
        ({"point": {"x": "-1/9"}}, "the point's x is not certainly in the box"),
        ({"point": {"x": "3/4"}, "point_float": {"x": 0.7}}, "point_float is not the point"),
        ({"point": {"x": "3/4"}, "point_float": {}}, "point_float is not the point"),
        ({"point": {"x": "3/4"}, "point_float": [0.75]}, "point_float is not the point"),
        (
            {"point": {"x": "3/4"}, "constraints_at_point": [{}, {}]},
            "constraints_at_point does not list the claim's constraints",
        ),
        (
            {"point": {"x": "3/4"}, "constraints_at_point": {"index": 0}},
            "constraints_at_point does not list the claim's constraints",
        ),
        (
            {
                "point": {"x": "3/4"},
                "constraints_at_point": [{"index": 1, "constraint": "x**2 - 1 <= 0", "value": "-7/16"}],
            },
            "constraints_at_point[0] is not constraint 0 and its value at the point",
        ),
        (
            {
                "point": {"x": "3/4"},
                "constraints_at_point": [{"index": 0, "constraint": "x**2 - 2 <= 0", "value": "-7/16"}],
            },
            "constraints_at_point[0] is not constraint 0 and its value at the point",
        ),
        (
            {
                "point": {"x": "3/4"},
                "constraints_at_point": [{"index": 0, "constraint": "x**2 - 1 <= 0", "value": "-1/2"}],
            },
            "constraints_at_point[0] is not constraint 0 and its value at the point",
        ),
        (
            {"point": {"x": "3/4"}, "constraints_at_point": ["x**2 - 1 <= 0"]},
            "constraints_at_point[0] is not constraint 0 and its value at the point",
        ),
        (
            {"point": {"x": "3/4"}, "inequality": "x - 1 <= 0"},
            "the counterexample's inequality, lhs or rhs is not the claim's and its value",
        ),
        (
            {"point": {"x": "3/4"}, "rhs": "1"},
            "the counterexample's inequality, lhs or rhs is not the claim's and its value",
        ),
        (
            {"point": {"x": "3/4"}, "lhs": "1/3"},
            "the counterexample's inequality, lhs or rhs is not the claim's and its value",
        ),
    ],
)
def test_a_wrong_counterexample_is_refused(doc: dict, message: str) -> None:
    v = check_counterexample(doc, CE, "w")
    assert v.ok is False and v.message == message and v.lhs is None


def test_constraint_values_entries_need_no_exact_value_or_text() -> None:
    assert check_counterexample(
        {
            "point": {"x": "3/4"},
            "constraints_at_point": [{"index": 0, "constraint": "x**2 - 1 <= 0", "value": "-7/16"}],
        },
        CE,
        "w",
    ).ok
    c = claim([x], [(0, 1)], x - R(1, 2), (x - sp.pi,))  # no exact value of the constraint
    assert check_counterexample(
        {"point": {"x": "3/4"}, "constraints_at_point": [{"index": 0, "constraint": "x - pi <= 0"}]}, c, "w"
    ).ok
    assert not check_counterexample(
        {"point": {"x": "3/4"}, "constraints_at_point": [{"index": 0, "constraint": "x - pi < 0"}]}, c, "w"
    ).ok


def test_a_point_violating_a_constraint_is_no_counterexample() -> None:
    c = claim([x], [(0, 1)], x - R(1, 2), (x - R(9, 10),))
    v = check_counterexample({"point": {"x": "19/20"}}, c, "w")
    assert v.ok is False and v.message == "constraint 0 is not certainly <= 0 at the point"
    c = claim([x], [(0, 1)], x - R(1, 2), (x - R(9, 10), x - R(3, 4)))
    v = check_counterexample({"point": {"x": "4/5"}}, c, "w")
    assert v.ok is False and v.message == "constraint 1 is not certainly <= 0 at the point"
    assert check_counterexample({"point": {"x": "3/4"}}, c, "w").ok  # = 0 is <= 0


def test_a_point_names_every_variable_once() -> None:
    c = claim([x, y], [(0, 1), (0, 1)], x + y - R(1, 2))
    assert check_counterexample({"point": {"y": "1/2", "x": "1/2"}}, c, "w").ok
    for pt in ({"x": "1/2"}, {"x": "1/2", "y": "0", "z": "0"}, ["1/2", "1/2"], None):
        with pytest.raises(CertificateError, match=r"^w\.point: gives every variable \['x', 'y'\] exactly$"):
            check_counterexample({"point": pt}, c, "w")
    with pytest.raises(LimitError, match=r"^w\.point\.x: "):
        check_counterexample({"point": {"x": "0.5", "y": "0"}}, c, "w")


def test_a_box_with_irrational_ends() -> None:
    c = claim([x], [(0, sp.pi)], x - 1)
    assert check_counterexample({"point": {"x": "3"}}, c, "w").ok
    assert check_counterexample({"point": {"x": "22/7"}}, c, "w").message == (
        "the point's x is not certainly in the box"
    )
    c = claim([x], [(-sp.pi, 0)], -x - 1)
    assert check_counterexample({"point": {"x": "-3"}}, c, "w").ok
    assert not check_counterexample({"point": {"x": "-22/7"}}, c, "w").ok


def test_an_overflowing_point_float_is_refused() -> None:
    c = claim([x], [(0, 2**2000)], x - 1)
    big = str(2**1500)
    assert check_counterexample({"point": {"x": big}}, c, "w").ok
    assert not check_counterexample({"point": {"x": big}, "point_float": {"x": 1e308}}, c, "w").ok
    # a coordinate no float holds is shown as null
    assert check_counterexample({"point": {"x": big}, "point_float": {"x": None}}, c, "w").ok


# --------------------------------------------------------------------------- wrong proofs a mutant accepts


def test_a_constraint_that_is_zero_on_the_cell_does_not_put_it_outside_s() -> None:
    """max(0, x - 1/2) <= 0 holds on [0, 1/2]: on the root cell the constraint's enclosure is
    [0, 1/2] >= 0, not > 0, so '/c0' must not re-check (else any objective, 5 here, is 'certified')."""
    c = claim([x], [(0, 1)], sp.Integer(5) + x, (sp.Max(0, x - R(1, 2)),))
    v = check_interval(interval(["/c0"]), c, "w")
    assert v.ok is False and v.message == "w.regions[0]: leaf '' (c0) does not re-check"
    # the constraint 0 <= 0 holds everywhere: its (exact) enclosure 0 is >= 0, and S is the whole box
    c = claim([x], [(0, 1)], sp.Integer(5) + x, (sp.Integer(0),))
    v = check_interval(interval(["/c0"]), c, "w")
    assert v.ok is False and v.message == "w.regions[0]: leaf '' (c0) does not re-check"


def test_an_upper_then_lower_step_is_the_cells_second_quarter() -> None:
    """'ba' of [2, 6] is [4, 5]: -x <= -4 there (not the point 5, where -x = -5)."""
    c = claim([x], [(2, 6)], -x, ((R(9, 2) - x) ** 3,))
    v = check_interval(interval(["a/c0", "ba/o", "bb/o"]), c, "w")
    assert v.ok and v.sup_bound == -4.0
    assert leaf_tree(["a/c0", "ba/o", "bb/o"]) == "0 c0 0 o o"
    # the root's subtrees swapped: the upper half [4, 6] is claimed outside S, and it is not
    v = check_interval(interval("0 0 o o c0"), c, "w")
    assert v.ok is False and v.message == "w.regions[0]: leaf 'b' (c0) does not re-check"


def test_a_cells_upper_end_scales_with_the_roots_width() -> None:
    """'a' of [2, 6] is [2, 4], where x - 3 reaches 1: not re-checked ('b' is outside S)."""
    c = claim([x], [(2, 6)], x - 3, ((x - R(7, 2)) ** 3,))
    v = check_interval(interval(["a/o", "b/c0"]), c, "w")
    assert v.ok is False and v.message == "w.regions[0]: leaf 'a' (o) does not re-check"


def test_an_undefined_ball_leaves_the_endpoints_to_try() -> None:
    """sqrt(x) on [0, 1/3]: the ball of the cell dips below 0 (sqrt is undefined there), the
    endpoint interval does not."""
    b = settle_leaf(
        claim([x], [(0, 1)], sp.sqrt(x) - 2), [(Q0, Q1)], [(Fraction(0), Fraction(1, 3))], "o", [53]
    )
    assert b is not None and -2 < b < -1.42


def test_a_face_at_a_boxs_upper_end_is_that_face() -> None:
    """x y - x^2 - y^2 <= 0 (degree 2): on the full box its enclosure reaches 1, on each face 0."""
    c = claim([x, y], [(-1, 1), (-1, 1)], x * y - x**2 - y**2)
    v = check_interval(hom(FACES), c, "w")
    assert v.ok and v.sup_bound == 0.0, v.message
    d = hom(FACES)
    d["regions"][1]["tree"] = "1 o o"  # face x = 1: y is free, split it
    assert check_interval(d, c, "w").ok


def test_two_bracketed_steps_in_one_path() -> None:
    vs = sp.symbols("v0:14", real=True)
    c = claim(list(vs), [(0, 1)] * 14, vs[13] - 2)
    v = check_interval(interval(["[13.0][13.0]/o", "[13.0][13.1]/o", "[13.1]/o"]), c, "w")
    assert v.ok and v.message == "3 interval leaves re-checked"
    v = check_interval(interval("13 13 o x o"), c, "w")
    assert v.message == NOT_A_TREE + "leaf '[13.0][13.1]' has an unknown reason 'x'"
    v = check_interval(interval("13 o 13 o 12 o ?"), c, "w")
    assert v.message == NOT_A_TREE + "leaf '[13.1][13.1]z' is a cell the search left open"


def test_a_reason_is_one_node_and_shown_to_12_characters() -> None:
    v = check_interval(interval("0 0 o/x c0 c0"), SPLIT, "w")
    assert v.ok is False and v.message == NOT_A_TREE + "leaf 'aa' has an unknown reason 'o/x'"
    v = check_interval(interval("0 0 " + "x" * 20 + " c0 c0"), SPLIT, "w")
    assert v.message == NOT_A_TREE + "leaf 'aa' has an unknown reason '" + "x" * 12 + "'"
    v = check_interval(interval("0 0 c0" + "0" * 20 + " c0 c0"), SPLIT, "w")
    assert v.message == NOT_A_TREE + "leaf 'aa' has an unknown reason 'c00000000000'"


def test_an_upper_case_constraint_reason_costs_the_constraint() -> None:
    c = claim([x], [(0, 1)], x - 2, (x**2 + 1,))
    assert work_size(c.constraints[0]) != work_size(c.objective)
    for leaf in ("/c0", "/C0"):
        w = Work(10**6)
        assert check_interval(interval([leaf]), c, "w", work=w).sup_bound == -math.inf
        assert 10**6 - w.left == work_size(c.constraints[0])


def test_the_work_limits_message() -> None:
    with pytest.raises(LimitError) as got:
        Work(1).spend(2, "w")
    assert str(got.value) == (
        "w: the certificates need more than 1 units of enclosure work (leaves x operations of the "
        "compiled expressions x precision / 128 bits, every retry counted)"
    )


def test_tightened_box_goes_on_past_a_constraint_it_cannot_use() -> None:
    for first in (x * y - R(1, 4), z - R(1, 4), x - sp.pi / 4, x**2 - R(1, 4), sp.Integer(-1)):
        c = claim([x, y], [(0, 1), (-1, 1)], x, (first, x - R(1, 4)))
        assert tightened_box(c.names, c.box, c.constraints)[0] == (Q0, tree_of(R(1, 4))), first


def test_rational_ends_are_compared_exactly() -> None:
    """A point at a box end of 1/3 (no binary ball holds it exactly) is in the box; so is 2 in a
    box ending at a document's Add(1, 1)."""
    c = claim([x], [(0, R(1, 3))], x + 1)
    assert check_counterexample({"point": {"x": "1/3"}}, c, "w").ok
    j = dict(c.json, box=[["Integer(0)", "Add(Integer(1), Integer(1))"]])
    stated = Claim.stated(
        j,
        SimpleNamespace(
            name="p", description="d", variables=(x,), box=((0, 2),), objective=x + 1, constraints=()
        ),
    )
    assert check_counterexample({"point": {"x": "2"}}, stated, "w").ok


def test_a_statement_without_its_readable_texts() -> None:
    """A document's own statement may carry no 'readable' part: nothing is compared with it."""
    c = claim([x], [(0, 1)], x - R(1, 2), (x**2 - 1,))
    j = {k: v for k, v in c.json.items() if k != "readable"}
    stated = Claim.stated(j, c.problem)
    doc = {"point": {"x": "3/4"}, "constraints_at_point": [{"index": 0, "value": "-7/16"}]}
    assert check_counterexample(doc, stated, "w").ok
    j = dict(c.json, readable={"constraints": []})
    assert check_counterexample(doc, Claim.stated(j, c.problem), "w").ok


def test_duplicate_variables_are_named_in_the_problem() -> None:
    c = claim([x, x], [(0, 1), (0, 1)], x - 2)
    with pytest.raises(CertificateError, match=r"^w\.problem\.variables: 'x' is listed twice$"):
        check_counterexample({"point": {"x": "0"}}, c, "w")
    with pytest.raises(CertificateError, match=r"^w\.problem\.variables: 'x' is listed twice$"):
        check_interval(interval(["/o"]), c, "w")


def test_a_cells_end_is_its_precisions_ball_and_the_same_ball_again() -> None:
    """_Cells.point: lo + t (hi - lo) at the current precision, remembered per precision (a ball
    kept from 53 bits is not a 256-bit one), the root's own ends at t = 0 and 1."""
    from flint import arb, ctx

    cells = certs._Cells([(tree_of(sp.Integer(0)), tree_of(sp.pi))])
    t = Fraction(1, 3)
    old = ctx.prec
    try:
        ctx.prec = 53
        a53 = cells.point(0, t)
        assert a53.overlaps(arb.pi() / 3) and cells.point(0, t) is a53
        ctx.prec = 256
        a256 = cells.point(0, t)
        assert a256.rad() < a53.rad() / 2**100 and a256.overlaps(arb.pi() / 3)
        assert (
            cells.point(0, Fraction(0)) is cells.ends()[0][0]
            and cells.point(0, Fraction(1)) is cells.ends()[0][1]
        )
        env = cells.env(["x"], [(Fraction(1, 3), Fraction(2, 3))], "ball")
        assert env["x"].contains(cells.point(0, t)) and env["x"].contains(cells.point(0, Fraction(2, 3)))
        lo, hi = cells.env(["x"], [(Fraction(1, 3), Fraction(2, 3))], "ep")["x"]
        assert lo == cells.point(0, t).lower() and hi == cells.point(0, Fraction(2, 3)).upper()
    finally:
        ctx.prec = old


def test_cells_below_a_step_past_the_thirteenth_coordinate() -> None:
    """Below a split of coordinate 13, splits of coordinates 1 and 0 (named "[13.0]c", "[13.0]d",
    "[13.0]ab"): "ab" is two steps (a cell of a quarter), and named so."""
    vs = sp.symbols("v0:14", real=True)
    c = claim(list(vs), [(0, 1)] * 14, vs[13] - 3)
    assert check_interval(interval(["[13.0]c/o", "[13.0]d/o", "[13.1]/o"]), c, "w").ok
    # S = {v0 <= 1/8}: "ab" (v0 in [1/4, 1/2]) is outside it; read as one step, [0, 1/2], it is not
    c = claim(list(vs), [(0, 1)] * 14, vs[0] - R(3, 10) - 2 * vs[13], (vs[0] ** 2 - R(1, 64),))
    leaves = ["[13.0]aa/o", "[13.0]ab/c0", "[13.0]b/c0", "[13.1]/o"]
    v = check_interval(interval(leaves), c, "w")
    assert v.ok, v.message
    v = check_interval(interval(["[13.0]aa/o", "[13.0]ab/o", "[13.0]b/c0", "[13.1]/o"]), c, "w")
    assert v.ok is False and v.message == "w.regions[0]: leaf '[13.0]ab' (o) does not re-check"
