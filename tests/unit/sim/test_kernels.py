"""The compiled loops (``sim._kernels``) give their numpy twins' answers bit for bit.

Each loop is compared, exactly, with the numpy kernel of ``sim.geometry`` whose per-pair arithmetic
it repeats, on random segments that include zero-length ones, rays parallel to a segment and
points on a segment (the closed loop's trajectories depend on it: tests/unit/sim/test_loop_golden.py).
"""

from __future__ import annotations

import math

import numpy as np

from rnmpc_verify.sim.geometry import (
    _fans_segments,
    _points_distance_pre,
    _rays_segments,
    _segments_points_distance,
    kernels,
)

K = kernels()


def _segments(g: np.random.Generator, m: int) -> tuple[np.ndarray, np.ndarray]:
    a = g.normal(size=(m, 2)) * 100
    b = a + g.normal(size=(m, 2)) * g.choice([0.0, 1.0, 30.0], size=(m, 1))  # some of zero length
    flat = g.uniform(size=m) < 0.2
    b[flat, 1] = a[flat, 1]  # horizontal: parallel to a horizontal ray
    return a, b


def test_points_segments_min_is_the_numpy_min():
    g = np.random.default_rng(11)
    for _ in range(200):
        a, b = _segments(g, int(g.integers(1, 60)))
        e = b - a
        ee = np.einsum("ij,ij->i", e, e)
        p = g.normal(size=(int(g.integers(1, 25)), 2)) * 100
        p[0] = a[0] + 0.5 * e[0]  # a point on a segment
        j0 = int(g.integers(0, a.shape[0]))
        j1 = int(g.integers(j0 + 1, a.shape[0] + 1))
        want = _points_distance_pre(a[j0:j1], e[j0:j1], ee[j0:j1], p).min(axis=1)
        got = K.points_segments_min(
            a[:, 0].copy(), a[:, 1].copy(), e[:, 0].copy(), e[:, 1].copy(), ee, j0, j1, p[:, 0].copy(), p[:, 1].copy()
        )
        assert got.tobytes() == want.tobytes()


def test_segments_points_distance_is_the_numpy_distance():
    g = np.random.default_rng(12)
    a, b = _segments(g, 20_000)
    p = g.normal(size=(20_000, 2)) * 100
    want = _segments_points_distance(a, b, p)
    got = K.segments_points_distance(*(np.ascontiguousarray(v) for v in (*a.T, *b.T, *p.T)))
    assert got.tobytes() == want.tobytes()


def test_rays_segments_min_is_the_numpy_first_hit():
    g = np.random.default_rng(13)
    for _ in range(200):
        a, b = _segments(g, int(g.integers(1, 60)))
        n = int(g.integers(1, 25))
        o = g.normal(size=(n, 2)) * 100
        ang = g.uniform(-math.pi, math.pi, n)
        ang[0] = 0.0  # horizontal: parallel to the horizontal segments
        d = np.column_stack([np.cos(ang), np.sin(ang)])
        j0 = int(g.integers(0, a.shape[0]))
        j1 = int(g.integers(j0 + 1, a.shape[0] + 1))
        want = _rays_segments(o, d, a[j0:j1], b[j0:j1])
        got = K.rays_segments_min(
            *(np.ascontiguousarray(v) for v in (*a.T, *b.T)), j0, j1, *(np.ascontiguousarray(v) for v in (*o.T, *d.T))
        )
        assert got.tobytes() == want.tobytes()


def test_fans_segments_min_is_the_numpy_fan_cast():
    """World._fans_hits (the compiled pair loop) against _fans_segments, on the fans of a world."""
    from rnmpc_verify.sim.world import tase2024_world

    w = tase2024_world(0)
    g = np.random.default_rng(14)
    step, count, rng = math.radians(0.28), 512, 120.0
    for _ in range(40):
        m = int(g.integers(1, 6))
        org = np.column_stack([g.uniform(3150, 3450, m), g.uniform(1220, 1290, m)])
        first = g.uniform(-0.5, 0.5, m) + math.radians(71.54)
        idx = np.concatenate([np.arange(w._cache["seg_a"].shape[0] - 40, w._cache["seg_a"].shape[0])]
                             + [np.arange(1550, 1750)] * 1)
        idx = np.tile(idx, m)
        io = np.repeat(np.arange(m), idx.size // m)
        a, b = w._cache["seg_a"][idx], w._cache["seg_b"][idx]
        near = _segments_points_distance(a, b, org[io]) <= rng
        want = _fans_segments(org, first, step, count, a[near], b[near], io[near])
        got = w._fans_hits(org, first, step, count, rng, idx, io)
        assert np.isfinite(want).any()
        assert got.tobytes() == want.tobytes()


def test_greedy_containers_is_the_pairwise_loop():
    """The greedy pass keeps what the loop over math.hypot kept, touching circles included."""
    g = np.random.default_rng(15)
    for t in range(300):
        n = int(g.integers(1, 40))
        c = np.column_stack([g.uniform(0, 100, n), g.uniform(0, 100, n), g.uniform(0.1, 30, n)])
        if t % 2:  # internally tangent: the containment test at equality, decided by math.hypot
            for i in range(1, n):
                j, ang = int(g.integers(0, i)), g.uniform(0, 6.3)
                r = c[j, 2] * g.uniform(0, 1)
                c[i] = (c[j, 0] + (c[j, 2] - r) * math.cos(ang), c[j, 1] + (c[j, 2] - r) * math.sin(ang), r)
        c = c[np.argsort(-c[:, 2], kind="stable")]
        kept: list[int] = []
        for i in range(n):
            if not any(math.hypot(c[i, 0] - c[j, 0], c[i, 1] - c[j, 1]) + c[i, 2] <= c[j, 2] for j in kept):
                kept.append(i)
        got = K.greedy_containers(c[:, 0].copy(), c[:, 1].copy(), c[:, 2].copy())
        assert np.flatnonzero(got).tolist() == kept
