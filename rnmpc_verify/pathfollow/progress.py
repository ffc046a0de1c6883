"""Progress along every leg and a certified arrival time: ``pathfollow.progress``.

Let u_min, u_bar be the surge bounds of U (14), w_bar the heave bound (Assumption 1), theta_bar
the pitch bound of X (13), theta_l the pitch of leg l (Eq. 1), psi = theta - theta_l, s the
along-track coordinate of the leg frame (:mod:`.dynamics`), L_l the leg's length, s_sw(l) <= 0
its switching point (:func:`.terrain.switch_points`; 0 on the last leg), W = (u_bar + w_bar) dt
the switching window, back_l the reach behind the leg's start where it may be entered
(:func:`.terrain.reach`), dt the sample time.

=============================================  ========================================  ================
symbol                                          meaning                                   code
=============================================  ========================================  ================
s_dot = u cos psi + w sin psi                   along-track speed, from the model's (2)   along_track_rate
psi_bar_l = theta_bar + |theta_l|               the largest |psi| the OCP's pitch row     ``psi_max_deg``
                                                |theta_l + psi| <= theta_bar allows
v_l = u_min cos psi_bar_l - w_bar sin psi_bar_l  the certified floor of s_dot on leg l     ``floor``
D_l = back_l + L_l + s_sw(l) + W                along-track distance to the window's end  ``distance``
t_l = t_{l-1} + D_l / v_l + dt                  certified time by which leg l is left     ``arrival_times_s``
=============================================  ========================================  ================

Why the floor holds for the vehicle (the continuous plant (2), inputs held over each dt, any
measurable |w(t)| <= w_bar): while leg l's OCP is feasible (``pathfollow.recursive_feasibility``,
carried across the switches by ``pathfollow.leg_switch``) the applied surge lies in
[u_min, u_bar] and every sample's pitch satisfies |theta_k| <= theta_bar (psi is exact given q,
so the pitch row binds the vehicle, not only the prediction); between samples theta is linear in
t (q held), so it stays between two admissible values, and |psi(t)| <= psi_bar_l at every
instant. For a = |psi| in [0, pi/2], u cos a - w_bar sin a decreases in a (its derivative is
-u sin a - w_bar cos a <= 0), so s_dot >= u cos psi - w_bar |sin psi| >= v_l. Where v_l > 0
(then psi_bar_l < pi/2) s increases at least at v_l: the vehicle never falls back behind its
point of entry (the premise :mod:`.terrain` needed), and it reaches the far end of the switching
window, s = L_l + s_sw(l) + W (measured from the leg's start), within D_l / v_l of entering the
leg, at the latest; the switch happens within the window (at its first sample, or, with a rule
that waits for a proved state, by the window's end), so at the next sample, within dt more.
Summed over the legs, t_l bounds the time at which leg l is left; on the last leg (no window)
t_l bounds when the vehicle is abeam the final waypoint (s >= 0 there, |e| <= e_bar by
``pathfollow.iss``; reaching the arrival radius R_d is not claimed when e_bar > R_d).

The condition fails where some v_l <= 0: with u_min = 0 and w_bar > 0 the heave can hold a
pitched vehicle (w = -w_bar sign(sin psi) cancels any surge the OCP may set to 0), so no
progress, and no arrival time, can be certified; the remedy is a surge floor u_min > w_bar
tan psi_bar_l (:func:`surge_floor`, what ``repair`` sets). The exact terms
u_min cos(theta_bar -+ theta_l) - w_bar sin(theta_bar -+ theta_l) > 0 (both ends of the psi range)
are settled in arb by the kernel (:func:`exact_margins`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache
from typing import Any

import sympy as sp

from .. import model
from ..design import Design
from ..theory.common import ReadingResult
from ..theory.condition import num
from ..theory.monotone import Monotone, Rate
from ..theory.units import MarginUnit
from .condition import STRUCTURAL, ClosedFormCondition
from .conditions import ISS, LEG_SWITCH

__all__ = [
    "along_track_rate",
    "floors",
    "surge_floor",
    "evaluate",
    "exact_margins",
    "arrival_times",
    "ProgressCondition",
    "CONDITION",
]


@cache
def along_track_rate() -> sp.Expr:
    """s_dot of the leg frame, derived from the model (:func:`.dynamics.continuous_error`)."""
    from .dynamics import continuous_error

    return continuous_error()[1]


def _floor_at(u_min: float, w_bar: float, psi_bar: float) -> float:
    """v = u_min cos psi_bar - w_bar sin psi_bar: s_dot's value at u = u_min, w = -w_bar, |psi| =
    psi_bar, read off the model's rate (a check that the rate is u cos psi + w sin psi)."""
    from .dynamics import PSI

    u, w = model.U_SYM[0], model.W_SYM
    return float(along_track_rate().subs({u: u_min, w: -w_bar, PSI: psi_bar}))


