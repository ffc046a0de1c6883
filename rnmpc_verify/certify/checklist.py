"""The checklist: every condition of the paper for a design, in each reading, with its verdict.

Closed-form conditions are computed by the theory modules; every for-all statement over a set is
stated as a :class:`ForallProblem` (:func:`forall_problems`) and decided only through
:func:`rnmpc_verify.certify.decide`, whose evidence is embedded verbatim.

Conditions (stable ids of DESIGN.md), in dependency order:

================================  ==========================  ==================================
id                                 equation                    decided by
================================  ==========================  ==================================
property1.lipschitz                (7)                         for-all over X x X x U
lemma1.prediction_error            (8)                         closed form (:mod:`theory.lemma1`)
remark3.tightened_sets             Remark 3, (9d), (13), (32)  closed form (:mod:`theory.remark3`)
lemma2.cost_bounds                 (15), (16)                  closed form (:mod:`theory.lemma2`)
eq21.terminal_gains                (21)                        closed form (:mod:`theory.eq21`)
assumption3.terminal_decrease      (17), (20)                  for-all over Phi
theorem1.terminal_invariance       Theorem 1, (22), (23)       for-all over Phi and (22)
assumption2.terminal_region        Assumption 2, [26]          for-all: Phi in X, Phi in X_{N-1}
terminal.input_admissible          (14), (19)                  for-all: kappa(Phi) in U
eq23.terminal_level                (23)                        closed form (:mod:`theory.eq23`)
eq33.horizon                       (33)                        closed form (:mod:`theory.eq33`)
theorem2.recursive_feasibility     (34)                        closed form (:mod:`theory.theorem2`)
theorem3.iss_region                (35)                        closed form (:mod:`theory.theorem3`)
================================  ==========================  ==================================
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any

import sympy as sp

from .. import model
from ..design import Design
from ..settings import FAILS, HOLDS, INCONCLUSIVE, READINGS
from . import decide
from .problem import CERTIFIED, REFUTED, Decision, ForallProblem

__all__ = ["forall_problems", "FORALL_IDS", "legs_exact", "exact_deg"]

FORALL_IDS = ("property1.lipschitz", "assumption3.terminal_decrease",
              "theorem1.terminal_invariance", "assumption2.terminal_region",
              "terminal.input_admissible")


def exact_deg(deg: float) -> sp.Expr:
    """A file angle in degrees as an exact radian value (45.0 -> pi/4)."""
    return sp.Rational(repr(float(deg))) * sp.pi / 180


def _q(v: float) -> sp.Rational:
    """A decimal file value as the exact rational it denotes (0.06 -> 3/50)."""
    return sp.Rational(repr(float(v)))


def legs_exact(design: Design) -> tuple[sp.Expr, ...]:
    """theta_l of Eq. (1) for each leg, exactly, deduplicated in order."""
    raw = design.raw["mission"]
    pts = [raw["start"][:2], *raw["waypoints"]]
    out: list[sp.Expr] = []
    for (x0, z0), (x1, z1) in zip(pts, pts[1:]):
        th = -sp.atan((_q(z1) - _q(z0)) / (_q(x1) - _q(x0)))
        if th not in out:
            out.append(th)
    return tuple(out)


def _matrix_exact(m: tuple[tuple[float, ...], ...]) -> sp.Matrix:
    return sp.Matrix([[_q(v) for v in row] for row in m])


def forall_problems(design: Design, reading: str) -> list[tuple[str, ForallProblem]]:
    """(condition id, problem) for every for-all condition of the reading (see module table).

    Variables of the terminal problems are the errors e = (e_x, e_z, e_theta) = x - x_l; one
    problem per distinct leg pitch theta_l where the statement depends on it. Box bounds are
    exact (decimal file values as rationals, angles as multiples of pi); eps and eps_f are those
    of :func:`theory.eq23.terminal_parameters` (the design's, the chosen, or the fallback).
    """
    from ..theory import eq20, property1
    from ..theory.common import check_reading
    from ..theory.eq23 import terminal_parameters
    from ..theory.lemma1 import tightening_radii

    check_reading(reading)
    raw = design.raw
    dt = _q(design.mpc.dt)
    th_bar = exact_deg(raw["limits"]["pitch_max_deg"])
    th_t = exact_deg(raw["terminal"]["pitch_max_deg"])
    q_bar = exact_deg(raw["limits"]["pitch_rate_max_deg"])
    u_bar, u_min = _q(design.limits.surge_max), _q(design.limits.surge_min)
    k1, k2 = _q(design.terminal.k1), _q(design.terminal.k2)
    out: list[tuple[str, ForallProblem]] = []

    # Property 1 over X x X x U (the position part of X only enters through differences).
    lf = property1.lipschitz_exact(design, reading)
    vs, obj = property1.lipschitz_objective(lf)
    (x0, x1), (z0, z1) = raw["mission"]["workspace"]
    wx, wz = _q(x1) - _q(x0), _q(z1) - _q(z0)
    out.append(("property1.lipschitz", ForallProblem(
        name=f"property1.lipschitz[{reading}]", variables=vs,
        box=((-wx, wx), (-wz, wz), (-th_bar, th_bar), (-th_bar, th_bar), (u_min, u_bar)),
        objective=obj.subs(model.DT_SYM, dt),
        description=f"||f(x1,u) - f(x2,u)||^2 <= L_f^2 ||x1 - x2||^2 with L_f = {lf}")))

    tp = terminal_parameters(design, reading)
    if tp.epsilon is None:
        return out
    eps = sp.Rational(tp.epsilon)
    eps_f = sp.Rational(tp.epsilon_f)
    ex, ez, eth = eq20.E_SYM
    e_vars = (ex, ez, eth)
    box = ((-eps, eps),) * 3
    ball = ex**2 + ez**2 + eth**2 - eps**2
    gains = {eq20.K1: k1, eq20.K2: k2, model.DT_SYM: dt}

    qm, rm, pm = (_matrix_exact(m) for m in (design.mpc.Q, design.mpc.R, design.mpc.P))
    if reading == "literal":
        delta = eq20.printed_expr((qm[0, 0], qm[1, 1], qm[2, 2]), (rm[0, 0], rm[1, 1]))
    else:
        delta = eq20.decrease_expr(qm, rm, pm)
    delta = delta.subs(gains)
    e_next = eq20.next_error().subs(gains)
    th_next = eq20.THETA + k2 * eth * dt
    v_next = sp.expand((e_next.T * pm * e_next)[0])
    tr = tightening_radii(design, reading)
    r_last = sp.Rational(tr.pitch[design.mpc.horizon - 1])

    for i, thl in enumerate(legs_exact(design)):
        at = {eq20.THETA: thl + eth}
        tag = f"[{reading}, theta_l={sp.sstr(thl)}]"
        out.append(("assumption3.terminal_decrease", ForallProblem(
            name=f"assumption3.terminal_decrease{tag}", variables=e_vars, box=box,
            objective=sp.expand(delta.subs(at)), constraints=(ball,),
            description="V(f(x,kappa)) - V(x) + L(x,kappa) <= 0 on Phi (Eq. 17)")))
        theta = thl + eth
        in22 = (4 * ez**2 - ex**2, -theta * ez, ex, theta**2 - th_t**2)
        claims = {
            "V(x+) <= eps_f": v_next - eps_f,
            "2|z+ - z_l| <= |x+ - x_l|": 4 * e_next[1] ** 2 - e_next[0] ** 2,
            "-theta+ (z+ - z_l) <= 0": -th_next * e_next[1],
            "x+ - x_l <= 0": e_next[0],
            "|theta+| <= pi/4": th_next**2 - th_t**2,
        }
        for label, g in claims.items():
            out.append(("theorem1.terminal_invariance", ForallProblem(
                name=f"theorem1.terminal_invariance{tag}: {label}", variables=e_vars, box=box,
                objective=sp.expand(g.subs(at)), constraints=(ball, *in22),
                description=f"x in Phi and (22) => {label} at x+ = f(x, kappa(x)) (Theorem 1)")))
        for label, bound in (("Phi in X", th_bar), ("Phi in X_{N-1}", th_bar - r_last)):
            for sign in (1, -1):
                out.append(("assumption2.terminal_region", ForallProblem(
                    name=f"assumption2.terminal_region{tag}: {label}, "
                         f"{'+' if sign > 0 else '-'}theta <= {sp.sstr(bound)}",
                    variables=e_vars, box=box, objective=sign * theta - bound,
                    constraints=(ball,),
                    description=f"{label}: |theta_l + e_theta| <= {sp.sstr(bound)} on Phi")))
    law = eq20.kappa().subs(gains)
    for label, g in (("u >= u_under", u_min - law[0]), ("u <= u_bar", law[0] - u_bar),
                     ("|q| <= q_bar", law[1] ** 2 - q_bar**2)):
        out.append(("terminal.input_admissible", ForallProblem(
            name=f"terminal.input_admissible[{reading}]: {label}", variables=e_vars, box=box,
            objective=sp.expand(g), constraints=(ball,),
            description=f"kappa(Phi) in U: {label} for every x in Phi")))
    return out
