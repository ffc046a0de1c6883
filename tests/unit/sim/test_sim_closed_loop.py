"""Closed loop: kinematics against closed forms, waypoint switching, failures as events, I/O."""

import math

import numpy as np
import pytest

from rnmpc_verify.control.base import ControlOutput
from rnmpc_verify.design import load_preset
from rnmpc_verify.sim.closed_loop import (SimOptions, compute_metrics, load_trajectory, safe_command,
                                          simulate)
from rnmpc_verify.sim.disturbance import Disturbance
from rnmpc_verify.sim.world import flat_world

DESIGN = load_preset()
DEEP = flat_world(9000.0)      # nothing within reach: pure kinematics


class Constant:
    """A controller that always asks for the same input (with a one-step plan)."""

    def __init__(self, u, q):
        self.u = np.array([u, q])

    def reset(self):
        pass

    def __call__(self, obs):
        return ControlOutput(u=self.u.copy(), status="ok", plan_inputs=np.tile(self.u, (5, 1)))


def _run(ctrl, w=0.0, t_max=8.0, substeps=20):
    return simulate(DESIGN, ctrl, world=DEEP, disturbance=Disturbance("constant", abs(w)) if w >= 0
                    else Disturbance("sequence", 0.0, values=(w,)),
                    options=SimOptions(substeps=substeps, t_max=t_max))


def test_straight_motion_matches_closed_form():
    tr = _run(Constant(20.0, 0.0), w=1.5)
    x0, z0, th0 = DESIGN.mission.start
    t = tr.t
    # theta = 0: x = x0 + u t, z = z0 + w t
    np.testing.assert_allclose(tr.states[:, 0], x0 + 20.0 * t, atol=1e-9)
    np.testing.assert_allclose(tr.states[:, 1], z0 + 1.5 * t, atol=1e-9)
    np.testing.assert_allclose(tr.states[:, 2], th0, atol=1e-12)


@pytest.mark.parametrize("w", [0.0, 2.0, -1.0])
def test_constant_turn_matches_closed_form(w):
    q = 0.05
    tr = _run(Constant(20.0, q), w=w)
    x0, z0, th0 = DESIGN.mission.start
    th = th0 + q * tr.t
    # x' = u cos th + w sin th, z' = -u sin th + w cos th, th = th0 + q t
    x = x0 + (20.0 / q) * (np.sin(th) - math.sin(th0)) - (w / q) * (np.cos(th) - math.cos(th0))
    z = z0 + (20.0 / q) * (np.cos(th) - math.cos(th0)) + (w / q) * (np.sin(th) - math.sin(th0))
    np.testing.assert_allclose(tr.states[:, 2], th, atol=1e-12)
    np.testing.assert_allclose(tr.states[:, 0], x, atol=1e-7)
    np.testing.assert_allclose(tr.states[:, 1], z, atol=1e-7)


def test_waypoint_switch_is_checked_along_the_chord():
    # one plant step of 20 m jumps over the 5 m circle of waypoint 1: still counted as reached
    tr = simulate(DESIGN, Constant(20.0, 0.0), world=flat_world(), disturbance=Disturbance("constant", 0.0),
                  options=SimOptions(substeps=1, t_max=110.0))
    assert tr.waypoint_reach_t[0] == pytest.approx(80.0)
    kinds = [e.kind for e in tr.events]
    assert "waypoint_reached" in kinds
    assert "waypoint_missed" in kinds                # waypoint 2 is 50 m deeper: passed, not reached


class Flaky:
    """Raises on some calls, returns NaN on others, a bad shape on one: the run must go on."""

    def __init__(self):
        self.k = 0

    def reset(self):
        self.k = 0

    def __call__(self, obs):
        self.k += 1
        if self.k in (3, 4):
            raise RuntimeError("forced solver failure")
        if self.k == 6:
            return ControlOutput(u=np.array([np.nan, 0.0]), status="ok")
        if self.k == 8:
            return ControlOutput(u=np.zeros(3), status="ok")
        if self.k == 10:
            return ControlOutput(u=np.array([20.0, 0.0]), status="shifted_plan")
        plan = np.column_stack([np.full(5, 20.0), 0.001 * np.arange(1, 6)])
        return ControlOutput(u=plan[0], status="ok", plan_inputs=plan)


def test_failing_solves_are_events_and_the_run_continues():
    tr = simulate(DESIGN, Flaky(), world=DEEP, disturbance=Disturbance("constant", 0.0),
                  options=SimOptions(t_max=12.0))
    assert tr.t_ctrl.size == 12 and tr.end_reason == "t_max"
    fails = [e for e in tr.events if e.kind == "controller_failure"]
    assert len(fails) == 4
    assert "forced solver failure" in fails[0].detail
    # calls 3, 4 fall back to the shifted plan of call 2: its inputs [1] and [2]
    np.testing.assert_allclose(tr.inputs[2], [20.0, 0.002])
    np.testing.assert_allclose(tr.inputs[3], [20.0, 0.003])
    assert tr.status[2] == tr.status[3] == "shifted_plan"
    assert any(e.kind == "controller_status" and e.detail == "shifted_plan" for e in tr.events)
    m = compute_metrics(tr, DESIGN)
    assert m.controller_failures == 4 and m.failed_steps == 5 and m.input_violations == 0


def test_safe_command_pitches_up_slowly():
    u = safe_command(DESIGN, 0.0)
    assert u[0] == DESIGN.limits.surge_min and u[1] == DESIGN.limits.pitch_rate_max
    assert safe_command(DESIGN, DESIGN.limits.pitch_max)[1] == 0.0


def test_input_violations_are_counted_not_hidden():
    tr = _run(Constant(25.0, 0.2), t_max=3.0)
    m = compute_metrics(tr, DESIGN)
    assert m.input_violations == 3
    assert m.max_input_violation == pytest.approx(5.0)
    assert sum(e.kind == "input_violation" for e in tr.events) == 3


def test_collision_stops_the_run_and_is_recorded():
    tr = simulate(DESIGN, Constant(20.0, -0.08), world=flat_world(1400.0),
                  disturbance=Disturbance("constant", 2.0), options=SimOptions(t_max=60.0))
    assert tr.end_reason == "collision"
    assert tr.clearance[-1] < 0 <= tr.clearance[-2]
    m = compute_metrics(tr, DESIGN)
    assert m.min_clearance < 0 and m.time_below_d_min > 0


def test_save_and_load_round_trip(tmp_path):
    tr = simulate(DESIGN, Flaky(), world=DEEP, options=SimOptions(t_max=6.0))
    npz, js = tr.save(tmp_path)
    assert npz.exists() and js.exists()
    back = load_trajectory(tmp_path)
    np.testing.assert_array_equal(back.states, tr.states)
    np.testing.assert_array_equal(back.plan_inputs, tr.plan_inputs)
    assert back.status == tr.status and back.events == tr.events
    assert compute_metrics(back, DESIGN) == compute_metrics(tr, DESIGN)
