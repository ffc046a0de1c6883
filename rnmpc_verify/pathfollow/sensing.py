"""Uncharted terrain under the sonar's finite field of view: which bumps of ``[world.unknown]`` the
design provably sees early enough to climb over (``pathfollow.sensing``).

The class (``[world.unknown]``): the seabed rises above the chart by a bump field b(x) with
0 <= b <= H and |b'| <= tan(alpha); wrecks and discs stay as charted. The terrain stays a graph
over x (no overhangs, no floating obstacles).

Symbols (per leg l; world x along track, heights up, v the vertical offset above the leg's line):

=====================  ==================================================  ====================
symbol                  meaning                                              from
=====================  ==================================================  ====================
theta_l, c_l            leg pitch, cos(theta_l)                               Eq. (1)
e_bar, h                corridor at samples; anytime h = e_bar + v_max dt     ``pathfollow.iss``
h', D'                  h / c_l, D / c_l with D = R + d_min                   (12)
m_l                     the chart's room beyond rho on leg l (the chart       ``terrain_clearance``
                        lies at v <= -h' - D' - m_l / c_l)
psi_c                   cruise pitch error bound: the terminal set's pitch    premise (below)
                        extent plus the largest change of leg pitch
beta, beta_low, dbeta   top and bottom of the fan from the body axis; step    ``[sonar]``
R_s, f_s, l_B           sonar range, rate, mounting offset                    ``[sonar]``, (24b)
u_lo, u_hi, w_bar, q    surge bounds, heave bound, pitch-rate bound           ``[limits]``
tau                     worst latency 1/f_s + dt (the next ping, then the     sampled plant
                        next control sample)
=====================  ==================================================  ====================

**Beam-gap lemma** (:func:`hidden_height`). Let the terrain be a graph, o the sonar above it, q0 a
solid point at horizontal distance X > 0 ahead of o in the direction phi_0, and phi_i <= phi_0 <=
phi_i + dbeta two adjacent beams. Beam i reaches x_q0 at a point below q0, which is solid (the
terrain is a graph), so it returns at range <= X / cos(phi_i), from a point whose height is at
least that of ray i at x_q0 when ray i descends relative to the leg -- at most
W(X) = X (tan(phi_i + dbeta) - tan(phi_i)) <= X sin(dbeta) / cos^2(|phi_0| + dbeta) below q0.
The terrain's slope never enters: between two beams a graph can hide only inside the wedge's
vertical width, whatever its slope (the brute-force test casts rays on random Lipschitz terrain).

**The watch.** At every ping the controller watches the line L = v_P - D' - Delta (Delta: the
descent allowance below) over the window X in [X_a, X_b] ahead of o, and escapes when a return lies
above L - W_max. By the lemma, terrain above L anywhere in the window sets it off; the window is
valid for every cruise pitch (a beam below the line's direction, the hit within range, the
wedge within W_max). Every point passes through a window (the window is longer than a ping's
advance v_max / f_s), and after its last watch the vehicle passes it within
T_pass = (X_a + v_max / f_s + l_B + D) / xdot_lo, descending at most r_d T_pass <= Delta, where
xdot_lo > 0 is the least forward speed and r_d = (u_hi sin psi_c + w_bar) / c_l the fastest
descent: so terrain the vehicle sees under or behind it stays D below it.

**The escape.** After the last quiet ping the vehicle holds the leg for tau, then pitches up at
q_bar to theta_bar - q_bar dt (the held inputs may stop one sample short of theta_bar) at surge
u_hi, under any |w| <= w_bar. Its lift Lambda(t) above its height at that ping is at least
-r_d min(t, tau) + G(t - tau) (the lift of the pitch-up from -psi_c, the worst start: the lift
rate grows with the pitch). Terrain ahead of the window rises at most at the relative slope
s = max(0, sigma_c + tan(alpha) - tan(theta_l)) (sigma_c: the chart's steepest rise where a bump
of height H can bring it above the watch line) from the watched line, and never above the chart
plus H <= the vehicle's line plus H - m_l / c_l. So every position keeps D (its line D' below it
clears the terrain within D ahead and behind) when

    F(t) = Lambda(t) - min(H - m_l / c_l, -Delta + s (xi(t) - lambda_0)^+) >= 0   for all t >= 0,

xi(t) the horizontal advance since the ping (<= v_max, then u_hi cos(theta_top) + w_bar sin(theta_bar)
in the climb), lambda_0 = X_b + l_B cos(Theta) - D the lead the window gives. The escape starts at a
sample (|e| <= e_bar) and its dip stays within the chart's room: G + v_max dt / c_l + m_l >= 0.
A leg with H <= m_l / c_l needs no sensing (the bumps cannot reach the corridor's keep-out).

Premises (not proved here; the first is measured on every monitored run, ``sim.monitor``'s
``cruise_pitch`` slack, the others are not): in cruise |psi| <= psi_c; the
frame of the watch is the leg's (on a leg switch the new leg's windows start afresh); the start
is not under a bump; and the escape's climb stays within its leg's reach (its length is listed).

alpha* is the largest slope whose class the claim holds for at the file's H (any height without
``[world.unknown]``), H* the largest height at the file's slope (any slope: steps, without it),
each found by bisection on exact verdicts: the certified end is proved by the kernel's terms (in
the condition's exact margins), the refuted end by an exact term < 0 (recorded).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from fractions import Fraction
from typing import Any

import numpy as np
import sympy as sp

from ..design import Design
from ..lambdified import lambdify
from ..theory.common import ReadingResult
from ..theory.condition import num
from ..theory.exact import exact_decimal, exact_deg
from ..theory.monotone import Monotone
from ..theory.units import MarginUnit
from . import terrain
from .condition import STRUCTURAL, ClosedFormCondition
from .conditions import ISS

__all__ = [
    "CONDITION_ID",
    "SensingInputs",
    "LegInput",
    "Term",
    "NoWindow",
    "ALLOWANCE_CAP",
    "hidden_height",
    "window",
    "windows",
    "descent",
    "escape_terms",
    "Plan",
    "plan",
    "bisect_slope",
    "bisect_height",
    "inputs",
    "cruise_pitch_bound",
    "analyse",
    "evaluate",
    "exact_margins",
    "SensingCondition",
    "CONDITION",
]

CONDITION_ID = "pathfollow.sensing"
_T = sp.Symbol("t", real=True)
#: bisection resolution of alpha* [deg] and of H* [relative]
SLOPE_STEP = sp.Rational(1, 100)
HEIGHT_STEP = sp.Rational(1, 100)
#: largest height searched for H* [m] (beyond it H* is reported as at least it)
HEIGHT_CAP = 2000


def _max(*args: Any) -> sp.Expr:
    # unevaluated: sympy's own Max compares symbolic trigonometric arguments (seconds each)
    return sp.Max(*args, evaluate=False)


def _min(*args: Any) -> sp.Expr:
    return sp.Min(*args, evaluate=False)


def _num(e: sp.Expr) -> sp.Expr:
    """``e`` with its exact constants as floats (lambdify would evaluate them one by one, slowly)."""
    if not isinstance(e, sp.Basic):
        return sp.Float(float(e))
    env: dict[Any, Any] = {r: sp.Float(float(r), 17) for r in e.atoms(sp.Rational) if not r.is_Integer}
    env[sp.pi] = sp.Float(math.pi, 17)
    return e.xreplace(env)


def hidden_height(x: float, phi0: float, dbeta: float) -> float:
    """W(X): how far below a solid point at horizontal distance X in direction phi0 [rad] the hit of
    the beam just below it may lie, at most: X sin(dbeta) / cos^2(|phi0| + dbeta) (the lemma)."""
    return x * math.sin(dbeta) / math.cos(abs(phi0) + dbeta) ** 2


@dataclass(frozen=True)
class LegInput:
    """What the sensing argument takes from the other conditions for one leg (exact)."""

    theta: sp.Expr  # theta_l
    room: sp.Rational  # m_l, a certified lower bound on the chart's room beyond rho [m]
    #: sigma_c per height class: the chart's steepest rise over the leg where a bump of height
    #: H can bring it above the watch line; ``rise_any`` the steepest anywhere on the leg
    rises: tuple[tuple[float, sp.Rational], ...]  # (depth below the corridor's keep-out, rise)
    rise_any: sp.Rational

    def sigma(self, height: sp.Expr | None, allowance: sp.Expr) -> sp.Rational:
        """sigma_c for bumps of height <= ``height`` (None: any height)."""
        if height is None:
            return self.rise_any
        cut = float(height) + float(allowance) + 1.0  # 1 m wider than exact: only more segments
        vals = [r for depth, r in self.rises if depth <= cut]
        return max(vals) if vals else sp.Integer(0)


@dataclass(frozen=True)
class SensingInputs:
    """The design's exact terms of the argument (module docstring), shared by every leg."""

    u_lo: sp.Expr
    u_hi: sp.Expr
    w: sp.Expr
    q: sp.Expr
    theta_bar: sp.Expr
    dt: sp.Expr
    rate: sp.Expr
    r_s: sp.Expr
    beta: sp.Expr
    beta_low: sp.Expr
    dbeta: sp.Expr
    l_b: sp.Expr
    d: sp.Expr  # R + d_min
    e_bar: sp.Expr
    psi_c: sp.Expr

    @property
    def v_max(self) -> sp.Expr:
        return sp.sqrt(self.u_hi**2 + self.w**2)

    @property
    def tau(self) -> sp.Expr:
        return 1 / self.rate + self.dt


