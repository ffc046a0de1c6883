"""The public strategies of rnmpc_verify.testing draw only valid values; the checks' residuals are right."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.errors import InvalidArgument

from rnmpc_verify import Design, SimulationError, load_preset
from rnmpc_verify import testing as rt
from rnmpc_verify.control.base import Observation

PRESET = load_preset()
N = PRESET.mpc.horizon


def test_all_names_exist() -> None:
    for name in rt.__all__:
        assert hasattr(rt, name), name
    assert set(rt.DEFAULT_VARY) <= set(rt.VARIABLE_KEYS)


@given(rt.designs(vary=rt.VARIABLE_KEYS))
def test_every_design_draw_is_a_valid_design(d) -> None:  # noqa: ANN001
    """Property: varying every variable key at once still gives a validated Design."""
    assert isinstance(d, Design)
    assert d.limits.surge_min <= d.limits.surge_max and d.limits.surge_max > 0
    assert 0 < d.limits.pitch_max < math.pi / 2 and d.mpc.dt > 0 and d.mpc.horizon >= 1
    for w in d.mpc.weights():
        assert np.all(np.linalg.eigvalsh(w) > 0)
    assert d.terminal.k1 < 0 and d.terminal.k2 < 0  # the preset's signs are kept


@given(rt.designs())
def test_default_design_draws_stay_in_their_factor_ranges(d) -> None:  # noqa: ANN001
    assert 0.025 * 20 <= d.limits.surge_max <= 1.5 * 20
    assert 0 <= d.limits.heave_max <= 2.5 * 2
    assert 0.05 <= d.mpc.dt <= 2.0
    assert 1 <= d.mpc.horizon <= 10
    assert d.vehicle == PRESET.vehicle and d.mpc.Q == PRESET.mpc.Q  # keys not varied stay


@given(rt.designs(ranges={"mpc.dt": (0.5, 0.5), "limits.pitch_max_deg": (0.0, 30.0)}))
def test_ranges_override_and_are_clipped_to_valid(d) -> None:  # noqa: ANN001
    assert d.mpc.dt == 0.5
    # the preset's steepest leg is atan(50/200) ~ 14.04 deg: pitch_max may not go below it
    assert math.radians(14.03) < d.limits.pitch_max <= math.radians(30.0)


def test_design_strategy_arguments_are_validated() -> None:
    with pytest.raises(InvalidArgument, match="cannot vary"):
        rt.designs(vary=("mpc.dtt",))
    with pytest.raises(InvalidArgument, match="no valid value"):
        rt.designs(ranges={"mpc.dt": (-2.0, -1.0)})
    with pytest.raises(InvalidArgument, match="lo <= hi"):
        rt.designs(ranges={"mpc.dt": (2.0, 1.0)})
    with pytest.raises(InvalidArgument, match="must be a Design"):
        rt.designs(base="tase2024")  # type: ignore[arg-type]


@given(rt.input_sequences(PRESET, 7))
def test_input_draws_are_in_U(u) -> None:  # noqa: ANN001
    lim = PRESET.limits
    assert u.shape == (7, 2)
    assert np.all((lim.surge_min <= u[:, 0]) & (u[:, 0] <= lim.surge_max))
    assert np.all(np.abs(u[:, 1]) <= lim.pitch_rate_max)


@given(st.data())
def test_heave_draws_respect_their_bound(data) -> None:  # noqa: ANN001
    bound = data.draw(st.sampled_from([None, 0.0, 1.0, 3.0]))
    segments = data.draw(st.sampled_from([None, 1, 3]))
    w = data.draw(rt.disturbance_sequences(PRESET, 12, bound=bound, segments=segments))
    b = PRESET.limits.heave_max if bound is None else bound
    assert w.shape == (12,) and np.all(np.isfinite(w)) and np.all(np.abs(w) <= b)
    if segments is not None:
        assert np.count_nonzero(np.diff(w)) <= segments - 1


def test_heave_strategy_arguments_are_validated() -> None:
    with pytest.raises(InvalidArgument, match="bound"):
        rt.disturbance_sequences(PRESET, 3, bound=math.nan)
    with pytest.raises(InvalidArgument, match="n must be"):
        rt.disturbance_sequences(PRESET, 0)
    with pytest.raises(InvalidArgument, match="segments"):
        rt.disturbance_sequences(PRESET, 3, segments=0)


@given(rt.initial_states(PRESET))
def test_initial_states_lie_in_the_workspace_and_pitch_bound(x) -> None:  # noqa: ANN001
    (x0, x1), (z0, z1) = PRESET.mission.workspace
    assert x.shape == (3,) and x0 <= x[0] <= x1 and z0 <= x[1] <= z1
    assert abs(x[2]) <= PRESET.limits.pitch_max


@given(rt.observations(PRESET, max_circles=4))
def test_observations_are_well_formed(obs) -> None:  # noqa: ANN001
    assert isinstance(obs, Observation)
    assert obs.target[:2] == PRESET.mission.waypoints[obs.waypoint_index]
    assert obs.target[2] == PRESET.mission.reference_pitches()[obs.waypoint_index]
    assert len(obs.circles) <= 4 and all(c.radius > 0 for c in obs.circles)


# --------------------------------------------------------------------------- the checks

X0 = np.array([100.0, 1300.0, 0.3])


def test_constant_heave_at_constant_pitch_attains_the_structural_radius() -> None:
    """Known answer: q = 0, w = w_bar: the error grows by exactly gamma per step (residual 0), and
    the continuous plant equals the Euler plant (the pitch does not move within a step)."""
    u = np.tile([PRESET.limits.surge_max, 0.0], (N, 1))
    chk = rt.prediction_error_check(PRESET, X0, u, [PRESET.limits.heave_max] * N, "structural")
    np.testing.assert_allclose(chk.euler.error_position, [i * PRESET.gamma for i in range(N + 1)], rtol=1e-12)
    np.testing.assert_allclose(chk.euler.residual, 0.0, atol=1e-9)
    np.testing.assert_allclose(chk.continuous.error_position, chk.euler.error_position, rtol=1e-9)
    assert chk.euler.holds and chk.continuous.holds and chk.within_assumption1
    assert chk.radius_pitch == (0.0,) * (N + 1)


def test_literal_residual_is_the_ball_radius_minus_the_full_norm() -> None:
    u = np.tile([10.0, 0.05], (N, 1))
    w = [1.0, -2.0, 0.5, 2.0, -1.0]
    chk = rt.prediction_error_check(PRESET, X0, u, w, "literal")
    np.testing.assert_allclose(np.array(chk.radius_position) - np.array(chk.euler.error_norm),
                               chk.euler.residual)
    assert chk.radius_position[2] == pytest.approx(2 * (1 + 21))  # gamma (L_f^2 - 1)/(L_f - 1)


def test_no_heave_no_euler_error_but_the_continuous_plant_drifts() -> None:
    u = np.tile([PRESET.limits.surge_max, PRESET.limits.pitch_rate_max], (N, 1))
    chk = rt.prediction_error_check(PRESET, X0, u, [0.0] * N, "structural")
    assert max(chk.euler.error_position) == 0.0
    # zero-order-hold pitch drift: about u q dt^2 / 2 per step, with no heave at all
    assert chk.continuous.error_position[1] == pytest.approx(20 * PRESET.limits.pitch_rate_max / 2, rel=0.01)
    assert chk.continuous.holds  # 0.87 m < gamma: without heave the drift alone stays inside


def test_heave_beyond_the_bound_is_flagged_and_breaks_the_radius() -> None:
    u = np.tile([PRESET.limits.surge_max, 0.0], (N, 1))
    chk = rt.prediction_error_check(PRESET, X0, u, [3.0] * N, "structural")
    assert not chk.within_assumption1 and chk.heave_peak == 3.0
    assert chk.euler.violations[0] == (1, pytest.approx(-1.0))


def test_a_callable_heave_matches_its_samples() -> None:
    u = np.tile([PRESET.limits.surge_max, 0.0], (N, 1))
    a = rt.prediction_error_check(PRESET, X0, u, lambda t: 1.5, "structural")
    b = rt.prediction_error_check(PRESET, X0, u, [1.5] * N, "structural")
    assert a.euler.residual == b.euler.residual


def test_check_arguments_are_validated() -> None:
    u = np.zeros((N, 2))
    with pytest.raises(SimulationError, match="x0"):
        rt.prediction_error_check(PRESET, [0.0, math.nan, 0.0], u, [0.0] * N)
    with pytest.raises(SimulationError, match="inputs"):
        rt.prediction_error_check(PRESET, X0, np.zeros((N, 3)), [0.0] * N)
    with pytest.raises(SimulationError, match="samples"):
        rt.prediction_error_check(PRESET, X0, u, [0.0] * (N - 1))
    with pytest.raises(SimulationError, match="reading"):
        rt.prediction_error_check(PRESET, X0, u, [0.0] * N, "literally")


def test_closed_loop_check_residuals_agree_with_the_metrics() -> None:
    chk = rt.closed_loop_check(PRESET, [0.0] * 12, t_max=12.0)
    assert chk.margin_clearance == pytest.approx(chk.metrics.min_clearance - PRESET.mpc.safe_distance)
    assert len(chk.input_residual) == chk.metrics.steps == 12
    assert chk.margin_input >= -1e-7 and chk.within_assumption1
    assert chk.holds == (chk.margin_clearance >= 0 and chk.margin_input >= -1e-7)
    t = np.array(chk.t)
    assert chk.worst_clearance_time in t


def test_plan_containment_reuses_a_given_trajectory() -> None:
    chk = rt.closed_loop_check(PRESET, [2.0] * 10, t_max=10.0)
    pc = rt.plan_containment_check(PRESET, [2.0] * 10, trajectory=chk.trajectory)
    assert pc.trajectory is chk.trajectory and len(pc.plan_steps) >= 5
    rows = np.array(pc.closed_loop)
    assert rows.shape == (len(pc.plan_steps), N)
    assert np.all(np.isnan(rows[-1, 1:]))  # the last plan's future is past the run's end
    # constant heave at the bound: the Euler replay sits on the radius (Lemma 1 is tight)
    assert abs(pc.margin_replay_euler) < 1e-6


@settings(max_examples=10)
@given(st.floats(-5.0, 5.0))
def test_sequence_disturbance_holds_each_value_for_dt(v) -> None:  # noqa: ANN001
    dist = rt.sequence_disturbance(PRESET, [v, -v])
    assert dist(0.0) == v and dist(PRESET.mpc.dt * 1.5) == -v and dist(100.0) == -v
    assert dist.bound == PRESET.limits.heave_max


def test_the_module_docstring_example_runs() -> None:
    """The documented example, pointed at the preset: the Lemma 1 test passes as written."""
    doc = rt.__doc__
    code = doc[doc.index(".. code-block:: python") + len(".. code-block:: python"):doc.index("For the preset")]
    code = "\n".join(line[4:] for line in code.splitlines())
    code = code.replace('load_design("my_auv.toml")', "load_design(None)")
    ns: dict = {}
    exec(compile(code, "testing-docstring", "exec"), ns)  # noqa: S102 - our own docstring
    settings(max_examples=10)(ns["test_lemma1_bounds_my_prediction_error"])()
    assert callable(ns["test_my_rnmpc_keeps_d_min_for_45_s"])


@given(rt.designs(vary=(), ranges={"mpc.horizon": (3, 4), "terminal.k1": (-2.0, -0.5)}))
def test_ranges_add_their_keys_and_integers_stay_integers(d) -> None:  # noqa: ANN001
    assert d.mpc.horizon in (3, 4) and isinstance(d.mpc.horizon, int)
    assert -2.0 <= d.terminal.k1 <= -0.5 and d.mpc.dt == PRESET.mpc.dt


# --------------------------------------------------------------------------- the package split

def test_runtime_checks_import_and_run_without_hypothesis() -> None:
    """With hypothesis blocked, rnmpc_verify.testing imports, its checks run, and a strategy
    name raises an ImportError that names hypothesis."""
    import subprocess
    import sys
    import textwrap

    code = textwrap.dedent("""
        import sys
        class Block:
            def find_spec(self, name, path=None, target=None):
                if name == "hypothesis" or name.startswith("hypothesis."):
                    raise ImportError("hypothesis blocked for this test")
        sys.meta_path.insert(0, Block())
        from rnmpc_verify import load_preset
        from rnmpc_verify import testing as rt
        d = load_preset()
        chk = rt.prediction_error_check(d, [100.0, 1300.0, 0.0], [[20.0, 0.0]] * 5, [2.0] * 5)
        assert chk.euler.holds
        t = rt.terminal_invariance(d, [[1600.0, 1300.0, 0.0]], [[1600.0, 1300.0, 0.0]])
        assert t.checked == (0,) and t.holds
        try:
            rt.designs
        except ImportError as exc:
            assert "hypothesis" in str(exc)
        else:
            raise SystemExit("designs resolved without hypothesis")
        assert "hypothesis" not in sys.modules
        print("ok")
    """)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0 and out.stdout.strip() == "ok", out.stderr[-2000:]


_SLOPE = math.degrees(max(abs(p) for p in PRESET.mission.reference_pitches()))


@settings(max_examples=3, deadline=None)
@given(rt.designs(vary=(), ranges={"limits.pitch_max_deg": (0.0, _SLOPE + 1e-5)}))
def test_design_bounds_come_from_the_design_validation(d) -> None:  # noqa: ANN001
    """The lower end of pitch_max_deg is the design's own rule (the steepest leg, atan(50/200)
    ~ 14.04 deg), found by asking the validator: a range reaching only 1e-5 deg above it still
    has valid draws (a copied rule with a margin would leave none), every draw is at or above
    it, and a value just below it is rejected by Design.replace."""
    from rnmpc_verify import DesignError

    assert _SLOPE == pytest.approx(math.degrees(math.atan(50 / 200)))
    assert _SLOPE - 1e-12 <= math.degrees(d.limits.pitch_max) <= _SLOPE + 1e-5
    with pytest.raises(DesignError):
        PRESET.replace("limits.pitch_max_deg", _SLOPE - 1e-6)


def test_geometric_clearance_matches_the_world() -> None:
    """Known answer: the independent distance from the stored geometry equals World.clearance."""
    from rnmpc_verify.sim import make_world

    w = make_world(PRESET)
    rng = np.random.default_rng(0)
    for x, z in zip(rng.uniform(0, 5000, 40), rng.uniform(1000, 1500, 40)):
        s = np.array([x, z, 0.0])
        assert rt.geometric_clearance(w, s, 8.76) == pytest.approx(w.clearance(s, 8.76), abs=1e-9)
    s = np.array([3300.0, 1295.0, 0.0])  # in the wreck: negative
    assert rt.geometric_clearance(w, s, 0.0) == pytest.approx(w.clearance(s, 0.0), abs=1e-9)


def test_terminal_invariance_known_answers() -> None:
    """At x = x_l the successor is x_l (in X_terminal); a state outside Phi is not checked."""
    tgt = np.array([1600.0, 1300.0, 0.0])
    t = rt.terminal_invariance(PRESET, [tgt, tgt + [0.0, 5.0, 0.0]], [tgt, tgt])
    assert t.checked == (0,) and t.residual[0] == 0.0 and t.holds  # the rows of (22) are tight at e = 0
