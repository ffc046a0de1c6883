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
flow - Euler     one held-input step of (2) minus Eq. (4)    :func:`sampled_defect`
gamma            w_bar dt + u_bar q_bar dt^2 / 2             :func:`step_error_expr`, :func:`gamma`
==============  ==========================================  ===========================

The hand derivation (e_dot = -u sin psi + w cos psi, psi_dot = q, s_dot = u cos psi
+ w sin psi) is checked against the model by :func:`hand_derivation_residual` (zero).
The heave enters e only, and psi is exact given q: with the same inputs, two Euler
trajectories keep psi equal and their (e, s) differ by the sum of the heave terms alone
(:func:`prediction_error_growth`), the structural error bound of the tightening.

**The sampled plant.** The simulator integrates the continuous plant (2) with the inputs u, q
held over each dt (zero-order hold) and any measurable heave |w(t)| <= w_bar. Over one step,
psi(t) = psi_0 + q t exactly (psi_dot = q, Eq. 2, is the Euler step (4) of psi too), and e_dot
does not depend on e, so the flow's e-increment minus the nominal Euler one (w = 0) is

    -u int_0^dt (sin(psi_0 + q t) - sin psi_0) dt  +  int_0^dt w(t) cos(psi_0 + q t) dt,

the first term the exact :func:`sampled_defect` (a Taylor remainder int_0^dt (dt - t) e''(t) dt
with e'' = -u q cos psi, so at most u_bar q_bar dt^2 / 2) and the second at most w_bar dt
(d e_dot / d w = cos psi). Together gamma = w_bar dt + u_bar q_bar dt^2 / 2
(:func:`step_error_expr`), derived here from the model, bounds one step's error in e of the
vehicle against the prediction model over U x [-q_bar, q_bar] x every pitch. The errors of
successive steps still add linearly (the shifted-plan argument of Theorem 2 and Eq. (8)'s
structural form): with the same inputs, the vehicle's psi equals the prediction's at every
sample (psi is exact given q), and the e-map does not depend on e, so the step-i error is the
sum of i such increments, |error of e at step i| <= i gamma. :func:`sampled_structure` checks
both facts on the model (a DerivationError if either fails).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache
from typing import TYPE_CHECKING

import sympy as sp

from .. import model
from ..errors import DerivationError

if TYPE_CHECKING:
    from ..design import Design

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
    "sampled_defect",
    "SampledStructure",
    "sampled_structure",
    "step_error_expr",
    "gamma_exact",
    "gamma",
    "sampled_term",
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


_T = sp.Symbol("t", nonnegative=True)


@cache
def sampled_defect() -> sp.Expr:
    """The exact e-increment of the flow of (2) over one step with u, q held and w = 0, minus
    the Euler step's (4): u (cos(psi + q dt) - cos psi) / q + u dt sin psi (q != 0; it tends
    to 0 with q)."""
    q, w = model.U_SYM[1], model.W_SYM
    dt = model.DT_SYM
    rate = continuous_error()[0].subs(w, 0).subs(PSI, PSI + q * _T)
    flow = sp.integrate(rate, (_T, 0, dt), conds="none")
    euler = euler_error()[0].subs(w, 0) - E
    return sp.simplify(flow - euler)


@dataclass(frozen=True)
class SampledStructure:
    """What the sampled bound rests on, derived from the model (see the module docstring)."""

    e_free: bool  # e_dot does not depend on e: errors of successive steps add
    psi_exact: bool  # psi_dot = q (no w, no e): the Euler step of psi is its flow
    second_derivative: sp.Expr  # e'' along the held-input flow with w = 0
    heave_gain: sp.Expr  # d e_dot / d w


@cache
def sampled_structure() -> SampledStructure:
    """The two facts the linear accumulation needs, and the terms the bound is read from."""
    q, w = model.U_SYM[1], model.W_SYM
    rates = continuous_error()
    e_free = sp.diff(rates[0], E) == 0 and sp.diff(rates[0], S) == 0
    psi_exact = sp.simplify(rates[2] - q) == 0
    # e'' = d(e_dot)/d psi * psi_dot with u, q held (e_dot does not depend on e or s)
    ddot = sp.simplify(sp.diff(rates[0].subs(w, 0), PSI) * rates[2])
    heave = sp.simplify(sp.diff(rates[0], w))
    if not (e_free and psi_exact):
        raise DerivationError(
            "the e-map depends on e or psi is not exact given q: the sampled bound's steps do not add"
        )
    return SampledStructure(e_free, psi_exact, ddot, heave)


def _unit_trig(expr: sp.Expr) -> bool:
    """expr is +-sin or +-cos of something (|expr| <= 1)."""
    e = -expr if expr.could_extract_minus_sign() else expr
    return isinstance(e, (sp.sin, sp.cos))


@cache
def step_error_expr() -> sp.Expr:
    """gamma = sup |error of e over one step| of the sampled plant against the nominal Euler
    prediction, over u in [0, u_bar], |q| <= q_bar, |w(t)| <= w_bar and every pitch:
    sup|e''| dt^2 / 2 + sup|d e_dot / d w| w_bar dt, each sup read off a term u q c(psi) and
    c(psi) with |c| <= 1 (a DerivationError where the model gives another form)."""
    from ..theory.common import Q_MAX, U_MAX, W_MAX

    u, q = model.U_SYM
    st = sampled_structure()
    c = sp.simplify(st.second_derivative / (u * q))
    if c.free_symbols - {PSI} or not _unit_trig(c):
        raise DerivationError(f"e'' = {st.second_derivative} is not u q c(psi) with |c| <= 1")
    if st.heave_gain.free_symbols - {PSI} or not _unit_trig(st.heave_gain):
        raise DerivationError(f"d e_dot / d w = {st.heave_gain} is not bounded by 1")
    dt = model.DT_SYM
    return W_MAX * dt + U_MAX * Q_MAX * dt**2 / 2


def _rational_up(x: sp.Expr) -> sp.Rational:
    """A rational >= the real constant x (12 decimals): the boxes and radii stay rational."""
    if isinstance(x, sp.Rational):
        return x
    return sp.Rational(math.ceil(sp.N(x, 30) * 10**12) + 1, 10**12)


def gamma_exact(design: Design) -> sp.Rational:
    """gamma of :func:`step_error_expr` for the design, as a rational upper bound (the file
    decimals exactly, q_bar = pi q_deg / 180 rounded up at 1e-12)."""
    from ..theory.common import Q_MAX, U_MAX, W_MAX
    from ..theory.exact import exact_decimal, exact_deg

    raw = design.raw["limits"]
    env = {
        W_MAX: exact_decimal(raw["heave_max"]),
        U_MAX: exact_decimal(raw["surge_max"]),
        Q_MAX: exact_deg(raw["pitch_rate_max_deg"]),
        model.DT_SYM: exact_decimal(design.raw["mpc"]["dt"]),
    }
    return _rational_up(step_error_expr().subs(env))


def gamma(design: Design) -> float:
    """:func:`gamma_exact` as a float (rounded up): the formulation's per-step error radius."""
    g = gamma_exact(design)
    return math.nextafter(float(g), math.inf) if sp.Rational(float(g)) < g else float(g)


def sampled_term(design: Design) -> float:
    """gamma - w_bar dt: what the held inputs of the sampled plant add to the heave step."""
    return gamma(design) - design.limits.heave_max * design.mpc.dt