@dataclass(frozen=True)
class Term:
    """One inequality of the argument: ``value >= 0`` (> 0 when strict), or its infimum over
    t in [0, ``until``] (``over``)."""

    label: str
    value: sp.Expr
    strict: bool = False
    until: sp.Expr | None = None

    def margin(self) -> Any:
        from ..theory.exact_terms import Margin

        over = None if self.until is None else (_T, sp.Integer(0), self.until)
        return Margin(self.value, self.strict, over, self.label)

    def floor(self, samples: int = 600) -> float:
        """The term's value (its least sampled value over the interval) in floats."""
        if self.until is None:
            return float(_num(self.value))
        f = lambdify(_T, _num(self.value), modules="numpy")
        end = float(_num(self.until))
        ts = np.concatenate([np.linspace(0.0, end, samples), np.geomspace(1e-6, max(end, 1e-6), 200)])
        vals = np.asarray(f(ts), dtype=float) * np.ones_like(ts)
        return float(np.min(vals))

    def holds(self) -> bool:
        x = self.floor()
        return x > 0 if self.strict else x >= 0


def _up(x: float, digits: int = 6) -> sp.Rational:
    """A rational >= x (a few units of 10^-digits above)."""
    return sp.Rational(math.ceil(x * 10**digits) + 1, 10**digits)


def _down(x: float, digits: int = 6) -> sp.Rational:
    return sp.Rational(math.floor(x * 10**digits) - 1, 10**digits)


#: cruise pitch bins: the watch of a ping depends on its pitch (nose up: the fan's lower edge is
#: shallow; nose down: the vehicle may descend fast, but the fan then looks under it)
BINS = 4
_S = sp.Symbol("s_rel", real=True)  # the terrain's relative slope (the class's alpha enters here)
_H = sp.Symbol("h_class", real=True)  # the class height H


@dataclass(frozen=True)
class Window:
    """The watch of one leg at a ping whose pitch error lies in [phi_a, phi_b]: descent allowance
    Delta, window [X_a, X_b] ahead of the sonar, the trigger's offset W_max below the watch
    line (the fan looks down or behind when ``steep``), and the terms that make it valid."""

    phi_a: sp.Expr
    phi_b: sp.Expr
    allowance: sp.Expr
    x_a: sp.Expr
    x_b: sp.Expr
    w_max: sp.Expr
    steep: bool = False
    terms: tuple[Term, ...] = ()


# The argument's expressions are built once over symbols (the generic design below) and bound to
# a design's exact values (the terms the kernel settles) or to floats (lambdified once, for the
# bisections): sympy would otherwise rebuild and re-evaluate them for every leg and probe.
_G = SensingInputs(*(sp.Symbol(f"g_{n}", real=True) for n in SensingInputs.__dataclass_fields__))
_GL = LegInput(sp.Symbol("g_theta", real=True), sp.Symbol("g_room", real=True), (), sp.Integer(0))
_GW = Window(
    *(sp.Symbol(f"g_{n}", real=True) for n in ("phi_a", "phi_b", "allowance", "x_a", "x_b", "w_max"))
)
_ARGS = (
    _T,
    _S,
    _H,
    *(getattr(_G, n) for n in SensingInputs.__dataclass_fields__),
    _GL.theta,
    _GL.room,
    _GW.phi_a,
    _GW.phi_b,
    _GW.allowance,
    _GW.x_a,
    _GW.x_b,
    _GW.w_max,
)


def _env(s: SensingInputs, leg: LegInput, win: Window | None) -> dict[sp.Symbol, Any]:
    out: dict[sp.Symbol, Any] = {getattr(_G, n): getattr(s, n) for n in SensingInputs.__dataclass_fields__}
    out[_GL.theta], out[_GL.room] = leg.theta, leg.room
    if win is not None:
        for n in ("phi_a", "phi_b", "allowance", "x_a", "x_b", "w_max"):
            out[getattr(_GW, n)] = getattr(win, n)
    return out


def _floats(env: dict[sp.Symbol, Any]) -> list[float]:
    return [float(env.get(a, 0.0)) for a in _ARGS[3:]]


class _Fn:
    """A generic expression lambdified once: f(t, s_rel, h_class, *env floats)."""

    def __init__(self, e: sp.Expr) -> None:
        self.f = lambdify(_ARGS, e, modules="numpy")

    def __call__(self, t: Any, slope: float, height: float, env: list[float]) -> Any:
        return self.f(t, slope, height, *env)


