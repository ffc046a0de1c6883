"""Helpers of the kernel tests: re-check a document through the CLI's main(argv), find a
condition or its problems in a check document; and the independent reader and writer of
certificate trees (``rnmpc_verify.testing.trees``)."""

from __future__ import annotations

import io
import json
from pathlib import Path
from typing import Any

from rnmpc_verify.testing.trees import leaves_of, tree_of

__all__ = ["recheck_main", "cond", "problems", "tree_of", "leaves_of"]


def recheck_main(doc: Any, tmp_path: Path, raw: str | None = None) -> tuple[int, str, str]:
    from rnmpc_verify.cli import main

    f = tmp_path / "doc.json"
    f.write_text(raw if raw is not None else json.dumps(doc))
    out, err = io.StringIO(), io.StringIO()
    rc = main(["recheck", str(f)], out=out, err=err)
    return rc, out.getvalue(), err.getvalue()


def cond(doc: dict[str, Any], cid: str) -> dict[str, Any]:
    return next(c for c in doc["conditions"] if c["id"] == cid)


def problems(doc: dict[str, Any], cid: str, reading: str) -> list[dict[str, Any]]:
    ev = cond(doc, cid)["readings"][reading]["evidence"]
    return ev["engines"]["problems"] if ev["kind"] == "closed_form" else ev["problems"]
