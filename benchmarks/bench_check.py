"""Benchmark of ``rnmpc-verify check`` on the preset, whole process (a script, never a timed test).

Target: under 3 s of CPU per run on the 2-core machine, excluding first-import caches (the first
run writes __pycache__ and is reported separately). Also prints the in-process split of one real
run (:class:`Stages`): import; closed forms, derivations and posing the problems; decide (the
engines, with their call count); the "what would make it hold" search, outside the engines and
the engines it calls on its variants.
Every figure is CPU time (user + sys; the child's for the whole-process runs) beside wall time,
with the load average: on the shared machine the wall time measures the share of the cores.

Random designs (``--designs N``, default 200; 0 skips): ``check``'s work in-process
(run_checklist with fixes at the budget, then the JSON document, split as above) on N designs drawn by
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


class Stages:
    """CPU seconds of one real ``run_checklist`` call, split by what does the work: the engines
    (every call of the decider, counted), the fix search outside the engines, and the rest
    (closed forms, derivations and posing the for-all problems). Installed by wrapping the
    checklist's decider and the fix search's two entry points, so the run is the one ``check``
    makes, with its decision memo."""

    def __init__(self) -> None:
        self.engine = {"check": 0.0, "fixes": 0.0}
        self.calls = {"check": 0, "fixes": 0}
        self.fix = 0.0
        self.total = 0.0
        self._in_fix = False

    def run(self, design, budget: float | None):  # noqa: ANN001, ANN201 - a Design, a Checklist
        import rnmpc_verify.certify.checklist as ck
        from rnmpc_verify.certify.fixsearch import FixSearch

        decide, fixes, most_useful = ck.decide, FixSearch.fixes, FixSearch.most_useful

        def counted(problem, budget_s=5.0, **kw):  # noqa: ANN001, ANN003, ANN202
            c0 = time.process_time()
            try:
                return decide(problem, budget_s=budget_s, **kw)
            finally:
                where = "fixes" if self._in_fix else "check"
                self.engine[where] += time.process_time() - c0
                self.calls[where] += 1

        def timed(fn):  # noqa: ANN001, ANN202
            def inner(*a, **kw):  # noqa: ANN002, ANN003, ANN202
                c0, self._in_fix = time.process_time(), True
                try:
                    return fn(*a, **kw)
                finally:
                    self._in_fix = False
                    self.fix += time.process_time() - c0

            return inner

        ck.decide, FixSearch.fixes, FixSearch.most_useful = counted, timed(fixes), timed(most_useful)
        c0 = time.process_time()
        try:
            chk = ck.run_checklist(design, budget_s=budget)
            chk.to_json()
        finally:
            self.total = time.process_time() - c0
            ck.decide, FixSearch.fixes, FixSearch.most_useful = decide, fixes, most_useful
        return chk

    def rows(self) -> list[tuple[str, float]]:
        e, n = self.engine, self.calls
        return [
            ("closed forms, derivations, posing the problems, JSON", self.total - self.fix - e["check"]),
            (f"decide: the engines on the design ({n['check']} calls)", e["check"]),
            ("fix search, outside the engines", self.fix - e["fixes"]),
            (f"fix search: the engines on its variants ({n['fixes']} calls)", e["fixes"]),
            ("total", self.total),
        ]

    def line(self) -> str:
        e = self.engine
        return (
            f"closed forms {self.total - self.fix - e['check']:.2f}, decide {e['check']:.2f} "
            f"({self.calls['check']} calls), fix search {self.fix:.2f} (engines {e['fixes']:.2f}, "
            f"{self.calls['fixes']} calls) s CPU"
        )


def split(budget: float | None) -> tuple[Span, Stages]:
    """check's work in this process: the import (wall, CPU), then one run's CPU split."""
    with Span() as sp:
        from rnmpc_verify.certify.checklist import run_checklist  # noqa: F401
        from rnmpc_verify.design import load_preset
    st = Stages()
    st.run(load_preset(), budget)
    return sp, st


def random_designs(n: int, seed: int) -> list:
    """n designs of any_design(), the same ones for the same seed."""
    from hypothesis import HealthCheck, Phase, given, settings
    from hypothesis import seed as hseed

    from rnmpc_verify.testing import any_design, load_every_module

    load_every_module()  # the same draws whatever this process imported before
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
    designs = random_designs(n, seed)
    rows = []
    for i, d in enumerate(designs):
        st = Stages()
        t0 = time.perf_counter()
        st.run(d, budget)
        rows.append((time.perf_counter() - t0, st.total, i, d, st))
    times = sorted(r[0] for r in rows)
    cpu = sorted(r[1] for r in rows)
    print(f"check in-process (run_checklist with fixes + JSON), {len(times)} designs of "
          f"any_design(), budget {budget or 'default'}:")
    # the for-all budgets are work (certify/work.py), so the answers do not depend on load, but
    # the wall time does: on a shared machine the CPU time is the fairer figure
    print(f"  CPU:  p50 {percentile(cpu, 0.5):.2f} s, p95 {percentile(cpu, 0.95):.2f} s, "
          f"max {cpu[-1]:.2f} s  (goal: p95 <= 5 s, max <= 10 s)")
    print(f"  wall: p50 {percentile(times, 0.5):.2f} s, p95 {percentile(times, 0.95):.2f} s, "
          f"max {times[-1]:.2f} s")
    sums = [sum(r[4].rows()[k][1] for r in rows) for k in range(5)]
    names = [name.split(" (")[0] for name, _ in rows[0][4].rows()] if rows else []
    summed = ", ".join(f"{nm} {v:.1f} s" for nm, v in zip(names, sums, strict=True))
    print(f"  summed over the designs (CPU): {summed}")
    print(f"  {load_average()} at the end (the machine is shared)")
    for _, c, i, d, st in sorted(rows, key=lambda r: r[1], reverse=True)[:3]:
        print(f"  slowest #{i}: {c:.2f} s CPU  N={d.mpc.horizon} dt={d.mpc.dt:.4g} "
              f"u_bar={d.limits.surge_max:.4g} w_bar={d.limits.heave_max:.4g} "
              f"k1={d.terminal.k1:.4g} k2={d.terminal.k2:.4g}")
        print(f"    {st.line()}")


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
    imp, st = split(args.budget)
    print(f"in-process split of one run (CPU): import {imp}")
    for k, v in st.rows():
        print(f"  {k:<62} {v:6.2f} s CPU")
    print(f"  {load_average()}")


if __name__ == "__main__":
    main()
