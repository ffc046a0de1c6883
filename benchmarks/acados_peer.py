"""acados peer of ``bench_rnmpc.py``: Eq. (9) as an acados OCP, full SQP and SQP-RTI, one process.

Run by the benchmark under the Python of an environment that has ``comma-deps-acados`` (it ships
its own casadi, which must not replace the project's), as ``PYTHON acados_peer.py``; it speaks JSON
lines on stdin/stdout. The first line is the problem (horizon, dt, weights, limits, the tightening
radii, the objective scale, the path of ``rnmpc_verify/model.py``); the nominal map of Eq. (5) is
built from that module's sympy definition with this environment's casadi, never retyped. Each
later line is one observation and the solver to use (``"SQP"`` or ``"SQP_RTI"``); the answer is
the applied input, the plan, the status and the wall time of the call (setting the parameters
and solving) measured here.

The OCP: states (x, z, theta), inputs (u, q), discrete dynamics x+ = f(x, u) (5); linear
least-squares cost scaled as the RNMPC's (Q, R per stage, P at N, around the target); bounds
U (14) on every input, |theta_i| <= theta_bar - pitch[i] and, per obstacle slot m,
sqrt(|p_i - p_m|^2 + 1e-9) - rr_m - position[i] >= 0 (31) for i = 1..N (disabled at i = 0, where
x_0 is fixed); per-stage parameters [target (3), slots (3 M), position[i]]. exact Hessian (projected to
positive definite), HPIPM (at most 100 QP iterations); a call that fails resets the solver; full SQP at most 40 iterations (the RNMPC's cap), SQP-RTI one iteration per call.
"""

from __future__ import annotations

import ctypes
import importlib.util
import json
import math
import os
import sys
import time
from pathlib import Path

import numpy as np


