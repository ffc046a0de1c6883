"""The corridor of every leg, clear of the charted solid: why a certified cross-track bound keeps
d_min, and the leg plan that makes it so.

Let e_bar be the corridor (|e_k| <= e_bar for k >= 1, :func:`.conditions.iss`), R the collision
radius, d_min the safety distance of (12), v_max = sqrt(u_bar^2 + w_bar^2) the plant's speed bound
(:func:`..theory.eq33.speed_bound`), W = (u_bar + w_bar) dt the switching window, s_sw(l) <= 0 the
switching point of the pair (l, l+1) (:func:`.legswitch.plan_switch`; 0 where none), and N the
horizon, R_d the arrival radius. While the vehicle follows leg l (length L_l, frame of Eq. 1)
its samples have |e| <= e_bar, and along-track s <= L_l + s_sw(l) + W (the switching rule,
:mod:`.switchrule`, leaves leg l at the latest at the first sample past s_sw(l) + W, whether or
not it could prove that switch; on the last leg the loop ends the run within R_d + v_max dt past
the waypoint). It entered the leg within |s_sw(l-1)| + W + e_bar of
waypoint l-1 (or, where the loop's waypoint index moved it on, within R_d + v_max dt), so
s >= -back_l from then on: it does not fall back behind that point, since its along-track speed
is at least the positive floor v_l that ``pathfollow.progress`` certifies for the sampled plant
(:mod:`.progress`; this condition depends on it).
Between samples it moves at most v_max dt; its (nominal) predictions reach at most N u_bar dt
further along the leg. So every position it takes lies within h = e_bar + v_max dt of the
**leg segment**

    S_l = leg l's line for s in [-back_l, L_l + s_sw(l) + W + N u_bar dt],

and its disc of radius R keeps d_min (a prediction, within e_bar - r_i of S_l, keeps
d_min + r_i + v_max dt from the solid) when

    dist(S_l, solid) >= rho = e_bar + v_max dt + R + d_min     for every leg l.

No reach is claimed (the condition is inconclusive, :func:`unbounded`) where R_d > |s_sw(l)| (the
loop would switch before the certified window) or a leg is no longer than back_l + |s_sw(l)| (the
rule may skip it, entering the next leg elsewhere).

The solid is the world of ``[world]`` as the simulator holds it (the seabed polyline, level at
its end depths beyond the grid, the wreck polygons, the discs): a chart, which the controller
itself never reads (it sees the sonar). Every distance is exact: the segment ends are the binary
floats the loop follows, rho's terms the larger of each file decimal and its float, the squared
distance of two segments is rational, and the margin sqrt(D^2) - rho is settled in arb.

:func:`lift_legs` plans the legs over what blocks them (floats; only the exact check decides).
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

import numpy as np
import sympy as sp

from ..design import Design
from ..theory.common import ReadingResult
from ..theory.condition import num
from ..theory.monotone import Monotone, Rate
from ..theory.units import MarginUnit
from . import progress
from .condition import STRUCTURAL, ClosedFormCondition
from .conditions import ISS, LEG_SWITCH

__all__ = [
    "Segment",
    "Clearance",
    "leg_points",
    "reach",
    "leg_segments",
    "clearance",
    "lift_legs",
    "evaluate",
    "exact_margins",
    "switch_points",
    "unbounded",
    "CONDITION_ID",
    "MEASURED",
    "TerrainCondition",
    "CONDITION",
]

CONDITION_ID = "pathfollow.terrain_clearance"
#: margins up to this many metres are measured exactly; a larger one is reported as at least it
MEASURED = 100

Pt = tuple[Fraction, Fraction]


@dataclass(frozen=True)
class Segment:
    """S_l of leg l: its ends (exact), and the leg's waypoint pair (floats, for messages)."""

    leg: int
    a: Pt
    b: Pt
    leg_from: tuple[float, float]
    leg_to: tuple[float, float]


