"""The plant of the closed loop: the continuous kinematics of Eq. (2) with heave w(t), integrated by RK4.

Let h denote the plant step (``mpc.dt / substeps``). The input is held over each step (zero-order
hold of Eq. 11). :func:`rk4_steps` integrates a control interval's substeps in one call, compiled
(:mod:`._kernels`: the field of Eq. 2 as ``model.continuous()`` lambdified, and the continuous
heave kinds evaluated by their own closed forms inside the loop, the same bits as the plain-float
code, which a plain callable w(t) still runs); no sympy and no array dispatch per stage.

Jumps. A piecewise-constant profile (``bang_bang``, ``sequence``: :meth:`.Disturbance.jumps`) is
integrated piece by piece: a plant step with a switch inside is split at the switch, and each piece
is one RK4 step with w held at its own constant value (read at the piece's midpoint), so the
vehicle sees the switch where it happens. A switch within ``JUMP_MERGE`` h of a step's end is
merged into the step (the error that leaves is at most 2 w_bar JUMP_MERGE h in position). The
continuous kinds keep RK4's stage evaluations w(t), w(t + h/2), w(t + h).
:func:`chord_distance` gives the closest approach of a plant step's straight
chord to a point (the continuous waypoint check: the paper gives the switch radius R_d, not when
it is tested).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from functools import lru_cache
from typing import TYPE_CHECKING, Any

import numpy as np

from ..lambdified import lambdify
from .disturbance import HEAVE_TIME_CONSTANT, RUDDER_MAX, Disturbance
from .geometry import kernels

if TYPE_CHECKING:
    from ..design import Design

__all__ = ["INPUT_TOL", "rk4_step", "rk4_steps", "chord_distance", "chord_distances", "input_violation"]

#: tolerance on the input bounds before an input counts as a violation (absolute)
INPUT_TOL = 1e-7
#: the continuous heave kinds the compiled RK4 evaluates itself (``_kernels._heave``)
_KINDS = {"constant": 0, "sinusoid": 1, "heave_dynamics": 2}
_NONE = np.zeros(1)
#: a heave switch closer than this fraction of the plant step to the step's ends is not split off
JUMP_MERGE = 1e-9


@lru_cache(maxsize=1)
def _scalar_field() -> Any:
    """x_dot of Eq. (2) lambdified to plain floats (math module) from ``model.continuous()``:
    the same expression as ``model.continuous_numpy`` without array overhead per plant stage."""
    from .. import model

    return lambdify((*model.X_SYM, *model.U_SYM, model.W_SYM), list(model.continuous()), modules="math")


def rk4_step(
    x: np.ndarray, u: np.ndarray, w: Disturbance | Callable[[float], float], t: float, h: float
) -> np.ndarray:
    """One RK4 step of length h of the continuous plant (Eq. 2) with heave w(t), input held."""
    return np.array(rk4_steps(x, u, w, [t], h)[0])


def rk4_steps(
    x: np.ndarray | tuple[float, float, float],
    u: np.ndarray,
    w: Disturbance | Callable[[float], float],
    ts: list[float],
    h: float,
) -> list[tuple[float, float, float]]:
    """RK4 steps of length h, input held: the first from x at ts[0], each next one from the
    previous step's end at the next ts (a control interval's substeps in one call, in plain
    floats; each step is :func:`rk4_step`'s arithmetic)."""
    f = _scalar_field()
    if isinstance(w, Disturbance) and w.piecewise_constant:
        return _piecewise_steps(f, x, u, w, ts, h)
    if isinstance(w, Disturbance) and ts and w.kind in _KINDS and w.defined_until() >= ts[-1] + h:
        # compiled (geometry.kernels): the same arithmetic, the heave by its own closed form
        kt, kd, kw = (w._kt, w._kd, w._kw) if w.kind == "heave_dynamics" else (_NONE, _NONE, _NONE)
        xs = kernels().rk4_continuous(
            float(x[0]),
            float(x[1]),
            float(x[2]),
            float(u[0]),
            float(u[1]),
            np.asarray(ts, float),
            float(h),
            _KINDS[w.kind],
            float(w.amplitude),
            float(w.period),
            float(w.phase),
            kt,
            kd,
            kw,
            RUDDER_MAX,
            HEAVE_TIME_CONSTANT,
        )
        return [tuple(r) for r in xs.tolist()]
    if isinstance(w, Disturbance):
        w = w._scalar  # the profile at a float, without the array dispatch of __call__
    u0, u1 = float(u[0]), float(u[1])
    x0, z0, th0 = float(x[0]), float(x[1]), float(x[2])
    out = []
    for t in ts:
        wm = w(t + 0.5 * h)
        a = f(x0, z0, th0, u0, u1, w(t))
        b = f(x0 + 0.5 * h * a[0], z0 + 0.5 * h * a[1], th0 + 0.5 * h * a[2], u0, u1, wm)
        c = f(x0 + 0.5 * h * b[0], z0 + 0.5 * h * b[1], th0 + 0.5 * h * b[2], u0, u1, wm)
        d = f(x0 + h * c[0], z0 + h * c[1], th0 + h * c[2], u0, u1, w(t + h))
        x0, z0, th0 = (
            x0 + (h / 6.0) * (a[0] + 2 * b[0] + 2 * c[0] + d[0]),
            z0 + (h / 6.0) * (a[1] + 2 * b[1] + 2 * c[1] + d[1]),
            th0 + (h / 6.0) * (a[2] + 2 * b[2] + 2 * c[2] + d[2]),
        )
        out.append((x0, z0, th0))
    return out


