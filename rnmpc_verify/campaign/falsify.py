"""Falsification: search the heave profiles |w| <= w_bar for the one that minimises a
specification's robustness, with CMA-ES (``cma``) or, as the baseline, uniform random search.

Search space: w(t) piecewise constant over K segments of length T_seg = t_max / K (t_max the
closed loop's horizon, the sum of the waypoint time bounds of :mod:`.specs`), each value
w_bar * x_j with x in [-1, 1]^K, on the design's own world (``[world]``) from the mission start.
With ``world_mounts = m > 0`` the world varies too: it is the campaign's random world family
(:mod:`.scenario`) with m Gaussian seamounts and no wreck, each given by three more coordinates
in [-1, 1] mapped affinely onto the campaign distribution's bounds (:func:`search_space` states
them): centre x in [x_start + 400 m, x_last_waypoint], crest depth z_path(x) + [-40, +80] m,
width [150, 450] m; base depth max(z_path) + 150 m (the middle of the campaign's U(100, 200)),
2 m roughness of seed 0. With ``uncharted = "inside"`` the world is the design's chart raised by
``bumps`` trapezoidal bumps of its ``[world.unknown]`` class instead (``"outside"``: 1.5 times the
class's slope and height), each given by three coordinates: centre x in [x_start + 300 m,
x_last_waypoint], plateau width [0, 200] m, plateau height [0, H]; the flanks rise at the class's
slope (:func:`..sim.uncharted.bump_field`), so every candidate world lies in the class and the search
is restricted to it (heave and unknown terrain together). A seamount world that the campaign
would redraw (seabed within R + d_min + 20 m of the start or a waypoint) is not simulated: its
row is an error row (robustness NaN, scored +inf) and it counts against the budget like any
candidate.
Each candidate is one closed-loop simulation scored by :func:`.rows.run_row`, so a candidate is
exactly a campaign row (``source = "falsify"``). A candidate whose run fails to answer (NaN) scores
+inf for the search (it is not a counterexample) and is recorded as such.

Objectives: a specification's robustness (:data:`.specs.SPEC_NAMES`), or, for the path-following
RNMPC, ``cross_track``: 1 - max_k |e_k| / e_bar, the run monitor's ratio
(``mon_max_cross_track_ratio``; < 0: the certified corridor broken), or ``cruise_pitch``: psi_c -
max |psi| [deg], the monitor's slack of the sensing condition's first premise
(``mon_cruise_pitch_slack_deg``; < 0: the premise broken on an admissible run; a design with
``[world.unknown]`` only).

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
from .rows import error_row, run_row
from .scenario import UNCHARTED_MARGIN, Scenario, path_depth, uncharted_class, world_admissible
from .specs import SPEC_NAMES, waypoint_time_bounds

if TYPE_CHECKING:
    from ..design import Design

__all__ = [
    "FalsifyResult",
    "falsify",
    "piecewise_scenario",
    "local_map",
    "search_space",
    "world_from_unit",
    "bumps_from_unit",
    "METHODS",
    "OBJECTIVES",
    "objective_value",
]

METHODS = ("cma", "random")
#: what the falsifier can minimise: a specification's robustness, or the monitor's cross-track room
OBJECTIVES = (*SPEC_NAMES, "cross_track", "cruise_pitch")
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
    world_mounts: int = 0  # seamounts varied with the heave (0: the design's world)
    search_space: tuple[tuple[str, str], ...] = ()  # (parameter, bounds) as stated in the output
    best_world: tuple[tuple[float, float, float], ...] = ()  # (x, height, width) per seamount
    uncharted: str = ""  # "inside" / "outside": bumps of [world.unknown]'s class varied with the heave
    best_bumps: tuple[tuple[float, float, float], ...] = ()  # (centre, width, height) per bump [m]
    bump_class: tuple[float, ...] = ()  # (slope [deg], height [m]) of the bumps searched
    unanswered: int = (
        0  # candidates whose run gave no answer (scored +inf, e.g. a world the simulator refuses)
    )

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
            "world_mounts": self.world_mounts,
            "search_space": dict(self.search_space),
            "best_world": [list(m) for m in self.best_world],
            "uncharted": self.uncharted,
            "best_bumps": [list(b) for b in self.best_bumps],
            "bump_class": list(self.bump_class),
            "unanswered": self.unanswered,
        }


#: the bounds of the world coordinates (the campaign distribution's, :mod:`.scenario`)
MOUNT_X_MARGIN = 400.0  # [m] after the start
CREST_OFFSET = (-40.0, 80.0)  # [m] crest depth minus path depth
MOUNT_WIDTH = (150.0, 450.0)  # [m]
BASE_BELOW_PATH = 150.0  # [m] base depth minus the deepest path point
BUMP_WIDTH = (0.0, 200.0)  # [m] an uncharted bump's plateau width (the campaign's draw's)


def _affine(u: float, lo: float, hi: float) -> float:
    return lo + 0.5 * (float(np.clip(u, -1.0, 1.0)) + 1.0) * (hi - lo)


def world_from_unit(
    design: Design, coords: Sequence[float] | np.ndarray
) -> tuple[tuple[float, float, float], ...]:
    """Seamounts (x, height, width) from 3 coordinates in [-1, 1] each (the module's mapping)."""
    xs, zs = path_depth(design)
    (x_lo, x_hi), (_, z_hi) = design.mission.workspace
    lo, hi = max(x_lo, float(xs[0]) + MOUNT_X_MARGIN), min(x_hi, float(xs[-1]))
    base = min(float(zs.max()) + BASE_BELOW_PATH, z_hi)
    out = []
    for j in range(len(coords) // 3):
        a, b, c = coords[3 * j : 3 * j + 3]
        x = _affine(a, lo, hi) if hi > lo else 0.5 * (lo + hi)
        crest = float(np.interp(x, xs, zs)) + _affine(b, *CREST_OFFSET)
        out.append((x, max(base - max(crest, 20.0), 1.0), _affine(c, *MOUNT_WIDTH)))
    return tuple(sorted(out))


def bumps_from_unit(
    design: Design, coords: Sequence[float] | np.ndarray, outside: bool = False
) -> tuple[tuple[float, float, float], ...]:
    """Bumps (centre, plateau width, plateau height) of the class from 3 coordinates in [-1, 1]
    each (the module's mapping); a height maps onto [0, H], H itself at +1."""
    _, height = uncharted_class(design, outside)
    xs, _ = path_depth(design)
    lo, hi = float(xs[0]) + UNCHARTED_MARGIN, float(xs[-1])
    out = []
    for j in range(len(coords) // 3):
        a, b, c = coords[3 * j : 3 * j + 3]
        out.append((_affine(a, lo, hi), _affine(b, *BUMP_WIDTH), min(_affine(c, 0.0, height), height)))
    return tuple(sorted(out))


def search_space(
    design: Design, segments: int, world_mounts: int = 0, uncharted: str = "", bumps: int = 0
) -> tuple[tuple[str, str], ...]:
    """What the falsifier searches over, with the bounds, as (parameter, bounds) lines."""
    wb = design.limits.heave_max
    seg = sum(waypoint_time_bounds(design)) / segments
    out = [("heave", f"{segments} piecewise-constant values in [-{wb:g}, +{wb:g}] m/s, {seg:.1f} s each")]
    if uncharted:
        slope, height = uncharted_class(design, uncharted == "outside")
        xs, _ = path_depth(design)
        where = (
            "inside the class, at its limit"
            if uncharted == "inside"
            else "outside the class: 1.5 times its height, flanks at 1.5 times its slope, at most 89 deg"
        )
        out.append(
            (
                "world",
                f"the design's chart raised by {bumps} trapezoidal bumps of [world.unknown] ({where}): "
                f"flanks at {slope:.6g} deg, centre x in [{float(xs[0]) + UNCHARTED_MARGIN:g}, "
                f"{float(xs[-1]):g}] m, plateau width [{BUMP_WIDTH[0]:g}, {BUMP_WIDTH[1]:g}] m, "
                f"plateau height [0, {height:g}] m",
            )
        )
        return tuple(out)
    if world_mounts <= 0:
        return (*out, ("world", f"the design's own world ({design.world.name}), fixed"))
    xs, zs = path_depth(design)
    (x_lo, x_hi), (_, z_hi) = design.mission.workspace
    lo, hi = max(x_lo, float(xs[0]) + MOUNT_X_MARGIN), min(x_hi, float(xs[-1]))
    base = min(float(zs.max()) + BASE_BELOW_PATH, z_hi)
    out.append(
        (
            "world",
            f"{world_mounts} Gaussian seamounts, no wreck: centre x in [{lo:g}, {hi:g}] m, crest depth "
            f"z_path(x) + [{CREST_OFFSET[0]:+g}, {CREST_OFFSET[1]:+g}] m, width [{MOUNT_WIDTH[0]:g}, "
            f"{MOUNT_WIDTH[1]:g}] m; base depth {base:g} m; 2 m roughness (seed 0); worlds within "
            "R + d_min + 20 m of the start or a waypoint are not simulated (scored +inf)",
        )
    )
    return tuple(out)


def piecewise_scenario(
    design: Design,
    values: Sequence[float],
    segment_s: float,
    controller: str,
    index: int,
    seed: int,
    mounts: Sequence[tuple[float, float, float]] = (),
    bumps: Sequence[tuple[float, float, float]] = (),
    bump_class: tuple[float, float] | None = None,
) -> Scenario:
    """A falsifier candidate: the design's start, heave ``values`` held ``segment_s`` each, on the
    design's world, or with ``mounts`` (x, height, width) on that random world, or with ``bumps``
    (centre, width, height) of ``bump_class`` (slope [deg], H [m]) on its chart (module doc)."""
    vals = tuple(float(v) for v in values)
    _, zs = path_depth(design)
    z_hi = design.mission.workspace[1][1]
    return Scenario(
        index=int(index),
        seed=int(seed),
        controller=controller,
        mounts_x=tuple(float(m[0]) for m in mounts),
        mounts_height=tuple(float(m[1]) for m in mounts),
        mounts_width=tuple(float(m[2]) for m in mounts),
        wrecks_x=(),
        wrecks_length=(),
        wrecks_height=(),
        base_depth=min(float(zs.max()) + BASE_BELOW_PATH, z_hi) if mounts else 0.0,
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
        world_kind="random" if mounts else ("uncharted" if bump_class else "design"),
        bump_slope_deg=float(bump_class[0]) if bump_class else 0.0,
        bump_height=float(bump_class[1]) if bump_class else 0.0,
        bumps=tuple(float(v) for b in bumps for v in b),
    )


def local_map(design: Design, reading: str = "structural") -> MapRows:
    """Evaluate candidates one after the other in this process."""
    raw = design.raw
    return lambda scns: [run_row("falsify", -1, raw, s.to_row(), reading) for s in scns]


def objective_value(row: dict, spec: str) -> float:
    """The objective ``spec`` (:data:`OBJECTIVES`) of a row: a robustness or a monitor slack (NaN:
    not measured)."""
    if spec == "cross_track":
        return 1.0 - float(row.get("mon_max_cross_track_ratio", math.nan))
    if spec == "cruise_pitch":
        return float(row.get("mon_cruise_pitch_slack_deg", math.nan))
    return float(row[f"rob_{spec}"])


def _score(row: dict, spec: str) -> float:
    v = objective_value(row, spec)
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
    world_mounts: int = 0,
    uncharted: str = "",
    bumps: int = 4,
) -> FalsifyResult:
    """Minimise ``spec``'s robustness over piecewise-constant heave, and with ``world_mounts`` > 0
    over that many seamounts too, or with ``uncharted`` ("inside" / "outside") over ``bumps``
    bumps of the design's [world.unknown] class (module doc), in ``budget`` candidates."""
    if spec not in OBJECTIVES:
        raise RnmpcError(f"falsify: unknown specification {spec!r}; objectives are {', '.join(OBJECTIVES)}")
    if method not in METHODS:
        raise RnmpcError(f"falsify: method must be one of {', '.join(METHODS)}; got {method!r}")
    if not (isinstance(segments, int) and segments >= 1 and isinstance(budget, int) and budget >= 1):
        raise RnmpcError(f"falsify: segments and budget must be integers >= 1; got {segments}, {budget}")
    if not (isinstance(world_mounts, int) and 0 <= world_mounts <= 8):
        raise RnmpcError(f"falsify: world_mounts must be an integer in 0..8; got {world_mounts!r}")
    if uncharted not in ("", "inside", "outside"):
        raise RnmpcError(f"falsify: uncharted must be 'inside' or 'outside'; got {uncharted!r}")
    if uncharted and not (isinstance(bumps, int) and 1 <= bumps <= 8):
        raise RnmpcError(f"falsify: bumps must be an integer in 1..8; got {bumps!r}")
    if uncharted and world_mounts:
        raise RnmpcError("falsify: seamounts and uncharted bumps are two worlds; choose one")
    outside = uncharted == "outside"
    bump_class = uncharted_class(design, outside) if uncharted else None
    n_bumps = bumps if uncharted else 0
    mapper = map_rows or local_map(design)
    wb = design.limits.heave_max
    seg = sum(waypoint_time_bounds(design)) / segments
    dim = segments + 3 * world_mounts + 3 * n_bumps
    pop = popsize or max(4, 4 + int(3 * math.log(dim)))
    hist: list[float] = []
    best: tuple[float, Scenario, dict] | None = None
    counter = [0]

    def evaluate(xs: Sequence[np.ndarray]) -> list[float]:
        nonlocal best
        scns = [
            piecewise_scenario(
                design,
                np.clip(x[:segments], -1, 1) * wb,
                seg,
                controller,
                counter[0] + i,
                seed,
                () if uncharted else world_from_unit(design, x[segments:]),
                bumps_from_unit(design, x[segments:], outside) if uncharted else (),
                bump_class,
            )
            for i, x in enumerate(xs)
        ]
        counter[0] += len(scns)
        ok = [not sc.mounts_x or world_admissible(design, sc) for sc in scns]
        simulated = iter(mapper([sc for sc, k in zip(scns, ok, strict=True) if k]))
        rows = [
            next(simulated)
            if k
            else error_row(
                "falsify", -1, sc, "inadmissible world: solid within R + d_min + 20 m of the path's points"
            )
            for sc, k in zip(scns, ok, strict=True)
        ]
        scores = [_score(r, spec) for r in rows]
        for s, r, sc in zip(scores, rows, scns, strict=True):
            hist.append(s)
            if best is None or s < best[0]:
                best = (s, sc, r)
        return scores

    rng = np.random.default_rng(seed)
    if method == "random":
        while len(hist) < budget:
            n = min(pop, budget - len(hist))
            evaluate(list(rng.uniform(-1.0, 1.0, (n, dim))))
    else:
        import cma

        es = cma.CMAEvolutionStrategy(
            np.zeros(dim),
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
    b = best[1]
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
        tuple(b.heave_values),
        best[2],
        world_mounts,
        search_space(design, segments, world_mounts, uncharted, n_bumps),
        tuple(zip(b.mounts_x, b.mounts_height, b.mounts_width, strict=True)),
        uncharted,
        tuple(zip(b.bumps[0::3], b.bumps[1::3], b.bumps[2::3], strict=True)),
        tuple(bump_class or ()),
        sum(not math.isfinite(h) for h in hist),
    )
