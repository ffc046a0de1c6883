"""The adversarial heave family (campaign/adversarial.py): admissible by construction, seeded,
deterministic, and its state feedback decided from the run's own samples."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rnmpc_verify.campaign.adversarial import adversarial_scenarios, family_counts
from rnmpc_verify.campaign.cli import monitor_counts
from rnmpc_verify.campaign.rows import MONITOR_COLUMNS, row_schema, trajectory_digest
from rnmpc_verify.campaign.scenario import Scenario, heave_disturbance, run_horizon
from rnmpc_verify.control.pathfollow import Legs
from rnmpc_verify.design import load_design, load_preset
from rnmpc_verify.sim import SimOptions, make_controller, simulate
from rnmpc_verify.sim.disturbance import Disturbance, StateFeedbackHeave
from rnmpc_verify.sim.monitor import legs_followed
from rnmpc_verify.sim.world import flat_world

DESIGN = load_preset()
REPAIRED = load_design(Path(__file__).resolve().parents[3] / "rnmpc_verify" / "presets" / "tase2024_repaired.toml")


@settings(max_examples=25, deadline=None, derandomize=True)
@given(n=st.integers(1, 80), seed=st.integers(0, 2**31 - 1), w_bar=st.floats(0.1, 5.0))
def test_every_profile_stays_within_w_bar(n, seed, w_bar):
    """Property: every profile of the family has |w(t)| <= w_bar at every instant (its exact peak,
    and on a fine grid over the whole run), and the feedback laws take only +-w_bar."""
    d = DESIGN.replace("limits.heave_max", w_bar)
    t = np.linspace(0.0, run_horizon(d), 4001)
    for scn in adversarial_scenarios(d, n, seed):
        dist = heave_disturbance(d, scn)
        assert dist.peak() <= w_bar
        if isinstance(dist, StateFeedbackHeave):
            for u in ([3.0, 0.05], [3.0, -0.05], [3.0, 0.0]):
                for e in (-2.0, 0.0, 2.0):
                    assert abs(dist.value(np.array(u), e)) == w_bar
        else:
            assert np.max(np.abs(dist(t))) <= w_bar


@settings(max_examples=15, deadline=None, derandomize=True)
@given(n=st.integers(1, 400), seed=st.integers(0, 2**31 - 1))
def test_the_family_is_seeded_and_counted(n, seed):
    """Property: the same (n, seed) gives the same profiles, n of them, split as family_counts says."""
    a, b = adversarial_scenarios(DESIGN, n, seed), adversarial_scenarios(DESIGN, n, seed)
    assert a == b and len(a) == n
    got = {k: sum(s.heave_kind == k for s in a) for k in ("held", "feedback", "square", "sinusoid", "piecewise")}
    c = family_counts(n)
    assert got == {**{k: c[k] for k in ("held", "feedback", "square", "sinusoid")}, "piecewise": c["random"]}
    assert all(Scenario.from_row(s.to_row()) == s for s in a)  # a row alone rebuilds its profile


def test_the_family_spans_what_it_promises():
    scns = adversarial_scenarios(DESIGN, 300, 0)
    sq = [s.heave_period for s in scns if s.heave_kind == "square"]
    assert min(sq) == 2.0 and max(sq) == 40.0
    assert {s.heave_sign for s in scns if s.heave_kind == "held"} == {1.0, -1.0}
    assert {s.heave_law for s in scns if s.heave_kind == "feedback"} == {"against_pitch_rate", "along_cross_track"}
    assert len({s.heave_phase for s in scns if s.heave_kind == "sinusoid"}) == 4
    assert all(s.world_kind == "design" and s.start_dz == 0.0 for s in scns)


def test_a_square_profile_switches_at_its_half_periods():
    scn = next(s for s in adversarial_scenarios(DESIGN, 300, 0) if s.heave_kind == "square" and s.heave_sign < 0)
    dist = heave_disturbance(DESIGN, scn)
    half = 0.5 * scn.heave_period
    assert dist(0.25 * half) == -DESIGN.limits.heave_max and dist(1.25 * half) == DESIGN.limits.heave_max
    assert dist.jumps(0.0, 2.5 * half) == pytest.approx((half, 2 * half))
    assert dist.peak() == DESIGN.limits.heave_max


def _feedback_run(law):
    d = REPAIRED
    return simulate(d, make_controller(d, "rnmpc"), world=flat_world(9000.0),
                    disturbance=StateFeedbackHeave(law, d.limits.heave_max, dt=d.mpc.dt, bound=d.limits.heave_max),
                    options=SimOptions(t_max=25.0))


@pytest.mark.parametrize("law", ["against_pitch_rate", "along_cross_track"])
def test_a_state_feedback_profile_is_deterministic_and_follows_its_law(law):
    """Two runs give the same trajectory bit for bit; each interval's heave is the law of that
    interval's sampled input and state, held."""
    a, b = _feedback_run(law), _feedback_run(law)
    assert trajectory_digest(a) == trajectory_digest(b)
    held = a.info["disturbance"]["realised"]
    assert len(held) == len(a.t_ctrl) and {abs(v) for v in held} == {REPAIRED.limits.heave_max}
    if law == "against_pitch_rate":
        assert held == [-2.0 if q >= 0 else 2.0 for q in a.inputs[:, 1]]
    else:
        # e_k to the leg the controller follows at sample k (its switching rule, replayed)
        legs = Legs.of(REPAIRED)
        e = [legs.errors(x, int(lg))[0] for x, lg in zip(a.states_ctrl, legs_followed(REPAIRED, a), strict=True)]
        assert held == [2.0 if v >= 0 else -2.0 for v in e]
        assert len(set(legs_followed(REPAIRED, a))) > 1  # the run switched legs: the leg matters
    # the logged heave is the held value over each interval (the plant's)
    k = np.clip(np.searchsorted(a.t_ctrl, a.t[1:], side="left") - 1, 0, len(held) - 1)
    assert np.array_equal(a.disturbance[1:], np.array(held)[k])


