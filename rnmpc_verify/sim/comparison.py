"""Controllers by name and the paper's comparison of the RNMPC with the DVA baseline (Sec. IV, Figs. 5-6)."""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from ..control.base import Controller
from ..errors import SimulationError
from .disturbance import Disturbance, make_disturbance
from .loop import SimOptions, simulate
from .metrics import Metrics, compute_metrics
from .trajectory import Trajectory
from .world import World, make_world

if TYPE_CHECKING:
    from ..design import Design

__all__ = ["CONTROLLERS", "make_controller", "ClaimResult", "Comparison", "compare"]

CONTROLLERS = ("rnmpc", "dva")


def make_controller(design: Design, name: str, **kwargs: Any) -> Controller:
    """``"rnmpc"`` (control/rnmpc.py, Eq. 9; control/pathfollow.py when ``[formulation] kind =
    "path_following"``) or ``"dva"`` (control/dva.py, Eqs. 37-41)."""
    if name == "dva":
        from ..control.dva import DVA

        return DVA(design)
    if name == "rnmpc" and design.formulation.path_following:
        from ..control.pathfollow import PathFollowingRNMPC  # same name, its own OCP

        return PathFollowingRNMPC(design, **kwargs)
    if name == "rnmpc":
        try:
            from ..control.rnmpc import RNMPC
        except ImportError as exc:
            raise SimulationError(
                f"the RNMPC controller is not available in this build ({exc}); use --controller dva"
            ) from None
        return RNMPC(design, **kwargs)
    raise SimulationError(f"unknown controller {name!r}; controllers are {', '.join(CONTROLLERS)}")


@dataclass(frozen=True)
class ClaimResult:
    """One part of the paper's comparison claim, with the numbers it compared."""

    claim: str
    verdict: str  # settings.HOLDS / FAILS
    margin: float  # > 0: holds with room
    values: dict


@dataclass(frozen=True, eq=False)
class Comparison:
    runs: tuple[Trajectory, ...]
    metrics: tuple[Metrics, ...]
    claims: tuple[ClaimResult, ...]
    disturbance: dict
    wall_time_s: tuple[float, ...]

    def to_dict(self) -> dict[str, Any]:
        return {
            "disturbance": self.disturbance,
            "metrics": {m.controller: m.to_dict() for m in self.metrics},
            "wall_time_s": {m.controller: w for m, w in zip(self.metrics, self.wall_time_s, strict=True)},
            "claims": [c.__dict__ for c in self.claims],
        }


def compare(
    design: Design,
    *,
    disturbance: Disturbance | None = None,
    world: World | None = None,
    options: SimOptions | None = None,
    controllers: tuple[str, ...] = ("rnmpc", "dva"),
) -> Comparison:
    """The paper's comparison (Sec. IV): each controller on the same world and disturbance.

    Claims tested (the paper's Fig. 5-6 statements): RNMPC keeps the clearance >= d_min; DVA
    does not; RNMPC passes closer to every waypoint (inconclusive unless both runs completed).
    Each is a :class:`ClaimResult` with its margin (> 0: holds with room).
    """
    from ..settings import FAILS, HOLDS, INCONCLUSIVE

    world = world if world is not None else make_world(design)
    dist = disturbance if disturbance is not None else make_disturbance(design)
    runs, mets, walls = [], [], []
    for name in controllers:
        ctrl = make_controller(design, name)
        t0 = time.perf_counter()
        tr = simulate(design, ctrl, world=world, disturbance=dist, options=options, name=name)
        walls.append(time.perf_counter() - t0)
        runs.append(tr)
        mets.append(compute_metrics(tr, design))
    claims: list[ClaimResult] = []
    by = {m.controller: m for m in mets}
    d_min = design.mpc.safe_distance
    if "rnmpc" in by:
        r = by["rnmpc"]
        mg = r.min_clearance - d_min
        claims.append(
            ClaimResult(
                "rnmpc keeps clearance >= d_min",
                HOLDS if mg >= 0 else FAILS,
                mg,
                {"min_clearance": r.min_clearance, "d_min": d_min, "end_reason": r.end_reason},
            )
        )
    if "dva" in by:
        dv = by["dva"]
        mg = d_min - dv.min_clearance
        claims.append(
            ClaimResult(
                "dva does not keep clearance >= d_min",
                HOLDS if mg > 0 else FAILS,
                mg,
                {"min_clearance": dv.min_clearance, "d_min": d_min, "end_reason": dv.end_reason},
            )
        )
    if "rnmpc" in by and "dva" in by:
        a, b = np.array(by["rnmpc"].closest_approach), np.array(by["dva"].closest_approach)
        diff = b - a
        mg = float(diff.min())
        # tracking is compared only when both runs reached the end: a waypoint never reached
        # because of a collision says nothing about tracking precision
        both = by["rnmpc"].completion_time is not None and by["dva"].completion_time is not None
        verdict = (HOLDS if mg > 0 else FAILS) if both else INCONCLUSIVE
        claims.append(
            ClaimResult(
                "rnmpc passes closer to every waypoint",
                verdict,
                mg,
                {
                    "rnmpc": a.tolist(),
                    "dva": b.tolist(),
                    "dva_minus_rnmpc": diff.tolist(),
                    "both_completed": both,
                },
            )
        )
    return Comparison(tuple(runs), tuple(mets), tuple(claims), dist.describe(), tuple(walls))
