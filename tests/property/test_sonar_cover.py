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
    if hits.size:
        d = np.array([w.distance(p) for p in hits[:: max(1, len(hits) // 25)]])
        assert np.all(np.abs(d) < 1e-6)
    assert np.all(scan.ranges <= DESIGN.sonar.range)
    for (a, b), c in zip(scan.runs, scan.circles):
        assert b - a >= 2 and np.all(scan.valid[a:b])
        p = scan.points[a:b]
        assert np.all(np.hypot(p[:, 0] - c.x, p[:, 1] - c.z) <= c.radius)


@pytest.mark.xfail(
    strict=True,
    reason="found 2026-12-21 by the property above (dev profile, CI of 72b28d9), not fixed: on seamounts_world(3) "
    "at x = 5836 m, 12 m above the seabed, pitch 0, 214 of 512 valid hits lie 0.7 to 3 m inside a wreck "
    "(World.distance < 0): the beams pass through the wreck to the seabed behind it",
)
def test_the_sonar_does_not_see_through_the_wreck_of_seamounts_world_3():
    w = WORLDS["seamounts"]
    x = 5836.0
    state = np.array([x, float(w.seabed_depth(x)) - 12.0, 0.0])
    scan = MultibeamSonar.from_design(DESIGN, SonarOptions()).scan(w, state)
    d = np.array([w.distance(p) for p in scan.points[scan.valid]])
    assert np.all(np.abs(d) < 1e-6)
