"""Simulation benchmarks (a script, not a timed test): prints the figures and the targets.

* one 512-beam scan of the preset sonar: target < 1 ms (median over poses along the paper's
  route, near the seamounts and the wreck, where the fan sees the most solid);
* the whole paper scenario (about 210 s simulated): target < 10 s wall, per controller.

Run: ``python benchmarks/bench_sim.py [--repeats N] [--controllers rnmpc,dva]``. Timings on a
shared machine are noisy; the medians are what the targets compare.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from rnmpc_verify.design import load_preset
from rnmpc_verify.sim.closed_loop import compute_metrics, make_controller, simulate
from rnmpc_verify.sim.sonar import MultibeamSonar
from rnmpc_verify.sim.world import make_world

SCAN_TARGET_S = 1e-3
SCENARIO_TARGET_S = 10.0


def bench_scan(repeats: int) -> dict:
    design = load_preset()
    world = make_world(design)
    sonar = MultibeamSonar.from_design(design)
    poses = [(450, 1300, 0.0), (600, 1270, 0.3), (760, 1245, 0.1), (3150, 1265, 0.1), (3250, 1240, 0.0),
             (3320, 1240, -0.2), (2000, 1340, 0.0)]
    times, valid = [], []
    for p in poses:
        s = np.array(p, float)
        valid.append(int(sonar.scan(world, s).valid.sum()))
        for _ in range(repeats):
            t0 = time.perf_counter()
            sonar.scan(world, s)
            times.append(time.perf_counter() - t0)
    return {"beams": sonar.beam_count, "median_s": statistics.median(times),
            "p95_s": float(np.percentile(times, 95)), "valid_beams_per_pose": valid}


def bench_scenario(name: str) -> dict:
    design = load_preset()
    ctrl = make_controller(design, name)
    t0 = time.perf_counter()
    traj = simulate(design, ctrl, name=name)
    wall = time.perf_counter() - t0
    m = compute_metrics(traj, design)
    return {"wall_s": wall, "sim_s": float(traj.t[-1]), "end": traj.end_reason,
            "solve_median_s": m.solve_median, "solve_p95_s": m.solve_p95, "solve_max_s": m.solve_max}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=50)
    ap.add_argument("--controllers", default="rnmpc,dva")
    a = ap.parse_args()
    s = bench_scan(a.repeats)
    ok = "meets" if s["median_s"] < SCAN_TARGET_S else "MISSES"
    print(f"scan ({s['beams']} beams): median {s['median_s'] * 1e3:.3f} ms, p95 {s['p95_s'] * 1e3:.3f} ms "
          f"-> {ok} the < {SCAN_TARGET_S * 1e3:.0f} ms target; valid beams per pose {s['valid_beams_per_pose']}")
    for name in a.controllers.split(","):
        name = name.strip()
        make_controller(load_preset(), name)          # build (and compile) outside the timing
        r = bench_scenario(name)
        ok = "meets" if r["wall_s"] < SCENARIO_TARGET_S else "MISSES"
        print(f"paper scenario, {name}: {r['wall_s']:.2f} s wall for {r['sim_s']:.1f} s simulated ({r['end']}); "
              f"solve median {r['solve_median_s'] * 1e3:.3f} ms, p95 {r['solve_p95_s'] * 1e3:.3f} ms, "
              f"max {r['solve_max_s'] * 1e3:.1f} ms -> {ok} the < {SCENARIO_TARGET_S:.0f} s target")


if __name__ == "__main__":
    main()
