"""Refactors and speed-ups keep the whole check document: verdicts, margins, evidence, every fix
the search offers and the most useful change (``make_check_golden.py`` wrote the golden file;
regenerate it only in a commit that changes an answer on purpose, and say which and why)."""

from __future__ import annotations

import json
import math
from typing import Any

import pytest
from make_check_golden import GOLDEN, check_document

ENTRIES = json.loads(GOLDEN.read_text())["entries"]


def differences(want: Any, got: Any, path: str = "") -> list[str]:
    """Where ``got`` differs from ``want``: floats to 1e-12 relative, everything else exactly."""
    if isinstance(want, dict) and isinstance(got, dict):
        out = [f"{path}/{k}: missing" for k in want if k not in got]
        out += [f"{path}/{k}: unexpected" for k in got if k not in want]
        for k in want:
            if k in got:
                out += differences(want[k], got[k], f"{path}/{k}")
        return out
    if isinstance(want, list) and isinstance(got, list):
        if len(want) != len(got):
            return [f"{path}: {len(got)} items, want {len(want)}"]
        pairs = enumerate(zip(want, got, strict=True))
        return [d for i, (w, g) in pairs for d in differences(w, g, f"{path}[{i}]")]
    if isinstance(want, float) and isinstance(got, float) and math.isfinite(want):
        same = math.isclose(want, got, rel_tol=1e-12, abs_tol=1e-300)
        return [] if same else [f"{path}: {got!r} != {want!r}"]
    if type(want) is not type(got) or want != got:
        return [f"{path}: {got!r} != {want!r}"]
    return []


def test_differences_sees_a_changed_fix():
    """The comparison itself: a moved fix value, a dropped key and a changed verdict are seen."""
    doc = {"a": [{"value": 0.5, "verdict": "fails"}], "b": 1}
    assert differences(doc, doc) == []
    assert differences(doc, {"a": [{"value": 0.5 * (1 + 1e-9), "verdict": "fails"}], "b": 1})
    assert differences(doc, {"a": [{"value": 0.5, "verdict": "holds"}], "b": 1})
    assert differences(doc, {"a": [{"value": 0.5}], "b": 1})
    assert differences(doc, {"a": [{"value": 0.5, "verdict": "fails"}], "b": 1.0})


@pytest.mark.parametrize("entry", ENTRIES, ids=[str(i) for i in range(len(ENTRIES))])
def test_check_document_matches_the_golden(entry):
    got = check_document(tuple(tuple(c) for c in entry["changes"]))
    bad = differences(entry["document"], got)
    assert not bad, bad[:20]