def floors(design: Design) -> list[tuple[float, float]]:
    """(psi_bar_l, v_l) for every leg (the module table)."""
    lim = design.limits
    out = []
    for th in design.mission.reference_pitches():
        psi_bar = lim.pitch_max + abs(th)
        out.append((psi_bar, _floor_at(lim.surge_min, lim.heave_max, psi_bar)))
    return out


def surge_floor(design: Design, speed: float) -> float:
    """The least u_min whose floor on every leg is at least ``speed`` [m/s of along-track speed]:
    max_l (speed + w_bar sin psi_bar_l) / cos psi_bar_l (inf where some psi_bar_l >= pi/2)."""
    lim = design.limits
    need = 0.0
    for th in design.mission.reference_pitches():
        a = lim.pitch_max + abs(th)
        if not (a < math.pi / 2):
            return math.inf
        need = max(need, (speed + lim.heave_max * math.sin(a)) / math.cos(a))
    return need


def arrival_times(design: Design, reading: str) -> list[dict[str, Any]] | None:
    """Per leg: its floor, the distance D_l to its switching line and the certified time t_l
    (None where no floor is positive or the corridor and switching points are unknown)."""
    from .conditions import corridor, terminal
    from .terrain import leg_points, reach, switch_points

    fl = floors(design)
    if any(not (v > 0) for _, v in fl):
        return None
    sw = switch_points(design, reading)
    e_bar = corridor(design, terminal(design).ingredients)
    if sw is None or not math.isfinite(e_bar):
        return None
    pts = leg_points(design)
    legs = len(pts) - 1
    s_sw = [0.0 if s is None else min(0.0, float(s)) for s in sw] + [0.0] * (legs - len(sw))
    dt = design.mpc.dt
    win = (design.limits.surge_max + design.limits.heave_max) * dt
    t = 0.0
    out = []
    for j, ((back, _), (psi_bar, v)) in enumerate(zip(reach(design, e_bar, sw), fl, strict=True)):
        length = math.dist(pts[j], pts[j + 1])
        # the last leg: abeam the final waypoint (s >= 0), no window
        dist = max(0.0, back + length + s_sw[j] + (win if j < len(sw) else 0.0))
        t += dist / v + dt
        out.append(
            {
                "leg": j,
                "theta_l_deg": math.degrees(design.mission.reference_pitches()[j]),
                "psi_max_deg": math.degrees(psi_bar),
                "floor": v,
                "length": length,
                "reach_back": back,
                "switch_point": s_sw[j],
                "distance": dist,
                "time_on_leg": dist / v + dt,
                "arrival_time": t,
            }
        )
    return out


def evaluate(design: Design, reading: str) -> Any:
    """pathfollow.progress: every leg's floor v_l > 0, and the arrival times from it."""
    from ..settings import FAILS, HOLDS
    from ..theory.common import ReadingResult, check_reading

    check_reading(reading)
    lim = design.limits
    fl = floors(design)
    worst = min(range(len(fl)), key=lambda j: fl[j][1])
    margin = fl[worst][1]
    values: dict[str, Any] = {
        "surge_min": lim.surge_min,
        "heave_max": lim.heave_max,
        "pitch_max_deg": math.degrees(lim.pitch_max),
        "floors": [{"leg": j, "psi_max_deg": math.degrees(a), "floor": v} for j, (a, v) in enumerate(fl)],
        "worst_leg": worst,
        "margin_units": "m/s of along-track speed (the certified floor of s_dot)",
    }
    ev: dict[str, Any] = {
        "kind": "closed_form",
        "inequality": "u_min cos(theta_bar + |theta_l|) - w_bar sin(theta_bar + |theta_l|) > 0, every leg",
        "lhs": margin,
        "rhs": 0.0,
    }
    if not (margin > 0):
        a = fl[worst][0]
        if lim.surge_min == 0 and lim.heave_max > 0:
            why = (
                f"u_min = 0 with w_bar = {lim.heave_max:g} m/s: the heave can hold the vehicle (the OCP "
                "may set the surge to 0), so no progress is certified; a surge floor u_min > "
                f"w_bar tan(psi_bar) = {lim.heave_max * math.tan(a):.4g} m/s is needed on leg {worst}"
            )
        elif not (a < math.pi / 2):
            why = f"leg {worst}: theta_bar + |theta_l| = {math.degrees(a):.4g} deg >= 90 deg"
        else:
            why = (
                f"leg {worst}: u_min = {lim.surge_min:g} m/s <= w_bar tan(psi_bar) = "
                f"{lim.heave_max * math.tan(a):.4g} m/s (psi_bar = {math.degrees(a):.4g} deg)"
            )
        values["blocking"] = why
        return ReadingResult(FAILS, values, margin, ev)
    times = arrival_times(design, reading)
    values["legs"] = times  # per leg: floor, distance, time on the leg, arrival_time (cumulative)
    values["speed_floor"] = margin
    values["arrival_times_s"] = None if times is None else [leg["arrival_time"] for leg in times]
    if times is None:
        values["arrival_note"] = "no corridor or switching points: the arrival times are not derived"
    return ReadingResult(HOLDS, values, margin, ev)


