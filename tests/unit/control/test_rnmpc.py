"""RNMPC (Eq. 9): constraints honoured on every plan, fallbacks, warm start, readings, codegen.

Most tests use CasADi's own evaluation (``compiler=None``) so nothing compiles; one test compiles
the solver (into a temporary cache) and compares it with the uncompiled one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest

from rnmpc_verify.control.base import Circle, ControlOutput, Observation
from rnmpc_verify.control.codegen import compile_function
from rnmpc_verify.control.rnmpc import RNMPC, check_plan
from rnmpc_verify.control.safe import safe_command
from rnmpc_verify.control.solvers import Solve, SolverSet
from rnmpc_verify.design import load_preset
from rnmpc_verify.errors import DesignError
from rnmpc_verify.model import continuous_numpy, nominal_numpy
from rnmpc_verify.theory.eq23 import terminal_parameters
from rnmpc_verify.theory.lemma1 import tightening_radii

TOL = 1e-6


@pytest.fixture(scope="module")
def design():
    return load_preset()


@pytest.fixture(scope="module")
def radii(design):
    return tightening_radii(design, "structural")


class FailingSolvers(SolverSet):
    """A solver set whose solves of the armed chain stages fail: failures are injected here,
    the production controller has no test hook. ``arm("all")``, ``arm("sqp_qrqp", "cold")``,
    ``arm("soft")`` (both soft tries); ``arm()`` disarms."""

    def __init__(self, compiler=None):
        super().__init__(compiler)
        self.armed: frozenset[str] = frozenset()
        self.seen: list[tuple[str, np.ndarray]] = []   # (stage, initial guess) of every solve

    def arm(self, *stages: str) -> None:
        self.armed = frozenset(stages)

    def solve(self, stage, kind, problem, key, w0, *rest):
        self.seen.append((stage, np.array(w0, copy=True)))
        if "all" in self.armed or stage in self.armed or stage.split(":")[0] in self.armed:
            return Solve(None, None, None, "injected failure", 0.0)
        return super().solve(stage, kind, problem, key, w0, *rest)


def _ctrl(design, **kw) -> RNMPC:
    kw.setdefault("solver", "sqp_qrqp")
    kw.setdefault("compiler", None)
    return RNMPC(design, **kw)


# a circle whose top is 10 m below the cruise depth: the vehicle must climb to keep
# R + r_o + d_min + tightening = 8.76 + 30 + 7 + (2..10) from its centre
HILL = Circle(300.0, 1340.0, 30.0)
TARGET = (1600.0, 1300.0, 0.0)


def _run(ctrl, circles, steps, x0=(0.0, 1300.0, 0.0), heave=1.0, target=TARGET):
    """A short closed loop on the model's kinematics with constant heave; returns (obs, out) pairs."""
    x = np.array(x0, dtype=float)
    dt = ctrl.design.mpc.dt
    log = []
    for k in range(steps):
        obs = Observation(k * dt, x.copy(), 0, target, tuple(circles))
        out = ctrl(obs)
        log.append((obs, out))
        for _ in range(10):
            x = x + dt / 10 * continuous_numpy(x, out.u, heave)
    return log


def _independent_violation(design, radii, obs: Observation, out: ControlOutput) -> float:
    """Largest violation of input bounds, tightened pitch and obstacle constraints and dynamics."""
    lim, mpc = design.limits, design.mpc
    v = [lim.surge_min - out.u[0], out.u[0] - lim.surge_max, abs(out.u[1]) - lim.pitch_rate_max,
         float(np.max(np.abs(out.plan[0] - obs.state)))]
    for i in range(mpc.horizon):
        v.append(float(np.max(np.abs(out.plan[i + 1]
                                     - nominal_numpy(out.plan[i], out.plan_inputs[i], mpc.dt)))))
        v.append(abs(out.plan[i + 1, 2]) - (lim.pitch_max - radii.pitch[i + 1]))
        v += [lim.surge_min - out.plan_inputs[i, 0], out.plan_inputs[i, 0] - lim.surge_max,
              abs(out.plan_inputs[i, 1]) - lim.pitch_rate_max]
        for c in obs.circles:
            need = c.radius + design.vehicle.collision_radius + mpc.safe_distance + radii.position[i + 1]
            v.append(need - math.hypot(out.plan[i + 1, 0] - c.x, out.plan[i + 1, 1] - c.z))
    return max(v)


