"""pathfollow.iss's headline says what its decrease proves about e: J falls wherever
|e| > sqrt(sigma / q_e). On the repaired preset that radius, 35.23 m, is past the 35 m corridor, so
the decrease proves no approach to the path inside it, and "holds" must not read as convergence."""

from __future__ import annotations

from rnmpc_verify.pathfollow.conditions import ISS
from rnmpc_verify.settings import HOLDS, INCONCLUSIVE
from rnmpc_verify.theory.common import ReadingResult

EV = {"kind": "closed_form", "inequality": "-", "lhs": 0.0, "rhs": 0.0}


def _res(e_d: float, e_bar: float = 35.0, verdict: str = HOLDS) -> ReadingResult:
    values = {"decrease_region_cross_track": e_d, "cross_track_bound": e_bar}
    return ReadingResult(verdict, values, 5.19, EV)


def test_a_decrease_region_past_the_corridor_is_said_to_prove_no_approach() -> None:
    text = ISS.summary(_res(35.229903546858914))
    assert text.startswith("holds: closed form over certified claims, margin 5.19")
    assert "only where |e| > 35.23 m, outside e_bar = 35 m" in text
    assert "no approach to the path inside the corridor is proved" in text


def test_a_decrease_region_inside_the_corridor_is_its_radius() -> None:
    text = ISS.summary(_res(20.0))
    assert "J falls wherever |e| > 20 m (inside e_bar = 35 m)" in text and "no approach" not in text
    # at the corridor's edge the region still lies inside it
    assert "no approach" not in ISS.summary(_res(35.0))


def test_a_condition_that_does_not_hold_keeps_the_base_summary() -> None:
    res = _res(40.0, verdict=INCONCLUSIVE)
    assert "J falls" not in ISS.summary(res) and "no approach" not in ISS.summary(res)
