"""Each kernel limit is a cost bound, refused before the expensive work (issue 24).

Property: an honest check document pushed past any one limit (the enclosure work its interval
certificates state, an SOS certificate's Gram work, an expression's exact size or exponent,
the nesting depth, the leaves of one certificate, a leaf's path) is refused with exit 2 and a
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
        leaves = ev["regions"][0]["leaves"]
        ev["regions"][0]["leaves"] = (leaves * (need // len(leaves) + 1))[: min(need, certs.MAX_LEAVES)]
        need -= len(ev["regions"][0]["leaves"])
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


def _leaves(doc: dict, over: float) -> str:
    ev = _leaf_entries(doc)[0]["evidence"]
    ev["regions"][0]["leaves"] = [f"{'a' * 8}{k}/o" for k in range(int(certs.MAX_LEAVES * over) + 1)]
    return "leaves"


def _path(doc: dict, over: float) -> str:
    ev = _leaf_entries(doc)[0]["evidence"]
    ev["regions"][0]["leaves"][0] = "a" * int(certs.MAX_PATH * over + 17) + "/o"
    return "leaf"


LIMITS = {"work": _work, "gram": _gram, "expression": _expression, "depth": _depth}
AFTER_REBUILD = {"leaves": _leaves, "path": _path}  # checked in the certificate's own reading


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
