"""Scenario generator: reproducible draws, |w| <= w_bar, admissible worlds, rows round-trip."""

import numpy as np
import pytest

from rnmpc_verify.campaign.scenario import HEAVE_KINDS, Scenario, build, draw_scenario


def test_draws_are_reproducible_and_independent_of_order(short_design):
    a = [draw_scenario(short_design, 7, i, "rnmpc") for i in range(5)]
    b = [draw_scenario(short_design, 7, i, "rnmpc") for i in reversed(range(5))][::-1]
    assert a == b
    assert a[0] != draw_scenario(short_design, 8, 0, "rnmpc")


def test_heave_bound_world_and_start(short_design):
    from rnmpc_verify import load_preset

    d = load_preset()
    wb = d.limits.heave_max
    kinds = set()
    for i in range(40):
        scn = draw_scenario(d, 1, i, "rnmpc")
        kinds.add(scn.heave_kind)
        dd, world, dist = build(d, scn)
        t = np.linspace(0.0, 480.0, 4801)
        assert np.max(np.abs(dist(t))) <= wb + 1e-12 and dist.peak() <= wb + 1e-12   # Assumption 1
        x_lo, x_hi = d.mission.workspace[0]
        assert all(x_lo <= x <= x_hi for x in scn.mounts_x)
        R = d.vehicle.collision_radius + d.mpc.safe_distance
        for p in [dd.mission.start[:2], *d.mission.waypoints]:
            assert world.distance(np.array(p, float)) >= R
        assert abs(dd.mission.start[2]) <= 0.9 * d.limits.pitch_max
    assert kinds == set(HEAVE_KINDS)


def test_row_round_trip(short_design):
    scn = draw_scenario(short_design, 3, 2, "dva")
    assert Scenario.from_row(scn.to_row()) == scn
    with pytest.raises(Exception, match="lacks the column"):
        Scenario.from_row({k: v for k, v in scn.to_row().items() if k != "scn_heave_kind"})
