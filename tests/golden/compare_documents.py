"""Compare two check documents (or reports, or golden files) up to the leaves' encoding: each
region's schema-3 leaf list and schema-4 tree become the same sorted list of "path/reason"
leaves (a sampled tree's open cells, "?", left out, as schema 3 did not list them), and the
toolkit's version, schema versions and clock readings are left out. Prints the differences (at
most ten per object) and their count; exit 0 when there are none.

Run from the repository root: ``python tests/golden/compare_documents.py OLD.json NEW.json``
(how the schema-4 goldens and reference reports were shown equal to schema 3's).
"""

from __future__ import annotations

import json
import sys
from typing import Any

from rnmpc_verify.testing.trees import leaves_of

SKIPPED = ("schema_version", "toolkit_version", "elapsed_s")


def normalised(x: Any) -> Any:
    if isinstance(x, list):
        return [normalised(v) for v in x]
    if not isinstance(x, dict):
        return x
    y = {k: normalised(v) for k, v in x.items() if k not in SKIPPED and k not in ("tree", "leaves")}
    if isinstance(x.get("tree"), str):
        y["leafset"] = sorted(leaf for leaf in leaves_of(x["tree"]) if not leaf.endswith("/?"))
    if isinstance(x.get("leaves"), list):
        y["leafset"] = sorted(x["leaves"])
    return y


def differences(a: Any, b: Any, path: str = "") -> list[str]:
    if type(a) is not type(b):
        return [f"type {path}"]
    if isinstance(a, dict):
        out: list[str] = []
        for k in sorted(set(a) | set(b)):
            out += [f"key {path}/{k}"] if k not in a or k not in b else differences(a[k], b[k], f"{path}/{k}")
            if len(out) > 10:
                break
        return out
    if isinstance(a, list):
        if len(a) != len(b):
            return [f"length {path}: {len(a)} != {len(b)}"]
        pairs = enumerate(zip(a, b, strict=True))
        return [d for i, (u, v) in pairs for d in differences(u, v, f"{path}/{i}")]
    return [] if a == b else [f"value {path}: {str(a)[:80]} != {str(b)[:80]}"]


def main(argv: list[str]) -> int:
    old, new = (json.loads(open(p, encoding="utf-8").read()) for p in argv)
    found = differences(normalised(old), normalised(new))
    print("\n".join(found + [f"differences: {len(found)}"]))
    return 0 if not found else 1


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
