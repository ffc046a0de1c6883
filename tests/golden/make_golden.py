"""Write the golden verdicts, margins and evidence kinds (refactors must keep them identical).

Run from the repository root: ``python tests/golden/make_golden.py``. The designs are the preset
and 20 variants drawn from a fixed seed among those the checklist answered when this was written.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

import rnmpc_verify  # noqa: F401  # isort: skip  # first: caps numpy at AVX2 (rnmpc_verify._numerics)
import numpy as np

HERE = Path(__file__).resolve().parent
GOLDEN = HERE / "checklist_golden.json"
SEED = 20261216
N_RANDOM = 20

# (file key, low, high, integer?) -- every draw stays inside the design rules.
VARY: tuple[tuple[str, float, float, bool], ...] = (
    ("mpc.dt", 0.2, 2.0, False),
    ("mpc.horizon", 2, 12, True),
    ("limits.heave_max", 0.0, 4.0, False),
    ("limits.surge_max", 5.0, 40.0, False),
    ("limits.pitch_rate_max_deg", 1.0, 15.0, False),
    ("terminal.k1", -3.0, -0.1, False),
    ("terminal.k2", -3.0, -0.1, False),
)


def candidate_variants(n: int) -> list[list[tuple[str, Any]]]:
    """Deterministic lists of (key, value) changes to the preset (3 keys each)."""
    rng = np.random.default_rng(SEED)
    out = []
    for _ in range(n):
        idx = rng.choice(len(VARY), size=3, replace=False)
        changes = []
        for i in sorted(int(j) for j in idx):
            key, lo, hi, integer = VARY[i]
            v = int(rng.integers(int(lo), int(hi) + 1)) if integer else round(float(rng.uniform(lo, hi)), 6)
            changes.append((key, v))
        out.append(changes)
    return out


def build(changes: list[tuple[str, Any]]):
    import rnmpc_verify as rv
    d = rv.load_preset()
    for k, v in changes:
        d = d.replace(k, v)
    return d


def summarise(checklist_json: dict[str, Any]) -> list[dict[str, Any]]:
    """Per (condition, reading): verdict, margin and evidence kind."""
    rows = []
    for cond in checklist_json["conditions"]:
        for reading in sorted(cond["readings"]):
            r = cond["readings"][reading]
            m = r.get("margin")
            rows.append({"id": cond["id"], "reading": reading, "verdict": r["verdict"],
                         "margin": None if m is None else (m if isinstance(m, str) else float(m)),
                         "evidence_kind": r["evidence"]["kind"]})
    return rows


def golden_entry(changes: list[tuple[str, Any]]) -> dict[str, Any]:
    from rnmpc_verify.certify.checklist import run_checklist
    from rnmpc_verify.settings import READINGS  # the sampled reading's column too
    d = build(changes)
    return {"changes": [list(c) for c in changes],
            "results": summarise(run_checklist(d, readings=READINGS, fixes=False).to_json())}


def main() -> int:
    entries = [golden_entry([])]
    for changes in candidate_variants(200):
        if len(entries) > N_RANDOM:
            break
        try:
            entries.append(golden_entry(changes))
        except Exception as exc:  # the designs check did not answer when this was written
            print(f"skipped {changes}: {type(exc).__name__}: {exc}", file=sys.stderr)
    GOLDEN.write_text(json.dumps({"seed": SEED, "entries": entries}, indent=1) + "\n")
    print(f"wrote {GOLDEN} ({len(entries)} designs)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
