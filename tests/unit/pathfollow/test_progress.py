"""pathfollow.progress: a certified along-track floor, arrival times, and the terrain resting on it."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from rnmpc_verify import model
from rnmpc_verify.design import load_design
from rnmpc_verify.kernel.margins import settle
from rnmpc_verify.pathfollow import progress
from rnmpc_verify.settings import FAILS, HOLDS
from rnmpc_verify.theory import registry
from rnmpc_verify.theory.condition import ReadingContext

REPAIRED = Path(__file__).resolve().parents[3] / "rnmpc_verify" / "presets" / "tase2024_repaired.toml"
BASE = load_design(str(REPAIRED))
NO_FLOOR = BASE.replace("limits.surge_min", 0.0)
FLOOR = BASE.replace("limits.surge_min", max(BASE.limits.surge_min, 7.5))


def test_no_surge_floor_with_heave_fails_and_says_why() -> None:
    res = progress.evaluate(NO_FLOOR, "structural")
    assert res.verdict == FAILS and res.margin < 0
    assert "u_min = 0" in res.values["blocking"] and "heave can hold the vehicle" in res.values["blocking"]
    assert settle(progress.exact_margins(NO_FLOOR, "structural"))[0] == FAILS
    # the registry entry: the same verdict, settled exactly, with its summary naming the cause
    c = registry.get("pathfollow.progress")
    r = ReadingContext(NO_FLOOR, "structural").result(c)
    assert r.verdict == FAILS and "u_min = 0" in c.summary(r)


def test_a_surge_floor_gives_progress_and_arrival_times() -> None:
    res = progress.evaluate(FLOOR, "structural")
    assert res.verdict == HOLDS and res.margin > 0
    lim = FLOOR.limits
    want = min(lim.surge_min * math.cos(lim.pitch_max + abs(t)) - lim.heave_max * math.sin(lim.pitch_max + abs(t))
               for t in FLOOR.mission.reference_pitches())
    assert res.margin == pytest.approx(want, rel=1e-12)
    assert res.values["margin_units"].startswith("m/s")
    assert settle(progress.exact_margins(FLOOR, "structural"))[0] == HOLDS
    times = res.values["arrival_times_s"]
    assert res.values["speed_floor"] == res.margin
    assert times is not None and len(times) == len(FLOOR.mission.waypoints)
    assert all(b > a for a, b in zip(times, times[1:]))
    legs = res.values["legs"]
    assert all(leg["time_on_leg"] == pytest.approx(leg["distance"] / leg["floor"] + FLOOR.mpc.dt) for leg in legs)


def test_the_floor_is_the_exact_boundary() -> None:
    """Just above w_bar tan(psi_bar) on the steepest leg it holds, just below it fails."""
    lim = BASE.limits
    a = lim.pitch_max + max(abs(t) for t in BASE.mission.reference_pitches())
    edge = lim.heave_max * math.tan(a)
    assert progress.evaluate(BASE.replace("limits.surge_min", edge * (1 + 1e-6)), "structural").verdict == HOLDS
    assert progress.evaluate(BASE.replace("limits.surge_min", edge * (1 - 1e-6)), "structural").verdict == FAILS
    assert progress.surge_floor(BASE, 0.0) == pytest.approx(edge, rel=1e-12)


@settings(max_examples=30, deadline=None, derandomize=True, database=None)
@given(st.floats(-1.0, 1.0), st.floats(0.0, 1.0), st.floats(-1.0, 1.0), st.lists(st.sampled_from([-1, 1]), min_size=4,
                                                                                   max_size=4))
def test_the_vehicle_never_goes_slower_than_the_floor(p0, uf, qf, signs) -> None:  # noqa: ANN001
    """Property: the continuous plant (2), surge held in [u_min, u_bar], pitch kept in
    |theta| <= theta_bar, heave |w| <= w_bar switching within the step, never moves along the leg
    slower than the certified floor (integrated with solve_ivp, projected on the leg)."""
    d, lim = FLOOR, FLOOR.limits
    th_l = max(FLOOR.mission.reference_pitches(), key=abs)
    t_vec = np.array([math.cos(th_l), -math.sin(th_l)])
    floor = progress.evaluate(d, "structural").values["floors"]
    v_l = min(f["floor"] for f in floor)
    u = lim.surge_min + uf * (lim.surge_max - lim.surge_min)
    theta0 = p0 * lim.pitch_max
    q = qf * lim.pitch_rate_max
    if abs(theta0 + q * d.mpc.dt) > lim.pitch_max:  # the pitch row keeps theta in range at the samples
        q = -q
    x = np.array([0.0, 0.0, theta0])
    h = d.mpc.dt / len(signs)
    for j, sg in enumerate(signs):
        sol = solve_ivp(lambda t, y, w=sg * lim.heave_max: model.continuous_numpy(y, (u, q), w),
                        (j * h, (j + 1) * h), x, rtol=1e-11, atol=1e-11, dense_output=True)
        for t in np.linspace(j * h, (j + 1) * h, 5):
            y = sol.sol(t)
            w = sg * lim.heave_max
            assert float(t_vec @ model.continuous_numpy(y, (u, q), w)[:2]) >= v_l - 1e-9
        x = sol.y[:, -1]


def test_terrain_rests_on_progress() -> None:
    c = registry.get("pathfollow.terrain_clearance")
    assert "pathfollow.progress" in c.depends_on
    assert "premise" not in c.statement and "not proved" not in c.statement
    p = registry.get("pathfollow.progress")
    assert set(p.depends_on) == {"pathfollow.iss", "pathfollow.leg_switch"}
