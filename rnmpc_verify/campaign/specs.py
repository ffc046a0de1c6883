"""Signal Temporal Logic specifications of one closed-loop run, with quantitative robustness.

Every specification is an STL formula evaluated by ``rtamt`` (discrete-time, offline); the
robustness at t = 0 is the run's signed score (> 0 satisfied with room, < 0 violated by that
much). The signals come from a :class:`rnmpc_verify.sim.Trajectory`.

Let d_min denote ``mpc.safe_distance``, theta_bar ``limits.pitch_max``, U = [u_min, u_bar] x
[-q_bar, q_bar] (Eq. 14), R_d ``mission.arrival_radius``, dt ``mpc.dt``, L_i the length of leg i
(start -> waypoint 1 for i = 0), n the number of legs and u_bar the surge bound.

=================  ==================================================================  ============
name               formula (signals in brackets)                                        grid
=================  ==================================================================  ============
``clearance``      always [clearance] >= d_min    (Eq. 31)                              plant steps
``pitch``          always abs([theta]) <= theta_bar + tol    (Eq. 13)                   plant steps
``inputs``         always [u]/s_u >= u_min/s_u and [u]/s_u <= u_bar/s_u and             control
                   abs([q]/q_bar) <= 1, s_u = u_bar - u_min (Eq. 14; each term scaled
                   by its range so the robustness is a fraction of the range)
``waypoints``      eventually[0:T'_0]([d_0] <= R_d and eventually[0:T'_1]([d_1] <= R_d   control
                   and ...)): every waypoint reached within R_d, in order
``lemma1_euler``   always [r_E] >= 0: plan k's inputs applied from x_k to the Euler plant  control
                   (Eq. 4) under the run's heave stay within Lemma 1's radius (Eq. 8) of
                   the nominal rollout (Eq. 6) of the same inputs: the plant Lemma 1 covers
``lemma1_continuous`` the same with the continuous plant (Eq. 2, RK4, zero-order hold),   control
                   the plant the closed loop simulates; Lemma 1 does not cover it
=================  ==================================================================  ============

Waypoint time bounds, derived from the mission. The simulator's horizon is t_max = 2 L / u_bar +
60 s (L the path length: half the top speed on average, and 60 s for climbing over obstacles).
It is split over the legs: T_i = 2 L_i / u_bar + 60 s / n, so sum T_i = t_max. Leg i's bound counts
from the time waypoint i - 1 was reached (nesting makes "in order"). The distance signal d_i at
control sample t_k is the closest approach of the straight plant chords in [t_k, t_k + dt) to
waypoint i (the simulator's own continuous test), so a reach at tau in [t_k, t_k + dt) is seen at
t_k. To stay sound on that grid the formula uses T'_i = floor((T_i - dt) / dt) dt: satisfied on
the grid implies tau_i - tau_{i-1} < T_i for the true reach times.

Lemma 1 residual: r(t_k) = min over i = 1..N of (pos_i - ||e_pos,i||, pitch_i - |e_theta,i|) for the
structural reading (``pos_i - ||e_i||`` for the literal), plus the rounding allowance
``PROPERTY_CHECK_TOL * max(1, radius, error)`` of :mod:`rnmpc_verify.settings`. Only plans that are
solver answers with a full horizon are checked; a run with none has robustness +inf (no claim).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import SimulationError
from ..settings import PROPERTY_CHECK_TOL

if TYPE_CHECKING:
    from ..design import Design
    from ..sim import Disturbance, Trajectory

__all__ = [
    "SPEC_NAMES",
    "SpecDefinition",
    "SpecResult",
    "specifications",
    "waypoint_time_bounds",
    "evaluate_specs",
    "stl_robustness",
    "INPUT_SPEC_TOL",
]

SPEC_NAMES = ("clearance", "pitch", "inputs", "waypoints", "lemma1_euler", "lemma1_continuous")
#: tolerance on the input and pitch bounds (the closed loop's own INPUT_TOL, absolute)
#: [m/s, rad/s, rad]: the solver meets a bound it is pushed against only to round-off
INPUT_SPEC_TOL = 1e-7


@dataclass(frozen=True)
class SpecDefinition:
    """One STL specification: its rtamt formula, signals, sampling period and what it claims."""

    name: str
    formula: str
    signals: tuple[str, ...]
    period: float  # sampling period of its signals [s]
    meaning: str


@dataclass(frozen=True)
class SpecResult:
    name: str
    robustness: float  # at t = 0; > 0 satisfied, < 0 violated
    satisfied: bool


def waypoint_time_bounds(design: Design) -> tuple[float, ...]:
    """T_i = 2 L_i / u_bar + 60 s / n per leg (see the module doc); sum T_i = t_max of the loop."""
    mis, u_bar = design.mission, design.limits.surge_max
    pts = np.vstack([np.array(mis.start[:2]), np.array(mis.waypoints, float)])
    legs = np.hypot(*np.diff(pts, axis=0).T)
    return tuple(float(2.0 * L / u_bar + 60.0 / legs.size) for L in legs)


def _fmt(v: float) -> str:
    return repr(float(v))


def specifications(design: Design, reading: str = "structural") -> tuple[SpecDefinition, ...]:
    """The specifications of the module doc for ``design`` (constants written into the formulas)."""
    lim, mis, dt = design.limits, design.mission, design.mpc.dt
    su = lim.surge_max - lim.surge_min
    tol = INPUT_SPEC_TOL
    bounds = [math.floor((T - dt) / dt + 1e-9) * dt for T in waypoint_time_bounds(design)]
    if min(bounds) < 0:
        raise SimulationError(
            f"a waypoint time bound {min(waypoint_time_bounds(design)):.3g} s is "
            f"shorter than one control interval dt = {dt} s"
        )
    nested = ""
    for i in reversed(range(len(bounds))):
        inner = f" and {nested}" if nested else ""
        nested = f"eventually[0:{_fmt(bounds[i])}](d{i} <= {_fmt(mis.arrival_radius)}{inner})"
    return (
        SpecDefinition(
            "clearance",
            f"always(clearance >= {_fmt(design.mpc.safe_distance)})",
            ("clearance",),
            0.0,
            "clearance >= d_min at every plant step (Eq. 31)",
        ),
        SpecDefinition(
            "pitch",
            f"always(abs(theta) <= {_fmt(lim.pitch_max + tol)})",
            ("theta",),
            0.0,
            "|theta| <= theta_bar at every plant step (Eq. 13), to the loop's INPUT_TOL",
        ),
        SpecDefinition(
            "inputs",
            f"always((un >= {_fmt((lim.surge_min - tol) / su)}) and "
            f"(un <= {_fmt((lim.surge_max + tol) / su)}) and "
            f"(abs(qn) <= {_fmt((lim.pitch_rate_max + tol) / lim.pitch_rate_max)}))",
            ("un", "qn"),
            dt,
            "every applied input in U (Eq. 14), u scaled by u_bar - u_min, q by q_bar",
        ),
        SpecDefinition(
            "waypoints",
            nested,
            tuple(f"d{i}" for i in range(len(bounds))),
            dt,
            "each waypoint within R_d, in order, leg i within T_i = 2 L_i/u_bar + 60 s/n",
        ),
        SpecDefinition(
            "lemma1_euler",
            "always(r >= 0)",
            ("r",),
            dt,
            f"Lemma 1 ({reading}): the Euler plant (Eq. 4) stays within the radius of Eq. 8",
        ),
        SpecDefinition(
            "lemma1_continuous",
            "always(r >= 0)",
            ("r",),
            dt,
            f"Lemma 1's radius ({reading}) against the continuous plant (Eq. 2), which "
            "the lemma does not cover",
        ),
    )


@lru_cache(maxsize=64)
def _parsed(formula: str, signals: tuple[str, ...], period: float) -> Any:
    import rtamt

    spec = rtamt.StlDiscreteTimeSpecification()
    for s in signals:
        spec.declare_var(s, "float")
    spec.set_sampling_period(period, "s", 0.1)
    spec.spec = formula
    spec.parse()
    return spec


def stl_robustness(formula: str, signals: dict[str, np.ndarray], period: float) -> float:
    """Robustness at t = 0 of ``formula`` over uniformly sampled ``signals`` (rtamt, offline)."""
    names = tuple(sorted(signals))
    n = {len(v) for v in signals.values()}
    if len(n) != 1 or 0 in n:
        raise SimulationError(f"STL signals must be non-empty and of one length; got {sorted(n)}")
    count = n.pop()
    if count == 1:
        # rtamt 0.4 fails on one sample; a repeated sample leaves min/max (always, eventually,
        # and their nesting) unchanged
        signals = {k: np.repeat(np.asarray(v, float), 2) for k, v in signals.items()}
        count = 2
    spec = _parsed(formula, names, float(period))
    data: dict[str, Any] = {"time": [round(i * period, 9) for i in range(count)]}
    for s in names:
        data[s] = [float(v) for v in np.asarray(signals[s], float)]
    return float(spec.evaluate(data)[0][1])


# --------------------------------------------------------------------------- signals


def _waypoint_signals(traj: Trajectory, substeps: int) -> dict[str, np.ndarray]:
    """d_i at each control sample: closest approach of that interval's plant chords to waypoint i."""
    p = traj.states[:, :2]
    K = traj.t_ctrl.size
    out = {}
    for i, c in enumerate(np.array(traj.waypoints, float)):
        if p.shape[0] < 2:
            d = np.full(K, float(np.hypot(*(c - p[0]))))
        else:
            a, e = p[:-1], np.diff(p, axis=0)
            ee = np.einsum("ij,ij->i", e, e)
            with np.errstate(divide="ignore", invalid="ignore"):
                s = np.where(ee > 0, np.clip(np.einsum("ij,ij->i", c - a, e) / ee, 0, 1), 0.0)
            dist = np.hypot(*(c - (a + s[:, None] * e)).T)
            starts = np.arange(K) * substeps
            starts = starts[starts < dist.size]
            d = np.full(K, math.inf)
            d[: starts.size] = np.minimum.reduceat(dist, starts)
        out[f"d{i}"] = d
    return out