def _obstacle_margin(design, radii, obs, out) -> float:
    m = math.inf
    for i in range(1, design.mpc.horizon + 1):
        for c in obs.circles:
            need = c.radius + design.vehicle.collision_radius + design.mpc.safe_distance + radii.position[i]
            m = min(m, math.hypot(out.plan[i, 0] - c.x, out.plan[i, 1] - c.z) - need)
    return m


def test_uses_the_theory_radii(design, radii):
    c = _ctrl(design)
    assert tuple(c.position_radii) == tuple(radii.position)
    assert tuple(c.pitch_radii) == tuple(radii.pitch)
    assert c.infeasible_reason is None


def test_every_plan_honours_bounds_and_tightened_obstacles(design, radii):
    log = _run(_ctrl(design), [HILL], 30)
    statuses = [out.status for _, out in log]
    assert statuses.count("ok") == len(log), statuses
    worst = max(_independent_violation(design, radii, o, out) for o, out in log)
    assert worst <= TOL
    # the obstacle constraint was active (otherwise this test would prove nothing)
    assert min(_obstacle_margin(design, radii, o, out) for o, out in log) < 0.5
    # and the vehicle climbed: some plan pitched up
    assert max(out.plan[:, 2].max() for _, out in log) > 0.05
    # the applied input is the plan's first input
    for _, out in log:
        np.testing.assert_array_equal(out.u, out.plan_inputs[0])
        assert out.plan.shape == (design.mpc.horizon + 1, 3)
        assert out.plan_inputs.shape == (design.mpc.horizon, 2)


def test_check_plan_reports_each_violation(design, radii):
    N = design.mpc.horizon
    x0 = np.array([0.0, 1300.0, 0.0])
    u = np.tile([20.0, 0.0], (N, 1))
    plan = np.vstack([x0] + [x0 + [20.0 * (i + 1), 0.0, 0.0] for i in range(N)])
    ok = check_plan(design, plan, u, x0, [], radii.position, radii.pitch)
    assert ok.ok and ok.dynamics <= 1e-12
    fast = u.copy()
    fast[:, 0] = 25.0
    bad = check_plan(design, plan, fast, x0, [], radii.position, radii.pitch)
    assert not bad.ok and bad.surge == pytest.approx(5.0) and bad.dynamics == pytest.approx(5.0)
    wall = Circle(60.0, 1300.0, 1.0)
    hit = check_plan(design, plan, u, x0, [wall], radii.position, radii.pitch)
    need = 1.0 + design.vehicle.collision_radius + design.mpc.safe_distance + radii.position[3]
    assert hit.worst()[0] == "obstacle" and hit.obstacle == pytest.approx(need)