@dataclass(frozen=True)
class Clearance:
    """dist(S_l, solid)^2 of each leg (exact) and the margin terms: sqrt(D_l^2) - rho, and
    sqrt(|S_l, c|^2) - r_c - rho for each disc (c, r_c) of the world."""

    #: D_l^2 [m^2] to the seabed and polygons: 0 where S_l meets or lies in them, at most
    #: reach^2 (> (rho + MEASURED)^2; farther solid is not measured)
    squared: tuple[Fraction, ...]
    discs: tuple[tuple[tuple[Fraction, Fraction], ...], ...]  # per leg: (|S_l, c|^2, r_c) of each disc
    rho: sp.Expr  # e_bar + v_max dt + R + d_min [m], exact
    #: the nearest seabed or polygon point of each leg; None where D_l is the cap (at least it)
    where: tuple[tuple[float, float] | None, ...]

    def leg_margins(self, leg: int) -> list[sp.Expr]:
        q = lambda f: sp.Rational(f.numerator, f.denominator)  # noqa: E731
        d = self.squared[leg]
        return [sp.sqrt(q(d)) - self.rho] + [sp.sqrt(q(s2)) - q(rc) - self.rho for s2, rc in self.discs[leg]]

    def margins(self) -> list[sp.Expr]:
        return [m for j in range(len(self.squared)) for m in self.leg_margins(j)]

    def floats(self) -> list[float]:
        """The smallest margin of each leg [m] (floats, for tables)."""
        return [min(float(m) for m in self.leg_margins(j)) for j in range(len(self.squared))]


def _r(v: float) -> Fraction:
    return Fraction(float(v))


def _dec(v: float) -> Fraction:
    """The larger of the decimal the design file holds and the binary float the loop runs on (rho
    grows with each of its terms, so this only ever asks for more clearance)."""
    return max(Fraction(repr(float(v))), Fraction(float(v)))


def _up(v: float) -> Fraction:
    """A rational >= v (v >= 0, within 1e-9 relative): an along-track reach is only ever longer."""
    return Fraction(v * (1 + 1e-9) + 1e-9).limit_denominator(10**6) + Fraction(1, 10**6)


def leg_points(design: Design) -> list[tuple[float, float]]:
    m = design.mission
    return [(float(m.start[0]), float(m.start[1])), *((float(x), float(z)) for x, z in m.waypoints)]


def reach(design: Design, e_bar: float, switch_points: tuple[float | None, ...]) -> list[tuple[float, float]]:
    """(back, forward) along-track reach of S_l beyond each leg's ends [m] (module docstring):
    the loop also moves to leg l once the vehicle passes within R_d of waypoint l - 1 (or R_d
    beyond it), and ends the run so on the last leg, so R_d + v_max dt bounds those entries."""
    lim, dt, n = design.limits, design.mpc.dt, design.mpc.horizon
    w = (lim.surge_max + lim.heave_max) * dt
    by_loop = design.mission.arrival_radius + math.hypot(lim.surge_max, lim.heave_max) * dt
    legs = len(design.mission.waypoints)
    sw = [0.0 if s is None else min(0.0, float(s)) for s in switch_points] + [0.0] * legs
    out = []
    for j in range(legs):
        back = max((abs(sw[j - 1]) if j > 0 else 0.0) + w + e_bar, by_loop if j > 0 else 0.0)
        ahead = max(sw[j] + w, by_loop if j == legs - 1 else -math.inf)
        out.append((back, ahead + n * lim.surge_max * dt))
    return out


def unbounded(design: Design, e_bar: float, switch_points: tuple[float | None, ...]) -> str | None:
    """Why the reach does not bound a leg, or None: the loop's arrival radius reaches past a
    switching point (it would switch before the certified window), or a leg is short enough
    that the rule may skip it (entered at s >= s_sw(l): then it enters the next one elsewhere)."""
    pts = leg_points(design)
    r_d = design.mission.arrival_radius
    # one switching point fewer than legs: the last leg has none (s_sw = 0), and is checked too
    for j, (back, _) in enumerate(reach(design, e_bar, switch_points)):
        s = switch_points[j] if j < len(switch_points) else None
        s_sw = 0.0 if s is None else min(0.0, float(s))
        if r_d > abs(s_sw) and s is not None:
            return (
                f"leg {j}: the arrival radius R_d = {r_d:g} m exceeds |s_sw| = {abs(s_sw):g} m, "
                "so the loop may switch legs before the certified switching window"
            )
        length = math.dist(pts[j], pts[j + 1])
        if not length > back + abs(s_sw):
            return (
                f"leg {j} ({length:.3f} m) is not longer than its entry reach {back:.3f} m plus "
                f"|s_sw| = {abs(s_sw):g} m: the switching rule may skip it"
            )
    return None


