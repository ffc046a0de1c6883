"""Lemma 1, Eq. (8), and the tightening radii of Remark 3: how far the disturbed plant can drift
from the nominal prediction driven by the same inputs.

Let e_i = x_{k+i} - x_hat(k+i|k), gamma = w_bar dt (:func:`common.gamma_expr`), L_f the
Lipschitz constant of Property 1 (:mod:`.property1`), G = dF/dw the disturbance input of the
plant F = :func:`model.euler_step`, A = df/dx the Jacobian of the nominal map f.

======================================  ================================  ==========================
paper                                    meaning                           code
======================================  ================================  ==========================
gamma (L_f^i - 1)/(L_f - 1)  (8)         bound on ||e_i||                  ``TighteningRadii.position``
B_i = {||x|| <= that}  (Remark 3)        tightening ball of X_i            ``TighteningRadii``
(not in the paper)                       states the disturbance reaches    :func:`disturbance_structure`
======================================  ================================  ==========================

Literal reading: B_i is the 3-D ball of radius gamma (L_f^i - 1)/(L_f - 1), L_f = 1 + u_bar dt, so
the obstacle distance *and* the pitch bound are tightened by that radius.

Structural reading (derived here from the model, not typed in): e_{i+1} = f(x_i) - f(x_hat_i) + G w_i.
The states the disturbance enters are the non-zero rows of G; the states it *reaches* are their
closure under the dependency graph of A. A state outside that closure keeps e = 0 for ever (its row
of A has no entry in the reached block). When the reached rows of f are affine in the reached
states with a coefficient block A_RR that does not depend on them, the reached error obeys
e_R+ = A_RR e_R + G_R w exactly, so ||e_R,i|| <= gamma_R sum_{j<i} a^j with a = sup ||A_RR|| and
gamma_R = w_bar sup ||G_R||. For the AUV: G = dt [sin, cos, 0], theta is unreached (same inputs,
same pitch), A_RR = I, so the position radius is i*gamma and the pitch radius is 0.

Sampled reading (the vehicle: the continuous plant (2) with u, q held over each dt and any
measurable |w(t)| <= w_bar, against the Euler prediction (4)-(5) with the same inputs): theta is
exact (theta_dot = q, whose Euler step is its flow), and the position rates do not depend on the
position, so the step-i error is again the sum of i one-step errors, each at most
gamma_s = w_bar dt + u_bar q_bar dt^2 / 2 (:func:`sampled_gamma_expr`: the heave's w_bar dt, and
the Taylor remainder int_0^dt (dt - t) p''(t) dt of the held-input flow, with
||p''|| = ||d/dt J_p(theta(t), u)|| = |u q|, derived from the model). The radius is i gamma_s,
the pitch radius 0. It is the bound of the vehicle, not a supremum: held heave at q = 0 attains
i w_bar dt (``sup_error_lower``), so the exact worst drift lies between the two.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache
from typing import Any

import sympy as sp

from .. import model
from ..design import Design
from ..errors import DerivationError
from ..lambdified import lambdify
from ..settings import FAILS, HOLDS, READINGS
from .common import (
    DT,
    U_MAX,
    U_MIN,
    W_MAX,
    ReadingResult,
    check_reading,
    exact_q,
    gamma_expr,
    is_zero,
    pythagoras,
    to_float,
)
from .condition import per_context

__all__ = [
    "sampled_gamma_expr",
    "TighteningRadii",
    "tightening_radii",
    "disturbance_structure",
    "DisturbanceStructure",
    "growth",
    "evaluate",
    "radius_expr",
]


@dataclass(frozen=True)
class TighteningRadii:
    """Tightening of the position (obstacle distance) and pitch constraints at step i = 0..N."""

    reading: str
    position: tuple[float, ...]
    pitch: tuple[float, ...]
    growth: tuple[float, ...]  # sensitivity factor of a step-0 perturbation after i steps (L_f^i)
    derivation: dict[str, Any]
    # The same numbers exactly (flint.fmpq): L_f^i overflows a float for large L_f and N, where
    # the float fields read +-inf (common.to_float); margins and verdicts are taken from these.
    exact_position: tuple[Any, ...] = ()
    exact_pitch: tuple[Any, ...] = ()
    exact_growth: tuple[Any, ...] = ()

    def latex(self) -> dict[str, str]:
        return {k: sp.latex(v) for k, v in self.derivation.items() if isinstance(v, sp.Basic)}


@dataclass(frozen=True)
class DisturbanceStructure:
    """Which states the disturbance enters and reaches, and the reached error dynamics' constants."""

    entered: tuple[int, ...]
    reached: tuple[int, ...]
    unreached: tuple[int, ...]
    a_rr: sp.Matrix  # block of df/dx on the reached states
    a_norm: sp.Expr  # sup ||A_RR||_2 (constant for the AUV)
    g_norm: sp.Expr  # sup ||G_R|| / |w|
    exact: bool  # True when e_R+ = A_RR e_R + G_R w holds exactly (affine, state-free A_RR)


