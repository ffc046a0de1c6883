"""The safe command climbs against the worst heave of Assumption 1 (closed-form checks on the model)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rnmpc_verify.control.safe import (CLIMB_MARGIN_FRACTION, climb_surge, depth_rate, safe_command,
                                       safe_command_info)
from rnmpc_verify.design import load_preset
from rnmpc_verify.model import continuous_numpy

DESIGN = load_preset()
LIM = DESIGN.limits
C = CLIMB_MARGIN_FRACTION * LIM.heave_max


def _zdot(theta, u, w):
    return float(continuous_numpy(np.array([0.0, 1300.0, theta]), np.asarray(u, float), w)[1])


def test_depth_rate_is_the_models():
    for th in np.linspace(-0.7, 0.7, 9):
        for u in (0.0, 3.0, 20.0):
            for w in (-2.0, 0.5, 2.0):
                assert depth_rate(th, u, w) == pytest.approx(_zdot(th, [u, 0.0], w), abs=1e-12)


@pytest.mark.parametrize("deg", [12.5, 15.0, 20.0, 30.0, 40.0, 45.0])
def test_climbs_under_the_worst_heave_through_the_whole_hold(deg):
    theta = math.radians(deg)
    cmd = safe_command_info(DESIGN, theta)
    assert cmd.climbs
    u = cmd.u
    assert LIM.surge_min <= u[0] <= LIM.surge_max and abs(u[1]) <= LIM.pitch_rate_max
    # the pitch moves linearly during the zero-order hold; z_dot <= -c for |w| <= w_bar all along
    for th in np.linspace(theta, cmd.theta_end, 21):
        for w in (LIM.heave_max, -LIM.heave_max, 0.0):
            assert _zdot(th, u, w) <= -C + 1e-9, (deg, th, w)
    # closed form: the start of the hold (the smallest pitch) decides, u = (w_bar cos + c) / sin
    th0 = min(theta, cmd.theta_end)
    assert u[0] == pytest.approx((LIM.heave_max * math.cos(th0) + C) / math.sin(th0), rel=1e-12)
    # and it is the smallest such surge: a little less no longer climbs by c at the worst heave
    assert _zdot(th0, [u[0] - 1e-6, u[1]], LIM.heave_max) > -C


def test_pitches_up_at_q_bar_and_stops_at_theta_bar():
    q_bar, th_bar, dt = LIM.pitch_rate_max, LIM.pitch_max, DESIGN.mpc.dt
    assert safe_command(DESIGN, 0.0)[1] == q_bar
    assert safe_command(DESIGN, th_bar)[1] == 0.0
    last = th_bar - 0.5 * q_bar * dt
    assert safe_command(DESIGN, last)[1] == pytest.approx(0.5 * q_bar)  # lands exactly on theta_bar
    assert safe_command(DESIGN, th_bar + 0.05)[1] < 0
    # at theta_bar the surge is the closed form w_bar cot(theta_bar) plus the margin
    u = safe_command(DESIGN, th_bar)[0]
    assert u == pytest.approx((LIM.heave_max * math.cos(th_bar) + C) / math.sin(th_bar))
    assert u > LIM.surge_min  # not "slow" = 0: a stopped vehicle sinks at w cos(theta)


def test_no_climbing_surge_below_the_threshold_gives_the_slowest_surge():
    # z_dot = -u sin(theta) + w_bar cos(theta) > 0 for every u when theta <= 0
    for th in (-0.5, -0.1, 0.0, math.radians(3.0)):
        cmd = safe_command_info(DESIGN, th)
        assert not cmd.climbs and cmd.u[0] == LIM.surge_min and math.isinf(cmd.required_surge)
        assert _zdot(th, [LIM.surge_max, 0.0], LIM.heave_max) > -C
    assert climb_surge(DESIGN, 0.0) == math.inf
    # theta where u_bar just climbs by c: u_bar sin - w_bar cos = c
    th_c = math.asin(C / math.hypot(LIM.surge_max, LIM.heave_max)) + math.atan2(LIM.heave_max, LIM.surge_max)
    assert climb_surge(DESIGN, th_c + 1e-6) <= LIM.surge_max
    assert climb_surge(DESIGN, th_c - 1e-6) == math.inf


def test_held_from_level_flight_the_vehicle_climbs_against_constant_worst_heave():
    """Re-evaluated every dt from theta = 0 under w = +w_bar: once the pitch passes the threshold
    the depth decreases at >= c, and within 15 s the vehicle is above where it started."""
    dt = DESIGN.mpc.dt
    x = np.array([0.0, 1300.0, 0.0])
    climbing = False
    for _ in range(15):
        cmd = safe_command_info(DESIGN, float(x[2]))
        for _ in range(50):
            xd = continuous_numpy(x, cmd.u, LIM.heave_max)
            if cmd.climbs:
                assert xd[1] <= -C + 1e-9
            x = x + dt / 50 * xd
        climbing = climbing or cmd.climbs
        if climbing:
            assert cmd.climbs  # once climbing, it keeps climbing
    assert climbing and x[1] < 1300.0 and x[2] == pytest.approx(LIM.pitch_max)


def test_bounds_everywhere_and_non_finite_pitch():
    for th in np.linspace(-1.2, 1.2, 49):
        u = safe_command(DESIGN, float(th))
        assert LIM.surge_min <= u[0] <= LIM.surge_max and abs(u[1]) <= LIM.pitch_rate_max + 1e-15
    np.testing.assert_array_equal(safe_command(DESIGN, math.nan), [LIM.surge_min, 0.0])
    with pytest.raises(ValueError):
        climb_surge(DESIGN, 0.3, climb_margin=-1.0)


def test_one_rule_for_the_closed_loop_and_the_rnmpc():
    from rnmpc_verify.sim import closed_loop

    assert closed_loop.safe_command is safe_command
