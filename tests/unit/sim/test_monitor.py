"""The run monitor (sim/monitor.py): the slack of every certified path-following bound on a run."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from rnmpc_verify.design import load_design, load_preset
from rnmpc_verify.sim.monitor import EVENT_KIND, SLACKS, certified_bounds, legs_followed, monitor
from rnmpc_verify.sim.trajectory import Event, Trajectory

REPAIRED = load_design(
    Path(__file__).resolve().parents[3] / "rnmpc_verify" / "presets" / "tase2024_repaired.toml"
)


def _bounds():  # noqa: ANN202
    """e_bar, gamma and the speed floor the monitor reads (from the design, not pinned here)."""
    b = certified_bounds(REPAIRED)
    return b.corridor, b.gamma, b.speed_floor or 0.0


def _run(z, x=None, theta=None, dt=1.0, events=()) -> Trajectory:
    """A constructed run on the repaired preset's first leg (horizontal, from (0, 1300)): control
    samples at k dt, the plant logged at the same times, surge 16 m/s and q = 0 applied."""
    n = len(z)
    x = np.arange(n) * 16.0 * dt if x is None else np.asarray(x, float)
    th = np.zeros(n) if theta is None else np.asarray(theta, float)
    states = np.stack([x, np.asarray(z, float), th], axis=1)
    t = np.arange(n) * dt
    return Trajectory(
        controller="rnmpc",
        world="none",
        design_name=REPAIRED.name,
        t=t,
        states=states,
        disturbance=np.zeros(n),
        clearance=np.full(n, 100.0),
        altimeter=np.full(n, np.nan),
        waypoint=np.zeros(n, dtype=np.int64),
        t_ctrl=t,
        states_ctrl=states,
        inputs=np.tile([16.0, 0.0], (n, 1)),
        solve_time=np.zeros(n),
        status=("ok",) * n,
        plans=np.full((n, 0, 3), np.nan),
        plan_inputs=np.full((n, 0, 2), np.nan),
        circles=np.zeros((0, 4)),
        waypoint_reach_t=np.full(len(REPAIRED.mission.waypoints), np.nan),
        events=tuple(Event(t, "controller", d) for t, d in events),
        end_reason="t_max",
        waypoints=tuple(map(tuple, REPAIRED.mission.waypoints)),
        dt=dt,
    )


def test_a_clean_run_keeps_every_slack():
    e_bar, gamma, floor = _bounds()
    res = monitor(REPAIRED, _run([1300.0 + 0.5 * k for k in range(6)]))
    assert res.applies and not res.negative and not res.events()
    assert res.slack("cross_track").value == pytest.approx(e_bar - 2.5)
    assert res.slack("tube").value == pytest.approx(gamma - 0.5)  # gamma = r_1, |de| = 0.5
    assert res.slack("progress").value == pytest.approx(16.0 - floor)  # 16 m in 1 s, less the floor
    assert res.slack("terrain_reach").value > 0


def test_a_run_outside_the_corridor_is_a_negative_slack_event():
    """A sample 1 m beyond the corridor: the cross-track slack is -1 m at t = 3 s, and the jump
    there breaks the one-step tube (|de| = e_bar + 1 > gamma); each is one event."""
    e_bar, gamma, _ = _bounds()
    res = monitor(REPAIRED, _run([1300.0, 1300.0, 1300.0, 1300.0 + e_bar + 1.0, 1300.0]))
    ct = res.slack("cross_track")
    assert ct.value == pytest.approx(-1.0) and ct.t == 3.0 and ct.negative == 1
    assert res.slack("tube").value == pytest.approx(gamma - (e_bar + 1.0))
    ev = {e.detail.split(":")[0]: e for e in res.events()}
    assert set(ev) == {"cross_track", "tube"}
    assert all(e.kind == EVENT_KIND for e in ev.values()) and ev["cross_track"].t == 3.0


def test_falling_back_is_a_negative_progress_slack():
    _, _, floor = _bounds()
    res = monitor(REPAIRED, _run([1300.0] * 5, x=[0.0, 16.0, 32.0, 31.5, 47.5]))
    assert res.slack("progress").value == pytest.approx(-0.5 - floor)
    assert [s.name for s in res.negative] == ["progress"]  # the tube bounds e, not s


def test_a_switch_outside_the_terminal_set_is_a_negative_switch_slack():
    """The controller reports a switch from leg 0 to leg 1 at t = 4 s (its event); the state there
    has pitch error 0.2 rad in leg 0's frame: xi' P_T xi = 93.25 * 0.04 > 1."""
    x = [0.0, 50.0, 100.0, 140.0, 160.0]
    run = _run(
        [1300.0] * 5,
        x=x,
        theta=[0.0, 0.0, 0.0, 0.0, 0.2],
        events=[(4.0, "leg_switch: 0 -> 1 at s = -25.575 m")],
    )
    res = monitor(REPAIRED, run)
    sw = res.slack("switch")
    pt = np.array(certified_bounds(REPAIRED).terminal_set)
    xi = np.array([0.0, 0.2])
    assert (
        res.switches == 1 and sw.value == pytest.approx(1.0 - xi @ pt @ xi) and sw.value < 0 and sw.t == 4.0
    )
    assert "switch" in [s.name for s in res.negative]
    assert list(legs_followed(REPAIRED, run)) == [0, 0, 0, 0, 1]
    # without the controller's event there is no switch to measure
    assert monitor(REPAIRED, _run([1300.0] * 5, x=x, theta=[0.0] * 4 + [0.2])).switches == 0


@pytest.mark.parametrize(
    "why,slack",
    [
        ("past the window, not in T_l and no checked plan of the next leg, x'P_T x = 3.09", -2.09),
        ("from T_l, proved (the certified claims), x'P_T x = 0.75", 0.25),
        ("onto a checked plan of leg 1, x'P_T x = 3.09", None),  # proved another way: no T_l premise
    ],
)
def test_a_switch_the_controller_reports_is_read_as_it_says(why, slack):
    x = [0.0, 50.0, 100.0, 140.0, 160.0]
    run = _run([1300.0] * 5, x=x, events=[(4.0, f"leg_switch: 0 -> 1 at s = -25.575 m ({why})")])
    sw = monitor(REPAIRED, run).slack("switch")
    if slack is None:
        assert sw.samples == 0 and "no switch rests on T_l" in sw.why
    else:
        assert sw.value == pytest.approx(slack) and sw.broken == (slack < 0)


def test_the_tube_reads_gamma_from_the_tightening(monkeypatch):
    """gamma is r_1 of pathfollow.conditions.tightening: a change of the tightening is picked up."""
    from rnmpc_verify.pathfollow import conditions
    from rnmpc_verify.sim import monitor as mod

    base = conditions.tightening
    mod._BOUNDS.clear()
    gamma = certified_bounds(REPAIRED).gamma
    assert gamma == pytest.approx(base(REPAIRED, "structural")[1])
    monkeypatch.setattr(conditions, "tightening", lambda d, r: tuple(3.0 * v for v in base(d, r)))
    mod._BOUNDS.clear()
    try:
        assert certified_bounds(REPAIRED).gamma == pytest.approx(3.0 * gamma)
    finally:
        mod._BOUNDS.clear()


def test_the_paper_formulation_is_not_monitored():
    res = monitor(load_preset(), _run([1300.0] * 3))
    assert not res.applies and res.slacks == () and "paper formulation" in res.reason


def test_every_slack_has_a_unit():
    assert {s.name for s in monitor(REPAIRED, _run([1300.0] * 3)).slacks} == set(SLACKS)


def test_arrival_is_the_time_a_leg_is_left_not_the_loops_disc():
    """pathfollow.progress certifies when each leg is left (its switch), not when the loop's R_d
    disc is met (a corridor wider than R_d need not meet it): a switch after T_0 is a late arrival,
    one before it is not, and the disc's reach times (none here) play no part."""
    cert = certified_bounds(REPAIRED).arrival_times
    assert cert is not None and len(cert) == len(REPAIRED.mission.waypoints)
    n = int(cert[0]) + 12
    x = [16.0 * k for k in range(n)]
    for t_switch, late in ((4.0, False), (float(int(cert[0]) + 10), True)):
        run = _run([1300.0] * n, x=x, events=[(t_switch, "leg_switch: 0 -> 1 at s = -25.575 m")])
        arr = monitor(REPAIRED, run).slack("arrival")
        assert arr.broken == late
        if late:
            assert arr.value == pytest.approx(cert[0] - t_switch) and arr.t == t_switch


