"""An independent re-check of a closed-loop run: the plant integrated again with a different
integrator and step (scipy's DOP853, adaptive, per control interval) from the applied inputs and
the run's heave, and the clearance computed directly from the world's stored geometry (seabed
segments, polygon edges, discs), without ``simulate`` or ``World.clearance``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..design import Design

__all__ = ["IndependentReplay", "replay_plant", "geometric_clearance"]


@dataclass(frozen=True, eq=False)  # holds arrays
class IndependentReplay:
    """The re-integrated states at the run's plant sample times and their clearance - d_min."""

    t: np.ndarray
    states: np.ndarray
    clearance_residual: np.ndarray  # geometric clearance - d_min [m]
    max_state_gap: float  # max |replayed - simulated| over the run (position) [m]

    def agrees(self, margin: float, slack: float = 1e-6) -> bool:
        """A clearance margin of the run matches the re-check's up to the state gap (the
        distance to a set is 1-Lipschitz in the position)."""
        return abs(self.margin_clearance - margin) <= self.max_state_gap + slack

    @property
    def margin_clearance(self) -> float:
        return float(np.min(self.clearance_residual))


def _segment_distances(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    """Smallest distance from point p to the segments [a_j, b_j] (written out, no world helper)."""
    d = b - a
    dd = (d * d).sum(axis=1)
    t = np.where(dd > 0, ((p - a) * d).sum(axis=1) / np.where(dd > 0, dd, 1.0), 0.0)
    t = np.clip(t, 0.0, 1.0)
    c = a + t[:, None] * d
    return float(np.sqrt(((c - p) ** 2).sum(axis=1)).min())


def _crossings(poly: np.ndarray, p: np.ndarray) -> bool:
    """p inside the polygon by the even-odd rule."""
    inside = False
    n = len(poly)
    for i in range(n):
        (x0, z0), (x1, z1) = poly[i], poly[(i + 1) % n]
        if (z0 > p[1]) != (z1 > p[1]) and p[0] < x0 + (p[1] - z0) * (x1 - x0) / (z1 - z0):
            inside = not inside
    return inside


def geometric_clearance(world: Any, p: np.ndarray, radius: float) -> float:
    """Signed distance of the disc B(p, radius) to the world's solid, from its stored geometry."""
    p = np.asarray(p, float)[:2]
    sx, sz = np.asarray(world.seabed_x, float), np.asarray(world.seabed_z, float)
    gap = float(np.interp(p[0], sx, sz)) - p[1]
    below = gap <= 0
    # the seabed point straight above/below is |gap| away, so the nearest one is within |gap| in x
    reach = abs(gap) + 2.0 * float(sx[1] - sx[0])
    near = (sx[1:] >= p[0] - reach) & (sx[:-1] <= p[0] + reach)
    a = np.column_stack([sx[:-1][near], sz[:-1][near]])
    b = np.column_stack([sx[1:][near], sz[1:][near]])
    best = _segment_distances(p, a, b)
    best = -best if below else best
    for poly in world.polygons:
        poly = np.asarray(poly, float)
        dp = _segment_distances(p, poly, np.roll(poly, -1, axis=0))
        best = min(best, -dp if _crossings(poly, p) else dp)
    for cx, cz, r in world.discs:
        best = min(best, math.hypot(p[0] - cx, p[1] - cz) - r)
    return best - radius


def replay_plant(design: Design, trajectory: Any, disturbance: Any, world: Any) -> IndependentReplay:
    """Integrate Eq. (2) again from the run's start with the applied inputs (held per control
    interval) and heave w(t), by DOP853 (rtol 1e-10) on each interval, and recompute the
    clearance of every plant sample from the world's geometry.

    The heave of a control interval is w(t) for t in [t_k, t_k + dt): a sample-and-hold heave
    that jumps at t_k + dt does not leak into the interval (``simulate``'s RK4 evaluates w at
    the end of its last sub-step, which there differs by about h |jump| / 6 per jump)."""
    from scipy.integrate import solve_ivp

    def rhs(t: float, x: np.ndarray, u: float, q: float, t_end: float) -> list[float]:
        # the heave of [t0, t1): a jump at t1 belongs to the next interval
        w = float(disturbance(min(t, t_end - 1e-9)))
        return [u * math.cos(x[2]) + w * math.sin(x[2]), -u * math.sin(x[2]) + w * math.cos(x[2]), q]

    tr = trajectory
    dt = design.mpc.dt
    x = np.asarray(tr.states[0], float)
    t_all = np.asarray(tr.t, float)
    out = [x.copy()]
    for k in range(len(tr.t_ctrl)):
        t0 = float(tr.t_ctrl[k])
        t1 = t0 + dt
        sel = t_all[(t_all > t0 + 1e-12) & (t_all <= t1 + 1e-9)]
        if sel.size == 0:
            break
        u, q = (float(v) for v in tr.inputs[k])
        sol = solve_ivp(
            rhs, (t0, float(sel[-1])), x, method="DOP853", t_eval=sel, rtol=1e-10, atol=1e-10, args=(u, q, t1)
        )
        out.extend(sol.y.T)
        x = sol.y[:, -1]
    states = np.array(out[: len(t_all)])
    R, d_min = design.vehicle.collision_radius, design.mpc.safe_distance
    clear = np.array([geometric_clearance(world, s, R) - d_min for s in states])
    gap = float(np.max(np.hypot(*(states[:, :2] - tr.states[: len(states), :2]).T)))
    return IndependentReplay(t_all[: len(states)], states, clear, gap)
