"""Closed-loop properties of the controller's own claims, each able to fail, from one run.

Let x_k be the state at control step k, u*(.|k), x^(.|k) the plan made there (status "ok": a
checked solver answer), kappa(x) = [k1 (x - x_l), k2 (theta - theta_l)] the local law (19),
r_i the tightening radii of the controller's reading, Phi = {||x - x_l|| <= eps}, X_terminal of
(22)-(23), R_d the arrival radius and D the ISS region (35).

================================  ==========================================  =============================
claim                             residual (> 0: holds with room)             code
================================  ==========================================  =============================
Theorem 2: the shifted plan       -(worst violation of (9) by the candidate   :func:`recursive_feasibility`
(18), completed by kappa, is      built from u*(.|k-1) at x_k), per step
feasible at k
Theorem 1: x in Phi and (22) =>   min(eps_f - V(x+), -(22) rows at x+)        :func:`terminal_invariance`
f(x, kappa(x)) in X_terminal
tightening premise (Remark 3,     r_i - ||x_{k+i} - x^(k+i|k)|| per plan,     :func:`tube_containment`
Lemma 1)                          per i
Theorem 3 / mission: R_d of each  bound_l - t_reach_l;                        :func:`arrival`
waypoint in order within a time   rho_D - min ||x - x_l||
bound
clearance >= d_min (31)           clearance - d_min per plant sample          :func:`clearance`
================================  ==========================================  =============================

:func:`closed_loop_properties` runs the closed loop once and evaluates every property on the
same trajectory. :func:`recheck_independently` re-integrates the run with another integrator and
recomputes the clearance from the world's geometry (:mod:`.independent`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..design import Design

__all__ = [
    "FeasibilityCheck",
    "recursive_feasibility",
    "TerminalCheck",
    "terminal_invariance",
    "TubeCheck",
    "tube_containment",
    "ArrivalCheck",
    "arrival",
    "ClearanceCheck",
    "clearance",
    "ClosedLoopProperties",
    "closed_loop_properties",
    "recheck_independently",
    "ARRIVAL_TIME_FACTOR",
]

#: the arrival bound: waypoint l within this factor of (path length to l) / u_bar, plus N dt
ARRIVAL_TIME_FACTOR = 1.5


def _targets(design: Design, tr: Any) -> tuple[np.ndarray, np.ndarray]:
    """The active waypoint index and target x_l = (x_l, z_l, theta_l) at each control step."""
    idx = np.searchsorted(np.asarray(tr.t), np.asarray(tr.t_ctrl), side="left")
    idx = np.minimum(idx, len(tr.t) - 1)
    wp = np.asarray(tr.waypoint)[idx].astype(int)
    wps = np.array(design.mission.waypoints, float)
    ref = np.array(design.mission.reference_pitches(), float)
    return wp, np.column_stack([wps[wp], ref[wp]])


def _kappa(design: Design, x: np.ndarray, tgt: np.ndarray) -> np.ndarray:
    t = design.terminal
    return np.array([t.k1 * (x[0] - tgt[0]), t.k2 * (x[2] - tgt[2])])


# --------------------------------------------------------------------------- Theorem 2


@dataclass(frozen=True)
class FeasibilityCheck:
    """Theorem 2 in closed loop: the candidate (18) at every step k whose step k-1 was a solver
    answer; ``residual[j]`` = -(worst violation) of step ``steps[j]`` (>= -tol: feasible)."""

    steps: tuple[int, ...]
    residual: tuple[float, ...]
    worst_constraint: tuple[str, ...]
    states: tuple[tuple[float, float, float], ...]
    target_switched: tuple[bool, ...]  # x_l changed between k-1 and k ([26] assumes it fixed)
    solver_steps: int  # control steps answered by the solver ("ok")
    fallback_steps: int  # steps with a fallback solver, shifted plan or safe input
    tol: float

    @property
    def infeasible(self) -> tuple[tuple[int, float, str, tuple[float, float, float]], ...]:
        """(step, residual, constraint, state) of every step whose candidate is infeasible."""
        return tuple(
            (k, r, c, s)
            for k, r, c, s in zip(self.steps, self.residual, self.worst_constraint, self.states, strict=False)
            if r < -self.tol
        )

    @property
    def holds(self) -> bool:
        return not self.infeasible


def recursive_feasibility(design: Design, tr: Any, reading: str = "structural") -> FeasibilityCheck:
    """Rebuild the shifted candidate u*(k|k-1), ..., u*(k+N-2|k-1), kappa(x^(k+N-1|k)) from the
    new state x_k and check it against every constraint of (9) (the circles the controller had
    at k, the radii of ``reading``; the terminal set when eq23's ingredients are admissible)."""
    from ..control import check_plan
    from ..settings import RNMPC_FEASIBILITY_TOL
    from ..theory.eq23 import terminal_parameters
    from ..theory.lemma1 import tightening_radii

    n, dt = design.mpc.horizon, design.mpc.dt
    rad = tightening_radii(design, reading)
    tp = terminal_parameters(design, reading)
    eps_f = tp.epsilon_f if tp.admissible else None
    wp, tgt = _targets(design, tr)
    steps, res, worst, states, switched = [], [], [], [], []
    for k in range(1, len(tr.t_ctrl)):
        if tr.status[k - 1] != "ok" or not np.all(np.isfinite(tr.plan_inputs[k - 1][:n])):
            continue
        x = np.asarray(tr.states_ctrl[k], float)
        plan, inputs = [x], []
        for i in range(n):
            u = (
                np.asarray(tr.plan_inputs[k - 1][i + 1], float)
                if i < n - 1
                else _kappa(design, plan[-1], tgt[k])
            )
            inputs.append(u)
            plan.append(
                np.array(
                    [
                        plan[-1][0] + dt * u[0] * math.cos(plan[-1][2]),
                        plan[-1][1] - dt * u[0] * math.sin(plan[-1][2]),
                        plan[-1][2] + dt * u[1],
                    ]
                )
            )
        chk = check_plan(
            design,
            np.array(plan),
            np.array(inputs),
            x,
            tr.circles_at(k),
            rad.position,
            rad.pitch,
            target=tgt[k],
            epsilon_f=eps_f,
        )
        name, val = chk.worst()
        steps.append(k)
        res.append(-float(val))
        worst.append(name)
        states.append((float(x[0]), float(x[1]), float(x[2])))
        switched.append(bool(wp[k] != wp[k - 1]))
    ok = sum(s == "ok" for s in tr.status)
    fb = sum(1 for s, ev in zip(tr.status, _events_per_step(tr), strict=False) if s != "ok" or ev)
    return FeasibilityCheck(
        tuple(steps), tuple(res), tuple(worst), tuple(states), tuple(switched), ok, fb, RNMPC_FEASIBILITY_TOL
    )


def _events_per_step(tr: Any) -> list[bool]:
    """Whether a fallback solver answered each control step (an "ok" after a fallback)."""
    out = [False] * len(tr.t_ctrl)
    for e in tr.events:
        if e.kind == "controller" and e.detail.startswith("fallback:"):
            k = int(np.argmin(np.abs(np.asarray(tr.t_ctrl) - e.t)))
            out[k] = True
    return out


# --------------------------------------------------------------------------- Theorem 1


@dataclass(frozen=True)
class TerminalCheck:
    """Theorem 1 at the given states: those in Phi and (22) (``checked``), and per checked state
    the residual min(eps_f - V(x+), -g(x+)) over the rows g <= 0 of (22) (>= 0: x+ in X_terminal)."""

    epsilon: float | None
    epsilon_f: float | None
    checked: tuple[int, ...]
    residual: tuple[float, ...]
    worst_row: tuple[str, ...]

    @property
    def holds(self) -> bool:
        return all(r >= -1e-12 for r in self.residual)


_ROWS = (
    "V(x+) <= eps_f",
    "2|z+ - z_l| <= |x+ - x_l|",
    "-theta+ (z+ - z_l) <= 0",
    "x+ - x_l <= 0",
    "|theta+| <= theta_T",
)


def _rows22(design: Design, x: np.ndarray, tgt: np.ndarray) -> np.ndarray:
    e = x - tgt
    return np.array([4 * e[1] ** 2 - e[0] ** 2, -x[2] * e[1], e[0], x[2] ** 2 - design.terminal.pitch_max**2])


def terminal_invariance(design: Design, states: Any, targets: Any, reading: str = "literal") -> TerminalCheck:
    """For each state x (with its target x_l) in Phi and (22), step the nominal model (5) under
    kappa once and check x+ against X_terminal (22)-(23) with eq23's eps, eps_f."""
    from ..theory.eq23 import terminal_parameters

    tp = terminal_parameters(design, reading)
    eps, eps_f = tp.epsilon, tp.epsilon_f
    checked, res, worst = [], [], []
    if eps is not None and eps_f is not None:
        pm, dt = np.array(design.mpc.P, float), design.mpc.dt
        pairs = zip(np.asarray(states, float), np.asarray(targets, float), strict=False)
        for j, (x, tgt) in enumerate(pairs):
            e = x - tgt
            if not (e @ e <= eps * eps and np.all(_rows22(design, x, tgt) <= 0)):
                continue
            u = _kappa(design, x, tgt)
            xn = np.array(
                [x[0] + dt * u[0] * math.cos(x[2]), x[1] - dt * u[0] * math.sin(x[2]), x[2] + dt * u[1]]
            )
            en = xn - tgt
            r = np.concatenate([[eps_f - en @ pm @ en], -_rows22(design, xn, tgt)])
            checked.append(j)
            res.append(float(r.min()))
            worst.append(_ROWS[int(r.argmin())])
    return TerminalCheck(eps, eps_f, tuple(checked), tuple(res), tuple(worst))


# --------------------------------------------------------------------------- tightening premise


@dataclass(frozen=True)
class TubeCheck:
    """The realised state against the plan's tube: residual[j][i-1] = r_i - ||x_{k+i} -
    x^(k+i|k)|| for plan ``plan_steps[j]`` (NaN past the run's end)."""

    reading: str
    plan_steps: tuple[int, ...]
    residual: tuple[tuple[float, ...], ...]

    @property
    def margin(self) -> float:
        a = np.array(self.residual, float)
        return float(np.nanmin(a)) if a.size and np.any(np.isfinite(a)) else math.inf

    @property
    def worst(self) -> tuple[int, int] | None:
        a = np.array(self.residual, float)
        if not (a.size and np.any(np.isfinite(a))):
            return None
        r, c = np.unravel_index(int(np.nanargmin(a)), a.shape)
        return self.plan_steps[int(r)], int(c) + 1

    @property
    def holds(self) -> bool:
        return self.margin >= -1e-9


def tube_containment(design: Design, tr: Any, reading: str = "structural") -> TubeCheck:
    """Per plan and step i: the realised x_{k+i} within r_i of x^(k+i|k) (position radius, and
    the pitch radius, in the structural reading; the full-state ball in the literal one)."""
    from ..theory.lemma1 import tightening_radii

    n = design.mpc.horizon
    rad = tightening_radii(design, reading)
    K = len(tr.t_ctrl)
    steps, rows = [], []
    for k in range(K):
        plan = tr.plans[k]
        if tr.status[k] != "ok" or plan.shape[0] < n + 1 or not np.all(np.isfinite(plan[: n + 1])):
            continue
        row = []
        for i in range(1, n + 1):
            if k + i >= K:
                row.append(math.nan)
                continue
            e = np.asarray(tr.states_ctrl[k + i], float) - plan[i]
            if reading == "literal":
                row.append(float(rad.position[i] - np.linalg.norm(e)))
            else:
                row.append(float(min(rad.position[i] - math.hypot(e[0], e[1]), rad.pitch[i] - abs(e[2]))))
        steps.append(k)
        rows.append(tuple(row))
    return TubeCheck(reading, tuple(steps), tuple(rows))


# --------------------------------------------------------------------------- arrival, clearance


@dataclass(frozen=True)
class ArrivalCheck:
    """Waypoints reached in order within their time bounds, and the ISS region D entered."""

    reach_time: tuple[float | None, ...]
    bound: tuple[float, ...]
    residual: tuple[float, ...]  # bound - reach time (-inf: not reached)
    in_order: bool
    legs: int  # waypoints the run was asked to reach
    rho_D: float | None  # radius of D (structural, finite) or None
    d_residual: tuple[float, ...]  # rho_D - min ||x - x_l|| while tracking l

    @property
    def holds(self) -> bool:
        return self.in_order and all(r >= 0 for r in self.residual) and all(r >= 0 for r in self.d_residual)


def arrival(design: Design, tr: Any, legs: int | None = None) -> ArrivalCheck:
    """Waypoint l (the first ``legs`` of them) reached, in order, by ARRIVAL_TIME_FACTOR x (path
    length to l) / u_bar + N dt; D of (35) (structural reading, where finite) entered per leg."""
    from ..theory.eq23 import terminal_parameters
    from ..theory.theorem3 import radius

    wps = np.array(design.mission.waypoints, float)
    legs = len(wps) if legs is None else legs
    pts = np.vstack([np.array(design.mission.start[:2]), wps])
    cum = np.cumsum(np.hypot(*np.diff(pts, axis=0).T))
    n_dt = design.mpc.horizon * design.mpc.dt
    bound = tuple(float(ARRIVAL_TIME_FACTOR * c / design.limits.surge_max + n_dt) for c in cum[:legs])
    reach = [None if not np.isfinite(v) else float(v) for v in tr.waypoint_reach_t[:legs]]
    res = tuple((b - r) if r is not None else -math.inf for b, r in zip(bound, reach, strict=False))
    done = [r for r in reach if r is not None]
    in_order = all(a <= b for a, b in zip(done, done[1:], strict=False)) and all(
        reach[i] is not None for i in range(len(done))
    )
    eps = terminal_parameters(design, "structural").epsilon
    rho = radius(design, "structural", eps)["radius"] if eps is not None else math.inf
    rho_d = float(rho) if math.isfinite(rho) else None
    d_res: list[float] = []
    if rho_d is not None:
        ref = design.mission.reference_pitches()
        for leg in range(legs):
            sel = np.asarray(tr.waypoint) == leg
            if not np.any(sel):
                d_res.append(-math.inf)
                continue
            e = np.asarray(tr.states)[sel] - np.array([wps[leg, 0], wps[leg, 1], ref[leg]])
            d_res.append(float(rho_d - np.min(np.linalg.norm(e, axis=1))))
    return ArrivalCheck(tuple(reach), bound, res, bool(in_order), legs, rho_d, tuple(d_res))


@dataclass(frozen=True)
class ClearanceCheck:
    """clearance - d_min at every plant sample (the run's exact clearance)."""

    t: tuple[float, ...]
    residual: tuple[float, ...]

    @property
    def margin(self) -> float:
        return float(min(self.residual))

    @property
    def worst_time(self) -> float:
        return float(self.t[int(np.argmin(self.residual))])

    @property
    def holds(self) -> bool:
        return self.margin >= 0


def clearance(design: Design, tr: Any) -> ClearanceCheck:
    """clearance >= d_min (31) along the run."""
    return ClearanceCheck(
        tuple(map(float, tr.t)), tuple(map(float, np.asarray(tr.clearance) - design.mpc.safe_distance))
    )


# --------------------------------------------------------------------------- one run, every check


@dataclass(frozen=True, eq=False)  # holds the trajectory
class ClosedLoopProperties:
    """Every property of one run."""

    feasibility: FeasibilityCheck
    terminal: TerminalCheck
    tube: TubeCheck
    arrival: ArrivalCheck
    clearance: ClearanceCheck
    heave_peak: float
    heave_bound: float
    trajectory: Any = field(repr=False)
    disturbance: Any = field(repr=False)

    @property
    def within_assumption1(self) -> bool:
        return self.heave_peak <= self.heave_bound


def closed_loop_properties(
    design: Design,
    disturbance: Any = None,
    t_max: float | None = None,
    controller: Any = "rnmpc",
    reading: str = "structural",
    legs: int | None = None,
    world: Any = None,
    options: Any = None,
) -> ClosedLoopProperties:
    """Run the closed loop once (heave samples held for dt, a Disturbance, or None: the design's)
    and evaluate every property on that trajectory; ``legs`` limits the arrival check to the
    first waypoints (a short run)."""
    from .checks import run_closed_loop

    tr, dist, _ = run_closed_loop(design, disturbance, controller, t_max, world, options)
    _, tgt = _targets(design, tr)
    return ClosedLoopProperties(
        recursive_feasibility(design, tr, reading),
        terminal_invariance(design, tr.states_ctrl, tgt),
        tube_containment(design, tr, reading),
        arrival(design, tr, legs),
        clearance(design, tr),
        float(dist.peak()),
        design.limits.heave_max,
        tr,
        dist,
    )


def recheck_independently(design: Design, props: ClosedLoopProperties, world: Any = None) -> Any:
    """:func:`.independent.replay_plant` on the run of ``props`` (another integrator and step,
    clearance from the world's geometry)."""
    from ..sim import make_world
    from .independent import replay_plant

    w = world if world is not None else make_world(design)
    return replay_plant(design, props.trajectory, props.disturbance, w)
