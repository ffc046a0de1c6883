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
    from rnmpc_verify.certify.aggregate import decide_once
    from rnmpc_verify.certify.fixsearch import FixSearch
    from rnmpc_verify.design import load_preset
    from rnmpc_verify.settings import DEFAULT_BUDGET_S
    from rnmpc_verify.theory import registry
    from rnmpc_verify.theory.condition import ReadingContext

    t1 = time.perf_counter()
    design = load_preset()
    ctxs = {r: ReadingContext(design, r) for r in ("literal", "structural")}
    closed = [c for c in registry.conditions() if not c.forall]
    forall = [c for c in registry.conditions() if c.forall]
    for ctx in ctxs.values():
        for c in closed:
            ctx.result(c)
    t2 = time.perf_counter()
    probs = {(c, r): c.problems(ctx) for r, ctx in ctxs.items() for c in forall}
    t3 = time.perf_counter()
    seen: dict = {}
    b = DEFAULT_BUDGET_S if budget is None else budget
    for (c, _), group in probs.items():
        share = b / max(len(group), 1)
        if c.engine_budget_s is not None:
            share = min(share, c.engine_budget_s)
        for p in group:
            decide_once(p, share, seen)
    t4 = time.perf_counter()
    search = FixSearch(design, {}, lambda variant, only: {})  # the search alone, no re-check
    for ctx in ctxs.values():
        for c in closed:
            if ctx.result(c).verdict != "holds":
                search.fixes(c, ctx)
    t5 = time.perf_counter()
    return {"import": t1 - t0, "closed forms (incl. derivations)": t2 - t1,
            "for-all problems": t3 - t2, f"decide ({len(seen)} distinct problems)": t4 - t3,
            "fix search (closed forms, without the re-check of each fix)": t5 - t4}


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
