"""The switching rule of the path follower, with the premise of the leg-switch claims checked in
the loop instead of assumed.

:mod:`.legswitch` certifies: from every xi = (e, psi) in T_l (the rational P_T of its claims)
with s in the window [s_sw, s_sw + W], W = (u_bar + w_bar) dt, leg l+1's OCP has a feasible plan.
The closed loop meets the window with states outside T_l too (the RNMPC does not keep the state
in T, and no certified bound brings it there: the ISS decrease Delta J <= -L + sigma leaves
D_pf = {q_e e^2 + q_psi psi^2 <= sigma} much larger than T). So the rule decides at each sample
of leg l (l not the last, the pair planned, legs not collinear):

======================  ===================================================  ==================
route                    when                                                 why leg l+1 starts
                                                                               feasible
======================  ===================================================  ==================
``terminal_set``         s in [s_sw, s_sw + W] and xi in T_l, both proved     the certified
                         here in arb (exact frame of the claims)              claims
``checked_plan``         s in [s_sw, s_sw + W], xi not proved in T_l, and     the plan itself
                         leg l+1's corridor OCP returns an answer that         (every row
                         passes the controller's check                          checked)
stay on leg l            s in [s_sw, s_sw + W], neither of the above          leg l's OCP stays
                                                                               feasible: no row
                                                                               reads s
``window_passed``        the first sample with s > s_sw + W                   not established:
                                                                               the event
                                                                               ``leg_switch_unproved``
======================  ===================================================  ==================

A checked plan meets every row of leg l+1's OCP within the check's tolerance, the standard of every
answer the loop applies; from it recursive feasibility carries on as from a certified one.
Leg l's rows (corridor, terminal, pitch, U) read only (e, psi), never s
(:mod:`rnmpc_verify.control.pathfollow_ocp`), so staying on leg l past the waypoint keeps the
recursive feasibility of ``pathfollow.recursive_feasibility``. Every sample of leg l has
s <= s_sw + W, the along-track bound ``pathfollow.terrain_clearance`` uses. How soon the state
enters T_l is not bounded by any certified claim, so the last route switches anyway (its positions
stay inside the terrain's reach) and says that this switch is outside the guarantee, as the
rejoin is. Collinear legs (the same T: e' = e, psi' = psi) switch at s >= s_sw; a pair with no
plan at s >= 0, as before (``pathfollow.leg_switch`` claims nothing for it).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import sympy as sp
from flint import arb, fmpq

from ..design import Design
from .certificates import rational
from .synthesis import TerminalIngredients

__all__ = ["Membership", "SwitchRule", "ROUTES"]

#: the routes of the module table, and the two that need no solve
ROUTES = ("stay", "terminal_set", "try", "window_passed", "collinear", "no_plan")


def _arb(r: sp.Rational) -> arb:
    return arb(fmpq(int(r.p), int(r.q)))


@dataclass(frozen=True)
class Membership:
    """Where a state stands for the switch from leg ``leg``: its along-track s and level
    xi^T P_T xi as arb balls' ends (floats, for events), and what is proved of them."""

    leg: int
    s: float
    level: float
    in_terminal_set: bool  # xi^T P_T xi <= 1 proved
    in_window: bool  # s_sw <= s <= s_sw + W proved
    past_window: bool  # s > s_sw + W proved


@dataclass(frozen=True)
class _Pair:
    theta: arb  # theta_l, exact frame of the claims
    end: tuple[arb, arb]  # waypoint l
    s_sw: arb | None  # None: no plan
    s_end: arb | None
    collinear: bool


class SwitchRule:
    """The rule of the module table for a design, its terminal ingredients and its switching points
    (``switch_points[l]``: s_sw of pair (l, l+1) as :func:`.legswitch.plan_switch` gives it)."""

    def __init__(
        self, design: Design, ti: TerminalIngredients, switch_points: tuple[float | None, ...]
    ) -> None:
        raw = design.raw["mission"]
        pts = [raw["start"][:2], *raw["waypoints"]]
        th_f = design.mission.reference_pitches()
        lim = design.limits
        win = (rational(lim.surge_max) + rational(lim.heave_max)) * rational(design.mpc.dt)
        (a, b), (_, c) = ((rational(v) for v in row) for row in ti.terminal_set)
        self._pt = (_arb(a), _arb(b), _arb(c))
        pairs = []
        for j, s in enumerate(switch_points):
            (x0, z0), (x_l, z_l) = ((rational(v) for v in pt[:2]) for pt in pts[j : j + 2])
            s_sw = None if s is None else rational(s)
            pairs.append(
                _Pair(
                    # theta_l = -atan(dz/dx) of the file's decimals, as leg_pitches_exact writes it
                    -_arb((z_l - z0) / (x_l - x0)).atan(),
                    (_arb(x_l), _arb(z_l)),
                    None if s_sw is None else _arb(s_sw),
                    None if s_sw is None else _arb(s_sw + win),
                    # the condition's test (floats of the same pitches)
                    th_f[j + 1] == th_f[j],
                )
            )
        self.pairs = tuple(pairs)

    def membership(self, leg: int, x: np.ndarray) -> Membership:
        """s and xi of state x in leg ``leg``'s exact frame, and the proved facts about them."""
        p = self.pairs[leg]
        sn, cs = p.theta.sin(), p.theta.cos()
        dx, dz = arb(float(x[0])) - p.end[0], arb(float(x[1])) - p.end[1]
        e = sn * dx + cs * dz
        s = cs * dx - sn * dz
        psi = arb(float(x[2])) - p.theta
        a, b, c = self._pt
        level = a * e * e + 2 * b * e * psi + c * psi * psi
        in_w = p.s_sw is not None and p.s_end is not None and bool(s >= p.s_sw) and bool(s <= p.s_end)
        past = p.s_end is not None and bool(s > p.s_end)
        return Membership(leg, float(s.mid()), float(level.mid()), bool(level <= 1), in_w, past)

    def route(self, leg: int, x: np.ndarray, s_float: float) -> tuple[str, Membership | None]:
        """The route (:data:`ROUTES`) at state x on leg ``leg`` (not the last), and the membership
        it rests on (None where only the float s was read: pairs with no plan, collinear legs)."""
        p = self.pairs[leg]
        if p.s_sw is None:  # no plan: the waypoint, as before
            return ("no_plan" if s_float >= 0.0 else "stay"), None
        m = self.membership(leg, x)
        if p.collinear:  # e' = e, psi' = psi: any s past s_sw will do (no claim reads it)
            past = m.in_window or m.past_window or s_float >= float(p.s_sw.mid())
            return ("collinear" if past else "stay"), m
        if m.past_window:
            return "window_passed", m
        if not m.in_window:
            return "stay", m
        return ("terminal_set" if m.in_terminal_set else "try"), m
