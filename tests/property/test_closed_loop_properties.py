"""Closed-loop properties of the RNMPC's own claims, each able to fail, on the preset.

One run per heave sequence (cached: every property of an example reads the same trajectory).
A property found false is kept as an ``@example`` regression of the shrunk counterexample and
marked ``xfail(strict, raises=Counterexample)``: the test passes only while the counterexample
is reproduced by the run *and* confirmed by the independent re-check (another integrator and
step, clearance from the world's geometry); if the claim starts to hold (XPASS) or the re-check
disagrees (another exception), the test fails.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, Phase, example, find, given, settings
from hypothesis import strategies as st
from hypothesis.errors import NoSuchExample

from rnmpc_verify import load_preset
from rnmpc_verify import testing as rt

PRESET = load_preset()
T_LEG = 100.0  # [s]: the first waypoint (1600 m at 20 m/s) and the first seamount
# runs per property: ci and dev 2 (about 1.5 s each on an idle machine), nightly 250
FEW = 250 if settings.default.max_examples >= 1000 else 2
LOOP = settings(max_examples=FEW, phases=[Phase.explicit, Phase.reuse, Phase.generate],
                deadline=None, suppress_health_check=[HealthCheck.too_slow])
HEAVE = rt.disturbance_sequences(PRESET, int(T_LEG), segments=3)
BEYOND = rt.disturbance_sequences(PRESET, int(T_LEG), bound=1.5 * PRESET.limits.heave_max, segments=3)
_RUNS: dict[tuple[float, ...], rt.ClosedLoopProperties] = {}


class Counterexample(AssertionError):
    """The claim fails on this run and the independent re-check confirms it."""


def run(heave) -> rt.ClosedLoopProperties:  # noqa: ANN001
    key = tuple(float(v) for v in heave)
    if key not in _RUNS:
        _RUNS[key] = rt.closed_loop_properties(PRESET, list(key), t_max=T_LEG, legs=1)
    return _RUNS[key]


def held(values: list[float], length: int) -> list[float]:
    """A heave sequence of runs (value, count), padded with its last value."""
    out: list[float] = []
    for v, n in values:
        out += [float(v)] * n
    return (out + [out[-1]] * length)[:length]


#: the two plant integrations may differ by the closed loop's RK4 error (mm) ...
STATE_GAP = 0.005  # [m]
#: ... plus, per jump of a sample-and-hold heave, about h |jump| / 6 (simulate's RK4 evaluates
#: w at the end of its last sub-step; replay_plant's docstring), h = dt / 20; more is a bug
SUBSTEP = PRESET.mpc.dt / 20


def _gap_bound(p: rt.ClosedLoopProperties) -> float:
    w = np.array([float(p.disturbance(t)) for t in p.trajectory.t_ctrl])
    return STATE_GAP + 1.1 * SUBSTEP / 6 * float(np.abs(np.diff(w)).sum())


def _replay(p: rt.ClosedLoopProperties) -> rt.IndependentReplay:
    r = rt.recheck_independently(PRESET, p)
    bound = _gap_bound(p)
    assert r.max_state_gap < bound, f"the plant integrations disagree by {r.max_state_gap} m > {bound} m"
    assert r.agrees(p.clearance.margin)
    return r


# --------------------------------------------------------------------------- clearance >= d_min

# found by hypothesis (find over HEAVE, derandomized), shrunk: heave +w_bar held from t = 0
CLEARANCE_CX = held([(2.0, 100)], int(T_LEG))


@pytest.mark.xfail(raises=Counterexample, strict=True,
                   reason="on the preset, heave +w_bar held takes the clearance over the first "
                          "seamount to 6.66 m < d_min = 7 m")
@LOOP
@example(heave=CLEARANCE_CX)
@given(heave=HEAVE)
def test_clearance_stays_above_d_min(heave) -> None:  # noqa: ANN001
    """Property: with |w| <= w_bar, clearance >= d_min (31) at every plant sample."""
    p = run(heave)
    assert p.within_assumption1
    if not p.clearance.holds:
        r = _replay(p)
        assert r.margin_clearance < 0
        raise Counterexample(f"clearance - d_min = {r.margin_clearance:.4f} m at t = "
                             f"{p.clearance.worst_time} s (re-integrated: {r.margin_clearance:.4f})")


# --------------------------------------------------------------------------- Theorem 2

@pytest.mark.xfail(raises=Counterexample, strict=True,
                   reason="kappa far from the waypoint asks u = k1 (x - x_l) >> u_bar: the "
                          "shifted candidate (18) is infeasible at every step")
@LOOP
@example(heave=held([(0.0, 1)], int(T_LEG)))
@given(heave=HEAVE)
def test_shifted_candidate_is_feasible_at_every_step(heave) -> None:  # noqa: ANN001
    """Property: (Theorem 2) at every step the previous plan shifted and completed by kappa is
    feasible for the new state; reports each step where not, and the solver/fallback counts."""
    p = run(heave)
    f = p.feasibility
    assert f.solver_steps + sum(s != "ok" for s in p.trajectory.status) == len(p.trajectory.t_ctrl)
    if f.infeasible:
        k, resid, name, state = f.infeasible[0]
        r = _replay(p)
        # the candidate's kappa input re-derived by hand from the re-integrated state at step k:
        # u = k1 (x_N-1 - x_l) with x_N-1 the shifted inputs' nominal rollout from x_k
        j = int(np.argmin(np.abs(r.t - p.trajectory.t_ctrl[k])))
        x = r.states[j].copy()
        prev = p.trajectory.plan_inputs[k - 1]
        for i in range(1, PRESET.mpc.horizon):
            u, q = prev[i]
            x = x + PRESET.mpc.dt * np.array([u * math.cos(x[2]), -u * math.sin(x[2]), q])
        tx = PRESET.mission.waypoints[0][0]
        u_kappa = PRESET.terminal.k1 * (x[0] - tx)
        assert name == "surge" and u_kappa > PRESET.limits.surge_max
        assert abs(u_kappa - PRESET.limits.surge_max + resid) <= abs(PRESET.terminal.k1) * (
            r.max_state_gap + 1e-6) * 2
        raise Counterexample(f"{len(f.infeasible)} of {len(f.steps)} candidates infeasible; "
                             f"first at step {k}, state {state}: {name} by {-resid:.4g}; "
                             f"solver answers {f.solver_steps}, fallbacks {f.fallback_steps}")


def test_feasibility_counterexample_is_found_and_shrunk() -> None:
    """Property: hypothesis finds a heave sequence whose run has an infeasible shifted candidate
    (a 3 s run: the first candidate already fails) and shrinks it to the simplest draw, a
    constant heave at the first bound; the shrunk run is repeated and its first infeasible
    step is the first candidate (k = 1)."""
    short = rt.disturbance_sequences(PRESET, 3)
    w = find(short, lambda w: not rt.closed_loop_properties(PRESET, w, t_max=3.0, legs=0)
             .feasibility.holds, settings=settings(max_examples=3, database=None, deadline=None,
                                                  derandomize=True))
    assert len(set(map(float, w))) == 1 and abs(w[0]) <= PRESET.limits.heave_max
    again = rt.closed_loop_properties(PRESET, w, t_max=3.0, legs=0).feasibility
    assert again.infeasible and again.infeasible[0][0] == 1


# --------------------------------------------------------------------------- the tube

@pytest.mark.xfail(raises=Counterexample, strict=True,
                   reason="re-planning every step: x_(k+i) leaves the tube of the plan made at k")
@LOOP
@example(heave=held([(0.0, 1)], int(T_LEG)))
@given(heave=HEAVE)
def test_realised_states_stay_in_the_plans_tube(heave) -> None:  # noqa: ANN001
    """Property: (the tightening's premise) the realised x_(k+i) is within r_i of x^(k+i|k)."""
    p = run(heave)
    if not p.tube.holds:
        k, i = p.tube.worst
        r = _replay(p)
        j = int(np.argmin(np.abs(r.t - p.trajectory.t_ctrl[k + i])))
        e = r.states[j] - p.trajectory.plans[k, i]
        from rnmpc_verify.theory.lemma1 import tightening_radii

        rad = tightening_radii(PRESET, "structural")
        resid = min(rad.position[i] - math.hypot(e[0], e[1]), rad.pitch[i] - abs(e[2]))
        assert resid < 0 and abs(resid - p.tube.margin) <= r.max_state_gap + 1e-6
        raise Counterexample(f"plan {k}, step {i}: residual {resid:.4g}")


# --------------------------------------------------------------------------- arrival (one leg)

@LOOP
@given(heave=HEAVE)
def test_first_waypoint_is_reached_in_time_and_D_entered(heave) -> None:  # noqa: ANN001
    """Property: (Theorem 3, short form) the first waypoint's R_d is reached within its time
    bound and the finite ISS region D of (35) is entered on the first leg."""
    p = run(heave)
    a = p.arrival
    assert a.legs == 1 and a.in_order
    assert a.holds, (a.reach_time, a.bound, a.d_residual)
    r = _replay(p)
    dist = np.hypot(*(r.states[:, :2] - np.array(PRESET.mission.waypoints[0])).T)
    assert np.min(dist) <= PRESET.mission.arrival_radius + 1e-6


@pytest.mark.slow
@settings(LOOP, max_examples=max(3, FEW))
@given(heave=HEAVE)
def test_slow_full_mission_arrives_in_order(heave) -> None:  # noqa: ANN001
    """Property: (Theorem 3, full mission, slow) every waypoint in order within its bound."""
    p = rt.closed_loop_properties(PRESET, list(heave) + [0.0] * 300)
    assert p.arrival.holds, (p.arrival.reach_time, p.arrival.bound)


# --------------------------------------------------------------------------- Theorem 1

@st.composite
def terminal_states(draw):  # noqa: ANN001, ANN201
    """A leg l and a state x = x_l + e in Phi and (22), built by construction: e_x <= 0, the cone
    2|e_z| <= |e_x|, the sign of e_z that of theta, ||e|| <= eps."""
    from rnmpc_verify.theory.eq23 import terminal_parameters

    eps = terminal_parameters(PRESET, "literal").epsilon
    l = draw(st.integers(0, len(PRESET.mission.waypoints) - 1))
    thl = PRESET.mission.reference_pitches()[l]
    e_th = draw(st.floats(-1.0, 1.0)) * eps
    theta = thl + e_th
    e_x = -draw(st.floats(0.0, 1.0))
    e_z = math.copysign(draw(st.floats(0.0, 0.5)), theta) * abs(e_x)
    v = np.array([e_x, e_z, e_th / eps])
    scale = draw(st.floats(0.0, 1.0)) * eps / max(float(np.linalg.norm(v)), 1.0)
    e = np.array([e_x * scale, e_z * scale, e_th * min(1.0, scale / eps)])
    if np.linalg.norm(e) > eps:
        e *= eps / np.linalg.norm(e)
    x = np.array([*PRESET.mission.waypoints[l], thl]) + e
    return x, np.array([*PRESET.mission.waypoints[l], thl])


def test_terminal_invariance_counterexample_is_found_shrunk_and_rechecked() -> None:
    """Property: (Theorem 1) x in Phi and (22) => f(x, kappa(x)) in X_terminal. Hypothesis finds
    a state whose successor leaves X_terminal; it is re-stepped by hand from Eq. (5)."""
    def bad(case) -> bool:  # noqa: ANN001
        x, tgt = case
        t = rt.terminal_invariance(PRESET, [x], [tgt])
        return bool(t.checked) and not t.holds

    x, tgt = find(terminal_states(), bad, settings=settings(max_examples=200, database=None,
                                                            deadline=None, derandomize=True))
    t = rt.terminal_invariance(PRESET, [x], [tgt])
    assert t.checked == (0,)
    u = PRESET.terminal.k1 * (x[0] - tgt[0])
    xn = x + PRESET.mpc.dt * np.array([u * math.cos(x[2]), -u * math.sin(x[2]),
                                       PRESET.terminal.k2 * (x[2] - tgt[2])])
    e = xn - tgt
    leaves = (4 * e[1] ** 2 > e[0] ** 2, -xn[2] * e[1] > 0, e[0] > 0,
              0.5 * e @ e > t.epsilon_f, abs(xn[2]) > PRESET.terminal.pitch_max)
    assert any(leaves), (x, xn)


def test_terminal_invariance_in_closed_loop_is_reported() -> None:
    """Property: the closed loop's own visits of Phi and (22) are checked (none on the first
    leg's 100 s with the preset's eps = 5 deg: the check then says so, with no residuals)."""
    p = run(CLEARANCE_CX)
    assert len(p.terminal.checked) == len(p.terminal.residual)
    assert p.terminal.holds or p.terminal.residual


# --------------------------------------------------------------------------- beyond Assumption 1

@LOOP
@given(heave=BEYOND)
def test_beyond_assumption1_the_independent_recheck_still_agrees(heave) -> None:  # noqa: ANN001
    """Property: with |w| up to 1.5 w_bar (on purpose) the run and the independent re-check
    agree on the clearance verdict and margin."""
    p = run(heave)
    r = _replay(p)
    if abs(p.clearance.margin) > r.max_state_gap + 1e-6:
        assert (r.margin_clearance >= 0) == p.clearance.holds


# --------------------------------------------------------------------------- searches (slow)

_CLAIMS = {"clearance": lambda p: p.clearance.holds, "feasibility": lambda p: p.feasibility.holds,
           "tube": lambda p: p.tube.holds, "arrival": lambda p: p.arrival.holds}


@pytest.mark.slow
@pytest.mark.parametrize("claim", sorted(_CLAIMS))
@pytest.mark.parametrize("strategy", ["within", "beyond"])
def test_slow_search_and_shrink(claim: str, strategy: str) -> None:
    """Property: (slow) hypothesis searches HEAVE (|w| <= w_bar) or BEYOND (1.5 w_bar) for a run
    breaking ``claim`` and shrinks it; the smallest is re-checked independently and printed
    (the @example regressions above were found this way)."""
    strat = HEAVE if strategy == "within" else BEYOND
    try:
        w = find(strat, lambda w: not _CLAIMS[claim](run(w)),
                 settings=settings(max_examples=max(12, FEW), database=None, deadline=None,
                                   derandomize=True))
    except NoSuchExample:
        print(f"{claim} ({strategy}): no counterexample within {max(12, FEW)} examples")
        return
    p = run(w)
    r = _replay(p)
    assert not _CLAIMS[claim](p)
    runs = [(float(v), int(np.sum(np.asarray(w) == v))) for v in dict.fromkeys(map(float, w))]
    print(f"{claim} ({strategy}): smallest counterexample, heave runs {runs}; "
          f"clearance margin {r.margin_clearance:.4f} m")
