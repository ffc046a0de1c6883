"""Theorem 1 with (22)-(23): for x in Phi, the local law kappa maps x+ = f(x, kappa(x)) into
X_terminal = {V <= eps_f} intersected with the set (22).

Let e = x - x_l (:data:`lemma2.E_SYM`), theta = theta_l + e_theta the absolute pitch, e+ the
nominal next error (:func:`eq20.next_error`), theta+ = theta + k2 e_theta dt, theta_T the pitch
bound of (22) (``terminal.pitch_max``).

=========================  ======================================  =========================
paper                       meaning                                 code
=========================  ======================================  =========================
2|z - z_l|/|x - x_l| <= 1   cone (22a), as 4 e_z^2 - e_x^2 <= 0      :func:`set22`
-theta (z - z_l) <= 0       sign (22b), absolute theta               :func:`set22`
x - x_l <= 0                (22c), makes u = k1 e_x >= 0             :func:`set22`
|theta| <= pi/4             (22d), as theta^2 - theta_T^2 <= 0       :func:`set22`
V(x+) <= eps_f              the level of X_subterminal (23)          :func:`claims`
=========================  ======================================  =========================

The proof bounds V(x+) <= V(x) - L(x, kappa) <= (lambda_P - c) eps^2 using (20) <= 0, which it
gets from (21) and (22) at x; so the hypothesis actually used is x in Phi and (22). The claims
at x+ are the level and each inequality of (22), every one an inequality "g <= 0" for the
checklist's for-all problems (absolute values squared so that the forms stay polynomial in
e, cos and sin).
"""

from __future__ import annotations

import sympy as sp

from .. import model
from .eq20 import K2, THETA, next_error
from .lemma2 import E_SYM

__all__ = ["set22", "claims"]


def set22(theta: sp.Expr, theta_t: sp.Expr) -> tuple[sp.Expr, ...]:
    """The inequalities of (22) at the current state, each as g <= 0."""
    ex, ez, _ = E_SYM
    return (4 * ez**2 - ex**2, -theta * ez, ex, theta**2 - theta_t**2)


def claims(
    p: sp.Matrix, eps_f: sp.Expr, theta_t: sp.Expr, subs: dict[sp.Symbol, sp.Expr]
) -> dict[str, sp.Expr]:
    """Theorem 1's conclusions at x+ (each g <= 0), with gains / dt substituted by ``subs``."""
    _, _, eth = E_SYM
    e_next = next_error().subs(subs)
    th_next = THETA + (K2 * model.DT_SYM).subs(subs) * eth
    v_next = sp.expand((e_next.T * p * e_next)[0])
    return {
        "V(x+) <= eps_f": v_next - eps_f,
        "2|z+ - z_l| <= |x+ - x_l|": 4 * e_next[1] ** 2 - e_next[0] ** 2,
        "-theta+ (z+ - z_l) <= 0": -th_next * e_next[1],
        "x+ - x_l <= 0": e_next[0],
        "|theta+| <= pi/4": th_next**2 - theta_t**2,
    }


# --------------------------------------------------------------------------- the condition

from dataclasses import dataclass  # noqa: E402

from .condition import ForallCondition, ReadingContext  # noqa: E402
from .units import MarginUnit  # noqa: E402


@dataclass(frozen=True)
class _Theorem1(ForallCondition):
    """Each claim of :func:`claims` on Phi and (22), one problem per leg pitch theta_l (the
    pitch claim, convex in theta_l, only at the extreme legs)."""

    def problems(self, ctx: ReadingContext) -> list:
        from ..certify.problem import ForallProblem
        from .exact import exact_deg, matrix_exact, terminal_frame

        fr = terminal_frame(ctx)
        if fr is None:
            return []
        th_t = exact_deg(ctx.design.raw["terminal"]["pitch_max_deg"])
        got = claims(matrix_exact(ctx.design.mpc.P), fr.eps_f, th_t, fr.gains)
        out = []
        for thl in fr.legs:
            theta = thl + fr.variables[2]
            in22 = set22(theta, th_t)
            tag = f"[{ctx.reading}, theta_l={sp.sstr(thl)}]"
            for label, g in got.items():
                if label.startswith("|theta+|") and thl not in fr.extremes:
                    continue  # (theta_l + (1 + k2 dt) e_theta)^2 is convex in theta_l
                out.append(
                    ForallProblem(
                        name=f"{self.id}{tag}: {label}",
                        variables=fr.variables,
                        box=fr.box,
                        objective=sp.expand(g.subs({THETA: theta})),
                        constraints=(fr.ball, *in22),
                        description=f"x in Phi and (22) => {label} at x+ = f(x, kappa(x)) (Theorem 1)",
                    )
                )
        return out


CONDITION = _Theorem1(
    "theorem1.terminal_invariance",
    "kappa maps Phi and (22) into X_terminal",
    "Theorem 1, (22), (23)",
    "x in Phi with (22) => f(x,kappa(x)) in {V <= eps_f} and satisfies (22)",
    depends_on=("assumption3.terminal_decrease", "eq23.terminal_level"),
    margin_unit=MarginUnit(
        "mixed",
        "-max over Phi and (22) of the claims g <= 0 at x+: V(x+) - eps_f (cost), "
        "4 e_z^2 - e_x^2 (m^2), -theta+ e_z (rad m), e_x (m), theta+^2 - theta_T^2 (rad^2)",
    ),
)
__all__ += ["CONDITION"]
