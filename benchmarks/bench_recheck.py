"""Benchmark of the trusted re-check (a script that prints figures; never a timed test).

1. The preset's check document (``check --format json``) re-checked by the kernel: every claim
   rebuilt and every proof verified. Printed: the first re-check in the process (it pays for the
   theory's one-time sympy derivations) and the median of the next ones (claims rebuilt once
   per design and remembered), and a fresh interpreter's whole re-check (``python -c``, wall and
   CPU time, interpreter start included), target <= 2 s, beside the same run of a baseline
   checkout (``--baseline``, default /work/main) with their ratio.
2. The kernel's size: lines of ``rnmpc_verify/kernel/*.py`` (aim: about 1 500).

Usage: python benchmarks/bench_recheck.py [--repeat N]
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _measure import Span, load_average


def kernel_lines() -> dict[str, int]:
    import rnmpc_verify.kernel as k

    return {p.name: len(p.read_text().splitlines()) for p in sorted(Path(k.__file__).parent.glob("*.py"))}


def _fresh(root: Path, doc: str) -> tuple[float, float]:
    """(wall, cpu) seconds of ``python -c 'recheck_path(doc)'`` with ``root`` first on the path."""
    code = ("import rnmpc_verify, sys; from rnmpc_verify.kernel import recheck_path; "
            f"assert rnmpc_verify.__file__.startswith({str(root)!r}), rnmpc_verify.__file__; "
            f"sys.exit(recheck_path({doc!r}).exit_code)")
    env = dict(os.environ, PYTHONPATH=str(root))
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    # cwd=root: ``python -c`` puts the working directory first on sys.path, before PYTHONPATH
    # (from this repository's root, the baseline would time this tree)
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=env, cwd=root, timeout=300
    )
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if out.returncode != 0:
        raise SystemExit(f"re-check in {root} exited {out.returncode}: {out.stderr[-400:]}")
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--fresh", type=int, default=3, help="fresh-interpreter runs per tree")
    ap.add_argument("--baseline", default="/work/main",
                    help="another checkout of the package to time in the same run (skipped if absent)")
    args = ap.parse_args()
    from rnmpc_verify.certify.checklist import run_checklist
    from rnmpc_verify.design import load_preset
    from rnmpc_verify.kernel import claims, expr, recheck_check_document

    doc = json.loads(json.dumps(run_checklist(load_preset()).to_json()))
    with Span() as first:
        rep = recheck_check_document(doc)
    assert rep.exit_code == 0, rep.render()
    warm, fresh = [], []
    for _ in range(args.repeat):
        with Span() as sp:
            recheck_check_document(doc)
        warm.append(sp)
        claims._REBUILT.clear()  # rebuild the claims and re-read every text, theory caches warm
        expr._READ.clear()
        with Span() as sp:
            recheck_check_document(doc)
        fresh.append(sp)
    with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as f:
        json.dump(doc, f)
    trees = {"this tree": Path(__file__).resolve().parents[1]}
    if args.baseline and Path(args.baseline, "rnmpc_verify").is_dir():
        trees["baseline " + args.baseline] = Path(args.baseline).resolve()
    got: dict[str, list[tuple[float, float]]] = {k: [] for k in trees}
    for _ in range(args.fresh):  # interleaved, so both see the same machine load
        for name, root in trees.items():
            got[name].append(_fresh(root, f.name))
    print(f"{load_average()} (shared cores: wall times vary with it, CPU times much less)")
    for name, runs in got.items():
        wall, cpu = statistics.median(r[0] for r in runs), statistics.median(r[1] for r in runs)
        ratio = ""
        if name != "this tree":
            mine = got["this tree"]
            ratio = (f"; this tree / baseline: wall {statistics.median(r[0] for r in mine) / wall:.2f}, "
                     f"cpu {statistics.median(r[1] for r in mine) / cpu:.2f}")
        target = "" if name != "this tree" else f" [target <= 2 s: {'met' if wall <= 2 else 'NOT met'}]"
        print(f"a fresh interpreter's re-check ({name}; imports and the theory's derivations "
              f"included): wall {wall:.2f} s, cpu {cpu:.2f} s (median of {len(runs)}){ratio}{target}")
    lines = kernel_lines()
    med = {k: (statistics.median(sp.cpu for sp in v), statistics.median(sp.wall for sp in v))
           for k, v in (("fresh", fresh), ("warm", warm))}
    print(f"recheck of the preset's evidence ({len(rep.lines)} claims), CPU (wall): first in process "
          f"{first.cpu:.2f} s ({first.wall:.2f} s); claims rebuilt {med['fresh'][0]:.2f} s "
          f"({med['fresh'][1]:.2f} s); claims remembered {med['warm'][0]:.2f} s ({med['warm'][1]:.2f} s) "
          f"(median of {args.repeat})")
    print(f"kernel: {sum(lines.values())} lines ({', '.join(f'{k} {v}' for k, v in lines.items())})")


if __name__ == "__main__":
    main()
