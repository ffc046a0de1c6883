"""Simulation benchmarks (a script, not a timed test): prints the figures, the targets and the ratios.

* one 512-beam scan of the preset sonar: target < 1 ms (median over poses along the paper's
  route, near the seamounts and the wreck, where the fan sees the most solid);
* the altimeter and the clearance per plant step: the altimeter's seabed march against the
  general ray cast (``World.ray_cast``, the code it replaced) on the states of a DVA run of the
  paper's scenario, interleaved in the same run; the answers are compared too;
* the whole paper scenario (about 210 s simulated): target <= 0.5 s wall, per controller, with
  the controller's share (sum of its call times) and its solver statistics.

Run: ``python benchmarks/bench_sim.py [--repeats N] [--controllers rnmpc,dva]``. Timings on a
shared machine are noisy; the medians are what the targets compare.
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import time

import numpy as np

from rnmpc_verify.design import load_preset
from rnmpc_verify.sim import compute_metrics, make_controller, simulate
from rnmpc_verify.sim.sonar import MultibeamSonar
from rnmpc_verify.sim.world import make_world

SCAN_TARGET_S = 1e-3
SCENARIO_TARGET_S = 0.5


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


def bench_geometry() -> dict:
    """Per plant state: altimeter (seabed march) vs the general ray cast, and the clearance."""
    design = load_preset()
    world = make_world(design)
    states = simulate(design, make_controller(design, "dva"), name="dva").states[::4]
    fast, general, dist, mismatch = [], [], [], 0
    for s in states:
        d = np.array([[math.sin(s[2]), math.cos(s[2])]])
        t0 = time.perf_counter()
        a = world.altimeter(s, 1000.0)
        t1 = time.perf_counter()
        r = world.ray_cast(s[:2], d, 1000.0)[0]
        t2 = time.perf_counter()
        world.clearance(s, design.vehicle.collision_radius)
        t3 = time.perf_counter()
        fast.append(t1 - t0), general.append(t2 - t1), dist.append(t3 - t2)
        ref = None if not np.isfinite(r) else float(r)
        mismatch += not ((a is None and ref is None) or (a is not None and ref is not None
                                                        and math.isclose(a, ref, rel_tol=1e-12, abs_tol=1e-12)))
    return {"states": len(states), "alt_fast_s": statistics.median(fast),
            "alt_general_s": statistics.median(general), "clearance_s": statistics.median(dist),
            "mismatch": mismatch}


def bench_scenario(name: str) -> dict:
    design = load_preset()
    ctrl = make_controller(design, name)
    if hasattr(ctrl, "prepare"):
        ctrl.prepare()                      # build (and compile) outside the timing
    simulate(design, ctrl, name=name)       # one warm-up run: every fallback solver built
    c0, t0 = time.process_time(), time.perf_counter()
    traj = simulate(design, ctrl, name=name)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    m = compute_metrics(traj, design)
    return {"wall_s": wall, "cpu_s": cpu, "sim_s": float(traj.t[-1]), "end": traj.end_reason,
            "ctrl_s": float(np.sum(traj.solve_time)), "m": m}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=50)
    ap.add_argument("--controllers", default="rnmpc,dva")
    a = ap.parse_args()
    print(f"machine: {os.cpu_count()} cores, load average {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    s = bench_scan(a.repeats)
    ok = "meets" if s["median_s"] < SCAN_TARGET_S else "MISSES"
    print(f"scan ({s['beams']} beams): median {s['median_s'] * 1e3:.3f} ms, p95 {s['p95_s'] * 1e3:.3f} ms "
          f"-> {ok} the < {SCAN_TARGET_S * 1e3:.0f} ms target; valid beams per pose {s['valid_beams_per_pose']}")
    g = bench_geometry()
    print(f"geometry over {g['states']} states of the paper's route: altimeter {g['alt_fast_s'] * 1e6:.1f} us "
          f"(general ray cast {g['alt_general_s'] * 1e6:.1f} us: {g['alt_general_s'] / g['alt_fast_s']:.1f}x), "
          f"clearance {g['clearance_s'] * 1e6:.1f} us; answers differing beyond 1e-12: {g['mismatch']}")
    for name in a.controllers.split(","):
        name = name.strip()
        r = bench_scenario(name)
        ok = "meets" if r["wall_s"] <= SCENARIO_TARGET_S else "MISSES"
        m = r["m"]
        st = m.solver
        print(f"paper scenario, {name}: {r['wall_s']:.2f} s wall ({r['cpu_s']:.2f} s CPU) for {r['sim_s']:.1f} s "
              f"simulated ({r['end']}), controller {r['ctrl_s']:.2f} s (wall) of it -> {ok} the <= "
              f"{SCENARIO_TARGET_S:g} s target (wall; CPU: "
              f"{'meets' if r['cpu_s'] <= SCENARIO_TARGET_S else 'MISSES'}); "
              f"call median {m.solve_median * 1e3:.3f} ms, p95 {m.solve_p95 * 1e3:.3f} ms, "
              f"max {m.solve_max * 1e3:.1f} ms; steps primary/fallback {st.primary_steps}/{st.fallback_steps} "
              f"{st.steps_by_stage}")


if __name__ == "__main__":
    main()
