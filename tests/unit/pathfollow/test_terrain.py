"""pathfollow.terrain_clearance: exact distances of each leg's reach to the charted solid, the
verdict at and around an exact tie, and the leg plan over what blocks the paper's legs."""

from __future__ import annotations

import math
from fractions import Fraction as F
from pathlib import Path

import numpy as np
import pytest

from rnmpc_verify.design import load_design
from rnmpc_verify.kernel.margins import settle
from rnmpc_verify.pathfollow import terrain
from rnmpc_verify.pathfollow.terrain import Segment, clearance
from rnmpc_verify.sim.world import World, flat_world, make_world
from rnmpc_verify.theory.condition import ReadingContext

PRESET = Path(__file__).parents[3] / "rnmpc_verify" / "presets" / "tase2024_repaired.toml"
PAPER_LEGS = [[1600.0, 1300.0], [2100.0, 1350.0], [3800.0, 1250.0], [4000.0, 1300.0]]


def repaired():  # noqa: ANN201
    return load_design(str(PRESET))


def seg(a: tuple[float, float], b: tuple[float, float]) -> Segment:
    return Segment(0, (F(a[0]), F(a[1])), (F(b[0]), F(b[1])), a, b)


def d2(world: World, s: Segment) -> F:
    cl = clearance(repaired(), [s], 30.0, world)
    return cl.squared[0]


def test_distances_are_exact_on_known_geometry() -> None:
    flat = flat_world(depth=1450.0)
    assert d2(flat, seg((100.0, 1400.0), (200.0, 1400.0))) == 50**2
    assert d2(flat, seg((100.0, 1350.0), (200.0, 1420.0))) == 30**2  # sloped: its deep end
    assert d2(flat, seg((100.0, 1300.0), (200.0, 1460.0))) == 0  # crosses the seabed
    assert d2(flat, seg((100.0, 1500.0), (200.0, 1500.0))) == 0  # wholly below it
    # beyond the grid the simulator's seabed goes on level (np.interp clamps): into the section
    # under it, wholly outside under it, and above its level extension
    assert d2(flat, seg((-50.0, 1500.0), (50.0, 1500.0))) == 0
    assert d2(flat, seg((-100.0, 1500.0), (-10.0, 1500.0))) == 0
    assert d2(flat, seg((10050.0, 1400.0), (10100.0, 1400.0))) == 50**2
    box = np.array([[0.0, 1000.0], [500.0, 1000.0], [500.0, 1400.0], [0.0, 1400.0]])
    boxed = World("box", flat.seabed_x, flat.seabed_z, polygons=(box,))
    assert d2(boxed, seg((100.0, 1300.0), (200.0, 1300.0))) == 0  # wholly inside a polygon
    assert d2(boxed, seg((540.0, 1300.0), (640.0, 1300.0))) == 40**2  # its vertical side
    assert d2(boxed, seg((530.0, 990.0), (640.0, 960.0))) == 30**2 + 10**2  # its corner


def test_far_solid_is_a_lower_bound_never_an_overstatement() -> None:
    """Beyond rho the distance is capped (not measured): the margin only ever understates."""
    cl = clearance(repaired(), [seg((100.0, 100.0), (200.0, 100.0))], 30.0, flat_world(depth=1450.0))
    assert cl.squared[0] <= 1350**2
    assert cl.squared[0] > F(float(cl.rho)) ** 2


def test_discs_enter_as_their_own_terms() -> None:
    w = flat_world(depth=1450.0, discs=((150.0, 1250.0, 10.0),))
    cl = clearance(repaired(), [seg((100.0, 1300.0), (200.0, 1300.0))], 30.0, w)
    assert cl.discs[0] == ((F(50**2), F(10)),)
    assert float(cl.leg_margins(0)[1]) == pytest.approx(50 - 10 - float(cl.rho), abs=1e-12)


