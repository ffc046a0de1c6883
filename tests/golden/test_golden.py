"""Refactors keep answers identical: verdicts, margins (1e-12 relative) and evidence kinds.

The golden file is written by ``tests/golden/make_golden.py``; regenerate it only in a commit that
changes an answer on purpose, and say which answer and why in that commit's message.
"""

from __future__ import annotations

import json
import math

import pytest

from make_golden import GOLDEN, golden_entry

ENTRIES = json.loads(GOLDEN.read_text())["entries"]


def _same_margin(a, b) -> bool:
    if a is None or b is None or isinstance(a, str) or isinstance(b, str):
        return a == b
    if math.isinf(a) or math.isinf(b):
        return a == b
    return math.isclose(a, b, rel_tol=1e-12, abs_tol=1e-300)


@pytest.mark.parametrize("entry", ENTRIES, ids=[str(i) for i in range(len(ENTRIES))])
def test_golden_answers(entry):
    """Every verdict, margin and evidence kind matches the golden file for this design."""
    now = golden_entry([tuple(c) for c in entry["changes"]])["results"]
    want = {(r["id"], r["reading"]): r for r in entry["results"]}
    got = {(r["id"], r["reading"]): r for r in now}
    assert sorted(got) == sorted(want)
    bad = []
    for key, w in want.items():
        g = got[key]
        if (g["verdict"], g["evidence_kind"]) != (w["verdict"], w["evidence_kind"]) \
                or not _same_margin(g["margin"], w["margin"]):
            bad.append((key, w, g))
    assert not bad, bad
