"""Remark 3, (9d), (13), (32): the tightened sets X_i = X ~ B_i are non-empty and still leave a way
past the obstacles the sonar can see.

Let r_i^p, r_i^theta denote the position and pitch tightening radii of step i
(:func:`lemma1.tightening_radii`), theta_bar the pitch bound of X, theta_l the legs' reference
pitches (Eq. 1), rho_i = R + d_min + r_i^p the tightened keep-out radius around a point obstacle
(r_o = 0, the smallest circle (29) can give), D = l_B + R_sonar the farthest a point the sonar
sees can be from O_B.

For every step i = 1..N-1 at which (9d) applies:

* pitch: theta_bar - r_i^theta >= max_l |theta_l| (X_i is non-empty in pitch and still admits the
  pitch of every leg of the mission; with < 0 it is empty);
* position: rho_i <= D (an obstacle the sonar has just seen does not already cover the vehicle's
  own position in X_i; otherwise X_i excludes the vehicle the moment the obstacle appears, since
  the vehicle may stop (u_under = 0) but not jump). This is necessary, not sufficient, for a path
  past the obstacle.

Margin: the smaller relative slack, min over i of (theta_bar - r_i^theta - max|theta_l|)/theta_bar
and (D - rho_i)/D (dimensionless, so the two kinds compare).
"""

from __future__ import annotations

from ..design import Design
from ..settings import READINGS
from .common import ReadingResult, check_reading, verdict_of
from .lemma1 import tightening_radii

__all__ = ["evaluate"]


def evaluate(design: Design, reading: str) -> ReadingResult:
    check_reading(reading)
    tr = tightening_radii(design, reading)
    n = design.mpc.horizon
    th_bar = design.limits.pitch_max
    worst_leg = max(abs(v) for v in design.mission.reference_pitches())
    view = design.vehicle.sonar_offset + design.sonar.range
    base = design.vehicle.collision_radius + design.mpc.safe_distance
    pitch_room = [th_bar - tr.pitch[i] for i in range(1, n)]
    keep_out = [base + tr.position[i] for i in range(1, n)]
    rel = [(p - worst_leg) / th_bar for p in pitch_room] + [(view - k) / view for k in keep_out]
    empty_from = next((i for i in range(1, n) if th_bar - tr.pitch[i] < 0), None)
    margin = min(rel) if rel else 1.0
    values = {
        "pitch_bound_tightened": pitch_room,
        "worst_leg_pitch": worst_leg,
        "keep_out_radius": keep_out,
        "sonar_view": view,
        "pitch_empty_from_step": empty_from,
        "steps": list(range(1, n)),
    }
    return ReadingResult(
        verdict_of(margin),
        values,
        margin,
        {
            "kind": "closed_form",
            "inequality": "theta_bar - r_i >= max|theta_l| and R + d_min + r_i <= l_B + R_sonar, i = 1..N-1",
            "lhs": {"pitch": [tr.pitch[i] for i in range(1, n)], "position": keep_out},
            "rhs": {"pitch": th_bar - worst_leg, "position": view},
        },
        dict(tr.derivation),
    )


# --------------------------------------------------------------------------- the condition

from dataclasses import dataclass  # noqa: E402

import sympy as sp  # noqa: E402

from ..settings import HOLDS  # noqa: E402
from .condition import Condition, ReadingContext, num  # noqa: E402
from .exact_terms import Margin  # noqa: E402
from .units import MarginUnit  # noqa: E402


@dataclass(frozen=True)
class _Remark3(Condition):
    def evaluate(self, ctx: ReadingContext) -> ReadingResult:
        return evaluate(ctx.design, ctx.reading)

    def exact_margins(self, ctx: ReadingContext) -> list[Margin]:
        """theta_bar - r_i^theta - max|theta_l| >= 0 and l_B + R_sonar - (R + d_min + r_i^p) >= 0,
        i = 1..N-1 (the relative margins times their positive denominators)."""
        from .exact import exact_decimal as q
        from .exact import exact_deg
        from .exact_terms import radii, worst_leg

        d = ctx.design
        tr = radii(d, ctx.reading)
        th_bar = exact_deg(d.raw["limits"]["pitch_max_deg"])
        view = q(d.vehicle.sonar_offset) + q(d.sonar.range)
        base = q(d.vehicle.collision_radius) + q(d.mpc.safe_distance)
        wl = worst_leg(d)
        out = [Margin(sp.Integer(1), label="no step i = 1..N-1 to tighten")] if d.mpc.horizon < 2 else []
        for i in range(1, d.mpc.horizon):
            out += [Margin(th_bar - tr.pitch[i] - wl), Margin(view - base - tr.position[i])]
        return out

    def summary(self, result: ReadingResult) -> str:
        v = result.values
        empty = v.get("pitch_empty_from_step")
        if empty:
            return f"X_i is empty in pitch from step {empty}: the radius exceeds theta_bar"
        pitch = min(v.get("pitch_bound_tightened") or [float("inf")])
        keep = max(v.get("keep_out_radius") or [0.0])
        if result.verdict == HOLDS:
            return (
                f"every X_i admits the legs' pitch and the keep-out radius "
                f"{num(keep)} m stays inside the sonar view {num(v.get('sonar_view'))} m"
            )
        if pitch < v.get("worst_leg_pitch", 0.0):
            return (
                f"the tightened pitch bound {num(pitch)} rad is below the steepest leg "
                f"{num(v.get('worst_leg_pitch'))} rad"
            )
        return f"the keep-out radius {num(keep)} m reaches past the sonar view {num(v.get('sonar_view'))} m"


CONDITION = _Remark3(
    "remark3.tightened_sets",
    "Tightened sets non-empty, passable",
    "Remark 3, (9d), (13), (32)",
    "X_i = X ~ B_i, i = 1..N-1: pitch bound admits every leg's pitch; the keep-out "
    "of an obstacle just seen by the sonar does not cover the vehicle",
    depends_on=("lemma1.prediction_error",),
    readings=READINGS,  # the sampled reading: the vehicle's radii i gamma_s
    # each slack is divided by its own bound (rad by rad, m by m): already a relative figure
    margin_unit=MarginUnit(
        "1",
        "least relative slack over i = 1..N-1: (theta_bar - r_i^theta - max|theta_l|)/theta_bar "
        "and (l_B + R_sonar - R - d_min - r_i)/(l_B + R_sonar)",
    ),
)
__all__ += ["CONDITION"]
