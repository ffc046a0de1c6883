"""Simulation benchmarks (a script, not a timed test): prints the figures, the targets and the ratios.

* one 512-beam scan of the preset sonar: target < 1 ms (median over poses along the paper's
  route, near the seamounts and the wreck, where the fan sees the most solid);
* the altimeter and the clearance per plant step: the altimeter's seabed march against the
  general ray cast (``World.ray_cast``, the code it replaced) on the states of a DVA run of the
  paper's scenario, interleaved in the same run; the answers are compared too;
* the whole paper scenario (about 210 s simulated): target <= 0.5 s of CPU, per controller, with
  the controller's share (the CPU time of its calls) and the simulator's (the rest), and its solver
  statistics.

Every figure is CPU time (user + sys) beside wall time, with the load average (the machine is shared).

Run: ``python benchmarks/bench_sim.py [--repeats N] [--controllers rnmpc,dva] [--split]`` (``--split``:
also one mission's CPU time by part: the sonar's scans, clearances, altimeters, RK4, the obstacle
memory, the waypoint checks, the controller's calls and the rest of the loop).
``--closed-loops N`` instead runs each controller on the campaign's N admissible adversarial heave
profiles (``campaign.adversarial``, seed 0) on the preset's world and prints, per run and per
controller, the end, the least clearance, the time below d_min and the controller's CPU (per
mission, p95 and max per call). ``rnmpc_bounded`` names the RNMPC with ``BOUNDED_WORK``. Timings on a
shared machine are noisy; the medians of the CPU times are what the targets compare.
"""

from __future__ import annotations

import argparse
import math
import statistics
import time