def leg_segments(design: Design, e_bar: float, switch_points: tuple[float | None, ...]) -> list[Segment]:
    """S_l of every leg, its ends as exact rationals (the reaches rounded up)."""
    pts = leg_points(design)
    out = []
    for j, ((back, fwd), p0, p1) in enumerate(
        zip(reach(design, e_bar, switch_points), pts, pts[1:], strict=False)
    ):
        a, b = (_r(p0[0]), _r(p0[1])), (_r(p1[0]), _r(p1[1]))  # the floats the loop follows
        length = math.dist(p0, p1)
        t0, t1 = (
            -_up(back / length),
            1 + (_up(fwd / length) if fwd >= 0 else -Fraction(-fwd / length * (1 - 1e-9))),
        )
        d = (b[0] - a[0], b[1] - a[1])
        out.append(
            Segment(j, (a[0] + t0 * d[0], a[1] + t0 * d[1]), (a[0] + t1 * d[0], a[1] + t1 * d[1]), p0, p1)
        )
    return out


def _cross(o: Pt, a: Pt, b: Pt) -> Fraction:
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])


def _point_seg(q: Pt, a: Pt, b: Pt) -> tuple[Fraction, Pt]:
    dx, dz = b[0] - a[0], b[1] - a[1]
    den = dx * dx + dz * dz
    t = ((q[0] - a[0]) * dx + (q[1] - a[1]) * dz) / den if den else Fraction(0)
    t = min(Fraction(1), max(Fraction(0), t))
    p = (a[0] + t * dx, a[1] + t * dz)
    return (q[0] - p[0]) ** 2 + (q[1] - p[1]) ** 2, p


def _intersect(a: Pt, b: Pt, c: Pt, d: Pt) -> bool:
    d1, d2, d3, d4 = _cross(c, d, a), _cross(c, d, b), _cross(a, b, c), _cross(a, b, d)
    if ((d1 > 0 > d2) or (d1 < 0 < d2)) and ((d3 > 0 > d4) or (d3 < 0 < d4)):
        return True

    def on(p: Pt, q: Pt, r: Pt) -> bool:  # r on segment pq, given collinear
        return min(p[0], q[0]) <= r[0] <= max(p[0], q[0]) and min(p[1], q[1]) <= r[1] <= max(p[1], q[1])

    return (
        (d1 == 0 and on(c, d, a))
        or (d2 == 0 and on(c, d, b))
        or (d3 == 0 and on(a, b, c))
        or (d4 == 0 and on(a, b, d))
    )


def _meeting_point(a: Pt, b: Pt, c: Pt, d: Pt) -> Pt:
    """A point of both ab and cd, which meet (:func:`_intersect`): an end that lies on the other
    segment, else the crossing, at t = d1 / (d1 - d2) along ab (d1, d2 of opposite signs)."""
    for q, p, r in ((a, c, d), (b, c, d), (c, a, b), (d, a, b)):
        if _point_seg(q, p, r)[0] == 0:
            return q
    d1, d2 = _cross(c, d, a), _cross(c, d, b)
    t = d1 / (d1 - d2)
    return (a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]))


def _seg_seg(a: Pt, b: Pt, c: Pt, d: Pt) -> tuple[Fraction, Pt]:
    """Squared distance of segments ab and cd (0 where they meet), and the nearest point on cd
    (where they meet: a point of both; it was c, an end of cd, wherever the two met)."""
    if _intersect(a, b, c, d):
        return Fraction(0), _meeting_point(a, b, c, d)
    cands = [_point_seg(a, c, d), _point_seg(b, c, d)]
    for q in (c, d):
        s, _ = _point_seg(q, a, b)
        cands.append((s, q))
    return min(cands, key=lambda t: t[0])


