"""Record the closed-loop golden of the preset (run once before a refactor of control/ or sim/).

What it records, per run (preset world, ``rnmpc`` and ``dva``; disturbance seeds s0 and s0 + 1 as
``rnmpc-verify compare --seeds 2`` runs them): end reason, completion, min clearance, the number
of control steps, every status, the first ``FIRST`` applied inputs and the metrics that do not
depend on wall time. ``test_loop_golden.py`` compares a fresh run against it.

Run: ``python tests/unit/sim/make_loop_golden.py`` (about a minute).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from rnmpc_verify.design import load_preset
from rnmpc_verify.sim import compute_metrics, make_controller, make_disturbance, make_world, simulate

GOLDEN = Path(__file__).with_name("loop_golden.json")
FIRST = 40
#: the controller events that record the fallback chain
CHAIN = ("fallback:", "solve_failed:", "solve_rejected:", "infeasible_step1:")
#: metrics that depend only on the trajectory (not on wall-clock solve times)
KEYS = ("end_reason", "completion_time", "min_clearance", "time_below_d_min", "min_altimeter",
        "pitch_max_abs", "failed_steps", "controller_failures", "steps", "closest_approach")


def run(design, name: str) -> dict:
    world = make_world(design)
    tr = simulate(design, make_controller(design, name), world=world,
                  disturbance=make_disturbance(design), name=name)
    m = compute_metrics(tr, design).to_dict()
    return {"metrics": {k: m[k] for k in KEYS}, "status": list(tr.status),
            "inputs": tr.inputs[:FIRST].tolist(), "final_state": tr.states[-1].tolist(),
            "t_end": float(tr.t[-1]),
            # the fallback chain's events (compile and cache notes vary from run to run)
            "chain": [[e.t, e.detail] for e in tr.events if e.kind == "controller"
                      and e.detail.startswith(CHAIN)]}


def record() -> dict:
    base = load_preset()
    out = {}
    for i in range(2):
        seed = base.disturbance.seed + i
        d = base if i == 0 else base.replace("disturbance.seed", seed)
        for name in ("rnmpc", "dva"):
            out[f"{name}/seed{seed}"] = run(d, name)
    return out


if __name__ == "__main__":
    GOLDEN.write_text(json.dumps(record(), indent=1) + "\n", encoding="utf-8")
    print(f"wrote {GOLDEN}")
    print(json.dumps({k: v["metrics"] for k, v in json.loads(GOLDEN.read_text()).items()}, indent=1))
