"""The step-1 infeasibility certificate is sound: when it fires, no input and no solver can pass the check."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rnmpc_verify.control import RNMPC, Circle, Observation
from rnmpc_verify.control.fallback import STEP1_MARGIN, hard_chain, step1_infeasible
from rnmpc_verify.design import load_preset
from rnmpc_verify.model import nominal_numpy

DESIGN = load_preset()
TARGET = (1600.0, 1300.0, 0.0)


def _rr(c: Circle) -> float:
    return c.radius + DESIGN.vehicle.collision_radius + DESIGN.mpc.safe_distance


def _worst_over_inputs(x0, circles, pos1) -> float:
    """min over a fine grid of u_0 (and q_0) of the largest step-1 row violation (brute force)."""
    lim = DESIGN.limits
    us = np.linspace(lim.surge_min, lim.surge_max, 4001)
    qs = np.linspace(-lim.pitch_rate_max, lim.pitch_rate_max, 5)
    best = math.inf
    for q in qs:
        x1 = nominal_numpy(np.tile(x0, (us.size, 1)), np.column_stack([us, np.full(us.size, q)]), DESIGN.mpc.dt)
        worst = np.full(us.size, -math.inf)
        for c in circles:
            d = np.sqrt((x1[:, 0] - c.x) ** 2 + (x1[:, 1] - c.z) ** 2 + 1e-9)
            worst = np.maximum(worst, _rr(c) + pos1 - d)
        best = min(best, float(worst.min()))
    return best


def test_a_circle_right_below_is_certified():
    x0 = np.array([300.0, 1300.0, 0.0])
    c = Circle(300.0, 1330.0, 20.0)
    assert step1_infeasible(DESIGN, x0, [(c.x, c.z, _rr(c))], 2.0) is not None
    far = Circle(300.0, 1400.0, 20.0)
    assert step1_infeasible(DESIGN, x0, [(far.x, far.z, _rr(far))], 2.0) is None


def test_property_every_certificate_is_backed_by_brute_force_and_by_the_chain():
    """Property: a certified state has every sampled input violating a row by > STEP1_MARGIN,
    and the full hard chain (all solvers) returns no answer that passes the check."""
    rng = np.random.default_rng(7)
    ctrl = RNMPC(DESIGN, solver="sqp_qrqp", compiler=None)
    pos1 = float(ctrl.position_radii[1])
    fired = 0
    for _ in range(60):
        x0 = np.array([500.0, 1300.0, rng.uniform(-0.7, 0.7)])
        circles = [Circle(500.0 + rng.uniform(-30, 60), 1300.0 + rng.uniform(-60, 60), rng.uniform(5, 30))
                   for _ in range(rng.integers(1, 4))]
        why = step1_infeasible(DESIGN, x0, [(c.x, c.z, _rr(c)) for c in circles], pos1)
        if why is None:
            continue
        fired += 1
        assert _worst_over_inputs(x0, circles, pos1) > STEP1_MARGIN
        out = ctrl(Observation(0.0, x0, 0, TARGET, tuple(circles)))
        assert out.status != "ok" and out.solves == 0
        assert any(e.startswith("infeasible_step1:") for e in out.events)
        # the chain it skipped finds nothing either
        tr = ctrl._transcription(ctrl._bucket)
        relevant, extra = ctrl._select_circles(x0, tuple(circles), [])
        p, lbg, ubg = ctrl._parameters(tr, x0, np.array(TARGET), relevant)
        lbx, ubx = tr.lbx.copy(), tr.ubx.copy()
        lbx[tr.ix[0]] = ubx[tr.ix[0]] = x0
        ans, n, _ = hard_chain(ctrl, tr, ctrl._bucket, x0, p, lbx, ubx, lbg, ubg, False, extra, [])
        assert ans is None and n == 1 + len(ctrl.fallbacks)
        ctrl.reset()
    assert fired >= 5  # the property was exercised


@pytest.mark.parametrize("theta", [0.0, 0.4, -0.4])
def test_no_certificate_where_some_input_is_feasible(theta):
    x0 = np.array([0.0, 1300.0, theta])
    c = Circle(60.0, 1300.0, 5.0)   # ahead, but stopping (u = 0) keeps x_1 clear
    assert step1_infeasible(DESIGN, x0, [(c.x, c.z, _rr(c))], 2.0) is None


def test_the_certificate_can_be_turned_off():
    x0 = np.array([300.0, 1300.0, 0.0])
    obs = Observation(0.0, x0, 0, TARGET, (Circle(300.0, 1330.0, 20.0),))
    on = RNMPC(DESIGN, solver="sqp_qrqp", compiler=None)(obs)
    off = RNMPC(DESIGN, solver="sqp_qrqp", compiler=None, step1_certificate=False)(obs)
    assert on.solves == 0 and off.solves == 4
    assert on.status == off.status == "safe_stop"
    np.testing.assert_array_equal(on.u, off.u)
    np.testing.assert_array_equal(on.plan, off.plan)
