"""Every valid design gets all its verdicts: run_checklist never raises on a design of the whole
valid space (rnmpc_verify.testing.any_design), and every condition has a verdict in every reading.

The default run draws a few designs with fixes on (fast); the nightly run (``-m nightly``,
also marked slow so ``-m "not slow"`` leaves it out) draws RNMPC_NIGHTLY_DESIGNS (2000) designs.
Every crash found so far is a known-answer regression below.
"""

from __future__ import annotations

import json
import math
import os

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from rnmpc_verify import design_from_dict, load_preset
from rnmpc_verify.certify.checklist import SPECS, run_checklist
from rnmpc_verify.design import MAX_HORIZON, MIN_MAGNITUDE
from rnmpc_verify.errors import DesignError
from rnmpc_verify.settings import READINGS, VERDICTS
from rnmpc_verify.testing import ANY_DESIGN_RULES, any_design
from rnmpc_verify.testing.strategies import _mission, next_height

PRESET = load_preset()
# A flat mission, so that tiny pitch bounds are valid (no leg is steeper than them).
FLAT = {**PRESET.raw, "mission": {**PRESET.raw["mission"], "start": [0.0, 1300.0, 0.0],
                                  "waypoints": [[1600.0, 1300.0], [2100.0, 1300.0]]}}


def _assert_all_verdicts(chk) -> None:
    ids = [c.id for c in chk.conditions]
    assert ids == [s.id for s in SPECS]
    for c in chk.conditions:
        assert set(c.readings) == set(chk.readings), c.id
        for r, res in c.readings.items():
            assert res.verdict in VERDICTS, (c.id, r, res.verdict)
            if res.margin is not None:
                assert not math.isnan(res.margin), (c.id, r)
                # a verdict and its margin never disagree in sign
                if res.verdict == "holds":
                    assert res.margin >= 0, (c.id, r, res.margin)
    # the JSON contract: non-finite numbers as strings, never bare NaN/Infinity
    json.dumps(chk.to_json(), allow_nan=False)


def _with(raw: dict, key: str, value) -> dict:
    out = json.loads(json.dumps(raw))
    section, leaf = key.split(".")
    out[section][leaf] = value
    if key == "sonar.half_swath_deg" and value > 0:  # keep the beam step inside (0, 2 beta]
        out["sonar"]["beam_step_deg"] = min(out["sonar"]["beam_step_deg"], 2 * value)
    return out


# --------------------------------------------------------------------------- the rules

@pytest.mark.parametrize("key", sorted(ANY_DESIGN_RULES))
def test_any_design_rules_match_the_validator(key):
    """Property: each end of each rule any_design draws from is the validator's: an excluded end
    is rejected naming the key, the value next to it accepted; a closed end accepted; outside
    rejected."""
    lo, hi, xlo, xhi = ANY_DESIGN_RULES[key]
    leaf = key.split(".")[1]
    as_value = (lambda v: int(v)) if key == "mpc.horizon" else float

    def accepted(v) -> bool:
        try:
            design_from_dict(_with(FLAT, key, as_value(v)))
            return True
        except DesignError as exc:
            assert leaf.removesuffix("_deg") in str(exc) or leaf in str(exc), (key, v, exc)
            return False

    step = 1 if key == "mpc.horizon" else None
    for end, excluded, inward in ((lo, xlo, math.inf), (hi, xhi, -math.inf)):
        if not math.isfinite(end):  # the horizon, an int: its upper rule is the size it can build
            assert accepted(MAX_HORIZON) and not accepted(MAX_HORIZON + 1)
            continue
        if end == 0 and not step:  # no magnitude in (0, 2^-256) is taken either
            assert accepted(end) is not excluded, (key, end)
            assert not accepted(math.nextafter(MIN_MAGNITUDE, 0.0)) and accepted(MIN_MAGNITUDE), key
            assert not accepted(-MIN_MAGNITUDE), key
            continue
        inside = end + (1 if inward > 0 else -1) if step else math.nextafter(end, inward)
        outside = end - (1 if inward > 0 else -1) if step else math.nextafter(end, -inward)
        assert accepted(end) is not excluded, (key, end)
        assert accepted(inside), (key, inside)
        assert not accepted(outside), (key, outside)


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(any_design())
def test_any_design_draws_valid_designs(d):
    """Property: every draw is a validated Design and reaches the keys the checklist reads."""
    assert 1 <= d.mpc.horizon <= 200
    assert d.mpc.dt >= 1e-3 * (1 - 1e-12)
    assert design_from_dict(d.raw).raw == d.raw


# --------------------------------------------------------------------------- the checklist

