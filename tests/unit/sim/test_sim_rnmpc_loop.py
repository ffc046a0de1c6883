"""RNMPC in the closed loop: it honours its constraints in every step; forced failures are events."""

import math

import numpy as np
import pytest

from rnmpc_verify.design import load_preset
from rnmpc_verify.control.solvers import Solve, SolverSet
from rnmpc_verify.sim.closed_loop import SimOptions, compute_metrics, simulate

rnmpc = pytest.importorskip("rnmpc_verify.control.rnmpc")
DESIGN = load_preset()
TOL = 1e-6


def _check_every_step(tr, design):
    lim = design.limits
    R, dmin = design.vehicle.collision_radius, design.mpc.safe_distance
    u = tr.inputs
    assert np.all(u[:, 0] >= lim.surge_min - TOL) and np.all(u[:, 0] <= lim.surge_max + TOL)
    assert np.all(np.abs(u[:, 1]) <= lim.pitch_rate_max + TOL)
    assert np.all(np.abs(tr.states[:, 2]) <= lim.pitch_max + TOL)
    checked = 0
    for k, status in enumerate(tr.status):
        if status != "ok":
            continue
        plan = tr.plans[k]
        plan = plan[np.all(np.isfinite(plan), axis=1)]
        pu = tr.plan_inputs[k]
        pu = pu[np.all(np.isfinite(pu), axis=1)]
        assert np.all(pu[:, 0] >= lim.surge_min - TOL) and np.all(np.abs(pu[:, 1]) <= lim.pitch_rate_max + TOL)
        assert np.all(np.abs(plan[:, 2]) <= lim.pitch_max + TOL)
        np.testing.assert_allclose(plan[0], tr.states_ctrl[k], atol=1e-6)
        for c in tr.circles_at(k):
            gap = np.hypot(plan[1:, 0] - c.x, plan[1:, 1] - c.z) - (R + c.radius + dmin)
            near = gap < 1e3
            assert np.all(gap[near] >= -1e-4), (k, c, gap)
        checked += 1
    return checked


def test_rnmpc_honours_its_constraints_over_the_first_seamount():
    tr = simulate(DESIGN, rnmpc.RNMPC(DESIGN), options=SimOptions(t_max=45.0), name="rnmpc")
    assert _check_every_step(tr, DESIGN) >= 30
    m = compute_metrics(tr, DESIGN)
    assert m.input_violations == 0 and m.controller_failures == 0


class _FailFirstCalls(SolverSet):
    """Every solve of the controller's first ``calls`` calls fails (an injected solver failure)."""

    def __init__(self, calls: int):
        super().__init__("auto")
        self.calls = calls

    def solve(self, stage, kind, problem, key, *args):
        if self.calls > 0:
            return Solve(None, None, None, "injected failure", 0.0)
        return super().solve(stage, kind, problem, key, *args)


class _Counting:
    """Wraps a controller: decrements the solver set's failing-call budget after each call."""

    def __init__(self, ctrl, fails):
        self.ctrl, self.fails = ctrl, fails

    def reset(self):
        self.ctrl.reset()

    def __call__(self, obs):
        try:
            return self.ctrl(obs)
        finally:
            self.fails.calls -= 1


def test_injected_rnmpc_failure_is_an_event_and_the_run_continues():
    fails = _FailFirstCalls(2)
    ctrl = _Counting(rnmpc.RNMPC(DESIGN, solvers=fails), fails)
    tr = simulate(DESIGN, ctrl, options=SimOptions(t_max=6.0), name="rnmpc")
    assert tr.t_ctrl.size == 6
    assert tr.status[0] != "ok" and tr.status[1] != "ok" and tr.status[2] == "ok"
    assert sum(e.kind == "controller_status" for e in tr.events) >= 2


@pytest.mark.slow
def test_rnmpc_full_paper_scenario_every_step():
    tr = simulate(DESIGN, rnmpc.RNMPC(DESIGN), name="rnmpc")
    _check_every_step(tr, DESIGN)
    m = compute_metrics(tr, DESIGN)
    assert tr.end_reason == "completed", m
