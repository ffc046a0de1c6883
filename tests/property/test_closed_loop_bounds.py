"""Property tests that drive the plant and the closed loop to confirm or break the paper's bounds.

Confirmed: Lemma 1 (both readings) bounds the Euler plant (4) for every admissible input and
heave sequence. Broken, with re-computed counterexamples: the structural bound beyond
Assumption 1 (|w| up to 1.5 w_bar); the same bound for the continuous plant the closed loop
simulates (the zero-order-hold pitch drift, under Assumption 1). The controller's own claims in
closed loop (feasibility, terminal invariance, the tube, arrival, clearance) are in
test_closed_loop_properties.py.
"""

from __future__ import annotations


import numpy as np
import pytest
from hypothesis import Phase, find, given, settings
from hypothesis import strategies as st

from rnmpc_verify import load_preset, model
from rnmpc_verify import testing as rt
from rnmpc_verify.settings import READINGS

PRESET = load_preset()
N = PRESET.mpc.horizon
FIND = settings(max_examples=60, phases=[Phase.generate], database=None, derandomize=True, deadline=None)


@st.composite
def lemma1_cases(draw, bound=None):  # noqa: ANN001, ANN201
    """A design variant with an initial state, an input sequence in U and a heave sequence."""
    d = draw(rt.designs())
    n = d.mpc.horizon
    return (d, draw(rt.initial_states(d)), draw(rt.input_sequences(d, n)),
            draw(rt.disturbance_sequences(d, n, bound=bound)))


def _euler_by_hand(d, x0, inputs, heave):  # noqa: ANN001, ANN202
    """Independent re-computation: Eq. (4) and Eq. (5) stepped with numpy, position errors."""
    x, xh, errs = np.array(x0, float), np.array(x0, float), [0.0]
    for u, w in zip(inputs, heave):
        x = x + d.mpc.dt * model.continuous_numpy(x, u, w)
        xh = model.nominal_numpy(xh, u, d.mpc.dt)
        errs.append(float(np.hypot(*(x[:2] - xh[:2]))))
    return errs


def _rk4_by_hand(d, x0, inputs, heave, sub=200):  # noqa: ANN001, ANN202
    """Independent re-computation of the continuous plant: classic RK4 on Eq. (2), heave held per dt."""
    x, xh, h, errs = np.array(x0, float), np.array(x0, float), d.mpc.dt / sub, [0.0]
    for u, w in zip(inputs, heave):
        for _ in range(sub):
            f = lambda y: model.continuous_numpy(y, u, w)  # noqa: E731
            a = f(x)
            b = f(x + 0.5 * h * a)
            c = f(x + 0.5 * h * b)
            e = f(x + h * c)
            x = x + h / 6 * (a + 2 * b + 2 * c + e)
        xh = model.nominal_numpy(xh, u, d.mpc.dt)
        errs.append(float(np.hypot(*(x[:2] - xh[:2]))))
    return errs


# --------------------------------------------------------------------------- confirmed

@given(lemma1_cases())
def test_lemma1_bounds_the_euler_plant_in_both_readings(case) -> None:  # noqa: ANN001
    """Property: for every design variant, admissible input sequence in U and heave |w| <= w_bar,
    the Euler plant (4) stays within the Lemma 1 radius of the nominal prediction (6) at every
    step, in every reading (literal, structural and the larger sampled radius)."""
    d, x0, u, w = case
    for reading in READINGS:
        chk = rt.prediction_error_check(d, x0, u, w, reading)
        assert chk.within_assumption1
        assert chk.euler.holds, (reading, chk.euler.violations, chk.radius_position)