_I = sp.Symbol("i", integer=True, nonnegative=True)
_LF = sp.Symbol("L_f", positive=True)


@cache
def radius_expr() -> sp.Expr:
    """gamma (L_f^i - 1)/(L_f - 1), Eq. (8) / Remark 3."""
    return gamma_expr() * (_LF**_I - 1) / (_LF - 1)


@cache
def sampled_gamma_expr() -> sp.Expr:
    """gamma_s = sup ||position error of one held-input step of (2) against (4)||, derived from
    the model: sup ||K(x, w) dt|| (:func:`common.gamma_expr`) plus sup ||p''|| dt^2 / 2 with
    p'' = d/dt J_p(theta, u) = (dJ_p/dtheta) q along the flow (u, q held; theta exact)."""
    from .common import Q_MAX

    st = disturbance_structure()
    if 2 in st.reached:
        raise DerivationError("the heave reaches theta: the sampled reading needs theta exact")
    u, q = model.U_SYM
    th = model.X_SYM[2]
    jp = model.actuated()[:2, 0]
    ddot = [sp.diff(e, th) * q for e in jp]
    norm = sp.sqrt(pythagoras(sum(e**2 for e in ddot)))
    acc = sp.Abs(u * q)
    if sp.simplify(norm - acc) != 0:
        raise DerivationError(f"||p''|| = {norm} is not |u q|; the sampled bound needs another sup")
    return gamma_expr() + U_MAX * Q_MAX * DT**2 / 2


@cache
def disturbance_structure() -> DisturbanceStructure:
    """Derive the disturbance structure of the model (see the module docstring)."""
    xs = sp.Matrix(model.X_SYM)
    plant = model.euler_step()
    nominal = model.nominal_map()
    # elementwise (Matrix.diff would import sympy's array expressions: a fixed cost of a re-check)
    g = plant.applyfunc(lambda e: e.diff(model.W_SYM))
    if not all(is_zero(e) for e in plant - nominal - g * model.W_SYM):
        raise DerivationError("the plant is not nominal + G w; the structural reading needs that")
    a = nominal.jacobian(xs)
    entered = {i for i in range(3) if not is_zero(g[i])}
    reached = set(entered)
    grew = True
    while grew:
        grew = False
        for j in range(3):
            if j not in reached and any(not is_zero(a[j, i]) for i in reached):
                reached.add(j)
                grew = True
    r = sorted(reached)
    un = sorted(set(range(3)) - reached)
    a_rr = a.extract(r, r)
    reached_syms = [model.X_SYM[i] for i in r]
    affine = all(
        is_zero(sp.diff(nominal[i], s1, s2)) for i in r for s1 in reached_syms for s2 in reached_syms
    )
    state_free = not (a_rr.free_symbols & set(reached_syms))
    exact = affine and state_free
    if not exact:
        raise DerivationError(
            "the reached rows of f are not affine in the reached states with a "
            "state-free block; the structural bound would not be exact; use "
            "reading='literal'"
        )
    if a_rr.free_symbols & (set(model.X_SYM) | set(model.U_SYM)):
        # a state- or input-dependent block would need a sup over the sets; not the AUV's case
        raise DerivationError(
            f"A_RR = {a_rr} depends on the state or input; the structural "
            "reading needs a bound on sup ||A_RR||; use reading='literal'"
        )
    a_norm = sp.sqrt(max((a_rr.T * a_rr).eigenvals(), key=lambda e: float(e.subs(DT, 1))))
    g_r = g.extract(r, [0])
    g_norm = sp.sqrt(pythagoras(sum(e**2 for e in g_r)))
    if g_norm.free_symbols & set(model.X_SYM):
        raise DerivationError(f"||G_R|| = {g_norm} depends on the state; not handled")
    return DisturbanceStructure(
        tuple(sorted(entered)),
        tuple(r),
        tuple(un),
        sp.ImmutableMatrix(a_rr),
        a_norm if a_norm.is_Number else sp.simplify(a_norm),
        g_norm,
        exact,
    )


