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

import sympy as sp

from ..design import Design
from .common import ReadingResult, check_reading, verdict_of
from .lemma1 import tightening_radii
from .lemma2 import cost_constants

__all__ = ["evaluate", "symbolic", "radius"]

GAMMA, C, LC, LV, LF, N = sp.symbols("gamma c L_c L_v L_f N", positive=True)


def symbolic() -> sp.Expr:
    """rho_D^2 of (35) as printed."""
    return GAMMA / C * (LC * (LF ** (N - 1) - 1) / (LF - 1) + LV * LF ** (N - 1))


def radius(design: Design, reading: str, epsilon: float | None) -> dict[str, float]:
    check_reading(reading)
    cc = cost_constants(design, reading)
    tr = tightening_radii(design, reading)
    n = design.mpc.horizon
    g = tr.growth
    s = sum(g[j] for j in range(n - 1))
    lv = cc.L_v(epsilon) if epsilon is not None else float("nan")
    gamma = tr.position[1]
    rsq = gamma / cc.c * (cc.L_c * s + lv * g[n - 1]) if cc.c > 0 else float("inf")
    return {"radius_sq": rsq, "radius": math.sqrt(rsq) if rsq >= 0 else float("nan"),
            "gamma": gamma, "c": cc.c, "L_c": cc.L_c, "L_v": lv, "S": s, "g_N_minus_1": g[n - 1],
            "mu": cc.mu}


def evaluate(design: Design, reading: str, epsilon: float | None) -> ReadingResult:
    v = radius(design, reading, epsilon)
    rd = design.mission.arrival_radius
    margin = rd - v["radius"] if epsilon is not None else None
    v.update({"arrival_radius": rd, "epsilon": epsilon,
              "vacuous": bool(v["radius"] >= v["mu"]) if epsilon is not None else None,
              "inside_Phi": bool(epsilon is not None and v["radius"] <= epsilon)})
    return ReadingResult(verdict_of(margin), v, margin,
                         {"kind": "closed_form", "inequality": "rho_D <= R_d",
                          "lhs": v["radius"], "rhs": rd},
                         {"rho_D^2": symbolic()})


# --------------------------------------------------------------------------- the condition

from dataclasses import dataclass  # noqa: E402

from ..settings import HOLDS  # noqa: E402
from .condition import Condition, ReadingContext, num  # noqa: E402


@dataclass(frozen=True)
class _Theorem3(Condition):
    def evaluate(self, ctx: ReadingContext) -> ReadingResult:
        return evaluate(ctx.design, ctx.reading, ctx.terminal.epsilon)

    def summary(self, result: ReadingResult) -> str:
        v = result.values
        if result.margin is None:
            return "no eps: the ISS region cannot be sized"
        rel = "<=" if result.verdict == HOLDS else ">"
        tail = "; D is larger than the workspace bound mu (vacuous)" if v.get("vacuous") else ""
        return (f"rho_D = {num(v['radius'])} m {rel} arrival radius R_d = "
                f"{num(v['arrival_radius'])} m{tail}")


CONDITION = _Theorem3(
    "theorem3.iss_region", "ISS region within the arrival radius", "(35)",
    "radius of D = {||x - x_l||^2 <= (gamma/c)[L_c S + L_v L_f^{N-1}]} <= R_d",
    depends_on=("theorem2.recursive_feasibility", "assumption3.terminal_decrease",
                "lemma2.cost_bounds"))
__all__ += ["CONDITION"]