def test_exact_distance_matches_the_world_sampled_along_the_paper_legs() -> None:
    """An independent check: the simulator's own clearance of points along S_l (radius 0)."""
    d = repaired().replace("mission.waypoints", PAPER_LEGS)
    w = make_world(d)
    segs = terrain.leg_segments(d, 30.0, (None, None, None))
    cl = clearance(d, segs, 30.0, w)
    for s, sq in zip(segs, cl.squared, strict=True):
        t = np.linspace(0.0, 1.0, 20001)
        a, b = np.array([float(v) for v in s.a]), np.array([float(v) for v in s.b])
        pts = a + t[:, None] * (b - a)
        sampled = float(np.min(w.clearances(pts, 0.0)))
        exact = math.sqrt(sq)
        step = float(np.linalg.norm(b - a)) / 20000
        if exact < float(cl.rho):  # measured (not capped)
            assert max(sampled, 0.0) >= exact - 1e-6
            assert max(sampled, 0.0) <= exact + step


def test_the_paper_legs_are_blocked_by_the_seamount_and_the_wreck() -> None:
    d = repaired().replace("mission.waypoints", PAPER_LEGS)
    res = terrain.evaluate(d, "structural")
    assert res.verdict == "fails"
    status = {leg["leg"]: leg["status"] for leg in res.values["legs"]}
    assert status == {0: "blocked", 1: "clear", 2: "blocked", 3: "clear"}
    got, how = settle(terrain.exact_margins(d, "structural"))
    assert got == "fails", how


def test_the_repaired_legs_are_clear_and_the_kernel_proves_it() -> None:
    d = repaired()
    res = terrain.evaluate(d, "structural")
    assert res.verdict == "holds"
    assert 0 < res.margin < 10  # the lift keeps a pad, not a guess
    got, how = settle(terrain.exact_margins(d, "structural"))
    assert got == "holds", how


def _tie(dz: str, radius: float = 8.75):  # noqa: ANN202
    """Level legs over the flat seabed at exactly rho (w_bar = 0 and R = 8.75: rho = 65.75 is
    rational and every number a binary float) plus dz."""
    rho = F("30") + F("20") + F(repr(radius)) + F("7")  # e_bar + u_bar dt + R + d_min
    z = float(F("1450") - rho + F(dz))
    d = repaired().replace("world.name", "flat").replace("limits.heave_max", 0.0).replace("formulation.corridor", 30.0)
    d = d.replace("disturbance.amplitude", 0.0).replace("vehicle.collision_radius", radius)
    return d.replace("mission.start", [0.0, z, 0.0]).replace("mission.waypoints", [[1600.0, z], [4000.0, z]])


@pytest.mark.parametrize(("dz", "want"), [("0", "holds"), ("-1e-9", "holds"), ("1e-9", "fails")])
def test_exact_tie_and_its_neighbours(dz: str, want: str) -> None:
    """Clearance exactly rho holds (>=), exactly; 1e-9 m deeper fails; no float decides it."""
    d = _tie(dz)
    res = terrain.evaluate(d, "structural")
    assert res.values["rho"] == 65.75
    assert res.verdict == want
    got, _ = settle(terrain.exact_margins(d, "structural"))
    assert got == want
    if dz == "0":
        assert res.margin == 0.0


def test_a_decimal_tie_is_decided_on_the_floats_the_loop_follows() -> None:
    """R = 8.76: rho = 65.76 exactly, and the legs at z = 1450 - 65.76 as the file says; but the
    float of 1384.24 lies 9.1e-15 m deeper, and that is the leg the vehicle follows: fails."""
    d = _tie("0", radius=8.76)
    assert F(d.mission.waypoints[0][1]) > F("1384.24")
    assert terrain.evaluate(d, "structural").verdict == "fails"
    assert settle(terrain.exact_margins(d, "structural"))[0] == "fails"


def test_a_leg_past_the_grid_is_measured_against_the_level_seabed_there() -> None:
    """A hostile reviewer's design: one leg from x = 10 000 m down to 10 600 m over the flat
    world's level extension (the simulator's seabed beyond the grid), which collides in closed
    loop; the condition must not hold."""
    d = (
        repaired()
        .replace("world.name", "flat")
        .replace("mission.workspace", [[0.0, 11000.0], [0.0, 10000.0]])
        .replace("mission.waypoints", [[10600.0, 1450.0]])
        .replace("mission.start", [10000.0, 1300.0, 0.0])
    )
    res = terrain.evaluate(d, "structural")
    assert res.verdict == "fails", res.values


def test_no_reach_is_claimed_where_the_loop_switches_outside_the_window() -> None:
    """R_d = 95 m > |s_sw|: the loop's waypoint index moves the vehicle to the next leg before
    the certified switching point (measured: it entered leg 1 92 m before its start)."""
    d = repaired().replace("mission.arrival_radius", 95.0)
    res = terrain.evaluate(d, "structural")
    assert res.verdict == "inconclusive" and "arrival radius" in res.values["blocking"]
    assert terrain.exact_margins(d, "structural") is None