def _rates(s: SensingInputs, leg: LegInput) -> dict[str, sp.Expr]:
    c = sp.cos(leg.theta)
    big = _min(s.theta_bar, sp.Abs(leg.theta) + s.psi_c)  # the largest |theta| in cruise
    return {
        "c": c,
        "xdot_lo": _min(
            s.u_lo * sp.cos(big) - s.w * sp.sin(big), s.u_hi * sp.cos(s.theta_bar) - s.w * sp.sin(s.theta_bar)
        ),
        "big": big,
    }


def descent(s: SensingInputs, c: sp.Expr, phi_a: sp.Expr, t: sp.Expr) -> sp.Expr:
    """The most the vehicle descends (relative to the leg) in time t from a pitch error >= phi_a
    (it may pitch down at q_bar to -psi_c): int (u_hi sin(nose-down) + w_bar) / c_l."""
    t0 = _max(0, phi_a / s.q)
    t1 = (phi_a + s.psi_c) / s.q
    tm = _min(_max(t, t0), t1)
    nose = (sp.cos(s.q * t0 - phi_a) - sp.cos(s.q * tm - phi_a)) / s.q + sp.sin(s.psi_c) * _max(0, t - t1)
    return (s.w * t + s.u_hi * nose) / c


def _lift(s: SensingInputs, leg: LegInput, phi_a: sp.Expr) -> dict[str, sp.Expr]:
    """The escape after a quiet ping at pitch error >= phi_a (module docstring): its lift
    Lambda(t) above the ping's height, its advance xi(t), and the pieces they are made of."""
    c = sp.cos(leg.theta)
    top = s.theta_bar - leg.theta - s.q * s.dt  # the climb pitch relative to the leg (sampled)
    tau = s.tau
    start = _max(-s.psi_c, phi_a - s.q * tau)  # the pitch when the escape starts, at least
    t_r = (top - start) / s.q
    u, w = s.u_hi, s.w

    def g1(x: sp.Expr) -> sp.Expr:
        ph = start + s.q * x
        return (u * (sp.cos(start) - sp.cos(ph)) - w * (sp.sin(ph) - sp.sin(start))) / (s.q * c)

    r_c = (u * sp.sin(top) - w * sp.cos(top)) / c
    sl = _max(_T - tau, 0)
    lift = -descent(s, c, phi_a, _min(_T, tau)) + g1(_min(sl, t_r)) + r_c * _max(sl - t_r, 0)
    x_climb = u * sp.cos(s.theta_bar - s.q * s.dt) + w * sp.sin(s.theta_bar)
    adv = s.v_max * _min(_T, tau + t_r) + x_climb * _max(_T - tau - t_r, 0)
    return {"lift": lift, "advance": adv, "r_c": r_c, "t_r": t_r, "x_climb": x_climb, "g1": g1(_T), "c": c}


_GEN: dict[str, Any] = {}


def _generic(name: str) -> Any:
    """The generic expressions (and their lambdified forms), built on first use."""
    if name not in _GEN:
        if name == "descent":
            e = descent(_G, sp.cos(_GL.theta), _GW.phi_a, _T)
            _GEN[name] = _Fn(e)
        elif name == "lift":
            _GEN[name] = _Fn(_lift(_G, _GL, _GW.phi_a)["lift"])
        elif name in ("window", "window_steep"):
            ts = _window_terms(_G, _GL, replace(_GW, steep=name == "window_steep"))
            _GEN[name] = [(t, _Fn(t.value), None if t.until is None else _Fn(t.until)) for t in ts]
        else:
            any_height, steps = name.split("/")[1:]
            ts = escape_terms(_G, _GL, _GW, any_height == "1", steps == "1")
            _GEN[name] = [(t, _Fn(t.value), None if t.until is None else _Fn(t.until)) for t in ts]
    return _GEN[name]


def _window_terms(s: SensingInputs, leg: LegInput, win: Window) -> list[Term]:
    c = sp.cos(leg.theta)
    xdot = _rates(s, leg)["xdot_lo"]
    b_of = lambda ph: s.d / c + win.allowance + s.l_b * sp.sin(ph) / c  # noqa: E731
    span = win.x_b - win.x_a
    terms = [
        Term("progress: the least forward speed xdot_lo > 0", xdot, strict=True),
        Term(
            "the lift rate grows with the pitch: u_hi cos(psi_c) - w_bar sin(psi_c) > 0",
            s.u_hi * sp.cos(s.psi_c) - s.w * sp.sin(s.psi_c),
            strict=True,
        ),
        Term("the watch line lies below the sonar: b_lo > 0", b_of(win.phi_a), strict=True),
        Term("a beam above the watch line's direction: beta - psi_c > 0", s.beta - s.psi_c, strict=True),
        Term(
            "the window is longer than a ping's advance: X_b - X_a - v_max / f_s >= 0",
            span - s.v_max / s.rate,
        ),
        Term(
            "descent allowance: Delta >= descent((X_a + v_max / f_s + l_B + D) / xdot_lo)",
            win.allowance - descent(s, c, win.phi_a, (win.x_a + s.v_max / s.rate + s.l_b + s.d) / xdot),
        ),
        Term("the window starts ahead of the sonar: X_a > 0", win.x_a, strict=True),
    ]
    if win.steep:
        terms.append(
            Term(
                "the fan's lowest beam points down or behind",
                -sp.pi / 2 - (leg.theta + win.phi_b - s.beta_low),
            )
        )
    else:
        terms.append(
            Term(
                "the fan's lowest beam reaches the watch line at X_a",
                sp.atan(sp.tan(leg.theta) - b_of(win.phi_b) / win.x_a) - leg.theta - win.phi_b + s.beta_low,
            )
        )
    for ph, name in ((win.phi_a, "b_lo"), (win.phi_b, "b_hi")):
        ang = sp.atan(sp.tan(leg.theta) - b_of(ph) / (win.x_a + _T))  # X = X_a + t over the window
        terms.append(
            Term(
                f"the lower beam's hit within range over the window ({name})",
                s.r_s * sp.cos(sp.Abs(ang) + s.dbeta) - (win.x_a + _T),
                strict=True,
                until=span,
            )
        )
        terms.append(
            Term(
                f"the wedge between beams within W_max over the window ({name})",
                win.w_max * sp.cos(sp.Abs(ang) + s.dbeta) ** 2 - (win.x_a + _T) * sp.sin(s.dbeta),
                until=span,
            )
        )
    return terms


def _bind(rows: list[tuple[Term, Any, Any]], env: dict[sp.Symbol, Any], prefix: str) -> list[Term]:
    """The generic terms with a design's exact values."""
    return [
        Term(
            prefix + t.label,
            t.value.xreplace(env),
            t.strict,
            None if t.until is None else t.until.xreplace(env),
        )
        for t, _, _ in rows
    ]


def _rows_fail(
    rows: list[tuple[Term, Any, Any]], slope: float, height: float, env: list[float]
) -> tuple[int, float] | None:
    """(index, where) of the first term the floats find false (sampled over its interval: the
    least sample's t), or None."""
    for i, (t, f, until) in enumerate(rows):
        at = 0.0
        if until is None:
            x = float(f(0.0, slope, height, env))
        else:
            end = max(float(until(0.0, slope, height, env)), 0.0)
            ts = np.concatenate([np.linspace(0.0, end, 800), np.geomspace(1e-7, max(end, 1e-6), 60)])
            ts = ts[ts <= end]
            vals = np.asarray(f(ts, slope, height, env), dtype=float) * np.ones_like(ts)
            x, at = float(np.min(vals)), float(ts[int(np.argmin(vals))])
        if not (x > 0 if t.strict else x >= 0):
            return i, at
    return None