def heave_values(w: Any, ts: list[float]) -> list[float] | None:
    """w(t) at each of ts as ``Disturbance._scalar`` gives it, compiled for the continuous kinds
    (None otherwise: the caller evaluates it)."""
    if not (isinstance(w, Disturbance) and ts and w.kind in _KINDS and w.defined_until() >= max(ts)):
        return None
    kt, kd, kw = (w._kt, w._kd, w._kw) if w.kind == "heave_dynamics" else (_NONE, _NONE, _NONE)
    vals = kernels().heave_at(
        np.asarray(ts, float),
        _KINDS[w.kind],
        float(w.amplitude),
        float(w.period),
        float(w.phase),
        kt,
        kd,
        kw,
        RUDDER_MAX,
        HEAVE_TIME_CONSTANT,
    )
    return [float(v) for v in vals.tolist()]


def _held_step(
    f: Any, x0: float, z0: float, th0: float, u0: float, u1: float, wv: float, h: float
) -> tuple[float, float, float]:
    """One RK4 step of length h with w held at wv."""
    a = f(x0, z0, th0, u0, u1, wv)
    b = f(x0 + 0.5 * h * a[0], z0 + 0.5 * h * a[1], th0 + 0.5 * h * a[2], u0, u1, wv)
    c = f(x0 + 0.5 * h * b[0], z0 + 0.5 * h * b[1], th0 + 0.5 * h * b[2], u0, u1, wv)
    d = f(x0 + h * c[0], z0 + h * c[1], th0 + h * c[2], u0, u1, wv)
    return (
        x0 + (h / 6.0) * (a[0] + 2 * b[0] + 2 * c[0] + d[0]),
        z0 + (h / 6.0) * (a[1] + 2 * b[1] + 2 * c[1] + d[1]),
        th0 + (h / 6.0) * (a[2] + 2 * b[2] + 2 * c[2] + d[2]),
    )


def _piecewise_steps(
    f: Any, x: Any, u: np.ndarray, w: Disturbance, ts: list[float], h: float
) -> list[tuple[float, float, float]]:
    """:func:`rk4_steps` for a piecewise-constant profile: each step split at the profile's
    switches inside it, each piece integrated with its own constant w (module doc)."""
    tol = JUMP_MERGE * h
    hs: list[float] = []
    ws: list[float] = []
    emit: list[bool] = []
    for t in ts:
        cuts = [b for b in w.jumps(t, t + h) if t + tol < b < t + h - tol]
        ends = [t, *cuts, t + h]
        for a, b in zip(ends, ends[1:], strict=False):
            hs.append(h if not cuts else b - a)
            ws.append(w._scalar(0.5 * (a + b)))
            emit.append(False)
        emit[-1] = True
    # each piece one RK4 step with w held (_held_step's arithmetic, compiled: geometry.kernels)
    xs = kernels().rk4_held(
        float(x[0]),
        float(x[1]),
        float(x[2]),
        float(u[0]),
        float(u[1]),
        np.array(hs, float),
        np.array(ws, float),
        np.array(emit, np.bool_),
    )
    return [tuple(r) for r in xs.tolist()]


def chord_distance(p0: np.ndarray, p1: np.ndarray, c: np.ndarray) -> tuple[float, float]:
    """Closest distance from c to the chord p0 -> p1 and its fraction along the chord."""
    e = p1 - p0
    ee = float(e @ e)
    s = 0.0 if ee == 0 else min(1.0, max(0.0, float((c - p0) @ e) / ee))
    q = p0 + s * e
    return float(math.hypot(*(c - q))), s


def chord_distances(x0: float, z0: float, x1: float, z1: float, cx: float, cz: float) -> tuple[float, float]:
    """:func:`chord_distance` of the chord (x0, z0) -> (x1, z1) to (cx, cz), in plain floats (the
    closed loop calls it on every plant step): the same arithmetic, term by term."""
    ex, ez = x1 - x0, z1 - z0
    ee = ex * ex + ez * ez
    s = 0.0 if ee == 0 else min(1.0, max(0.0, ((cx - x0) * ex + (cz - z0) * ez) / ee))
    return math.hypot(cx - (x0 + s * ex), cz - (z0 + s * ez)), s


def input_violation(design: Design, u: np.ndarray) -> float:
    """How far u lies outside U (14): surge bounds and |q| <= q_bar (0 inside)."""
    lim = design.limits
    return float(max(lim.surge_min - u[0], u[0] - lim.surge_max, abs(u[1]) - lim.pitch_rate_max, 0.0))
