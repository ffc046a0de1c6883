"""The switching rule's checks (pathfollow.switchrule) and the window the leg-switch claims
need: membership in T_l proved in arb in the claims' exact frame, and a window that ends
before the loop's arrival disc."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from rnmpc_verify.control.pathfollow import Legs, path_setup
from rnmpc_verify.design import load_design
from rnmpc_verify.pathfollow import conditions
from rnmpc_verify.pathfollow.certificates import rational
from rnmpc_verify.pathfollow.legswitch import leg_pitches_exact
from rnmpc_verify.theory.condition import ReadingContext

PRESET = Path(__file__).parents[3] / "rnmpc_verify" / "presets" / "tase2024_repaired.toml"


def repaired():  # noqa: ANN201
    return load_design(str(PRESET))


def _state(design, leg: int, e: float, s: float, psi: float) -> np.ndarray:  # noqa: ANN001
    """The inertial state with (e, s, psi) in leg ``leg``'s frame (floats)."""
    legs = Legs.of(design)
    th = float(legs.pitches[leg])
    t, n = np.array([math.cos(th), -math.sin(th)]), np.array([math.sin(th), math.cos(th)])
    p = legs.ends[leg] + e * n + s * t
    return np.array([p[0], p[1], th + psi])


def test_membership_is_proved_on_the_claims_rational_terminal_set() -> None:
    """1e-9 inside the level set of the rational P_T the claims use: proved in; 1e-9 outside: not
    in. On level and sloped legs, at several pitch errors."""
    d = repaired()
    rule = path_setup(d).rule
    (a, b), (_, c) = ((float(rational(v)) for v in row) for row in d.formulation.terminal_set)
    sw = path_setup(d).switch_points
    for leg in (1, 5):
        for psi in (0.0, 0.05, -0.08):
            # e with a e^2 + 2 b e psi + c psi^2 = level, the root of larger |e|
            for level, want in ((1 - 1e-9, True), (1 + 1e-9, False)):
                disc = (b * psi) ** 2 - a * (c * psi * psi - level)
                e = (-b * psi + math.sqrt(disc)) / a
                x = _state(d, leg, e, float(sw[leg]) + 3.0, psi)
                m = rule.membership(leg, x)
                assert abs(m.level - level) < 1e-7 and m.in_window and not m.past_window
                assert m.in_terminal_set is want, (leg, psi, level, m)


def test_the_rule_uses_the_claims_exact_pitches() -> None:
    d = repaired()
    rule = path_setup(d).rule
    for p, th in zip(rule.pairs, leg_pitches_exact(d), strict=False):
        assert abs(float(p.theta.mid()) - float(th)) < 1e-15
        assert p.theta.rad() < 1e-14


def test_no_switch_claim_where_the_window_reaches_the_arrival_disc() -> None:
    """R_d 1 m more than -(s_sw + W + w_bar dt) of the latest window: the loop's waypoint index
    could switch inside that window from a state the rule has not checked, so those pairs state
    no claim and the condition is not established. The old check (R_d > |s_sw|) let them pass."""
    base = repaired()
    sw = path_setup(base).switch_points
    w = (base.limits.surge_max + base.limits.heave_max) * base.mpc.dt + base.limits.heave_max * base.mpc.dt
    r_d = -(max(sw) + w) + 1.0
    assert 0 < r_d < min(abs(s) for s in sw)  # the old check passes every pair
    d = base.replace("mission.arrival_radius", r_d)
    assert path_setup(d).switch_points == sw
    res = conditions.leg_switch(d, "structural", {})
    blocked = [p for p in res.values["pairs"] if "reaches the switching window" in p.get("reason", "")]
    assert {tuple(p["pair"]) for p in blocked} == {(j, j + 1) for j, s in enumerate(sw) if s + w >= -r_d}
    assert blocked and res.verdict == "inconclusive"
    names = {q.name for q in conditions.LEG_SWITCH.problems(ReadingContext(d, "structural"))}
    assert not any(n.startswith(f"pathfollow.leg_switch[{p['pair'][0]}->") for p in blocked for n in names)
    assert all(p.get("reason") is None for p in conditions.leg_switch(base, "structural", {}).values["pairs"])
