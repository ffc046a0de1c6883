"""Types shared by the controllers and the closed loop.

A controller is called once per control sample with an :class:`Observation` (what the vehicle
knows: its state, the active waypoint, the sonar's obstacle circles) and returns a
:class:`ControlOutput`. It never raises on a failed solve: the failure is an event in the output
and the input is a fallback.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

__all__ = ["Circle", "Observation", "ControlOutput", "Controller"]


@dataclass(frozen=True)
class Circle:
    """An obstacle disc B(p_o, r_o) of Eqs. (26)-(29), inertial x-z-down coordinates [m]."""

    x: float
    z: float
    radius: float


@dataclass(frozen=True)
class Observation:
    t: float  # time [s]
    state: np.ndarray  # measured [x, z, theta]
    waypoint_index: int  # index of the active waypoint in the mission
    target: tuple[float, float, float]  # x_l = [x_l, z_l, theta_l] of Eq. (10a)
    circles: tuple[Circle, ...] = ()  # obstacle circles currently known
    altitude: float | None = None  # altimeter range to the seabed [m], None: no return


@dataclass(frozen=True)
class ControlOutput:
    u: np.ndarray  # applied input [surge, pitch rate]
    status: str  # "ok" or the fallback used ("shifted_plan", "safe_stop", ...)
    solve_time_s: float = 0.0
    plan: np.ndarray | None = None  # predicted states (N+1, 3), plan[0] = state
    plan_inputs: np.ndarray | None = None  # planned inputs (N, 2)
    events: tuple[str, ...] = field(default_factory=tuple)
    stage: str = ""  # what produced u: the solver, a fallback, "safe_stop", ...
    solves: int = 0  # solver calls made in this call
    solver_time_s: float = 0.0  # their summed wall time [s]

    @classmethod
    def of(
        cls,
        t0: float,
        plan: np.ndarray,
        inputs: np.ndarray,
        status: str,
        stage: str,
        events: list[str],
        solves: int = 0,
        spent: float = 0.0,
    ) -> ControlOutput:
        """The output of a call that began at ``t0`` (perf_counter) and applies ``inputs[0]``."""
        return cls(
            inputs[0].copy(),
            status,
            time.perf_counter() - t0,
            plan,
            inputs,
            tuple(events),
            stage=stage,
            solves=solves,
            solver_time_s=spent,
        )


class Controller(Protocol):
    def reset(self) -> None: ...

    def __call__(self, obs: Observation) -> ControlOutput: ...
