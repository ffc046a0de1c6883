"""A for-all reading's evidence holds the aggregate's keys only (``kernel.recheck._prescan``):
a key the kernel does not read is refused in one line (exit 2), not carried through the re-check
into the reports (mutmut's recheck._prescan 10 showed the real code accepted it)."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import pytest

from kernel_docs import recheck_main
from rnmpc_verify.errors import CertificateError
from rnmpc_verify.kernel.recheck import FORALL_EVIDENCE_KEYS, recheck_check_document

_DOC: dict = {}
A2, TI = "assumption2.terminal_region", "terminal.input_admissible"


def _honest() -> dict:
    if not _DOC:
        from rnmpc_verify.certify.checklist import run_checklist
        from rnmpc_verify.design import load_preset

        doc = run_checklist(load_preset(), fixes=False, conditions=[A2, TI]).to_json()
        _DOC["doc"] = json.loads(json.dumps(doc, allow_nan=False))
    return copy.deepcopy(_DOC["doc"])


def _forall_readings(doc: dict) -> list[tuple[int, str]]:
    return [
        (k, r)
        for k, c in enumerate(doc["conditions"])
        for r, rd in c["readings"].items()
        if rd["evidence"].get("kind") != "closed_form"
    ]


def test_the_honest_document_uses_only_the_known_keys() -> None:
    doc = _honest()
    places = _forall_readings(doc)
    assert places, "the scoped preset document has for-all readings"
    for k, r in places:
        assert set(doc["conditions"][k]["readings"][r]["evidence"]) <= FORALL_EVIDENCE_KEYS
    assert recheck_check_document(doc, scope=frozenset(c["id"] for c in doc["conditions"])).exit_code in (0, 1)


@pytest.mark.parametrize("extra", ["engines", "zzz", "verdict"])
def test_an_extra_key_of_a_forall_reading_is_refused(extra: str, tmp_path: Path) -> None:
    doc = _honest()
    k, r = _forall_readings(doc)[0]
    doc["conditions"][k]["readings"][r]["evidence"][extra] = {"kind": "certificate", "problems": []}
    with pytest.raises(CertificateError, match=rf"^conditions\[{k}\]\.readings\.{r}\.evidence: unknown keys$"):
        recheck_check_document(doc, scope=frozenset(c["id"] for c in doc["conditions"]))
    rc, _, err = recheck_main(doc, tmp_path)
    assert rc == 2 and len(err.strip().splitlines()) == 1 and "unknown keys" in err