def test_forced_failure_is_an_event_with_fallbacks_and_the_run_continues(design):
    fs = FailingSolvers()
    c = _ctrl(design, solvers=fs)
    log = _run(c, [HILL], 3)
    prev = log[-1][1]
    x = log[-1][0].state.copy()
    x = nominal_numpy(x, prev.u, design.mpc.dt)
    fs.arm("all")
    out = c(Observation(3.0, x, 0, TARGET, (HILL,)))
    assert out.status == "shifted_plan"
    assert any(e.startswith("solve_failed:sqp_qrqp") for e in out.events)
    assert any(e.startswith("solve_failed:ipopt_cold") for e in out.events)
    assert "fallback:shifted_plan" in out.events
    np.testing.assert_allclose(out.u, prev.plan_inputs[1])
    # the shifted plan runs out after N - 1 steps; then the safe command
    statuses = []
    for k in range(design.mpc.horizon):
        x = nominal_numpy(x, out.u, design.mpc.dt)
        out = c(Observation(4.0 + k, x, 0, TARGET, (HILL,)))
        statuses.append(out.status)
    assert statuses[-1] == "safe_stop" and "fallback:safe_stop" in out.events
    lim = design.limits
    # the safe command: pitch up, the slowest surge that climbs against the worst heave
    np.testing.assert_array_equal(out.u, safe_command(design, float(x[2])))
    assert 0 < out.u[1] <= lim.pitch_rate_max
    # no more injected failures: the controller solves again
    fs.arm()
    x = nominal_numpy(x, out.u, design.mpc.dt)
    assert c(Observation(10.0, x, 0, TARGET, (HILL,))).status == "ok"


def test_forced_primary_failure_falls_back_along_the_chain(design, radii):
    obs = Observation(0.0, np.array([200.0, 1300.0, 0.0]), 0, TARGET, (HILL,))
    for forced, used in ((("sqp_qrqp",), "cold"), (("sqp_qrqp", "cold"), "ipopt_warm"),
                         (("sqp_qrqp", "cold", "ipopt_warm"), "ipopt_cold")):
        fs = FailingSolvers()
        fs.arm(*forced)
        c = _ctrl(design, solvers=fs)
        out = c(obs)
        assert out.status == "ok" and f"fallback:{used}" in out.events, (forced, out.events)
        assert _independent_violation(design, radii, obs, out) <= TOL


def test_safe_stop_when_nothing_is_feasible(design):
    # the vehicle already sits inside the tightened clearance of a circle right below it
    c = _ctrl(design)
    obs = Observation(0.0, np.array([300.0, 1300.0, 0.0]), 0, TARGET, (Circle(300.0, 1330.0, 20.0),))
    # step 1 keeps theta = 0: sqrt(u^2 + 30^2) >= 20 + 8.76 + 7 + 2 needs u >= 22.9 > u_bar
    out = c(obs)
    assert out.status == "safe_stop"
    # ... which the step-1 certificate proves, so no solver is called
    assert any(e.startswith("infeasible_step1:") for e in out.events) and out.solves == 0
    np.testing.assert_array_equal(out.u, safe_command(design, 0.0))
    for i in range(design.mpc.horizon):  # the rolled-out safe plan applies the rule at every step
        np.testing.assert_array_equal(out.plan_inputs[i], safe_command(design, float(out.plan[i, 2])))


def _input_bound_violation(design, inputs) -> float:
    lim = design.limits
    u = np.asarray(inputs, float).reshape(-1, 2)
    return float(max(np.max(lim.surge_min - u[:, 0]), np.max(u[:, 0] - lim.surge_max),
                     np.max(np.abs(u[:, 1]) - lim.pitch_rate_max)))


def test_soft_fallback_on_an_infeasible_problem_is_labelled_and_keeps_the_input_bounds(design, radii):
    c = _ctrl(design, soft_fallback=True)
    obs = Observation(0.0, np.array([300.0, 1300.0, 0.0]), 0, TARGET, (Circle(300.0, 1330.0, 20.0),))
    out = c(obs)
    assert out.status == "soft"  # never an "ok"
    assert "fallback:soft" in out.events
    label = [e for e in out.events if e.startswith("soft: least-violation answer")]
    assert len(label) == 1 and "violates obstacle" in label[0] and "slacks max obstacle" in label[0]
    rep = c.last_soft
    assert rep is not None and rep.ok
    # input bounds exactly, on the applied input and the whole plan
    assert _input_bound_violation(design, out.u) <= 0.0
    assert _input_bound_violation(design, out.plan_inputs) <= 0.0
    # the reported violation is the plan's own (independent re-check), and it is covered by a slack
    indep = _independent_violation(design, radii, obs, out)
    assert rep.obstacle > 0.1 and rep.obstacle == pytest.approx(indep, abs=1e-5)
    assert rep.slack_obstacle >= rep.obstacle - 1e-6
    assert f"{rep.obstacle:.3g} m" in label[0]
    # hard parts: x_0 and the dynamics hold
    assert rep.initial <= 1e-9 and rep.dynamics <= 1e-6
    # least violation: no worse than the safe command's rolled-out plan
    safe = _ctrl(design)(obs)
    assert safe.status == "safe_stop"
    assert rep.obstacle < _independent_violation(design, radii, obs, safe)


