"""Eq. (33): the horizon fits the sonar range, N <= R_sonar / (sqrt(u_bar^2 + w_bar^2) dt).

Let v_max denote the largest speed of the vehicle over U and W (``speed_bound``), derived from the
model as sup ||(x_dot, z_dot)||, R_sonar the sonar range (``sonar.range``, not the collision
radius), l_B the sonar offset, R the collision radius, d_min the safety distance.

=======================================  ===============================  =======================
paper                                     meaning                          code
=======================================  ===============================  =======================
sqrt(u_bar^2 + w_bar^2)                   sup speed of the plant (2)        :func:`speed_bound`
R_sonar / (v_max dt)                      steps the sonar range covers      ``n_max``
=======================================  ===============================  =======================

Literal reading: (33) as printed, margin n_max - N [steps].
Structural reading: the prediction that the constraints act on is the nominal one, whose speed is
sup ||J_pos|| = u_bar (the disturbance is not predicted); for a constraint at step N to be
informed by the sonar, the predicted position plus its keep-out radius R + d_min and the
structural tightening radius r_{N-1} (:mod:`.lemma1`) must lie within the sonar's view
l_B + R_sonar of O_B: N u_bar dt + R + d_min + r_{N-1} <= l_B + R_sonar. Margin in steps.
"""

from __future__ import annotations

import math
from functools import cache

import sympy as sp

from .. import model
from ..design import Design
from .common import DT, U_MAX, W_MAX, ReadingResult, check_reading, exact_subs, pythagoras, verdict_of
from .lemma1 import tightening_radii

__all__ = ["speed_bound", "evaluate"]


@cache
def speed_bound(nominal: bool) -> sp.Expr:
    """sup ||p_dot|| over u in [0, u_bar], |w| <= w_bar: plant (False) or nominal model (True)."""
    v = model.actuated() if nominal else model.continuous()
    sq = pythagoras(v[0] ** 2 + v[1] ** 2)  # u^2 + w^2: theta drops out
    u, w = model.U_SYM[0], model.W_SYM
    return sp.sqrt(sq.subs({u: U_MAX, w: W_MAX}))


def _ratio(a: float, b: float) -> float:
    """a / b for b >= 0 a product of positive values: +-inf where b underflowed to 0 (u_bar dt
    = 1e-362; the exact margin settles the verdict)."""
    if b == 0:
        return math.copysign(math.inf, a) if a != 0 else 0.0
    return a / b


def evaluate(design: Design, reading: str) -> ReadingResult:
    check_reading(reading)
    env = {U_MAX: design.limits.surge_max, W_MAX: design.limits.heave_max, DT: design.mpc.dt}
    n = design.mpc.horizon
    if reading == "literal":
        vmax = float(speed_bound(False).subs(env))
        n_max = _ratio(design.sonar.range, vmax * design.mpc.dt)
        values = {"v_max": vmax, "n_max": n_max, "N": n, "sonar_range": design.sonar.range}
        ineq = {"inequality": "N <= R_sonar/(sqrt(u_bar^2 + w_bar^2) dt)", "lhs": n, "rhs": n_max}
    else:
        vmax = float(speed_bound(True).subs(env))
        r_last = tightening_radii(design, "structural").position[n - 1]
        reach = design.vehicle.collision_radius + design.mpc.safe_distance + r_last
        view = design.vehicle.sonar_offset + design.sonar.range
        n_max = _ratio(view - reach, vmax * design.mpc.dt)
        values = {
            "v_max": vmax,
            "n_max": n_max,
            "N": n,
            "view": view,
            "keep_out_reach": reach,
            "prediction_reach": n * vmax * design.mpc.dt,
        }
        ineq = {
            "inequality": "N u_bar dt + R + d_min + r_{N-1} <= l_B + R_sonar",
            "lhs": n * vmax * design.mpc.dt + reach,
            "rhs": view,
        }
    margin = n_max - n
    return ReadingResult(
        verdict_of(margin),
        values,
        margin,
        {"kind": "closed_form", **ineq},
        {"v_max": speed_bound(reading == "structural")},
    )


def margin_expr(design: Design, reading: str) -> sp.Expr:
    """The margin n_max - N with w_bar, dt kept symbolic and every other value exact."""
    check_reading(reading)
    q = lambda v: sp.Rational(repr(float(v)))  # noqa: E731
    n = design.mpc.horizon
    if reading == "literal":
        return q(design.sonar.range) / (speed_bound(False).subs(U_MAX, q(design.limits.surge_max)) * DT) - n
    from .lemma1 import _I, _structural_radius_expr

    r_last = _structural_radius_expr().subs(_I, n - 1).doit()
    view = q(design.vehicle.sonar_offset) + q(design.sonar.range)
    reach = q(design.vehicle.collision_radius) + q(design.mpc.safe_distance) + r_last
    return (view - reach) / (q(design.limits.surge_max) * DT) - n


# --------------------------------------------------------------------------- the condition

from dataclasses import dataclass  # noqa: E402
from typing import Any  # noqa: E402

from ..settings import HOLDS  # noqa: E402
from .condition import Condition, ReadingContext, num  # noqa: E402
from .units import MarginUnit  # noqa: E402


@dataclass(frozen=True)
class _Eq33(Condition):
    def evaluate(self, ctx: ReadingContext) -> ReadingResult:
        return evaluate(ctx.design, ctx.reading)

    def exact_margins(self, ctx: ReadingContext) -> list[Any]:
        """n_max - N of (33) with every value exact."""
        from .exact import exact_decimal
        from .exact_terms import Margin

        d = ctx.design
        env = {W_MAX: exact_decimal(d.limits.heave_max), DT: exact_decimal(d.mpc.dt)}
        return [Margin(exact_subs(margin_expr(d, ctx.reading), env), label="(33): n_max - N")]

    def boundary(self, ctx: ReadingContext, param: str) -> tuple[list[sp.Expr], sp.Symbol] | None:
        """The margin of (33) with every value exact but w_bar or dt."""
        from .exact import exact_decimal

        d = ctx.design
        target = {"limits.heave_max": W_MAX, "mpc.dt": DT}
        if param not in target:
            return None
        values = {W_MAX: exact_decimal(d.limits.heave_max), DT: exact_decimal(d.mpc.dt)}
        values.pop(target[param])
        return [margin_expr(d, ctx.reading).subs(values)], target[param]

    def summary(self, result: ReadingResult) -> str:
        v = result.values
        rel = "<=" if result.verdict == HOLDS else ">"
        return (
            f"N = {v['N']} {rel} {num(v['n_max'])} steps that the sonar range covers at {num(v['v_max'])} m/s"
        )


CONDITION = _Eq33(
    "eq33.horizon",
    "Horizon within the sonar range",
    "(33)",
    "N <= R_sonar / (sqrt(u_bar^2 + w_bar^2) dt)",
    margin_unit=MarginUnit(
        "steps", "n_max - N: horizon steps the sonar's reach leaves beyond N", ("values.n_max", "values.N")
    ),
)
__all__ += ["CONDITION", "margin_expr"]
