"""Each kernel limit is a cost bound, refused before the expensive work (issue 24).

Property: an honest check document pushed past any one limit (the enclosure work its interval
certificates state, an SOS certificate's Gram work, an expression's exact size or exponent,
the nesting depth, the leaves of one certificate, the characters of one region's tree, a leaf's
depth) is refused with exit 2 and a
message naming the limit, within a 10 s hang guard (a generous guard: the refusals come from
reading the document, before any claim is rebuilt or any proof is checked).
"""

from __future__ import annotations

import copy
import json
from pathlib import Path
from typing import Any

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from kernel_docs import recheck_main
from test_hostile_documents import _leaf_entries, hang_guard

from rnmpc_verify.kernel import certs, sos_check
from rnmpc_verify.kernel.expr import MAX_EXPONENT

X = "Symbol('e_x', real=True)"


def _work(doc: dict, over: float) -> str:
    """Leaves at 4 096 bits until the stated work passes MAX_WORK by the factor ``over``."""
    from rnmpc_verify.kernel.expr import parse

    entries = _leaf_entries(doc)
    p = entries[0]["evidence"]["problem"]
    nodes = sum(certs.work_size(parse(t)) for t in [p["objective"], *p["constraints"]])
    per = nodes * -(-4096 // certs.WORK_PRECISION)
    need = int(certs.MAX_WORK * over / per) + 1
    for e in entries:
        ev = e["evidence"]
        ev["precision_bits"] = 4096
        m = min(need, certs.MAX_LEAVES)
        ev["regions"][0]["tree"] = _balanced(_root(ev), m)
        need -= m
        if need <= 0:
            break
    return "units of enclosure work"


def _gram(doc: dict, over: float) -> str:
    """An SOS certificate whose Gram bases' sizes pass MAX_GRAM_WORK by ``over``."""
    e = _leaf_entries(doc)[0]
    n = int((sos_check.MAX_GRAM_WORK * over) ** (1 / 3)) + 1
    e["method"] = "sos"
    e["evidence"] = {
        "kind": "certificate",
        "method": "sos",
        "problem": e["evidence"]["problem"],
        "half_degree": 2,
        "sigma0": {"basis": [[0]] * n, "gram": [["0"] * n] * n},
        "multipliers": [],
    }
    return "Gram matrices"


def _expression(doc: dict, over: float) -> str:
    """An embedded objective whose exponent passes MAX_EXPONENT, or whose exact value may pass
    MAX_VALUE_BITS (both read off the tree before anything is computed)."""
    p = _leaf_entries(doc)[0]["evidence"]["problem"]
    if over < 2:
        p["objective"] = f"Pow({X}, Mul(Integer({MAX_EXPONENT}), Integer({int(over * 1000)})))"
        return "exponent"
    p["objective"] = "Mul(" + ", ".join([f"Pow(Integer({2**2000 + 1}), Integer(64))"] * int(over * 8)) + ")"
    return "bits"


def _depth(doc: dict, over: float) -> str:
    deep: list = []
    for _ in range(int(64 * over)):
        deep = [deep]
    cond = doc["conditions"][0]
    next(iter(cond["readings"].values()))["fix"] = [deep]
    return "nested deeper"


def _root(ev: dict) -> str:
    """The coordinate an honest tree halves first (a coordinate of the region that is not fixed)."""
    d = ev["regions"][0]["tree"].split(" ")[0]
    assert d.isdigit()
    return d


def _balanced(d: str, m: int, reason: str = "o") -> str:
    """A complete tree of exactly ``m`` leaves, each split halving coordinate ``d`` (preorder,
    the lower half with the larger share), as few levels deep as ``m`` allows."""
    out: list[str] = []
    todo = [m]
    while todo:
        k = todo.pop()
        if k == 1:
            out.append(reason)
        else:
            out.append(d)
            todo += [k // 2, k - k // 2]  # popped: the lower half first
    return " ".join(out)


def _leaves(doc: dict, over: float) -> str:
    """A complete tree of more than MAX_LEAVES leaves (fewer than 4 MAX_LEAVES, which one-character
    nodes fit in MAX_TREE_CHARS)."""
    ev = _leaf_entries(doc)[0]["evidence"]
    m = int(certs.MAX_LEAVES * min(over, 3.99)) + 1
    ev["regions"][0]["tree"] = _balanced(_root(ev), m)
    assert len(ev["regions"][0]["tree"]) <= certs.MAX_TREE_CHARS
    return "leaves"


def _chars(doc: dict, over: float) -> str:
    """A tree longer than MAX_TREE_CHARS, its nodes the honest ones (so the leaves it states and
    their work stay the honest tree's): its last leaf's reason padded (refused before any node
    is read)."""
    reg = _leaf_entries(doc)[0]["evidence"]["regions"][0]
    reg["tree"] = reg["tree"] + "o" * (int(certs.MAX_TREE_CHARS * over) + 1 - len(reg["tree"]))
    return "characters"


def _path(doc: dict, over: float) -> str:
    """A complete tree one leaf of which is more than MAX_PATH steps deep: each split's lower
    half split again (a chain along the root's coordinate), every upper half a leaf."""
    ev = _leaf_entries(doc)[0]["evidence"]
    depth = int(certs.MAX_PATH * over + 17)
    ev["regions"][0]["tree"] = " ".join([_root(ev)] * depth + ["o"] * (depth + 1))
    return "leaf deeper than"


LIMITS = {"work": _work, "gram": _gram, "expression": _expression, "depth": _depth}
AFTER_REBUILD = {
    "leaves": _leaves,
    "chars": _chars,
    "path": _path,
}  # checked in the certificate's own reading


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(which=st.sampled_from(sorted(LIMITS) + sorted(AFTER_REBUILD)), over=st.floats(1.01, 4.0))
def test_past_each_limit_a_document_is_refused_quickly(
    honest: dict[str, Any], tmp_path: Path, which: str, over: float
) -> None:
    """Property: see the module docstring."""
    doc = copy.deepcopy(honest)
    named = {**LIMITS, **AFTER_REBUILD}[which](doc, over)
    raw = json.dumps(doc)
    with hang_guard(10 if which in LIMITS else 60):
        rc, out, err = recheck_main(None, tmp_path, raw=raw)
    assert rc == 2 and named in err, (which, over, out[-300:], err)