def _rows_hold(
    rows: list[tuple[Term, Any, Any]], slope: float, height: float, env: list[float]
) -> str | None:
    """The label of the first term the floats find false, or None."""
    got = _rows_fail(rows, slope, height, env)
    return None if got is None else rows[got[0]][0].label


def _witness(term: Term, at: float) -> Term:
    """A failing term's value at one point (a constant: the kernel proves its sign exactly)."""
    if term.until is None:
        return term
    t = sp.Rational(at).limit_denominator(10**6)
    return Term(f"{term.label}, at t = {float(t):.6g}", term.value.xreplace({_T: t}), term.strict)


@dataclass(frozen=True)
class NoWindow:
    """Why a pitch bin of a leg has no watch, with the exact term that says so (its value
    < 0 or = 0 where the reason is proved; a term that holds where only the float search gave up)."""

    reason: str
    term: Term


#: the descent allowance the watch may need at most [m] (beyond it: no window)
ALLOWANCE_CAP = 1e4


def _no_window(s: SensingInputs, leg: LegInput, phi_b: sp.Expr, why: str, xf: float, k: float) -> NoWindow:
    """The reason and its exact term: no progress, a fan that does not look below the leg's
    direction, or a descent allowance that does not converge (the vehicle sinks, relative to the
    leg, faster than it advances times how steeply the fan looks down ahead of it)."""
    rates = _rates(s, leg)
    xdot = rates["xdot_lo"]
    if why == "progress":
        return NoWindow(
            f"no forward progress (least forward speed xdot_lo = {xf:.4g} m/s: the sonar cannot see "
            "under the vehicle, so the vehicle must keep moving past what it saw)",
            Term("progress: the least forward speed xdot_lo > 0", xdot, strict=True),
        )
    edge = leg.theta + phi_b - s.beta_low
    # sin/cos, not tan: sympy writes tan(x - pi/2) as -cot(x), which the kernel's grammar has not
    k_exact = sp.tan(leg.theta) - sp.sin(edge) / sp.cos(edge)
    if why == "fan":
        return NoWindow(
            f"the fan's lowest beam does not look below the leg's direction (k = {k:.4g})",
            Term(
                "the fan's lowest beam looks below the leg: k = tan(theta_l) - tan(edge) > 0",
                k_exact,
                strict=True,
            ),
        )
    r_d = (s.w + s.u_hi * sp.sin(s.psi_c)) / rates["c"]
    r_f = float(_num(r_d))
    return NoWindow(
        f"the descent allowance does not converge below {ALLOWANCE_CAP:g} m: the vehicle may sink "
        f"r_d = (w_bar + u_hi sin psi_c) / c_l = {r_f:.4g} m/s relative to the leg while it advances "
        f"at least xdot_lo = {xf:.4g} m/s, and the fan's lowest beam looks k = {k:.4g} m down per "
        f"m ahead (k xdot_lo - r_d = {k * xf - r_f:.4g} m/s; psi_c = {math.degrees(float(s.psi_c)):.4g} deg)",
        Term("the descent allowance converges: k xdot_lo - r_d > 0", k_exact * xdot - r_d, strict=True),
    )


def window(s: SensingInputs, leg: LegInput, phi_a: sp.Rational, phi_b: sp.Rational) -> Window | NoWindow:
    """The leg's watch for pings in the pitch bin (floats choose Delta, X_a, X_b, W_max; the
    terms state them exactly); :class:`NoWindow` where none exists (no forward progress, a fan
    that does not look below the leg, or a descent allowance that does not converge)."""
    env0 = _env(s, leg, Window(phi_a, phi_b, sp.Integer(0), sp.Integer(0), sp.Integer(0), sp.Integer(0)))
    fl = _floats(env0)
    r = {k: float(v.xreplace(_env(s, leg, None))) for k, v in _rates(_G, _GL).items()}
    cf, xf = r["c"], r["xdot_lo"]
    th = float(leg.theta)
    dp = float(s.d) / cf
    lb, vmax, rate, d = float(s.l_b), float(s.v_max), float(s.rate), float(s.d)
    edge = th + float(phi_b) - float(s.beta_low)  # the fan's lowest beam (world) at the bin's top
    if not (xf > 0):
        return _no_window(s, leg, phi_b, "progress", xf, math.nan)
    steep = edge <= -math.pi / 2 - 1e-9  # the fan looks straight down or behind: no lower limit
    k = math.inf if steep else math.tan(th) - math.tan(edge)
    if not (k > 0):
        return _no_window(s, leg, phi_b, "fan", xf, k)
    desc, lift = _generic("descent"), _generic("lift")
    sb, sa = math.sin(float(phi_b)), math.sin(float(phi_a))
    delta = 0.0
    for _ in range(400):  # Delta = descent(T_pass(X_a(Delta))): iterate to the fixed point
        x_a = 0.5 if steep else (dp + delta + lb * sb / cf) / k
        new = float(desc((x_a + vmax / rate + lb + d) / xf, 0.0, 0.0, fl))
        if abs(new - delta) < 1e-9:
            break
        delta = new
        if delta > ALLOWANCE_CAP:
            return _no_window(s, leg, phi_b, "allowance", xf, k)
    # the watch line lies at least as deep as the escape's own dip below the ping's height, so
    # the escape never needs more than the watch saw (a nose-down ping watches deeper)
    dip = -min(0.0, float(np.min(lift(np.linspace(0.0, 60.0, 3000), 0.0, 0.0, fl))))
    allowance = _up(max(delta, dip) * 1.001 + 1e-3)
    b_hi = dp + float(allowance) + lb * sb / cf
    b_lo = dp + float(allowance) + lb * sa / cf
    x_a_q = sp.Rational(1, 2) if steep else _up(b_hi / k * (1 + 1e-6))

    def phi0(x: float, b: float) -> float:
        return math.atan(math.tan(th) - b / x)

    def in_range(x: float) -> bool:
        return all(float(s.r_s) * math.cos(abs(phi0(x, b)) + float(s.dbeta)) - x > 0 for b in (b_lo, b_hi))

    lo, hi = float(x_a_q), float(s.r_s)
    if not in_range(lo):
        x_b = x_a_q  # an empty window: its terms say why
    else:
        for _ in range(80):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if in_range(mid) else (lo, mid)
        x_b = max(_down(lo * (1 - 1e-6)), x_a_q)
    xs = np.linspace(float(x_a_q), float(x_b), 400)
    w_f = max(hidden_height(x, phi0(x, b), float(s.dbeta)) for x in xs for b in (b_lo, b_hi))
    w_max = _up(w_f * 1.001 + 1e-6)
    win = Window(phi_a, phi_b, allowance, x_a_q, x_b, w_max, steep)
    rows = _generic("window_steep" if steep else "window")
    pa = f"pitch [{math.degrees(float(phi_a)):.3g}, {math.degrees(float(phi_b)):.3g}] deg: "
    return replace(win, terms=tuple(_bind(rows, _env(s, leg, win), pa)))


