"""RNMPC solve time per step: the solver configurations side by side, against an Opti + IPOPT baseline.

Run:  python benchmarks/bench_rnmpc.py [--design FILE] [--repeat 3] [--solvers a,b,...]

Self-contained (it does not use the closed-loop or sonar modules): a synthetic sequence of
observations along the preset mission is recorded first, by running the default RNMPC against a
simple plant (the model's continuous kinematics, Euler sub-steps, sinusoidal heave at 0.9 w_bar)
among a few fixed obstacle circles: a seamount before the first waypoint whose top is 10 m below
the cruise depth, a seamount carrying a wreck on the third leg that the vehicle must climb over,
and deep seabed circles that no plan can reach. A circle is visible while its surface is within
the sonar range. Then every configuration is called on the same observations, one step at a
time and in turn (interleaved, so machine load falls on all alike), each keeping its own warm
start. Printed per configuration: median and 95th-percentile wall time of one controller call,
the count of failed outputs (status other than "ok", or the baseline's solver reporting
failure), the count of constraint-violating outputs (an independent re-check of the applied
input and the plan: bounds, pitch, tightened obstacle distances, dynamics; tolerance 1e-6), and
the ratio baseline median / median.

The baseline ("opti_ipopt") is the same problem written the plain way (do-mpc style): CasADi
Opti, IPOPT with default options (output silenced), the previous solution as initial guess, the
answer applied as returned.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from dataclasses import dataclass

import numpy as np

from rnmpc_verify.control.base import Circle, Observation
from rnmpc_verify.control.rnmpc import DEFAULT_SOLVER, RNMPC, SOLVERS
from rnmpc_verify.design import load_design
from rnmpc_verify.model import continuous_numpy, nominal_casadi, nominal_numpy

CHECK_TOL = 1e-6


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
    failed: int = 0
    violating: int = 0
    fallbacks: int = 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--design", default=None, help="design file (default: the tase2024 preset)")
    ap.add_argument("--repeat", type=int, default=3, help="passes over the observation sequence")
    ap.add_argument("--solvers", default=",".join(SOLVERS),
                    help=f"RNMPC solver configurations to time (default: all of {SOLVERS})")
    args = ap.parse_args(argv)
    design = load_design(args.design)
    from rnmpc_verify.theory.lemma1 import tightening_radii

    tight = tightening_radii(design, "structural")
    t = time.perf_counter()
    seq = record(design)
    n_circ = [len(o.circles) for o in seq]
    print(f"design {design.name}: {len(seq)} observations recorded in {time.perf_counter() - t:.1f} s "
          f"(final waypoint index {seq[-1].waypoint_index}); circles visible per step: "
          f"max {max(n_circ)}, steps with any {sum(1 for n in n_circ if n)}")

    names = [s.strip() for s in args.solvers.split(",") if s.strip()]
    ctrls = {}
    for s in names:
        t = time.perf_counter()
        ctrls[s] = RNMPC(design, solver=s)
        notes = ctrls[s].prepare()  # build / compile / load every slot count outside the timing
        ctrls[s](seq[0])
        ctrls[s].reset()
        how = "; ".join(n.split(": ")[1] if ": " in n else n for n in notes) or "built"
        print(f"  {s}: set up in {time.perf_counter() - t:.2f} s ({how})")
    base = OptiIpopt(design, tight)
    rows = {s: Row(s, []) for s in ["opti_ipopt", *names]}
    for _ in range(args.repeat):
        base.prev = None
        for c in ctrls.values():
            c.reset()
        for obs in seq:
            u, ok, plan, inputs, dt_s = base(obs)
            r = rows["opti_ipopt"]
            r.times.append(dt_s)
            r.failed += not ok
            r.violating += violation(design, tight, obs, u, plan, inputs) > CHECK_TOL
            for s, c in ctrls.items():
                t0 = time.perf_counter()
                out = c(obs)
                el = time.perf_counter() - t0
                r = rows[s]
                r.times.append(el)
                r.failed += out.status != "ok"
                r.fallbacks += any(e.startswith("fallback:") for e in out.events)
                if out.status == "ok":
                    r.violating += violation(design, tight, obs, out.u, out.plan, out.plan_inputs) > CHECK_TOL
                else:  # a fallback output: its input must still respect the bounds
                    r.violating += violation(design, tight, obs, out.u, None, None) > CHECK_TOL
    base_med = float(np.median(rows["opti_ipopt"].times))
    print(f"\n{len(seq)} steps x {args.repeat} passes, interleaved; times are one controller call [ms]")
    print(f"{'configuration':24s} {'median':>8s} {'p95':>8s} {'max':>8s} {'failed':>7s} "
          f"{'violating':>9s} {'fallback':>8s} {'speed-up':>9s}")
    for r in rows.values():
        ts = np.array(r.times) * 1e3
        med = float(np.median(ts))
        tag = " (default)" if r.name == DEFAULT_SOLVER else ""
        print(f"{r.name + tag:24s} {med:8.3f} {np.percentile(ts, 95):8.3f} {ts.max():8.2f} "
              f"{r.failed:7d} {r.violating:9d} {r.fallbacks:8d} {base_med * 1e3 / med:8.1f}x")
    return 0


if __name__ == "__main__":
    sys.exit(main())
