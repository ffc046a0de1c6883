"""The DVA (dynamic virtual AUV) guidance baseline of Sec. IV, Eqs. (37)-(41): a **reconstruction**.

The paper defines the symbols of (38)-(40) only by reference to its [9], which is not at hand;
this module follows a reconstruction (after the "dynamic virtual ship" line of work), chosen
because it reproduces the printed "+ pi/2" and the pass-over behaviour. Its tuning is the
``[dva]`` section of the design (the paper gives none: "tuned to the best we can").

==================  ==================================================================  =====================
paper               meaning (reconstructed where marked)                                code
==================  ==================================================================  =====================
theta_d (37)        waypoint mode, line of sight to the waypoint                        :meth:`DVA.track_law`
theta_d (38)        avoidance mode: gamma + pi/2 - arctan(e / (l_s R0))                 :meth:`DVA.avoid_law`
R0 [recon]          avoidance radius = obstacle circle radius + margin                  ``r + dva.margin``
e [recon]           radial error ||p - c|| - R0 (> 0 outside)                           ``e``
l_s [recon]         look-ahead ratio (look-ahead distance l_s R0)                       ``dva.lookahead``
gamma (38) [recon]  bearing to the circle centre, pitch convention:                     ``bearing``
                    atan2(-(z_c - z), x_c - x)  (not the disturbance bound gamma)
delta(t) (39)       1/2 + 1/2 sin(pi (t - t_c)/t_s - pi/2)                              :func:`blend`
theta_d (40)        (1 - delta) theta_d1 + delta theta_d2 on [t_c, t_c + t_s)           :meth:`DVA.__call__`
t_s                 blend duration                                                      ``dva.blend_time``
q (41)              q = -k (theta - theta_d), saturated at q_bar. The paper prints      ``dva.gain``
                    q = k1 (theta - theta_d) with k1 > 0, which diverges (a sign slip)
==================  ==================================================================  =====================

Mode switching (the trigger is not given by the paper; this rule is a reconstruction):
*track -> avoid* when an obstacle circle whose disc gap is within ``dva.trigger_distance``
comes within R0 of the line of sight from the vehicle to the waypoint; the circle avoided is
the blocking one nearest to the vehicle. *avoid -> track* when no circle blocks the line of
sight and the avoided circle's centre is behind the vehicle (x_c < x). Every switch starts a
blend (39)-(40) from the old law to the new one, both evaluated on the current state. theta_d
is clipped to |theta_d| <= theta_bar. Surge is held at u_bar (the paper's 20 m/s cruise).
"""

from __future__ import annotations

import math
import time

import numpy as np

from ..errors import DesignError
from .base import Circle, ControlOutput, Observation

__all__ = ["DVA", "blend"]


def blend(t: float, t_c: float, t_s: float) -> float:
    """delta(t) of Eq. (39), held at 0 before t_c and at 1 after t_c + t_s."""
    if t <= t_c:
        return 0.0
    if t >= t_c + t_s:
        return 1.0
    return 0.5 + 0.5 * math.sin(math.pi * (t - t_c) / t_s - 0.5 * math.pi)


def _wrap(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


class DVA:
    """DVA guidance with a saturated proportional pitch-rate loop; a :class:`Controller`."""

    def __init__(self, design) -> None:  # noqa: ANN001 - Design, imported lazily by callers
        d = design.dva
        if not (d.gain > 0 and d.lookahead > 0 and d.blend_time > 0):
            raise DesignError(f"[dva] gain, lookahead and blend_time must be > 0; got {d}")
        self.design = design
        self.gain, self.lookahead, self.margin = d.gain, d.lookahead, d.margin
        self.blend_time, self.trigger = d.blend_time, d.trigger_distance
        self.q_bar, self.theta_bar = design.limits.pitch_rate_max, design.limits.pitch_max
        self.u_cruise = design.limits.surge_max
        self.radius = design.vehicle.collision_radius
        self.reset()

    def reset(self) -> None:
        self.mode = "track"
        self.prev_mode = "track"
        self.t_c = -math.inf
        self.circle: Circle | None = None  # the circle being avoided (kept for the blend back)

    # ------------------------------------------------------------------ laws
    @staticmethod
    def track_law(state: np.ndarray, target: tuple[float, float, float]) -> float:
        """Eq. (37): theta_d = -arctan((z_l - z)/(x_l - x)); atan2 keeps it defined past x_l."""
        return -math.atan2(target[1] - state[1], target[0] - state[0])

    def avoid_law(self, state: np.ndarray, circle: Circle) -> float:
        """Eq. (38): theta_d = gamma + pi/2 - arctan(e / (l_s R0)), passing over the obstacle."""
        r0 = circle.radius + self.margin
        dx, dz = circle.x - state[0], circle.z - state[1]
        bearing = math.atan2(-dz, dx)
        e = math.hypot(dx, dz) - r0
        return _wrap(bearing + 0.5 * math.pi - math.atan(e / (self.lookahead * r0)))

    def _law(self, mode: str, state: np.ndarray, target: tuple[float, float, float]) -> float:
        if mode == "avoid" and self.circle is not None:
            return self.avoid_law(state, self.circle)
        return self.track_law(state, target)

    def blocking(
        self, state: np.ndarray, target: tuple[float, float, float], circles: tuple[Circle, ...]
    ) -> Circle | None:
        """The nearest circle within trigger distance that comes within R0 of the line of sight."""
        p = np.asarray(state[:2], float)
        g = np.array(target[:2], float)
        e = g - p
        ee = float(e @ e)
        best, best_gap = None, math.inf
        for c in circles:
            cpos = np.array([c.x, c.z])
            gap = float(np.hypot(*(cpos - p))) - c.radius - self.radius
            if gap > self.trigger:
                continue
            s = 0.0 if ee == 0 else min(1.0, max(0.0, float((cpos - p) @ e) / ee))
            if float(np.hypot(*(cpos - p - s * e))) < c.radius + self.margin and gap < best_gap:
                best, best_gap = c, gap
        return best

    # ------------------------------------------------------------------ controller
    def __call__(self, obs: Observation) -> ControlOutput:
        t0 = time.perf_counter()
        x = np.asarray(obs.state, float)
        events: list[str] = []
        block = self.blocking(x, obs.target, obs.circles)
        if self.mode == "track" and block is not None:
            self._switch("avoid", obs.t)
            events.append(f"dva: avoid circle ({block.x:.1f}, {block.z:.1f}, r={block.radius:.1f})")
        elif self.mode == "avoid" and block is None and (self.circle is None or self.circle.x < x[0]):
            self._switch("track", obs.t)
            events.append("dva: track")
        if self.mode == "avoid" and block is not None:
            self.circle = block
        th_new = self._law(self.mode, x, obs.target)
        dlt = blend(obs.t, self.t_c, self.blend_time)
        if dlt < 1.0:
            th_old = self._law(self.prev_mode, x, obs.target)
            th_d = (1.0 - dlt) * th_old + dlt * th_new  # (40)
        else:
            th_d = th_new
        th_d = min(self.theta_bar, max(-self.theta_bar, th_d))
        q = min(self.q_bar, max(-self.q_bar, -self.gain * (x[2] - th_d)))  # (41), sign corrected
        u = np.array([self.u_cruise, q])
        return ControlOutput(u=u, status="ok", solve_time_s=time.perf_counter() - t0, events=tuple(events))

    def _switch(self, mode: str, t: float) -> None:
        self.prev_mode, self.mode, self.t_c = self.mode, mode, t