@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.sampled_from([1e-6, 1e-4, 0.01]), st.data())
def test_missions_obey_tiny_pitch_limits(limit, data):
    """Property: the mission strategy obeys the leg rule after round-off, even at pitch limits of
    1e-6 deg (the nightly run once drew a short leg that rounding made steeper than 1e-6 deg)."""
    mission = data.draw(_mission(limit))
    raw = {**PRESET.raw, "mission": mission, "limits": {**PRESET.raw["limits"], "pitch_max_deg": limit}}
    design_from_dict(raw, source="test")  # raises DesignError if a leg breaks the rule


def test_regression_rounded_leg_is_not_steeper_than_a_tiny_limit():
    """The nightly run's kind of draw: z ~ -168.69 m, a 1.2e-6 m leg at a 1e-6 deg limit, so
    dz ~ 2e-14 m; z + dz rounds to one ulp(168) ~ 2.8e-14 m, a pitch of 1.36e-6 deg."""
    x = 5745.458044670062
    prev = [x - 1.2e-6, -168.6906413129339]
    slope_max = 0.999 * math.tan(math.radians(1e-6))
    for f in (1.0, 0.9, 0.7, 0.6, -0.6, -0.9):
        z = next_height(prev, x, f * slope_max * (x - prev[0]), (-200.0, 0.0), 1e-6)
        assert math.degrees(math.atan(abs(z - prev[1]) / (x - prev[0]))) <= 1e-6


