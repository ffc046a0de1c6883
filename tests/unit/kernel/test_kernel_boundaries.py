"""The kernel stays small and independent: no solver, no engine, no eval in its import set."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import rnmpc_verify.kernel as kernel

KERNEL = Path(kernel.__file__).parent
FORBIDDEN_MODULES = ("casadi", "cvxpy", "clarabel", "rnmpc_verify.certify.interval",
                     "rnmpc_verify.certify.sos", "rnmpc_verify.certify.falsify",
                     "rnmpc_verify.certify._expr", "rnmpc_verify.certify.evidence",
                     "rnmpc_verify.control", "rnmpc_verify.sim")


def test_import_set_has_no_solver_and_no_engine(tmp_path: Path) -> None:
    """Re-checking the preset's document in a fresh interpreter loads none of them."""
    from rnmpc_verify.certify.checklist import run_checklist
    from rnmpc_verify.design import load_preset

    f = tmp_path / "doc.json"
    f.write_text(json.dumps(run_checklist(load_preset(), budget_s=0.5, fixes=False).to_json()))
    code = ("import sys, json\n"
            "from rnmpc_verify.kernel import recheck_path\n"
            f"r = recheck_path({str(f)!r})\n"
            "print(json.dumps(sorted(m for m in sys.modules)))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    mods = set(json.loads(out.stdout.strip().splitlines()[-1]))
    bad = [m for m in mods if any(m == f or m.startswith(f + ".") for f in FORBIDDEN_MODULES)]
    assert not bad, bad
    assert "rnmpc_verify.kernel.recheck" in mods


def test_kernel_source_has_no_eval_exec_sympify_parse_expr() -> None:
    pattern = re.compile(r"\b(eval|exec|sympify|parse_expr|S)\s*\(")
    hits = [(p.name, i + 1, line.strip()) for p in sorted(KERNEL.glob("*.py"))
            for i, line in enumerate(p.read_text().splitlines()) if pattern.search(line)]
    assert not hits, hits
