"""What no design can do: exact, symbolic claims over all parameters (Eqs. 2-5, 14, 17, 19, 35).

Let e = (e_x, e_z, e_theta) = x - x_l, kappa(x) = K e with K = [[k1, 0, 0], [0, 0, k2]] (19),
Delta(e) = V(f(x, kappa)) - V(x) + L(x, kappa) the left side of (17), eps the radius of Phi,
u_under, u_bar the surge bounds, theta_bar the pitch bound, w_bar > 0 the heave bound, and, for
the heave argument, psi = alpha - theta with alpha the angle of a fixed unit vector
c = (sin alpha, cos alpha) in the x-z plane (z down).

=======================================  ===============================  =====================
claim                                     meaning                          code
=======================================  ===============================  =====================
Assumption 3 on Phi                       Delta(0, eps, 0) = Q_zz eps^2    :func:`assumption3_witness`
kappa(Phi) in U                           min_Phi u = -|k1| eps            :func:`surge_range_on_phi`
c . x_dot = u sin psi + w cos psi          the velocity along c             :func:`velocity_along`
beta(u) = atan2(w_bar, u)                 u sin psi + w cos psi =          :func:`phase`
                                          rho sin(psi + beta(u))
theta* = (pi - beta(u_under) + beta(u_bar))/2   drift threshold            :func:`drift_threshold`
alpha* = (pi - beta(u_under) - beta(u_bar))/2   drift direction            :func:`drift_direction`
delta = min c . x_dot > 0                 the drift rate, theta_bar < theta*  :func:`drift_rate`
cos(2 theta_bar)/sin(theta_bar) w_bar     the issue's chain coefficient    :func:`issue_chain_rate`
=======================================  ===============================  =====================

Held heave w = +w_bar, any inputs in U, |theta| <= theta_bar: with theta_bar < theta*, every
velocity of the continuous model (2) satisfies c . x_dot >= delta > 0, so c . (p(T) - p(0)) >=
delta T, and every step of the Euler model (4) moves c . p by >= delta dt. No compact set of
positions is then kept: no compact robust control invariant set around a waypoint exists, and
||x - x_l|| grows without bound, so Theorem 3's ISS with respect to x_l cannot hold.
For theta_bar > theta* the held heave keeps the state bounded along explicit cycles
(:func:`continuous_cycle`, :func:`euler_cycle`): the argument cannot be extended there.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import sympy as sp

from .. import model

if TYPE_CHECKING:
    from ..design import Design

__all__ = [
    "EPS",
    "UMIN",
    "UMAX",
    "WBAR",
    "THBAR",
    "ALPHA",
    "PSI",
    "assumption3_witness",
    "surge_range_on_phi",
    "velocity_along",
    "phase",
    "drift_threshold",
    "drift_direction",
    "drift_rate",
    "issue_chain_rate",
    "euler_increment_along",
    "continuous_cycle",
    "euler_cycle",
    "held_heave_drift",
]

EPS = sp.Symbol("epsilon", positive=True)
UMIN = sp.Symbol("u_under", nonnegative=True)
UMAX = sp.Symbol("u_bar", positive=True)
WBAR = sp.Symbol("w_bar", positive=True)
THBAR = sp.Symbol("theta_bar", positive=True)
ALPHA = sp.Symbol("alpha", real=True)
PSI = sp.Symbol("psi", real=True)


def _law() -> tuple[sp.Expr, sp.Expr, tuple[sp.Symbol, ...]]:
    ex, ez, eth = sp.symbols("e_x e_z e_theta", real=True)
    k1, k2 = sp.symbols("k1 k2", real=True)
    return k1 * ex, k2 * eth, (ex, ez, eth, k1, k2)


def assumption3_witness(q: sp.Matrix, r: sp.Matrix, p: sp.Matrix) -> sp.Expr:
    """Delta at e = (0, eps, 0) for the law (19) and weights Q, R, P (any matrices), from (5).

    The law gives u = k1 e_x = 0 and q = k2 e_theta = 0 there, so f(x, kappa) = x and Delta is
    the stage cost Q_zz eps^2 > 0: (17) fails on every Phi, whatever k1, k2, dt, P, theta_l.
    """
    u, qq, (ex, ez, eth, _, _) = _law()
    xs, zs, th = model.X_SYM
    xl = sp.symbols("x_l z_l theta_l", real=True)
    f = model.nominal_map().subs({model.U_SYM[0]: u, model.U_SYM[1]: qq})
    f = f.subs({xs: xl[0] + ex, zs: xl[1] + ez, th: xl[2] + eth}, simultaneous=True)
    e = sp.Matrix([ex, ez, eth])
    e_next = f - sp.Matrix(xl)
    kap = sp.Matrix([u, qq])
    delta = (e_next.T * p * e_next)[0] - (e.T * p * e)[0] + (e.T * q * e)[0] + (kap.T * r * kap)[0]
    return sp.expand(delta.subs({ex: 0, ez: EPS, eth: 0}))


def surge_range_on_phi() -> tuple[sp.Expr, sp.Expr, sp.Symbol]:
    """(u at e = (-eps, 0, 0), u at e = (eps, 0, 0), k1) for u = k1 e_x of (19); both points lie in
    Phi = {||e|| <= eps}, so min_Phi u = -|k1| eps.

    kappa(Phi) in U needs min >= u_under >= 0, i.e. k1 = 0 and u_under = 0 (excluded by (19),
    which asks k1 < 0); with k1 = 0 it holds exactly when u_under = 0 and |k2| eps <= q_bar.
    """
    u, _, (ex, _ez, _eth, k1, _k2) = _law()
    return u.subs(ex, -EPS), u.subs(ex, EPS), k1


def velocity_along(alpha: sp.Expr = ALPHA) -> sp.Expr:
    """c . x_dot for c = (sin alpha, cos alpha), from the model's (2) with w = +w_bar held."""
    v = model.continuous().subs(model.W_SYM, WBAR)
    return sp.sin(alpha) * v[0] + sp.cos(alpha) * v[1]