import rnmpc_verify  # noqa: F401  # isort: skip  # first: caps numpy at AVX2 (rnmpc_verify._numerics)
import numpy as np
from _measure import Span, load_average, machine_line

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
    times, cpus, valid = [], [], []
    for p in poses:
        s = np.array(p, float)
        valid.append(int(sonar.scan(world, s).valid.sum()))
        for _ in range(repeats):
            with Span() as sp:
                sonar.scan(world, s)
            times.append(sp.wall)
            cpus.append(sp.cpu)
    # the closed loop casts a control interval's scans together (MultibeamSonar.scans)
    batch = np.array([np.array(p, float) + [4.0 * k, 0.0, 0.0]
                      for p in poses for k in range(5)])
    per = []
    for _ in range(max(1, repeats // 5)):
        with Span() as sp:
            sonar.scans(world, batch, [0.0] * len(batch))
        per.append(sp.cpu / len(batch))
    return {"beams": sonar.beam_count, "median_s": statistics.median(times),
            "p95_s": float(np.percentile(times, 95)), "cpu_median_s": statistics.median(cpus),
            "batched_cpu_s": statistics.median(per), "valid_beams_per_pose": valid}


def bench_geometry() -> dict:
    """Per plant state: altimeter (seabed march) vs the general ray cast, and the clearance."""
    design = load_preset()
    world = make_world(design)
    states = simulate(design, make_controller(design, "dva"), name="dva").states[::4]
    fast, general, dist, mismatch = [], [], [], 0
    for s in states:
        d = np.array([[math.sin(s[2]), math.cos(s[2])]])
        t0 = time.process_time()
        a = world.altimeter(s, 1000.0)
        t1 = time.process_time()
        r = world.ray_cast(s[:2], d, 1000.0)[0]
        t2 = time.process_time()
        world.clearance(s, design.vehicle.collision_radius)
        t3 = time.process_time()
        fast.append(t1 - t0), general.append(t2 - t1), dist.append(t3 - t2)
        ref = None if not np.isfinite(r) else float(r)
        mismatch += not ((a is None and ref is None) or (a is not None and ref is not None
                                                        and math.isclose(a, ref, rel_tol=1e-12, abs_tol=1e-12)))
    # the closed loop's form: 20 plant states at once (World.altimeters, World.clearances)
    batches = [states[i : i + 20] for i in range(0, len(states) - 19, 20)]
    with Span() as sp:
        for b in batches:
            world.altimeters(b, 1000.0)
            world.clearances(b, design.vehicle.collision_radius)
    per_state = sp.cpu / max(1, 20 * len(batches))
    return {"states": len(states), "batched_s": per_state, "alt_fast_s": statistics.median(fast),
            "alt_general_s": statistics.median(general), "clearance_s": statistics.median(dist),
            "mismatch": mismatch}


def bench_scenario(name: str) -> dict:
    design = load_preset()
    ctrl = _controller(design, name)
    if hasattr(ctrl, "prepare"):
        ctrl.prepare()                      # build (and compile) outside the timing
    simulate(design, ctrl, name=name)       # one warm-up run: every fallback solver built
    timed = _Timed(ctrl)
    with Span() as sp:
        traj = simulate(design, timed, name=name)
    m = compute_metrics(traj, design)
    return {"wall_s": sp.wall, "cpu_s": sp.cpu, "sim_s": float(traj.t[-1]), "end": traj.end_reason,
            "ctrl_s": float(np.sum(traj.solve_time)), "ctrl_cpu_s": timed.cpu, "m": m, "load": load_average()}


def bench_split(name: str) -> tuple[float, dict[str, float]]:
    """One mission's CPU time by part: the simulator's parts (wrapped for the run, then restored)
    and the controller's calls; (total CPU, {part: CPU})."""
    from rnmpc_verify.sim import loop
    from rnmpc_verify.sim.sonar import MultibeamSonar, ObstacleMemory
    from rnmpc_verify.sim.world import World

    design = load_preset()
    ctrl = _controller(design, name)
    if hasattr(ctrl, "prepare"):
        ctrl.prepare()
    simulate(design, ctrl, name=name)  # warm-up: solvers built, compiled loops loaded
    parts: dict[str, float] = {}
    saved = []

    def wrap(owner, attr: str, label: str) -> None:
        f = getattr(owner, attr)
        saved.append((owner, attr, f))

        def timed(*a, **k):
            c0 = time.process_time()
            try:
                return f(*a, **k)
            finally:
                parts[label] = parts.get(label, 0.0) + time.process_time() - c0

        setattr(owner, attr, timed)

    for owner, attr, label in ((loop, "rk4_steps", "RK4 (plant)"), (World, "clearances", "clearances"),
                               (World, "altimeters", "altimeters"), (MultibeamSonar, "scans", "sonar scans"),
                               (ObstacleMemory, "circles_for", "obstacle memory (circles)"),
                               (loop._Run, "_waypoints", "waypoint checks")):
        wrap(owner, attr, label)
    timed = _Timed(ctrl)
    try:
        with Span() as sp:
            simulate(design, timed, name=name)
    finally:
        for owner, attr, f in saved:
            setattr(owner, attr, f)
    parts["controller calls"] = timed.cpu
    parts["rest of the loop"] = sp.cpu - sum(parts.values())
    return sp.cpu, parts


def _controller(design, name: str):
    """A controller by name: those of ``make_controller``, and ``rnmpc_bounded`` (the RNMPC with
    :data:`~rnmpc_verify.control.rnmpc.BOUNDED_WORK`)."""
    if name == "rnmpc_bounded":
        from rnmpc_verify.control.rnmpc import BOUNDED_WORK, RNMPC

        return RNMPC(design, **BOUNDED_WORK)
    return make_controller(design, name)


def bench_closed_loops(names: list[str], n: int, seed: int = 0) -> list[dict]:
    """Each controller on the campaign's admissible adversarial heave families (held, state
    feedback, bang-bang, sinusoid, random piecewise constant; |w| <= w_bar at every instant) on the
    preset's world: what a bound on the work costs in the closed loop. One row per (profile,
    controller): end, least clearance, time below d_min, controller CPU, p95 and max call CPU."""
    from rnmpc_verify.campaign.adversarial import adversarial_scenarios
    from rnmpc_verify.campaign.scenario import build

    design = load_preset()
    rows = []
    for scn in adversarial_scenarios(design, n, seed):
        d, world, dist = build(design, scn)
        for name in names:
            ctrl = _controller(d, name)
            if hasattr(ctrl, "prepare"):
                ctrl.prepare()
            timed = _Timed(ctrl)
            traj = simulate(d, timed, world=world, disturbance=dist, name=name)
            m = compute_metrics(traj, d)
            calls = np.array(timed.calls)
            rows.append({"profile": f"{scn.heave_kind} {scn.heave_period:g}", "index": scn.index, "controller": name, "end": traj.end_reason,
                         "min_clearance": m.min_clearance, "below_s": m.time_below_d_min,
                         "cpu_s": timed.cpu, "p95_s": float(np.percentile(calls, 95)),
                         "max_s": float(calls.max()), "fallback_steps": m.solver.fallback_steps})
    return rows


class _Timed:
    """The controller with the CPU time of its calls counted (the rest of a run is the simulator's)."""

    def __init__(self, ctrl) -> None:
        self.ctrl, self.cpu, self.calls = ctrl, 0.0, []

    def reset(self) -> None:
        self.ctrl.reset()

    def __call__(self, obs):
        c0 = time.process_time()
        try:
            return self.ctrl(obs)
        finally:
            self.calls.append(time.process_time() - c0)
            self.cpu += self.calls[-1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=50)
    ap.add_argument("--controllers", default="rnmpc,dva")
    ap.add_argument("--split", action="store_true", help="also one mission's CPU time by part, per controller")
    ap.add_argument("--closed-loops", type=int, default=0, metavar="N",
                    help="also every controller on N admissible adversarial heave profiles (the campaign's)")
    a = ap.parse_args()
    print(machine_line())
    if a.closed_loops:
        print_closed_loops([c.strip() for c in a.controllers.split(",")], a.closed_loops)
        return
    s = bench_scan(a.repeats)
    ok = "meets" if s["median_s"] < SCAN_TARGET_S else "MISSES"
    print(f"scan ({s['beams']} beams): median {s['median_s'] * 1e3:.3f} ms wall, "
          f"{s['cpu_median_s'] * 1e3:.3f} ms CPU, p95 {s['p95_s'] * 1e3:.3f} ms wall -> {ok} the < "
          f"{SCAN_TARGET_S * 1e3:.0f} ms target; batched as the loop does (5 per interval): "
          f"{s['batched_cpu_s'] * 1e3:.3f} ms CPU per scan; valid beams per pose {s['valid_beams_per_pose']}")
    g = bench_geometry()
    print(f"geometry over {g['states']} states of the paper's route (CPU): altimeter "
          f"{g['alt_fast_s'] * 1e6:.1f} us (general ray cast {g['alt_general_s'] * 1e6:.1f} us: "
          f"{g['alt_general_s'] / g['alt_fast_s']:.1f}x), "
          f"clearance {g['clearance_s'] * 1e6:.1f} us; both batched 20 states at a time as the loop does: "
          f"{g['batched_s'] * 1e6:.1f} us per state; answers differing beyond 1e-12: {g['mismatch']}")
    for name in a.controllers.split(","):
        name = name.strip()
        r = bench_scenario(name)
        m = r["m"]
        st = m.solver
        sim_cpu = r["cpu_s"] - r["ctrl_cpu_s"]
        print(f"paper scenario, {name}: {r['cpu_s']:.2f} s CPU ({r['wall_s']:.2f} s wall) for "
              f"{r['sim_s']:.1f} s simulated ({r['end']}): controller {r['ctrl_cpu_s']:.2f} s CPU, "
              f"simulator {sim_cpu:.2f} s CPU "
              f"-> {'meets' if r['cpu_s'] <= SCENARIO_TARGET_S else 'MISSES'} the <= {SCENARIO_TARGET_S:g} s "
              f"CPU target (simulator alone: {'meets' if sim_cpu <= SCENARIO_TARGET_S else 'misses'}); "
              f"call median {m.solve_median * 1e3:.3f} ms, p95 {m.solve_p95 * 1e3:.3f} ms, "
              f"max {m.solve_max * 1e3:.1f} ms (wall); steps primary/fallback {st.primary_steps}/"
              f"{st.fallback_steps} {st.steps_by_stage}; {r['load']}")
        if a.split:
            tot, parts = bench_split(name)
            print(f"  split of one {name} mission, {tot:.3f} s CPU: " + ", ".join(
                f"{k} {v:.3f} s ({100 * v / tot:.0f} %)" for k, v in sorted(parts.items(), key=lambda kv: -kv[1])))


def print_closed_loops(names: list[str], n: int) -> None:
    rows = bench_closed_loops(names, n)
    print(f"closed loops on {n} admissible adversarial heave profiles (campaign families, seed 0), CPU time:")
    print(f"{'row':>4} {'profile':<18} {'controller':<14} {'end':<22} {'min clr m':>9} {'below s':>8} {'ctrl s':>7} "
          f"{'p95 ms':>7} {'max ms':>7} {'fallbk':>6}")
    for r in rows:
        print(f"{r['index']:>4} {r['profile']:<18} {r['controller']:<14} {r['end']:<22} {r['min_clearance']:9.2f} {r['below_s']:8.1f} "
              f"{r['cpu_s']:7.3f} {r['p95_s'] * 1e3:7.2f} {r['max_s'] * 1e3:7.1f} {r['fallback_steps']:6d}")
    for name in names:
        mine = [r for r in rows if r["controller"] == name]
        allc = np.array([r["p95_s"] for r in mine])
        print(f"  {name}: {sum(r['end'] == 'completed' for r in mine)}/{len(mine)} completed, "
              f"{sum(r['end'] == 'collision' for r in mine)} collisions, least clearance "
              f"{min(r['min_clearance'] for r in mine):.2f} m, runs below d_min "
              f"{sum(r['below_s'] > 0 for r in mine)}, controller CPU per mission median "
              f"{statistics.median(r['cpu_s'] for r in mine):.3f} s, worst p95 {allc.max() * 1e3:.2f} ms, "
              f"worst call {max(r['max_s'] for r in mine) * 1e3:.1f} ms")
    print(f"  {load_average()}")


if __name__ == "__main__":
    main()
