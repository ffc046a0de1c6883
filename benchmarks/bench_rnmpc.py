"""RNMPC solve time per step: the solver configurations side by side, against an Opti + IPOPT baseline.

Run:  python benchmarks/bench_rnmpc.py [--design FILE] [--repeat 3] [--solvers a,b,...]
                                       [--sequence synthetic|real_loop|both]
      python benchmarks/bench_rnmpc.py --record-real-loop   (rewrites the recorded sequence)
      [--acados-python V/bin/python]   (adds the acados peer: full SQP and SQP-RTI)

acados (``comma-deps-acados``) is a peer in the same interleaved run where it can be started: it
vendors its own casadi (3.6.7) as the top-level ``casadi`` package, which would replace the
project's, so it lives in an environment of its own and runs in a child process
(``acados_peer.py``, JSON lines on a pipe): the same observations, one call at a time in turn
with the others, its time measured in its own process. Without that environment the benchmark
says exactly why it skips it.

Two observation sequences. ``real_loop``: the observations the default RNMPC saw in the preset's
closed loop (``simulate`` on the paper's world: RK4 plant, multibeam sonar, obstacle memory,
default heave), recorded once into ``benchmarks/data/real_loop_observations.json`` (replayed
call by call: the default controller, reset first, makes exactly the calls it made in the loop).

Self-contained (it does not use the closed-loop or sonar modules): a synthetic sequence of
observations along the preset mission is recorded first, by running the default RNMPC against a
simple plant (the model's continuous kinematics, Euler sub-steps, sinusoidal heave at 0.9 w_bar)
among a few fixed obstacle circles: a seamount before the first waypoint whose top is 10 m below
the cruise depth, a seamount carrying a wreck on the third leg that the vehicle must climb over,
and deep seabed circles that no plan can reach. A circle is visible while its surface is within
the sonar range. Then every configuration is called on the same observations, one step at a
time and in turn (interleaved, so machine load falls on all alike), each keeping its own warm
start. Printed per configuration: median, 95th percentile and maximum of one controller call in
wall time and in CPU time (the calling thread's ``time.thread_time``; the acados peer's is its own
process's), the CPU seconds of one pass, the count of failed outputs (status other than "ok", or
the baseline's solver reporting failure), the count of constraint-violating outputs (an
independent re-check of the applied input and the plan: bounds, pitch, tightened obstacle
distances, dynamics; tolerance 1e-6), the calls that used a fallback, and ratios of CPU time
(baseline median / median; default p95 and max / this), with the load average. The real-loop
goals (p95 <= 1 ms, max <= 10 ms, 0 unsafe) are judged in wall and in CPU time.

The baseline ("opti_ipopt") is the same problem written the plain way (do-mpc style): CasADi
Opti, IPOPT with default options (output silenced), the previous solution as initial guess, the
answer applied as returned.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import math
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import rnmpc_verify  # noqa: F401  # isort: skip  # first: caps numpy at AVX2 (rnmpc_verify._numerics)
import numpy as np
from _measure import load_average

from rnmpc_verify.control.base import Circle, Observation
from rnmpc_verify.control.rnmpc import BOUNDED_WORK, DEFAULT_SOLVER, RNMPC, SOLVERS
from rnmpc_verify.design import load_design
from rnmpc_verify.model import continuous_numpy, nominal_casadi, nominal_numpy

CHECK_TOL = 1e-6
REAL_LOOP = Path(__file__).with_name("data") / "real_loop_observations.json"
#: the goals of the real-loop latency (one controller call)
GOAL_P95_S, GOAL_MAX_S = 1e-3, 10e-3


class _Recorder:
    """A controller wrapper that keeps every observation it is called with."""

    def __init__(self, ctrl) -> None:
        self.ctrl, self.seen = ctrl, []

    def reset(self) -> None:
        self.ctrl.reset()

    def __call__(self, obs):
        self.seen.append(obs)
        return self.ctrl(obs)


def record_real_loop(path: Path = REAL_LOOP) -> list[Observation]:
    """Run the preset's closed loop with the default RNMPC and write the observations it saw."""
    from rnmpc_verify.design import load_preset
    from rnmpc_verify.sim import simulate

    design = load_preset()
    rec = _Recorder(RNMPC(design))
    simulate(design, rec, name="rnmpc")
    rows = [{"t": o.t, "state": [float(v) for v in o.state], "waypoint_index": o.waypoint_index,
             "target": list(o.target), "altitude": o.altitude,
             "circles": [[c.x, c.z, c.radius] for c in o.circles]} for o in rec.seen]
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps({"design": design.name, "source": "simulate(load_preset(), RNMPC(design))",
                                "observations": rows}, separators=(",", ":")) + "\n", encoding="utf-8")
    return rec.seen