def test_soft_fallback_is_the_hard_answer_when_one_exists(design, radii):
    """Exact penalty: with the hard problem feasible the soft answer has no slack and the plan
    of the hard solve."""
    obs = Observation(0.0, np.array([200.0, 1300.0, 0.0]), 0, TARGET, (HILL,))
    hard = _ctrl(design)(obs)
    fs = FailingSolvers()
    fs.arm("sqp_qrqp", "cold", "ipopt_warm", "ipopt_cold")
    c = _ctrl(design, soft_fallback=True, solvers=fs)
    out = c(obs)
    assert out.status == "soft" and "fallback:soft" in out.events
    assert c.last_soft.slack_sum <= 1e-5 and c.last_soft.obstacle <= 1e-6
    assert _independent_violation(design, radii, obs, out) <= 1e-6
    np.testing.assert_allclose(out.plan, hard.plan, atol=1e-2)


def test_a_failing_soft_fallback_goes_on_down_the_chain(design):
    fs = FailingSolvers()
    fs.arm("all")
    c = _ctrl(design, soft_fallback=True, solvers=fs)
    obs = Observation(0.0, np.array([300.0, 1300.0, 0.0]), 0, TARGET, (Circle(300.0, 1330.0, 20.0),))
    out = c(obs)
    assert out.status == "safe_stop" and out.stage == "safe_stop"
    assert "soft_failed:warm: injected failure" in out.events
    assert "soft_failed:cold: injected failure" in out.events
    with pytest.raises(DesignError, match="soft_weight"):
        RNMPC(design, soft_weight=float("nan"))


def test_warm_start_is_the_shifted_plan(design):
    fs = FailingSolvers()
    c = _ctrl(design, solvers=fs)
    seen = fs.seen
    log = _run(c, [HILL], 2)
    first, second = log[0][1], log[1][1]
    tr = c._trs[c._bucket]
    _, guess_u = tr.unpack(seen[-1][1])
    np.testing.assert_allclose(guess_u[:-1], first.plan_inputs[1:])
    np.testing.assert_allclose(guess_u[-1], first.plan_inputs[-1])
    guess_x, _ = tr.unpack(seen[-1][1])
    np.testing.assert_allclose(guess_x[0], log[1][0].state)
    # a cold controller on the same observation reaches the same answer
    cold = _ctrl(design)
    again = cold(log[1][0])
    np.testing.assert_allclose(again.u, second.u, atol=1e-5)
    c.reset()
    _, guess_u = tr.unpack(c.warm_guess(tr, log[1][0].state))
    np.testing.assert_allclose(guess_u, np.tile([design.limits.surge_max, 0.0], (design.mpc.horizon, 1)))


def test_literal_reading_is_reported_infeasible(design):
    lit = tightening_radii(design, "literal")
    assert lit.pitch[1] > design.limits.pitch_max  # 2 rad against pi/4: X_1 is empty
    c = _ctrl(design, reading="literal")
    out = c(Observation(0.0, np.array([0.0, 1300.0, 0.0]), 0, TARGET, ()))
    assert out.status == "infeasible"
    assert any("X_1 is empty" in e for e in out.events)
    assert out.u[0] == design.limits.surge_min and out.u[1] > 0