def _inside_polygon(q: Pt, poly: list[Pt]) -> bool:
    inside = False
    for i in range(len(poly)):
        (x1, z1), (x2, z2) = poly[i], poly[i - 1]
        if (z1 > q[1]) != (z2 > q[1]) and q[0] < x1 + (q[1] - z1) * (x2 - x1) / (z2 - z1):
            inside = not inside
    return inside


def clearance(design: Design, segments: list[Segment], e_bar: float, world: Any = None) -> Clearance:
    """dist(S_l, solid)^2 of every leg, exactly, against ``world`` (default: the world of
    ``[world]``, as the simulator builds it)."""
    from ..sim.world import make_world
    from ..theory.common import U_MAX, W_MAX
    from ..theory.eq33 import speed_bound

    lim = design.limits
    rat = lambda f: sp.Rational(f.numerator, f.denominator)  # noqa: E731
    v_dt = speed_bound(False).subs({U_MAX: rat(_dec(lim.surge_max)), W_MAX: rat(_dec(lim.heave_max))})
    rho = rat(_dec(e_bar)) + v_dt * rat(_dec(design.mpc.dt))
    rho += rat(_dec(design.vehicle.collision_radius)) + rat(_dec(design.mpc.safe_distance))
    world = make_world(design) if world is None else world
    sx = [_r(v) for v in world.seabed_x]
    sz = [_r(v) for v in world.seabed_z]
    xs_f = world.seabed_x
    polys = [[(_r(x), _r(z)) for x, z in p] for p in world.polygons]
    # seabed edges beyond reach_q of a segment in x are only bounded, not measured: D^2 is then
    # capped at reach_q^2 (> (rho + MEASURED)^2), a lower bound, so a margin is never overstated
    reach_q = Fraction(math.floor(float(rho)) + 1 + MEASURED)
    reach_f = float(reach_q) + 1.0
    squared: list[Fraction] = []
    discs: list[tuple[tuple[Fraction, Fraction], ...]] = []
    where: list[tuple[float, float] | None] = []
    for seg in segments:
        lo = min(seg.a[0], seg.b[0])
        hi = max(seg.a[0], seg.b[0])
        i0 = max(0, int(np.searchsorted(xs_f, float(lo) - reach_f)) - 1)
        i1 = min(len(sx) - 1, int(np.searchsorted(xs_f, float(hi) + reach_f)) + 1)
        best: tuple[Fraction, Pt | None] = (Fraction(-1), None)
        edges = [((sx[i], sz[i]), (sx[i + 1], sz[i + 1])) for i in range(i0, i1)]
        # beyond the grid the seabed goes on level at its end depths (World.distance interpolates
        # with np.interp, which clamps): those half-lines are edges too, as far as S_l reaches
        far = Fraction(math.ceil(float(abs(lo) + abs(hi) + abs(sx[0]) + abs(sx[-1])))) + reach_q + 1
        if lo - reach_q < sx[0]:
            edges.append(((sx[0] - far, sz[0]), (sx[0], sz[0])))
        if hi + reach_q > sx[-1]:
            edges.append(((sx[-1], sz[-1]), (sx[-1] + far, sz[-1])))
        edges += [(p[i - 1], p[i]) for p in polys for i in range(len(p))]
        for c, d in edges:
            s2, near = _seg_seg(seg.a, seg.b, c, d)
            if best[1] is None or s2 < best[0]:
                best = (s2, near)
        d2 = best[0] if best[1] is not None else reach_q**2
        d2 = min(d2, reach_q**2)
        if d2 > 0 and _in_solid(seg.a, sx, sz, polys):
            d2 = Fraction(0)  # the segment lies in the solid (it meets no boundary)
        discs.append(
            tuple((_point_seg((_r(xc), _r(zc)), seg.a, seg.b)[0], _r(rc)) for xc, zc, rc in world.discs)
        )
        squared.append(d2)
        measured = best[1] is not None and d2 < reach_q**2
        where.append((float(best[1][0]), float(best[1][1])) if measured and best[1] is not None else None)
    return Clearance(tuple(squared), tuple(discs), rho, tuple(where))


