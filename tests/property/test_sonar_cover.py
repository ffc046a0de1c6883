"""Property tests of the sonar's obstacle circles (Eqs. 26-29) and of the ray casts."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from rnmpc_verify.design import load_preset
from rnmpc_verify.sim.sonar import MultibeamSonar, SonarOptions, covering_circle
from rnmpc_verify.sim.world import seamounts_world, tase2024_world

DESIGN = load_preset()
WORLDS = {"tase2024": tase2024_world(0), "seamounts": seamounts_world(3)}

coord = st.floats(-5000.0, 5000.0, allow_nan=False, allow_infinity=False)
point_runs = st.lists(st.tuples(coord, coord), min_size=2, max_size=60).map(np.array)


@given(point_runs)
def test_covering_circle_contains_every_point(points):
    """Property: the circle of Eqs. (26)-(29) contains every point of its run, whatever the run."""
    c = covering_circle(points)
    assert np.all(np.hypot(points[:, 0] - c.x, points[:, 1] - c.z) <= c.radius)
    # the centre sits below/above the shallower end point (27) or at the level midpoint (26)
    (xa, za), (xe, ze) = points[0], points[-1]
    assert c.x in (xa, xe, 0.5 * (xa + xe))


@given(
    world=st.sampled_from(sorted(WORLDS)),
    x=st.floats(150.0, 9800.0),
    altitude=st.floats(12.0, 110.0),
    theta=st.floats(-math.pi / 4, math.pi / 4),
    split=st.sampled_from([None, 10.0]),
    max_r=st.sampled_from([None, 40.0]),
)
def test_scan_circles_cover_their_hits_and_hits_lie_on_the_solid(world, x, altitude, theta, split, max_r):
    """Property: in any pose above the seabed, every valid hit lies on the solid's boundary, and
    every run's circle contains all hit points of that run."""
    w = WORLDS[world]
    z = float(w.seabed_depth(x)) - altitude
    state = np.array([x, z, theta])
    if w.distance(state[:2]) <= 1.0:
        state[1] -= 60.0  # above a wreck: lift clear (constructive, no assume)
    sonar = MultibeamSonar.from_design(DESIGN, SonarOptions(split_distance=split, max_circle_radius=max_r))
    scan = sonar.scan(w, state)
    hits = scan.points[scan.valid]
    if w.distance(sonar.head(state)) < 0:  # the head (l_B ahead) is in solid: every range is 0
        assert np.all(scan.ranges == 0.0)
    elif hits.size:
        d = np.array([w.distance(p) for p in hits[:: max(1, len(hits) // 25)]])
        assert np.all(np.abs(d) < 1e-6)
    assert np.all(scan.ranges <= DESIGN.sonar.range)
    for (a, b), c in zip(scan.runs, scan.circles):
        assert b - a >= 2 and np.all(scan.valid[a:b])
        p = scan.points[a:b]
        assert np.all(np.hypot(p[:, 0] - c.x, p[:, 1] - c.z) <= c.radius)


def test_a_head_inside_a_wreck_reads_zero_and_never_the_seabed_through_it():
    """Regression (seamounts_world(3), x = 5836 m, 12 m up, pitch 0): the vehicle's centre is
    4.5 m clear of a wreck but the sonar head, l_B ahead, is 0.7 m inside it. The beams used to
    leave through the wreck's sunk keel and report the seabed under it, 214 of 512 hits up to 3 m
    inside the solid. A ray that starts in solid reads 0, as below the seabed; every cast path
    (one fan, batched fans, rays, altimeters) agrees."""
    w = WORLDS["seamounts"]
    x = 5836.0
    state = np.array([x, float(w.seabed_depth(x)) - 12.0, 0.0])
    sonar = MultibeamSonar.from_design(DESIGN, SonarOptions())
    head = sonar.head(state)
    assert w.distance(state[:2]) > 4.0 and w.distance(head) < -0.5
    assert np.all(sonar.scan(w, state).ranges == 0.0)
    lifted = state + [0.0, -30.0, 0.0]
    both = sonar.scans(w, np.array([state, lifted]), [0.0, 0.0])
    assert np.all(both[0].ranges == 0.0)
    np.testing.assert_array_equal(both[1].ranges, sonar.scan(w, lifted).ranges)
    assert np.all(w.ray_cast(head, np.array([[0.0, 1.0], [1.0, 0.0]]), 100.0) == 0.0)
    assert w.altimeter(np.array([*head, 0.0])) == 0.0
    np.testing.assert_array_equal(w.altimeters(np.array([[*head, 0.0], [*head, 0.3]])), [0.0, 0.0])
    # outside the wreck every valid hit lies on the solid's boundary
    scan = sonar.scan(w, lifted)
    d = np.array([w.distance(p) for p in scan.points[scan.valid]])
    assert d.size and np.all(np.abs(d) < 1e-6)


@pytest.mark.parametrize("world", sorted(WORLDS))
def test_around_every_wreck_the_sonar_reads_the_boundary_or_zero(world: str) -> None:
    """A grid of sonar heads around and inside every wreck (the cases a random pose rarely
    draws): a head in water reads only points on the solid's boundary, batched fans the same as
    one fan; a head in solid reads 0 on every beam."""
    w = WORLDS[world]
    sonar = MultibeamSonar.from_design(DESIGN, SonarOptions())
    lb = float(DESIGN.vehicle.sonar_offset)
    for poly in w.polygons:
        x0, x1 = float(poly[:, 0].min()) - 15.0, float(poly[:, 0].max()) + 15.0
        z0 = float(poly[:, 1].min()) - 15.0
        states = []
        for hx in np.linspace(x0, x1, 7):
            bed = float(w.seabed_depth(hx))
            for hz in np.linspace(z0, bed - 0.5, 5):
                for th in (-0.3, 0.0, 0.3):
                    states.append([hx - lb * math.cos(th), hz + lb * math.sin(th), th])
        states = np.array(states)
        batched = sonar.scans(w, states, [0.0] * len(states))
        for st, got in zip(states, batched, strict=True):
            one = sonar.scan(w, st)
            np.testing.assert_array_equal(got.ranges, one.ranges)
            head = sonar.head(st)
            if w.distance(head) < 0:
                assert np.all(one.ranges == 0.0), st
                continue
            pts = one.points[one.valid]
            d = np.array([w.distance(p) for p in pts[:: max(1, len(pts) // 40)]])
            assert np.all(np.abs(d) < 1e-6), (st, d.min(), d.max())