def growth(design: Design, reading: str) -> tuple[float, ...]:
    """Amplification of a step-0 state perturbation after i = 0..N steps: L_f^i (literal) or
    a^i with a = sup ||A_RR|| (structural; the perturbation lies in the reached states); +inf
    where it exceeds the float range (exactly: ``tightening_radii(...).exact_growth``)."""
    return tightening_radii(design, reading).growth


@cache
def _rational_fn(expr: sp.Expr, args: tuple[sp.Symbol, ...]) -> Any:
    """expr lambdified for exact (fmpq) arguments; None when it is not a rational function."""
    if any(not (e.is_Integer or e.is_Symbol) for p in expr.atoms(sp.Pow) for e in p.args[1:]):
        return None
    if expr.atoms(sp.Function) - expr.atoms(sp.Max, sp.Min):
        return None
    return lambdify(args, expr, modules=[{"Max": max, "Min": min}])


def _exact_at(expr: sp.Expr, env: dict[sp.Symbol, float]) -> Any:
    """expr at the design's values taken exactly; a non-rational value is rounded up to the next
    float (the radii are upper bounds, so rounding up keeps them sound)."""
    args = tuple(env)
    fn = _rational_fn(expr, args)
    if fn is not None:  # fast path: a rational function, evaluated in fmpq
        return exact_q(fn(*(exact_q(env[k]) for k in args)))
    v = expr.subs({k: sp.Rational(x) for k, x in env.items()})
    if v.is_Rational:
        return exact_q(v)
    return exact_q(math.nextafter(float(sp.N(v, 30)), math.inf))


_SERIES: dict[tuple[Any, Any], tuple[list[Any], list[Any], list[float], list[float]]] = {}


def _series(
    gam: Any, a: Any, n: int
) -> tuple[tuple[Any, ...], tuple[Any, ...], tuple[float, ...], tuple[float, ...]]:
    """(gam * sum_{j<i} a^j, a^i) for i = 0..N, exactly (no division: a = 1 needs no case), and
    as floats. Kept per (gam, a) and extended, since the horizon search asks N' = 1..N+200."""
    key = (gam, a)
    if key not in _SERIES:
        if len(_SERIES) > 512:
            _SERIES.clear()
        _SERIES[key] = ([exact_q(0)], [exact_q(1)], [0.0], [1.0])
    rad, pw, rad_f, pw_f = _SERIES[key]
    while len(rad) <= n:
        i = len(rad)
        rad.append(rad[-1] + gam * pw[i - 1])
        pw.append(pw[i - 1] * a)
        rad_f.append(to_float(rad[-1]))
        pw_f.append(to_float(pw[-1]))
    return tuple(rad[: n + 1]), tuple(pw[: n + 1]), tuple(rad_f[: n + 1]), tuple(pw_f[: n + 1])


