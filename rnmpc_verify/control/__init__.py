"""Controllers: the RNMPC of Eq. (9), its path-following form and the DVA baseline of
Eqs. (37)-(41)."""

from .base import Circle, Controller, ControlOutput, Observation
from .dva import DVA
from .pathfollow import PathFollowingRNMPC
from .rnmpc import DEFAULT_SOLVER, RNMPC, SOLVERS, PlanCheck, SoftReport, SolverSet, check_plan
from .safe import safe_command

__all__ = [
    "Circle",
    "ControlOutput",
    "Controller",
    "Observation",
    "DVA",
    "RNMPC",
    "PathFollowingRNMPC",
    "DEFAULT_SOLVER",
    "SOLVERS",
    "PlanCheck",
    "SoftReport",
    "SolverSet",
    "check_plan",
    "safe_command",
]
