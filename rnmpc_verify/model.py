"""Vertical-plane AUV kinematics, Eqs. (1)-(6): one sympy definition, numpy and CasADi from it.

Frames (DIGEST.md section 0). Inertial frame O_E-X_E Z_E with **z pointing down** (depth);
body frame O_B-X_B Z_B with X_B along the hull and Z_B down through the keel. Pitch theta is
**positive nose-up**: with u > 0 and theta > 0 the vehicle climbs, so z decreases (Eq. 2).
The reference pitch of the leg from waypoint l-1 to l is theta_l = -arctan((z_l - z_{l-1}) /
(x_l - x_{l-1})) (Eq. 1): a leg that goes deeper has a negative (nose-down) reference.

Symbols:

=================  ==========================================  =====================
paper               meaning                                     code
=================  ==========================================  =====================
x = [x, z, theta]   state                                       ``X_SYM = (x, z, theta)``
u = [u, q]          input: surge, pitch rate                    ``U_SYM = (u, q)``
w                   heave velocity (unactuated, disturbance)    ``W_SYM``
Delta t             sample time                                 ``DT_SYM``
J(x, u) (3)         actuated part                               :func:`actuated`
K(x, w) (3)         underactuated part                          :func:`underactuated`
x_dot (2)           continuous kinematics J + K                 :func:`continuous`
x_{k+1} (4)         forward-Euler step with disturbance         :func:`euler_step`
f(x, u) (5)         nominal map x + J dt                        :func:`nominal_map`
J(theta) (25)       body-to-inertial rotation (a different J)   :func:`body_to_inertial`
=================  ==========================================  =====================

The numeric callables (:func:`nominal_numpy`, :func:`continuous_numpy`, :func:`nominal_casadi`)
are generated from these expressions once, at the boundary, and cached.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import cache
from typing import Any

import numpy as np
import sympy as sp

from .lambdified import lambdify

__all__ = [
    "X_SYM",
    "U_SYM",
    "W_SYM",
    "DT_SYM",
    "actuated",
    "underactuated",
    "continuous",
    "euler_step",
    "nominal_map",
    "body_to_inertial",
    "reference_pitch",
    "nominal_numpy",
    "continuous_numpy",
    "nominal_casadi",
    "sympy_to_casadi",
]

x_s, z_s, th_s = sp.symbols("x z theta", real=True)
u_s, q_s = sp.symbols("u q", real=True)
W_SYM = sp.Symbol("w", real=True)
DT_SYM = sp.Symbol("Delta_t", positive=True)
X_SYM: tuple[sp.Symbol, sp.Symbol, sp.Symbol] = (x_s, z_s, th_s)
U_SYM: tuple[sp.Symbol, sp.Symbol] = (u_s, q_s)


def actuated() -> sp.Matrix:
    """J(x, u) = [u cos theta, -u sin theta, q]^T, Eq. (3)."""
    return sp.Matrix([u_s * sp.cos(th_s), -u_s * sp.sin(th_s), q_s])


def underactuated() -> sp.Matrix:
    """K(x, w) = [w sin theta, w cos theta, 0]^T, Eq. (3); ||K|| = |w|."""
    return sp.Matrix([W_SYM * sp.sin(th_s), W_SYM * sp.cos(th_s), 0])


def continuous() -> sp.Matrix:
    """x_dot = J(x, u) + K(x, w), Eq. (2)."""
    return actuated() + underactuated()


def euler_step() -> sp.Matrix:
    """x_{k+1} = x_k + J dt + K dt, Eq. (4) (the disturbed discrete plant)."""
    return sp.Matrix(X_SYM) + continuous() * DT_SYM


def nominal_map() -> sp.Matrix:
    """f(x, u) = x + J(x, u) dt, Eq. (5) (the prediction model of the MPC)."""
    return sp.Matrix(X_SYM) + actuated() * DT_SYM


def body_to_inertial(theta: sp.Expr = th_s) -> sp.Matrix:
    """J(theta) of Eq. (25): [x, z]_E = J(theta) [x, z]_B + p.

    The paper never prints it; consistency with Eq. (2) forces [[cos, sin], [-sin, cos]]
    (the body X axis is (cos, -sin) in x-z-down coordinates, the body Z axis (sin, cos)).
    """
    return sp.Matrix([[sp.cos(theta), sp.sin(theta)], [-sp.sin(theta), sp.cos(theta)]])


def reference_pitch(x_prev: float, z_prev: float, x_next: float, z_next: float) -> float:
    """theta_l of Eq. (1) for the leg (x_prev, z_prev) -> (x_next, z_next)."""
    return float(-np.arctan((z_next - z_prev) / (x_next - x_prev)))


# --------------------------------------------------------------------------- numeric callables


@cache
def _numpy_nominal() -> Callable[..., Any]:
    return lambdify((*X_SYM, *U_SYM, DT_SYM), list(nominal_map()), modules="numpy")


@cache
def _numpy_continuous() -> Callable[..., Any]:
    return lambdify((*X_SYM, *U_SYM, W_SYM), list(continuous()), modules="numpy")


def nominal_numpy(x: np.ndarray, u: np.ndarray, dt: float) -> np.ndarray:
    """f(x, u) of Eq. (5); ``x`` is (..., 3), ``u`` is (..., 2), broadcasting over leading axes."""
    x = np.asarray(x, dtype=float)
    u = np.asarray(u, dtype=float)
    out = _numpy_nominal()(x[..., 0], x[..., 1], x[..., 2], u[..., 0], u[..., 1], dt)
    return np.stack(np.broadcast_arrays(*out), axis=-1)


def continuous_numpy(x: np.ndarray, u: np.ndarray, w: Any) -> np.ndarray:
    """x_dot of Eq. (2) with heave ``w``; broadcasting as :func:`nominal_numpy`."""
    x = np.asarray(x, dtype=float)
    u = np.asarray(u, dtype=float)
    out = _numpy_continuous()(
        x[..., 0], x[..., 1], x[..., 2], u[..., 0], u[..., 1], np.asarray(w, dtype=float)
    )
    return np.stack(np.broadcast_arrays(*out), axis=-1)


def sympy_to_casadi(expr: sp.Expr, env: dict[sp.Symbol, Any]) -> Any:
    """Translate a sympy expression into CasADi (SX or MX), mapping symbols through ``env``.

    Covers the operations the paper's expressions use; anything else is an error, not a guess.
    """
    import casadi as ca

    unary = {
        sp.sin: ca.sin,
        sp.cos: ca.cos,
        sp.tan: ca.tan,
        sp.atan: ca.atan,
        sp.exp: ca.exp,
        sp.log: ca.log,
        sp.Abs: ca.fabs,
        sp.tanh: ca.tanh,
    }

    def go(e: sp.Expr) -> Any:
        if e in env:
            return env[e]
        if e.is_Number:
            return float(e)
        if isinstance(e, sp.NumberSymbol):
            return float(e)
        if e.is_Add:
            out = go(e.args[0])
            for a in e.args[1:]:
                out = out + go(a)
            return out
        if e.is_Mul:
            out = go(e.args[0])
            for a in e.args[1:]:
                out = out * go(a)
            return out
        if e.is_Pow:
            base, ex = e.args
            if ex.is_Integer:
                return ca.constpow(go(base), int(ex))
            return ca.power(go(base), go(ex))
        if e.func in unary:
            return unary[e.func](go(e.args[0]))
        if isinstance(e, sp.Max):
            return ca.fmax(go(e.args[0]), go(sp.Max(*e.args[1:])) if len(e.args) > 2 else go(e.args[1]))
        if isinstance(e, sp.Min):
            return ca.fmin(go(e.args[0]), go(sp.Min(*e.args[1:])) if len(e.args) > 2 else go(e.args[1]))
        raise TypeError(f"sympy_to_casadi: unsupported expression {e.func.__name__}: {e}")

    return go(sp.sympify(expr))


@cache
def nominal_casadi(dt: float) -> Any:
    """CasADi Function ``f(x[3], u[2]) -> x_next[3]`` of Eq. (5) for a fixed dt."""
    import casadi as ca

    xs = ca.SX.sym("x", 3)
    us = ca.SX.sym("u", 2)
    env = {X_SYM[i]: xs[i] for i in range(3)} | {U_SYM[i]: us[i] for i in range(2)}
    env[DT_SYM] = ca.SX(dt)
    out = ca.vertcat(*[sympy_to_casadi(e, env) for e in nominal_map()])
    return ca.Function("f_nominal", [xs, us], [out], ["x", "u"], ["x_next"])