def test_unreachable_circles_change_nothing_and_slots_overflow_is_reported(design, radii):
    far = Circle(1200.0, 1300.0, 50.0)  # 1100 m away: beyond 5 steps of 20 m
    x0 = np.array([200.0, 1300.0, 0.0])
    a = _ctrl(design)(Observation(0.0, x0, 0, TARGET, (HILL,)))
    b = _ctrl(design)(Observation(0.0, x0, 0, TARGET, (HILL, far)))
    np.testing.assert_allclose(a.plan, b.plan, atol=1e-9)
    # three reachable circles, two slots: the third constrains only the check
    circles = (HILL, Circle(330.0, 1345.0, 25.0), Circle(270.0, 1350.0, 30.0))
    c = _ctrl(design, max_circles=2)
    obs = Observation(0.0, x0, 0, TARGET, circles)
    out = c(obs)
    assert any(e.startswith("circle_slots_full") for e in out.events)
    if out.status == "ok":
        assert _independent_violation(design, radii, obs, out) <= TOL


@dataclass(frozen=True)
class _Terminal:  # terminal ingredients for the switch test (the preset's are not admissible)
    epsilon: float
    epsilon_f: float
    admissible: bool
    reason: str


def test_terminal_constraint_switch(design):
    real = terminal_parameters(design, "structural")
    auto = _ctrl(design)
    out = auto(Observation(0.0, np.array([0.0, 1300.0, 0.0]), 0, TARGET, ()))
    assert out.status == "ok"
    assert any(e.startswith("terminal_constraint:off") for e in out.events) != real.admissible
    eps = 30.0
    lam_p, c_low = 0.5, 0.06
    term = _Terminal(eps, (lam_p - c_low) * eps**2, True, "test ingredients")
    on = _ctrl(design, terminal=term)
    far = on(Observation(0.0, np.array([0.0, 1300.0, 0.0]), 0, TARGET, ()))
    assert any(e.startswith("terminal_constraint:off") for e in far.events)  # 1600 m: out of reach
    x0 = np.array([TARGET[0] - 60.0, 1300.0, 0.0])
    near = on(Observation(1.0, x0, 0, TARGET, ()))
    assert near.status == "ok" and any(e.startswith("terminal_constraint:on") for e in near.events)
    e = near.plan[-1] - np.array(TARGET)
    P = np.array(design.mpc.P)
    assert e[0] <= TOL and abs(2 * e[1]) <= -e[0] + TOL          # (22): behind, inside the cone
    assert -near.plan[-1, 2] * e[1] <= TOL                        # (22): -theta (z - z_l) <= 0
    assert abs(near.plan[-1, 2]) <= design.terminal.pitch_max + TOL
    assert e @ P @ e <= term.epsilon_f + TOL                      # (23): V <= eps_f
    off = _ctrl(design, terminal=term, terminal_constraint="off")
    free = off(Observation(1.0, x0, 0, TARGET, ()))
    e_free = free.plan[-1] - np.array(TARGET)
    assert e_free[0] > 0  # unconstrained, the plan runs past the waypoint: the switch matters


def test_bad_options_are_design_errors(design):
    with pytest.raises(DesignError, match="solver"):
        RNMPC(design, solver="snopt")
    with pytest.raises(DesignError, match="terminal_constraint"):
        RNMPC(design, terminal_constraint="sometimes")
    with pytest.raises(DesignError, match="reading"):
        RNMPC(design, reading="loose")