def euler_increment_along(alpha: sp.Expr = ALPHA) -> sp.Expr:
    """c . (x_{k+1} - x_k) of the Euler model (4) with w = +w_bar held."""
    step = model.euler_step().subs(model.W_SYM, WBAR) - sp.Matrix(model.X_SYM)
    return sp.sin(alpha) * step[0] + sp.cos(alpha) * step[1]


def phase(u: sp.Expr) -> sp.Expr:
    """beta(u) = atan2(w_bar, u) in (0, pi/2] for u >= 0: u sin psi + w_bar cos psi =
    sqrt(u^2 + w_bar^2) sin(psi + beta(u))."""
    return sp.atan2(WBAR, u)


def drift_threshold(u_min: sp.Expr = UMIN, u_max: sp.Expr = UMAX) -> sp.Expr:
    """theta* = (pi - beta(u_under) + beta(u_bar)) / 2: the held heave forces a drift when
    theta_bar < theta*; above it no direction works (the interval of psi where every admissible
    velocity has a positive component along c has length pi - beta(u_under) + beta(u_bar),
    and psi sweeps 2 theta_bar)."""
    return (sp.pi - phase(u_min) + phase(u_max)) / 2


def drift_direction(u_min: sp.Expr = UMIN, u_max: sp.Expr = UMAX) -> sp.Expr:
    """alpha* = (pi - beta(u_under) - beta(u_bar)) / 2, the centre of that interval."""
    return (sp.pi - phase(u_min) - phase(u_max)) / 2


def drift_rate(theta_bar: sp.Expr, u_min: sp.Expr, u_max: sp.Expr, w_bar: sp.Expr) -> sp.Expr:
    """delta = min over |theta| <= theta_bar, u in [u_under, u_bar] of c . x_dot at alpha*.

    For theta_bar < theta*, psi + beta(u) stays in (0, pi) where sin is concave, so the minimum
    is at an end of the psi interval and an end of the (linear) u interval.
    """
    alpha = drift_direction(u_min, u_max)
    vals = [
        u * sp.sin(alpha - th) + WBAR * sp.cos(alpha - th)
        for u in (u_min, u_max)
        for th in (-theta_bar, theta_bar)
    ]
    return sp.Min(*[v.subs(WBAR, w_bar) for v in vals])


def issue_chain_rate(theta_bar: sp.Expr = THBAR) -> sp.Expr:
    """The issue's coefficient: x(T) - x(0) >= w_bar T (cos^2/sin - sin)(theta_bar) - C cot,
    i.e. w_bar cos(2 theta_bar)/sin(theta_bar); it is zero at theta_bar = pi/4 (no growth)."""
    return WBAR * (sp.cos(theta_bar) ** 2 / sp.sin(theta_bar) - sp.sin(theta_bar))


