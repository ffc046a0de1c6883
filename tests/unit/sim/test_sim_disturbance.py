"""Heave disturbance profiles: bounds, determinism, closed forms."""

import math

import numpy as np
import pytest

from rnmpc_verify.design import load_preset
from rnmpc_verify.errors import SimulationError
from rnmpc_verify.sim.disturbance import HEAVE_TIME_CONSTANT, Disturbance, make_disturbance

T = np.linspace(0.0, 400.0, 40001)


@pytest.mark.parametrize("kind", ["heave_dynamics", "constant", "sinusoid", "bang_bang"])
def test_every_profile_respects_its_amplitude(kind):
    d = Disturbance(kind, amplitude=1.7, period=20.0, seed=3)
    w = d(T)
    assert np.max(np.abs(w)) <= 1.7 + 1e-12
    assert d.peak() <= 1.7 + 1e-12
    assert np.max(np.abs(w)) <= d.peak() + 1e-12


def test_heave_dynamics_is_seeded_and_varies():
    a, b, c = (Disturbance("heave_dynamics", 2.0, seed=s) for s in (0, 0, 1))
    np.testing.assert_array_equal(a(T), b(T))
    assert not np.allclose(a(T), c(T))
    assert np.std(a(T)) > 0.2
    assert a(0.0) == 0.0


def test_heave_dynamics_obeys_its_first_order_ode():
    d = Disturbance("heave_dynamics", 2.0, seed=5)
    t = np.linspace(10.0, 60.0, 50001)
    w = d(t)
    dw = np.gradient(w, t)
    target = 2.0 * d.rudder(t) / math.radians(25.0)
    resid = dw - (target - w) / HEAVE_TIME_CONSTANT
    knots = np.asarray(d._knots_t)
    smooth = np.searchsorted(knots, t - 2e-3) == np.searchsorted(knots, t + 2e-3)   # away from switches
    assert smooth.sum() > 40000
    assert np.max(np.abs(resid[smooth][5:-5])) < 1e-3


def test_closed_forms():
    assert Disturbance("constant", 1.5)(7.3) == 1.5
    assert Disturbance("sinusoid", 2.0, period=40.0)(10.0) == pytest.approx(2.0)
    bb = Disturbance("bang_bang", 2.0, period=10.0)
    assert bb(1.0) == 2.0 and bb(6.0) == -2.0
    seq = Disturbance("sequence", 0.0, dt=1.0, values=(0.5, -1.0, 2.0))
    assert [seq(t) for t in (0.0, 0.99, 1.0, 2.5, 50.0)] == [0.5, 0.5, -1.0, 2.0, 2.0]
    assert seq.peak() == 2.0


def test_bad_input_is_an_error():
    with pytest.raises(SimulationError):
        Disturbance("gusty", 1.0)
    with pytest.raises(SimulationError):
        Disturbance("sequence", 1.0)
    with pytest.raises(SimulationError):
        Disturbance("constant", float("nan"))


def test_from_design_uses_the_design_section():
    d = make_disturbance(load_preset())
    assert d.kind == "heave_dynamics" and d.amplitude == 2.0 and d.bound == 2.0
    assert make_disturbance(load_preset(), kind="constant")(3.0) == 2.0


@pytest.mark.parametrize("kind", ["heave_dynamics", "constant", "sinusoid", "bang_bang", "sequence"])
def test_scalar_and_array_evaluations_agree(kind):
    d = Disturbance(kind, 1.3, period=17.0, seed=2, values=(0.3, -1.2, 2.0))
    t = np.linspace(0.0, 300.0, 3001)
    np.testing.assert_allclose([d(float(s)) for s in t], d(t), rtol=0, atol=1e-14)
