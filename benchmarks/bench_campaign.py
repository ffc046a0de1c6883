"""Benchmark of campaign throughput (a script that prints figures; never a timed test).

Runs the same M random scenarios of the preset (or FILE) on a LocalCluster with 1 worker, then
with 2 workers, each into a fresh directory, and prints scenarios/s of each and the scaling
ratio (goal: >= 4 scenarios/s on 2 cores, scaling >= 1.8x). Cluster start-up is excluded: the
clock runs from the first submission to the last row on disk, after each worker has run one
warm-up row (imports, the compiled geometry loaded, the controller's solvers built or loaded:
what a worker pays once, whatever the campaign's size; its CPU seconds are printed apart). On a
machine shared with other work the ratio measures the share of the cores this process got, which
the output states; the workers' CPU seconds per scenario (their process time over the run) do not
depend on that share.

Usage: python benchmarks/bench_campaign.py [FILE] [--scenarios M] [--controller rnmpc|dva]
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

from _measure import load_average, machine_line


def _cpu() -> float:
    return time.process_time()


def _warm(design_raw: dict, scn_row: dict) -> float:
    """One row on this worker, not stored: its CPU seconds (imports, compiled loops, solvers)."""
    from rnmpc_verify.campaign.rows import run_row

    c0 = time.process_time()
    run_row("warm-up", -1, design_raw, scn_row)
    return time.process_time() - c0


def run(design, m: int, controller: str, workers: int, seed: int) -> tuple[float, float, float, float]:
    """(scenarios/s, CPU load average over the run, worker CPU seconds per scenario, warm-up CPU
    seconds per worker) for ``workers`` workers. The CPU seconds are the workers' process time
    over the run (all their threads)."""
    from rnmpc_verify.campaign.runner import connect, execute, plan_campaign
    from rnmpc_verify.campaign.scenario import draw_scenario

    with tempfile.TemporaryDirectory() as tmp:
        plan = plan_campaign(design, Path(tmp) / "c", scenarios=m, seed=seed, controllers=(controller,))
        client, cluster = connect(None, workers)
        try:
            client.submit(sum, [1]).result()          # workers up before the clock starts
            warm = client.run(_warm, design.raw, draw_scenario(design, seed + 1, 0, controller).to_row())
            c0 = client.run(_cpu)
            res = execute(plan, client)
            c1 = client.run(_cpu)
        finally:
            client.close()
            cluster.close()
    cpu = sum(c1[w] - c0[w] for w in c1 if w in c0)
    return res.scenarios_per_s, os.getloadavg()[0], cpu / max(res.rows_written, 1), sum(warm.values()) / len(warm)


def main() -> None:
    from rnmpc_verify.design import load_design

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("file", nargs="?", default=None)
    ap.add_argument("--scenarios", type=int, default=8)
    ap.add_argument("--controller", choices=("rnmpc", "dva"), default="rnmpc")
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args()
    design = load_design(a.file)
    print(machine_line())
    t0 = time.perf_counter()
    one, load1, cpu1, warm1 = run(design, a.scenarios, a.controller, 1, a.seed)
    two, load2, cpu2, warm2 = run(design, a.scenarios, a.controller, 2, a.seed)
    print(f"campaign throughput, {design.name}, {a.controller}, {a.scenarios} scenarios (seed {a.seed}), "
          f"{os.cpu_count()} cores")
    print(f"{'workers':>8} {'scenarios/s':>12} {'load avg (1 min)':>17} {'worker CPU s/scenario':>22}")
    print(f"{1:>8} {one:>12.3f} {load1:>17.2f} {cpu1:>22.3f}")
    print(f"{2:>8} {two:>12.3f} {load2:>17.2f} {cpu2:>22.3f}")
    print(f"scaling 1 -> 2 workers: {two / one:.2f}x (goal >= 1.8x); 2-worker throughput "
          f"{two:.3f} scenarios/s (goal >= 4); a load average above {os.cpu_count()} means other work "
          f"shared the cores; total {time.perf_counter() - t0:.0f} s wall; {load_average()} at the end")
    print(f"warm-up row per worker (outside the clock, once per worker): {warm1:.2f} s CPU (1 worker), "
          f"{warm2:.2f} s CPU (2 workers)")
    print(f"CPU bound: 2 workers on 2 idle cores could run at most 2 / {cpu2:.3f} = {2 / cpu2:.2f} "
          f"scenarios/s (the CPU time measured per scenario; not a measured throughput)")


if __name__ == "__main__":
    main()
