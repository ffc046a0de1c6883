"""Assumption 2 on the terminal region Phi = {||x - x_l|| <= eps}: Phi inside X and X_{N-1}
(pitch bound theta_bar, tightened by r_{N-1} of Remark 3), and the local law kappa of (19)
mapping Phi into U of (14).

Let e = x - x_l, theta = theta_l + e_theta, kappa(x) = (k1 e_x, k2 e_theta) (:func:`.eq20.kappa`),
u_under, u_bar, q_bar the bounds of U (14), r_{N-1} the pitch radius of :mod:`.lemma1`.

==============================  =====================================  ======================
paper                            statement (each g <= 0 on Phi)          condition id
==============================  =====================================  ======================
Phi in X, Phi in X_{N-1}         +-theta - theta_bar (+ r_{N-1})        assumption2.terminal_region
kappa(Phi) in U                  u_under - k1 e_x, k1 e_x - u_bar,       terminal.input_admissible
                                 (k2 e_theta)^2 - q_bar^2
==============================  =====================================  ======================

Each statement is linear in e (or a square of a linear form), so its sup over the ball is
exact: sup a . e = ||a|| eps (:func:`ball_margins`); the fix search uses that, while the verdict
goes through the certificate engines like every for-all statement.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import sympy as sp

from ..design import Design
from .common import ReadingResult
from .condition import FIX_PARAMETERS, ForallCondition, ReadingContext, num
from .units import MarginUnit

__all__ = ["ball_margins", "REGION", "INPUT"]


def ball_margins(ctx: ReadingContext, cid: str) -> dict[str, float]:
    """Exact margins of the statements of ``cid`` on the ball Phi (NaN without eps)."""
    eps = ctx.terminal.epsilon if ctx.terminal.epsilon is not None else float("nan")
    d: Design = ctx.design
    t, lim = d.terminal, d.limits
    if cid == INPUT.id:
        return {
            "u >= u_under": -abs(t.k1) * eps - lim.surge_min,
            "u <= u_bar": lim.surge_max - abs(t.k1) * eps,
            "|q| <= q_bar": lim.pitch_rate_max - abs(t.k2) * eps,
        }
    worst = max(abs(v) for v in d.mission.reference_pitches())
    r = ctx.radii.pitch[d.mpc.horizon - 1]
    return {"Phi in X": lim.pitch_max - worst - eps, "Phi in X_{N-1}": lim.pitch_max - r - worst - eps}


@dataclass(frozen=True)
class _BallCondition(ForallCondition):
    fix_parameters: tuple[str, ...] = FIX_PARAMETERS

    def values(self, ctx: ReadingContext) -> dict[str, Any]:
        return {**super().values(ctx), "epsilon_bounds": [b.to_json() for b in ctx.terminal.bounds]}

    def fix_judge(self, ctx: ReadingContext) -> tuple[bool, float | None]:
        m = min(ball_margins(ctx, self.id).values())
        return m >= 0, m

    def summary(self, result: ReadingResult) -> str:
        eps = num(result.values.get("epsilon"))
        return f"{super().summary(result)} (eps = {eps})"


@dataclass(frozen=True)
class _Region(_BallCondition):
    def problems(self, ctx: ReadingContext) -> list:
        from ..certify.problem import ForallProblem
        from .exact import exact_deg, terminal_frame

        fr = terminal_frame(ctx)
        if fr is None:
            return []
        th_bar = exact_deg(ctx.design.raw["limits"]["pitch_max_deg"])
        r_last, capped = _radius_for_problem(ctx)
        out = []
        for thl in fr.legs:
            theta = thl + fr.variables[2]
            tag = f"[{ctx.reading}, theta_l={sp.sstr(thl)}]"
            for label, bound in (("Phi in X", th_bar), ("Phi in X_{N-1}", th_bar - r_last)):
                for sign in (1, -1):
                    if thl != (fr.extremes[0] if sign > 0 else fr.extremes[-1]):
                        continue  # linear in theta_l: the extreme leg is the worst
                    out.append(
                        ForallProblem(
                            name=f"{self.id}{tag}: {label}, "
                            f"{'+' if sign > 0 else '-'}theta <= {sp.sstr(bound)}",
                            variables=fr.variables,
                            box=fr.box,
                            objective=sign * theta - bound,
                            constraints=(fr.ball,),
                            description=f"{label}: |theta_l + e_theta| <= {sp.sstr(bound)} on Phi"
                            + (
                                " (r_{N-1} beyond the float range, capped at 2^1000: a "
                                "weaker statement; its margin is an upper bound)"
                                if capped and "N-1" in label
                                else ""
                            ),
                        )
                    )
        return out


def _radius_for_problem(ctx: ReadingContext) -> tuple[sp.Expr, bool]:
    """r_{N-1} for the for-all problem, and whether it was capped.

    The exact radius can have thousands of digits (L_f^i of a binary dt), which the engines
    and printers cannot take: the float at or above it (a stronger statement, so a certificate
    stays sound), or, beyond the float range, 2^1000 (a weaker statement, still false at e = 0,
    so refuted; its margin is then only a bound, the true one is below).
    """
    import math

    from .common import exact_q

    n = ctx.design.mpc.horizon
    f_last = ctx.radii.pitch[n - 1]
    if not math.isfinite(f_last):
        return sp.Integer(2) ** 1000, True
    q_last = ctx.radii.exact_pitch[n - 1]
    return sp.Rational(f_last if exact_q(f_last) >= q_last else math.nextafter(f_last, math.inf)), False


@dataclass(frozen=True)
class _Input(_BallCondition):
    def problems(self, ctx: ReadingContext) -> list:
        from ..certify.problem import ForallProblem
        from .eq20 import kappa
        from .exact import exact_decimal, exact_deg, terminal_frame

        fr = terminal_frame(ctx)
        if fr is None:
            return []
        lim = ctx.design.limits
        u_bar, u_min = exact_decimal(lim.surge_max), exact_decimal(lim.surge_min)
        q_bar = exact_deg(ctx.design.raw["limits"]["pitch_rate_max_deg"])
        law = kappa().subs(fr.gains)
        return [
            ForallProblem(
                name=f"{self.id}[{ctx.reading}]: {label}",
                variables=fr.variables,
                box=fr.box,
                objective=sp.expand(g),
                constraints=(fr.ball,),
                description=f"kappa(Phi) in U: {label} for every x in Phi",
            )
            for label, g in (
                ("u >= u_under", u_min - law[0]),
                ("u <= u_bar", law[0] - u_bar),
                ("|q| <= q_bar", law[1] ** 2 - q_bar**2),
            )
        ]

    def no_design_can(self, ctx: ReadingContext) -> dict[str, Any] | None:
        """u = k1 e_x takes the value -|k1| eps < 0 <= u_under at e = (-sign(k1) eps, 0, 0) in
        Phi, for every eps > 0 and k1 != 0 (the design rules make u_under >= 0)."""
        d = ctx.design
        eps = ctx.terminal.epsilon
        if eps is None or not (eps > 0) or d.terminal.k1 == 0 or not (d.limits.surge_min >= 0):
            return None
        return {
            "scope": "claim",
            "premises": "eps > 0, k1 != 0 and u_under >= 0",
            "reason": "u = k1 e_x < 0 <= u_under at e = (-sign(k1) eps, 0, 0) "
            "in Phi for every eps > 0 and k1 != 0 (and (21) needs k1 < 0); the "
            "paper's x - x_l <= 0 of (22) is not part of Phi",
            "obligation": "proofs/test_proof_impossibility.py::"
            "test_input_admissibility_fails_for_every_nonzero_gain",
        }


REGION = _Region(
    "assumption2.terminal_region",
    "Phi inside X and X_{N-1}",
    "Assumption 2, [26]",
    "every state of Phi satisfies the pitch bound of X and of X_{N-1}",
    depends_on=("remark3.tightened_sets",),
    margin_unit=MarginUnit(
        "rad", "-max over Phi of |theta| - theta_bar and |theta| - (theta_bar - r_{N-1}^theta): pitch room"
    ),
)
INPUT = _Input(
    "terminal.input_admissible",
    "kappa(Phi) inside U",
    "(14), (19)",
    "u_under <= k1 e_x <= u_bar and |k2 e_theta| <= q_bar for all x in Phi",
    margin_unit=MarginUnit(
        "mixed",
        "-max over Phi of u_under - k1 e_x and k1 e_x - u_bar (m/s) and (k2 e_theta)^2 - q_bar^2 ((rad/s)^2)",
    ),
)
