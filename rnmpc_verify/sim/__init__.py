"""Simulation: world, multibeam sonar (Eqs. 24-31), heave disturbance, closed loop."""

from .closed_loop import (CONTROLLERS, ClaimResult, Comparison, Event, Metrics, SimOptions, Trajectory,
                          compare, compute_metrics, load_trajectory, make_controller, simulate)
from .disturbance import Disturbance, make_disturbance
from .sonar import MultibeamSonar, ObstacleMemory, Scan, SonarOptions, covering_circle
from .world import World, flat_world, make_world, seamounts_world, tase2024_world

__all__ = [
    "CONTROLLERS", "ClaimResult", "Comparison", "Event", "Metrics", "SimOptions", "Trajectory",
    "compare", "compute_metrics", "load_trajectory", "make_controller", "simulate",
    "Disturbance", "make_disturbance",
    "MultibeamSonar", "ObstacleMemory", "Scan", "SonarOptions", "covering_circle",
    "World", "flat_world", "make_world", "seamounts_world", "tase2024_world",
]