def window_holds(s: SensingInputs, leg: LegInput, win: Window) -> str | None:
    """The first of the window's terms the floats find false, or None."""
    rows = _generic("window_steep" if win.steep else "window")
    return _rows_hold(rows, 0.0, 0.0, _floats(_env(s, leg, win)))


def windows(s: SensingInputs, leg: LegInput) -> tuple[Window, ...] | tuple[sp.Expr, sp.Expr, NoWindow]:
    """The leg's watch for each cruise pitch bin; (bin's ends, why) for the first bin with none."""
    edges = [-s.psi_c + 2 * s.psi_c * sp.Rational(k, BINS) for k in range(BINS + 1)]
    out = []
    for a, b in zip(edges, edges[1:], strict=False):
        w = window(s, leg, a, b)
        if isinstance(w, NoWindow):
            return a, b, w
        out.append(w)
    return tuple(out)


def escape_terms(s: SensingInputs, leg: LegInput, win: Window, any_height: bool, steps: bool) -> list[Term]:
    """The escape's terms after a quiet ping in ``win``'s pitch bin, in s_rel and h_class."""
    e = _lift(s, leg, win.phi_a)
    c, tau, t_r, r_c, x_climb = e["c"], s.tau, e["t_r"], e["r_c"], e["x_climb"]
    room = leg.room / c
    lift, adv = e["lift"], e["advance"]
    lam0 = win.x_b + s.l_b * sp.cos(_rates(s, leg)["big"]) - s.d
    terms = [
        Term("the climb gains height: r_c > 0", r_c, strict=True),
        Term(
            "the escape's dip within the chart's room: G + v_max dt / c_l + m_l >= 0",
            e["g1"] + s.v_max * s.dt / c + leg.room,
            until=t_r,
        ),
    ]
    if steps:  # any slope: -Delta before the onset, H - m' after it
        t_on = _max(lam0, 0) / s.v_max  # the advance stays below lambda_0 before it
        end = _max(tau + t_r, t_on)
        terms += [
            Term("before the onset: Lambda + Delta >= 0", lift + win.allowance, until=t_on),
            Term(
                "after the onset: Lambda - (H - m_l / c_l) >= 0",
                (lift - (_H - room)).xreplace({_T: _T + t_on}),
                until=end - t_on,
            ),
        ]
        return terms
    rise = -win.allowance + _S * _max(adv - lam0, 0)
    if any_height:
        end = tau + t_r + _max(lam0, 0) / _min(s.v_max, x_climb)
        terms.append(Term("the climb outruns the slope: r_c - s x_climb >= 0", r_c - _S * x_climb))
        req = rise
    else:
        cap = _max(lam0, 0) + (_H - room + win.allowance) / _max(_S, sp.Rational(1, 10**6))
        end = tau + t_r + cap / s.v_max + _max(0, cap - s.v_max * (tau + t_r)) / x_climb
        req = _min(_H - room, rise)
    terms.append(Term("every position keeps D: F(t) = Lambda - requirement >= 0", lift - req, until=end))
    return terms


@dataclass
class Plan:
    """Every leg's watch and escape structure, for the bisections (floats) and the exact terms."""

    s: SensingInputs
    legs: tuple[LegInput, ...]
    wins: tuple[tuple[Window, ...], ...]
    _env: dict[tuple[int, int], tuple[dict[sp.Symbol, Any], list[float]]] = field(default_factory=dict)
    _sigma: dict[tuple[int, float | None], tuple[float, float]] = field(default_factory=dict)

    def env(self, j: int, k: int) -> tuple[dict[sp.Symbol, Any], list[float]]:
        if (j, k) not in self._env:
            e = _env(self.s, self.legs[j], self.wins[j][k])
            self._env[(j, k)] = (e, _floats(e))
        return self._env[(j, k)]

    def slope_of(self, j: int, tan_alpha: sp.Expr, height: sp.Expr | None) -> sp.Expr:
        leg = self.legs[j]
        sigma = leg.sigma(height, max(w.allowance for w in self.wins[j]))
        return _max(0, sigma + tan_alpha - sp.tan(leg.theta))

    def slope_float(self, j: int, tan_alpha: float, height: float | None) -> float:
        key = (j, height)
        if key not in self._sigma:
            leg = self.legs[j]
            h = None if height is None else sp.Float(height)
            sig = leg.sigma(h, max(w.allowance for w in self.wins[j]))
            self._sigma[key] = (float(sig), math.tan(float(leg.theta)))
        sig, tl = self._sigma[key]
        return max(0.0, sig + tan_alpha - tl)

    def failing(self, tan_alpha: float | None, height: float | None) -> str | None:
        """The first term the floats find false for the class (None: any slope / any height)."""
        rows = _generic(f"escape/{int(height is None)}/{int(tan_alpha is None)}")
        for j, leg in enumerate(self.legs):
            if height is not None and height <= float(leg.room):
                continue
            sl = 0.0 if tan_alpha is None else self.slope_float(j, tan_alpha, height)
            for k in range(len(self.wins[j])):
                bad = _rows_hold(rows, sl, 0.0 if height is None else float(height), self.env(j, k)[1])
                if bad is not None:
                    return f"leg {j}, bin {k}: {bad}"
        return None

    def holds(self, tan_alpha: float | None, height: float | None) -> bool:
        return self.failing(tan_alpha, height) is None

    def witness(self, tan_alpha: sp.Expr | None, height: sp.Expr | None, tag: str = "") -> Term | None:
        """The exact value of the first term the floats find false, at the point they found."""
        rows = _generic(f"escape/{int(height is None)}/{int(tan_alpha is None)}")
        ta = None if tan_alpha is None else float(tan_alpha)
        hf = None if height is None else float(height)
        for j, leg in enumerate(self.legs):
            if hf is not None and hf <= float(leg.room):
                continue
            sl = 0.0 if ta is None else self.slope_float(j, ta, hf)
            for k, w in enumerate(self.wins[j]):
                got = _rows_fail(rows, sl, 0.0 if hf is None else hf, self.env(j, k)[1])
                if got is None:
                    continue
                extra: dict[sp.Symbol, Any] = {}
                if tan_alpha is not None:
                    extra[_S] = self.slope_of(j, tan_alpha, height)
                if height is not None:
                    extra[_H] = height
                pa = f"{tag}leg {j}: pitch from {math.degrees(float(w.phi_a)):.3g} deg: "
                bound = _bind([rows[got[0]]], {**self.env(j, k)[0], **extra}, pa)[0]
                return _witness(bound, got[1])
        return None

    def terms(self, tan_alpha: sp.Expr | None, height: sp.Expr | None, tag: str = "") -> list[Term]:
        """The exact terms of the class (tan alpha, H); None: any slope / any height."""
        out: list[Term] = []
        rows = _generic(f"escape/{int(height is None)}/{int(tan_alpha is None)}")
        for j, leg in enumerate(self.legs):
            if height is not None and sp.Rational(height) <= leg.room:
                lab = f"{tag}leg {j}: H <= m_l: the bumps cannot reach the corridor's keep-out"
                out.append(Term(lab, leg.room - height))
                continue
            extra: dict[sp.Symbol, Any] = {}
            if tan_alpha is not None:
                extra[_S] = self.slope_of(j, tan_alpha, height)
            if height is not None:
                extra[_H] = height
            for k, w in enumerate(self.wins[j]):
                env = {**self.env(j, k)[0], **extra}
                lo, hi = math.degrees(float(w.phi_a)), math.degrees(float(w.phi_b))
                out += _bind(rows, env, f"{tag}leg {j}: pitch [{lo:.3g}, {hi:.3g}] deg: ")
        return out