def exact_margins(design: Design, reading: str) -> list[Any]:
    """u_min cos(theta_bar -+ theta_l) - w_bar sin(theta_bar -+ theta_l) > 0 for every leg (both
    ends of the psi range; the smaller is v_l), exactly (file decimals, pi, atan)."""
    from ..theory.exact import exact_decimal, exact_deg, legs_exact
    from ..theory.exact_terms import Margin

    raw = design.raw["limits"]
    u_min, w_bar = exact_decimal(raw["surge_min"]), exact_decimal(raw["heave_max"])
    th_bar = exact_deg(raw["pitch_max_deg"])
    out = []
    for j, th in enumerate(legs_exact(design)):
        for sg, name in ((1, "+"), (-1, "-")):
            a = th_bar + sg * th
            out.append(Margin(u_min * sp.cos(a) - w_bar * sp.sin(a), strict=True, label=f"v[{j}{name}]"))
    return out


@dataclass(frozen=True)
class ProgressCondition(ClosedFormCondition):
    """pathfollow.progress: a positive floor of the along-track speed on every leg, and the
    certified arrival times it gives (:func:`evaluate`); repair raises the surge floor."""

    def summary(self, result: ReadingResult) -> str:
        v: dict[str, Any] = result.values
        if v.get("blocking"):
            return f"{result.verdict}: {v['blocking']}"
        times = v.get("arrival_times_s")
        last = f", last leg left by t = {num(times[-1])} s" if times else ""
        return f"{result.verdict}: along-track speed >= {num(result.margin)} m/s{last}"


def floor_rates(design: Design, w: sp.Symbol) -> tuple[Rate, ...]:
    """-v of every leg and end of its psi range, w_bar symbolic (:func:`exact_margins`' terms)."""
    from ..theory.exact import exact_decimal, exact_deg, legs_exact

    raw = design.raw["limits"]
    u_min, th_bar = exact_decimal(raw["surge_min"]), exact_deg(raw["pitch_max_deg"])
    return tuple(
        Rate(f"-v[{j}{name}]", w * sp.sin(th_bar + sg * th) - u_min * sp.cos(th_bar + sg * th))
        for j, th in enumerate(legs_exact(design))
        for sg, name in ((1, "+"), (-1, "-"))
    )


#: over a box of w_bar: the verdict is the sign of the floors v_l alone (the arrival times are
#: values), and each floor u_min cos a - w_bar sin a falls as w_bar grows where sin a >= 0
MONOTONE = Monotone(
    "limits.heave_max",
    "its verdict is v > 0 for every floor v = u_min cos a - w_bar sin a (a = theta_bar -+ theta_l): "
    "each -v is a rate, so a floor positive at the larger w_bar is positive at the smaller (the "
    "arrival times are values, not the verdict)",
    floor_rates,
)

CONDITION = ProgressCondition(
    "pathfollow.progress",
    "Progress along every leg, and certified arrival times",
    "path following (along-track rate of (2) on the pitch set (13), inputs (14))",
    "s_dot >= u_min cos(theta_bar + |theta_l|) - w_bar sin(theta_bar + |theta_l|) > 0 on every leg "
    "for the sampled plant, so each leg's switching window is passed by t_l = t_{l-1} + D_l / v_l + dt",
    depends_on=(ISS.id, LEG_SWITCH.id),
    readings=STRUCTURAL,
    monotone=(MONOTONE,),
    margin_unit=MarginUnit("m/s", "least certified along-track speed floor over the legs (s_dot >= it)"),
    decide=evaluate,
    margins=exact_margins,
)