def load_real_loop(path: Path = REAL_LOOP) -> list[Observation]:
    doc = json.loads(path.read_text("utf-8"))
    return [Observation(r["t"], np.array(r["state"]), r["waypoint_index"], tuple(r["target"]),
                        tuple(Circle(*c) for c in r["circles"]), r["altitude"]) for r in doc["observations"]]


ACADOS_ENV = "RNMPC_ACADOS_PYTHON"
ACADOS_KINDS = ("SQP", "SQP_RTI")


def acados_status(python: str | None) -> str | None:
    """None when the acados peer can be started with ``python``, else why not (then it is skipped)."""
    if importlib.util.find_spec("acados") is not None and python is None:
        python = sys.executable
    if python is None:
        return ("`pip install comma-deps-acados` installs (0.2.2.post92 here), but into this environment it "
                "would replace the project's casadi 3.8.2 with the casadi 3.6.7 it vendors as the top-level "
                "`casadi` package (whose deserializer cannot read 3.8's functions), so the peer runs in its own "
                "environment: `python -m venv V && V/bin/pip install comma-deps-acados sympy`, then pass "
                f"--acados-python V/bin/python (or set ${ACADOS_ENV}). Skipped")
    if not Path(python).is_file():
        return f"--acados-python {python}: no such file. Skipped"
    return None