def _lemma1_signals(
    design: Design, traj: Trajectory, dist: Disturbance, reading: str, substeps: int
) -> tuple[np.ndarray, np.ndarray]:
    """Residuals r_E (Euler plant) and r_C (continuous plant) per checked plan (see module doc)."""
    from .. import model
    from ..theory.lemma1 import tightening_radii

    N, dt = design.mpc.horizon, design.mpc.dt
    rad = tightening_radii(design, reading)
    pos, pit = np.array(rad.position), np.array(rad.pitch)
    ok = [
        k
        for k in range(traj.t_ctrl.size)
        if traj.status[k] == "ok"
        and traj.plan_inputs.shape[1] >= N
        and np.all(np.isfinite(traj.plan_inputs[k, :N]))
    ]
    if not ok:
        return np.zeros(0), np.zeros(0)
    ks = np.array(ok)
    x0 = traj.states_ctrl[ks].astype(float)
    U = traj.plan_inputs[ks, :N].astype(float)  # (M, N, 2)
    tk = traj.t_ctrl[ks].astype(float)
    nom, eul, con = [x0], [x0], [x0]
    h = dt / substeps
    xc = x0.copy()
    for i in range(N):
        u = U[:, i]
        nom.append(model.nominal_numpy(nom[-1], u, dt))
        w = np.asarray(dist(tk + i * dt), float)
        xe = eul[-1]
        eul.append(xe + dt * model.continuous_numpy(xe, u, w))  # Eq. (4)
        for j in range(substeps):  # Eq. (2), RK4 as the loop
            t = tk + i * dt + j * h
            wm = np.asarray(dist(t + 0.5 * h), float)
            a = model.continuous_numpy(xc, u, np.asarray(dist(t), float))
            b = model.continuous_numpy(xc + 0.5 * h * a, u, wm)
            c = model.continuous_numpy(xc + 0.5 * h * b, u, wm)
            d = model.continuous_numpy(xc + h * c, u, np.asarray(dist(t + h), float))
            xc = xc + (h / 6.0) * (a + 2 * b + 2 * c + d)
        con.append(xc)
    nom_a = np.stack(nom, axis=1)

    def resid(states: list[np.ndarray]) -> np.ndarray:
        e = np.stack(states, axis=1)[:, 1:] - nom_a[:, 1:]  # (M, N, 3)
        ep, eth, en = np.hypot(e[..., 0], e[..., 1]), np.abs(e[..., 2]), np.linalg.norm(e, axis=-1)
        p_i, t_i = pos[1 : N + 1], pit[1 : N + 1]
        if reading == "literal":
            r = p_i - en + PROPERTY_CHECK_TOL * np.maximum(1.0, np.maximum(p_i, en))
        else:
            rp = p_i - ep + PROPERTY_CHECK_TOL * np.maximum(1.0, np.maximum(p_i, ep))
            rt = t_i - eth + PROPERTY_CHECK_TOL * np.maximum(1.0, np.maximum(t_i, eth))
            r = np.minimum(rp, rt)
        return r.min(axis=1)

    return resid(eul), resid(con)


