"""A heave switch inside a plant step is integrated as the vehicle sees it (sim/plant.py, Jumps)."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from rnmpc_verify.sim import Disturbance
from rnmpc_verify.sim.plant import rk4_steps


def _exact(x, u, w, t0, t1):
    """The continuous plant (Eq. 2) with u, q held and w constant on [t0, t1], in closed form."""
    u0, q = u
    th0 = x[2]
    th1 = th0 + q * (t1 - t0)
    sc, cc = (math.sin(th1) - math.sin(th0)) / q, (math.cos(th1) - math.cos(th0)) / q
    return (x[0] + u0 * sc - w * cc, x[1] + u0 * cc + w * sc, th1)


def _exact_piecewise(x, u, dist, t0, t1):
    cuts = [t0, *dist.jumps(t0, t1), t1]
    for a, b in zip(cuts, cuts[1:], strict=False):
        x = _exact(x, u, dist(0.5 * (a + b)), a, b)
    return x


@settings(max_examples=40, deadline=None, derandomize=True)
@given(
    period=st.floats(0.31, 7.0),
    q=st.floats(0.01, 0.087),
    u0=st.floats(0.0, 20.0),
    theta=st.floats(-0.6, 0.6),
    kind=st.sampled_from(["bang_bang", "sequence"]),
)
def test_a_switch_inside_a_step_is_integrated_exactly(period, q, u0, theta, kind):
    """Property: over one control interval with switches anywhere inside the plant steps, the
    plant's integration equals the closed form piece by piece (to RK4's error on smooth pieces)."""
    dist = (
        Disturbance("bang_bang", 2.0, period=period)
        if kind == "bang_bang"
        else Disturbance("sequence", 2.0, dt=0.5 * period, values=(2.0, -2.0, 1.3, -0.7, 2.0, -2.0) * 20)
    )
    x, u, h = (100.0, 1300.0, theta), (u0, q), 0.05
    ts = [3.0 + j * h for j in range(20)]
    got = rk4_steps(x, np.array(u), dist, ts, h)[-1]
    want = _exact_piecewise(x, u, dist, 3.0, 4.0)
    assert max(abs(a - b) for a, b in zip(got, want, strict=True)) < 1e-8


def test_the_switch_would_be_smeared_by_stage_evaluation():
    """The check above can fail: RK4's stage evaluations across a switch (the old integration)
    miss the closed form by far more than its tolerance."""
    dist = Disturbance("bang_bang", 2.0, period=2.02)  # a switch at 1.01 s, inside the step [1.0, 1.05]
    x, u, h = (0.0, 1300.0, 0.1), (15.0, 0.05), 0.05
    smeared = rk4_steps(x, np.array(u), lambda t: dist(t), [1.0], h)[0]  # a plain callable: no jumps
    want = _exact_piecewise(x, u, dist, 1.0, 1.05)
    got = rk4_steps(x, np.array(u), dist, [1.0], h)[0]
    assert max(abs(a - b) for a, b in zip(got, want, strict=True)) < 1e-9
    assert max(abs(a - b) for a, b in zip(smeared, want, strict=True)) > 1e-3


def test_jumps_lists_the_switch_times():
    bb = Disturbance("bang_bang", 1.0, period=4.0)
    assert bb.jumps(0.0, 10.0) == (2.0, 4.0, 6.0, 8.0)
    assert bb.jumps(2.0, 4.0) == ()  # open interval
    seq = Disturbance("sequence", 1.0, dt=1.5, values=(1.0, -1.0, 0.5))
    assert seq.jumps(0.0, 100.0) == (1.5, 3.0)  # the last value is held on
    assert Disturbance("sinusoid", 1.0).jumps(0.0, 100.0) == ()
