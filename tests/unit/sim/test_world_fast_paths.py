"""The fast geometry paths give the general code's answers (to 1e-12; in practice bit for bit).

``World.altimeter`` marches the seabed segment by segment from under the vehicle instead of
casting the ray against every segment in reach (``World.ray_cast``, kept as the general path);
``World.distance`` reads stacked seabed segments built once. Both are checked here against the
general computations on random states, grid-aligned positions, level pitch and steep pitch,
with and without wrecks and discs.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from rnmpc_verify.sim.world import flat_world, seamounts_world, tase2024_world

WORLDS = {
    "tase2024": lambda: tase2024_world(0),
    "seamounts": lambda: seamounts_world(3),
    "flat+discs": lambda: flat_world(discs=((500.0, 1400.0, 20.0), (2500.0, 1300.0, 40.0))),
}


def _states(n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    s = np.column_stack([rng.uniform(0, 10_000, n), rng.uniform(900, 1460, n), rng.uniform(-1.5, 1.5, n)])
    s[: n // 10, 2] = 0.0                                   # vertical rays
    s[n // 10: n // 5, 0] = np.round(s[n // 10: n // 5, 0] / 2.0) * 2.0   # on grid points
    return s


def _close(a: float | None, b: float | None) -> bool:
    if a is None or b is None:
        return a is b
    return math.isclose(a, b, rel_tol=1e-12, abs_tol=1e-12)


@pytest.mark.parametrize("name", sorted(WORLDS))
def test_altimeter_equals_the_general_ray_cast(name):
    w = WORLDS[name]()
    for x, z, th in _states(800, 1):
        for rng in (1000.0, 120.0, 25.0):
            r = w.ray_cast(np.array([x, z]), np.array([[math.sin(th), math.cos(th)]]), rng)[0]
            ref = None if not np.isfinite(r) else float(r)
            assert _close(w.altimeter(np.array([x, z, th]), rng), ref), (x, z, th, rng)


def _distance_brute(w, p: np.ndarray) -> float:
    """Signed distance over every seabed segment, polygon and disc (no pruning)."""
    from rnmpc_verify.sim import world as W

    a = np.column_stack([w.seabed_x[:-1], w.seabed_z[:-1]])
    b = np.column_stack([w.seabed_x[1:], w.seabed_z[1:]])
    d = float(np.min(W._segment_point_distance(a, b, p)))
    best = d if float(w.seabed_depth(p[0])) - p[1] >= 0 else -d
    for poly in w.polygons:
        dp = float(np.min(W._segment_point_distance(poly, np.roll(poly, -1, axis=0), p)))
        best = min(best, -dp if W._inside_polygon(poly, p[0], p[1]) else dp)
    for cx, cz, r in w.discs:
        best = min(best, math.hypot(p[0] - cx, p[1] - cz) - r)
    return best


@pytest.mark.parametrize("name", sorted(WORLDS))
def test_distance_equals_the_unpruned_computation(name):
    w = WORLDS[name]()
    for x, z, _ in _states(400, 2):
        p = np.array([x, z])
        assert _close(w.distance(p), _distance_brute(w, p)), (x, z)


def test_altimeter_sees_a_wreck_before_the_seabed():
    w = tase2024_world(0)
    poly = w.polygons[0]
    x = float(poly[:, 0].mean())
    top = float(poly[:, 1].min())
    a = w.altimeter(np.array([x, top - 30.0, 0.0]))
    assert a is not None and a < float(w.seabed_depth(x)) - (top - 30.0) - 1.0


@pytest.mark.parametrize("name", sorted(WORLDS))
@pytest.mark.parametrize("rng", [1000.0, 25.0])
def test_batched_clearance_and_altimeter_equal_the_per_point_queries_bit_for_bit(name, rng):
    """The closed loop calls ``clearances``/``altimeters`` once per control interval; each number
    must be the per-point query's, exactly (the loop golden depends on it)."""
    w = WORLDS[name]()
    s = _states(600, 3)
    # control-interval-like batches (20 nearby states) and scattered ones
    near = s[:30, None, :] + np.linspace(0.0, 19.0, 20)[None, :, None] * np.array([1.0, 0.05, 0.0])
    for batch in [*near, *np.array_split(s, 12)]:
        c = w.clearances(batch, 8.76)
        a = w.altimeters(batch, rng)
        for k, st in enumerate(batch):
            assert c[k] == w.clearance(st, 8.76), st
            one = w.altimeter(st, rng)
            assert (np.isnan(a[k]) and one is None) or a[k] == one, st


def test_prune_circles_keeps_the_same_circles_as_the_pairwise_loop():
    """The containment matrix decides as the loop it replaced, including touching circles."""
    from rnmpc_verify.control.base import Circle
    from rnmpc_verify.sim.sonar import prune_circles

    def loop(pool, state, radius, mx):
        arr = np.unique(np.array([(c.x, c.z, c.radius) for c in pool]), axis=0)
        arr = arr[np.argsort(-arr[:, 2], kind="stable")]
        kept: list = []
        for c in arr:
            if not any(math.hypot(c[0] - k[0], c[1] - k[1]) + c[2] <= k[2] for k in kept):
                kept.append(c)
        k = np.array(kept)
        gap = np.hypot(k[:, 0] - state[0], k[:, 1] - state[1]) - k[:, 2] - radius
        return tuple(Circle(*map(float, k[i])) for i in np.argsort(gap, kind="stable")[:mx])

    g = np.random.default_rng(1)
    for t in range(400):
        n = int(g.integers(1, 40))
        c = np.column_stack([g.uniform(0, 100, n), g.uniform(0, 100, n), g.uniform(0.1, 30, n)])
        if t % 2:  # internally tangent circles: the containment test at equality
            for i in range(1, n):
                j, ang = int(g.integers(0, i)), g.uniform(0, 6.3)
                r = c[j, 2] * g.uniform(0, 1)
                c[i] = (c[j, 0] + (c[j, 2] - r) * math.cos(ang), c[j, 1] + (c[j, 2] - r) * math.sin(ang), r)
        pool = [Circle(*map(float, r)) for r in np.vstack([c, c[: n // 3]])]
        st = g.uniform(0, 100, 3)
        assert prune_circles(pool, st, 8.0, 8) == loop(pool, st, 8.0, 8)
