"""The path-following RNMPC (issue 11, Part 4): its OCP rows, its leg switch, its safety contract.

Each "ok" answer is re-checked here independently of the controller's own check (numpy, the
leg frame of ``pathfollow.dynamics`` through sympy), so a wrong row in the transcription fails
a test. Solvers run in CasADi's virtual machine (``compiler=None``): no compile in the default run.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import sympy as sp

from rnmpc_verify.control.base import Circle, Observation
from rnmpc_verify.control.pathfollow import Legs, PathFollowingRNMPC, follow_leg, legs_followed, path_setup
from rnmpc_verify.control.rnmpc import RNMPC
from rnmpc_verify.control.solvers import Solve, SolverSet
from rnmpc_verify.design import Design, load_preset
from rnmpc_verify.errors import DesignError
from rnmpc_verify.model import nominal_numpy
from rnmpc_verify.pathfollow import dynamics
from rnmpc_verify.pathfollow.synthesis import synthesize
from rnmpc_verify.sim import make_controller

TOL = 1e-6


def candidate(corridor: float = 30.0, cruise: float = 16.0) -> Design:
    """A repaired candidate the way ``pathfollow/repair.py`` builds one: path following, the
    corridor and cruise speed its screen accepts first on the preset (30 m, 16 m/s when this was
    written), the synthesized gain, terminal set and cost written into the file."""
    d = (
        load_preset()
        .replace("formulation.kind", "path_following")
        .replace("formulation.corridor", corridor)
        .replace("formulation.cruise_speed", cruise)
    )
    ti = synthesize(d)
    num = lambda v: float(f"{v:.12g}")  # noqa: E731 - the decimals repair writes
    return (
        d.replace("formulation.gain", [num(g) for g in ti.gain])
        .replace("formulation.terminal_set", [[num(v) for v in r] for r in ti.terminal_set])
        .replace("formulation.terminal_cost", [[num(v) for v in r] for r in ti.terminal_cost])
    )


def repaired() -> Design:
    """The preset's repaired design as ``rnmpc-verify repair`` wrote it
    (``presets/tase2024_repaired.toml``), else the candidate built the same way."""
    from importlib import resources

    from rnmpc_verify.design import load_design

    f = resources.files("rnmpc_verify.presets").joinpath("tase2024_repaired.toml")
    return load_design(str(f)) if f.is_file() else candidate()


@pytest.fixture(scope="module")
def design() -> Design:
    return repaired()


class FailingSolvers(SolverSet):
    """Every solve fails (injected here; the controller has no test hook)."""

    def solve(self, stage, kind, problem, key, w0, *rest):  # noqa: ANN001, ANN201
        return Solve(None, None, None, "injected failure", 0.0)


def _ctrl(design: Design, **kw) -> PathFollowingRNMPC:  # noqa: ANN003
    kw.setdefault("solver", "sqp_qrqp")
    kw.setdefault("compiler", None)
    return PathFollowingRNMPC(design, **kw)


def _obs(x, wp: int = 0, circles=()) -> Observation:  # noqa: ANN001
    return Observation(
        t=0.0, state=np.asarray(x, float), waypoint_index=wp, target=(0, 0, 0), circles=circles
    )


def independent_violation(design: Design, ctrl: PathFollowingRNMPC, x0, plan, inputs, circles=(), leg=None) -> float:  # noqa: ANN001, E501
    """Worst violation of every row of the OCP, recomputed from the design in numpy (the leg
    frame from ``pathfollow.dynamics.frame`` via sympy, not the controller's formulas), on
    ``leg`` (default: the controller's current one)."""
    lim, fm, N = design.limits, design.formulation, design.mpc.horizon
    leg = ctrl.leg if leg is None else leg
    th = float(design.mission.reference_pitches()[leg])
    t_sym, n_sym = dynamics.frame(sp.Float(th))
    n_vec = np.array([float(v) for v in n_sym])
    p_l = np.array(design.mission.waypoints[leg], float)
    r = [i * lim.heave_max * design.mpc.dt for i in range(N + 1)]
    pt = np.array(fm.terminal_set)
    worst = [float(np.max(np.abs(plan[0] - x0)))]
    worst.append(float(np.max(np.abs(plan[1:] - nominal_numpy(plan[:-1], inputs, design.mpc.dt)))))
    worst.append(float(np.max(np.maximum(lim.surge_min - inputs[:, 0], inputs[:, 0] - lim.surge_max))))
    worst.append(float(np.max(np.abs(inputs[:, 1]) - lim.pitch_rate_max)))
    worst.append(float(np.max(np.abs(plan[1:, 2]) - lim.pitch_max)))
    e = (plan[:, :2] - p_l) @ n_vec
    worst += [abs(e[i]) - (fm.corridor - r[i]) for i in range(1, N)]
    xi = np.array([e[N], plan[N, 2] - th])
    gamma = lim.heave_max * design.mpc.dt
    worst += [float((xi + [s * gamma, 0]) @ pt @ (xi + [s * gamma, 0])) - 1.0 for s in (1, -1)]
    rr = design.vehicle.collision_radius + design.mpc.safe_distance
    for c in circles:
        for i in range(1, N + 1):
            worst.append(c.radius + rr + r[i] - math.hypot(plan[i, 0] - c.x, plan[i, 1] - c.z))
    return max(0.0, max(worst))


def test_make_controller_picks_the_formulation(design) -> None:
    """The name stays "rnmpc"; the formulation decides which OCP."""
    assert isinstance(make_controller(design, "rnmpc", compiler=None), PathFollowingRNMPC)
    assert isinstance(make_controller(load_preset(), "rnmpc", compiler=None), RNMPC)
    with pytest.raises(DesignError):
        PathFollowingRNMPC(load_preset())


def test_ok_answers_meet_every_row_rechecked_independently(design) -> None:
    """An "ok" answer meets corridor, terminal (T ~ D), U, theta_bar, obstacle rows, by a re-check
    that shares no formula with the controller; off the leg and near an obstacle too."""
    hill = Circle(220.0, 1345.0, 10.0)
    for x0, circles in (
        ((0.0, 1300.0, 0.0), ()),
        ((100.0, 1310.0, 0.05), ()),
        ((100.0, 1290.0, -0.05), (hill,)),
    ):
        ctrl = _ctrl(design)
        out = ctrl(_obs(x0, circles=circles))
        assert out.status == "ok", out.events
        v = independent_violation(design, ctrl, np.array(x0), out.plan, out.plan_inputs, circles)
        assert v <= TOL, (x0, v)
        assert np.allclose(out.u, out.plan_inputs[0])


def test_casadi_cross_track_matches_the_sympy_frame(design) -> None:
    """The OCP's corridor rows are e_i = n . (p_i - p_l) of ``pathfollow.dynamics`` on every leg."""
    ctrl = _ctrl(design)
    tr = ctrl._transcription(2)
    legs = Legs.of(design)
    rng = np.random.default_rng(0)
    for leg in range(len(legs.pitches)):
        p = np.zeros(3 + 3 * 2)
        p[0:2], p[2] = legs.ends[leg], legs.pitches[leg]
        p[3:] = (1e5, 0.0, 0.0, 1e5, 0.0, 0.0)
        w = rng.normal(size=tr.nx) * 50 + 1000
        (g,), _ = ctrl.gfun(2)(w, p)
        t_sym, n_sym = dynamics.frame(sp.Float(float(legs.pitches[leg])))
        n_vec = np.array([float(v) for v in n_sym])
        plan, _ = tr.unpack(w)
        want = (plan[1 : tr.N, :2] - legs.ends[leg]) @ n_vec
        np.testing.assert_allclose(g[tr.ig_corr], want, rtol=1e-12, atol=1e-9)


def test_check_rejects_a_plan_outside_the_corridor_or_the_terminal_set(design) -> None:
    """Property: the controller's own check catches a corridor or terminal violation."""
    ctrl = _ctrl(design)
    x0 = np.array([0.0, 1300.0, 0.0])
    out = ctrl(_obs(x0))
    tr = ctrl._transcription(2)
    p = np.zeros(9)
    p[0:2], p[2] = ctrl.legs.ends[0], ctrl.legs.pitches[0]
    p[3:] = (1e5, 0.0, 0.0, 1e5, 0.0, 0.0)
    lbx, ubx = tr.lbx.copy(), tr.ubx.copy()
    lbx[tr.ix[0]] = ubx[tr.ix[0]] = x0
    good = tr.pack(out.plan, out.plan_inputs)
    assert tr.check(ctrl.gfun(2), good, p, lbx, ubx, tr.lbg, tr.ubg, x0, True, 1e-6).ok
    # the same inputs from a start 40 m below the leg: the corridor (30 m) breaks
    low = out.plan.copy()
    low[:, 1] += 40.0
    lbx[tr.ix[0]] = ubx[tr.ix[0]] = low[0]
    chk = tr.check(
        ctrl.gfun(2), tr.pack(low, out.plan_inputs), p, lbx, ubx, tr.lbg, tr.ubg, low[0], True, 1e-6
    )
    assert not chk.ok and chk.worst()[0] in ("corridor", "terminal") and chk.corridor > 0


def test_failing_solvers_never_give_ok(design) -> None:
    """The paper controller's contract: no checked answer, no "ok"; the input is a fallback's."""
    ctrl = _ctrl(design, solvers=FailingSolvers(None))
    outs = [ctrl(_obs((10.0 * k, 1300.0, 0.0))) for k in range(3)]
    assert [o.status for o in outs] == ["safe_stop"] * 3
    assert all("rejoin: corridor and terminal rows relaxed" in o.events for o in outs)
    assert all(o.solves == 8 for o in outs)  # 4 chain stages, corridor OCP then the rejoin


def test_an_empty_corridor_is_infeasible_every_call() -> None:
    """A corridor the tightening empties: status "infeasible" and the safe plan, the reason named."""
    d = load_preset().replace("formulation.kind", "path_following").replace("formulation.corridor", 5.0)
    ctrl = _ctrl(d)
    assert ctrl.infeasible_reason is not None
    out = ctrl(_obs((0.0, 1300.0, 0.0)))
    assert out.status == "infeasible" and out.solves == 0
    assert any(e.startswith("infeasible:") for e in out.events)


def _level(design: Design, x, leg: int) -> tuple[float, float]:  # noqa: ANN001
    """(s, xi^T P_T xi) of x for leg ``leg``, in numpy (the file's P_T), independent of the rule."""
    legs = Legs.of(design)
    e, s, psi = legs.errors(np.asarray(x, float), leg)
    xi = np.array([e, psi])
    return s, float(xi @ np.array(design.formulation.terminal_set) @ xi)


def _window_state(design: Design, level: float, ds: float = 1.0) -> np.ndarray:
    """A state of leg 0 (level) at s = s_sw + ds, psi = 0, with xi^T P_T xi = level (e < 0)."""
    legs = Legs.of(design)
    end, sw = legs.ends[0], path_setup(design).switch_points[0]
    e = -math.sqrt(level / design.formulation.terminal_set[0][0])
    return np.array([end[0] + sw + ds, end[1] + e, 0.0])


def test_leg_switch_rule(design) -> None:
    """The rule of pathfollow.switchrule: in the window [s_sw, s_sw + W] switch from a state
    proved in T_l, try the next leg from one outside it, stay before the window, and switch (as
    unproved) past it; never behind the loop's waypoint index."""
    legs, rule = Legs.of(design), path_setup(design).rule
    sw = path_setup(design).switch_points
    assert all(s is not None and s < 0 for s in sw)
    w = (design.limits.surge_max + design.limits.heave_max) * design.mpc.dt
    cases = {
        "terminal_set": _window_state(design, 0.5),
        "try": _window_state(design, 1.5),
        "stay": _window_state(design, 0.5, ds=-1.0),
        "window_passed": _window_state(design, 0.5, ds=w + 1.0),
    }
    for want, x in cases.items():
        s, level = _level(design, x, 0)
        route, m = rule.route(0, x, s)
        assert route == want, (want, route, m)
        assert m is not None and m.in_terminal_set == (level <= 1) and abs(m.level - level) < 1e-9
    assert follow_leg(legs, 0, 2) == 2  # the loop moved on: follow it
    assert follow_leg(legs, 3, 3) == 3
    assert follow_leg(legs, len(legs.pitches) + 2, 0) == len(legs.pitches) - 1  # no leg past the last
    ctrl = _ctrl(design)
    out = ctrl(_obs(cases["terminal_set"]))
    assert ctrl.leg == 1 and any(e.startswith("leg_switch: 0 -> 1") and "from T_l" in e for e in out.events)


class FailingOnLeg(SolverSet):
    """Every solve of the OCP of the leg with pitch ``theta`` fails (p[2] is the followed leg's
    pitch); the others are solved."""

    def __init__(self, theta: float) -> None:
        super().__init__(None)
        self.theta = theta

    def solve(self, stage, kind, problem, key, w0, p, *rest):  # noqa: ANN001, ANN201
        if float(p[2]) == self.theta:
            return Solve(None, None, None, "injected failure", 0.0)
        return super().solve(stage, kind, problem, key, w0, p, *rest)


def test_a_state_outside_T_in_the_window_switches_only_onto_a_checked_plan(design) -> None:
    """xi^T P_T xi = 1.5 in the switching window (the premise of the leg-switch claims broken, as
    the closed loop breaks it): the controller moves to leg 1 only with an ok answer of leg 1's OCP
    that meets every row (re-checked independently); where leg 1 has none, it stays on leg 0,
    whose OCP is still feasible there (status ok, every row of leg 0). The old rule switched at
    s >= s_sw whatever the state, onto the rejoin."""
    x = _window_state(design, 1.5)
    assert _level(design, x, 0)[1] > 1
    ctrl = _ctrl(design)
    out = ctrl(_obs(x))
    assert ctrl.leg == 1 and out.status == "ok"
    assert any("onto a checked plan of leg 1" in e for e in out.events)
    assert independent_violation(design, ctrl, x, out.plan, out.plan_inputs, leg=1) <= TOL

    theta1 = float(Legs.of(design).pitches[1])
    ctrl = _ctrl(design, solvers=FailingOnLeg(theta1))
    out = ctrl(_obs(x))
    assert ctrl.leg == 0 and out.status == "ok", out.events
    assert any(e.startswith("leg_switch_deferred: 0 -> 1") for e in out.events)
    assert independent_violation(design, ctrl, x, out.plan, out.plan_inputs, leg=0) <= TOL
    # past the window the rule switches anyway, and says it is outside the guarantee
    w = (design.limits.surge_max + design.limits.heave_max) * design.mpc.dt
    out = ctrl(_obs(_window_state(design, 1.5, ds=w + 1.0)))
    assert ctrl.leg == 1 and out.status != "ok"
    assert any(e.startswith("leg_switch_unproved: 0 -> 1") for e in out.events)


def test_closed_loop_outputs_are_checked_or_fallbacks(design) -> None:
    """Property: in closed loop on the preset world under held +w_bar (25 s: the first level leg,
    its switch and the ramp over the first seamount), every "ok" output meets every row and every
    "rejoin" output the obstacle, U and theta_bar rows, by the independent re-check on the leg the
    switching rule chose at that step (its events), against the circles the controller had."""
    from rnmpc_verify.sim import SimOptions, simulate
    from rnmpc_verify.sim.disturbance import make_disturbance

    ctrl = _ctrl(design)
    dist = make_disturbance(design, kind="constant", amplitude=design.limits.heave_max)
    tr = simulate(design, ctrl, disturbance=dist, options=SimOptions(t_max=26.0))
    followed = legs_followed(design, tr)
    assert followed[0] == 0 and len(set(followed)) >= 2  # a leg switch inside the run
    seen = set(tr.status)
    assert "ok" in seen and seen <= {"ok", "rejoin", "shifted_plan", "safe_stop"}
    for k, status in enumerate(tr.status):
        circles = tuple(Circle(x, z, r) for kk, x, z, r in tr.circles if int(kk) == k)
        plan, inputs = tr.plans[k][: design.mpc.horizon + 1], tr.plan_inputs[k][: design.mpc.horizon]
        if status == "ok":
            assert independent_violation(design, ctrl, tr.states_ctrl[k], plan, inputs, circles, followed[k]) <= TOL, k
        elif status == "rejoin":  # corridor and terminal free: check the rest with a huge corridor
            free = design.replace("formulation.corridor", 1e9)
            loose = free.replace("formulation.terminal_set", [[1e-12, 0.0], [0.0, 1e-12]])
            assert independent_violation(loose, ctrl, tr.states_ctrl[k], plan, inputs, circles, followed[k]) <= TOL, k
        assert np.allclose(tr.inputs[k], inputs[0]), k


def test_closed_loop_switches_from_outside_T_are_onto_checked_plans(design) -> None:
    """Property: under random piecewise-constant +-w_bar heave (profiles that met the window
    outside T_l when this was written), every leg switch is proved: from a state in T_l with s in
    [s_sw, s_sw + W] (numpy, independent of the rule), or onto an ok answer of the new leg that
    meets every row (re-checked independently); none is unproved. At least one switch starts
    outside T_l: the premise the old claim assumed is broken by the closed loop, and covered."""
    from rnmpc_verify.sim import SimOptions, simulate
    from rnmpc_verify.sim.disturbance import Disturbance

    w = (design.limits.surge_max + design.limits.heave_max) * design.mpc.dt
    sw = path_setup(design).switch_points
    ctrl = _ctrl(design)
    outside = 0
    for seed, hold in ((15, 1.0), (17, 3.0), (23, 1.0)):
        rng = np.random.default_rng(seed)
        vals = tuple(float(v) for v in rng.choice([-1.0, 1.0], size=120) * design.limits.heave_max)
        ctrl.reset()
        tr = simulate(
            design,
            ctrl,
            disturbance=Disturbance(kind="sequence", amplitude=design.limits.heave_max, values=vals, dt=hold),
            options=SimOptions(t_max=60.0),
        )
        assert not any(e.detail.startswith("leg_switch_unproved") for e in tr.events)
        followed = legs_followed(design, tr)
        for k in np.flatnonzero(np.diff(followed)) + 1:
            old, new = int(followed[k - 1]), int(followed[k])
            assert new == old + 1
            s, level = _level(design, tr.states_ctrl[k], old)
            assert sw[old] <= s <= sw[old] + w, (k, s)
            if level > 1:
                outside += 1
                plan = tr.plans[k][: design.mpc.horizon + 1]
                inputs = tr.plan_inputs[k][: design.mpc.horizon]
                circles = tuple(Circle(x, z, r) for kk, x, z, r in tr.circles if int(kk) == k)
                assert tr.status[k] == "ok", k
                viol = independent_violation(design, ctrl, tr.states_ctrl[k], plan, inputs, circles, new)
                assert viol <= TOL, k
    assert outside >= 1
