"""STL specifications: rtamt's robustness against hand-computed values, and on real runs."""

import math

import numpy as np
import pytest

from rnmpc_verify.campaign.specs import (
    SPEC_NAMES,
    evaluate_specs,
    specifications,
    stl_robustness,
    waypoint_time_bounds,
)


def test_always_is_the_minimum_margin():
    c = np.array([12.0, 9.5, 7.25, 8.0, 30.0])
    assert stl_robustness("always(clearance >= 7.0)", {"clearance": c}, 0.05) == pytest.approx(0.25)
    th = np.array([0.1, -0.7, 0.3])
    assert stl_robustness("always(abs(theta) <= 0.5)", {"theta": th}, 1.0) == pytest.approx(-0.2)


def test_nested_eventually_by_hand():
    """d0 reaches 5 at t = 2 (margin 1), d1 at t = 4 (margin 2): within [0:3] then [0:2] -> min(1, 2) = 1;
    with the second bound [0:1] the second reach (2 s after the first) is too late: the best is
    d1 at t in [2, 3] = 9, 8 -> 5 - 8 = -3."""
    d0 = np.array([20.0, 10.0, 4.0, 30.0, 30.0, 30.0])
    d1 = np.array([50.0, 40.0, 9.0, 8.0, 3.0, 9.0])
    f = "eventually[0:3.0](d0 <= 5.0 and eventually[0:{}](d1 <= 5.0))"
    assert stl_robustness(f.format(2.0), {"d0": d0, "d1": d1}, 1.0) == pytest.approx(1.0)
    assert stl_robustness(f.format(1.0), {"d0": d0, "d1": d1}, 1.0) == pytest.approx(-3.0)
    # out of order: d1 reached before d0 only -> violated
    assert stl_robustness(f.format(2.0), {"d0": d1, "d1": d0}, 1.0) < 0


def test_a_single_sample_signal():
    assert stl_robustness("always(c >= 1.0)", {"c": np.array([3.0])}, 1.0) == pytest.approx(2.0)
    assert stl_robustness("eventually[0:5.0](d0 <= 5.0)", {"d0": np.array([7.0])}, 1.0) == pytest.approx(-2.0)


def test_waypoint_bounds_sum_to_the_loop_horizon(short_design):
    from rnmpc_verify import load_preset

    d = load_preset()
    T = waypoint_time_bounds(d)
    legs = [1600.0, math.hypot(500, 50), math.hypot(1700, 100), math.hypot(200, 50)]
    assert T == pytest.approx([2 * L / 20.0 + 15.0 for L in legs])
    assert sum(T) == pytest.approx(2 * sum(legs) / 20.0 + 60.0)        # the simulator's t_max
    spec = {s.name: s for s in specifications(d)}["waypoints"]
    # the formula uses floor((T_i - dt)/dt) dt: sound on the control grid
    assert "eventually[0:174.0](d0 <= 5.0" in spec.formula


def test_specs_on_a_real_run_match_the_metrics(short_design):
    from rnmpc_verify.sim import compute_metrics, make_controller, make_disturbance, make_world, simulate

    d = short_design
    dist = make_disturbance(d, kind="constant", amplitude=d.limits.heave_max)
    tr = simulate(d, make_controller(d, "rnmpc"), world=make_world(d), disturbance=dist, name="rnmpc")
    m = compute_metrics(tr, d)
    res = {r.name: r for r in evaluate_specs(d, tr, dist)}
    assert tuple(res) == SPEC_NAMES
    assert res["clearance"].robustness == pytest.approx(m.min_clearance - d.mpc.safe_distance, abs=1e-12)
    assert res["pitch"].robustness == pytest.approx(d.limits.pitch_max + 1e-7 - m.pitch_max_abs, abs=1e-12)
    assert res["waypoints"].satisfied == tr.completed
    # Lemma 1 covers the Euler plant: it holds there; the continuous plant under a held w_bar leaves the
    # radius (the ZOH pitch drift, see rnmpc_verify.testing) and the spec says so
    assert res["lemma1_euler"].satisfied
    assert not res["lemma1_continuous"].satisfied