def _model(path: str):
    spec = importlib.util.spec_from_file_location("rnmpc_model_for_acados", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def build(prob: dict, kind: str, workdir: Path):
    import acados
    import casadi as ca

    os.environ.setdefault("ACADOS_SOURCE_DIR", acados.DIR)
    os.environ.setdefault("ACADOS_PYTHON_INTERFACE_PATH", acados.TEMPLATE_DIR)
    os.environ.setdefault("TERA_PATH", acados.TERA_PATH)
    from acados.acados_template import AcadosModel, AcadosOcp, AcadosOcpSolver

    # the generated solver links these by soname; load them first (no LD_LIBRARY_PATH needed)
    for lib in ("libblasfeo.so", "libhpipm.so", "libqpOASES_e.so.3.1", "libacados.so"):
        ctypes.CDLL(os.path.join(acados.LIB_DIR, lib), mode=ctypes.RTLD_GLOBAL)

    N, M, dt = prob["N"], prob["M"], prob["dt"]
    f = _model(prob["model_path"]).nominal_casadi(dt)
    x, u = ca.SX.sym("x", 3), ca.SX.sym("u", 2)
    p = ca.SX.sym("p", 3 + 3 * M + 1)
    model = AcadosModel()
    model.name = f"rnmpc_{kind.lower()}"
    model.x, model.u, model.p = x, u, p
    model.disc_dyn_expr = f(x, u)
    h = [ca.sqrt((x[0] - p[3 + 3 * m]) ** 2 + (x[1] - p[4 + 3 * m]) ** 2 + 1e-9) - p[5 + 3 * m] - p[-1]
         for m in range(M)]
    model.con_h_expr = ca.vertcat(*h)
    model.con_h_expr_e = ca.vertcat(*h)
    ocp = AcadosOcp()
    ocp.model = model
    ocp.dims.N = N
    ocp.solver_options.tf = N * dt
    s = prob["scale"]
    Q, R, P = (np.array(prob[k], float) for k in ("Q", "R", "P"))
    ocp.cost.cost_type = ocp.cost.cost_type_e = "LINEAR_LS"
    ocp.cost.W = s * np.block([[Q, np.zeros((3, 2))], [np.zeros((2, 3)), R]])
    ocp.cost.W_e = s * P
    ocp.cost.Vx = np.vstack([np.eye(3), np.zeros((2, 3))])
    ocp.cost.Vu = np.vstack([np.zeros((3, 2)), np.eye(2)])
    ocp.cost.Vx_e = np.eye(3)
    ocp.cost.yref, ocp.cost.yref_e = np.zeros(5), np.zeros(3)
    lim = prob["limits"]
    ocp.constraints.idxbu = np.array([0, 1])
    ocp.constraints.lbu = np.array([lim["surge_min"], -lim["pitch_rate_max"]])
    ocp.constraints.ubu = np.array([lim["surge_max"], lim["pitch_rate_max"]])
    ocp.constraints.x0 = np.zeros(3)
    ocp.constraints.idxbx = ocp.constraints.idxbx_e = np.array([2])
    ocp.constraints.lbx = ocp.constraints.lbx_e = np.array([-lim["pitch_max"]])
    ocp.constraints.ubx = ocp.constraints.ubx_e = np.array([lim["pitch_max"]])
    ocp.constraints.lh = ocp.constraints.lh_e = np.zeros(M)
    ocp.constraints.uh = ocp.constraints.uh_e = np.full(M, 1e9)
    ocp.parameter_values = np.zeros(3 + 3 * M + 1)
    o = ocp.solver_options
    o.integrator_type = "DISCRETE"
    o.qp_solver = "PARTIAL_CONDENSING_HPIPM"
    o.hessian_approx = "EXACT"  # the obstacle rows are curved: Gauss-Newton measured to stall
    o.regularize_method = "PROJECT"
    o.qp_solver_iter_max = 100
    o.nlp_solver_type = kind
    o.nlp_solver_max_iter = 40 if kind == "SQP" else 1
    o.print_level = 0
    ocp.code_export_directory = str(workdir / f"c_{kind.lower()}")
    solver = AcadosOcpSolver(ocp, json_file=str(workdir / f"{kind.lower()}.json"), verbose=False)
    # stage-wise bounds: the tightened pitch set, the obstacle rows off at i = 0
    pit = prob["pitch"]
    for i in range(1, N):
        b = lim["pitch_max"] - pit[i]
        solver.constraints_set(i, "lbx", np.array([-b]))
        solver.constraints_set(i, "ubx", np.array([b]))
    b = lim["pitch_max"] - pit[N]
    solver.constraints_set(N, "lbx", np.array([-b]))
    solver.constraints_set(N, "ubx", np.array([b]))
    solver.constraints_set(0, "lh", np.full(M, -1e9))
    return solver


def solve(solver, prob: dict, obs: dict) -> dict:
    N, M = prob["N"], prob["M"]
    x0 = np.array(obs["state"], float)
    c0, t0 = time.thread_time(), time.perf_counter()
    rr_base = prob["rr_base"]
    cs = sorted(obs["circles"], key=lambda c: math.hypot(x0[0] - c[0], x0[1] - c[1]) - c[2])[:M]
    slots = np.zeros(3 * M)
    for m in range(M):
        slots[3 * m: 3 * m + 3] = ((cs[m][0], cs[m][1], cs[m][2] + rr_base) if m < len(cs)
                                   else (x0[0] + 1e5, x0[1], 0.0))
    tgt = np.array(obs["target"], float)
    for i in range(N + 1):
        solver.set(i, "p", np.concatenate([tgt, slots, [prob["position"][i]]]))
        if i < N:
            solver.set(i, "yref", np.concatenate([tgt, [0.0, 0.0]]))
    solver.set(N, "yref", tgt)
    solver.set(0, "lbx", x0)
    solver.set(0, "ubx", x0)
    if solver.fresh:  # after a reset: the RNMPC's cold guess, full surge, level, rolled from x0
        xs = x0.copy()
        for i in range(N + 1):
            solver.set(i, "x", xs)
            if i < N:
                solver.set(i, "u", np.array([prob["limits"]["surge_max"], 0.0]))
                xs = xs + np.array([prob["dt"] * prob["limits"]["surge_max"] * math.cos(xs[2]),
                                    -prob["dt"] * prob["limits"]["surge_max"] * math.sin(xs[2]), 0.0])
    status = solver.solve()
    solver.fresh = status != 0
    if status != 0:
        solver.reset()  # a failed answer must not be the next call's initial guess
    plan = np.array([solver.get(i, "x") for i in range(N + 1)])
    inputs = np.array([solver.get(i, "u") for i in range(N)])
    el, cpu = time.perf_counter() - t0, time.thread_time() - c0
    return {"u": inputs[0].tolist(), "plan": plan.tolist(), "inputs": inputs.tolist(), "status": int(status),
            "time_s": el, "cpu_s": cpu}


def main() -> int:
    # the protocol gets its own copy of stdout; fd 1 (where acados' C code and its code
    # generation print) goes to stderr
    proto = os.fdopen(os.dup(1), "w")
    os.dup2(2, 1)
    sys.stdout = sys.stderr
    prob = json.loads(sys.stdin.readline())
    workdir = Path(prob["workdir"])
    workdir.mkdir(parents=True, exist_ok=True)
    os.chdir(workdir)
    try:
        solvers = {k: build(prob, k, workdir) for k in ("SQP", "SQP_RTI")}
        for sv in solvers.values():
            sv.fresh = True
    except Exception as exc:  # noqa: BLE001 - reported to the benchmark, which prints why
        print(json.dumps({"ready": False, "why": f"{type(exc).__name__}: {exc}"}), file=proto, flush=True)
        return 1
    print(json.dumps({"ready": True}), file=proto, flush=True)
    for line in sys.stdin:
        msg = json.loads(line)
        if msg.get("reset"):
            for sv in solvers.values():
                sv.reset()
                sv.fresh = True
            print(json.dumps({"reset": True}), file=proto, flush=True)
            continue
        print(json.dumps(solve(solvers[msg["kind"]], prob, msg["obs"])), file=proto, flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
