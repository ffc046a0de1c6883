"""Benchmark of ``rnmpc-verify check`` on the preset, whole process (a script, never a timed test).

Target: under 3 s per run on the 2-core machine, excluding first-import caches (the first run
writes __pycache__ and is reported separately). Also prints the in-process split: import,
closed forms, for-all problems and their decisions, and the "what would make it hold" search.
Every figure is CPU time (user + sys; the child's for the whole-process runs) beside wall time,
with the load average: on the shared machine the wall time measures the share of the cores.

Random designs (``--designs N``, default 200; 0 skips): ``check``'s work in-process
(run_checklist with fixes at the budget, then the JSON document) on N designs drawn by
:func:`rnmpc_verify.testing.any_design` from a fixed seed; prints p50, p95 and max (goal: p95 <= 5 s,
max <= 10 s) and the slowest designs' stage split. Interpreter start and import are excluded
(measured by the whole-process runs above).

Usage: python benchmarks/bench_check.py [--runs N] [--budget SECONDS] [--designs N] [--seed S]
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import time

from _measure import Span, load_average, machine_line


def whole_process(runs: int, budget: float | None) -> list[Span]:
    """``runs`` fresh ``check`` processes: wall and CPU (the child's user + sys) of each."""
    cmd = [sys.executable, "-m", "rnmpc_verify.cli", "check"]
    if budget is not None:
        cmd += ["--budget", str(budget)]
    spans = []
    for _ in range(runs):
        with Span() as sp:
            proc = subprocess.run(cmd, capture_output=True, text=True, env=dict(os.environ))
        spans.append(sp)
        if proc.returncode not in (0, 1):
            raise SystemExit(f"check failed ({proc.returncode}): {proc.stderr}")
    return spans


def split(budget: float | None) -> dict[str, Span]:
    """check's work in this process, stage by stage: (wall, CPU) of each."""
    out: dict[str, Span] = {}
    with Span() as sp:
        from rnmpc_verify.certify.aggregate import decide_once
        from rnmpc_verify.certify.fixsearch import FixSearch
        from rnmpc_verify.design import load_preset
        from rnmpc_verify.settings import DEFAULT_BUDGET_S
        from rnmpc_verify.theory import registry
        from rnmpc_verify.theory.condition import ReadingContext
    out["import"] = sp
    with Span() as sp:
        design = load_preset()
        ctxs = {r: ReadingContext(design, r) for r in ("literal", "structural")}
        closed = [c for c in registry.conditions() if not c.forall]
        forall = [c for c in registry.conditions() if c.forall]
        for ctx in ctxs.values():
            for c in closed:
                ctx.result(c)
    out["closed forms (incl. derivations)"] = sp
    with Span() as sp:
        probs = {(c, r): c.problems(ctx) for r, ctx in ctxs.items() for c in forall}
    out["for-all problems"] = sp
    seen: dict = {}
    b = DEFAULT_BUDGET_S if budget is None else budget
    with Span() as sp:
        for (c, _), group in probs.items():
            share = b / max(len(group), 1)
            if c.engine_budget_s is not None:
                share = min(share, c.engine_budget_s)
            for p in group:
                decide_once(p, share, seen)
    out[f"decide ({len(seen)} distinct problems)"] = sp
    with Span() as sp:
        search = FixSearch(design, {}, lambda variant, only: {})  # the search alone, no re-check
        for ctx in ctxs.values():
            for c in closed:
                if ctx.result(c).verdict != "holds":
                    search.fixes(c, ctx)
    out["fix search (closed forms, without the re-check of each fix)"] = sp
    return out


def random_designs(n: int, seed: int) -> list:
    """n designs of any_design(), the same ones for the same seed."""
    from hypothesis import HealthCheck, Phase, given, settings
    from hypothesis import seed as hseed

    from rnmpc_verify.testing import any_design

    out: list = []

    @hseed(seed)
    @settings(max_examples=n, database=None, phases=[Phase.generate],
              suppress_health_check=list(HealthCheck), deadline=None)
    @given(any_design())
    def collect(d) -> None:
        if len(out) < n:
            out.append(d)

    collect()
    return out


def percentile(sorted_times: list[float], q: float) -> float:
    """Nearest-rank percentile (q in [0, 1]) of sorted times."""
    k = max(0, min(len(sorted_times) - 1, int(-(-q * len(sorted_times) // 1)) - 1))
    return sorted_times[k]


def over_designs(n: int, seed: int, budget: float | None) -> None:
    from rnmpc_verify.certify.checklist import run_checklist

    designs = random_designs(n, seed)
    rows = []
    cpu = []
    for i, d in enumerate(designs):
        t0, c0 = time.perf_counter(), time.process_time()
        chk = run_checklist(d, budget_s=budget)
        chk.to_json()
        rows.append((time.perf_counter() - t0, i, d))
        cpu.append(time.process_time() - c0)
    times = sorted(t for t, _, _ in rows)
    cpu.sort()
    print(f"check in-process (run_checklist with fixes + JSON), {len(times)} designs of "
          f"any_design(), budget {budget or 'default'}:")
    print(f"  wall: p50 {percentile(times, 0.5):.2f} s, p95 {percentile(times, 0.95):.2f} s, "
          f"max {times[-1]:.2f} s  (goal: p95 <= 5 s, max <= 10 s)")
    # the for-all budgets are work (certify/work.py), so the answers do not depend on load, but
    # the wall time does: on a shared machine the CPU time is the fairer figure
    print(f"  CPU:  p50 {percentile(cpu, 0.5):.2f} s, p95 {percentile(cpu, 0.95):.2f} s, "
          f"max {cpu[-1]:.2f} s")
    print(f"  {load_average()} at the end (the machine is shared)")
    for t, i, d in sorted(rows, key=lambda r: r[0], reverse=True)[:3]:
        print(f"  slowest #{i}: {t:.2f} s  N={d.mpc.horizon} dt={d.mpc.dt:.4g} "
              f"u_bar={d.limits.surge_max:.4g} w_bar={d.limits.heave_max:.4g} "
              f"k1={d.terminal.k1:.4g} k2={d.terminal.k2:.4g}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--budget", type=float, default=None)
    ap.add_argument("--designs", type=int, default=200)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--skip-preset", action="store_true", help="only the random designs")
    args = ap.parse_args()
    if args.designs > 0:
        over_designs(args.designs, args.seed, args.budget)
    if args.skip_preset:
        return
    print(machine_line())
    first = whole_process(1, args.budget)[0]
    spans = whole_process(args.runs, args.budget)
    wall = [sp.wall for sp in spans]
    cpu = [sp.cpu for sp in spans]
    print(f"rnmpc-verify check (preset, budget {args.budget or 'default'}), whole process:")
    print(f"  first run (writes import caches): {first}")
    print(f"  next {args.runs} runs: CPU median {statistics.median(cpu):.2f} s (min {min(cpu):.2f}, "
          f"max {max(cpu):.2f}); wall median {statistics.median(wall):.2f} s (min {min(wall):.2f}, "
          f"max {max(wall):.2f})  (target < 3 s)")
    print(f"  {load_average()} at the end (the machine is shared)")
    print("in-process split of one run (CPU, wall):")
    for k, sp in split(args.budget).items():
        print(f"  {k:<62} {sp.cpu:6.2f} s CPU {sp.wall:6.2f} s wall")
    print(f"  {load_average()}")


if __name__ == "__main__":
    main()
