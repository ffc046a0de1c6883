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
