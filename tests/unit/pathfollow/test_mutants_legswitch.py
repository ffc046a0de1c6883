"""The leg switch's plan and its certified form (``pathfollow.legswitch``), fast: the repaired
preset's plans, an independent re-simulation of the sampled states through each plan, and each
claim's objective evaluated against that re-simulation. Written to kill mutmut's mutants of
legswitch.py (``.ci/mutation legswitch``); the slow end-to-end tests certify the claims.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import sympy as sp

from rnmpc_verify.design import load_design
from rnmpc_verify.pathfollow import conditions, legswitch
from rnmpc_verify.pathfollow.synthesis import TerminalIngredients
from rnmpc_verify.theory.exact import exact_deg

PRESET = Path(__file__).parents[3] / "rnmpc_verify" / "presets" / "tase2024_repaired.toml"
#: the committed preset's plans, every pair (its legs were lifted and its evidence written with
#: these; the planner's seeds, samples, grid and tie-breaks choose them, the certificates decide)
PLANS = {
    0: (-65.0, "SSSSK"),
    1: (-65.0, "SSSSK"),
    2: (-60.0, "SSSK"),
    3: (-125.0, "KKKK"),
    4: (-65.0, "SSKK"),
    5: (-60.0, "SSSSK"),
    6: (-60.0, "SSSSK"),
    7: (-55.0, "SSSK"),
    8: (-95.0, "SKKK"),
}


@pytest.fixture(scope="module")
def setup():  # noqa: ANN201
    d = load_design(str(PRESET))
    ti = conditions.terminal(d).ingredients
    assert ti is not None
    return d, ti, conditions.corridor(d, ti), conditions.tightening(d, "structural")


def test_the_exact_pitches_are_the_legs_of_eq1(setup) -> None:  # noqa: ANN001
    """theta_l = -atan(dz/dx) (z down), exactly, for every leg, as the loop's floats have them."""
    d = setup[0]
    exact = legswitch.leg_pitches_exact(d)
    floats = d.mission.reference_pitches()
    assert len(exact) == len(d.mission.waypoints)
    for e, f in zip(exact, floats, strict=False):
        assert abs(float(e) - f) < 1e-15
    (x0, z0), (x1, z1) = d.raw["mission"]["start"][:2], d.raw["mission"]["waypoints"][0]
    assert exact[0] == -sp.atan(
        (sp.Rational(repr(float(z1))) - sp.Rational(repr(float(z0))))
        / (sp.Rational(repr(float(x1))) - sp.Rational(repr(float(x0))))
    )


def test_the_candidate_steps_each_input_mode() -> None:
    """candidate(): e' = e - dt u_r sin(psi), psi' = psi + dt q with q = +q_bar ('+'), -q_bar
    ('-'), the law K xi ('K') or the law clipped to q_bar ('S')."""
    gain, u, qb, dt = (0.5, -2.0), 10.0, 0.1, 0.5
    clip = lambda v, b: max(-b, min(b, v))  # noqa: E731
    traj = legswitch.candidate(0.0, 0.2, gain, u, qb, dt, "+-KS", clip, math.sin)
    assert len(traj) == 5 and traj[0] == (0.0, 0.2)
    e, p = 0.0, 0.2  # the law is -0.4 at '+': a '+' step read as the clipped law shows
    for (ge, gp), mode in zip(traj[1:], "+-KS", strict=True):
        v = gain[0] * e + gain[1] * p
        q = {"+": qb, "-": -qb, "K": v, "S": clip(v, qb)}[mode]
        e, p = e - dt * u * math.sin(p), p + dt * q
        assert (ge, gp) == pytest.approx((e, p), abs=1e-15)


def test_a_minus_step_is_minus_q_bar_whatever_the_law_says() -> None:
    """'-' is q = -q_bar even where the law K xi is above -q_bar (here +0.4): read as the law or
    its clip, the step would turn the other way."""
    gain, u, qb, dt = (0.5, -2.0), 10.0, 0.1, 0.5
    clip = lambda v, b: max(-b, min(b, v))  # noqa: E731
    (_, (e1, p1)) = legswitch.candidate(0.0, -0.2, gain, u, qb, dt, "-", clip, math.sin)
    assert (e1, p1) == pytest.approx((0.0 - dt * u * math.sin(-0.2), -0.2 - dt * qb), abs=1e-15)
    (_, (_, p_plus)) = legswitch.candidate(0.0, 0.2, gain, u, qb, dt, "+", clip, math.sin)
    assert p_plus == pytest.approx(0.2 + dt * qb, abs=1e-15)


