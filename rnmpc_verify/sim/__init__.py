"""Simulation: world, multibeam sonar (Eqs. 24-31), heave disturbance, plant, closed loop, metrics."""

from .comparison import CONTROLLERS, ClaimResult, Comparison, compare, make_controller
from .disturbance import Disturbance, make_disturbance
from .loop import SimOptions, simulate
from .metrics import Metrics, compute_metrics, solver_stats
from .plant import INPUT_TOL, rk4_step
from .sonar import MultibeamSonar, ObstacleMemory, Scan, SonarOptions, covering_circle
from .trajectory import Event, Trajectory, load_trajectory
from .world import World, flat_world, make_world, seamounts_world, tase2024_world

__all__ = [
    "CONTROLLERS",
    "ClaimResult",
    "Comparison",
    "Event",
    "Metrics",
    "SimOptions",
    "Trajectory",
    "compare",
    "compute_metrics",
    "load_trajectory",
    "make_controller",
    "simulate",
    "solver_stats",
    "INPUT_TOL",
    "rk4_step",
    "Disturbance",
    "make_disturbance",
    "MultibeamSonar",
    "ObstacleMemory",
    "Scan",
    "SonarOptions",
    "covering_circle",
    "World",
    "flat_world",
    "make_world",
    "seamounts_world",
    "tase2024_world",
]