def _in_solid(q: Pt, sx: list[Fraction], sz: list[Fraction], polys: list[list[Pt]]) -> bool:
    """q in the solid: below the seabed (level beyond the grid, as np.interp holds it) or in a
    polygon."""
    if q[0] <= sx[0]:
        bed = sz[0]
    elif q[0] >= sx[-1]:
        bed = sz[-1]
    else:
        i = min(len(sx) - 2, max(0, bisect.bisect_right(sx, q[0]) - 1))
        bed = sz[i] + (sz[i + 1] - sz[i]) * (q[0] - sx[i]) / (sx[i + 1] - sx[i])
    return q[1] >= bed or any(_inside_polygon(q, p) for p in polys)  # z down: below the seabed


def lift_legs(
    design: Design,
    rho: float,
    ramp_deg: float,
    min_leg: float,
    reaches: tuple[float, float],
    pad: float = 1.0,
) -> list[tuple[float, float]] | None:
    """Waypoints over what blocks each leg (floats; the exact check decides): where the leg comes
    within rho + pad of the solid (seabed vertices, polygon points), it is lifted by the least H
    that clears it: a ramp at ``ramp_deg`` to the leg, a stretch parallel to it at H, a ramp
    back. ``reaches`` (ahead, behind) [m]: how far S_l of the leg before the lift reaches past
    its end, and S_l of the leg after it before its start; each ramp starts that much earlier
    (ends that much later) and meets the same stretch, so it is shallower than ``ramp_deg`` and
    lifts at least as much everywhere, while the neighbouring legs' reaches end where no lift is
    needed. Every original waypoint is kept. None when a ramp would start within ``min_leg`` of
    its leg's start or the stretch end within ``min_leg`` of its end (a ramp back that would end
    within ``min_leg`` of the waypoint ends at it: shallower again)."""
    from ..sim.world import make_world

    world = make_world(design)
    x, bed = np.asarray(world.seabed_x), np.asarray(world.seabed_z)
    ceil = _ceiling(x, bed, world.polygons, rho + pad, float(x[1] - x[0]))
    a = math.radians(ramp_deg)
    pts = leg_points(design)
    out: list[tuple[float, float]] = []
    for (x0, z0), (x1, z1) in zip(pts, pts[1:], strict=False):
        sel = (x >= x0) & (x <= x1)
        slope = (z1 - z0) / (x1 - x0)  # dz/dx = -tan(theta_l)
        need = z0 + slope * (x[sel] - x0) - ceil[sel]  # the lift each x needs [m]
        blocked = need > 0
        if blocked.any():
            th = -math.atan(slope)
            up, down = math.tan(th + a) - math.tan(th), math.tan(th) - math.tan(th - a)  # lift per x
            xs, h = x[sel][blocked], need[blocked]
            lift = float(h.max())
            xa, xb = float(np.min(xs - h / up)), float(np.max(xs + h / down))
            short = min_leg - ((xb - lift / down) - (xa + lift / up))
            if short > 0:
                xa, xb = xa - 0.5 * short, xb + 0.5 * short
            xp, xq = xa + lift / up, xb - lift / down
            xa, xb_end = xa - reaches[0], xb + reaches[1]
            if not (x0 + min_leg <= xa and xq + min_leg <= x1 and xb <= x1):
                return None
            pts_new = [(xa, 0.0), (xp, lift), (xq, lift)]
            if xb_end <= x1 - min_leg:
                pts_new.append((xb_end, 0.0))
            # else the descent ends at the waypoint: shallower than the ramp, so it lifts more
            out += [(v, z0 + slope * (v - x0) - dz) for v, dz in pts_new]
        out.append((x1, z1))
    return out


