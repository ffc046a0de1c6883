"""Theorem 3, Eq. (35): the ISS region D = {||x - x_l||^2 <= (gamma/c) [L_c S + L_v g_{N-1}]}.

Let S = (L_f^{N-1} - 1)/(L_f - 1) = sum_{j<N-1} L_f^j (the stage-cost increments of the chain
after (36)), g_{N-1} = L_f^{N-1}, c, L_c, L_v of Lemma 2, rho_D the radius of D.

====================================  ===========================  ==============================
paper                                  meaning                      code
====================================  ===========================  ==============================
(gamma/c)[L_c S + L_v L_f^{N-1}]       rho_D^2                      ``radius_sq``
R_d                                    arrival radius               ``mission.arrival_radius``
====================================  ===========================  ==============================

The theorem says the error converges to D. It is informative only if D is small: the condition
checked is rho_D <= R_d (the tracker of Eq. (1) switches waypoint inside R_d, so a larger D does
not guarantee arrival); the values also compare rho_D with eps (D in Phi) and mu (D larger than
the workspace bound: vacuous).

Literal reading: as printed. Structural reading: gamma_R, g_j = a^j and the restricted L_c, L_v
(:mod:`.lemma1`, :mod:`.lemma2`).
"""

from __future__ import annotations

import math
from typing import Any

import sympy as sp

from ..design import Design
from .common import ReadingResult, check_reading, exact_q, sign_q, sqrt_float, to_float, verdict_of
from .lemma1 import tightening_radii
from .lemma2 import cost_constants

__all__ = ["evaluate", "symbolic", "radius"]

GAMMA, C, LC, LV, LF, N = sp.symbols("gamma c L_c L_v L_f N", positive=True)


def symbolic() -> sp.Expr:
    """rho_D^2 of (35) as printed."""
    return GAMMA / C * (LC * (LF ** (N - 1) - 1) / (LF - 1) + LV * LF ** (N - 1))


def radius(design: Design, reading: str, epsilon: float | None) -> dict[str, Any]:
    """rho_D and its parts; computed exactly (L_f^{N-1} may exceed the float range), floats for
    display (+inf beyond the range). ``exact_radius_sq`` is the flint.fmpq rho_D^2 (None without
    eps)."""
    check_reading(reading)
    cc = cost_constants(design, reading)
    tr = tightening_radii(design, reading)
    n = design.mpc.horizon
    g = tr.exact_growth
    s = sum(g[: n - 1], exact_q(0))
    gamma = tr.exact_position[1]
    rsq: Any = None
    if epsilon is not None:
        lv = exact_q(cc.lv_per_eps) * exact_q(epsilon)
        lc = exact_q(cc.lc_per_mu) * exact_q(cc.mu)
        rsq = gamma / exact_q(cc.c) * (lc * s + lv * g[n - 1])  # c = lambda_min(Q) > 0 (PD)
    nan = float("nan")
    return {
        "radius_sq": to_float(rsq) if rsq is not None else nan,
        "radius": sqrt_float(rsq) if rsq is not None else nan,
        "gamma": to_float(gamma),
        "c": cc.c,
        "L_c": cc.L_c,
        "L_v": cc.L_v(epsilon) if epsilon is not None else nan,
        "S": to_float(s),
        "g_N_minus_1": to_float(g[n - 1]),
        "mu": cc.mu,
        "exact_radius_sq": rsq,
    }


def evaluate(design: Design, reading: str, epsilon: float | None) -> ReadingResult:
    v = radius(design, reading, epsilon)
    rd = design.mission.arrival_radius
    rsq = v.pop("exact_radius_sq")
    margin = None
    if rsq is not None:
        # the sign from rho_D^2 <= R_d^2, exactly; the float difference only sizes it
        sign = sign_q(exact_q(rd) * exact_q(rd) - rsq)
        margin = rd - v["radius"]
        if sign == 0:
            margin = 0.0
        elif (margin > 0) != (sign > 0):  # within round-off of the bound
            margin = math.copysign(5e-324, sign)
    v.update(
        {
            "arrival_radius": rd,
            "epsilon": epsilon,
            "vacuous": bool(v["radius"] >= v["mu"]) if epsilon is not None else None,
            "inside_Phi": bool(epsilon is not None and v["radius"] <= epsilon),
        }
    )
    return ReadingResult(
        verdict_of(margin),
        v,
        margin,
        {"kind": "closed_form", "inequality": "rho_D <= R_d", "lhs": v["radius"], "rhs": rd},
        {"rho_D^2": symbolic()},
    )


# --------------------------------------------------------------------------- the condition

from dataclasses import dataclass  # noqa: E402

from ..settings import HOLDS  # noqa: E402
from .condition import Condition, ReadingContext, num  # noqa: E402
from .units import MarginUnit  # noqa: E402


@dataclass(frozen=True)
class _Theorem3(Condition):
    def evaluate(self, ctx: ReadingContext) -> ReadingResult:
        return evaluate(ctx.design, ctx.reading, ctx.terminal.epsilon)

    def exact_margins(self, ctx: ReadingContext) -> list[Any] | None:
        """R_d^2 - rho_D^2 >= 0 with rho_D^2 = (gamma/c)[L_c S + L_v g_{N-1}], exactly (None
        without eps: inconclusive)."""
        from .exact import exact_decimal
        from .exact_terms import Margin, cost, mu, radii

        eps = ctx.terminal.epsilon
        if eps is None:
            return None
        d = ctx.design
        cc, tr, n = cost(d, ctx.reading), radii(d, ctx.reading), d.mpc.horizon
        s = sum(tr.growth[: n - 1], sp.Integer(0))
        lv = cc.lv_per_eps * sp.Rational(eps)
        rsq = tr.position[1] / cc.c * (cc.lc_per_mu * mu(d) * s + lv * tr.growth[n - 1])
        return [Margin(exact_decimal(d.mission.arrival_radius) ** 2 - rsq, label="rho_D <= R_d")]

    def no_design_can(self, ctx: ReadingContext) -> dict | None:
        """Held heave w = +w_bar > 0 with theta_bar < theta*: the position drifts, so no ISS
        with respect to x_l (proofs/test_proof_impossibility.py, :mod:`.impossibility`)."""
        from .impossibility import held_heave_drift

        return held_heave_drift(ctx.design)

    def summary(self, result: ReadingResult) -> str:
        v = result.values
        if result.margin is None:
            return "no eps: the ISS region cannot be sized"
        rel = "<=" if result.verdict == HOLDS else ">"
        tail = "; D is larger than the workspace bound mu (vacuous)" if v.get("vacuous") else ""
        return f"rho_D = {num(v['radius'])} m {rel} arrival radius R_d = {num(v['arrival_radius'])} m{tail}"


CONDITION = _Theorem3(
    "theorem3.iss_region",
    "ISS region within the arrival radius",
    "(35)",
    "radius of D = {||x - x_l||^2 <= (gamma/c)[L_c S + L_v L_f^{N-1}]} <= R_d",
    depends_on=("theorem2.recursive_feasibility", "assumption3.terminal_decrease", "lemma2.cost_bounds"),
    margin_unit=MarginUnit(
        "m",
        "R_d - rho_D: arrival radius left beyond the radius of the ISS region D",
        ("evidence.rhs", "evidence.lhs"),
    ),
)
__all__ += ["CONDITION"]