def plan(s: SensingInputs, legs: tuple[LegInput, ...]) -> Plan | tuple[int, str, Term]:
    """The plan, or (leg, why, the exact term) where a pitch bin of a leg has no watch."""
    wins = []
    for j, leg in enumerate(legs):
        ws = windows(s, leg)
        if isinstance(ws[-1], NoWindow):
            a, b, no = ws
            lo, hi = math.degrees(float(a)), math.degrees(float(b))
            term = no.term
            label = f"leg {j}, pitch error [{lo:.3g}, {hi:.3g}] deg: {term.label}"
            return j, f"pitch error [{lo:.3g}, {hi:.3g}] deg: {no.reason}", replace(term, label=label)
        wins.append(ws)
    return Plan(s, legs, tuple(wins))


def _tan_deg(a: sp.Rational) -> sp.Expr:
    return sp.tan(a * sp.pi / 180)


@dataclass(frozen=True)
class Bisection:
    """alpha* or H*: the certified end (its class holds), the refuted end (it does not), in the
    parameter's unit; None where even the smallest class fails (or no largest one is below the cap)."""

    certified: sp.Rational | None
    refuted: sp.Rational | None
    steps: tuple[tuple[str, str], ...]  # (value, verdict) of each probe

    def to_json(self) -> dict[str, Any]:
        return {
            "certified": None if self.certified is None else float(self.certified),
            "refuted": None if self.refuted is None else float(self.refuted),
            "probes": [list(p) for p in self.steps],
        }


def bisect_slope(p: Plan, height: sp.Expr | None) -> Bisection:
    """alpha* [deg] at the class height (None: any height), on the floats' verdicts (each end is
    then stated exactly by :meth:`Plan.terms`)."""
    steps: list[tuple[str, str]] = []

    def ok(a: sp.Rational) -> bool:
        v = p.holds(math.tan(math.radians(float(a))), None if height is None else float(height))
        steps.append((str(a), "holds" if v else "fails"))
        return v

    lo, hi = SLOPE_STEP, sp.Rational(8999, 100)
    if not ok(lo):
        return Bisection(None, lo, tuple(steps))
    if ok(hi):
        return Bisection(hi, None, tuple(steps))
    while hi - lo > SLOPE_STEP:
        mid = sp.Rational(math.floor(float(lo + hi) * 50), 100)
        mid = max(mid, lo + SLOPE_STEP)
        if ok(mid):
            lo = mid
        else:
            hi = mid
    return Bisection(lo, hi, tuple(steps))


def bisect_height(p: Plan, tan_alpha: sp.Expr | None) -> Bisection:
    """H* [m] at the class slope (None: any slope, steps), as :func:`bisect_slope`."""
    steps: list[tuple[str, str]] = []
    ta = None if tan_alpha is None else float(tan_alpha)

    def ok(h: sp.Rational) -> bool:
        v = p.holds(ta, float(h))
        steps.append((str(h), "holds" if v else "fails"))
        return v

    lo, hi = sp.Rational(0), sp.Rational(HEIGHT_CAP)
    if ok(hi):
        return Bisection(hi, None, tuple(steps))
    while hi - lo > max(HEIGHT_STEP, HEIGHT_STEP * lo / 10):
        mid = sp.Rational(math.floor(float(lo + hi) * 50), 100)
        if mid <= lo:
            break
        if ok(mid):
            lo = mid
        else:
            hi = mid
    return Bisection(lo if lo > 0 else None, hi, tuple(steps))


# --------------------------------------------------------------------------- from the design


def _rises(
    design: Design, j: int, reach: tuple[float, float], floor: float
) -> tuple[tuple[tuple[float, sp.Rational], ...], sp.Rational]:
    """(depth of each rising chart segment below the keep-out floor, its rise), and the steepest
    rise anywhere, over leg j's x-range widened by its reach and D (exact rises of the floats)."""
    from ..sim.world import make_world
    from .terrain import leg_points

    world = make_world(design)
    pts = leg_points(design)
    (x0, z0), (x1, z1) = pts[j], pts[j + 1]
    d = design.vehicle.collision_radius + design.mpc.safe_distance
    lo, hi = x0 - reach[0] - d - 1.0, x1 + reach[1] + d + 1.0
    xs, zs = world.seabed_x, world.seabed_z
    i0 = max(0, int(np.searchsorted(xs, lo)) - 1)
    i1 = min(len(xs) - 1, int(np.searchsorted(xs, hi)) + 1)
    slope = (z1 - z0) / (x1 - x0)
    out: list[tuple[float, sp.Rational]] = []
    best = sp.Integer(0)
    for i in range(i0, i1):
        rise = (Fraction(float(zs[i])) - Fraction(float(zs[i + 1]))) / (
            Fraction(float(xs[i + 1])) - Fraction(float(xs[i]))
        )
        r = sp.Rational(rise.numerator, rise.denominator)
        # heights above the leg line (up): the chart's offset at the segment's higher end
        v = max(-(float(zs[k]) - (z0 + slope * (float(xs[k]) - x0))) for k in (i, i + 1))
        out.append((floor - v, r))  # how far below the keep-out floor it lies
        best = max(best, r)
    return tuple(out), best


def cruise_pitch_bound(design: Design) -> sp.Rational | None:
    """psi_c [rad], premise 1: the terminal set's pitch extent plus the largest change of leg
    pitch, rounded up to 6 digits (None: no terminal ingredients). The run monitor measures it on
    every run (``sim.monitor``'s ``cruise_pitch`` slack)."""
    from .conditions import terminal

    t = terminal(design)
    if t.ingredients is None:
        return None
    pitches = design.mission.reference_pitches()
    turn = max((abs(b - a) for a, b in zip(pitches, pitches[1:], strict=False)), default=0.0)
    return _up(t.ingredients.extents[1] + turn)


