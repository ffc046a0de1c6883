"""Leg-following error dynamics, derived from the model (Eqs. 1-5) with sympy.

The leg from waypoint l-1 to l has pitch theta_l (Eq. 1), unit tangent t = (cos theta_l,
-sin theta_l) in x-z-down coordinates and normal n = (sin theta_l, cos theta_l) (positive below
the leg). With p = (x, z) and p_l the waypoint:

==============  ==========================================  ===========================
symbol           meaning                                     code
==============  ==========================================  ===========================
e = n.(p - p_l)  cross-track error [m]                       ``E``
s = t.(p - p_l)  along-track coordinate [m] (free)           ``S``
psi              pitch error theta - theta_l [rad]           ``PSI``
e_dot            -u sin psi + w cos psi (derived)            :func:`continuous_error`
(e, psi)+        Euler form of (4), the controller's model   :func:`euler_error`
switch map       (e, s, psi) of leg l in leg l+1's frame     :func:`switch_map`
==============  ==========================================  ===========================

The hand derivation (e_dot = -u sin psi + w cos psi, psi_dot = q, s_dot = u cos psi
+ w sin psi) is checked against the model by :func:`hand_derivation_residual` (zero).
The heave enters e only, and psi is exact given q: with the same inputs, two Euler
trajectories keep psi equal and their (e, s) differ by the sum of the heave terms alone
(:func:`prediction_error_growth`), the structural error bound of the tightening.
"""

from __future__ import annotations

from functools import cache

import sympy as sp

from .. import model

__all__ = [
    "E",
    "S",
    "PSI",
    "THETA_L",
    "frame",
    "continuous_error",
    "euler_error",
    "hand_derivation_residual",
    "switch_map",
    "prediction_error_growth",
]

E, S, PSI = sp.symbols("e s psi", real=True)
THETA_L = sp.Symbol("theta_l", real=True)
_XL, _ZL = sp.symbols("x_l z_l", real=True)


def frame(theta_l: sp.Expr = THETA_L) -> tuple[sp.Matrix, sp.Matrix]:
    """(t, n): the leg's unit tangent and normal in x-z-down coordinates."""
    return (sp.Matrix([sp.cos(theta_l), -sp.sin(theta_l)]), sp.Matrix([sp.sin(theta_l), sp.cos(theta_l)]))


@cache
def continuous_error() -> sp.Matrix:
    """(e_dot, s_dot, psi_dot) from the model's (2), with theta = theta_l + psi."""
    t, n = frame()
    v = model.continuous().subs(model.X_SYM[2], THETA_L + PSI)
    pdot = v[:2, 0]
    out = sp.Matrix([(n.T * pdot)[0], (t.T * pdot)[0], v[2]])
    return out.applyfunc(lambda ex: sp.simplify(sp.expand_trig(ex)))


@cache
def euler_error() -> sp.Matrix:
    """(e+, s+, psi+) of the Euler model (4) in the leg frame: the state (x, z) = p_l + e n + s t,
    theta = theta_l + psi, stepped by :func:`rnmpc_verify.model.euler_step` and projected back."""
    t, n = frame()
    p = sp.Matrix([_XL, _ZL]) + E * n + S * t
    step = model.euler_step().subs(
        {model.X_SYM[0]: p[0], model.X_SYM[1]: p[1], model.X_SYM[2]: THETA_L + PSI}, simultaneous=True
    )
    dp = step[:2, 0] - sp.Matrix([_XL, _ZL])
    out = sp.Matrix([(n.T * dp)[0], (t.T * dp)[0], step[2] - THETA_L])
    return out.applyfunc(lambda ex: sp.simplify(sp.expand_trig(sp.expand(ex))))


def hand_derivation_residual() -> sp.Matrix:
    """derived - hand for (e_dot, s_dot, psi_dot); zero when the hand form is right."""
    u, q, w = model.U_SYM[0], model.U_SYM[1], model.W_SYM
    hand = sp.Matrix([-u * sp.sin(PSI) + w * sp.cos(PSI), u * sp.cos(PSI) + w * sp.sin(PSI), q])
    return (continuous_error() - hand).applyfunc(sp.simplify)


def switch_map(delta: sp.Expr) -> sp.Matrix:
    """(e', s', psi') in the frame of the next leg (pitch theta_l + delta, same waypoint p_l) of a
    state (e, s, psi) of this leg: e' = e cos(delta) + s sin(delta), psi' = psi - delta."""
    t0, n0 = frame(THETA_L)
    t1, n1 = frame(THETA_L + delta)
    d = E * n0 + S * t0
    out = sp.Matrix([(n1.T * d)[0], (t1.T * d)[0], PSI - delta])
    return out.applyfunc(lambda ex: sp.simplify(sp.expand_trig(ex)))


def prediction_error_growth() -> sp.Matrix:
    """(e, s, psi) of one disturbed Euler step minus the nominal one from the same state and
    input: (w cos psi, w sin psi, 0) dt, independent of e and s, so errors add up step by step
    (|error of e at step i| <= i w_bar dt) instead of growing by L_f^i as in Lemma 1."""
    nominal = euler_error().subs(model.W_SYM, 0)
    return (euler_error() - nominal).applyfunc(sp.simplify)