@given(lemma1_cases())
def test_the_sampled_reading_bounds_the_continuous_plant(case) -> None:  # noqa: ANN001
    """Property: the sampled reading's radius i (w_bar dt + u_bar q_bar dt^2/2) bounds the continuous
    plant (2) with held inputs in U and held heave |w| <= w_bar, for every design variant (the plant
    the closed loop integrates; the structural radius does not, see below)."""
    d, x0, u, w = case
    chk = rt.prediction_error_check(d, x0, u, w, "sampled")
    assert chk.continuous.holds, (chk.continuous.violations, chk.radius_position)


# --------------------------------------------------------------------------- broken, re-computed

def test_beyond_assumption1_the_structural_bound_breaks() -> None:
    """Property: with |w| up to 1.5 w_bar, a heave sequence exists that drives the Euler plant
    outside the structural radius; the counterexample is re-computed independently."""
    d = PRESET
    x0, u = np.array([100.0, 1300.0, 0.2]), np.tile([d.limits.surge_max, 0.0], (N, 1))
    w = find(rt.disturbance_sequences(d, N, bound=1.5 * d.limits.heave_max),
             lambda w: not rt.prediction_error_check(d, x0, u, w, "structural").euler.holds,
             settings=FIND)
    radii = rt.prediction_error_check(d, x0, u, w, "structural").radius_position
    errs = _euler_by_hand(d, x0, u, w)
    over = [e - r for e, r in zip(errs, radii)]
    assert max(over) > 1e-6, (w, errs, radii)
    assert np.max(np.abs(w)) > d.limits.heave_max  # only breaking Assumption 1 can do it


def test_continuous_plant_leaves_the_lemma1_radius_under_assumption1() -> None:
    """Property: (a finding) the continuous plant the closed loop integrates is NOT bounded by
    Lemma 1, even with |w| <= w_bar and inputs in U; a counterexample is found and re-computed
    with an independent RK4. Lemma 1 holds for the Euler plant (4) only."""
    d = PRESET
    x0 = np.array([100.0, 1300.0, 0.0])

    def broken(case) -> bool:  # noqa: ANN001
        u, w = case
        chk = rt.prediction_error_check(d, x0, u, w, "structural")
        return chk.euler.holds and not chk.continuous.holds

    u, w = find(st.tuples(rt.input_sequences(d, N), rt.disturbance_sequences(d, N)), broken, settings=FIND)
    assert np.max(np.abs(w)) <= d.limits.heave_max
    radii = rt.prediction_error_check(d, x0, u, w, "structural").radius_position
    errs = _rk4_by_hand(d, x0, u, w)
    assert max(e - r for e, r in zip(errs, radii)) > 1e-3, (u, w, errs, radii)
    # the worst case at the bounds: q = q_bar, w = -w_bar: one step exceeds gamma by ~u q dt^2/2
    worst = rt.prediction_error_check(d, x0, np.tile([d.limits.surge_max, d.limits.pitch_rate_max], (N, 1)),
                                      [-d.limits.heave_max] * N, "structural")
    excess = -worst.continuous.residual[1]
    half = d.limits.surge_max * d.limits.pitch_rate_max * d.mpc.dt**2 / 2
    assert excess == pytest.approx(half, rel=0.01)


# --------------------------------------------------------------------------- longer searches

@pytest.mark.slow
def test_slow_independent_bounded_heave_also_breaks_d_min() -> None:
    """Property: (slow search, a finding) independent heave samples |w| <= w_bar (no sustained
    runs built in) over the first 60 s also find a clearance below d_min; the counterexample is
    re-integrated independently and its clearance re-computed from the world's geometry."""
    d = PRESET
    w = find(rt.disturbance_sequences(d, 60),
             lambda w: not rt.closed_loop_properties(d, w, t_max=60.0, legs=0).clearance.holds,
             settings=settings(FIND, max_examples=300))
    p = rt.closed_loop_properties(d, w, t_max=60.0, legs=0)
    r = rt.recheck_independently(d, p)
    assert np.max(np.abs(w)) <= d.limits.heave_max
    assert r.margin_clearance < 0 and r.agrees(p.clearance.margin)
