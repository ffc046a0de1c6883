"""The closed loop: continuous plant, sampled controller, multibeam sonar, exact clearance.

Let dt denote ``mpc.dt``, h = dt / ``substeps`` the plant step, R the collision radius, d_min
``mpc.safe_distance`` and R_d ``mission.arrival_radius``.

=======================  ==========================================================  =====================
paper                     meaning                                                     code
=======================  ==========================================================  =====================
x_dot = J + K (2)         plant: continuous kinematics with heave w(t), RK4 step h    :func:`simulate`
u_k = K_MPC(x_k) (11)     controller output, held for dt (zero-order hold)            ``Trajectory.inputs``
R_d (Sec. II-A)           waypoint switch radius, checked on every plant chord        ``Trajectory.waypoint``
dist(B(p,R), O) (30)      true clearance of the collision disc to the solid           ``Trajectory.clearance``
d_min (31)                safety distance                                             ``Metrics.d_min``
=======================  ==========================================================  =====================

Timing. The controller runs at t_k = k dt on the state x(t_k); the sonar scans at its own rate
(5 Hz in the preset: 5 scans per control interval), each scan at the first plant step at or
after its due time; the controller gets the obstacle circles of :class:`ObstacleMemory`.

Waypoints. The active waypoint switches when the straight chord of a plant step passes within
R_d of it (continuous check, DIGEST.md section 3 item 9). The vehicle cannot turn back
(u >= 0, |theta| < 90 deg), so a waypoint is also given up - recorded as *missed* - once the
vehicle is more than R_d past it along its leg. The run ends when the last waypoint is reached
or missed, on collision (clearance < 0, unless ``stop_on_collision=False``), on leaving the
workspace, or at ``t_max``.

Failures. A controller that raises, returns a non-finite input or a wrongly shaped one is a
recorded event, never a crash: the input becomes the shifted previous plan, or, when none is
left, the safe command of ``control/safe.py`` (pitch up at q_bar until theta_bar with the
slowest surge that climbs against the worst heave).

Array format (:meth:`Trajectory.save`): ``STEM.npz`` holds the arrays named in
:data:`ARRAY_DOC` (SI units, radians); ``STEM.json`` holds the scalars, the events, the
array documentation and the design. :func:`load_trajectory` reads both back.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import sympy as sp

from ..control.base import Circle, ControlOutput, Controller, Observation
from ..control.safe import safe_command  # the one rule, shared with the RNMPC's fallback
from ..errors import SimulationError
from .disturbance import Disturbance, make_disturbance
from .sonar import MultibeamSonar, ObstacleMemory, SonarOptions
from .world import World, make_world

if TYPE_CHECKING:
    from ..design import Design

__all__ = ["SimOptions", "rk4_step", "Event", "Trajectory", "Metrics", "simulate", "compute_metrics",
           "load_trajectory", "safe_command", "ARRAY_DOC", "INPUT_TOL", "CONTROLLERS",
           "make_controller", "ClaimResult", "Comparison", "compare"]

#: tolerance on the input bounds before an input counts as a violation (absolute)
INPUT_TOL = 1e-7

ARRAY_DOC = {
    "t": "plant time [s], (T,)",
    "states": "plant state [x m, z m (down), theta rad] at t, (T, 3)",
    "disturbance": "heave velocity w(t) [m/s] at t, (T,)",
    "clearance": "exact clearance of the collision disc to the solid [m] at t, (T,)",
    "altimeter": "range from O_B down the body Z axis [m] at t, NaN = no return, (T,)",
    "waypoint": "index of the active waypoint at t, (T,)",
    "t_ctrl": "control sample times [s], (K,)",
    "states_ctrl": "state seen by the controller at t_ctrl, (K, 3)",
    "inputs": "input applied over [t_k, t_k + dt): [u m/s, q rad/s], (K, 2)",
    "solve_time": "controller wall time per call [s], (K,)",
    "status_code": "index into json 'status_names' of each output's status, (K,)",
    "plans": "predicted states of each call, NaN-padded, (K, N+1, 3)",
    "plan_inputs": "planned inputs of each call, NaN-padded, (K, N, 2)",
    "circles": "obstacle circles given to the controller: rows [k, x, z, r], (M, 4)",
    "waypoint_reach_t": "time each waypoint was reached [s], NaN = not reached, (L,)",
}


@dataclass(frozen=True)
class SimOptions:
    """Closed-loop settings (documented defaults)."""

    substeps: int = 20                 # plant RK4 steps per control interval
    t_max: float | None = None         # default: 2 x path length / surge_max + 60 s
    stop_on_collision: bool = True
    altimeter_range: float = 1000.0    # [m]
    sonar: SonarOptions = field(default_factory=SonarOptions)

    def __post_init__(self) -> None:
        if not (isinstance(self.substeps, int) and self.substeps >= 1):
            raise SimulationError(f"SimOptions.substeps must be an integer >= 1; got {self.substeps}")
        if self.t_max is not None and not (self.t_max > 0):
            raise SimulationError(f"SimOptions.t_max must be > 0; got {self.t_max}")
        if not (self.altimeter_range > 0):
            raise SimulationError(f"SimOptions.altimeter_range must be > 0; got {self.altimeter_range}")


@dataclass(frozen=True)
class Event:
    t: float
    kind: str
    detail: str = ""


@dataclass(frozen=True, eq=False)  # holds arrays: compare fields explicitly
class Trajectory:
    """One closed-loop run. Arrays as in :data:`ARRAY_DOC`; see :meth:`save`."""

    controller: str
    world: str
    design_name: str
    t: np.ndarray
    states: np.ndarray
    disturbance: np.ndarray
    clearance: np.ndarray
    altimeter: np.ndarray
    waypoint: np.ndarray
    t_ctrl: np.ndarray
    states_ctrl: np.ndarray
    inputs: np.ndarray
    solve_time: np.ndarray
    status: tuple[str, ...]
    plans: np.ndarray
    plan_inputs: np.ndarray
    circles: np.ndarray
    waypoint_reach_t: np.ndarray
    events: tuple[Event, ...]
    end_reason: str
    waypoints: tuple[tuple[float, float], ...]
    dt: float
    info: dict = field(default_factory=dict)

    @property
    def completed(self) -> bool:
        """True when every waypoint was reached."""
        return bool(np.all(np.isfinite(self.waypoint_reach_t)))

    def circles_at(self, k: int) -> tuple[Circle, ...]:
        rows = self.circles[self.circles[:, 0] == k] if self.circles.size else self.circles
        return tuple(Circle(float(r[1]), float(r[2]), float(r[3])) for r in rows)

    def save(self, directory: str | Path, stem: str = "trajectory") -> tuple[Path, Path]:
        """Write ``STEM.npz`` (arrays) and ``STEM.json`` (scalars, events, docs)."""
        d = Path(directory)
        d.mkdir(parents=True, exist_ok=True)
        names = sorted(set(self.status))
        arrays = {k: getattr(self, k) for k in ARRAY_DOC if k != "status_code"}
        arrays["status_code"] = np.array([names.index(s) for s in self.status], dtype=np.int64)
        npz = d / f"{stem}.npz"
        np.savez_compressed(npz, **arrays)
        meta = {
            "format": "rnmpc-verify trajectory v1",
            "controller": self.controller, "world": self.world, "design_name": self.design_name,
            "end_reason": self.end_reason, "completed": self.completed, "dt": self.dt,
            "waypoints": [list(p) for p in self.waypoints], "status_names": names,
            "events": [{"t": e.t, "kind": e.kind, "detail": e.detail} for e in self.events],
            "arrays": ARRAY_DOC, "info": self.info,
        }
        js = d / f"{stem}.json"
        js.write_text(json.dumps(meta, indent=2, default=_json_default) + "\n", encoding="utf-8")
        return npz, js


def _json_default(o: Any) -> Any:
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(type(o).__name__)


def load_trajectory(directory: str | Path, stem: str = "trajectory") -> Trajectory:
    """Read a trajectory written by :meth:`Trajectory.save`."""
    d = Path(directory)
    try:
        meta = json.loads((d / f"{stem}.json").read_text("utf-8"))
        arr = np.load(d / f"{stem}.npz")
    except (OSError, ValueError) as exc:
        raise SimulationError(f"cannot read trajectory {d / stem}.{{npz,json}}: {exc}") from None
    names = meta["status_names"]
    return Trajectory(
        controller=meta["controller"], world=meta["world"], design_name=meta["design_name"],
        **{k: arr[k] for k in ARRAY_DOC if k != "status_code"},
        status=tuple(names[i] for i in arr["status_code"]),
        events=tuple(Event(e["t"], e["kind"], e["detail"]) for e in meta["events"]),
        end_reason=meta["end_reason"], waypoints=tuple(tuple(p) for p in meta["waypoints"]),
        dt=meta["dt"], info=meta["info"])


@lru_cache(maxsize=None)
def _scalar_field() -> Any:
    """x_dot of Eq. (2) lambdified to plain floats (math module) from ``model.continuous()``:
    the same expression as ``model.continuous_numpy`` without array overhead per plant stage."""
    from .. import model
    return sp.lambdify((*model.X_SYM, *model.U_SYM, model.W_SYM), list(model.continuous()), modules="math")


def rk4_step(x: np.ndarray, u: np.ndarray, w: Disturbance, t: float, h: float) -> np.ndarray:
    """One RK4 step of length h of the continuous plant (Eq. 2) with heave w(t), input held."""
    f = _scalar_field()
    u0, u1 = float(u[0]), float(u[1])
    x0, z0, th0 = float(x[0]), float(x[1]), float(x[2])
    wm = w(t + 0.5 * h)
    a = f(x0, z0, th0, u0, u1, w(t))
    b = f(x0 + 0.5 * h * a[0], z0 + 0.5 * h * a[1], th0 + 0.5 * h * a[2], u0, u1, wm)
    c = f(x0 + 0.5 * h * b[0], z0 + 0.5 * h * b[1], th0 + 0.5 * h * b[2], u0, u1, wm)
    d = f(x0 + h * c[0], z0 + h * c[1], th0 + h * c[2], u0, u1, w(t + h))
    return np.array([v + (h / 6.0) * (a[i] + 2 * b[i] + 2 * c[i] + d[i]) for i, v in enumerate((x0, z0, th0))])


def _chord_distance(p0: np.ndarray, p1: np.ndarray, c: np.ndarray) -> tuple[float, float]:
    """Closest distance from c to the chord p0 -> p1 and its fraction along the chord."""
    e = p1 - p0
    ee = float(e @ e)
    s = 0.0 if ee == 0 else min(1.0, max(0.0, float((c - p0) @ e) / ee))
    q = p0 + s * e
    return float(math.hypot(*(c - q))), s


def simulate(design: Design, controller: Controller, *, world: World | None = None,
             disturbance: Disturbance | None = None, options: SimOptions | None = None,
             name: str | None = None) -> Trajectory:
    """Run ``controller`` in closed loop on ``world`` (default: ``[world]``) under ``disturbance``
    (default: ``[disturbance]``) and return the :class:`Trajectory`."""
    opt = options or SimOptions()
    world = world if world is not None else make_world(design)
    dist = disturbance if disturbance is not None else make_disturbance(design)
    sonar = MultibeamSonar.from_design(design, opt.sonar)
    memory = ObstacleMemory(opt.sonar)
    mis, lim = design.mission, design.limits
    dt, R, Rd = design.mpc.dt, design.vehicle.collision_radius, mis.arrival_radius
    wps = np.array(mis.waypoints, float)
    legs_from = np.vstack([np.array(mis.start[:2]), wps[:-1]])
    theta_ref = mis.reference_pitches()
    path_len = float(np.sum(np.hypot(*(wps - legs_from).T)))
    t_max = opt.t_max if opt.t_max is not None else 2.0 * path_len / lim.surge_max + 60.0
    h = dt / opt.substeps
    scan_period = 1.0 / design.sonar.rate_hz
    (x_lo, x_hi), (z_lo, z_hi) = mis.workspace

    controller.reset()
    x = np.array(mis.start, float)
    wp = 0
    reach_t = np.full(len(wps), np.nan)
    events: list[Event] = []
    ts, xs, ws, cl, alt, wpi = [0.0], [x.copy()], [float(dist(0.0))], [world.clearance(x, R)], [], [0]
    a0 = world.altimeter(x, opt.altimeter_range)
    alt.append(np.nan if a0 is None else a0)
    tc, xc, us, st, solve, plans, plan_u, circ = [], [], [], [], [], [], [], []
    memory.add(sonar.scan(world, x, 0.0))
    next_scan = scan_period
    last_plan: np.ndarray | None = None
    plan_age = 0
    end_reason = "t_max"
    t = 0.0
    k = 0
    done = False
    while not done and t < t_max - 1e-9:
        # ---------------------------------------------------------------- controller sample
        circles = memory.circles_for(t, x, R)
        obs = Observation(t=t, state=x.copy(), waypoint_index=wp,
                          target=(float(wps[wp, 0]), float(wps[wp, 1]), float(theta_ref[wp])),
                          circles=circles, altitude=None if not np.isfinite(alt[-1]) else float(alt[-1]))
        t0 = time.perf_counter()
        out: ControlOutput | None
        try:
            out = controller(obs)
            err = None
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
            plan_age += 1
            if last_plan is not None and plan_age < last_plan.shape[0]:
                u, status = last_plan[plan_age].copy(), "shifted_plan"
            else:
                u, status = safe_command(design, float(x[2])), "safe_stop"
            events.append(Event(t, "controller_failure", f"{err}; fallback {status}"))
            solve_t = elapsed
            plan = pu = None
        else:
            status = out.status
            solve_t = out.solve_time_s if out.solve_time_s > 0 else elapsed
            plan, pu = out.plan, out.plan_inputs
            if pu is not None and np.all(np.isfinite(pu)):
                last_plan, plan_age = np.asarray(pu, float), 0
            else:
                plan_age += 1
            for e in out.events:
                events.append(Event(t, "controller", e))
            if status != "ok":
                events.append(Event(t, "controller_status", status))
        viol = _input_violation(design, u)
        if viol > INPUT_TOL:
            events.append(Event(t, "input_violation", f"u = {u.tolist()} exceeds U by {viol:.3g}"))
        tc.append(t), xc.append(x.copy()), us.append(u.copy()), st.append(status), solve.append(solve_t)
        plans.append(None if plan is None else np.asarray(plan, float))
        plan_u.append(None if pu is None else np.asarray(pu, float))
        circ.extend((k, c.x, c.z, c.radius) for c in circles)

        # ---------------------------------------------------------------- plant over [t, t+dt)
        for j in range(opt.substeps):
            t_next = (k * opt.substeps + j + 1) * h
            x_new = rk4_step(x, u, dist, t, h)
            # waypoint: closest approach of this chord (continuous check)
            while wp < len(wps):
                dmin_c, s = _chord_distance(x[:2], x_new[:2], wps[wp])
                leg = wps[wp] - legs_from[wp]
                progress = float((x_new[:2] - wps[wp]) @ leg) / float(np.hypot(*leg))
                if dmin_c <= Rd:
                    reach_t[wp] = t + s * h
                    events.append(Event(float(reach_t[wp]), "waypoint_reached", f"{wp} at {dmin_c:.3f} m"))
                elif progress > Rd:
                    events.append(Event(t_next, "waypoint_missed", f"{wp}"))
                else:
                    break
                wp += 1
            x, t = x_new, t_next
            if t + 1e-9 >= next_scan:
                memory.add(sonar.scan(world, x, t))
                next_scan += scan_period
            c_now = world.clearance(x, R)
            a_now = world.altimeter(x, opt.altimeter_range)
            ts.append(t), xs.append(x.copy()), ws.append(float(dist(t))), cl.append(c_now)
            alt.append(np.nan if a_now is None else a_now), wpi.append(min(wp, len(wps) - 1))
            if wp >= len(wps):
                end_reason, done = ("completed" if np.all(np.isfinite(reach_t)) else "last_waypoint_missed"), True
            elif c_now < 0 and opt.stop_on_collision:
                events.append(Event(t, "collision", f"clearance {c_now:.3f} m"))
                end_reason, done = "collision", True
            elif not (x_lo <= x[0] <= x_hi and z_lo <= x[1] <= z_hi):
                events.append(Event(t, "left_workspace", f"at {x[:2].tolist()}"))
                end_reason, done = "left_workspace", True
            if done:
                break
        k += 1

    return Trajectory(
        controller=name or type(controller).__name__, world=world.name, design_name=design.name,
        t=np.array(ts), states=np.array(xs), disturbance=np.array(ws), clearance=np.array(cl),
        altimeter=np.array(alt), waypoint=np.array(wpi, dtype=np.int64),
        t_ctrl=np.array(tc), states_ctrl=np.array(xc).reshape(-1, 3), inputs=np.array(us).reshape(-1, 2),
        solve_time=np.array(solve), status=tuple(st), plans=_pad(plans, 3), plan_inputs=_pad(plan_u, 2),
        circles=np.array(circ, float).reshape(-1, 4), waypoint_reach_t=reach_t, events=tuple(events),
        end_reason=end_reason, waypoints=tuple(map(tuple, wps.tolist())), dt=dt,
        info={"substeps": opt.substeps, "t_max": t_max, "sonar_options": opt.sonar.__dict__,
              "disturbance": dist.describe(), "collision_radius": R, "safe_distance": design.mpc.safe_distance,
              "arrival_radius": Rd, "limits": design.limits.__dict__, "start": list(mis.start)},
    )


def _pad(items: list[np.ndarray | None], width: int) -> np.ndarray:
    n = max((a.shape[0] for a in items if a is not None and a.ndim == 2), default=0)
    out = np.full((len(items), n, width), np.nan)
    for i, a in enumerate(items):
        if a is not None and a.ndim == 2 and a.shape[1] == width:
            out[i, : a.shape[0]] = a
    return out


def _input_violation(design: Design, u: np.ndarray) -> float:
    lim = design.limits
    return float(max(lim.surge_min - u[0], u[0] - lim.surge_max, abs(u[1]) - lim.pitch_rate_max, 0.0))


# ---------------------------------------------------------------------------- metrics

@dataclass(frozen=True)
class Metrics:
    """What a run shows, each number with its unit; violations are amounts, not booleans."""

    controller: str
    end_reason: str
    completion_time: float | None          # [s], None when a waypoint was not reached
    closest_approach: tuple[float, ...]    # per waypoint [m], over the whole run
    reach_time: tuple[float | None, ...]   # per waypoint [s]
    arrival_radius: float
    min_clearance: float                   # [m]
    d_min: float                           # [m]
    time_below_d_min: float                # [s] with clearance < d_min
    time_in_collision: float               # [s] with clearance < 0
    min_altimeter: float | None            # [m] from O_B along body Z
    input_violations: int                  # control steps with u outside U (beyond INPUT_TOL)
    max_input_violation: float             # [m/s or rad/s]
    pitch_max_abs: float                   # [rad]
    pitch_bound: float                     # theta_bar [rad]
    time_pitch_violation: float            # [s] with |theta| > theta_bar
    plan_violations: int                   # calls whose own plan breaks a bound (see below)
    solve_median: float                    # [s]
    solve_p95: float
    solve_max: float
    failed_steps: int                      # outputs with status != "ok"
    controller_failures: int               # raised / invalid outputs (fallback applied)
    steps: int

    def to_dict(self) -> dict[str, Any]:
        return dict(self.__dict__)


def compute_metrics(traj: Trajectory, design: Design) -> Metrics:
    """Metrics of a run. ``plan_violations`` counts calls whose planned inputs leave U or whose
    planned pitch leaves |theta| <= theta_bar (beyond INPUT_TOL)."""
    lim = design.limits
    wps = np.array(traj.waypoints, float)
    p = traj.states[:, :2]
    closest = []
    for c in wps:
        if p.shape[0] >= 2:
            a, b = p[:-1], p[1:]
            e = b - a
            ee = np.einsum("ij,ij->i", e, e)
            with np.errstate(divide="ignore", invalid="ignore"):
                s = np.clip(np.einsum("ij,ij->i", c - a, e) / ee, 0, 1)
            s = np.where(ee > 0, s, 0)
            q = a + s[:, None] * e
            closest.append(float(np.min(np.hypot(*(c - q).T))))
        else:
            closest.append(float(np.hypot(*(c - p[0]))))
    dtf = np.diff(traj.t)
    below = traj.clearance[1:] < design.mpc.safe_distance
    coll = traj.clearance[1:] < 0
    pitch_bad = np.abs(traj.states[1:, 2]) > lim.pitch_max + INPUT_TOL
    viol = np.array([_input_violation(design, u) for u in traj.inputs]) if len(traj.inputs) else np.zeros(0)
    plan_bad = 0
    for k in range(traj.plan_inputs.shape[0]):
        pu = traj.plan_inputs[k]
        pu = pu[np.all(np.isfinite(pu), axis=1)]
        px = traj.plans[k]
        px = px[np.all(np.isfinite(px), axis=1)]
        bad = any(_input_violation(design, u) > INPUT_TOL for u in pu)
        bad = bad or bool(np.any(np.abs(px[1:, 2]) > lim.pitch_max + INPUT_TOL)) if px.size else bad
        plan_bad += int(bad)
    reach = tuple(None if not np.isfinite(r) else float(r) for r in traj.waypoint_reach_t)
    alt = traj.altimeter[np.isfinite(traj.altimeter)]
    solve = traj.solve_time if traj.solve_time.size else np.zeros(1)
    return Metrics(
        controller=traj.controller, end_reason=traj.end_reason,
        completion_time=reach[-1] if traj.completed else None,
        closest_approach=tuple(closest), reach_time=reach, arrival_radius=design.mission.arrival_radius,
        min_clearance=float(np.min(traj.clearance)), d_min=design.mpc.safe_distance,
        time_below_d_min=float(np.sum(dtf[below])), time_in_collision=float(np.sum(dtf[coll])),
        min_altimeter=float(alt.min()) if alt.size else None,
        input_violations=int(np.sum(viol > INPUT_TOL)), max_input_violation=float(viol.max(initial=0.0)),
        pitch_max_abs=float(np.max(np.abs(traj.states[:, 2]))), pitch_bound=lim.pitch_max,
        time_pitch_violation=float(np.sum(dtf[pitch_bad])), plan_violations=plan_bad,
        solve_median=float(np.median(solve)), solve_p95=float(np.percentile(solve, 95)),
        solve_max=float(np.max(solve)),
        failed_steps=int(sum(s != "ok" for s in traj.status)),
        controller_failures=int(sum(e.kind == "controller_failure" for e in traj.events)),
        steps=len(traj.status),
    )


# ---------------------------------------------------------------------------- controllers, comparison

CONTROLLERS = ("rnmpc", "dva")


def make_controller(design: Design, name: str, **kwargs: Any) -> Controller:
    """``"rnmpc"`` (control/rnmpc.py, Eq. 9) or ``"dva"`` (control/dva.py, Eqs. 37-41)."""
    if name == "dva":
        from ..control.dva import DVA
        return DVA(design)
    if name == "rnmpc":
        try:
            from ..control.rnmpc import RNMPC
        except ImportError as exc:
            raise SimulationError(f"the RNMPC controller is not available in this build ({exc}); "
                                  "use --controller dva") from None
        return RNMPC(design, **kwargs)
    raise SimulationError(f"unknown controller {name!r}; controllers are {', '.join(CONTROLLERS)}")


@dataclass(frozen=True)
class ClaimResult:
    """One part of the paper's comparison claim, with the numbers it compared."""

    claim: str
    verdict: str          # settings.HOLDS / FAILS
    margin: float         # > 0: holds with room
    values: dict


