"""Seeded uncharted worlds: inside the class by construction, and seen by the sonar's ray casts
and the clearance (the bumps are the world's seabed)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rnmpc_verify.sim.uncharted import OUTSIDE_FACTOR, draw_bumps, uncharted_world
from rnmpc_verify.sim.world import flat_world


@pytest.mark.parametrize("seed", range(5))
@pytest.mark.parametrize(("slope", "height"), [(5.0, 10.0), (30.0, 40.0), (60.0, 3.0)])
def test_a_draw_stays_inside_its_class(seed: int, slope: float, height: float) -> None:
    chart = flat_world()
    f = draw_bumps(chart.seabed_x, slope, height, seed)
    assert f.max_slope() <= math.tan(math.radians(slope)) * (1 + 1e-12)
    assert float(f.b.min()) >= 0.0 and float(f.b.max()) <= height
    assert float(f.b.max()) >= 0.5 * height * 0.99  # not vacuous: some bump reaches half of H
    same = draw_bumps(chart.seabed_x, slope, height, seed)
    assert np.array_equal(same.b, f.b)  # seeded


def test_just_outside_the_class_the_slope_exceeds_it() -> None:
    chart = flat_world()
    f = draw_bumps(chart.seabed_x, 10.0 * OUTSIDE_FACTOR, 20.0, 3)
    assert f.max_slope() > math.tan(math.radians(10.0))


def test_the_sonar_and_the_clearance_see_the_bumps() -> None:
    chart = flat_world(depth=1450.0)
    f = draw_bumps(chart.seabed_x, 20.0, 60.0, 1, count=1, span=(5000.0, 5000.0))
    world = uncharted_world(chart, f)
    origin = np.array([4900.0, 1400.0])
    beta, step = math.radians(71.54), math.radians(0.28)
    n = int(math.floor(2 * beta / step + 1e-9)) + 1
    plain = chart.fan_cast(origin, beta, step, n, 120.0)
    bumped = world.fan_cast(origin, beta, step, n, 120.0)
    assert np.sum(np.isfinite(bumped)) > np.sum(np.isfinite(plain))  # the bump enters the casts
    assert np.all(bumped[np.isfinite(plain)] <= plain[np.isfinite(plain)] + 1e-9)  # nearer, never farther
    top = np.array([5000.0, 1450.0 - float(f.b.max()) - 5.0])
    assert world.clearance(top, 0.0) < chart.clearance(top, 0.0)
