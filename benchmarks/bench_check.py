"""Benchmark of ``rnmpc-verify check`` on the preset, whole process (a script, never a timed test).

Target: under 3 s per run on the 2-core machine, excluding first-import caches (the first run
writes __pycache__ and is reported separately). Also prints the in-process split: import,
closed forms, for-all problems and their decisions, and the "what would make it hold" search.

Usage: python benchmarks/bench_check.py [--runs N] [--budget SECONDS]
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import time


def whole_process(runs: int, budget: float | None) -> list[float]:
    cmd = [sys.executable, "-m", "rnmpc_verify.cli", "check"]
    if budget is not None:
        cmd += ["--budget", str(budget)]
    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        proc = subprocess.run(cmd, capture_output=True, text=True, env=dict(os.environ))
        times.append(time.perf_counter() - t0)
        if proc.returncode not in (0, 1):
            raise SystemExit(f"check failed ({proc.returncode}): {proc.stderr}")
    return times


def split(budget: float | None) -> dict[str, float]:
    t0 = time.perf_counter()
    from rnmpc_verify.certify import checklist as cl
    from rnmpc_verify.design import load_preset
    from rnmpc_verify.settings import DEFAULT_BUDGET_S

    t1 = time.perf_counter()
    design = load_preset()
    for r in ("literal", "structural"):
        for cid in cl.CLOSED_FORM_IDS:
            cl.closed_form(design, cid, r)
    t2 = time.perf_counter()
    probs = {r: cl.forall_problems(design, r) for r in ("literal", "structural")}
    t3 = time.perf_counter()
    seen: dict = {}
    b = DEFAULT_BUDGET_S if budget is None else budget
    for r, ps in probs.items():
        by: dict[str, list] = {}
        for cid, p in ps:
            by.setdefault(cid, []).append(p)
        for cid, group in by.items():
            share = b / len(group)
            if cid == "property1.lipschitz":
                share = min(share, cl.PROPERTY1_ENGINE_BUDGET_S)
            for p in group:
                cl._decide_once(p, share, seen)
    t4 = time.perf_counter()
    for r in ("literal", "structural"):
        for cid in cl.CLOSED_FORM_IDS:
            if cl.closed_form(design, cid, r).verdict != "holds":
                cl._fix_closed(design, cid, r)
    t5 = time.perf_counter()
    return {"import": t1 - t0, "closed forms (incl. derivations)": t2 - t1,
            "for-all problems": t3 - t2, f"decide ({len(seen) // 2} distinct problems)": t4 - t3,
            "fix search": t5 - t4}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--budget", type=float, default=None)
    args = ap.parse_args()
    first = whole_process(1, args.budget)[0]
    times = whole_process(args.runs, args.budget)
    print(f"rnmpc-verify check (preset, budget {args.budget or 'default'}), whole process:")
    print(f"  first run (writes import caches): {first:.2f} s")
    print(f"  next {args.runs} runs: median {statistics.median(times):.2f} s, "
          f"min {min(times):.2f} s, max {max(times):.2f} s  (target < 3 s)")
    print(f"  load average at the end: {os.getloadavg()[0]:.2f} (the machine is shared)")
    print("in-process split of one run:")
    for k, v in split(args.budget).items():
        print(f"  {k:<40} {v:6.2f} s")


if __name__ == "__main__":
    main()
