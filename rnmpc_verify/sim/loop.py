"""The closed loop: continuous plant, sampled controller, multibeam sonar, exact clearance.

Let dt denote ``mpc.dt``, h = dt / ``substeps`` the plant step, R the collision radius, d_min
``mpc.safe_distance`` and R_d ``mission.arrival_radius``.

=======================  ==========================================================  =====================
paper                     meaning                                                     code
=======================  ==========================================================  =====================
x_dot = J + K (2)         plant: continuous kinematics with heave w(t), RK4 step h    :func:`.plant.rk4_step`
u_k = K_MPC(x_k) (11)     controller output, held for dt (zero-order hold)            ``Trajectory.inputs``
R_d (Sec. II-A)           waypoint switch radius, checked on every plant chord        ``Trajectory.waypoint``
dist(B(p,R), O) (30)      true clearance of the collision disc to the solid           ``Trajectory.clearance``
d_min (31)                safety distance                                             ``Metrics.d_min``
=======================  ==========================================================  =====================

Timing. The controller runs at t_k = k dt on the state x(t_k); the sonar scans at its own rate
(5 Hz in the preset: 5 scans per control interval), each scan at the first plant step at or
after its due time; the controller gets the obstacle circles of :class:`ObstacleMemory`. An interval's
plant states depend on its input and w(t) alone, so its scans, clearances and altimeters are computed
together once its substeps are integrated (the same numbers as step by step: the scans reach the
controller only at its next sample).

Waypoints. The active waypoint switches when the straight chord of a plant step passes within
R_d of it (a continuous check: the paper does not say when R_d is tested). The vehicle cannot turn back
(u >= 0, |theta| < 90 deg), so a waypoint is also given up - recorded as *missed* - once the
vehicle is more than R_d past it along its leg. The run ends when the last waypoint is reached
or missed, on collision (clearance < 0, unless ``stop_on_collision=False``), on leaving the
workspace, or at ``t_max``.

Failures. A controller that raises, returns a non-finite input or a wrongly shaped one is a
recorded event, never a crash: the input becomes the shifted previous plan, or, when none is
left, the safe command of ``control/safe.py`` (pitch up at q_bar until theta_bar with the
slowest surge that climbs against the worst heave).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from ..control.base import Controller, ControlOutput, Observation
from ..control.safe import safe_command  # the one rule, shared with the RNMPC's fallback
from ..errors import CompileTimeout, SimulationError
from .disturbance import Disturbance, StateFeedbackHeave, make_disturbance
from .geometry import kernels
from .plant import INPUT_TOL, chord_distances, heave_values, input_violation, rk4_steps
from .sonar import MultibeamSonar, ObstacleMemory, SonarOptions
from .trajectory import Event, Trajectory
from .world import World, make_world

if TYPE_CHECKING:
    from ..design import Design

__all__ = ["SimOptions", "simulate", "MAX_STEPS"]

#: most control steps of one closed loop (t_max / dt).
MAX_STEPS = 100_000


@dataclass(frozen=True)
class SimOptions:
    """Closed-loop settings (documented defaults)."""

    substeps: int = 20  # plant RK4 steps per control interval
    t_max: float | None = None  # default: 2 x path length / surge_max + 60 s
    stop_on_collision: bool = True
    altimeter_range: float = 1000.0  # [m]
    sonar: SonarOptions = field(default_factory=SonarOptions)

    def __post_init__(self) -> None:
        if not (isinstance(self.substeps, int) and self.substeps >= 1):
            raise SimulationError(f"SimOptions.substeps must be an integer >= 1; got {self.substeps}")
        if self.t_max is not None and not (self.t_max > 0):
            raise SimulationError(f"SimOptions.t_max must be > 0; got {self.t_max}")
        if not (self.altimeter_range > 0):
            raise SimulationError(f"SimOptions.altimeter_range must be > 0; got {self.altimeter_range}")


class _Run:
    """The state of one closed-loop run and the logs it fills (arrays are built at the end)."""

    def __init__(
        self,
        design: Design,
        controller: Controller,
        world: World,
        dist: Disturbance | StateFeedbackHeave,
        opt: SimOptions,
    ) -> None:
        self.design, self.controller, self.world, self.dist, self.opt = design, controller, world, dist, opt
        self.sonar = MultibeamSonar.from_design(design, opt.sonar)
        self.memory = ObstacleMemory(opt.sonar)
        mis, lim = design.mission, design.limits
        self.R, self.Rd = design.vehicle.collision_radius, mis.arrival_radius
        self.wps = np.array(mis.waypoints, float)
        self.legs_from = np.vstack([np.array(mis.start[:2]), self.wps[:-1]])
        self.theta_ref = mis.reference_pitches()
        path_len = float(np.sum(np.hypot(*(self.wps - self.legs_from).T)))
        self.t_max = opt.t_max if opt.t_max is not None else 2.0 * path_len / lim.surge_max + 60.0
        steps = self.t_max / design.mpc.dt
        if not (steps <= MAX_STEPS):  # a dt of 1e-300 is a valid design, not a runnable loop
            raise SimulationError(
                f"[mpc].dt = {design.mpc.dt!r} makes {steps:.3g} control steps within t_max = "
                f"{self.t_max:.6g} s, more than the {MAX_STEPS} a closed loop runs"
            )
        self.h = design.mpc.dt / opt.substeps
        self.scan_period = 1.0 / design.sonar.rate_hz
        self.x_list: tuple[float, float, float] = tuple(float(v) for v in mis.start)  # type: ignore[assignment]
        # the waypoints and legs as plain floats for the per-step check; |leg| as np.hypot gave it
        self.wp_list = [(float(a), float(b)) for a, b in self.wps]
        self.legs = [(float(a), float(b)) for a, b in self.wps - self.legs_from]
        self.leg_len = [float(np.hypot(*leg)) for leg in self.wps - self.legs_from]
        # a state-feedback heave is decided per control interval (plant()); until then w = 0
        self.feedback = dist if isinstance(dist, StateFeedbackHeave) else None
        self.held: list[float] = []  # the feedback's w_k, in order
        self.w: Callable[[float], float] = (
            dist._scalar
            if isinstance(dist, Disturbance)
            else (lambda t: 0.0)
            if isinstance(dist, StateFeedbackHeave)
            else dist  # a plain callable w(t)
        )
        self.wp = 0
        self.reach_t = np.full(len(self.wps), np.nan)
        self.events: list[Event] = []
        x = self.x
        self.ts, self.xs, self.ws = [0.0], [self.x_list], [float(self.w(0.0))]
        self.cl, self.wpi = [world.clearance(x, self.R)], [0]
        a0 = world.altimeter(x, opt.altimeter_range)
        self.alt = [np.nan if a0 is None else a0]
        self.ctrl: dict[str, list] = {
            k: []
            for k in ("t", "x", "u", "status", "solve", "plan", "plan_u", "stage", "solves", "solver_time")
        }
        self.circ: list[tuple[float, float, float, float]] = []
        self.memory.add(self.sonar.scan(world, x, 0.0))
        self.next_scan = self.scan_period
        self.last_plan: np.ndarray | None = None
        self.plan_age = 0
        self.end_reason = "t_max"
        self.t = 0.0

    def control(self, k: int) -> np.ndarray:
        """One controller sample at t_k: its input, or the fallback when it fails; logged."""
        design, x, t = self.design, self.x, self.t
        circles = self.memory.circles_for(t, x, self.R)
        wp = self.wp
        obs = Observation(
            t=t,
            state=x.copy(),
            waypoint_index=wp,
            target=(float(self.wps[wp, 0]), float(self.wps[wp, 1]), float(self.theta_ref[wp])),
            circles=circles,
            altitude=None if not np.isfinite(self.alt[-1]) else float(self.alt[-1]),
        )
        t0 = time.perf_counter()
        out: ControlOutput | None
        try:
            out = self.controller(obs)
            err = None
        except CompileTimeout:  # stops the run: taken as one failed call, every step compiled again
            raise
        except Exception as exc:  # noqa: BLE001 - a controller failure is an event, not a crash
            out, err = None, f"{type(exc).__name__}: {exc}"
        elapsed = time.perf_counter() - t0
        u = None
        if out is not None:
            u = np.asarray(out.u, float).reshape(-1)
            if u.shape != (2,) or not np.all(np.isfinite(u)):
                err = f"controller returned an invalid input {out.u!r}"
                u = None
        if u is None:
            self.plan_age += 1
            if self.last_plan is not None and self.plan_age < self.last_plan.shape[0]:
                u, status = self.last_plan[self.plan_age].copy(), "shifted_plan"
            else:
                u, status = safe_command(design, float(x[2])), "safe_stop"
            self.events.append(Event(t, "controller_failure", f"{err}; fallback {status}"))
            solve_t, plan, pu, stage = elapsed, None, None, status
        else:
            assert out is not None  # u is only set from out
            status = out.status
            solve_t = out.solve_time_s if out.solve_time_s > 0 else elapsed
            plan, pu, stage = out.plan, out.plan_inputs, out.stage
            if pu is not None and np.all(np.isfinite(pu)):
                self.last_plan, self.plan_age = np.asarray(pu, float), 0
            else:
                self.plan_age += 1
            for e in out.events:
                self.events.append(Event(t, "controller", e))
            if status != "ok":
                self.events.append(Event(t, "controller_status", status))
        viol = input_violation(design, u)
        if viol > INPUT_TOL:
            self.events.append(Event(t, "input_violation", f"u = {u.tolist()} exceeds U by {viol:.3g}"))
        c = self.ctrl
        c["t"].append(t)
        c["x"].append(x.copy())
        c["u"].append(u.copy())
        c["status"].append(status)
        c["solve"].append(solve_t)
        c["stage"].append(stage)
        c["solves"].append(0 if out is None else out.solves)
        c["solver_time"].append(0.0 if out is None else out.solver_time_s)
        c["plan"].append(None if plan is None else np.asarray(plan, float))
        c["plan_u"].append(None if pu is None else np.asarray(pu, float))
        self.circ.extend((k, ci.x, ci.z, ci.radius) for ci in circles)
        return u

    def _waypoints(self, x_new: tuple[float, float, float], t_next: float) -> None:
        """Advance the active waypoint over the chord x -> x_new (reached or missed)."""
        wps, (x0, z0) = self.wp_list, self.x_list[:2]
        while self.wp < len(wps):
            wp = self.wp
            wx, wz = wps[wp]
            dmin_c, s = chord_distances(x0, z0, x_new[0], x_new[1], wx, wz)
            lx, lz = self.legs[wp]
            progress = ((x_new[0] - wx) * lx + (x_new[1] - wz) * lz) / self.leg_len[wp]
            if dmin_c <= self.Rd:
                self.reach_t[wp] = self.t + s * self.h
                self.events.append(
                    Event(float(self.reach_t[wp]), "waypoint_reached", f"{wp} at {dmin_c:.3f} m")
                )
            elif progress > self.Rd:
                self.events.append(Event(t_next, "waypoint_missed", f"{wp}"))
            else:
                break
            self.wp += 1

    def _quiet_steps(self, arr: np.ndarray) -> int:
        """How many of the interval's first plant steps (states ``arr``) certainly neither reach
        nor miss the active waypoint (:func:`._kernels.first_waypoint_step`): their checks are
        skipped, the rest run as :meth:`_waypoints`."""
        if self.wp >= len(self.wp_list):
            return 0
        wx, wz = self.wp_list[self.wp]
        lx, lz = self.legs[self.wp]
        x0, z0 = self.x_list[:2]
        return int(
            kernels().first_waypoint_step(
                x0, z0, arr[:, 0].copy(), arr[:, 1].copy(), wx, wz, lx, lz, self.leg_len[self.wp], self.Rd
            )
        )

    def _feedback(self, k: int, u: np.ndarray) -> Disturbance:
        """The state-feedback heave's w_k for [t_k, t_k + dt), decided from x_k, u_k and the
        cross-track error to the leg the controller follows (its ``leg`` where it has one, else
        the loop's active leg), as the interval's held profile."""
        fb = self.feedback
        assert fb is not None  # only called with a feedback heave
        leg = getattr(self.controller, "leg", None)
        leg = (
            leg
            if isinstance(leg, int) and 0 <= leg < len(self.wp_list)
            else min(self.wp, len(self.wp_list) - 1)
        )
        th = float(self.theta_ref[leg])
        wx, wz = self.wp_list[leg]
        e = math.sin(th) * (self.x_list[0] - wx) + math.cos(th) * (self.x_list[1] - wz)
        v = fb.value(u, e)
        self.held.append(v)
        if k == 0:
            self.ws[0] = v  # w(0) is the first interval's
        held = Disturbance("sequence", abs(v), dt=self.design.mpc.dt, values=(v,), bound=fb.bound)
        self.w = held._scalar
        return held

    def plant(self, k: int, u: np.ndarray) -> bool:
        """The plant over [t_k, t_k + dt): RK4 substeps, waypoints, scans, clearance; True: the run ends."""
        opt, world, n_wp = self.opt, self.world, len(self.wp_list)
        (x_lo, x_hi), (z_lo, z_hi) = self.design.mission.workspace
        # the interval's states depend on u and w(t) alone, so the clearances, the altimeters and
        # the sonar's scans run once over all of them (the same numbers, vectorised): the scans of
        # an interval reach the controller only at its next sample
        n = opt.substeps
        t_next = [(k * n + j + 1) * self.h for j in range(n)]
        dist: Any = self._feedback(k, u) if self.feedback is not None else self.dist
        xs = rk4_steps(self.x_list, u, dist, [self.t, *t_next[:-1]], self.h)
        arr = np.array(xs)
        cls = world.clearances(arr, self.R).tolist()
        alts = world.altimeters(arr, opt.altimeter_range).tolist()
        scan_at, due = [], self.next_scan
        for j in range(n):
            if t_next[j] + 1e-9 >= due:
                scan_at.append(j)
                due += self.scan_period
        scans = iter(self.sonar.scans(world, arr[scan_at], [t_next[j] for j in scan_at]))
        # the logged heave, compiled where the profile is a continuous Disturbance (same values)
        wlog = heave_values(getattr(self.w, "__self__", None), t_next)
        # the steps before the first that may reach or miss the active waypoint need no check
        quiet = self._quiet_steps(arr)
        for j in range(n):
            t, x = t_next[j], xs[j]
            if j >= quiet:
                self._waypoints(x, t)
            self.x_list, self.t = x, t
            if t + 1e-9 >= self.next_scan:
                self.memory.add(next(scans))
                self.next_scan += self.scan_period
            c_now = cls[j]
            self.ts.append(t)
            self.xs.append(x)
            self.ws.append(wlog[j] if wlog is not None else float(self.w(t)))
            self.cl.append(c_now)
            self.alt.append(alts[j])
            self.wpi.append(min(self.wp, n_wp - 1))
            if self.wp >= n_wp:
                self.end_reason = "completed" if np.all(np.isfinite(self.reach_t)) else "last_waypoint_missed"
                return True
            if c_now < 0 and opt.stop_on_collision:
                self.events.append(Event(t, "collision", f"clearance {c_now:.3f} m"))
                self.end_reason = "collision"
                return True
            if not (x_lo <= x[0] <= x_hi and z_lo <= x[1] <= z_hi):
                self.events.append(Event(t, "left_workspace", f"at {list(x[:2])}"))
                self.end_reason = "left_workspace"
                return True
        return False

    @property
    def x(self) -> np.ndarray:
        """The plant state now (a new array)."""
        return np.array(self.x_list)

    def trajectory(self, name: str) -> Trajectory:
        design, c, mis = self.design, self.ctrl, self.design.mission
        return Trajectory(
            controller=name,
            world=self.world.name,
            design_name=design.name,
            t=np.array(self.ts),
            states=np.array(self.xs),
            disturbance=np.array(self.ws),
            clearance=np.array(self.cl),
            altimeter=np.array(self.alt),
            waypoint=np.array(self.wpi, dtype=np.int64),
            t_ctrl=np.array(c["t"]),
            states_ctrl=np.array(c["x"]).reshape(-1, 3),
            inputs=np.array(c["u"]).reshape(-1, 2),
            solve_time=np.array(c["solve"]),
            status=tuple(c["status"]),
            plans=_pad(c["plan"], 3),
            plan_inputs=_pad(c["plan_u"], 2),
            circles=np.array(self.circ, float).reshape(-1, 4),
            waypoint_reach_t=self.reach_t,
            events=tuple(self.events),
            end_reason=self.end_reason,
            waypoints=tuple(map(tuple, self.wps.tolist())),
            dt=design.mpc.dt,
            info={
                "substeps": self.opt.substeps,
                "t_max": self.t_max,
                "sonar_options": self.opt.sonar.__dict__,
                "disturbance": self.dist.describe()
                | ({"realised": list(self.held)} if self.feedback is not None else {}),
                "collision_radius": self.R,
                "safe_distance": design.mpc.safe_distance,
                "arrival_radius": self.Rd,
                "limits": design.limits.__dict__,
                "start": list(mis.start),
            },
            stage=tuple(c["stage"]),
            solves=np.array(c["solves"], dtype=np.int64),
            solver_time=np.array(c["solver_time"], dtype=float),
        )


def simulate(
    design: Design,
    controller: Controller,
    *,
    world: World | None = None,
    disturbance: Disturbance | StateFeedbackHeave | None = None,
    options: SimOptions | None = None,
    name: str | None = None,
) -> Trajectory:
    """Run ``controller`` in closed loop on ``world`` (default: ``[world]``) under ``disturbance``
    (default: ``[disturbance]``) and return the :class:`Trajectory`."""
    opt = options or SimOptions()
    world = world if world is not None else make_world(design)
    dist = disturbance if disturbance is not None else make_disturbance(design)
    controller.reset()
    run = _Run(design, controller, world, dist, opt)
    k = 0
    done = False
    while not done and run.t < run.t_max - 1e-9:
        u = run.control(k)
        done = run.plant(k, u)
        k += 1
    return run.trajectory(name or type(controller).__name__)


def _pad(items: list[np.ndarray | None], width: int) -> np.ndarray:
    n = max((a.shape[0] for a in items if a is not None and a.ndim == 2), default=0)
    out = np.full((len(items), n, width), np.nan)
    for i, a in enumerate(items):
        if a is not None and a.ndim == 2 and a.shape[1] == width:
            out[i, : a.shape[0]] = a
    return out
