"""Falsification: search the heave profiles |w| <= w_bar for the one that minimises a
specification's robustness, with CMA-ES (``cma``) or, as the baseline, uniform random search.

Search space: w(t) piecewise constant over K segments of length T_seg = t_max / K (t_max the
closed loop's horizon, the sum of the waypoint time bounds of :mod:`.specs`), each value
w_bar * x_j with x in [-1, 1]^K, on the design's own world (``[world]``) from the mission start.
Each candidate is one closed-loop simulation scored by :func:`.rows.run_row`, so a candidate is
exactly a campaign row (``source = "falsify"``). A candidate whose run fails to answer (NaN) scores
+inf for the search (it is not a counterexample) and is recorded as such.

``map_rows`` evaluates a batch of scenarios (in parallel on Dask from the campaign, in process by
default) and returns their rows in order.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import RnmpcError
from .rows import run_row
from .scenario import Scenario
from .specs import SPEC_NAMES, waypoint_time_bounds

if TYPE_CHECKING:
    from ..design import Design

__all__ = ["FalsifyResult", "falsify", "piecewise_scenario", "local_map", "METHODS"]

METHODS = ("cma", "random")
MapRows = Callable[[Sequence[Scenario]], list[dict]]


@dataclass(frozen=True)
class FalsifyResult:
    method: str
    spec: str
    controller: str
    segments: int
    segment_s: float
    budget: int
    seed: int
    history: tuple[float, ...]  # robustness of each simulation, in evaluation order
    best_robustness: float
    best_values: tuple[float, ...]  # heave per segment [m/s]
    best_row: dict  # the best candidate's campaign row

    @property
    def best_so_far(self) -> tuple[float, ...]:
        return tuple(np.minimum.accumulate(np.array(self.history, float)).tolist()) if self.history else ()

    def to_dict(self) -> dict[str, Any]:
        return {
            "method": self.method,
            "spec": self.spec,
            "controller": self.controller,
            "segments": self.segments,
            "segment_s": self.segment_s,
            "budget": self.budget,
            "seed": self.seed,
            "history": list(self.history),
            "best_robustness": self.best_robustness,
            "best_values": list(self.best_values),
            "best_row": self.best_row.get("row"),
        }


def piecewise_scenario(
    design: Design, values: Sequence[float], segment_s: float, controller: str, index: int, seed: int
) -> Scenario:
    """A falsifier candidate: the design's world and start, heave ``values`` held ``segment_s`` each."""
    vals = tuple(float(v) for v in values)
    return Scenario(
        index=int(index),
        seed=int(seed),
        controller=controller,
        mounts_x=(),
        mounts_height=(),
        mounts_width=(),
        wrecks_x=(),
        wrecks_length=(),
        wrecks_height=(),
        base_depth=0.0,
        roughness_seed=0,
        heave_kind="piecewise",
        heave_amplitude=float(max(abs(v) for v in vals)),
        heave_sign=1.0,
        heave_period=0.0,
        heave_seed=0,
        heave_values=vals,
        heave_segment=float(segment_s),
        start_dz=0.0,
        start_pitch=0.0,
        source="falsify",
        world_kind="design",
    )


def local_map(design: Design, reading: str = "structural") -> MapRows:
    """Evaluate candidates one after the other in this process."""
    raw = design.raw
    return lambda scns: [run_row("falsify", -1, raw, s.to_row(), reading) for s in scns]


def _score(row: dict, spec: str) -> float:
    v = float(row[f"rob_{spec}"])
    return math.inf if math.isnan(v) else v


def falsify(
    design: Design,
    *,
    controller: str = "rnmpc",
    spec: str = "clearance",
    segments: int = 12,
    budget: int = 40,
    seed: int = 0,
    method: str = "cma",
    map_rows: MapRows | None = None,
    popsize: int | None = None,
) -> FalsifyResult:
    """Minimise ``spec``'s robustness over piecewise-constant heave (module doc) in ``budget`` runs."""
    if spec not in SPEC_NAMES:
        raise RnmpcError(
            f"falsify: unknown specification {spec!r}; specifications are {', '.join(SPEC_NAMES)}"
        )
    if method not in METHODS:
        raise RnmpcError(f"falsify: method must be one of {', '.join(METHODS)}; got {method!r}")
    if not (isinstance(segments, int) and segments >= 1 and isinstance(budget, int) and budget >= 1):
        raise RnmpcError(f"falsify: segments and budget must be integers >= 1; got {segments}, {budget}")
    mapper = map_rows or local_map(design)
    wb = design.limits.heave_max
    seg = sum(waypoint_time_bounds(design)) / segments
    pop = popsize or max(4, 4 + int(3 * math.log(segments)))
    hist: list[float] = []
    best: tuple[float, tuple[float, ...], dict] | None = None
    counter = [0]

    def evaluate(xs: Sequence[np.ndarray]) -> list[float]:
        nonlocal best
        scns = [
            piecewise_scenario(design, np.clip(x, -1, 1) * wb, seg, controller, counter[0] + i, seed)
            for i, x in enumerate(xs)
        ]
        counter[0] += len(scns)
        rows = mapper(scns)
        scores = [_score(r, spec) for r in rows]
        for s, r, sc in zip(scores, rows, scns, strict=True):
            hist.append(s)
            if best is None or s < best[0]:
                best = (s, sc.heave_values, r)
        return scores

    rng = np.random.default_rng(seed)
    if method == "random":
        while len(hist) < budget:
            n = min(pop, budget - len(hist))
            evaluate(list(rng.uniform(-1.0, 1.0, (n, segments))))
    else:
        import cma

        es = cma.CMAEvolutionStrategy(
            np.zeros(segments),
            0.5,
            {"bounds": [-1.0, 1.0], "popsize": pop, "seed": int(seed) + 1, "verbose": -9},
        )
        while len(hist) < budget:
            xs = es.ask()
            left = budget - len(hist)
            if left < len(xs):
                evaluate(xs[:left])  # a partial last generation: scored, not told
                break
            es.tell(xs, [s if math.isfinite(s) else 1e9 for s in evaluate(xs)])
    assert best is not None  # budget >= 1
    return FalsifyResult(
        method,
        spec,
        controller,
        segments,
        seg,
        budget,
        int(seed),
        tuple(hist),
        best[0],
        tuple(best[1]),
        best[2],
    )
