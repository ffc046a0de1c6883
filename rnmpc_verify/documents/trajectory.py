"""The trajectory file: a versioned document beside the arrays of one closed-loop run.

A run is written as ``STEM.npz`` (the arrays named in :data:`ARRAY_DOC`, SI units, radians) and
``STEM.json``, a :class:`TrajectoryDocument`: the scalars (controller, world, end reason, dt,
waypoints), the status and stage names the arrays index, the events, the solver statistics
(:class:`SolverStats`), the array documentation and the run's settings. Reading validates the
document: a missing key, a wrong type or another ``schema_version`` is an error naming it.

Let K denote the number of control calls, T the number of plant samples, N the horizon.
"""

from __future__ import annotations

from typing import Any, Final, Literal

from pydantic import BaseModel, ConfigDict, Field

__all__ = ["SCHEMA_VERSION", "ARRAY_DOC", "EventDoc", "SolverStats", "TrajectoryDocument"]

SCHEMA_VERSION: Final = 1

ARRAY_DOC = {
    "t": "plant time [s], (T,)",
    "states": "plant state [x m, z m (down), theta rad] at t, (T, 3)",
    "disturbance": "heave velocity w(t) [m/s] at t, (T,)",
    "clearance": "exact clearance of the collision disc to the solid [m] at t, (T,)",
    "altimeter": "range from O_B down the body Z axis [m] at t, NaN = no return, (T,)",
    "waypoint": "index of the active waypoint at t, (T,)",
    "t_ctrl": "control sample times [s], (K,)",
    "states_ctrl": "state seen by the controller at t_ctrl, (K, 3)",
    "inputs": "input applied over [t_k, t_k + dt): [u m/s, q rad/s], (K, 2)",
    "solve_time": "controller wall time per call [s], (K,)",
    "status_code": "index into json 'status_names' of each output's status, (K,)",
    "stage_code": "index into json 'stage_names' of what produced each applied input, (K,)",
    "solves": "solver calls made in each controller call, (K,)",
    "solver_time": "summed wall time of those solver calls [s], (K,)",
    "plans": "predicted states of each call, NaN-padded, (K, N+1, 3)",
    "plan_inputs": "planned inputs of each call, NaN-padded, (K, N, 2)",
    "circles": "obstacle circles given to the controller: rows [k, x, z, r], (M, 4)",
    "waypoint_reach_t": "time each waypoint was reached [s], NaN = not reached, (L,)",
}


class _Doc(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class EventDoc(_Doc):
    t: float
    kind: str
    detail: str = ""


class SolverStats(_Doc):
    """What the controller's solver did over a run (campaign rows carry these)."""

    calls: int = Field(description="controller calls (K)")
    solve_time_median_s: float = Field(description="median wall time of a controller call [s]")
    solve_time_p95_s: float
    solve_time_max_s: float
    solver_calls: int = Field(description="solver calls, the failed and rejected ones included")
    solver_time_s: float = Field(description="summed wall time of the solver calls [s]")
    primary_steps: int = Field(description="calls whose applied input is the primary solver's answer")
    fallback_steps: int = Field(description="calls whose applied input came from a fallback")
    steps_by_stage: dict[str, int] = Field(description="calls per stage that produced the input")
    solver_failure_events: int = Field(
        description="solve_failed / solve_rejected / soft_failed / soft_rejected events"
    )
    controller_failures: int = Field(description="calls that raised or returned an invalid input")
    deadline_misses: int = Field(
        0,
        description="controller calls whose measured wall time exceeded the sampling time dt (a "
        "measurement of the machine that ran it: it changes no trajectory or verdict)",
    )
    iterations: int | None = Field(
        None,
        description="solver iterations; None: not available through the compiled solvers' buffer interface",
    )


class TrajectoryDocument(_Doc):
    """The JSON half of a saved trajectory (``STEM.json``)."""

    schema_version: Literal[1] = SCHEMA_VERSION
    kind: Literal["rnmpc-verify trajectory"] = "rnmpc-verify trajectory"
    toolkit_version: str
    controller: str
    world: str
    design_name: str
    end_reason: str
    completed: bool
    dt: float
    waypoints: list[tuple[float, float]]
    status_names: list[str]
    stage_names: list[str]
    events: list[EventDoc]
    solver: SolverStats
    arrays: dict[str, str] = Field(default_factory=lambda: dict(ARRAY_DOC))
    info: dict[str, Any] = Field(default_factory=dict)