def continuous_cycle(
    phi: sp.Expr,
    q_bar: sp.Expr,
    u_hi: sp.Expr,
    w_bar: sp.Expr,
    t_hi: sp.Expr,
    t_lo: sp.Expr,
    u_lo: sp.Expr = sp.S.Zero,
) -> sp.Matrix:
    """Net (x, z) displacement over one cycle of (2) under w = +w_bar held, integrated exactly:
    theta = +phi for t_hi with u = u_hi, a ramp to -phi at rate q_bar with u = u_lo, theta = -phi
    for t_lo with u = u_lo, a ramp back with u = u_lo."""
    th, t = model.X_SYM[2], sp.Symbol("t", real=True)
    v = model.continuous().subs(model.W_SYM, w_bar)[:2, 0]

    def hold(angle: sp.Expr, u: sp.Expr, dur: sp.Expr) -> sp.Matrix:
        return v.subs({th: angle, model.U_SYM[0]: u}) * dur

    def ramp(a: sp.Expr, b: sp.Expr) -> sp.Matrix:
        dur = sp.Abs(b - a) / q_bar
        path = a + (b - a) * t / dur
        return v.subs({model.U_SYM[0]: u_lo}).subs(th, path).applyfunc(lambda e: sp.integrate(e, (t, 0, dur)))

    return sp.simplify(hold(phi, u_hi, t_hi) + ramp(phi, -phi) + hold(-phi, u_lo, t_lo) + ramp(-phi, phi))


def euler_cycle(
    pitches: Sequence[sp.Expr], surges: Sequence[sp.Expr], w_bar: sp.Expr, dt: sp.Expr
) -> sp.Matrix:
    """Net (x, z, theta) displacement of the Euler model (4) over a cycle of steps with the given
    pitches and surges, w = +w_bar held (the pitch rate of step k is (theta_{k+1} - theta_k)/dt,
    cyclically)."""
    f = model.euler_step().subs({model.W_SYM: w_bar, model.DT_SYM: dt})
    n = len(pitches)
    total = sp.zeros(3, 1)
    for k in range(n):
        q = (pitches[(k + 1) % n] - pitches[k]) / dt
        x = sp.Matrix([0, 0, pitches[k]])
        step = (
            f.subs(
                {
                    model.X_SYM[0]: 0,
                    model.X_SYM[1]: 0,
                    model.X_SYM[2]: pitches[k],
                    model.U_SYM[0]: surges[k],
                    model.U_SYM[1]: q,
                }
            )
            - x
        )
        total += step
    return total.applyfunc(sp.simplify)


def held_heave_drift(design: Design) -> dict[str, Any] | None:
    """{"scope": "conclusion", "premises", "reason", "obligation"} when the design lies strictly
    inside the drift region (w_bar > 0, theta_bar < theta*), else None (the boundary theta_bar =
    theta* is not covered). What cannot hold is Theorem 3's conclusion, ISS with respect to x_l."""
    lim = design.limits
    if not (lim.heave_max > 0):
        return None
    w, umin, umax = (sp.Rational(repr(float(v))) for v in (lim.heave_max, lim.surge_min, lim.surge_max))
    th = sp.Rational(repr(float(design.raw["limits"]["pitch_max_deg"]))) * sp.pi / 180
    ts = drift_threshold(umin, umax).subs(WBAR, w)
    gap = sp.N(ts - th, 50)
    if not (gap > sp.Float(10) ** -40):
        return None
    rate = drift_rate(th, umin, umax, w).subs(WBAR, w)
    ts_deg = float(ts) * 180 / math.pi
    return {
        # the conclusion of Theorem 3 is what cannot hold; (35) itself may, and then one of the
        # conditions Theorem 3 rests on fails (its depends_on)
        "scope": "conclusion",
        "premises": "w_bar > 0 and theta_bar < theta*(w_bar, u_under, u_bar)",
        "reason": f"under held heave w = +w_bar the position drifts by at least "
        f"{float(sp.N(rate, 15)):.4g} m/s along a fixed direction whatever the inputs "
        f"(theta_bar = {float(th) * 180 / math.pi:.6g} deg < theta* = "
        f"{ts_deg:.6g} deg), so no compact set around x_l is kept "
        f"and ISS with respect to x_l cannot hold; (35) itself may hold, and then a condition "
        f"Theorem 3 rests on fails",
        "obligation": "proofs/test_proof_impossibility.py::test_drift_below_threshold_continuous_and_euler",
    }