def test_monitor_columns_carry_units():
    sch = row_schema()
    for name, (_, unit, _) in MONITOR_COLUMNS.items():
        assert sch.field(name).metadata[b"unit"].decode() == unit


def test_the_summary_counts_each_violation():
    def row(**kw):
        base = {"controller": "rnmpc", "mon_applies": True, "min_clearance": 50.0,
                "metrics_json": json.dumps({"d_min": 7.0}), "mon_cross_track_slack_m": 3.0,
                "mon_switch_slack": 0.2, "mon_progress_slack_m": 0.1, "mon_terrain_reach_slack_m": 5.0,
                "mon_tube_slack_m": 0.5, "mon_arrival_slack_s": math.nan}
        return {**base, **kw}

    rows = [row(), row(min_clearance=6.0), row(mon_cross_track_slack_m=-0.1), row(mon_tube_slack_m=-0.7),
            row(mon_switch_slack=-2.0, mon_arrival_slack_s=-1.0), row(mon_applies=False, min_clearance=0.0),
            row(mon_cruise_pitch_slack_deg=-0.5)]
    c = monitor_counts(rows)["rnmpc"]
    assert c["monitored"] == 6 and c["any"] == 5
    assert (c["clearance < d_min"], c["|e| > e_bar"], c["premise slack < 0"], c["arrival later than certified"]) == (1, 1, 3, 1)
    assert c["by_premise"] == {"switch": 1, "progress": 0, "terrain_reach": 0, "tube": 1, "cruise_pitch": 1}
    assert c["arrival checked"] == 1 and c["least"]["mon_tube_slack_m"] == -0.7


def test_a_plain_disturbance_is_not_feedback():
    assert not isinstance(heave_disturbance(DESIGN, adversarial_scenarios(DESIGN, 1, 0)[0]), StateFeedbackHeave)
    assert isinstance(heave_disturbance(DESIGN, adversarial_scenarios(DESIGN, 1, 0)[0]), Disturbance)


def test_the_report_marks_each_negative_count_and_keeps_its_table():
    from rnmpc_verify.campaign.report import CampaignSection, MonitorLine, render_html, render_markdown

    lines = (MonitorLine("rnmpc", "|e| > e_bar", "0 of 9", "", False),
             MonitorLine("rnmpc", "premise slack < 0", "2 of 9", "tube 2", True))
    sec = CampaignSection("t", "c", 9, 0, 0, 0.95, (), (), (), (), "x", (), (), monitor=lines)
    md = [ln for ln in render_markdown(sec).splitlines() if ln.startswith("| rnmpc")]
    assert [ln.replace("\\|", "").count("|") for ln in md] == [5, 5]  # four cells each
    assert "**NEGATIVE**" in md[1] and "NEGATIVE" not in md[0]
    assert render_html(sec, {}).count('class="negative-slack"') == 1
