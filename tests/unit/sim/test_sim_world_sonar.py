"""World geometry and the multibeam sonar against analytic answers (flat seabed, a disc)."""

import math

import numpy as np
import pytest

from rnmpc_verify.control.base import Circle
from rnmpc_verify.design import load_preset
from rnmpc_verify.errors import SimulationError
from rnmpc_verify.sim.sonar import (MultibeamSonar, ObstacleMemory, SonarOptions, circle_clearance,
                                    covering_circle, obstacle_runs)
from rnmpc_verify.sim.world import World, flat_world, make_world, tase2024_world

DESIGN = load_preset()
SONAR = MultibeamSonar.from_design(DESIGN)


def test_preset_sonar_has_512_beams_top_to_bottom():
    assert SONAR.beam_count == 512
    assert SONAR.angles[0] == pytest.approx(DESIGN.sonar.half_swath)
    assert np.all(np.diff(SONAR.angles) < 0)          # beam 0 on top (24a)


@pytest.mark.parametrize("theta", [0.0, 0.3, -0.4])
def test_flat_seabed_ranges_are_exact(theta):
    depth, z0 = 1400.0, 1330.0
    world = flat_world(depth)
    state = np.array([500.0, z0, theta])
    scan = SONAR.scan(world, state)
    head = np.array([500 + 5.2 * math.cos(theta), z0 - 5.2 * math.sin(theta)])
    alpha = theta + SONAR.angles
    down = -np.sin(alpha)                        # z component of each beam direction
    with np.errstate(divide="ignore"):
        exact = np.where(down > 0, (depth - head[1]) / down, np.inf)
    expect_valid = exact < DESIGN.sonar.range
    assert np.array_equal(scan.valid, expect_valid)
    assert expect_valid.sum() > 10
    np.testing.assert_allclose(scan.ranges[expect_valid], exact[expect_valid], rtol=0, atol=1e-9)
    assert np.all(scan.ranges[~expect_valid] == DESIGN.sonar.range)     # "no return" = max range
    np.testing.assert_allclose(scan.points[expect_valid, 1], depth, atol=1e-9)


def test_disc_ranges_are_exact():
    cx, cz, r = 600.0, 1300.0, 20.0
    world = World("disc", np.array([0.0, 10000.0]), np.array([5000.0, 5000.0]), discs=((cx, cz, r),))
    state = np.array([520.0, 1300.0, 0.0])
    scan = SONAR.scan(world, state)
    o = SONAR.head(state)
    a = SONAR.angles
    d = np.column_stack([np.cos(a), -np.sin(a)])
    b = d @ (np.array([cx, cz]) - o)
    c = float((np.array([cx, cz]) - o) @ (np.array([cx, cz]) - o)) - r * r
    disc = b * b - c
    hit = (disc >= 0) & (b - np.sqrt(np.maximum(disc, 0)) < 120)
    exact = b - np.sqrt(np.maximum(disc, 0))
    assert np.array_equal(scan.valid, hit)
    np.testing.assert_allclose(scan.ranges[hit], exact[hit], atol=1e-9)
    # every hit point lies on the circle
    np.testing.assert_allclose(np.hypot(*(scan.points[hit] - [cx, cz]).T), r, atol=1e-9)
    # one run, one circle that covers every hit
    assert len(scan.runs) == 1 and len(scan.circles) == 1
    circ = scan.circles[0]
    assert np.all(np.hypot(*(scan.points[hit] - [circ.x, circ.z]).T) <= circ.radius)


def test_fan_cast_agrees_with_general_ray_cast_on_the_paper_world():
    world = tase2024_world()
    for st in [(600, 1250, 0.2), (3150, 1265, 0.1), (3250, 1240, 0.0), (3300, 1255, -0.5)]:
        st = np.array(st, float)
        o = SONAR.head(st)
        r1 = world.fan_cast(o, st[2] + SONAR.half_swath, SONAR.beam_step, 512, 120.0)
        r2 = world.ray_cast(o, SONAR.directions(st[2]), 120.0)
        assert np.array_equal(np.isfinite(r1), np.isfinite(r2))
        f = np.isfinite(r1)
        assert f.sum() > 50
        np.testing.assert_allclose(r1[f], r2[f], atol=1e-9)


def test_clearance_and_altimeter_on_flat_seabed():
    world = flat_world(1400.0)
    assert world.clearance(np.array([100.0, 1300.0, 0.3]), 8.76) == pytest.approx(100 - 8.76)
    assert world.clearance(np.array([100.0, 1410.0, 0.0]), 8.76) == pytest.approx(-10 - 8.76)
    th = 0.4
    assert world.altimeter(np.array([100.0, 1300.0, th])) == pytest.approx(100 / math.cos(th))
    assert world.altimeter(np.array([100.0, 100.0, 0.0]), max_range=500) is None


def test_clearance_to_disc_and_wreck():
    world = World("disc", np.array([0.0, 10000.0]), np.array([5000.0, 5000.0]), discs=((600, 1300, 20),))
    assert world.clearance(np.array([600.0, 1250.0, 0.0]), 8.76) == pytest.approx(30 - 8.76)
    w = tase2024_world()
    wreck = w.polygons[0]
    top = wreck[:, 1].min()
    xs = wreck[wreck[:, 1] == top, 0]
    x_mid = float(xs.mean())
    assert w.clearance(np.array([x_mid, top - 40.0, 0.0]), 0.0) == pytest.approx(40.0)
    assert w.distance(np.array([x_mid, top + 1.0])) < 0          # inside the wreck