def test_no_reach_is_claimed_for_a_leg_the_rule_may_skip() -> None:
    wps = [list(p) for p in repaired().mission.waypoints]
    wps.insert(1, [wps[0][0] + 40.0, wps[0][1] - 10.0])  # a 41 m leg: shorter than its reach
    res = terrain.evaluate(repaired().replace("mission.waypoints", wps), "structural")
    assert res.verdict == "inconclusive", res.values.get("blocking")
    assert "skip" in res.values["blocking"] or "arrival" in res.values["blocking"]


def test_condition_is_registered_for_path_following_designs_only() -> None:
    from rnmpc_verify.theory import registry

    assert "pathfollow.terrain_clearance" in registry.ids("path_following")
    assert "pathfollow.terrain_clearance" not in registry.ids("paper")
    c = registry.get("pathfollow.terrain_clearance")
    assert c.summary(c.evaluate(ReadingContext(repaired(), "structural"))).startswith("holds")


def test_lift_keeps_every_waypoint_and_ramps_by_the_angle() -> None:
    d = repaired().replace("mission.waypoints", PAPER_LEGS)
    wps = terrain.lift_legs(d, 65.86, 15.0, 150.0, (122.0, 152.0), pad=2.0)
    assert wps is not None
    for p in PAPER_LEGS:
        assert tuple(p) in wps
    th = np.degrees(d.replace("mission.waypoints", [list(p) for p in wps]).mission.reference_pitches())
    steps = np.abs(np.diff(th))
    assert np.all((np.abs(steps - 15.0) < 1e-6) | (steps < 20.0))
    assert terrain.lift_legs(d, 65.86, 3.0, 150.0, (122.0, 152.0)) is None  # too shallow to fit


def test_the_reach_uses_the_switching_points_the_controller_uses() -> None:
    """S_l is sized by s_sw(l); a controller switching elsewhere would leave it."""
    from rnmpc_verify.control.pathfollow import path_setup

    d = repaired()
    assert terrain.switch_points(d, "structural") == path_setup(d, "structural").switch_points


def test_the_leg_switch_claims_nothing_where_the_loop_switches_outside_the_window() -> None:
    """R_d = 130 m (> every |s_sw|): the loop leaves the leg before s_sw, where no switch claim speaks."""
    from rnmpc_verify.certify.aggregate import decide_alone
    from rnmpc_verify.pathfollow.conditions import LEG_SWITCH, TERMINAL_INGREDIENTS
    from rnmpc_verify.theory.condition import ReadingContext

    d = repaired().replace("mission.arrival_radius", 130.0)
    ctx = ReadingContext(d, "structural")
    assert LEG_SWITCH.problems(ctx) == TERMINAL_INGREDIENTS.problems(ctx)[:1]  # the invariance claim only
    res = decide_alone(d, "pathfollow.leg_switch", "structural", budget_s=0.5)
    assert res.verdict == "inconclusive"
    assert all("arrival radius" in p["reason"] for p in res.values["pairs"])


def test_the_last_leg_is_length_checked_too() -> None:
    """There is one switching point fewer than legs: the last leg (no switch, s_sw = 0) must be
    longer than its entry reach as well (it was never checked: zip stopped at the points)."""
    from rnmpc_verify.pathfollow.terrain import reach, unbounded

    wps = [list(p) for p in repaired().mission.waypoints]
    wps.append([wps[-1][0] + 12.0, wps[-1][1]])  # a 12 m last leg
    d = repaired().replace("mission.waypoints", wps)
    legs = len(wps)
    sw = tuple(-20.0 for _ in range(legs - 1))
    back = reach(d, 30.0, sw)[-1][0]
    assert back > 12.0  # the entry reach passes the end of the leg
    why = unbounded(d, 30.0, sw)
    assert why is not None and why.startswith(f"leg {legs - 1} ") and "skip" in why, why
    # the same leg, long enough, is bounded
    wps[-1] = [wps[-2][0] + back + 1.0, wps[-2][1]]
    assert unbounded(repaired().replace("mission.waypoints", wps), 30.0, sw) is None
