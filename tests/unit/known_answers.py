"""Known-answer catalogue for the theory modules (after cvxpy's ``solver_test_helpers``).

Each case is a small design obtained from the preset by a few key changes, with the numbers a
reader can derive by hand; the derivation is in the case's ``why``. Tests import the cases by
name; the designs are built on demand (validated like any file).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from rnmpc_verify import load_preset
from rnmpc_verify.design import Design

__all__ = ["Case", "CASES", "design_of"]


@dataclass(frozen=True)
class Case:
    name: str
    changes: tuple[tuple[str, Any], ...]
    expected: dict[str, Any]
    why: str = ""
    extra: dict[str, Any] = field(default_factory=dict)


def design_of(case: Case) -> Design:
    d = load_preset()
    for path, value in case.changes:
        d = d.replace(path, value)
    return d


_Q_BAR = 5 * math.pi / 180
_MU = math.sqrt(8400**2 + 8700**2 + (math.pi / 4) ** 2)

CASES: dict[str, Case] = {
    "preset": Case(
        "preset", (),
        {
            "L_f": 21.0, "gamma": 2.0,
            "radii_literal": [0.0, 2.0, 44.0, 926.0, 19448.0, 408410.0],
            "radii_structural": [0.0, 2.0, 4.0, 6.0, 8.0, 10.0],
            "L_f_tight": 10 + math.sqrt(101),
            "eq21_first": 0.5 + 0.06 + 1e-4 - math.sqrt(2) / 2 + 0.06,
            "eq21_second": 0.5 + 0.06 + 1e-4 - 1.0,
            "eq33_nmax_literal": 120 / math.sqrt(404),
            "eq33_nmax_structural": (125.2 - 8.76 - 7.0 - 8.0) / 20.0,
            "mu": _MU, "L_c": 2 * _MU * 0.06,
            "eps_lower_literal": 2 * 2 * 0.5 * 21**4 / 0.06,
            "eps_lower_structural": 2 * 1 * 1 / 0.06,
            "eps_upper": _Q_BAR,
            "iss_radius_sq_structural": (2 / 0.06) * (2 * _MU * 0.06 * 4 + 0.999 * _Q_BAR),
        },
        why="""L_f = 1 + u_bar dt = 1 + 20 = 21; gamma = w_bar dt = 2. Literal radii
        gamma (21^i - 1)/20: 2, 44, 926, 19448, 408410. Structural: theta is not reached by w, the
        position block of df/dx is I, ||G|| = dt, so i*gamma. Tight L_f: A = I + a v e3^T with
        a = u dt = 20, ||A|| = a/2 + sqrt(1 + a^2/4) = 10 + sqrt(101). (21) at cos(pi/4):
        1/2 + q1 + r1 - cos(pi/4) + q2 and 1/2 + q3 + r2 - 1 (k = -1, dt = 1). (33):
        120/sqrt(20^2 + 2^2); structural (l_B + R_s - R - d_min - r_4)/(u_bar dt) with r_4 = 8.
        mu: waypoint (1600, 1300), far corner (10000, 10000), pitch pi/4 + |0|. eps lower bound of
        (34) with eps_f = (lambda_P - c) eps^2: gamma L_v/eps g / c = 2 * 1 * 21^4 / 0.06
        (literal), 2 * 1 * 1 / 0.06 (structural); upper bound q_bar/|k2| = 5 deg in rad. ISS
        structural: (gamma/c)(L_c * (N-1) + L_v * 1) with L_v = 2 * 0.5 * eps, eps = 0.999 q_bar
        (the fallback: just inside the largest eps the upper bounds allow).""",
    ),
    "unit": Case(
        "unit", (("limits.surge_max", 1.0), ("limits.heave_max", 0.5), ("mpc.horizon", 3)),
        {
            "L_f": 2.0, "gamma": 0.5,
            "radii_literal": [0.0, 0.5, 1.5, 3.5],
            "radii_structural": [0.0, 0.5, 1.0, 1.5],
            "L_f_tight": (1 + math.sqrt(5)) / 2,
            "eq33_nmax_literal": 120 / math.sqrt(1.25),
        },
        why="""u_bar dt = 1: L_f = 2, radii 0.5 (2^i - 1) = 0.5, 1.5, 3.5; structural 0.5 i.
        Tight constant a/2 + sqrt(1 + a^2/4) with a = 1 is the golden ratio. (33): 120/sqrt(1 +
        0.25).""",
    ),
    "small_disturbance": Case(
        "small_disturbance", (("limits.heave_max", 0.001),),
        {
            "eps_lower_structural": 0.001 / 0.06,
            "eps_structural": 0.5 * (0.001 / 0.06 + _Q_BAR),
            "admissible_structural": True,
            "eps_lower_literal": 0.001 * 21**4 / 0.06,
            "admissible_literal": False,
        },
        why="""gamma = 0.001. Structural (34) with eps_f = (lambda_P - c) eps^2: gamma <=
        (0.5 - 0.44) eps^2/(1 * eps * 1), so eps >= 0.001/0.06 = 0.01667 < q_bar = 0.08727: the
        interval is non-empty and the chosen eps is its midpoint. Literal: eps >= 0.001 * 21^4 /
        0.06 = 3.24 > q_bar: empty.""",
        extra={"theorem2_margin_structural":
               lambda eps: 0.06 * eps - 0.001},
    ),
}