def _ceiling(x: np.ndarray, bed: np.ndarray, polygons: Any, rho: float, dx: float) -> np.ndarray:
    """The deepest z at each grid x whose point keeps rho from every seabed vertex and every
    polygon point (edges sampled at 0.5 m)."""
    c = np.full_like(bed, np.inf)
    k = int(math.ceil(rho / dx))
    for off in range(-k, k + 1):
        h = off * dx
        if abs(h) > rho:
            continue
        sh = np.roll(bed, off)
        if off > 0:
            sh[:off] = np.inf
        elif off < 0:
            sh[off:] = np.inf
        c = np.minimum(c, sh - math.sqrt(rho * rho - h * h))
    for p in polygons:
        pts = np.vstack(
            [
                np.linspace(p[i - 1], p[i], max(2, int(np.hypot(*(p[i] - p[i - 1])) / 0.5)))
                for i in range(len(p))
            ]
        )
        for px, pz in pts:
            h = np.abs(x - px)
            m = h <= rho
            c[m] = np.minimum(c[m], pz - np.sqrt(rho * rho - h[m] ** 2))
    return c


def switch_points(design: Design, reading: str) -> tuple[float | None, ...] | None:
    """s_sw of every consecutive pair as :mod:`.conditions` plans them (None: no plan, the
    controller switches at s >= 0); None when the design has no terminal ingredients or corridor."""
    from .conditions import _switch, corridor, terminal

    t = terminal(design)
    if t.ingredients is None or not math.isfinite(corridor(design, t.ingredients)):
        return None
    pairs, _ = _switch(design, reading)
    if len(pairs) != len(design.mission.waypoints) - 1:
        return None  # a tightened corridor is empty: the leg switch says so
    return tuple(p.get("switch_point") for p in pairs)


_SEEN: dict[str, tuple[float, Clearance | None, tuple[float | None, ...] | None]] = {}


def _clearance_of(
    design: Design, reading: str
) -> tuple[float, Clearance | None, tuple[float | None, ...] | None]:
    from .conditions import corridor, terminal

    key = repr(design.raw_toml) + reading
    if key not in _SEEN:
        if len(_SEEN) > 64:
            _SEEN.clear()
        sw = switch_points(design, reading)
        e_bar = corridor(design, terminal(design).ingredients)
        cl = None if sw is None else clearance(design, leg_segments(design, e_bar, sw), e_bar)
        _SEEN[key] = (e_bar, cl, sw)
    return _SEEN[key]


def _sign(term: sp.Expr) -> int | None:
    """The proved sign of an exact margin term (0 only where it is exactly 0), as the re-check
    kernel settles it."""
    from ..kernel.margins import Term, term_sign

    return term_sign(Term(term))


def evaluate(design: Design, reading: str) -> Any:
    """pathfollow.terrain_clearance: dist(S_l, solid) >= rho on every leg (module docstring)."""
    from ..settings import FAILS, HOLDS, INCONCLUSIVE
    from ..theory.common import ReadingResult, check_reading

    check_reading(reading)
    e_bar, cl, sw = _clearance_of(design, reading)
    values: dict[str, Any] = {
        "world": design.world.name,
        "corridor": e_bar,
        "margin_units": "m of clearance beyond rho",
    }
    if cl is None or sw is None:
        values["blocking"] = "no corridor, terminal set or leg switch to bound the positions by"
        return ReadingResult(INCONCLUSIVE, values, None, {"kind": "closed_form"})
    why = unbounded(design, e_bar, sw)
    if why is not None:
        values["blocking"] = why
        return ReadingResult(INCONCLUSIVE, values, None, {"kind": "closed_form"})
    pts = leg_points(design)
    legs = []
    signs = []
    for j, (m, (back, fwd)) in enumerate(zip(cl.floats(), reach(design, e_bar, sw), strict=True)):
        sg = [_sign(t) for t in cl.leg_margins(j)]
        signs += sg
        legs.append(
            {
                "leg": j,
                "from": list(pts[j]),
                "to": list(pts[j + 1]),
                "margin": m,
                "nearest_solid": cl.where[j],
                "margin_is_lower_bound": cl.where[j] is None,
                "reach_back": back,
                "reach_ahead": fwd,
                "status": "clear"
                if all(x is not None and x >= 0 for x in sg)
                else "blocked"
                if -1 in sg
                else "undecided",
            }
        )
    values.update({"rho": float(cl.rho), "legs": legs})
    margin = min(cl.floats())
    verdict = (
        FAILS if -1 in signs else HOLDS if all(x is not None and x >= 0 for x in signs) else INCONCLUSIVE
    )
    ev = {
        "kind": "closed_form",
        "inequality": "dist(S_l, solid) >= e_bar + v_max dt + R + d_min, every leg",
        "lhs": margin + float(cl.rho),
        "rhs": float(cl.rho),
    }
    return ReadingResult(verdict, values, margin if verdict != INCONCLUSIVE else None, ev, {"rho": cl.rho})