def test_paper_world_requires_climbing_and_keeps_waypoints_clear():
    w = make_world(DESIGN)
    R, dmin = DESIGN.vehicle.collision_radius, DESIGN.mpc.safe_distance
    start = np.array(DESIGN.mission.start)
    pts = [start[:2], *map(np.array, DESIGN.mission.waypoints)]
    for p in pts:
        assert w.distance(p) > R + dmin + 50                    # every waypoint well clear
    # straight legs: leg 1 (start->wp1) and leg 3 (wp2->wp3) run into solid
    for a, b in ((pts[0], pts[1]), (pts[2], pts[3])):
        s = np.linspace(0, 1, 2001)
        seg = a + s[:, None] * (b - a)
        assert min(w.distance(q) for q in seg) < R + dmin
    assert w.polygons and float(w.seabed_z.min()) > 0


def test_world_rejects_obstacle_at_surface():
    x = np.array([0.0, 10.0, 20.0])
    with pytest.raises(SimulationError, match="surface"):
        World("bad", x, np.array([10.0, -1.0, 10.0]))


def test_runs_need_two_beams_and_split_at_gaps():
    valid = np.array([0, 1, 0, 1, 1, 1, 0, 1, 1], bool)
    pts = np.zeros((9, 2))
    pts[:, 0] = np.arange(9.0)
    pts[5, 0] = 100.0                                            # a jump inside the second run
    runs = obstacle_runs(valid, pts, SonarOptions(split_distance=None))
    assert runs == ((3, 6), (7, 9))                              # single beam 1 ignored
    runs = obstacle_runs(valid, pts, SonarOptions(split_distance=10.0))
    assert runs == ((3, 5), (7, 9))                              # (5, 6) is a single beam: dropped


def test_covering_circle_equations_26_to_29():
    # (26): level ends -> midpoint centre
    c = covering_circle(np.array([[0.0, 10.0], [4.0, 10.0]]))
    assert (c.x, c.z, c.radius) == (2.0, 10.0, 2.0)
    # (27)-(28): centre below the shallower end, equidistant from both ends
    p = np.array([[0.0, 0.0], [3.0, 2.0], [4.0, 4.0]])
    c = covering_circle(p)
    assert c.x == 0.0
    assert math.hypot(c.x - 0, c.z - 0) == pytest.approx(math.hypot(c.x - 4, c.z - 4))
    assert c.z == pytest.approx(4.0)
    assert c.radius == pytest.approx(4.0)
    q = np.array([[4.0, 4.0], [1.0, 1.0], [0.0, 0.0]])          # reversed order: same circle
    assert covering_circle(q) == c


def test_circle_clearance_is_centre_distance_minus_radii():
    assert circle_clearance(np.array([0.0, 0.0]), 8.76, Circle(30.0, 40.0, 10.0)) == pytest.approx(50 - 18.76)


def test_memory_keeps_circles_for_memory_time_and_prunes():
    world = tase2024_world()
    mem = ObstacleMemory(SonarOptions(memory_time=2.0, max_circles=3))
    s = SONAR.scan(world, np.array([3250.0, 1240.0, 0.0]), t=0.0)
    assert s.circles
    mem.add(s)
    got = mem.circles_for(1.0, np.array([3250.0, 1240.0, 0.0]), 8.76)
    assert 0 < len(got) <= 3
    assert mem.circles_for(5.0, np.array([3250.0, 1240.0, 0.0]), 8.76) == ()
    none = ObstacleMemory(SonarOptions(memory="none"))
    none.add(s)
    assert none.circles_for(0.0, np.array([3250.0, 1240.0, 0.0]), 8.76)
    assert none.circles_for(1.0, np.array([3250.0, 1240.0, 0.0]), 8.76) == ()


def test_named_worlds_build_and_stay_below_the_surface():
    for name in ("tase2024", "flat", "seamounts"):
        w = make_world(DESIGN.replace("world.name", name))
        assert w.name == name and float(w.seabed_z.min()) > 0
        assert all(float(p[:, 1].min()) > 0 for p in w.polygons)
    a = make_world(DESIGN.replace("world.name", "seamounts"))
    b = make_world(DESIGN.replace("world.name", "seamounts").replace("world.seed", 1))
    assert not np.array_equal(a.seabed_z, b.seabed_z)


def test_max_circle_radius_bisects_large_circles():
    world = tase2024_world()
    state = np.array([600.0, 1250.0, 0.2])
    big = MultibeamSonar.from_design(DESIGN, SonarOptions(max_circle_radius=None)).scan(world, state)
    small = MultibeamSonar.from_design(DESIGN, SonarOptions(max_circle_radius=30.0)).scan(world, state)
    assert max(c.radius for c in big.circles) > 30.0
    assert len(small.circles) > len(big.circles)
    # a circle may exceed the limit only when its run can no longer be halved (< 4 beams)
    for (a, b), c in zip(small.runs, small.circles):
        assert c.radius <= 30.0 or b - a < 4
