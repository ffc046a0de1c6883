"""Benchmark of the trusted re-check (a script that prints figures; never a timed test).

1. The preset's check document (``check --format json``) re-checked by the kernel: every claim
   rebuilt and every proof verified. Printed: the first re-check in the process (it pays for the
   theory's one-time sympy derivations) and the median of the next ones (claims rebuilt once
   per design and remembered), and a fresh interpreter's whole re-check; target <= 2 s.
2. The kernel's size: lines of ``rnmpc_verify/kernel/*.py`` (aim: about 1 500).

Usage: python benchmarks/bench_recheck.py [--repeat N]
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from pathlib import Path


def kernel_lines() -> dict[str, int]:
    import rnmpc_verify.kernel as k

    return {p.name: len(p.read_text().splitlines()) for p in sorted(Path(k.__file__).parent.glob("*.py"))}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    from rnmpc_verify.certify.checklist import run_checklist
    from rnmpc_verify.design import load_preset
    from rnmpc_verify.kernel import claims, recheck_check_document

    doc = json.loads(json.dumps(run_checklist(load_preset()).to_json()))
    t0 = time.perf_counter()
    rep = recheck_check_document(doc)
    first = time.perf_counter() - t0
    assert rep.exit_code == 0, rep.render()
    warm, fresh = [], []
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        recheck_check_document(doc)
        warm.append(time.perf_counter() - t0)
        claims._REBUILT.clear()  # rebuild the claims, theory caches warm
        t0 = time.perf_counter()
        recheck_check_document(doc)
        fresh.append(time.perf_counter() - t0)
    import subprocess
    import sys
    import tempfile

    with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as f:
        json.dump(doc, f)
    code = ("import time; t = time.perf_counter(); from rnmpc_verify.kernel import recheck_path; "
            f"r = recheck_path({f.name!r}); print(r.exit_code, time.perf_counter() - t)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    rc, cold = out.stdout.split()
    print(f"a fresh interpreter (imports and the theory's derivations included): {float(cold):.2f} s, "
          f"exit {rc}")
    lines = kernel_lines()
    print(f"recheck of the preset's evidence ({len(rep.lines)} claims): first in process "
          f"{first:.2f} s; claims rebuilt {statistics.median(fresh):.2f} s; claims remembered "
          f"{statistics.median(warm):.2f} s (median of {args.repeat})")
    print(f"kernel: {sum(lines.values())} lines ({', '.join(f'{k} {v}' for k, v in lines.items())})")


if __name__ == "__main__":
    main()
