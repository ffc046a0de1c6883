"""Benchmark of the falsifier (a script that prints figures; never a timed test).

CMA-ES (``campaign.falsify``, method "cma") against uniform random search at an equal simulation
budget, and PSY-TaLiRo (``psy-taliro``: its DualAnnealing and UniformRandom optimizers over the
same K heave values) as a peer where it is installed: the minimum clearance robustness found
after n simulations, the median over the seeds, side by side. Every method scores a candidate
with the same closed-loop run (``campaign.rows.run_row``), so the numbers are comparable.

Default mission: the preset's start to x = 900 m over its first seamount (the crest that a held
w = +w_bar takes the RNMPC below d_min over), 150 s, K = 6 segments of 25 s.

Usage: python benchmarks/bench_falsify.py [--budget B] [--seeds S] [--segments K] [--full] [--world-mounts M]
"""

from __future__ import annotations

import argparse
import math
import os
import time

import rnmpc_verify  # noqa: F401  # isort: skip  # first: caps numpy at AVX2 (rnmpc_verify._numerics)
import numpy as np


def _psy_taliro(design, budget: int, segments: int, seed: int, optimizer: str,
                mounts: int = 0) -> list[float] | None:
    """Robustness of each PSY-TaLiRo evaluation in order, or None when it is not installed."""
    try:
        import staliro
        from staliro.optimizers import DualAnnealing, UniformRandom
    except ImportError:
        return None
    from rnmpc_verify.campaign.falsify import piecewise_scenario, world_from_unit
    from rnmpc_verify.campaign.rows import run_row
    from rnmpc_verify.campaign.scenario import world_admissible
    from rnmpc_verify.campaign.specs import waypoint_time_bounds

    seg = sum(waypoint_time_bounds(design)) / segments
    wb = design.limits.heave_max
    names = [f"x{j}" for j in range(segments + 3 * mounts)]
    hist: list[float] = []

    @staliro.costfunc
    def cost(inputs):
        # the same candidate mapping as campaign.falsify: heave values, then the seamounts
        x = np.array([inputs.static[n] for n in names], float)
        scn = piecewise_scenario(design, x[:segments] * wb, seg, "rnmpc", len(hist), seed,
                                 world_from_unit(design, x[segments:]))
        if scn.mounts_x and not world_admissible(design, scn):
            v = math.inf
        else:
            v = float(run_row("bench", -1, design.raw, scn.to_row())["rob_clearance"])
        v = math.inf if math.isnan(v) else v
        hist.append(v)
        return v if math.isfinite(v) else 1e9

    opt = DualAnnealing() if optimizer == "dual_annealing" else UniformRandom()
    opts = staliro.TestOptions(static_inputs={n: (-1.0, 1.0) for n in names}, iterations=budget, runs=1,
                               seed=seed + 1)
    staliro.staliro(cost, opt, opts)
    return hist[:budget]


def _ours(design, budget: int, segments: int, seed: int, method: str, mounts: int = 0) -> list[float]:
    from rnmpc_verify.campaign.falsify import falsify

    return list(falsify(design, spec="clearance", segments=segments, budget=budget, seed=seed,
                        method=method, world_mounts=mounts).history)


def main() -> None:
    from rnmpc_verify.design import load_preset

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--budget", type=int, default=16)
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--segments", type=int, default=6)
    ap.add_argument("--full", action="store_true", help="the preset's whole mission (slow)")
    ap.add_argument("--world-mounts", type=int, default=0,
                    help="seamounts varied with the heave (campaign.falsify world_mounts; default 0)")
    a = ap.parse_args()
    m = a.world_mounts
    design = load_preset()
    if not a.full:
        design = design.replace("mission.waypoints", [[900.0, 1300.0]])
    methods = {"cma-es (ours)": lambda s: _ours(design, a.budget, a.segments, s, "cma", m),
               "uniform random (ours)": lambda s: _ours(design, a.budget, a.segments, s, "random", m),
               "psy-taliro dual annealing": lambda s: _psy_taliro(design, a.budget, a.segments, s,
                                                                  "dual_annealing", m),
               "psy-taliro uniform random": lambda s: _psy_taliro(design, a.budget, a.segments, s,
                                                                  "uniform", m)}
    curves: dict[str, np.ndarray] = {}
    secs: dict[str, float] = {}
    cpus: dict[str, float] = {}
    missing = []
    for name, fn in methods.items():
        t0, c0 = time.perf_counter(), time.process_time()
        runs = []
        for s in range(a.seeds):
            h = fn(s)
            if h is None:
                break
            runs.append(np.minimum.accumulate(np.array(h, float)))
        if not runs:
            missing.append(name)
            continue
        curves[name] = np.median(np.vstack(runs), axis=0)
        secs[name] = time.perf_counter() - t0
        cpus[name] = time.process_time() - c0
    marks = sorted({max(1, a.budget * q // 4) for q in (1, 2, 3, 4)})
    where = "full mission" if a.full else "to x = 900 m"
    print(f"falsification of clearance >= d_min, {design.name} {where}, "
          f"RNMPC, K = {a.segments} heave segments in [-w_bar, w_bar], budget {a.budget} simulations, "
          f"median over {a.seeds} seeds of the min robustness found after n simulations [m] "
          f"(< 0: a counterexample)")
    from rnmpc_verify.campaign.falsify import search_space

    for k, v in search_space(design, a.segments, m):
        print(f"  search space, {k}: {v}")
    print(f"  machine: {os.cpu_count()} cores, load average {' '.join(f'{x:.2f}' for x in os.getloadavg())} "
          "at the end")
    w = max(len(n) for n in curves) if curves else 10
    print(" " * w + "".join(f"{'n=' + str(n):>10}" for n in marks) + f"{'CPU [s]':>10}{'wall [s]':>10}")
    for name, c in curves.items():
        print(f"{name:<{w}}" + "".join(f"{c[n - 1]:>+10.3f}" for n in marks)
              + f"{cpus[name]:>10.0f}{secs[name]:>10.0f}")
    for name in missing:
        print(f"{name}: not installed (pip install psy-taliro)")


if __name__ == "__main__":
    main()