def test_compiled_solver_matches_and_is_cached(design, tmp_path, monkeypatch):
    import casadi as ca

    monkeypatch.setenv("RNMPC_VERIFY_CACHE", str(tmp_path))
    x = ca.SX.sym("x", 2)
    f = ca.Function("sq", [x], [ca.sin(x) * x[0]])
    first = compile_function(f, "sq_test")
    assert first.compiled and not first.cached and first.library.startswith(str(tmp_path))
    again = compile_function(f, "sq_test")
    assert again.cached and again.library == first.library
    np.testing.assert_allclose(np.array(again.function([0.3, -1.2])), np.array(f([0.3, -1.2])))
    none = compile_function(f, "sq_test", compiler=None)
    assert not none.compiled and "no C compiler" in none.note
    # the whole SQP solver, compiled, gives the uncompiled solver's answer
    obs = Observation(0.0, np.array([200.0, 1300.0, 0.0]), 0, TARGET, (HILL,))
    vm = _ctrl(design)(obs)
    cg_ctrl = RNMPC(design, solver="sqp_qrqp_codegen")
    cg = cg_ctrl(obs)
    assert cg.status == "ok"
    fn = cg_ctrl.solvers.function("sqp_qrqp_codegen", cg_ctrl._transcription(2), cg_ctrl.config_key(2))
    assert fn.function.class_name() == "External"
    np.testing.assert_allclose(cg.plan, vm.plan, atol=1e-6)


def test_no_compiler_falls_back_and_says_so(design):
    c = RNMPC(design, solver="sqp_qrqp_codegen", compiler=None)
    out = c(Observation(0.0, np.array([0.0, 1300.0, 0.0]), 0, TARGET, ()))
    assert out.status == "ok"
    assert any(e.startswith("codegen_unavailable") and "no C compiler" in e for e in out.events)


# --------------------------------------------------------------------------- property

from hypothesis import given, strategies as st  # noqa: E402


@st.composite
def _situations(draw):
    """A state, a target ahead and up to 4 circles around the vehicle, built to be valid."""
    x = draw(st.floats(0.0, 3000.0))
    z = draw(st.floats(1100.0, 1500.0))
    th = draw(st.floats(-0.7, 0.7))
    tx = x + draw(st.floats(20.0, 1600.0))
    tz = z + draw(st.floats(-200.0, 200.0))
    circles = []
    for _ in range(draw(st.integers(0, 4))):
        ang = draw(st.floats(-math.pi, math.pi))
        r = draw(st.floats(2.0, 200.0))
        gap = draw(st.floats(-10.0, 150.0))  # surface distance from the vehicle's centre
        circles.append(Circle(x + (r + gap) * math.cos(ang), z + (r + gap) * math.sin(ang), r))
    return np.array([x, z, th]), (tx, tz, -math.atan((tz - z) / (tx - x))), tuple(circles)


@pytest.fixture(scope="module")
def shared_ctrl(design):
    return _ctrl(design)


@given(_situations())
def test_property_every_output_is_safe_or_a_declared_fallback(shared_ctrl, design, radii, case):
    """Property: for any state, target and circles, a call never raises; an "ok" output's input
    and plan satisfy every constraint (independent re-check); any other output is a declared
    fallback with an event and an input inside the bounds."""
    state, target, circles = case
    shared_ctrl.reset()
    obs = Observation(0.0, state, 0, target, circles)
    out = shared_ctrl(obs)
    lim = design.limits
    assert lim.surge_min <= out.u[0] <= lim.surge_max
    assert abs(out.u[1]) <= lim.pitch_rate_max
    if out.status == "ok":
        assert _independent_violation(design, radii, obs, out) <= TOL
    else:
        assert out.status in ("shifted_plan", "safe_stop") and out.events


def test_invalid_observations_give_the_safe_command(design):
    c = _ctrl(design)
    out = c(Observation(0.0, np.array([np.nan, 1300.0, 0.0]), 0, TARGET, ()))
    assert out.status == "safe_stop" and out.events[0].startswith("invalid_observation")
    assert out.u[0] == design.limits.surge_min
    bad = Circle(float("nan"), 1300.0, 5.0)
    out = c(Observation(0.0, np.array([0.0, 1300.0, 0.0]), 0, TARGET, (bad, HILL)))
    assert out.status == "ok" and any(e.startswith("invalid_circles") for e in out.events)
