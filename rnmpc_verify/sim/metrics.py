"""What a closed-loop run shows: :class:`Metrics` (clearance, tracking, bounds, timing) and solver statistics.

Let d_min denote ``mpc.safe_distance``, theta_bar ``limits.pitch_max`` and U the input set (14).
Every violation is an amount (seconds, metres, radians, counts), never a boolean.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from ..control.fallback import FALLBACK_STAGES
from ..documents.trajectory import SolverStats
from .plant import INPUT_TOL, input_violation

if TYPE_CHECKING:
    from ..design import Design
    from .trajectory import Trajectory

__all__ = ["Metrics", "compute_metrics", "solver_stats", "SOLVER_FAILURE_PREFIXES"]

#: controller events that record a failed or rejected solve
SOLVER_FAILURE_PREFIXES = ("solve_failed:", "solve_rejected:", "soft_failed:", "soft_rejected:")


@dataclass(frozen=True)
class Metrics:
    """What a run shows, each number with its unit; violations are amounts, not booleans."""

    controller: str
    end_reason: str
    completion_time: float | None  # [s], None when a waypoint was not reached
    closest_approach: tuple[float, ...]  # per waypoint [m], over the whole run
    reach_time: tuple[float | None, ...]  # per waypoint [s]
    arrival_radius: float
    min_clearance: float  # [m]
    d_min: float  # [m]
    time_below_d_min: float  # [s] with clearance < d_min
    time_in_collision: float  # [s] with clearance < 0
    min_altimeter: float | None  # [m] from O_B along body Z
    input_violations: int  # control steps with u outside U (beyond INPUT_TOL)
    max_input_violation: float  # [m/s or rad/s]
    pitch_max_abs: float  # [rad]
    pitch_bound: float  # theta_bar [rad]
    time_pitch_violation: float  # [s] with |theta| > theta_bar
    plan_violations: int  # calls whose own plan breaks a bound (see below)
    solve_median: float  # [s]
    solve_p95: float
    solve_max: float
    failed_steps: int  # outputs with status != "ok"
    controller_failures: int  # raised / invalid outputs (fallback applied)
    steps: int
    solver: SolverStats | None = None  # what the solver did (None: not computed)

    def to_dict(self) -> dict[str, Any]:
        d = dict(self.__dict__)
        d["solver"] = None if self.solver is None else self.solver.model_dump()
        return d


def compute_metrics(traj: Trajectory, design: Design) -> Metrics:
    """Metrics of a run. ``plan_violations`` counts calls whose planned inputs leave U or whose
    planned pitch leaves |theta| <= theta_bar (beyond INPUT_TOL)."""
    lim = design.limits
    wps = np.array(traj.waypoints, float)
    p = traj.states[:, :2]
    closest = []
    for c in wps:
        if p.shape[0] >= 2:
            a, b = p[:-1], p[1:]
            e = b - a
            ee = np.einsum("ij,ij->i", e, e)
            with np.errstate(divide="ignore", invalid="ignore"):
                s = np.clip(np.einsum("ij,ij->i", c - a, e) / ee, 0, 1)
            s = np.where(ee > 0, s, 0)
            q = a + s[:, None] * e
            closest.append(float(np.min(np.hypot(*(c - q).T))))
        else:
            closest.append(float(np.hypot(*(c - p[0]))))
    dtf = np.diff(traj.t)
    below = traj.clearance[1:] < design.mpc.safe_distance
    coll = traj.clearance[1:] < 0
    pitch_bad = np.abs(traj.states[1:, 2]) > lim.pitch_max + INPUT_TOL
    viol = np.array([input_violation(design, u) for u in traj.inputs]) if len(traj.inputs) else np.zeros(0)
    plan_bad = 0
    for k in range(traj.plan_inputs.shape[0]):
        pu = traj.plan_inputs[k]
        pu = pu[np.all(np.isfinite(pu), axis=1)]
        px = traj.plans[k]
        px = px[np.all(np.isfinite(px), axis=1)]
        bad = any(input_violation(design, u) > INPUT_TOL for u in pu)
        bad = bad or bool(np.any(np.abs(px[1:, 2]) > lim.pitch_max + INPUT_TOL)) if px.size else bad
        plan_bad += int(bad)
    reach = tuple(None if not np.isfinite(r) else float(r) for r in traj.waypoint_reach_t)
    alt = traj.altimeter[np.isfinite(traj.altimeter)]
    solve = traj.solve_time if traj.solve_time.size else np.zeros(1)
    return Metrics(
        controller=traj.controller,
        end_reason=traj.end_reason,
        completion_time=reach[-1] if traj.completed else None,
        closest_approach=tuple(closest),
        reach_time=reach,
        arrival_radius=design.mission.arrival_radius,
        min_clearance=float(np.min(traj.clearance)),
        d_min=design.mpc.safe_distance,
        time_below_d_min=float(np.sum(dtf[below])),
        time_in_collision=float(np.sum(dtf[coll])),
        min_altimeter=float(alt.min()) if alt.size else None,
        input_violations=int(np.sum(viol > INPUT_TOL)),
        max_input_violation=float(viol.max(initial=0.0)),
        pitch_max_abs=float(np.max(np.abs(traj.states[:, 2]))),
        pitch_bound=lim.pitch_max,
        time_pitch_violation=float(np.sum(dtf[pitch_bad])),
        plan_violations=plan_bad,
        solve_median=float(np.median(solve)),
        solve_p95=float(np.percentile(solve, 95)),
        solve_max=float(np.max(solve)),
        failed_steps=int(sum(s != "ok" for s in traj.status)),
        controller_failures=int(sum(e.kind == "controller_failure" for e in traj.events)),
        steps=len(traj.status),
        solver=solver_stats(traj),
    )


def solver_stats(traj: Trajectory) -> SolverStats:
    """Solve times, solver calls, the stage that produced each input (primary solver or a
    fallback) and the solver-failure events of a run."""
    solve = traj.solve_time if traj.solve_time.size else np.zeros(1)
    stages = traj.stage if len(traj.stage) == len(traj.status) else ("",) * len(traj.status)
    by: dict[str, int] = {}
    for s in stages:
        by[s or "unknown"] = by.get(s or "unknown", 0) + 1
    primary = sum(
        1 for s, st in zip(stages, traj.status, strict=True) if s and st == "ok" and s not in FALLBACK_STAGES
    )
    fallback = sum(1 for s in stages if s in FALLBACK_STAGES)
    fails = sum(
        1 for e in traj.events if e.kind == "controller" and e.detail.startswith(SOLVER_FAILURE_PREFIXES)
    )
    return SolverStats(
        calls=len(traj.status),
        solve_time_median_s=float(np.median(solve)),
        solve_time_p95_s=float(np.percentile(solve, 95)),
        solve_time_max_s=float(np.max(solve)),
        solver_calls=int(np.sum(traj.solves)) if traj.solves.size else 0,
        solver_time_s=float(np.sum(traj.solver_time)) if traj.solver_time.size else 0.0,
        primary_steps=primary,
        fallback_steps=fallback,
        steps_by_stage=by,
        solver_failure_events=fails,
        controller_failures=int(sum(e.kind == "controller_failure" for e in traj.events)),
        # wall-clock, measured only: nothing downstream may decide on it
        deadline_misses=int(np.sum(traj.solve_time > traj.dt)) if traj.solve_time.size else 0,
        iterations=None,
    )  # the documented default: not available through the compiled solvers
