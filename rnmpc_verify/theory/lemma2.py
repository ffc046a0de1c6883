"""Lemma 2, Eqs. (15)-(16): lower bound and Lipschitz constants of the stage and terminal costs.

Let e = x - x_l, L(x, u) = e^T Q e + u^T R u (Eq. 10a, ``stage_cost``), V(x) = e^T P e
(Eq. 10b, ``terminal_cost``).

=====================  =============================================  ===========================
paper                   meaning                                        code
=====================  =============================================  ===========================
c = lambda_min(Q)       L >= c ||e||^2                                 ``CostConstants.c``
L_c = 2 mu lambda(Q)    sup ||dL/dx|| on ||e|| <= mu (15)              ``CostConstants.L_c``
L_v = 2 eps lambda(P)   sup ||dV/dx|| on Phi = {||e|| <= eps} (16)     ``CostConstants.L_v``
mu                      bound on ||e||, from the design's workspace    ``common.mu_workspace``
lambda_P                largest eigenvalue of P (23), (34)             ``CostConstants.lam_p_max``
=====================  =============================================  ===========================

Literal reading: the gradient 2 Q e (derived from L) has norm at most 2 lambda_max(Q) ||e||.
Structural reading: the perturbations these constants are applied to in (34)-(36) lie in the
states the disturbance reaches (:func:`lemma1.disturbance_structure`), so the relevant constant is
sup |dL/dx . d| / ||d|| over such d, i.e. 2 mu sigma_max(Q[:, reached]) (and likewise for P).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache, lru_cache
from typing import Any

import numpy as np
import sympy as sp

from .. import model
from ..design import Design
from ..lambdified import lambdify
from ..settings import FAILS, HOLDS
from .common import ReadingResult, check_reading, mu_workspace
from .condition import per_context

__all__ = [
    "CostConstants",
    "cost_constants",
    "stage_cost",
    "terminal_cost",
    "evaluate",
    "E_SYM",
    "weight_symbols",
    "weight_args",
    "weight_values",
]

E_SYM = sp.symbols("e_x e_z e_theta", real=True)


@cache
def weight_symbols() -> tuple[sp.Matrix, sp.Matrix, sp.Matrix]:
    """Symmetric symbolic Q (3x3), R (2x2), P (3x3)."""

    def sym(name: str, n: int) -> sp.Matrix:
        return sp.Matrix(n, n, lambda i, j: sp.Symbol(f"{name}{min(i, j) + 1}{max(i, j) + 1}", real=True))

    return sym("q", 3), sym("r", 2), sym("p", 3)


def stage_cost(q: sp.Matrix, r: sp.Matrix, e: sp.Matrix, u: sp.Matrix) -> sp.Expr:
    """L = ||e||_Q^2 + ||u||_R^2, Eq. (10a)."""
    return sp.expand((e.T * q * e)[0] + (u.T * r * u)[0])


def terminal_cost(p: sp.Matrix, e: sp.Matrix) -> sp.Expr:
    """V = ||e||_P^2, Eq. (10b)."""
    return sp.expand((e.T * p * e)[0])


@cache
def _gradients() -> tuple[sp.Matrix, sp.Matrix]:
    q, r, p = weight_symbols()
    e = sp.Matrix(E_SYM)
    u = sp.Matrix(model.U_SYM)
    grad_l = sp.Matrix([sp.diff(stage_cost(q, r, e, u), s) for s in E_SYM])
    grad_v = sp.Matrix([sp.diff(terminal_cost(p, e), s) for s in E_SYM])
    return grad_l, grad_v


@cache
def weight_args() -> tuple[sp.Symbol, ...]:
    """The distinct weight symbols (upper triangles of Q, R, P), for lambdify."""
    q, r, p = weight_symbols()
    return tuple(m[i, j] for m in (q, r, p) for i in range(m.rows) for j in range(i, m.cols))


def weight_values(design: Design) -> tuple[float, ...]:
    """The design's values for :func:`weight_args` (the upper triangles; files are symmetric)."""
    out: list[float] = []
    for m in design.mpc.weights():
        out += [float(m[i, j]) for i in range(m.shape[0]) for j in range(i, m.shape[1])]
    return tuple(out)


@dataclass(frozen=True)
class CostConstants:
    reading: str
    c: float
    lam_q_max: float
    lam_p_max: float
    lam_p_min: float
    mu: float
    lc_per_mu: float  # L_c / mu
    lv_per_eps: float  # L_v / epsilon
    derivation: dict[str, Any]

    @property
    def L_c(self) -> float:
        return self.lc_per_mu * self.mu

    def L_v(self, epsilon: float) -> float:
        return self.lv_per_eps * epsilon


@cache
def _operator_fns() -> tuple[Any, Any]:
    """M(weights) with grad = M e, for L and V (derived: 2Q and 2P), lambdified once."""
    q_s, _, p_s = weight_symbols()
    grad_l, grad_v = _gradients()
    e = sp.Matrix(E_SYM)
    # math with a list matrix (why: lambdify's numpy namespace imports numpy.f2py and
    # numpy.testing, ~0.4 s of a fresh re-check); _grad_operator makes the array
    mods = [{"ImmutableDenseMatrix": list}, "math"]
    ml = lambdify([list(q_s)], grad_l.jacobian(e), modules=mods)
    mv = lambdify([list(p_s)], grad_v.jacobian(e), modules=mods)
    return ml, mv