@pytest.mark.parametrize("j", sorted(PLANS))
def test_the_preset_plans(setup, j: int) -> None:  # noqa: ANN001
    """The committed preset's switching points and input modes (its evidence rests on them)."""
    d, ti, e_bar, radii = setup
    plan = legswitch.plan_switch(d, ti, j, e_bar, radii)
    assert plan is not None and plan.j == j
    s_sw, modes = PLANS[j]
    assert plan.s_sw == s_sw
    if modes is not None:
        assert "".join(plan.modes) == modes
    assert plan.to_json() == {"pair": [j, j + 1], "switch_point": plan.s_sw, "modes": "".join(plan.modes)}


def _resimulate(d, ti, plan, e_bar, radii, n_samples: int = 400):  # noqa: ANN001, ANN202
    """States of the switching window (boundary and inside of T, sigma in [0, 1]) carried
    through the plan in leg j+1's frame, independently of the module."""
    th = d.mission.reference_pitches()
    delta = th[plan.j + 1] - th[plan.j]
    pt = np.array(ti.terminal_set)
    rng = np.random.default_rng(7)
    z = rng.normal(size=(n_samples, 2))
    z /= np.linalg.norm(z, axis=1, keepdims=True)
    r = np.sqrt(rng.uniform(size=(n_samples, 1)))
    r[: n_samples // 2] = 1.0
    xi = (r * z) @ np.linalg.inv(np.linalg.cholesky(pt))
    sigma = rng.uniform(size=n_samples)
    w = (d.limits.surge_max + d.limits.heave_max) * d.mpc.dt
    s = plan.s_sw + sigma * w
    e0, p0 = xi[:, 0] * math.cos(delta) + s * math.sin(delta), xi[:, 1] - delta
    traj = legswitch.candidate(
        e0,
        p0,
        ti.gain,
        ti.cruise_speed,
        d.limits.pitch_rate_max,
        d.mpc.dt,
        plan.modes,
        lambda v, b: np.clip(v, -b, b),
        np.sin,
    )
    return xi, sigma, traj, th[plan.j + 1]


@pytest.mark.parametrize("j", [0, 4])
def test_every_window_state_meets_the_plan_constraints(setup, j: int) -> None:  # noqa: ANN001
    """The plan is chosen so that every sampled window state keeps the corridor |e'_k| <= e_bar
    - r_k and the pitch band |theta_{l+1} + psi'_k| <= theta_bar (k < N) and enters T ~ D at its
    last step (xi'_m +- (gamma, 0) in T); fresh samples agree (a mutated rule or frame does not)."""
    d, ti, e_bar, radii = setup
    plan = legswitch.plan_switch(d, ti, j, e_bar, radii)
    assert plan is not None
    _, _, traj, th1 = _resimulate(d, ti, plan, e_bar, radii)
    n = d.mpc.horizon
    for k in range(1, plan.m + 1):
        e, p = traj[k]
        assert np.all(np.abs(e) <= e_bar - radii[k] + 1e-9), k
        if k < n:
            assert np.all(np.abs(th1 + p) <= d.limits.pitch_max + 1e-9), k
    e, p = traj[plan.m]
    # the vehicle's one-step error: heave plus the held-input flow's u_bar q_bar dt^2 / 2
    gamma = d.limits.heave_max * d.mpc.dt + d.limits.surge_max * d.limits.pitch_rate_max * d.mpc.dt**2 / 2
    pt = np.array(ti.terminal_set)
    for sg in (1, -1):
        v = np.stack([e + sg * gamma, p], axis=1)
        assert np.all(np.einsum("ij,jk,ik->i", v, pt, v) <= 1 + 1e-9)


@pytest.mark.parametrize("j", [0, 4, 6])
def test_each_claim_is_its_constraint_normalised(setup, j: int) -> None:  # noqa: ANN001
    """switch_problems(): one problem per constraint of the plan -- a rate claim on each 'K'
    step, the corridor at each step, the pitch at each step k < N, the two terminal claims --
    each g/bound - 1 over (e, psi, sigma), xi in T. Evaluated at sampled points, each objective
    equals the re-simulated constraint (so a wrong frame, window, gain, bound or form shows)."""
    d, ti, e_bar, radii = setup
    plan = legswitch.plan_switch(d, ti, j, e_bar, radii)
    assert plan is not None
    _check_claims(d, ti, plan, e_bar, radii)


def test_the_claims_scale_with_the_sample_time(setup) -> None:  # noqa: ANN001
    """The same check at dt = 1/2 for a given plan (the preset has dt = 1, where a window or a
    heave step divided by dt instead of multiplied looks the same): W = (u_bar + w_bar) dt and
    gamma = w_bar dt + u_bar q_bar dt^2 / 2."""
    d, ti, e_bar, radii = setup
    d2 = d.replace("mpc.dt", 0.5)
    _check_claims(d2, ti, legswitch.SwitchPlan(6, -20.0, ("S", "K", "K")), e_bar, radii)


def test_a_plan_entering_at_the_horizon_has_no_pitch_claim_there(setup) -> None:  # noqa: ANN001
    """A plan whose entry step is N: the pitch band binds the predictions k < N only (X_N's
    pitch is Phi's, certified with the terminal set), so no 'pitch at step N' claim."""
    d, ti, e_bar, radii = setup
    n = d.mpc.horizon
    plan = legswitch.SwitchPlan(6, -35.0, ("S",) + ("K",) * (n - 1))
    assert plan.m == n
    _check_claims(d, ti, plan, e_bar, radii)


def _check_claims(d, ti, plan, e_bar, radii) -> None:  # noqa: ANN001
    j = plan.j
    raw = d.raw["limits"]
    th_bar, q_bar = exact_deg(raw["pitch_max_deg"]), exact_deg(raw["pitch_rate_max_deg"])
    probs = legswitch.switch_problems(d, ti, plan, e_bar, radii, th_bar, q_bar)
    n, m = d.mpc.horizon, plan.m
    want = [f"rate at step {k - 1}" for k in range(1, m + 1) if plan.modes[k - 1] == "K"]
    want += [f"corridor at step {k}" for k in range(1, m + 1)] + [
        f"pitch at step {k}" for k in range(1, min(m, n - 1) + 1)
    ]
    want += [f"xi_{m} + (gamma, 0) in T", f"xi_{m} - (gamma, 0) in T"]
    labels = [p.name.split(": ", 1)[1] for p in probs]
    assert sorted(labels) == sorted(want)
    assert all(p.name.startswith(f"pathfollow.leg_switch[{j}->{j + 1}]: ") for p in probs)
    for p, label in zip(probs, labels, strict=True):  # what a reader of the evidence is told
        assert f"s_sw = {plan.s_sw}" in p.description and f"inputs {''.join(plan.modes)}:" in p.description
        assert p.description.endswith(f"meets {label} for leg {j + 1}")
    xi, sigma, traj, th1 = _resimulate(d, ti, plan, e_bar, radii, n_samples=24)
    pt = np.array(ti.terminal_set)
    ke, kp = ti.gain
    # the vehicle's one-step error: heave plus the held-input flow's u_bar q_bar dt^2 / 2
    gamma = d.limits.heave_max * d.mpc.dt + d.limits.surge_max * d.limits.pitch_rate_max * d.mpc.dt**2 / 2
    for p in probs:
        assert [str(v) for v in p.variables] == ["e", "psi", "sigma"]
        (elo, ehi), (plo, phi), (slo, shi) = p.box
        assert (slo, shi) == (0, 1)
        # the box holds T (its extents are sqrt(P^-1)'s diagonal) with 2 % room, and no more: a
        # larger box is sound but makes every certificate search more cells
        ext = np.sqrt(np.diag(np.linalg.inv(pt)))
        assert ext[0] * 1.02 <= float(ehi) <= ext[0] * 1.02 + 1e-5 and elo == -ehi
        assert ext[1] * 1.02 <= float(phi) <= ext[1] * 1.02 + 1e-5 and plo == -phi
        (con,) = p.constraints
        f = sp.lambdify(p.variables, p.objective, "math")
        c = sp.lambdify(p.variables, con, "math")
        label = p.name.split(": ", 1)[1]
        for i in range(len(sigma)):
            got = f(xi[i, 0], xi[i, 1], sigma[i])
            assert c(xi[i, 0], xi[i, 1], sigma[i]) == pytest.approx(xi[i] @ pt @ xi[i] - 1, abs=1e-9)
            kind, k = label.split(" at step ") if " at step " in label else (label, None)
            if kind == "rate":
                e, ps = traj[int(k)]
                ref = (ke * e[i] + kp * ps[i]) ** 2 / float(q_bar) ** 2 - 1
            elif kind == "corridor":
                ref = traj[int(k)][0][i] ** 2 / (e_bar - radii[int(k)]) ** 2 - 1
            elif kind == "pitch":
                ref = (th1 + traj[int(k)][1][i]) ** 2 / float(th_bar) ** 2 - 1
            else:
                sg = 1 if " + (gamma" in label else -1
                e, ps = traj[m]
                v = np.array([e[i] + sg * gamma, ps[i]])
                ref = v @ pt @ v - 1
            assert got == pytest.approx(ref, rel=1e-6, abs=1e-6), (label, i)


# --- the planner on other designs and on hand-made inputs --------------------------------------
#
# The preset's plans above leave most of the planner's choices untested: every pair there enters
# T ~ D with ENTRY_ROOM to spare, none holds a constant input, none has two passing stretches, and
# dt = 1 hides a window divided by dt. The tests below pin those choices where they matter.

#: the plans of the repaired preset at 16 m/s cruise speed (a speed the repair tries, issue 22):
#: four pairs start with a step saturated at every sample, so '+' and '-' are chosen there
PLANS_U16 = {
    0: (-50.0, "+SSSK"),
    1: (-50.0, "-SSSK"),
    2: (-50.0, "SSSK"),
    3: (-100.0, "SKKKK"),
    4: (-50.0, "SSKK"),
    5: (-45.0, "+SSS"),
    6: (-45.0, "-SSS"),
    7: (-45.0, "SSSK"),
    8: (-75.0, "SKKKK"),
}
#: the plans of the repaired preset at dt = 1/2 (window W = (u_bar + w_bar) dt = 11 m, not the 44 m
#: of a window divided by dt): five pairs have no plan (no grid point passes from every sample)
PLANS_DT_HALF = {
    0: None,
    1: None,
    2: (-55.0, "SSSSK"),
    3: (-60.0, "SKKKK"),
    4: (-50.0, "SSSSK"),
    5: None,
    6: None,
    7: None,
    8: (-45.0, "SSSKK"),
}


@pytest.mark.parametrize(
    ("key", "value", "plans"),
    [("formulation.cruise_speed", 16.0, PLANS_U16), ("mpc.dt", 0.5, PLANS_DT_HALF)],
)
def test_the_plans_of_a_second_design(setup, key: str, value: float, plans: dict) -> None:  # noqa: ANN001
    """The planner's choices on the repaired preset with one key changed, every pair (computed
    once from this code): the '+' and '-' steps at 16 m/s, and at dt = 1/2 which pairs have a plan
    and where (a window of 4 (u_bar + w_bar) at dt = 1/2, as dt's division gives, moves them)."""
    d = setup[0].replace(key, value)
    ti = conditions.terminal(d).ingredients
    assert ti is not None
    e_bar, radii = conditions.corridor(d, ti), conditions.tightening(d, "structural")
    for j, want in plans.items():
        plan = legswitch.plan_switch(d, ti, j, e_bar, radii)
        assert (None if plan is None else (plan.s_sw, "".join(plan.modes))) == want, j


def test_the_terminal_samples_are_seeded_and_area_uniform_with_a_quarter_on_the_boundary() -> None:
    """_sample_terminal(P, n, seed): the same seed, the same states (the plan is a function of
    the design: the committed preset is what `repair` writes, byte for byte); every state in T =
    {xi^T P xi <= 1}, exactly n // 4 of them on its boundary (the worst cases sit there), the rest
    uniform in area (a quarter of them within half T's size)."""
    pt = np.array([[0.019276131572, -1.91785788806], [-1.91785788806, 225.705265284]])
    a = legswitch._sample_terminal(pt, 3000, seed=3)
    assert np.array_equal(a, legswitch._sample_terminal(pt, 3000, seed=3))
    assert not np.array_equal(a, legswitch._sample_terminal(pt, 3000, seed=4))
    for seed in range(9):
        xi = legswitch._sample_terminal(pt, 3000, seed=seed)
        q = np.einsum("ij,jk,ik->i", xi, pt, xi)
        assert xi.shape == (3000, 2) and np.all(q <= 1 + 1e-12)
        on = np.abs(q - 1) <= 1e-12
        assert on.sum() == 750 and on[:750].all(), seed
        assert abs(np.mean(q[750:] <= 0.25) - 0.25) <= 0.025, seed


@pytest.mark.parametrize("dt", [1.0, 0.5])
def test_the_planner_samples_each_grid_point_s_window(
    setup, monkeypatch: pytest.MonkeyPatch, dt: float
) -> None:  # noqa: ANN001
    """plan_switch asks _sampled_plan at s0 = -300, -295, .., 0 with the pair's 3000 samples of T
    (seed j) and their places in the window [s0, s0 + W], W = (u_bar + w_bar) dt: 150 states at
    each end exactly (the ends are where the window's worst cases sit), the rest inside, drawn
    from default_rng(100 + j) (a stream of its own per pair: the preset's evidence was planned
    with these draws), then once more at the s_sw it chose."""
    d, ti = setup[0].replace("mpc.dt", dt), setup[1]
    e_bar, radii = conditions.corridor(d, ti), conditions.tightening(d, "structural")
    calls: list[tuple[np.ndarray, np.ndarray]] = []

    def spy(design, ti_, j, e_bar_, radii_, s, xi, gamma):  # noqa: ANN001, ANN202
        calls.append((np.array(s), np.array(xi)))
        return ("K",)

    monkeypatch.setattr(legswitch, "_sampled_plan", spy)
    j = 3
    plan = legswitch.plan_switch(d, ti, j, e_bar, radii)
    assert plan is not None and plan.s_sw == -150.0  # every point passes: the grid's centre
    w = (d.limits.surge_max + d.limits.heave_max) * d.mpc.dt
    want_xi = legswitch._sample_terminal(np.array(ti.terminal_set), 3000, seed=j)
    frac = np.random.default_rng(100 + j).uniform(size=3000)[300:]
    s0s = [*(-300.0 + 5.0 * i for i in range(61)), -150.0]
    assert len(calls) == len(s0s)
    for (s, xi), s0 in zip(calls, s0s, strict=True):
        assert np.array_equal(xi, want_xi)
        assert s.shape == (3000,)
        assert np.all(s[:150] == s0) and np.all(s[150:300] == s0 + w), s0
        assert np.all((s[300:] > s0) & (s[300:] < s0 + w))
        assert np.array_equal(s[300:], s0 + frac * w)


def _stub_grid(monkeypatch: pytest.MonkeyPatch, passing: set[int]) -> None:
    """_sampled_plan replaced: the plan passes at grid point i (s0 = -300 + 5 i) iff i is in
    ``passing``."""

    def stub(design, ti, j, e_bar, radii, s, xi, gamma):  # noqa: ANN001, ANN202
        i = round((float(s[0]) + 300.0) / 5.0)
        assert float(s[0]) == -300.0 + 5.0 * i
        return ("K",) if i in passing else None

    monkeypatch.setattr(legswitch, "_sampled_plan", stub)


@pytest.mark.parametrize(
    ("passing", "s_sw"),
    [
        # two stretches of 4: the first (the earlier switch), its centre the lower middle (11)
        (set(range(10, 14)) | set(range(30, 34)), -245.0),
        # a stretch at the grid's start (0..3) longer than a later one (20..22): grid[1]
        (set(range(0, 4)) | set(range(20, 23)), -295.0),
        # grid[0] fails, 1..4 pass: a stretch of 4, shorter than 10..14 (5): its centre 12
        (set(range(1, 5)) | set(range(10, 15)), -240.0),
        # one point alone (7) is the longest stretch
        ({7}, -265.0),
        # a stretch at the grid's end (58..60): its centre 59
        ({3, 58, 59, 60}, -5.0),
        # every point: the centre of the whole grid
        (set(range(61)), -150.0),
        # none: no plan
        (set(), None),
    ],
)
def test_the_switch_point_is_the_centre_of_the_first_longest_passing_stretch(
    setup,  # noqa: ANN001
    monkeypatch: pytest.MonkeyPatch,
    passing: set[int],
    s_sw: float | None,
) -> None:
    """s_sw is the centre (the lower middle of an even stretch) of the longest run of grid points
    where the plan passes; of equal runs the first (the farthest from the waypoint); a failing
    grid point belongs to no run, wherever it sits; None when no point passes."""
    d, ti, e_bar, radii = setup
    _stub_grid(monkeypatch, passing)
    plan = legswitch.plan_switch(d, ti, 3, e_bar, radii)
    assert (None if plan is None else plan.s_sw) == s_sw


#: a design whose legs 1 and 2 have the same pitch (Delta = 0 exactly, th_2 = atan(1/4)), so that
#: the hand-made states below are leg 2's states exactly (e' = e, psi' = psi in floats)
LEVEL_PAIR = [[200.0, 1300.0], [400.0, 1250.0], [600.0, 1200.0], [800.0, 1200.0]]


def _plan_of(  # noqa: ANN202
    setup,  # noqa: ANN001
    states: list[tuple[float, float]],
    *,
    gain: tuple[float, float] = (0.0, 0.0),
    u: float = 0.0,
    pt: tuple[tuple[float, float], tuple[float, float]] = ((1e-4, 0.0), (0.0, 1e-4)),
    gamma: float = 0.0,
    e_bar: float = 100.0,
):
    """_sampled_plan of pair 1 -> 2 of LEVEL_PAIR from the hand-made states (e, psi) at s = 0,
    with hand-made ingredients (gain, cruise speed u, P_T) and radii r_k = 0 (so e_bar is the
    corridor at every step)."""
    d = setup[0].replace("mission.waypoints", LEVEL_PAIR)
    th = d.mission.reference_pitches()
    assert th[2] - th[1] == 0.0 and th[2] == math.atan(0.25)
    ti = TerminalIngredients(u, gain, pt, pt, 0.1, None, None, ())
    xi = np.array(states, dtype=float)
    radii = (0.0,) * (d.mpc.horizon + 1)
    return legswitch._sampled_plan(d, ti, 1, e_bar, radii, np.zeros(len(xi)), xi, gamma)


def test_a_step_s_mode_at_the_rate_bound_is_the_cheapest_form_that_holds(setup) -> None:  # noqa: ANN001
    """The mode of a step from the law v = K xi at every sample: '+' where v >= q_bar at every
    sample, '-' where v <= -q_bar, 'K' where |v| <= q_bar, else 'S'. A sample exactly at the bound
    is not saturated past it: the constant input (no claim) or the law (a rate claim) holds there,
    and the clip (the costliest claim) is written only where the law crosses the bound."""
    qb = setup[0].limits.pitch_rate_max
    k = {"gain": (1.0, 0.0)}  # v = e exactly
    assert _plan_of(setup, [(qb, 0.0), (2 * qb, 0.0)], **k) == ("+",)
    assert _plan_of(setup, [(qb, 0.0), (qb, 0.0)], **k) == ("+",)
    assert _plan_of(setup, [(-qb, 0.0), (-2 * qb, 0.0)], **k) == ("-",)
    assert _plan_of(setup, [(qb, 0.0), (0.0, 0.0), (-qb, 0.0)], **k) == ("K",)
    assert _plan_of(setup, [(2 * qb, 0.0), (0.0, 0.0)], **k) == ("S",)


def test_the_corridor_and_pitch_band_are_closed(setup) -> None:  # noqa: ANN001
    """A state exactly on the corridor |e'_k| = e_bar - r_k or on the pitch band |theta_2 +
    psi'_k| = theta_bar passes, as the certified claims (g / bound - 1 <= 0) are closed."""
    d = setup[0]
    assert _plan_of(setup, [(3.0, 0.0)], e_bar=3.0) == ("K",)  # u = 0, v = 0: e'_1 = 3 exactly
    assert _plan_of(setup, [(3.0, 0.0)], e_bar=math.nextafter(3.0, 0.0)) is None
    th2, pm = math.atan(0.25), d.limits.pitch_max
    p = pm - th2
    while th2 + p != pm:  # the float psi on the band's edge
        p = math.nextafter(p, pm if th2 + p < pm else 0.0)
    assert _plan_of(setup, [(0.0, p)]) == ("K",)
    assert _plan_of(setup, [(0.0, math.nextafter(p, 1.0))]) is None


def test_an_entry_short_of_entry_room_stands_when_a_later_step_fails(setup) -> None:  # noqa: ANN001
    """Entered at step 1 with 0.1 of room (below ENTRY_ROOM: the search goes on), the plan
    leaves the corridor (first case) or the pitch band (second) at step 2: the entry at step 1 is
    the plan, not None (the plan's constraints bind only up to its entry step)."""
    qb = setup[0].limits.pitch_rate_max
    # u = 1, psi = -1/2 held (v = 0): e grows by sin(1/2) a step, past e_bar = 0.7 at step 2
    e1 = math.sin(0.5)
    pt = ((0.9 / e1**2, 0.0), (0.0, 0.0))
    assert _plan_of(setup, [(0.0, -0.5)], u=1.0, pt=pt, e_bar=0.7) == ("K",)
    # u = 0, v = e = 1/2 >= q_bar: psi grows by q_bar a step, 0.5 at step 1, past the band
    # (theta_bar - theta_2 = 0.540) at step 2
    pt = ((3.6, 0.0), (0.0, 0.0))
    assert _plan_of(setup, [(0.5, 0.5 - qb)], gain=(1.0, 0.0), pt=pt) == ("+",)


def test_the_entry_is_the_first_of_the_roomiest_steps_and_room_zero_enters(setup) -> None:  # noqa: ANN001
    """A state held at (1/2, 0) with gamma = 1/2 and P_T = I: xi'_k + (gamma, 0) = (1, 0) lies on
    T's boundary at every step (room exactly 0, in T: the terminal claim form - 1 <= 0 holds), so
    the plan enters at step 1, the first of the equally roomy steps (the shortest plan, the fewest
    claims)."""
    assert _plan_of(setup, [(0.5, 0.0)], gamma=0.5, pt=((1.0, 0.0), (0.0, 1.0))) == ("K",)


def test_the_pitch_band_binds_before_the_horizon_only_about_the_next_leg(setup) -> None:  # noqa: ANN001
    """The pitch band |theta_2 + psi'_k| <= theta_bar binds at k < N only (X_N's pitch is
    Phi's), about the next leg's pitch theta_2 = atan(1/4): a plan whose psi' leaves the band only
    at step N enters there; one at psi' in [-0.91, -0.65] (theta_2 + psi' inside the band, psi'
    - theta_2 and psi' alone outside) keeps it. P_T (thin along e = psi) lets each enter T ~ D
    only at step N."""
    d = setup[0]
    n, qb = d.mpc.horizon, d.limits.pitch_rate_max
    a, b = 0.1, 200.0  # v^T P v = a (e + psi)^2 + b (e - psi)^2
    pt = ((a + b, a - b), (a - b, a + b))
    k = {"gain": (1.0, 0.0), "pt": pt}
    # '+' steps from psi = 0.6 - N q_bar: psi'_N = 0.6, theta_2 + 0.6 > theta_bar
    assert _plan_of(setup, [(0.6, 0.6 - n * qb)], **k) == ("+",) * n
    # '-' steps down to psi'_N = -1
    assert _plan_of(setup, [(-1.0, -1.0 + n * qb)], **k) == ("-",) * n
