"""Write the golden check documents: the whole answer of ``check``, fixes included.

``checklist_golden.json`` holds verdicts and margins; this one also holds what the fix search
offers (values, brackets, what each breaks) and the most useful change, so a faster fix search
or decider is shown to give the same document. Only the fields that measure time and the
toolkit's version are left out.

Run from the repository root: ``python tests/golden/make_check_golden.py``.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
GOLDEN = HERE / "check_documents_golden.json"
#: the paper's preset, and two variants whose fix searches take other paths (a horizon and a
#: heave fix, a design whose terminal set is empty)
CASES: tuple[tuple[tuple[str, Any], ...], ...] = (
    (),
    (("limits.heave_max", 0.05), ("mpc.horizon", 4)),
    (("terminal.k1", -0.4), ("mpc.dt", 1.5)),
)
UNTIMED = ("elapsed_s",)


def strip(doc: Any) -> Any:
    """``doc`` without its clock readings (every ``elapsed_s``) and the toolkit's version."""
    if isinstance(doc, dict):
        return {k: strip(v) for k, v in doc.items() if k not in UNTIMED and k != "toolkit_version"}
    if isinstance(doc, list):
        return [strip(v) for v in doc]
    return doc


def check_document(changes: tuple[tuple[str, Any], ...]) -> dict[str, Any]:
    import rnmpc_verify as rv
    from rnmpc_verify.certify.checklist import run_checklist

    d = rv.load_preset()
    for k, v in changes:
        d = d.replace(k, v)
    return strip(json.loads(json.dumps(run_checklist(d).to_json())))


def main() -> int:
    entries = [{"changes": [list(c) for c in case], "document": check_document(case)} for case in CASES]
    GOLDEN.write_text(json.dumps({"entries": entries}, sort_keys=True, separators=(",", ":")) + "\n")
    print(f"wrote {GOLDEN} ({len(entries)} documents)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