def inputs(design: Design, reading: str) -> tuple[SensingInputs, tuple[LegInput, ...], list[Any]] | str:
    """The exact inputs, the legs and the terrain room's own terms; or why there are none."""
    from .terrain import _clearance_of, reach, unbounded

    psi_c = cruise_pitch_bound(design)
    if psi_c is None:
        return "no terminal ingredients (pathfollow.terminal_ingredients)"
    e_bar, cl, sw = _clearance_of(design, reading)
    if cl is None or sw is None or not math.isfinite(e_bar):
        return "no corridor or leg plan to bound the positions by (pathfollow.terrain_clearance)"
    why = unbounded(design, e_bar, sw)
    if why is not None:
        return why
    lim, son, raw = design.limits, design.sonar, design.raw
    pitches = design.mission.reference_pitches()
    n = design.beam_count
    beta = exact_deg(raw["sonar"]["half_swath_deg"])
    dbeta = exact_deg(raw["sonar"]["beam_step_deg"])
    s = SensingInputs(
        u_lo=exact_decimal(lim.surge_min),
        u_hi=exact_decimal(lim.surge_max),
        w=exact_decimal(lim.heave_max),
        q=exact_deg(raw["limits"]["pitch_rate_max_deg"]),
        theta_bar=exact_deg(raw["limits"]["pitch_max_deg"]),
        dt=exact_decimal(design.mpc.dt),
        rate=exact_decimal(son.rate_hz),
        r_s=exact_decimal(son.range),
        beta=beta,
        beta_low=(n - 1) * dbeta - beta,
        dbeta=dbeta,
        l_b=exact_decimal(design.vehicle.sonar_offset),
        d=exact_decimal(design.vehicle.collision_radius) + exact_decimal(design.mpc.safe_distance),
        e_bar=sp.Rational(float(e_bar)),
        psi_c=psi_c,
    )
    v_max = math.hypot(lim.surge_max, lim.heave_max)
    h = e_bar + v_max * design.mpc.dt
    legs = []
    room_terms = []
    reaches = reach(design, e_bar, sw)
    for j, m in enumerate(cl.floats()):
        room = max(sp.Integer(0), _down(max(m, 0.0)))
        room_terms += [
            Term(f"leg {j}: the chart's room beyond rho >= m_l = {float(room):g} m", mg - room)
            for mg in cl.leg_margins(j)
        ]
        th = pitches[j]
        pts = design.mission
        p0 = ([design.mission.start[:2], *pts.waypoints])[j]
        p1 = pts.waypoints[j]
        theta = -sp.atan(
            (exact_decimal(p1[1]) - exact_decimal(p0[1])) / (exact_decimal(p1[0]) - exact_decimal(p0[0]))
        )
        floor = -(h + design.vehicle.collision_radius + design.mpc.safe_distance) / math.cos(th)
        rises, best = _rises(design, j, reaches[j], floor)
        legs.append(LegInput(theta, room, rises, best))
    return s, tuple(legs), room_terms


# --------------------------------------------------------------------------- the condition


@dataclass(frozen=True)
class Analysis:
    """Everything :func:`evaluate` and :func:`exact_margins` report for one design and reading."""

    blocking: str | None
    geometry: tuple[Term, ...]  # the terrain room's terms and every leg's window terms
    claim: tuple[Term, ...] | None  # the file's class (None: no [world.unknown])
    slope: Bisection | None  # alpha* [deg]
    height: Bisection | None  # H* [m]
    plan: Plan | None
    inputs: SensingInputs | None
    end_terms: tuple[Term, ...]  # the certified ends' terms
    claim_ok: bool = False  # the floats' verdict on the file's class
    #: the refuted ends' exact violations: {"term", "sign"} (sign -1: proved; None: not settled)
    refuted: dict[str, dict[str, Any]] = field(default_factory=dict)


_SEEN: dict[str, Analysis] = {}


def _refutation(term: Term | None) -> dict[str, Any]:
    """The refuted end's violated term and the sign the kernel proves for it."""
    from ..kernel.margins import Term as KTerm
    from ..kernel.margins import term_sign

    if term is None:
        return {"term": None, "sign": None}
    return {"term": term.label, "sign": term_sign(KTerm(term.value, term.strict, None, term.label))}


def _class(design: Design) -> tuple[sp.Expr | None, sp.Expr | None]:
    """(tan alpha, H) of [world.unknown], exactly; (None, None) without it."""
    raw_un = design.raw.get("world", {}).get("unknown")
    if design.world.unknown is None or raw_un is None:
        return None, None
    return sp.tan(exact_deg(raw_un["max_slope_deg"])), exact_decimal(raw_un["max_height"])


def analyse(design: Design, reading: str) -> Analysis:
    key = repr(design.raw_toml) + reading
    if key in _SEEN:
        return _SEEN[key]
    if len(_SEEN) > 16:
        _SEEN.clear()
    got = inputs(design, reading)
    if isinstance(got, str):
        res = Analysis(got, (), None, None, None, None, None, ())
        _SEEN[key] = res
        return res
    s, legs, room_terms = got
    ta, hh = _class(design)
    raw_un = design.raw.get("world", {}).get("unknown") or {}
    p = plan(s, legs)
    if not isinstance(p, Plan):
        j, reason, term = p
        why = f"leg {j}: no watch: {reason}"
        res = Analysis(why, (*room_terms, term), None if ta is None else (), None, None, None, s, ())
        _SEEN[key] = res
        return res
    geometry = list(room_terms)
    blocking = next((t.label for t in room_terms if not t.holds()), None)
    for j, ws in enumerate(p.wins):
        for w in ws:
            geometry += [Term(f"leg {j}: {t.label}", t.value, t.strict, t.until) for t in w.terms]
            rows = _generic("window_steep" if w.steep else "window")
            got_bad = _rows_fail(rows, 0.0, 0.0, _floats(_env(s, legs[j], w)))
            if blocking is None and got_bad is not None:
                lab = rows[got_bad[0]][0].label
                blocking = f"leg {j}, pitch error from {math.degrees(float(w.phi_a)):.3g} deg: {lab}"
                bound = _bind([rows[got_bad[0]]], _env(s, legs[j], w), f"leg {j}: ")[0]
                geometry.insert(0, _witness(bound, got_bad[1]))  # first: the kernel settles it at once
    claim: tuple[Term, ...] | None = None if ta is None else ()
    slope = height = None
    ends: list[Term] = []
    refuted: dict[str, dict[str, Any]] = {}
    ok = False
    if blocking is None:
        if ta is not None and hh is not None:
            bad = p.failing(float(ta), float(hh))
            ok = bad is None
            if bad is not None:
                blocking = (
                    f"the class alpha = {float(raw_un['max_slope_deg']):g} deg, H = {float(hh):g} m: {bad}"
                )
                wit = p.witness(ta, hh)
                claim = () if wit is None else (wit,)  # one exact violation settles "fails"
            else:
                claim = tuple(p.terms(ta, hh))
        slope = bisect_slope(p, hh)
        height = bisect_height(p, ta)
        if slope.certified is not None:
            ends += p.terms(_tan_deg(slope.certified), hh, f"alpha* = {float(slope.certified):g} deg: ")
        if height.certified is not None:
            ends += p.terms(ta, height.certified, f"H* = {float(height.certified):g} m: ")
        if slope.refuted is not None:
            refuted["alpha_star"] = _refutation(p.witness(_tan_deg(slope.refuted), hh))
        if height.refuted is not None:
            refuted["height_star"] = _refutation(p.witness(ta, height.refuted))
    res = Analysis(blocking, tuple(geometry), claim, slope, height, p, s, tuple(ends), ok, refuted)
    _SEEN[key] = res
    return res