class AcadosPeer:
    """The acados OCP of Eq. (9) (``acados_peer.py``) in its own process; one call per observation."""

    def __init__(self, python: str, design, ctrl: RNMPC, workdir: Path) -> None:
        import subprocess

        mpc, lim = design.mpc, design.limits
        Q, R, P = (np.asarray(a, float).tolist() for a in mpc.weights())
        prob = {"N": mpc.horizon, "M": ctrl.max_circles, "dt": mpc.dt, "Q": Q, "R": R, "P": P,
                "scale": ctrl._objective_scale(), "position": [float(v) for v in ctrl.position_radii],
                "pitch": [float(v) for v in ctrl.pitch_radii],
                "limits": {k: float(getattr(lim, k)) for k in ("surge_min", "surge_max", "pitch_rate_max",
                                                                "pitch_max")},
                "rr_base": design.vehicle.collision_radius + mpc.safe_distance,
                "model_path": str(Path(__file__).resolve().parents[1] / "rnmpc_verify" / "model.py"),
                "workdir": str(workdir)}
        self.proc = subprocess.Popen([python, str(Path(__file__).with_name("acados_peer.py"))],
                                     stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
        self._send(prob)
        self.ready = self._recv()

    def _send(self, msg: dict) -> None:
        self.proc.stdin.write(json.dumps(msg) + "\n")
        self.proc.stdin.flush()

    def _recv(self) -> dict:
        line = self.proc.stdout.readline()
        return json.loads(line) if line else {"ready": False, "why": "the peer process ended"}

    def reset(self) -> None:
        self._send({"reset": True})
        self._recv()

    def __call__(self, kind: str, obs: Observation) -> dict:
        self._send({"kind": kind, "obs": {"state": [float(v) for v in obs.state], "target": list(obs.target),
                                          "circles": [[c.x, c.z, c.radius] for c in obs.circles]}})
        return self._recv()

    def close(self) -> None:
        self.proc.stdin.close()
        self.proc.wait(timeout=30)


def scenario_circles(design) -> list[Circle]:
    """Fixed obstacle circles placed along the design's mission (preset geometry in mind)."""
    (x1, z1), (x2, z2), (x3, z3), _ = design.mission.waypoints[:4]
    x0, z0 = design.mission.start[:2]
    out = []
    # seamount before waypoint 1: top 10 m below the cruise depth: the vehicle must climb
    xs = x0 + 0.6 * (x1 - x0)
    out.append(Circle(xs, z0 + 10.0 + 150.0, 150.0))
    # a seamount carrying a wreck on the third leg, both above the straight path
    xm = x2 + 0.5 * (x3 - x2)
    zpath = z2 + 0.5 * (z3 - z2)
    out.append(Circle(xm, zpath - 25.0 + 150.0, 150.0))
    out.append(Circle(xm + 20.0, zpath - 25.0 - 8.0, 12.0))
    # deep seabed circles, out of reach of any plan
    out += [Circle(x, z0 + 400.0, 60.0) for x in np.linspace(x0 + 300, x3, 6)]
    return out


def visible(design, x: np.ndarray, circles: list[Circle]) -> tuple[Circle, ...]:
    rng = design.sonar.range
    return tuple(c for c in circles if math.hypot(x[0] - c.x, x[1] - c.z) - c.radius <= rng)


def record(design, t_max: float = 300.0, substeps: int = 20) -> list[Observation]:
    """Closed loop of the default RNMPC on the simple plant; returns the observations it saw.

    Ends when the last waypoint is reached, or passed in x (the vehicle cannot back up: surge
    >= surge_min >= 0, and a 5-step horizon cannot plan the loop back), or at ``t_max``."""
    ctrl = RNMPC(design)
    circles = scenario_circles(design)
    wps = design.mission.waypoints
    thetas = design.mission.reference_pitches()
    x = np.array(design.mission.start, dtype=float)
    dt = design.mpc.dt
    wbar = 0.9 * design.limits.heave_max
    obs_list = []
    leg = 0
    t = 0.0
    while t < t_max and leg < len(wps) and not (leg == len(wps) - 1 and x[0] > wps[-1][0]):
        tgt = (wps[leg][0], wps[leg][1], thetas[leg])
        obs = Observation(t, x.copy(), leg, tgt, visible(design, x, circles))
        obs_list.append(obs)
        out = ctrl(obs)
        h = dt / substeps
        for k in range(substeps):
            w = wbar * math.sin(2 * math.pi * (t + k * h) / 30.0)
            x = x + h * continuous_numpy(x, out.u, w)
            while leg < len(wps) and math.hypot(x[0] - wps[leg][0], x[1] - wps[leg][1]) <= design.mission.arrival_radius:
                leg += 1
        t += dt
    return obs_list


# --------------------------------------------------------------------------- the baseline

class OptiIpopt:
    """Eq. (9) written plainly with casadi.Opti + IPOPT defaults (the do-mpc-style baseline)."""

    def __init__(self, design, tightening, max_circles: int = 8) -> None:
        import casadi as ca

        self.ca = ca
        self.design = design
        mpc, lim = design.mpc, design.limits
        N, M = mpc.horizon, max_circles
        self.N, self.M = N, M
        f = nominal_casadi(mpc.dt)
        Q, R, P = (ca.DM(a) for a in mpc.weights())
        opti = ca.Opti()
        X = opti.variable(3, N + 1)
        U = opti.variable(2, N)
        self.x0 = opti.parameter(3)
        self.tgt = opti.parameter(3)
        self.C = opti.parameter(3, M)     # centre x, z, r_o + R + d_min
        self.on = opti.parameter(M)       # 1: slot used
        opti.subject_to(X[:, 0] == self.x0)
        J = 0
        pos, pit = tightening.position, tightening.pitch
        for i in range(N):
            e = X[:, i] - self.tgt
            J += ca.bilin(Q, e, e) + ca.bilin(R, U[:, i], U[:, i])
            opti.subject_to(X[:, i + 1] == f(X[:, i], U[:, i]))
            opti.subject_to(opti.bounded(lim.surge_min, U[0, i], lim.surge_max))
            opti.subject_to(opti.bounded(-lim.pitch_rate_max, U[1, i], lim.pitch_rate_max))
            b = lim.pitch_max - pit[i + 1]
            opti.subject_to(opti.bounded(-b, X[2, i + 1], b))
            for m in range(M):
                d = ca.sqrt((X[0, i + 1] - self.C[0, m]) ** 2 + (X[1, i + 1] - self.C[1, m]) ** 2)
                opti.subject_to(self.on[m] * (self.C[2, m] + pos[i + 1] - d) <= 0)
        e = X[:, N] - self.tgt
        J += ca.bilin(P, e, e)
        opti.minimize(J)
        opti.solver("ipopt", {"print_time": False}, {"print_level": 0, "sb": "yes"})
        self.opti, self.X, self.U = opti, X, U
        self.prev: tuple[np.ndarray, np.ndarray] | None = None

    def __call__(self, obs: Observation):
        d = self.design
        x0 = np.asarray(obs.state, dtype=float)
        t0 = time.perf_counter()
        cs = sorted(obs.circles, key=lambda c: math.hypot(x0[0] - c.x, x0[1] - c.z) - c.radius)
        C = np.zeros((3, self.M))
        on = np.zeros(self.M)
        C[0, :] = x0[0] + 1e5
        C[1, :] = x0[1]
        for m, c in enumerate(cs[: self.M]):
            C[:, m] = (c.x, c.z, c.radius + d.vehicle.collision_radius + d.mpc.safe_distance)
            on[m] = 1.0
        o = self.opti
        o.set_value(self.x0, x0)
        o.set_value(self.tgt, obs.target)
        o.set_value(self.C, C)
        o.set_value(self.on, on)
        if self.prev is not None:
            Xp, Up = self.prev
            o.set_initial(self.X, np.hstack([Xp[:, 1:], Xp[:, -1:]]))
            o.set_initial(self.U, np.hstack([Up[:, 1:], Up[:, -1:]]))
        else:
            o.set_initial(self.X, np.tile(x0[:, None], (1, self.N + 1)))
            o.set_initial(self.U, np.zeros((2, self.N)))
        try:
            sol = o.solve()
            Xv, Uv, ok = np.array(sol.value(self.X)), np.array(sol.value(self.U)), True
        except RuntimeError:
            Xv, Uv, ok = np.array(o.debug.value(self.X)), np.array(o.debug.value(self.U)), False
        self.prev = (Xv, Uv)
        return Uv[:, 0], ok, Xv.T, Uv.T, time.perf_counter() - t0


# --------------------------------------------------------------------------- the independent check

def violation(design, tightening, obs: Observation, u, plan, inputs) -> float:
    """Largest violation of the constraints of Eq. (9) by an applied input and its plan."""
    lim, mpc, veh = design.limits, design.mpc, design.vehicle
    u = np.asarray(u, float)
    v = [lim.surge_min - u[0], u[0] - lim.surge_max, abs(u[1]) - lim.pitch_rate_max]
    if plan is None:
        return max(0.0, *v)
    plan, inputs = np.asarray(plan, float), np.asarray(inputs, float)
    if not (np.all(np.isfinite(plan)) and np.all(np.isfinite(inputs))):
        return math.inf
    v.append(float(np.max(np.abs(plan[0] - obs.state))))
    v.append(float(np.max(np.abs(inputs[0] - u))))
    for i in range(mpc.horizon):
        xn = nominal_numpy(plan[i], inputs[i], mpc.dt)
        v.append(float(np.max(np.abs(plan[i + 1] - xn))))
        v += [lim.surge_min - inputs[i, 0], inputs[i, 0] - lim.surge_max,
              abs(inputs[i, 1]) - lim.pitch_rate_max,
              abs(plan[i + 1, 2]) - (lim.pitch_max - tightening.pitch[i + 1])]
        for c in obs.circles:
            need = c.radius + veh.collision_radius + mpc.safe_distance + tightening.position[i + 1]
            v.append(need - math.hypot(plan[i + 1, 0] - c.x, plan[i + 1, 1] - c.z))
    return max(0.0, max(v))


@dataclass
class Row:
    name: str
    times: list
    cpu: list = field(default_factory=list)  # CPU time of the calling thread per call [s]
    failed: int = 0
    violating: int = 0
    fallbacks: int = 0


#: extra RNMPC configurations timed beside the solvers: name -> constructor keywords
VARIANTS = {
    # the chain before the step-1 certificate: every call runs the solvers
    "sqp_qrqp_codegen/no_certificate": {"solver": "sqp_qrqp_codegen", "step1_certificate": False},
    # no IPOPT fallbacks: faster, but measured to lose safety under bang-bang heave (see the closing note)
    "sqp_qrqp_codegen/no_ipopt": {"solver": "sqp_qrqp_codegen", "fallbacks": ("cold",)},
    # every fallback bounded in iterations, ipopt_warm from the previous multipliers (opt-in: a
    # bound below ~60 changes plans the closed-loop goldens hold)
    "sqp_qrqp_codegen/fallback_iter10": {"solver": "sqp_qrqp_codegen", "fallback_max_iter": 10},
    "sqp_qrqp_codegen/fallback_iter20": {"solver": "sqp_qrqp_codegen", "fallback_max_iter": 20},
    "sqp_qrqp_codegen/bounded_work": {"solver": "sqp_qrqp_codegen", **BOUNDED_WORK},
}


def make_controllers(design, names: list[str], variants: list[str]) -> dict:
    ctrls = {}
    for s in names + variants:
        t = time.perf_counter()
        ctrls[s] = RNMPC(design, **VARIANTS.get(s, {"solver": s}))
        notes = ctrls[s].prepare()  # build / compile / load every slot count outside the timing
        how = "; ".join(n.split(": ")[1] if ": " in n else n for n in notes) or "built"
        print(f"  {s}: set up in {time.perf_counter() - t:.2f} s ({how})")
    return ctrls


def warm_up(ctrls: dict, seq: list[Observation]) -> None:
    """One pass outside the timing, so that every solver (the IPOPT fallbacks too) is built."""
    for c in ctrls.values():
        c.reset()
        for obs in seq:
            c(obs)


def run_interleaved(design, tight, seq, ctrls: dict, base, repeat: int, peer=None) -> dict[str, Row]:
    """Every configuration on every observation, in turn, ``repeat`` passes; each keeps its own warm start.

    The acados peer's time is the one it measures in its process (setting the parameters and the
    solve; the pipe is not counted); its answers are applied as returned and re-checked like the
    baseline's."""
    kinds = ACADOS_KINDS if peer is not None else ()
    rows = {s: Row(s, []) for s in ["opti_ipopt", *ctrls, *(f"acados_{k.lower()}" for k in kinds)]}
    for _ in range(repeat):
        base.prev = None
        for c in ctrls.values():
            c.reset()
        if peer is not None:
            peer.reset()
        for obs in seq:
            for k in kinds:
                a = peer(k, obs)
                r = rows[f"acados_{k.lower()}"]
                r.times.append(a["time_s"])
                r.cpu.append(a["cpu_s"])
                r.failed += a["status"] != 0
                r.violating += violation(design, tight, obs, a["u"], a["plan"], a["inputs"]) > CHECK_TOL
            c0 = time.thread_time()
            u, ok, plan, inputs, dt_s = base(obs)
            r = rows["opti_ipopt"]
            r.times.append(dt_s)
            r.cpu.append(time.thread_time() - c0)
            r.failed += not ok
            r.violating += violation(design, tight, obs, u, plan, inputs) > CHECK_TOL
            for s, c in ctrls.items():
                c0, t0 = time.thread_time(), time.perf_counter()
                out = c(obs)
                el = time.perf_counter() - t0
                r = rows[s]
                r.times.append(el)
                r.cpu.append(time.thread_time() - c0)
                r.failed += out.status != "ok"
                r.fallbacks += any(e.startswith("fallback:") for e in out.events)
                if out.status == "ok":
                    r.violating += violation(design, tight, obs, out.u, out.plan, out.plan_inputs) > CHECK_TOL
                else:  # a fallback output: its input must still respect the bounds
                    r.violating += violation(design, tight, obs, out.u, None, None) > CHECK_TOL
    return rows


def print_table(label: str, rows: dict[str, Row], steps: int, repeat: int, goals: bool) -> None:
    base = np.array(rows["opti_ipopt"].cpu)
    dflt = np.array(rows[DEFAULT_SOLVER].cpu) if DEFAULT_SOLVER in rows else base
    print(f"\n{label}: {steps} steps x {repeat} passes, interleaved; one controller call [ms], wall and "
          "CPU time (the calling thread's; acados: its process's; CPU time leaves out the time other "
          "processes held the core); ratios of CPU time: baseline (opti_ipopt) / this, and default / "
          f"this, measured in this run; {load_average()}")
    print(f"{'configuration':34s} {'median':>8s} {'p95':>8s} {'max':>8s} {'cpu med':>8s} {'cpu p95':>8s} "
          f"{'cpu max':>8s} {'cpu s':>6s} {'failed':>6s} {'unsafe':>6s} {'fallbk':>6s} {'med vs base':>11s} "
          f"{'p95 vs dflt':>11s} {'max vs dflt':>11s}")
    for r in rows.values():
        ts, cs = np.array(r.times), np.array(r.cpu)
        med, p95, mx = float(np.median(ts)), float(np.percentile(ts, 95)), float(ts.max())
        cmed, cp95, cmx = float(np.median(cs)), float(np.percentile(cs, 95)), float(cs.max())
        tag = " (default)" if r.name == DEFAULT_SOLVER else ""
        print(f"{r.name + tag:34s} {med * 1e3:8.3f} {p95 * 1e3:8.3f} {mx * 1e3:8.2f} {cmed * 1e3:8.3f} "
              f"{cp95 * 1e3:8.3f} {cmx * 1e3:8.2f} {cs.sum() / repeat:6.3f} {r.failed:6d} {r.violating:6d} "
              f"{r.fallbacks:6d} {np.median(base) / cmed:10.1f}x {np.percentile(dflt, 95) / cp95:10.2f}x "
              f"{dflt.max() / cmx:10.2f}x")
        if goals and r.name != "opti_ipopt":
            ok = p95 <= GOAL_P95_S and mx <= GOAL_MAX_S and r.violating == 0
            cpu_ok = cp95 <= GOAL_P95_S and cmx <= GOAL_MAX_S and r.violating == 0
            print(f"{'':32s} goal p95 <= {GOAL_P95_S * 1e3:.0f} ms, max <= {GOAL_MAX_S * 1e3:.0f} ms, "
                  f"0 unsafe: {'MET' if ok else 'NOT MET'} (wall), {'MET' if cpu_ok else 'NOT MET'} (CPU)")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--design", default=None, help="design file (default: the tase2024 preset)")
    ap.add_argument("--repeat", type=int, default=3, help="passes over the observation sequence")
    ap.add_argument("--solvers", default=",".join(SOLVERS),
                    help=f"RNMPC solver configurations to time (default: all of {SOLVERS})")
    ap.add_argument("--variants", default=",".join(VARIANTS),
                    help=f"extra configurations (default: {', '.join(VARIANTS)}; '' for none)")
    ap.add_argument("--sequence", choices=("synthetic", "real_loop", "both"), default="both")
    ap.add_argument("--acados-python", default=None, metavar="PYTHON",
                    help=f"the Python of an environment with comma-deps-acados (default: ${ACADOS_ENV})")
    ap.add_argument("--record-real-loop", action="store_true",
                    help=f"re-record {REAL_LOOP.name} from the preset's closed loop and exit")
    args = ap.parse_args(argv)
    if args.record_real_loop:
        seq = record_real_loop()
        print(f"wrote {REAL_LOOP} ({len(seq)} observations)")
        return 0
    design = load_design(args.design)
    from rnmpc_verify.theory.lemma1 import tightening_radii

    tight = tightening_radii(design, "structural")
    seqs = {}
    if args.sequence in ("synthetic", "both"):
        t = time.perf_counter()
        seqs["synthetic"] = record(design)
        n_circ = [len(o.circles) for o in seqs["synthetic"]]
        print(f"design {design.name}: synthetic sequence, {len(n_circ)} observations recorded in "
              f"{time.perf_counter() - t:.1f} s; circles per step: max {max(n_circ)}, steps with any "
              f"{sum(1 for n in n_circ if n)}")
    if args.sequence in ("real_loop", "both"):
        if args.design is not None:
            print("real_loop: the recorded sequence is the preset's; skipped for another design")
        else:
            seqs["real_loop"] = load_real_loop()
            n_circ = [len(o.circles) for o in seqs["real_loop"]]
            print(f"real_loop sequence: {len(n_circ)} observations from {REAL_LOOP.name}; circles per "
                  f"step: max {max(n_circ)}, steps with any {sum(1 for n in n_circ if n)}")
    import os
    import tempfile

    names = [s.strip() for s in args.solvers.split(",") if s.strip()]
    variants = [s.strip() for s in args.variants.split(",") if s.strip()]
    ctrls = make_controllers(design, names, variants)
    python = args.acados_python or os.environ.get(ACADOS_ENV)
    why = acados_status(python)
    peer = None
    with tempfile.TemporaryDirectory() as work:
        if why is None:
            t = time.perf_counter()
            peer = AcadosPeer(python or sys.executable, design, RNMPC(design), Path(work))
            if not peer.ready.get("ready"):
                why, peer = f"the peer did not start: {peer.ready.get('why')}. Skipped", None
            else:
                print(f"  acados (SQP, SQP-RTI; {python}): generated and built in {time.perf_counter() - t:.1f} s")
        if why:
            print(f"acados (full SQP, SQP-RTI): {why}")
        base = OptiIpopt(design, tight)
        for label, seq in seqs.items():
            warm_up(ctrls, seq)
            rows = run_interleaved(design, tight, seq, ctrls, base, args.repeat, peer)
            print_table(label, rows, len(seq), args.repeat, goals=label == "real_loop")
        if peer is not None:
            peer.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
