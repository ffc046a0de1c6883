"""The DVA baseline (Eqs. 37-41, reconstruction of DIGEST.md section 4)."""

import math

import numpy as np
import pytest

from rnmpc_verify.control.base import Circle, Observation
from rnmpc_verify.control.dva import DVA, blend
from rnmpc_verify.design import load_preset
from rnmpc_verify.sim.closed_loop import compute_metrics, simulate

DESIGN = load_preset()


def test_blend_is_smooth_from_0_to_1():
    t = np.linspace(10.0, 15.0, 501)
    d = np.array([blend(s, 10.0, 5.0) for s in t])
    assert d[0] == 0.0 and d[-1] == 1.0 and np.all(np.diff(d) >= 0)
    assert blend(12.5, 10.0, 5.0) == pytest.approx(0.5)
    h = 1e-6                                          # zero slope at both ends (39)
    assert blend(10.0 + h, 10.0, 5.0) / h < 1e-5
    assert (1.0 - blend(15.0 - h, 10.0, 5.0)) / h < 1e-5


def test_track_law_is_eq_37():
    s = np.array([100.0, 1300.0, 0.0])
    tgt = (1600.0, 1350.0, 0.0)
    assert DVA.track_law(s, tgt) == pytest.approx(-math.atan((1350 - 1300) / (1600 - 100)))


def test_avoid_law_climbs_tangent_and_levels_on_top():
    dva = DVA(DESIGN)
    c = Circle(1000.0, 1400.0, 50.0)
    r0 = 50.0 + DESIGN.dva.margin
    on_top = np.array([1000.0, 1400.0 - r0, 0.0])
    assert dva.avoid_law(on_top, c) == pytest.approx(0.0, abs=1e-12)
    upstream = np.array([1000.0 - r0, 1400.0, 0.0])
    assert dva.avoid_law(upstream, c) == pytest.approx(math.pi / 2)
    far = np.array([1000.0 - 20 * r0, 1400.0, 0.0])
    assert 0.0 < dva.avoid_law(far, c) < math.pi / 2 - 0.3   # far away: heads nearer the bearing


def test_pitch_loop_sign_is_stabilising_and_saturated():
    dva = DVA(DESIGN)
    obs = Observation(0.0, np.array([0.0, 1300.0, 0.2]), 0, (1600.0, 1300.0, 0.0))
    out = dva(obs)
    assert out.u[1] == pytest.approx(-min(DESIGN.dva.gain * 0.2, DESIGN.limits.pitch_rate_max))
    assert out.u[0] == DESIGN.limits.surge_max and out.status == "ok"


def test_a_blocking_circle_switches_to_avoidance_and_back():
    dva = DVA(DESIGN)
    c = Circle(150.0, 1330.0, 30.0)
    obs = Observation(0.0, np.array([0.0, 1300.0, 0.0]), 0, (1600.0, 1300.0, 0.0), circles=(c,))
    out = dva(obs)
    assert dva.mode == "avoid" and any("avoid" in e for e in out.events)
    assert out.u[1] == pytest.approx(0.0)               # delta(t_c) = 0: still the old law (40)
    later = Observation(3.0, np.array([60.0, 1300.0, 0.0]), 0, (1600.0, 1300.0, 0.0), circles=(c,))
    assert dva(later).u[1] > 0                          # blending in: pitch up over the circle
    past = Observation(10.0, np.array([300.0, 1250.0, 0.0]), 0, (1600.0, 1300.0, 0.0), circles=(c,))
    dva(past)
    assert dva.mode == "track"


def test_dva_honours_its_input_and_pitch_bounds_in_every_step_of_the_paper_run():
    d = DESIGN.replace("dva.margin", 30.0)
    tr = simulate(d, DVA(d), name="dva")
    lim = d.limits
    assert np.all(tr.inputs[:, 0] >= lim.surge_min) and np.all(tr.inputs[:, 0] <= lim.surge_max)
    assert np.all(np.abs(tr.inputs[:, 1]) <= lim.pitch_rate_max + 1e-15)
    assert np.all(np.abs(tr.states[:, 2]) <= lim.pitch_max)
    m = compute_metrics(tr, d)
    assert m.input_violations == 0 and m.time_pitch_violation == 0.0
    assert tr.end_reason == "completed"