@per_context
def tightening_radii(design: Design, reading: str) -> TighteningRadii:
    """The radii by which (9d) tightens the position and pitch constraints at step i = 0..N,
    computed exactly (see :class:`TighteningRadii`), and as floats."""
    check_reading(reading)
    n = design.mpc.horizon
    lim, dt = design.limits, design.mpc.dt
    if reading == "literal":
        lf = _exact_at(_literal_lf_expr(), {DT: dt, U_MAX: lim.surge_max, U_MIN: lim.surge_min})
        rad, pw, rad_f, pw_f = _series(exact_q(lim.heave_max) * exact_q(dt), lf, n)
        return TighteningRadii(
            "literal", rad_f, rad_f, pw_f, {"radius": radius_expr(), "L_f": _literal_lf_expr()}, rad, rad, pw
        )
    st = disturbance_structure()
    a = _exact_at(st.a_norm, {DT: dt})
    if reading == "sampled":
        from .common import Q_MAX
        from .exact import exact_decimal, exact_deg

        raw = design.raw["limits"]
        v = sampled_gamma_expr().subs(
            {
                W_MAX: exact_decimal(raw["heave_max"]),
                U_MAX: exact_decimal(raw["surge_max"]),
                Q_MAX: exact_deg(raw["pitch_rate_max_deg"]),
                DT: exact_decimal(design.raw["mpc"]["dt"]),
            }
        )
        # q_bar = pi q_deg / 180 is irrational: gamma_s rounded up to the next float (sound)
        gam_s = exact_q(v) if v.is_Rational else exact_q(math.nextafter(float(sp.N(v, 30)), math.inf))
        pos, pw, pos_f, pw_f = _series(gam_s, a, n)
        zero = tuple(exact_q(0) for _ in range(n + 1))
        return TighteningRadii(
            "sampled",
            pos_f,
            tuple(0.0 for _ in range(n + 1)),
            pw_f,
            {"radius": _sampled_radius_expr(), "gamma_s": sampled_gamma_expr(), "A_RR": st.a_rr},
            pos,
            zero,
            pw,
        )
    gam_r = _exact_at(W_MAX * st.g_norm, {W_MAX: lim.heave_max, DT: dt})
    pos, pw, pos_f, pw_f = _series(gam_r, a, n)
    th_idx = 2
    reached = th_idx in st.reached
    pitch = pos if reached else tuple(exact_q(0) for _ in range(n + 1))
    pitch_f = pos_f if reached else tuple(0.0 for _ in range(n + 1))
    return TighteningRadii(
        "structural",
        pos_f,
        pitch_f,
        pw_f,
        {"radius": _structural_radius_expr(), "A_RR": st.a_rr, "G_norm": st.g_norm},
        pos,
        pitch,
        pw,
    )


@cache
def _structural_radius_expr() -> sp.Expr:
    """w_bar sup||G_R|| sum_{j<i} a^j, the structural radius as an expression."""
    st = disturbance_structure()
    j = sp.Symbol("j", integer=True, nonnegative=True)
    return W_MAX * st.g_norm * sp.Sum(st.a_norm**j, (j, 0, _I - 1))


@cache
def _sampled_radius_expr() -> sp.Expr:
    """gamma_s sum_{j<i} a^j, the sampled radius as an expression (a = 1 for the AUV)."""
    st = disturbance_structure()
    j = sp.Symbol("j", integer=True, nonnegative=True)
    return sampled_gamma_expr() * sp.Sum(st.a_norm**j, (j, 0, _I - 1))


def _literal_lf_expr() -> sp.Expr:
    from .property1 import literal_lipschitz_expr

    return literal_lipschitz_expr()


def evaluate(design: Design, reading: str) -> ReadingResult:
    """lemma1.prediction_error: the reading's radius bounds the exact worst-case error.

    The exact worst case is the structural bound, attained by a constant w = w_bar at constant
    pitch (every step adds a collinear gamma), so it is the supremum, not just a bound. The
    reading's bound holds when it is >= that supremum at every step i = 1..N.
    """
    check_reading(reading)
    mine = tightening_radii(design, reading)
    # the sampled reading's radius is the vehicle's proved bound (its exact sup is not known:
    # it lies between i w_bar dt, attained at q = 0, and the radius)
    sup = mine if reading == "sampled" else tightening_radii(design, "structural")
    n = design.mpc.horizon
    # exact gaps: two radii beyond the float range still compare (inf - inf would be NaN)
    gaps = [
        min(mine.exact_position[i] - sup.exact_position[i], mine.exact_pitch[i] - sup.exact_pitch[i])
        for i in range(1, n + 1)
    ]
    margin_q = min(gaps) if gaps else exact_q(0)
    margin = to_float(margin_q)
    return ReadingResult(
        verdict=HOLDS if margin_q >= 0 else FAILS,
        values={
            "bound_position": list(mine.position),
            "bound_pitch": list(mine.pitch),
            "sup_error_position": list(sup.position),
            "sup_error_pitch": list(sup.pitch),
            "gamma": design.gamma,
            **(
                {
                    "gamma_sampled": mine.position[1] if n >= 1 else None,
                    "sampled_term": (mine.position[1] - design.gamma) if n >= 1 else None,
                    "sup_error_lower": [i * design.gamma for i in range(n + 1)],
                }
                if reading == "sampled"
                else {}
            ),
        },
        margin=margin,
        evidence={
            "kind": "closed_form",
            "argument": "theta evolves identically under the same inputs; the position "
            "error adds dt*w*(sin, cos) per step, collinear at constant pitch "
            "and w = w_bar, so sup ||e_i|| = i*gamma exactly"
            if reading != "sampled"
            else "theta is exact under held q and the position rates do not depend on the "
            "position, so the vehicle's step-i error is a sum of i one-step errors of the held-input "
            "flow, each at most gamma_s = w_bar dt + u_bar q_bar dt^2/2 (Taylor remainder with "
            "||p''|| = |u q|): the radius i*gamma_s is that bound",
        },
        derivation=dict(mine.derivation),
    )