def evaluate_specs(
    design: Design, traj: Trajectory, dist: Disturbance, reading: str = "structural"
) -> tuple[SpecResult, ...]:
    """Robustness of every specification of :func:`specifications` on one run."""
    substeps = int(traj.info.get("substeps", 20))
    lim = design.limits
    h = design.mpc.dt / substeps
    defs = {d.name: d for d in specifications(design, reading)}
    inputs = traj.inputs if traj.inputs.size else np.zeros((1, 2))
    r_e, r_c = _lemma1_signals(design, traj, dist, reading, substeps)
    sig: dict[str, tuple[dict[str, np.ndarray], float]] = {
        "clearance": ({"clearance": traj.clearance}, h),
        "pitch": ({"theta": traj.states[:, 2]}, h),
        "inputs": (
            {"un": inputs[:, 0] / (lim.surge_max - lim.surge_min), "qn": inputs[:, 1] / lim.pitch_rate_max},
            design.mpc.dt,
        ),
        "waypoints": (_waypoint_signals(traj, substeps), design.mpc.dt),
        "lemma1_euler": ({"r": r_e}, design.mpc.dt),
        "lemma1_continuous": ({"r": r_c}, design.mpc.dt),
    }
    out = []
    for name in SPEC_NAMES:
        signals, period = sig[name]
        if name.startswith("lemma1") and signals["r"].size == 0:
            rob = math.inf  # no solver plan to check: the lemma is not exercised
        elif name == "waypoints" and traj.t_ctrl.size == 0:
            rob = -math.inf
        else:
            rob = stl_robustness(defs[name].formula, signals, period)
        out.append(SpecResult(name, rob, bool(rob >= 0)))
    return tuple(out)