UNCHARTED = REPAIRED.replace("world.unknown", {"max_slope_deg": 5.0, "max_height": 10.0})


def test_without_world_unknown_the_cruise_pitch_is_not_measured():
    """No [world.unknown]: the sensing claim is vacuous, so its premise is not measured (nan,
    with the reason), and a pitch far past psi_c breaks nothing."""
    res = monitor(REPAIRED, _run([1300.0] * 4, theta=[0.0, 0.9, 0.9, 0.0]))
    s = res.slack("cruise_pitch")
    assert np.isnan(s.value) and s.samples == 0 and "no [world.unknown]" in s.why
    assert "cruise_pitch" not in {x.name for x in res.negative}


def test_the_cruise_pitch_is_psi_c_less_the_pitch_error_at_every_plant_sample():
    """With [world.unknown]: psi_c (pathfollow.sensing's premise 1, the bound it assumes) less
    |psi|; a sample 1 deg past psi_c is a negative slack at its time, one of the run's samples."""
    import math

    from rnmpc_verify.pathfollow.sensing import cruise_pitch_bound

    psi_c = float(cruise_pitch_bound(UNCHARTED))
    assert math.degrees(psi_c) == pytest.approx(24.2734, abs=1e-3)  # 9.7 deg + the 14.57 deg turn
    b = certified_bounds(UNCHARTED)
    assert b.cruise_pitch == psi_c and b.to_json()["cruise_pitch_deg"] == pytest.approx(math.degrees(psi_c))
    clean = monitor(UNCHARTED, _run([1300.0] * 5, theta=[0.0, 0.1, -0.2, 0.1, 0.0]))
    s = clean.slack("cruise_pitch")
    assert s.value == pytest.approx(math.degrees(psi_c - 0.2)) and s.t == 2.0 and s.samples == 5
    assert not s.broken
    over = psi_c + math.radians(1.0)
    res = monitor(UNCHARTED, _run([1300.0] * 5, theta=[0.0, 0.1, -over, 0.1, 0.0]))
    s = res.slack("cruise_pitch")
    assert s.value == pytest.approx(-1.0) and s.negative == 1 and s.first_negative_t == 2.0
    assert [e for e in res.events() if e.detail.startswith("cruise_pitch") and e.t == 2.0]
