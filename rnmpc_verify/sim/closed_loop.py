"""The closed loop's public names in one place (the modules that do the work are listed below).

:mod:`.plant` (Eq. 2, RK4), :mod:`.loop` (:func:`simulate`), :mod:`.trajectory` (arrays and the
file, a :class:`rnmpc_verify.documents.trajectory.TrajectoryDocument`), :mod:`.metrics` (what a
run shows, solver statistics), :mod:`.comparison` (controllers by name, the paper's comparison).
"""

from ..control.safe import safe_command  # the one rule, shared with the RNMPC's fallback
from .comparison import CONTROLLERS, ClaimResult, Comparison, compare, make_controller
from .loop import SimOptions, simulate
from .metrics import Metrics, compute_metrics, solver_stats
from .plant import INPUT_TOL, rk4_step
from .trajectory import ARRAY_DOC, Event, Trajectory, load_trajectory

__all__ = [
    "SimOptions",
    "rk4_step",
    "Event",
    "Trajectory",
    "Metrics",
    "simulate",
    "compute_metrics",
    "load_trajectory",
    "safe_command",
    "ARRAY_DOC",
    "INPUT_TOL",
    "CONTROLLERS",
    "make_controller",
    "ClaimResult",
    "Comparison",
    "compare",
    "solver_stats",
]