def _grad_operator(which: int, weight: np.ndarray) -> np.ndarray:
    return np.array(_operator_fns()[which](list(np.asarray(weight, dtype=float).ravel())), dtype=float)


@per_context
def cost_constants(design: Design, reading: str) -> CostConstants:
    check_reading(reading)
    grad_l, grad_v = _gradients()
    c, lq, lp, lpm, lc, lv = _weight_constants(design.mpc.Q, design.mpc.P, reading)
    return CostConstants(
        reading, c, lq, lp, lpm, mu_workspace(design), lc, lv, {"grad_L": grad_l, "grad_V": grad_v}
    )


@lru_cache(maxsize=512)
def _weight_constants(
    qf: tuple[tuple[float, ...], ...], pf: tuple[tuple[float, ...], ...], reading: str
) -> tuple[float, float, float, float, float, float]:
    """c, lambda_max(Q), lambda_max(P), lambda_min(P), L_c / mu, L_v / eps from the weights alone
    (remembered: the fix search's variants of other keys share their weights)."""
    from .lemma1 import disturbance_structure

    qm, pm = np.array(qf, dtype=float), np.array(pf, dtype=float)
    gl = _grad_operator(0, qm)  # = 2 Q
    gv = _grad_operator(1, pm)  # = 2 P
    lam_q = np.linalg.eigvalsh(qm)
    lam_p = np.linalg.eigvalsh(pm)
    if reading == "literal":
        lc = float(np.linalg.norm(gl, 2))
        lv = float(np.linalg.norm(gv, 2))
    else:
        cols = list(disturbance_structure().reached)
        # |grad . d| over unit d in the reached directions, sup over ||e|| <= 1
        lc = float(np.linalg.norm(gl[:, cols], 2))
        lv = float(np.linalg.norm(gv[:, cols], 2))
    return float(lam_q[0]), float(lam_q[-1]), float(lam_p[-1]), float(lam_p[0]), lc, lv


def evaluate(design: Design, reading: str, epsilon: float | None) -> ReadingResult:
    """lemma2.cost_bounds: c > 0, mu finite, and the ordering lambda(Q) < lambda(P) the paper asks.

    The paper's "lambda(Q) < lambda(P)" lost its bars; the literal reading takes
    lambda_max(Q) < lambda_max(P), the structural the stronger lambda_max(Q) < lambda_min(P).
    """
    cc = cost_constants(design, reading)
    lam_p = cc.lam_p_max if reading == "literal" else cc.lam_p_min
    parts = {"c_positive": cc.c, "eigen_order": lam_p - cc.lam_q_max}
    margin = min(parts.values())
    values = {
        "c": cc.c,
        "lambda_max_Q": cc.lam_q_max,
        "lambda_max_P": cc.lam_p_max,
        "lambda_min_P": cc.lam_p_min,
        "mu": cc.mu,
        "L_c": cc.L_c,
        "L_v": cc.L_v(epsilon) if epsilon is not None else None,
        "L_v_per_epsilon": cc.lv_per_eps,
        "epsilon": epsilon,
        "sub_margins": parts,
    }
    return ReadingResult(
        HOLDS if margin > 0 else FAILS,
        values,
        margin,
        {
            "kind": "closed_form",
            "argument": "L - c||e||^2 = e^T (Q - cI) e + u^T R u >= 0 iff c <= "
            "lambda_min(Q); ||dL/dx|| = ||2Qe|| <= 2 ||Q|| mu",
        },
        dict(cc.derivation),
    )


# --------------------------------------------------------------------------- the condition

from .condition import Condition, ReadingContext, num  # noqa: E402
from .units import MarginUnit  # noqa: E402


@dataclass(frozen=True)
class _Lemma2(Condition):
    def evaluate(self, ctx: ReadingContext) -> ReadingResult:
        return evaluate(ctx.design, ctx.reading, ctx.terminal.epsilon)

    def exact_margins(self, ctx: ReadingContext) -> list[Any]:
        """c = lambda_min(Q) > 0 and lambda(P) - lambda_max(Q) > 0 (both strict), exactly."""
        from .exact_terms import Margin, cost

        cc = cost(ctx.design, ctx.reading)
        return [
            Margin(cc.c, strict=True, label="c > 0"),
            Margin(cc.alpha(ctx.reading) - cc.lam_q_max, strict=True, label="lambda(Q) < lambda(P)"),
        ]

    def summary(self, result: ReadingResult) -> str:
        v = result.values
        order = v.get("sub_margins", {}).get("eigen_order")
        state = "holds" if result.verdict == HOLDS else "fails"
        return (
            f"c = lambda_min(Q) = {num(v.get('c'))}; lambda(P) - lambda_max(Q) = "
            f"{num(order)} ({state}); L_c = {num(v.get('L_c'))}"
        )


CONDITION = _Lemma2(
    "lemma2.cost_bounds",
    "Cost lower bound and Lipschitz constants",
    "(15), (16)",
    "c = lambda_min(Q) > 0, mu finite, lambda(Q) < lambda(P)",
    margin_unit=MarginUnit(
        "1", "least of c = lambda_min(Q) and lambda(P) - lambda_max(Q) (eigenvalues of the cost weights)"
    ),
)
__all__ += ["CONDITION"]
