"""The engine's encoder of a region's bisection tree (:func:`interval.tree_text`, the format the
kernel reads: nodes in preorder, the lower half first, a split as its coordinate, a leaf as its
reason, "?" an open cell, one space between nodes).

Property: for every complete bisection tree (up to 15 coordinates, so steps past the letters,
"[13.0]", appear) the encoder, given the leaves in any order, writes what an independent
preorder writer writes; a certificate of the engine re-checks in the kernel, its tree's leaves
are the search's; a sampled decision's tree marks exactly its open cells "?".
"""

from __future__ import annotations

import json
import random

import pytest
import sympy as sp
from certify_cases import CASES, terminal_decrease
from hypothesis import given, settings
from hypothesis import strategies as st

from rnmpc_verify.certify.evidence import VERIFIED, recheck_document
from rnmpc_verify.certify.interval import (
    OPEN,
    _letters_tree_text,
    _steps_tree_text,
    interval_decide,
    tree_text,
)
from rnmpc_verify.certify.problem import CERTIFIED, UNDECIDED, ForallProblem
from rnmpc_verify.kernel.certs import check_interval
from rnmpc_verify.kernel.claims import Claim
from rnmpc_verify.testing.trees import leaves_of, step_text

#: a leaf (its reason) or a split (coordinate, lower subtree, upper subtree)
Tree = str | tuple[int, "Tree", "Tree"]

REASONS = ["o", "O", "m", "c0", "c1", "C0", "c12", OPEN]


def _leaves(t: Tree, path: str = "") -> list[tuple[str, str]]:
    """(path, reason) of every leaf, written as the engine names cells."""
    if isinstance(t, str):
        return [(path, t)]
    d, lo, hi = t
    return _leaves(lo, path + step_text(d, 0)) + _leaves(hi, path + step_text(d, 1))


def _preorder(t: Tree) -> str:
    """The independent writer: the node, then its lower half, then its upper half."""
    if isinstance(t, str):
        return t
    d, lo, hi = t
    return f"{d} {_preorder(lo)} {_preorder(hi)}"


def _decode(text: str) -> list[tuple[str, str]]:
    """(path, reason) of a tree text's leaves in preorder, by the independent reader."""
    return [(p, why) for p, _, why in (leaf.rpartition("/") for leaf in leaves_of(text))]


TREES: st.SearchStrategy[Tree] = st.recursive(
    st.sampled_from(REASONS),
    lambda kids: st.tuples(st.integers(0, 14), kids, kids),
    max_leaves=40,
)


@settings(max_examples=300, deadline=None)
@given(tree=TREES, seed=st.integers(0, 2**32 - 1))
def test_tree_text_is_the_preorder_of_the_leaves_in_any_order(tree: Tree, seed: int) -> None:
    leaves = _leaves(tree)
    random.Random(seed).shuffle(leaves)
    settled = [f"{p}/{why}" for p, why in leaves if why != OPEN]
    open_paths = [p for p, why in leaves if why == OPEN]
    text = tree_text(settled, open_paths)
    assert text == _preorder(tree)
    # and back: the leaves in preorder, a leaf or an open cell for each, (t + 1) / 2 of t nodes
    assert sorted(_decode(text)) == sorted(leaves)
    assert len(leaves) == (text.count(" ") + 2) // 2
    assert text.count(OPEN) == len(open_paths)


LETTER_TREES: st.SearchStrategy[Tree] = st.recursive(
    st.sampled_from(REASONS),
    lambda kids: st.tuples(st.integers(0, 12), kids, kids),
    max_leaves=200,
)


@settings(max_examples=200, deadline=None)
@given(tree=LETTER_TREES, seed=st.integers(0, 2**32 - 1))
def test_the_letters_fast_path_writes_what_the_steps_writer_writes(tree: Tree, seed: int) -> None:
    """Coordinates 0-12 only (paths of letters): the string-sorting writer and the one that
    parses each step give the independent preorder, from the leaves in any order."""
    leaves = _leaves(tree)
    random.Random(seed).shuffle(leaves)
    want = _preorder(tree)
    assert _letters_tree_text(list(leaves)) == want
    assert _steps_tree_text(list(leaves)) == want
    assert tree_text([f"{p}/{w}" for p, w in leaves if w != OPEN], [p for p, w in leaves if w == OPEN]) == want


