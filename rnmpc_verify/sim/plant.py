"""The plant of the closed loop: the continuous kinematics of Eq. (2) with heave w(t), integrated by RK4.

Let h denote the plant step (``mpc.dt / substeps``). The input is held over each step (zero-order
hold of Eq. 11). :func:`chord_distance` gives the closest approach of a plant step's straight
chord to a point (the continuous waypoint check: the paper gives the switch radius R_d, not when
it is tested).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from functools import lru_cache
from typing import TYPE_CHECKING, Any

import numpy as np
import sympy as sp

from .disturbance import Disturbance

if TYPE_CHECKING:
    from ..design import Design

__all__ = ["INPUT_TOL", "rk4_step", "chord_distance", "input_violation"]

#: tolerance on the input bounds before an input counts as a violation (absolute)
INPUT_TOL = 1e-7


@lru_cache(maxsize=1)
def _scalar_field() -> Any:
    """x_dot of Eq. (2) lambdified to plain floats (math module) from ``model.continuous()``:
    the same expression as ``model.continuous_numpy`` without array overhead per plant stage."""
    from .. import model

    return sp.lambdify((*model.X_SYM, *model.U_SYM, model.W_SYM), list(model.continuous()), modules="math")


def rk4_step(
    x: np.ndarray, u: np.ndarray, w: Disturbance | Callable[[float], float], t: float, h: float
) -> np.ndarray:
    """One RK4 step of length h of the continuous plant (Eq. 2) with heave w(t), input held."""
    f = _scalar_field()
    u0, u1 = float(u[0]), float(u[1])
    x0, z0, th0 = float(x[0]), float(x[1]), float(x[2])
    wm = w(t + 0.5 * h)
    a = f(x0, z0, th0, u0, u1, w(t))
    b = f(x0 + 0.5 * h * a[0], z0 + 0.5 * h * a[1], th0 + 0.5 * h * a[2], u0, u1, wm)
    c = f(x0 + 0.5 * h * b[0], z0 + 0.5 * h * b[1], th0 + 0.5 * h * b[2], u0, u1, wm)
    d = f(x0 + h * c[0], z0 + h * c[1], th0 + h * c[2], u0, u1, w(t + h))
    return np.array(
        [v + (h / 6.0) * (a[i] + 2 * b[i] + 2 * c[i] + d[i]) for i, v in enumerate((x0, z0, th0))]
    )


def chord_distance(p0: np.ndarray, p1: np.ndarray, c: np.ndarray) -> tuple[float, float]:
    """Closest distance from c to the chord p0 -> p1 and its fraction along the chord."""
    e = p1 - p0
    ee = float(e @ e)
    s = 0.0 if ee == 0 else min(1.0, max(0.0, float((c - p0) @ e) / ee))
    q = p0 + s * e
    return float(math.hypot(*(c - q))), s


def input_violation(design: Design, u: np.ndarray) -> float:
    """How far u lies outside U (14): surge bounds and |q| <= q_bar (0 inside)."""
    lim = design.limits
    return float(max(lim.surge_min - u[0], u[0] - lim.surge_max, abs(u[1]) - lim.pitch_rate_max, 0.0))
