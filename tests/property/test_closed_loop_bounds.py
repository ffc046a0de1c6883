"""Property tests that drive the plant and the closed loop to confirm or break the paper's bounds.

Confirmed: Lemma 1 (both readings) bounds the Euler plant (4) for every admissible input and
heave sequence; the RNMPC's outputs lie in U. Broken, with re-computed counterexamples: the
structural bound beyond Assumption 1 (|w| up to 1.5 w_bar); the same bound for the continuous
plant the closed loop simulates (the zero-order-hold pitch drift, under Assumption 1); the RNMPC's
clearance >= d_min over the first seamount of the tase2024 world under bounded heave; realised
closed-loop states against the plan made i steps earlier (re-planning is not Lemma 1's setting).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import Phase, find, given, settings
from hypothesis import strategies as st

from rnmpc_verify import load_preset, model
from rnmpc_verify import testing as rt
from rnmpc_verify.settings import PROPERTY_CHECK_TOL, READINGS
from rnmpc_verify.sim.closed_loop import INPUT_TOL

PRESET = load_preset()
N = PRESET.mpc.horizon
SEAMOUNT_T = 45.0  # [s]: the first seamount (x = 800 m) is passed at about t = 35-40 s
# closed loops cost ~0.7 s each: a fraction of the profile's examples (nightly still scales)
FEW = max(3, settings.default.max_examples // 6)
# no shrinking for closed-loop properties: each shrink step is a whole run
LOOP = settings(max_examples=FEW, phases=[Phase.explicit, Phase.reuse, Phase.generate], deadline=None)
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
    step, in the literal and in the structural reading."""
    d, x0, u, w = case
    for reading in READINGS:
        chk = rt.prediction_error_check(d, x0, u, w, reading)
        assert chk.within_assumption1
        assert chk.euler.holds, (reading, chk.euler.violations, chk.radius_position)


@given(rt.observations(PRESET, max_circles=3))
@settings(max_examples=max(10, settings.default.max_examples))
def test_rnmpc_outputs_are_in_U(obs) -> None:  # noqa: ANN001
    """Property: whatever the state, target and obstacle circles (overlapping the vehicle or not),
    the RNMPC's applied input and every planned input lie in U (14)."""
    ctrl = _rnmpc()
    ctrl.reset()
    out = ctrl(obs)
    lim = PRESET.limits
    for u in [np.asarray(out.u, float), *np.asarray(out.plan_inputs, float)]:
        assert lim.surge_min - INPUT_TOL <= u[0] <= lim.surge_max + INPUT_TOL, (out.status, u)
        assert abs(u[1]) <= lim.pitch_rate_max + INPUT_TOL, (out.status, u)


@given(rt.disturbance_sequences(PRESET, int(SEAMOUNT_T)))
@LOOP
def test_closed_loop_inputs_stay_in_U_and_replayed_plans_hold_lemma1(heave) -> None:  # noqa: ANN001
    """Property: over the first seamount under bounded heave, every applied input is in U, and
    every RNMPC plan's own inputs, replayed on the Euler plant from the state it was made at
    under the run's heave, stay within the structural radius (Lemma 1 in situ)."""
    pc = rt.plan_containment_check(PRESET, heave, t_max=SEAMOUNT_T)
    chk = rt.closed_loop_check(PRESET, heave, t_max=SEAMOUNT_T)
    assert chk.margin_input >= -INPUT_TOL
    assert len(pc.plan_steps) >= 10
    tol = PROPERTY_CHECK_TOL * (1 + max(pc.radius_position))
    assert pc.margin_replay_euler >= -tol, pc.worst("replay_euler")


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


def test_rnmpc_breaks_d_min_over_the_first_seamount_under_bounded_heave() -> None:
    """Property: (a finding) a heave sequence with |w| <= w_bar exists under which the RNMPC's
    clearance over the first seamount of the tase2024 world drops below d_min; the search's
    counterexample is re-run from scratch and its clearance re-computed from the world."""
    d = PRESET
    w = find(rt.disturbance_sequences(d, int(SEAMOUNT_T), segments=3),
             lambda w: rt.closed_loop_check(d, w, t_max=SEAMOUNT_T).margin_clearance < 0, settings=FIND)
    _assert_real_d_min_counterexample(d, w, SEAMOUNT_T)


def _assert_real_d_min_counterexample(d, w, t_max) -> None:  # noqa: ANN001
    """Re-run the heave ``w`` with a fresh RNMPC; re-compute the clearance from the world."""
    from rnmpc_verify.control.rnmpc import RNMPC
    from rnmpc_verify.sim.closed_loop import SimOptions, simulate
    from rnmpc_verify.sim.world import make_world

    assert np.max(np.abs(w)) <= d.limits.heave_max  # Assumption 1 holds for the counterexample
    tr = simulate(d, RNMPC(d), disturbance=rt.sequence_disturbance(d, w), options=SimOptions(t_max=t_max))
    world = make_world(d)
    clear = np.array([world.clearance(x, d.vehicle.collision_radius) for x in tr.states])
    k = int(np.argmin(clear))
    assert clear[k] < d.mpc.safe_distance, (clear[k], tr.t[k])
    assert np.all(tr.inputs[:, 0] <= d.limits.surge_max + INPUT_TOL)
    assert np.all(np.abs(tr.inputs[:, 1]) <= d.limits.pitch_rate_max + INPUT_TOL)


def test_realised_closed_loop_states_leave_the_plans_tightening_radius() -> None:
    """Property: (a finding) in closed loop the RNMPC re-plans every step, so the realised state
    x_{k+i} is not within the structural radius of the plan made at k (Lemma 1 assumes the same
    inputs); the worst (k, i) of the default heave run is re-computed from the trajectory."""
    pc = rt.plan_containment_check(PRESET, None, t_max=SEAMOUNT_T)
    assert pc.margin_closed_loop < 0
    k, i = pc.worst("closed_loop")
    tr = pc.trajectory
    e = tr.states_ctrl[k + i] - tr.plans[k, i]
    resid = min(pc.radius_position[i] - float(np.hypot(e[0], e[1])), pc.radius_pitch[i] - abs(float(e[2])))
    assert resid < 0
    assert math.isclose(resid, pc.margin_closed_loop, rel_tol=1e-9, abs_tol=1e-12)


# --------------------------------------------------------------------------- longer searches

@pytest.mark.slow
def test_slow_independent_bounded_heave_also_breaks_d_min() -> None:
    """Property: (slow search, a finding) independent heave samples |w| <= w_bar (no sustained
    runs built in) over the first 60 s also find a clearance below d_min; the counterexample is
    re-run from scratch and its clearance re-computed from the world."""
    d = PRESET
    w = find(rt.disturbance_sequences(d, 60), lambda w: rt.closed_loop_check(d, w, t_max=60.0).margin_clearance < 0,
             settings=settings(FIND, max_examples=300))
    _assert_real_d_min_counterexample(d, w, 60.0)


_CTRL: list = []


def _rnmpc():  # noqa: ANN202
    """One RNMPC for the preset, built once (its solver is compiled and cached on first use)."""
    if not _CTRL:
        from rnmpc_verify.control.rnmpc import RNMPC

        _CTRL.append(RNMPC(PRESET))
    return _CTRL[0]
