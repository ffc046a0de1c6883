"""Multibeam sonar and the covering-circle obstacle model, Eqs. (24)-(31).

Let beta denote ``half_swath``, Delta beta ``beam_step``, R the sonar ``range`` (not the
collision radius), l_B ``sonar_offset``, theta the pitch and p = [x, z] the position of O_B.

=============================  ==========================================  ==========================
paper                           meaning                                     code
=============================  ==========================================  ==========================
d = [d_0 .. d_{2b/Db}]          ranges, beam 0 on top                       ``Scan.ranges``
beta_i = beta - i Delta beta    beam angle in the body frame (24a) [recon]  ``MultibeamSonar.angles``
[x_i^B, z_i^B] (24b)            [d cos beta_i, -d sin beta_i] + [l_B, 0]     (inside :meth:`scan`)
p_i = J(theta) p^B + p (25)     hit point, inertial                         ``Scan.points``
d_i < R                         valid beam                                  ``Scan.valid``
a, b (>= 2)                     first beam and length of an obstacle run    ``Scan.runs`` (start, stop)
p_o, r_o (26)-(29)              covering circle of a run                    :func:`covering_circle`
dist >= d_min (30)-(31)         disc-disc clearance                         :func:`circle_clearance`
=============================  ==========================================  ==========================

With J(theta) = [[cos, sin], [-sin, cos]] (``model.body_to_inertial``), beam i points along
(cos(theta + beta_i), -sin(theta + beta_i)) from the sonar head p + l_B (cos theta, -sin theta).

**Choices the paper leaves open** (it is silent on each), as :class:`SonarOptions`:

* *splitting*: a run of contiguous valid beams is one obstacle (the paper); by default it is
  also split where two neighbouring hit points are more than ``split_distance`` = 10 m apart
  (a wreck seen in front of the seabed behind it), and optionally bisected until every circle
  has radius <= ``max_circle_radius`` (default: no limit, as printed).
* *memory*: circles are kept for ``memory_time`` = 10 s after the scan that saw them (an
  obstacle passing under the vehicle leaves the +-71.54 deg fan long before it is cleared);
  ``memory="none"`` uses only the scans of the last control interval.
* *5 Hz sonar vs 1 Hz control*: the sonar scans at its own rate inside the control interval;
  with ``memory="none"`` the controller sees the union of the scans since its last sample
  (``sync="union"``, default) or only the newest (``sync="latest"``).
* *pruning*: circles contained in another are dropped, then at most ``max_circles`` = 8,
  nearest first by disc-disc gap, are passed to the controller.
* a near-level run (|z_a - z_{a+b-1}| <= ``level_tol``) uses Eq. (26); otherwise Eqs. (27)-(28),
  whose centre lies straight below (or above) the shallower end point, can be very large
  for an almost level run: the disc then acts like a half-plane at that end point's depth.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING, Literal

import numpy as np

from ..control.base import Circle
from ..errors import SimulationError
from .geometry import kernels

if TYPE_CHECKING:
    from ..design import Design
    from .world import World

__all__ = [
    "SonarOptions",
    "Scan",
    "MultibeamSonar",
    "obstacle_runs",
    "covering_circle",
    "circle_clearance",
    "ObstacleMemory",
    "prune_circles",
]


@dataclass(frozen=True)
class SonarOptions:
    """How scans become obstacle circles; defaults documented in the module docstring."""

    split_distance: float | None = 10.0
    max_circle_radius: float | None = None
    level_tol: float = 1e-9
    memory: Literal["time", "none"] = "time"
    memory_time: float = 10.0
    sync: Literal["union", "latest"] = "union"
    max_circles: int = 8

    def __post_init__(self) -> None:
        if self.split_distance is not None and not (self.split_distance > 0):
            raise SimulationError(
                f"SonarOptions.split_distance must be > 0 or None; got {self.split_distance}"
            )
        if self.max_circle_radius is not None and not (self.max_circle_radius > 0):
            raise SimulationError(
                f"SonarOptions.max_circle_radius must be > 0 or None; got {self.max_circle_radius}"
            )
        if not (self.level_tol >= 0):
            raise SimulationError(f"SonarOptions.level_tol must be >= 0; got {self.level_tol}")
        if self.memory not in ("time", "none"):
            raise SimulationError(f"SonarOptions.memory must be 'time' or 'none'; got {self.memory!r}")
        if not (self.memory_time >= 0):
            raise SimulationError(f"SonarOptions.memory_time must be >= 0; got {self.memory_time}")
        if self.sync not in ("union", "latest"):
            raise SimulationError(f"SonarOptions.sync must be 'union' or 'latest'; got {self.sync!r}")
        if not (isinstance(self.max_circles, int) and self.max_circles >= 0):
            raise SimulationError(f"SonarOptions.max_circles must be an integer >= 0; got {self.max_circles}")


@dataclass(frozen=True, eq=False)
class Scan:
    """One sweep: ranges (``max_range`` for "no return"), hit points, runs and circles."""

    t: float
    state: np.ndarray
    ranges: np.ndarray  # (n,), max_range where nothing returned
    valid: np.ndarray  # (n,) bool, ranges < max_range
    points: np.ndarray  # (n, 2) inertial hit points (NaN where not valid)
    runs: tuple[tuple[int, int], ...]  # [start, stop) beam index ranges, each >= 2 beams
    circles: tuple[Circle, ...]

    @cached_property
    def circle_rows(self) -> np.ndarray:
        """The circles as rows (x, z, r), (k, 3)."""
        return np.array([(c.x, c.z, c.radius) for c in self.circles], float).reshape(-1, 3)


class MultibeamSonar:
    """A forward-looking multibeam sonar in the vertical plane, mounted l_B ahead of O_B."""

    def __init__(
        self,
        half_swath: float,
        beam_step: float,
        max_range: float,
        offset: float,
        rate_hz: float,
        beam_count: int | None = None,
        options: SonarOptions | None = None,
    ) -> None:
        if not (half_swath > 0 and beam_step > 0 and max_range > 0 and rate_hz > 0 and offset >= 0):
            raise SimulationError(
                "sonar needs half_swath, beam_step, range, rate_hz > 0 and offset >= 0; "
                f"got {half_swath}, {beam_step}, {max_range}, {rate_hz}, {offset}"
            )
        n = beam_count if beam_count is not None else int(math.floor(2 * half_swath / beam_step + 1e-6)) + 1
        self.half_swath, self.beam_step, self.max_range = half_swath, beam_step, max_range
        self.offset, self.rate_hz = offset, rate_hz
        self.options = options or SonarOptions()
        self.angles = half_swath - np.arange(n) * beam_step  # (24a), beam 0 on top
        self.beam_count = n

    @classmethod
    def from_design(cls, design: Design, options: SonarOptions | None = None) -> MultibeamSonar:
        s = design.sonar
        return cls(
            s.half_swath,
            s.beam_step,
            s.range,
            design.vehicle.sonar_offset,
            s.rate_hz,
            design.beam_count,
            options,
        )

    def head(self, state: np.ndarray) -> np.ndarray:
        """Sonar head position p + J(theta) [l_B, 0]."""
        x, z, th = float(state[0]), float(state[1]), float(state[2])
        return np.array([x + self.offset * math.cos(th), z - self.offset * math.sin(th)])

    def directions(self, theta: float) -> np.ndarray:
        """Unit beam directions in the inertial frame, J(theta) [cos beta_i, -sin beta_i]."""
        a = theta + self.angles
        return np.column_stack([np.cos(a), -np.sin(a)])

    def scan(self, world: World, state: np.ndarray, t: float = 0.0) -> Scan:
        """Ray-cast every beam against ``world`` and build the obstacle circles."""
        state = np.asarray(state, float)
        o = self.head(state)
        th = float(state[2])
        d = self.directions(th)
        r = world.fan_cast(o, th + self.half_swath, self.beam_step, self.beam_count, self.max_range)
        valid = r < self.max_range
        ranges = np.where(valid, r, self.max_range)
        pts = np.full((r.size, 2), np.nan)
        pts[valid] = o + r[valid, None] * d[valid]
        runs = obstacle_runs(valid, pts, self.options)
        circles = tuple(covering_circle(pts[a:b], self.options.level_tol) for a, b in runs)
        return Scan(t, state.copy(), ranges, valid, pts, runs, circles)

    def scans(self, world: World, states: np.ndarray, ts: list[float]) -> list[Scan]:
        """:meth:`scan` at each row of ``states`` (m, 3) and time ``ts[i]``, the same scans, with
        the m fans cast in one pass (:meth:`World.fan_casts`)."""
        S = np.asarray(states, float).reshape(-1, 3)
        if S.shape[0] == 0:
            return []
        heads = np.array([self.head(st) for st in S])
        th = S[:, 2]
        r = world.fan_casts(heads, th + self.half_swath, self.beam_step, self.beam_count, self.max_range)
        valid = r < self.max_range
        ranges = np.where(valid, r, self.max_range)
        # the hit points of every fan at once: o + r d where valid (as :meth:`scan`), NaN elsewhere
        pts_all = kernels().hit_points(
            heads[:, 0].copy(), heads[:, 1].copy(), th.copy(), self.angles, r, valid
        )
        o = self.options
        if o.max_circle_radius is not None:  # bisected runs: the numpy path
            out = []
            for i, runs in enumerate(_fan_runs(valid, pts_all, o)):
                pts = pts_all[i]
                circles = tuple(_covering_circle(pts[a0:b0], o.level_tol) for a0, b0 in runs)
                out.append(Scan(float(ts[i]), S[i].copy(), ranges[i], valid[i], pts, runs, circles))
            return out
        split = -1.0 if o.split_distance is None else float(o.split_distance)
        rr, cc = kernels().fan_runs_circles(valid, pts_all, split, float(o.level_tol), 2.0)
        per: list[tuple[list[tuple[int, int]], list[Circle]]] = [([], []) for _ in range(S.shape[0])]
        for (f, a0, b0), (xo, zo, ro) in zip(rr.tolist(), cc.tolist(), strict=True):
            per[f][0].append((a0, b0))
            per[f][1].append(Circle(xo, zo, ro))
        return [
            Scan(float(ts[i]), S[i].copy(), ranges[i], valid[i], pts_all[i], tuple(runs), tuple(circles))
            for i, (runs, circles) in enumerate(per)
        ]


def obstacle_runs(
    valid: np.ndarray, points: np.ndarray, options: SonarOptions = SonarOptions()
) -> tuple[tuple[int, int], ...]:
    """Index ranges [a, a+b) of obstacles: runs of >= 2 contiguous valid beams, then split.

    Single valid beams (b = 1) are ignored, as in the paper.
    """
    v = np.asarray(valid, bool)
    if v.size == 0:
        return ()
    return _fan_runs(v[None, :], np.asarray(points, float)[None, :, :], options)[0]


def _fan_runs(
    valid: np.ndarray, points: np.ndarray, options: SonarOptions
) -> list[tuple[tuple[int, int], ...]]:
    """:func:`obstacle_runs` of m fans at once: ``valid`` (m, n), ``points`` (m, n, 2)."""
    m, n = valid.shape
    out: list[list[tuple[int, int]]] = [[] for _ in range(m)]
    if not valid.any():
        return [()] * m
    pad = np.zeros((m, n + 2), np.int8)
    pad[:, 1:-1] = valid
    edges = np.diff(pad, axis=1)
    fans, starts = np.nonzero(edges == 1)  # row-major: each fan's runs in beam order
    stops = np.nonzero(edges == -1)[1]
    cut = None
    if options.split_distance is not None:
        # the neighbour gaps of every fan once (NaN next to an invalid beam: never a cut)
        step = np.diff(points, axis=1)
        with np.errstate(invalid="ignore"):
            cut = np.hypot(step[..., 0], step[..., 1]) > options.split_distance
    for f, a, b in zip(fans.tolist(), starts.tolist(), stops.tolist(), strict=True):
        pieces = [(a, b)]
        if cut is not None and b - a >= 2:
            cuts = np.flatnonzero(cut[f, a : b - 1]) + 1 + a
            bounds = [a, *cuts.tolist(), b]
            pieces = list(zip(bounds[:-1], bounds[1:], strict=True))
        for a2, b2 in pieces:
            if b2 - a2 >= 2:
                out[f].extend(_bisect(a2, b2, points[f], options))
    return [tuple(r) for r in out]


def _bisect(a: int, b: int, points: np.ndarray, options: SonarOptions) -> list[tuple[int, int]]:
    if options.max_circle_radius is None or b - a < 4:
        return [(a, b)]
    c = covering_circle(points[a:b], options.level_tol)
    if c.radius <= options.max_circle_radius:
        return [(a, b)]
    m = (a + b) // 2
    return _bisect(a, m, points, options) + _bisect(m, b, points, options)


def covering_circle(points: np.ndarray, level_tol: float = 1e-9) -> Circle:
    """The circle of Eqs. (26)-(29) for the hit points p_a .. p_{a+b-1} of one run (rows).

    (26) level end points: centre at the midpoint, depth z_a. (27) otherwise x_o is the x of the
    shallower end point (smaller z); (28) z_o makes p_o equidistant from both end points.
    (29) r_o is the largest distance to any point of the run, so the disc covers all of them.
    """
    p = np.asarray(points, float)
    if not (p.ndim == 2 and p.shape[1] == 2 and p.shape[0] >= 2 and np.all(np.isfinite(p))):
        raise SimulationError(
            f"covering_circle needs >= 2 finite points as an (n, 2) array; got shape {p.shape}"
        )
    return _covering_circle(p, level_tol)


def _covering_circle(p: np.ndarray, level_tol: float) -> Circle:
    """:func:`covering_circle` of a run's points known to be >= 2 finite rows (a scan's runs)."""
    (xa, za), (xe, ze) = p[0], p[-1]
    dz = ze - za
    if abs(dz) <= level_tol:
        xo, zo = 0.5 * (xa + xe), za  # (26)
    else:
        xo = xa if za < ze else xe  # (27)
        # (28) rearranged: z_e^2 - z_a^2 = dz (z_e + z_a) avoids cancellation at depth
        zo = ((xo - xe) ** 2 - (xo - xa) ** 2) / (2.0 * dz) + 0.5 * (ze + za)
    r = float(np.max(np.hypot(p[:, 0] - xo, p[:, 1] - zo)))  # (29)
    return Circle(float(xo), float(zo), r)


def circle_clearance(p: np.ndarray, radius: float, circle: Circle) -> float:
    """dist(B(p, R), B(p_o, r_o)) of Eq. (30), reconstructed as ||p - p_o|| - R - r_o."""
    return math.hypot(float(p[0]) - circle.x, float(p[1]) - circle.z) - radius - circle.radius


@dataclass
class ObstacleMemory:
    """Circles the controller is given: recent scans per :class:`SonarOptions`, pruned."""

    options: SonarOptions = field(default_factory=SonarOptions)
    # per scan: its time and its circles as rows (x, z, r) (the pool is their concatenation)
    _seen: list[tuple[float, np.ndarray]] = field(default_factory=list)
    _latest: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    _last_sample: float = -math.inf

    def reset(self) -> None:
        self._seen.clear()
        self._latest = np.zeros((0, 3))
        self._last_sample = -math.inf

    def add(self, scan: Scan) -> None:
        rows = scan.circle_rows
        self._seen.append((scan.t, rows))
        self._latest = rows

    def circles_for(self, t: float, state: np.ndarray, radius: float) -> tuple[Circle, ...]:
        """The circles for a control sample at time ``t`` (also forgets expired ones)."""
        o = self.options
        if o.memory == "time":
            self._seen = [(ts, c) for ts, c in self._seen if t - ts <= o.memory_time]
            pool = [c for _, c in self._seen]
        else:
            pool = [self._latest] if o.sync == "latest" else [c for _, c in self._seen]
            self._seen = [(ts, c) for ts, c in self._seen if ts > t]
        self._last_sample = t
        arr = np.concatenate(pool) if pool else np.zeros((0, 3))
        return _prune_rows(arr, state, radius, o.max_circles) if arr.shape[0] else ()


def prune_circles(
    pool: list[Circle], state: np.ndarray, radius: float, max_circles: int
) -> tuple[Circle, ...]:
    """Drop duplicates and circles inside another; keep the ``max_circles`` nearest by gap."""
    if not pool:
        return ()
    return _prune_rows(np.array([(c.x, c.z, c.radius) for c in pool]), state, radius, max_circles)


def _prune_rows(arr: np.ndarray, state: np.ndarray, radius: float, max_circles: int) -> tuple[Circle, ...]:
    """:func:`prune_circles` of a pool given as rows (x, z, r), at least one."""
    # the distinct rows, largest first, equal radii by x then z (np.unique's row order, then a
    # stable sort by -r, as this was written: a contained circle meets its container first)
    arr = arr[np.lexsort((arr[:, 1], arr[:, 0], -arr[:, 2]))]
    if arr.shape[0] > 1:
        arr = arr[np.concatenate([[True], np.any(arr[1:] != arr[:-1], axis=1)])]
    # circle i lies in circle j by math.hypot(...) + r_i <= r_j; greedy, largest first: a circle
    # is kept unless it lies in a kept one before it (compiled: geometry.kernels)
    keep = kernels().greedy_containers(arr[:, 0].copy(), arr[:, 1].copy(), arr[:, 2].copy())
    k = arr[keep]
    gap = np.hypot(k[:, 0] - state[0], k[:, 1] - state[1]) - k[:, 2] - radius
    order = np.argsort(gap, kind="stable")[:max_circles]
    return tuple(Circle(float(k[i, 0]), float(k[i, 1]), float(k[i, 2])) for i in order)