def test_tree_text_by_hand() -> None:
    assert tree_text(["/o"]) == "o"
    assert tree_text([], [""]) == "?"
    assert tree_text(["b/c0", "a/o"]) == "0 o c0"
    # the lower half first, whatever the order given; coordinates past 12 in brackets
    assert tree_text(["ad/m", "b/o", "ac/O"]) == "0 1 O m o"
    assert tree_text(["[13.1]/o", "[13.0]b/c1", "[13.0]a/O"]) == "13 0 O c1 o"
    assert tree_text(["a[14.1]/o", "b/o"], ["a[14.0]"]) == "0 14 ? o o"
    # 15 coordinates split in turn, each lower half a leaf: each split's index once, no zeros
    chain = [f"{_upper(d)}{step_text(d, 0)}/o" for d in range(15)] + [f"{_upper(15)}/m"]
    assert tree_text(chain) == " ".join(f"{d} o" for d in range(15)) + " m"


def _upper(n: int) -> str:
    """The path of the upper halves of coordinates 0 .. n - 1, in turn."""
    return "".join(step_text(d, 1) for d in range(n))


# --------------------------------------------------------------------------- the engine's trees


def _wide_problem() -> ForallProblem:
    """15 variables, the first 13 each fixed at -1, 0 or 1 (a degenerate box: never split), so
    the search splits coordinates 13 and 14 alone, past the letters:
    4 x13 (1 - x13) + 4 x14 (1 - x14) - 21/10 + (x0 + ... + x12) / 100 <= 0 on [0, 1]^2 (its
    maximum -11/100, at x13 = x14 = 1/2; the root's enclosure is above 0)."""
    xs = sp.symbols("x0:15", real=True)
    f = 4 * xs[13] * (1 - xs[13]) + 4 * xs[14] * (1 - xs[14]) - sp.Rational(21, 10) + sum(xs[:13]) / 100
    box = tuple((sp.Integer(k % 3 - 1),) * 2 for k in range(13)) + ((sp.Integer(0), sp.Integer(1)),) * 2
    return ForallProblem(name="wide", variables=xs, box=box, objective=f, description="15 coordinates")


@pytest.mark.parametrize(
    "problem",
    [
        CASES["disc_constraint_true"].problem,
        CASES["disc_tight"].problem,
        terminal_decrease(),
        _wide_problem(),
    ],
    ids=["disc_constraint_true", "disc_tight", "terminal_decrease", "wide"],
)
def test_a_certificate_round_trips_through_the_kernel(problem: ForallProblem) -> None:
    d = interval_decide(problem, budget_s=10.0)
    assert d.status == CERTIFIED, d.notes
    ev = json.loads(json.dumps(d.evidence))
    v = check_interval(ev, Claim.of(problem), "doc")
    assert v.ok, v.message
    assert recheck_document(ev).status == VERIFIED
    for reg, leaves, open_ in zip(ev["regions"], d.tree.leaves, d.tree.open, strict=True):
        assert open_ == () and OPEN not in reg["tree"].split(" ")
        # the document's tree is the search's leaves, each once, and nothing else
        assert sorted(f"{p}/{why}" for p, why in _decode(reg["tree"])) == sorted(leaves)
        assert tree_text(list(reversed(leaves))) == reg["tree"]
        assert len(leaves) == (len(reg["tree"].split(" ")) + 1) // 2
    if problem.name == "wide":
        nodes = {t for reg in ev["regions"] for t in reg["tree"].split(" ")}
        assert {"13", "14"} <= nodes, nodes


def test_a_sampled_tree_marks_its_open_cells_and_is_no_certificate() -> None:
    problem = CASES["curve_zero"].problem
    d = interval_decide(problem, budget_s=60.0, max_boxes=300)
    assert d.status == UNDECIDED
    ev = json.loads(json.dumps(d.evidence))
    assert ev["kind"] == "sampled"
    total_open = 0
    for reg, leaves, open_ in zip(ev["regions"], d.tree.leaves, d.tree.open, strict=True):
        decoded = _decode(reg["tree"])
        assert sorted(p for p, why in decoded if why == OPEN) == sorted(open_)
        assert sorted(f"{p}/{why}" for p, why in decoded if why != OPEN) == sorted(leaves)
        tokens = reg["tree"].split(" ")
        assert tokens.count(OPEN) == len(open_)
        assert len(leaves) + len(open_) == (len(tokens) + 1) // 2
        total_open += len(open_)
    assert total_open == ev["undecided_count"] > 0
    # the kernel reads the tree and refuses it as a proof at its first open cell
    v = check_interval(ev, Claim.of(problem), "doc")
    assert not v.ok and "is a cell the search left open" in v.message, v.message