# --------------------------------------------------------------------------- the condition

from .condition import Condition, ReadingContext, num  # noqa: E402
from .units import MarginUnit  # noqa: E402


@dataclass(frozen=True)
class _Lemma1(Condition):
    def evaluate(self, ctx: ReadingContext) -> ReadingResult:
        return evaluate(ctx.design, ctx.reading)

    def exact_margins(self, ctx: ReadingContext) -> list[sp.Expr]:
        """(8): for each step i = 1..N, the reading's radius minus the exact worst-case error
        gamma_R sum_{j<i} a^j (position; pitch 0 when the disturbance does not reach theta)."""
        from .common import DT, W_MAX, exact_subs
        from .property1 import exact_env, exact_lipschitz

        design = ctx.design
        st = disturbance_structure()
        env = exact_env(design)
        a = exact_subs(st.a_norm, env)
        gam_r = exact_subs(W_MAX * st.g_norm, env)
        n = design.mpc.horizon
        # the partial sums sum_{j<i} a^j one term at a time (each sum from scratch was N^2 / 2
        # powers: the fix search re-checks this on variants of horizons up to N + 200)
        partial, sums = sp.Integer(0), []
        for i in range(n + 1):
            sums.append(partial)
            partial = partial + a**i
        sup_pos = [gam_r * s for s in sums]
        sup_pitch = sup_pos if 2 in st.reached else [sp.Integer(0)] * (n + 1)
        if ctx.reading == "sampled":
            # the radius i gamma_s is the proved bound itself (see evaluate): radius - bound is 0
            # at every step, in position and pitch (sampled_gamma_expr checks theta unreached)
            sampled_gamma_expr()
            return [sp.Integer(0) for _ in range(1, n + 1) for _ in range(2)]
        if ctx.reading == "literal":
            lit, gam = exact_lipschitz(design, "literal"), env[W_MAX] * env[DT]
            mine = [
                sp.Integer(0) if i == 0 else (gam * (lit**i - 1) / (lit - 1) if lit != 1 else gam * i)
                for i in range(n + 1)
            ]
            mine_pitch = mine
        else:
            mine, mine_pitch = sup_pos, sup_pitch
        return [g for i in range(1, n + 1) for g in (mine[i] - sup_pos[i], mine_pitch[i] - sup_pitch[i])]

    def summary(self, result: ReadingResult) -> str:
        if result.verdict == HOLDS:
            return (
                f"the step-i radius is at least the exact worst drift at every step "
                f"(smallest room {num(result.margin)})"
            )
        return f"the radius is below the exact worst drift by {num(-(result.margin or 0))}"


CONDITION = _Lemma1(
    "lemma1.prediction_error",
    "Prediction-error bound",
    "(8)",
    "the step-i radius bounds the worst drift of the plant from the prediction",
    depends_on=("property1.lipschitz",),
    readings=READINGS,
    # the margin is the least of the position gaps (m) and the pitch gaps (rad); the exact worst
    # pitch error is 0, so a pitch gap is the radius itself (literal) or 0 = the position gap
    # (structural), never the smaller: the margin is a position gap
    margin_unit=MarginUnit(
        "m",
        "least room of the reading's prediction-error radius r_i over the exact worst drift "
        "i*gamma of the position, i = 1..N",
    ),
)
__all__ += ["CONDITION"]