@dataclass(frozen=True, eq=False)
class Comparison:
    runs: tuple[Trajectory, ...]
    metrics: tuple[Metrics, ...]
    claims: tuple[ClaimResult, ...]
    disturbance: dict
    wall_time_s: tuple[float, ...]

    def to_dict(self) -> dict[str, Any]:
        return {"disturbance": self.disturbance,
                "metrics": {m.controller: m.to_dict() for m in self.metrics},
                "wall_time_s": {m.controller: w for m, w in zip(self.metrics, self.wall_time_s)},
                "claims": [c.__dict__ for c in self.claims]}


def compare(design: Design, *, disturbance: Disturbance | None = None, world: World | None = None,
            options: SimOptions | None = None,
            controllers: tuple[str, ...] = ("rnmpc", "dva")) -> Comparison:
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
        claims.append(ClaimResult("rnmpc keeps clearance >= d_min", HOLDS if mg >= 0 else FAILS, mg,
                                  {"min_clearance": r.min_clearance, "d_min": d_min,
                                   "end_reason": r.end_reason}))
    if "dva" in by:
        dv = by["dva"]
        mg = d_min - dv.min_clearance
        claims.append(ClaimResult("dva does not keep clearance >= d_min", HOLDS if mg > 0 else FAILS, mg,
                                  {"min_clearance": dv.min_clearance, "d_min": d_min,
                                   "end_reason": dv.end_reason}))
    if "rnmpc" in by and "dva" in by:
        a, b = np.array(by["rnmpc"].closest_approach), np.array(by["dva"].closest_approach)
        diff = b - a
        mg = float(diff.min())
        # tracking is compared only when both runs reached the end: a waypoint never reached
        # because of a collision says nothing about tracking precision
        both = by["rnmpc"].completion_time is not None and by["dva"].completion_time is not None
        verdict = (HOLDS if mg > 0 else FAILS) if both else INCONCLUSIVE
        claims.append(ClaimResult("rnmpc passes closer to every waypoint", verdict, mg,
                                  {"rnmpc": a.tolist(), "dva": b.tolist(), "dva_minus_rnmpc": diff.tolist(),
                                   "both_completed": both}))
    return Comparison(tuple(runs), tuple(mets), tuple(claims), dist.describe(), tuple(walls))
