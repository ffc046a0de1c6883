"""The path-following terminal claims on the **nonlinear** error map, as ForallProblems.

Let xi = (e, psi), T = {xi^T P_T xi <= 1}, K = (k_e, k_psi), u_r the cruise surge, and the
Euler map of :mod:`.dynamics` with u = u_r, q = K xi: e+ = e - dt u_r sin psi + d,
psi+ = psi + dt K xi, where |d| <= gamma, the vehicle's one-step error (:func:`.dynamics.gamma`:
the heave's dt w_bar plus the held-input flow's u_bar q_bar dt^2 / 2, so the claims hold for the
continuous plant (2) with zero-order-hold inputs; psi+ is exact for it). Every number is the exact
rational of its decimal (the values a repaired design file holds).

==============================  ===============================================  ============
claim (each "g <= 0" on T)       meaning                                          label
==============================  ===============================================  ============
xi+^T P_T xi+ - 1                robust invariance; equivalently f(T) in T ~ D    ``invariance``
(K xi)^2 - q_bar^2               |q| <= q_bar (admissibility, Eq. 14)             ``pitch_rate``
+-(theta_l + psi) - theta_bar     |theta_l + psi| <= theta_bar, extreme legs       ``pitch``
psi^2 - psi_s^2                  T inside the sector of the inclusion             ``sector``
V(xi+) - V(xi) + L (d = 0)       nominal decrease (the analogue of Eq. 17)        ``decrease``
same, sin psi -> s, sector        the decrease for every (e, psi, s) of the         ``decrease_sector``
                                 sector: homogeneous, so certifiable at the origin
==============================  ===============================================  ============

The decrease is zero at xi = 0, so no enclosure of a box around the origin settles the nonlinear
``decrease`` problem (it is still searched for counterexamples); ``decrease_sector`` replaces
sin psi by a free s with (s - sigma_s psi)(psi - s) >= 0, a quadratic form in (e, psi, s) that the
interval engine's homogeneous reduction certifies. With ``sector`` (T within |psi| <= psi_s) and
:func:`sector_fact` (s = sin psi satisfies the sector there), it implies ``decrease``.

The invariance and decrease problems carry the sector fact (sin psi - sigma_s psi)(psi - sin psi) >= 0 as a
constraint, which the SOS engine uses as a multiplier; that fact holds on |psi| <= psi_s for
sigma_s <= sin(psi_s)/psi_s (sin psi / psi decreases on (0, pi)), checked in arb by
:func:`sector_fact`, so the constraint removes no point of T and the claim is the one on the
nonlinear map.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import sympy as sp
from flint import arb

from ..certify.problem import ForallProblem
from ..design import Design
from .dynamics import gamma_exact
from .synthesis import TerminalIngredients, stage_weights

__all__ = ["E", "PSI", "D", "SIN", "forall_problems", "sector_fact", "SectorFact", "rational"]

E, PSI, D = sp.symbols("e psi d", real=True)
SIN = sp.Symbol("s", real=True)  # stands for sin psi in the homogeneous decrease claim


def rational(v: float) -> sp.Rational:
    """A decimal value as the exact rational it prints as (12 significant digits)."""
    return sp.Rational(f"{float(v):.12g}")


@dataclass(frozen=True)
class SectorFact:
    """sigma_s <= sin(psi_s)/psi_s, proven in arb (``holds``), for the rational psi_s, sigma_s."""

    psi_s: sp.Rational
    sigma_s: sp.Rational
    holds: bool
    lower_bound: float


def sector_fact(psi_s: sp.Rational) -> SectorFact:
    """A rational sigma_s just below sin(psi_s)/psi_s, with the arb proof of the inequality."""
    psi = arb(psi_s.p) / psi_s.q
    ball = psi.sin() / psi
    sigma = sp.Rational(math.floor(float(ball.lower()) * 10**9) - 1, 10**9)
    ok = bool(arb(sigma.p) / sigma.q < ball) and 0 < psi_s < sp.pi
    return SectorFact(psi_s, sigma, ok, float(ball.lower()))


def _mat(m: tuple[tuple[float, float], tuple[float, float]]) -> sp.Matrix:
    return sp.Matrix([[rational(v) for v in row] for row in m])


def _bound(x: float) -> sp.Rational:
    """A rational a little above x (box half-widths)."""
    return sp.Rational(math.ceil(x * 1.02 * 10**6) + 1, 10**6)


def forall_problems(
    design: Design, ti: TerminalIngredients, legs: tuple[sp.Expr, ...], th_bar: sp.Expr, q_bar: sp.Expr
) -> list[tuple[str, ForallProblem]]:
    """(label, problem) for every claim of the module table."""
    dt = rational(design.mpc.dt)
    ur = rational(ti.cruise_speed)
    gam = gamma_exact(design)
    ke, kp = (rational(g) for g in ti.gain)
    pt, pv = _mat(ti.terminal_set), _mat(ti.terminal_cost)
    q_e, q_p, r_q = (rational(v) for v in stage_weights(design))
    e_ext, p_ext = ti.extents
    psi_s = rational(ti.sector)
    # the psi box stays inside the sector, so the sector fact below holds on the whole box
    be, bp = _bound(e_ext), min(_bound(p_ext), psi_s)
    fact = sector_fact(psi_s)
    s = sp.sin(PSI)
    in_sector = sp.expand(-(s - fact.sigma_s * PSI) * (PSI - s))
    xi = sp.Matrix([E, PSI])
    in_t = sp.expand((xi.T * pt * xi)[0] - 1)
    q_law = ke * E + kp * PSI
    nxt = sp.Matrix([E - dt * ur * sp.sin(PSI) + D, PSI + dt * q_law])
    box2 = ((-be, be), (-bp, bp))
    out: list[tuple[str, ForallProblem]] = []
    out.append(
        (
            "invariance",
            ForallProblem(
                name="pathfollow.invariance",
                variables=(E, PSI, D),
                box=(*box2, (-gam, gam)),
                objective=sp.expand((nxt.T * pt * nxt)[0] - 1),
                constraints=(in_t, in_sector),
                description="xi in T, |d| <= gamma => xi+ in T (robust invariance; f(T) in T ~ D)",
            ),
        )
    )
    out.append(
        (
            "pitch_rate",
            ForallProblem(
                name="pathfollow.pitch_rate",
                variables=(E, PSI),
                box=box2,
                objective=sp.expand(q_law**2 - q_bar**2),
                constraints=(in_t,),
                description="|K xi| <= q_bar on T",
            ),
        )
    )
    out.append(
        (
            "sector",
            ForallProblem(
                name="pathfollow.sector",
                variables=(E, PSI),
                box=box2,
                objective=PSI**2 - psi_s**2,
                constraints=(in_t,),
                description="|psi| <= psi_s on T (the inclusion's sector)",
            ),
        )
    )
    for sign, thl in ((1, max(legs, key=float)), (-1, min(legs, key=float))):
        out.append(
            (
                "pitch",
                ForallProblem(
                    name=f"pathfollow.pitch[{'+' if sign > 0 else '-'}, theta_l={sp.sstr(thl)}]",
                    variables=(E, PSI),
                    box=box2,
                    objective=sign * (thl + PSI) - th_bar,
                    constraints=(in_t,),
                    description="|theta_l + psi| <= theta_bar on T (linear in theta_l: extreme legs)",
                ),
            )
        )
    nominal = nxt.subs(D, 0)
    dec = (nominal.T * pv * nominal)[0] - (xi.T * pv * xi)[0] + q_e * E**2 + q_p * PSI**2 + r_q * q_law**2
    out.append(
        (
            "decrease",
            ForallProblem(
                name="pathfollow.decrease",
                variables=(E, PSI),
                box=box2,
                objective=sp.expand(dec),
                constraints=(in_t, in_sector),
                description="V(xi+) - V(xi) + L(xi, K xi) <= 0 on T, w = 0 (sector fact: see sector_fact)",
            ),
        )
    )
    sec = -(SIN - fact.sigma_s * PSI) * (PSI - SIN)
    out.append(
        (
            "decrease_sector",
            ForallProblem(
                name="pathfollow.decrease_sector",
                variables=(E, PSI, SIN),
                box=(*box2, (-psi_s, psi_s)),
                objective=sp.expand(dec.subs(s, SIN)),
                constraints=(sp.expand(sec),),
                description="V - V + L <= 0 for every s with (s - sigma_s psi)(psi - s) >= 0 (all e): "
                "with the sector fact, the decrease on T of the nonlinear map",
            ),
        )
    )
    return out