def exact_margins(design: Design, reading: str) -> list[Any] | None:
    """Every leg's terms sqrt(D_l^2) - rho (and each disc's), each >= 0 to hold (clearance
    exactly d_min keeps d_min): the kernel settles them in arb, and a 0 only where it is exact."""
    from ..theory.exact_terms import Margin

    e_bar, cl, sw = _clearance_of(design, reading)
    if cl is None or sw is None or unbounded(design, e_bar, sw) is not None:
        return None
    return [
        Margin(m, label=f"leg {j}: dist(S_l, solid) - rho")
        for j in range(len(cl.squared))
        for m in cl.leg_margins(j)
    ]


@dataclass(frozen=True)
class TerrainCondition(ClosedFormCondition):
    """pathfollow.terrain_clearance: every leg's reach clear of the charted solid
    (:func:`evaluate`); repair lifts the legs."""

    def summary(self, result: ReadingResult) -> str:
        v: dict[str, Any] = result.values
        if v.get("blocking"):
            return f"{result.verdict}: {v['blocking']}"
        bad = [leg["leg"] for leg in v.get("legs", []) if leg["status"] != "clear"]
        where = f"; legs {bad} not clear" if bad else ""
        return f"{result.verdict}: rho = {num(v.get('rho'))} m, margin {num(result.margin)} m{where}"


def _reach_rates(design: Design, w: sp.Symbol) -> tuple[Rate, ...]:
    from ..theory.common import U_MAX, W_MAX
    from ..theory.eq33 import speed_bound
    from .conditions import window_rate

    u = sp.Rational(_dec(design.limits.surge_max))
    return (window_rate(design, w), Rate("v_max", speed_bound(False).subs({U_MAX: u, W_MAX: w})))


#: over a box of w_bar (:mod:`..theory.monotone`), with the switching points held at the box's
#: upper end
MONOTONE = Monotone(
    "limits.heave_max",
    "with the switching points s_sw held at those of the box's upper end and e_bar the file's, "
    "S_l's ends move out as W and v_max grow (back_l = max(|s_sw(l-1)| + W + e_bar, R_d + v_max dt), "
    "ahead = s_sw(l) + W + N u_bar dt; the float reach and its rounding up are monotone), so S_l at "
    "the smaller w_bar lies in S_l at the larger, no nearer the solid; rho = e_bar + v_max dt + R + "
    "d_min only grows; so dist(S_l, solid) - rho at the larger w_bar bounds it at the smaller from "
    "below; of the reach's tests, R_d > |s_sw| is free of w_bar and L_l > back_l + |s_sw| can only "
    "be lost as back_l grows",
    _reach_rates,
    applies=lambda design: _file_corridor(design),
    fixed="the switching points s_sw of every pair, as chosen at the box's upper end",
)


def _file_corridor(design: Design) -> str | None:
    from .conditions import file_corridor

    return file_corridor(design)


CONDITION = TerrainCondition(
    CONDITION_ID,
    "Every leg's corridor clear of the charted solid",
    "path following (analogue of the keep-out (12), on the chart of [world])",
    "dist(S_l, solid) >= e_bar + v_max dt + R + d_min for every leg l, S_l the leg's line over "
    "every along-track position its samples and predictions take (from its point of entry on: "
    "the along-track floor of pathfollow.progress keeps it from falling back)",
    depends_on=(ISS.id, LEG_SWITCH.id, progress.CONDITION.id),
    readings=STRUCTURAL,
    monotone=(MONOTONE,),
    margin_unit=MarginUnit("m", "least clearance of a leg's reach beyond rho = e_bar + v_max dt + R + d_min"),
    decide=evaluate,
    margins=exact_margins,
)