def _ref(a: Analysis, key: str) -> dict[str, Any]:
    r = a.refuted.get(key)
    return {} if r is None else {"refuted_by": r["term"], "refuted_sign": r["sign"]}


def evaluate(design: Design, reading: str) -> Any:
    """pathfollow.sensing (module docstring)."""
    from ..settings import HOLDS, INCONCLUSIVE
    from ..theory.common import ReadingResult, check_reading

    check_reading(reading)
    a = analyse(design, reading)
    un = design.world.unknown
    values: dict[str, Any] = {
        "class": None
        if un is None
        else {"max_slope_deg": math.degrees(un.max_slope), "max_height": un.max_height},
        "margin_units": "deg of slope below alpha* (the file's class); none without [world.unknown]",
        "premises": [
            "cruise pitch error |psi| <= psi_c (the terminal set's extent plus the largest leg turn)",
            "the watch's frame is the leg's: on a leg switch the new leg's windows start afresh",
            "no bump under the start; the escape's climb stays within its leg's reach",
        ],
    }
    if a.inputs is None:
        values["blocking"] = a.blocking
        return ReadingResult(INCONCLUSIVE, values, None, {"kind": "closed_form"})
    s = a.inputs
    values["psi_c_deg"] = math.degrees(float(s.psi_c))
    values["latency_s"] = float(s.tau)
    if a.plan is not None:
        values["legs"] = [
            {
                "leg": j,
                "chart_room": float(leg.room),
                "watch": [
                    {
                        "pitch_error_deg": [math.degrees(float(w.phi_a)), math.degrees(float(w.phi_b))],
                        "descent_allowance": float(w.allowance),
                        "window": [float(w.x_a), float(w.x_b)],
                        "trigger_below_watch_line": float(w.w_max),
                        # the chart may set the trigger off (a needless escape, never a missed one)
                        "chart_may_trigger": float(w.allowance + w.w_max) > float(leg.room),
                    }
                    for w in ws
                ],
            }
            for j, (leg, ws) in enumerate(zip(a.plan.legs, a.plan.wins, strict=True))
        ]
    values["alpha_star_deg"] = None if a.slope is None else {**a.slope.to_json(), **_ref(a, "alpha_star")}
    values["height_star"] = None if a.height is None else {**a.height.to_json(), **_ref(a, "height_star")}
    values["alpha_star_at"] = "any height" if un is None else f"H = {un.max_height:g} m"
    values["height_star_at"] = "any slope" if un is None else f"alpha = {math.degrees(un.max_slope):g} deg"
    if a.blocking is not None:
        values["blocking"] = a.blocking
    if un is None:
        # the chart is the whole world: nothing uncharted to sense (alpha*, H* are what a class could be)
        ev = {
            "kind": "closed_form",
            "inequality": "no [world.unknown]: nothing uncharted",
            "lhs": 0.0,
            "rhs": 0.0,
        }
        return ReadingResult(HOLDS, values, None, ev)
    holds = a.blocking is None and a.claim_ok
    # The claim rests on the premises above, which nothing proves yet, and a failing claim is a
    # sufficient condition that fails, not an uncharted world that is hit: neither is a verdict.
    # alpha* and H* are reported as what the argument gives under its premises.
    values["reason"] = (
        "not established: the escape argument holds, but rests on its stated premises, not proved"
        if holds
        else "not established: the escape argument fails for the file's class (a sufficient condition "
        "only: no uncharted world is shown to be hit)"
    )
    values["argument_holds"] = holds
    margin = None
    ev = {
        "kind": "closed_form",
        "inequality": "the escape after the worst latency keeps D for every terrain of the class",
        "lhs": float(a.slope.certified) if a.slope and a.slope.certified is not None else None,
        "rhs": math.degrees(un.max_slope),
    }
    return ReadingResult(INCONCLUSIVE, values, margin, ev)


def exact_margins(design: Design, reading: str) -> list[Any] | None:
    """The terms the verdict rests on: without [world.unknown] the vacuous term and the certified
    ends' terms; with it the geometry, the claim and the certified ends (each >= 0 to hold)."""
    a = analyse(design, reading)
    if a.inputs is None:
        return None
    from ..theory.exact_terms import Margin

    if design.world.unknown is None:
        vac = Margin(sp.Integer(0), label="no [world.unknown]: the chart is the whole world")
        return [vac, *(t.margin() for t in a.end_terms)]
    return [t.margin() for t in (*a.geometry, *(a.claim or ()), *a.end_terms)]


@dataclass(frozen=True)
class SensingCondition(ClosedFormCondition):
    """pathfollow.sensing: uncharted terrain of ``[world.unknown]`` seen early enough to escape
    over it (:func:`evaluate`); alpha* and H* by bisection on exact verdicts."""

    def summary(self, result: ReadingResult) -> str:
        v: dict[str, Any] = result.values

        def end(key: str, unit: str) -> str:
            b = v.get(key)
            if not b or b.get("certified") is None:
                return "none"
            hi = b.get("refuted")
            return f"{num(b['certified'])} {unit}" + ("" if hi is None else f" (refuted at {num(hi)} {unit})")

        head = (
            f"alpha* = {end('alpha_star_deg', 'deg')} at {v.get('alpha_star_at', '?')}, "
            f"H* = {end('height_star', 'm')} at {v.get('height_star_at', '?')}"
        )
        if v.get("class") is None:
            return f"{result.verdict}: no [world.unknown] (the chart only); under its premises {head}"
        why = f"; {v['blocking']}" if v.get("blocking") else ""
        return f"{result.verdict}: {v.get('reason', '')}; under its premises {head}{why}"


#: over a box of w_bar: only a design with no [world.unknown], whose statement is vacuous
MONOTONE = Monotone(
    "limits.heave_max",
    "no [world.unknown]: nothing is uncharted, so the statement is vacuous at every value of w_bar",
    lambda design, w: (),
    applies=lambda design: (
        None
        if design.world.unknown is None
        else "[world.unknown] is set: the escape argument reads w_bar in its lift and descent rates, "
        "for which no monotonicity is derived"
    ),
)

CONDITION = SensingCondition(
    CONDITION_ID,
    "Uncharted terrain seen early enough to climb over it",
    "path following (the finite field of view of Sec. III-C, (24)-(25), on the class of [world.unknown])",
    "every terrain of [world.unknown] (bumps on the chart, slope <= tan alpha, height <= H) that "
    "comes within rho of the reach is seen by the sonar in time: the escape after the worst latency "
    "1/f_s + dt keeps d_min (premises: cruise |psi| <= psi_c, the leg's frame, a clear start)",
    depends_on=(ISS.id, terrain.CONDITION.id),
    readings=STRUCTURAL,
    monotone=(MONOTONE,),
    margin_unit=MarginUnit("deg", "slope room: alpha* - the file's alpha (none while premises stand)"),
    decide=evaluate,
    margins=exact_margins,
)