@settings(max_examples=2, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(any_design())
def test_checklist_answers_every_design(d):
    """Property: run_checklist (fixes on) returns every condition with a verdict in every
    reading and never raises."""
    _assert_all_verdicts(run_checklist(d, budget_s=0.2, fixes=True))


# Regressions: each design made the checklist raise before; their known answers.
def _preset_with(**changes) -> object:
    d = PRESET
    for k, v in changes.items():
        d = d.replace(k.replace("__", "."), v)
    return d


def test_regression_sqrt_of_a_long_int_typeerror():
    """The integrator's design: numpy could not take sqrt of an int beyond int64 (the exact
    structural L_f of a long decimal dt) -- TypeError in the falsifier."""
    d = _preset_with(mpc__dt=0.634692, limits__surge_max=24.746055,
                     limits__pitch_rate_max_deg=14.817185)
    chk = run_checklist(d, budget_s=0.5, fixes=False)
    _assert_all_verdicts(chk)
    p1 = chk.condition("property1.lipschitz").readings
    assert p1["structural"].verdict == "holds" and p1["structural"].margin == 0.0
    assert p1["literal"].verdict == "holds"


def test_regression_literal_radius_beyond_the_float_range():
    """L_f = 1 + u_bar dt = 201, N = 200: L_f^199 ~ 1e458 overflowed a float (OverflowError
    in lemma1.tightening_radii). Exactly: the literal radius is infinite as a float, Lemma 1
    still holds (it bounds i gamma), Remark 3 and Assumption 2 fail by -inf, and (34)'s margin
    is -gamma up to (alpha - eps_f)/(L_v g) ~ 1e-458."""
    d = _preset_with(mpc__horizon=200, mpc__dt=5.0, limits__surge_max=40.0)
    chk = run_checklist(d, budget_s=0.5, fixes=False)
    _assert_all_verdicts(chk)
    lit = {c.id: c.readings["literal"] for c in chk.conditions}
    assert lit["lemma1.prediction_error"].verdict == "holds"
    assert lit["lemma1.prediction_error"].margin == 0.0  # step 1: gamma = gamma
    assert lit["remark3.tightened_sets"].margin == -math.inf
    a2 = lit["assumption2.terminal_region"]
    assert a2.verdict == "fails" and a2.margin <= -2.0**999  # the capped radius: a bound
    t2 = lit["theorem2.recursive_feasibility"]
    if t2.margin is not None:
        assert t2.verdict == "fails"
        assert t2.margin == pytest.approx(-d.gamma, rel=1e-12)
    doc = chk.to_json()
    r3 = next(c for c in doc["conditions"] if c["id"] == "remark3.tightened_sets")
    assert r3["readings"]["literal"]["margin"] == "-inf"


def test_regression_no_heave_and_infinite_growth():
    """w_bar = 0 with L_f^{N-1} beyond the float range: gamma * g was 0 * inf = NaN in (34) and
    its eps lower bound; exactly it is 0, and the eps bound is 0."""
    from rnmpc_verify.theory import theorem2

    d = _preset_with(mpc__horizon=200, mpc__dt=5.0, limits__surge_max=40.0, limits__heave_max=0.0)
    ft = theorem2.feasibility_terms(d, "literal")
    assert ft.g == math.inf and ft.gamma == 0.0
    assert ft.epsilon_lower_bound() == 0.0
    chk = run_checklist(d, budget_s=0.5, fixes=False)
    _assert_all_verdicts(chk)


def test_regression_tiny_margin_keeps_its_sign():
    """An exact margin below the smallest float keeps its sign (never -0.0, which reads as
    holds); beyond the float range it is +-inf. to_float once raised OverflowError on a
    numerator beyond the float range (math.copysign(x, huge int))."""
    from rnmpc_verify.theory.common import exact_q, to_float

    assert to_float(exact_q(-1) / exact_q(10) ** 500) == -5e-324
    assert to_float(exact_q(1) / exact_q(10) ** 500) == 5e-324
    assert to_float(exact_q(10) ** 500) == math.inf
    assert to_float(-exact_q(10) ** 500) == -math.inf
    assert to_float(exact_q(0)) == 0.0


def test_regression_huge_exact_radius_in_a_forall_problem():
    """The exact literal radius here is finite as a float but has more than 4300 digits; put
    into the assumption2 problem and its name it raised ValueError (integer string conversion
    limit) in a first version of the exact radii: the problem gets the float at or above it."""
    d = _preset_with(mpc__horizon=150, mpc__dt=0.7134, limits__surge_max=3.3317)
    chk = run_checklist(d, budget_s=0.5, fixes=False)
    _assert_all_verdicts(chk)


# --------------------------------------------------------------------------- nightly

NIGHTLY = int(os.environ.get("RNMPC_NIGHTLY_DESIGNS", "2000"))
NIGHTLY_FIXES = os.environ.get("RNMPC_NIGHTLY_FIXES", "0") == "1"


@pytest.mark.slow
@pytest.mark.nightly
@settings(max_examples=NIGHTLY, deadline=None, database=None,
          suppress_health_check=list(HealthCheck))
@given(any_design(), st.sampled_from([READINGS, ("literal",), ("structural",)]))
def test_nightly_thousands_of_designs(d, readings):
    """Property: over RNMPC_NIGHTLY_DESIGNS (2000) designs, fixes off unless
    RNMPC_NIGHTLY_FIXES=1, run_checklist never raises and gives every verdict."""
    _assert_all_verdicts(run_checklist(d, readings=readings, budget_s=0.2, fixes=NIGHTLY_FIXES))


@pytest.mark.parametrize("key, value", [("mpc.dt", 1e30), ("limits.surge_max", 1e30),
                                        ("mpc.Q", [1e30, 1e30, 1e30]), ("terminal.k1", -1e30)])
def test_regression_largest_magnitudes_get_answers(key, value):
    """At the magnitude bound every verdict is given (dt = 1e300 raised OverflowError in eq21,
    surge_max = 1e300 in property1, Q = 1e300 LinAlgError; those are now rejected)."""
    _assert_all_verdicts(run_checklist(PRESET.replace(key, value), budget_s=0.2, fixes=False))


@pytest.mark.parametrize("key, value", [("mpc.dt", 1e300), ("limits.surge_max", 1e31),
                                        ("mpc.Q", [1e300, 1.0, 1.0])])
def test_beyond_the_magnitude_bound_is_a_design_error(key, value):
    """A number beyond design.MAX_MAGNITUDE is a DesignError naming the key (exit 2)."""
    with pytest.raises(DesignError, match="at most 1e\\+30"):
        PRESET.replace(key, value)


def test_regression_subnormal_weight_entry_in_eq21():
    """A full P with a 7e-313 entry made the leading coefficient of (21)'s stationary-point
    polynomial subnormal; np.roots divided by it (LinAlgError: infs or NaNs). Found by the
    nightly run. A subnormal entry is now refused by name (below design.MIN_MAGNITUDE); the
    smallest accepted one is answered."""
    from rnmpc_verify.design import MIN_MAGNITUDE
    from rnmpc_verify.theory import eq21

    def full(tiny: float) -> list:
        return [[7.287571229018989e-06, tiny, -0.0006200514613056996],
                [tiny, 0.0012450875950552284, 0.00771666738152585],
                [-0.0006200514613056996, 0.00771666738152585, 3.2430581770701106]]

    with pytest.raises(DesignError, match=r"\[mpc\]\.P\[0\]\[1\] must be 0 or at least"):
        PRESET.replace("mpc.P", full(7.06503855334e-313))
    d = PRESET.replace("mpc.P", full(MIN_MAGNITUDE)).replace("terminal.k1", -59.74949998802915)
    res = eq21.evaluate(d, "structural")
    assert res.verdict in VERDICTS and not math.isnan(res.margin)
    # the worst pitch is one of the end points here (the first condition is monotone in theta)
    assert abs(res.values["theta_worst"]) == pytest.approx(d.terminal.pitch_max, rel=1e-12) \
        or res.values["theta_worst"] == 0.0
    _assert_all_verdicts(run_checklist(d, budget_s=0.2, fixes=False))
