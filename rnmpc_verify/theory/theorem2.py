"""Theorem 2, Eq. (34): recursive feasibility, gamma <= (lambda_P eps^2 - eps_f) / (L_v L_f^{N-1}).

Let alpha denote the level of V that the terminal region Phi guarantees (``alpha``), eps_f the
terminal level (23), L_v the Lipschitz constant of V on Phi (Lemma 2), g_{N-1} the amplification
of a one-step disturbance over N-1 prediction steps (L_f^{N-1}, :func:`lemma1.growth`).

==================================  ================================  ===========================
paper                                meaning                           code
==================================  ================================  ===========================
lambda_P eps^2                       alpha, the level of Phi           ``alpha``
L_v L_f^{N-1} gamma                  worst change of V at the end of   ``lhs``
                                     the shifted candidate (18)
(34)                                 lhs <= alpha - eps_f              :func:`evaluate`
==================================  ================================  ===========================

Literal reading: alpha = lambda_max(P) eps^2, L_v = 2 eps lambda_max(P), g = L_f^{N-1}.
Structural reading: alpha = lambda_min(P) eps^2 (the largest V-level inside the ball Phi, which
is what the margin alpha - eps_f must protect), L_v and g restricted to the reached states and
gamma_R = w_bar sup ||G_R|| (:mod:`.lemma1`).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache
from typing import Any

import sympy as sp

from ..design import Design
from .common import ReadingResult, check_reading, exact_q, to_float, verdict_of
from .condition import per_context
from .lemma1 import tightening_radii
from .lemma2 import cost_constants

__all__ = ["FeasibilityTerms", "feasibility_terms", "evaluate", "symbolic"]

EPS, EPS_F, GAMMA, LAM_P, LV, LF, N = sp.symbols("epsilon epsilon_f gamma lambda_P L_v L_f N", positive=True)


@cache
def symbolic() -> sp.Expr:
    """The printed inequality (34) as residual rhs - gamma >= 0."""
    return (LAM_P * EPS**2 - EPS_F) / (LV * LF ** (N - 1)) - GAMMA


@dataclass(frozen=True)
class FeasibilityTerms:
    """(34) as alpha_coef eps^2 - eps_f >= gamma * lv_coef * eps * g.

    ``g`` (L_f^{N-1}) may exceed the float range (then +inf); ``exact_g`` and ``exact_gamma``
    hold the exact values (flint.fmpq), from which :meth:`margin` and
    :meth:`epsilon_lower_bound` are computed, so 0 * inf or x / inf never decide a sign.
    """

    reading: str
    gamma: float
    alpha_coef: float  # alpha = alpha_coef * eps^2
    lv_coef: float  # L_v = lv_coef * eps
    g: float  # L_f^{N-1} or its structural counterpart
    beta_coef: float  # lower end of (23): eps_f >= beta_coef eps^2
    exact_gamma: Any = None
    exact_g: Any = None

    def _exact(self) -> tuple[Any, Any]:
        gam = self.exact_gamma if self.exact_gamma is not None else exact_q(self.gamma)
        return gam, (self.exact_g if self.exact_g is not None else exact_q(self.g))

    def margin_exact(self, eps: float, eps_f: float) -> Any:
        """(alpha - eps_f) / (L_v g) - gamma exactly (None when L_v g is not > 0)."""
        gam, g = self._exact()
        e = exact_q(eps)
        denom = exact_q(self.lv_coef) * e * g
        if not (denom > 0):
            return None
        return (exact_q(self.alpha_coef) * e * e - exact_q(eps_f)) / denom - gam

    def margin(self, eps: float, eps_f: float) -> float:
        """(alpha - eps_f) / (L_v g) - gamma: positive when (34) holds with room [m]."""
        m = self.margin_exact(eps, eps_f)
        return float("-inf") if m is None else to_float(m)

    def epsilon_lower_bound(self) -> float:
        """Smallest eps for which (34) can hold with eps_f at its lowest value beta_coef eps^2."""
        room = exact_q(self.alpha_coef) - exact_q(self.beta_coef)
        if not (room > 0):
            return float("inf")
        gam, g = self._exact()
        return to_float(gam * exact_q(self.lv_coef) * g / room)

    def lower_root_coefficient(self) -> float:
        """gamma * lv_coef * g, exactly rounded (0 when gamma = 0, whatever g)."""
        gam, g = self._exact()
        return to_float(gam * exact_q(self.lv_coef) * g)


@per_context
def feasibility_terms(design: Design, reading: str) -> FeasibilityTerms:
    check_reading(reading)
    cc = cost_constants(design, reading)
    tr = tightening_radii(design, reading)
    n = design.mpc.horizon
    alpha = cc.lam_p_max if reading == "literal" else cc.lam_p_min
    gamma = tr.position[1]  # one step of disturbance: gamma (literal), gamma_R (structural)
    return FeasibilityTerms(
        reading,
        gamma,
        alpha,
        cc.lv_per_eps,
        tr.growth[n - 1],
        max(cc.lam_p_max - cc.c, 0.0),
        tr.exact_position[1],
        tr.exact_growth[n - 1],
    )


def evaluate(design: Design, reading: str, epsilon: float | None, epsilon_f: float | None) -> ReadingResult:
    """theorem2.recursive_feasibility for the given (or chosen) eps, eps_f."""
    ft = feasibility_terms(design, reading)
    values = {
        "gamma": ft.gamma,
        "alpha_coef": ft.alpha_coef,
        "L_v_per_epsilon": ft.lv_coef,
        "growth_N_minus_1": ft.g,
        "epsilon": epsilon,
        "epsilon_f": epsilon_f,
        "epsilon_lower_bound": ft.epsilon_lower_bound(),
    }
    if epsilon is None or epsilon_f is None:
        return ReadingResult(
            "inconclusive",
            values,
            None,
            {"kind": "closed_form", "argument": "no admissible eps, eps_f"},
            {"(34)": symbolic()},
        )
    mq = ft.margin_exact(epsilon, epsilon_f)
    m = float("-inf") if mq is None else to_float(mq)
    rhs = float("-inf") if mq is None else to_float(mq + ft._exact()[0])
    values["rhs"] = rhs
    return ReadingResult(
        verdict_of(m),
        values,
        m,
        {
            "kind": "closed_form",
            "inequality": "gamma <= (alpha - eps_f)/(L_v g_{N-1})",
            "lhs": ft.gamma,
            "rhs": rhs,
        },
        {"(34)": symbolic()},
    )


# --------------------------------------------------------------------------- the condition

from ..settings import HOLDS  # noqa: E402
from .condition import Condition, ReadingContext, num  # noqa: E402
from .units import MarginUnit  # noqa: E402


@dataclass(frozen=True)
class _Theorem2(Condition):
    def evaluate(self, ctx: ReadingContext) -> ReadingResult:
        tp = ctx.terminal
        return evaluate(ctx.design, ctx.reading, tp.epsilon, tp.epsilon_f)

    def exact_margins(self, ctx: ReadingContext) -> list[Any] | None:
        """(34) at the chosen eps, eps_f, exactly (None without them: inconclusive)."""
        from .exact_terms import chosen, feasibility

        got = chosen(ctx)
        return None if got is None else feasibility(ctx.design, ctx.reading).margins(*got)

    def summary(self, result: ReadingResult) -> str:
        v = result.values
        if result.margin is None:
            return "no admissible eps, eps_f to evaluate (34) at"
        rel = "<=" if result.verdict == HOLDS else ">"
        return (
            f"gamma = {num(v['gamma'])} {rel} (alpha - eps_f)/(L_v L_f^(N-1)) = "
            f"{num(v.get('rhs'))} at eps = {num(v['epsilon'])}; (34) needs eps >= "
            f"{num(v['epsilon_lower_bound'])}"
        )


CONDITION = _Theorem2(
    "theorem2.recursive_feasibility",
    "Recursive feasibility",
    "(34)",
    "gamma <= (lambda_P eps^2 - eps_f) / (L_v L_f^{N-1})",
    depends_on=(
        "lemma1.prediction_error",
        "lemma2.cost_bounds",
        "eq23.terminal_level",
        "assumption2.terminal_region",
        "terminal.input_admissible",
        "theorem1.terminal_invariance",
    ),
    margin_unit=MarginUnit(
        "m",
        "(alpha - eps_f)/(L_v g_{N-1}) - gamma: room left for the one-step disturbance radius "
        "gamma = w_bar dt",
        ("evidence.rhs", "evidence.lhs"),
    ),
)
__all__ += ["CONDITION"]
