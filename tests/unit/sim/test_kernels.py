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


def test_clearances_seabed_part_is_the_numpy_min():
    """The compiled clearance's seabed part (no polygon) is the numpy min, signed by the gap."""
    g = np.random.default_rng(11)
    none_i, none_f = np.zeros(0, np.int64), np.zeros((0, 4))
    for _ in range(200):
        a, b = _segments(g, int(g.integers(1, 60)))
        e = b - a
        ee = np.einsum("ij,ij->i", e, e)
        p = g.normal(size=(int(g.integers(1, 25)), 2)) * 100
        p[0] = a[0] + 0.5 * e[0]  # a point on a segment
        gap = g.normal(size=p.shape[0]) * 50
        j0 = int(g.integers(0, a.shape[0]))
        j1 = int(g.integers(j0 + 1, a.shape[0] + 1))
        d = _points_distance_pre(a[j0:j1], e[j0:j1], ee[j0:j1], p).min(axis=1)
        want = np.where(gap >= 0, d, -d)
        cols = [np.ascontiguousarray(v) for v in (a[:, 0], a[:, 1], e[:, 0], e[:, 1], ee)]
        got = K.clearances(p[:, 0].copy(), p[:, 1].copy(), gap, j0, j1, *cols,
                           *[np.zeros(0)] * 4, none_i, none_i, none_f)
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


def test_compiled_field_is_the_lambdified_model():
    """The compiled x_dot of Eq. (2) is model.continuous() lambdified, bit for bit."""
    from rnmpc_verify.sim._kernels import _field
    from rnmpc_verify.sim.plant import _scalar_field

    f = _scalar_field()
    g = np.random.default_rng(16)
    for th, u, q, w in g.normal(size=(5000, 4)) * [1.0, 10.0, 0.1, 2.0]:
        assert tuple(_field(th, u, q, w)) == tuple(f(0.0, 0.0, th, u, q, w))


def test_rk4_held_is_the_held_step_chain():
    from rnmpc_verify.sim.plant import _held_step, _scalar_field

    f = _scalar_field()
    g = np.random.default_rng(17)
    for _ in range(50):
        x = (float(g.uniform(0, 5000)), float(g.uniform(900, 1400)), float(g.uniform(-0.6, 0.6)))
        u = (float(g.uniform(0, 20)), float(g.uniform(-0.1, 0.1)))
        n = int(g.integers(1, 30))
        hs, ws, emit = g.uniform(0.001, 0.05, n), g.uniform(-2, 2, n), g.uniform(size=n) < 0.6
        emit[-1] = True
        want, s = [], x
        for h, w, e in zip(hs, ws, emit, strict=True):
            s = _held_step(f, *s, *u, float(w), float(h))
            if e:
                want.append(s)
        got = K.rk4_held(*x, *u, hs, ws, emit)
        assert [tuple(r) for r in got.tolist()] == want


def test_numpys_transcendentals_are_the_kernels():
    """The kernels take cos, sin and arctan2 from libm, as numpy does with its loops capped at AVX2
    (rnmpc_verify._numerics; on an AVX-512 CPU the uncapped arctan2 is SVML's): were that to change,
    the trajectories would no longer be the same bits as the numpy code's, and this says so."""
    from numba import njit

    @njit
    def libm(a, b):
        c, s, t = np.empty(a.size), np.empty(a.size), np.empty(a.size)
        for i in range(a.size):
            c[i], s[i], t[i] = math.cos(a[i]), math.sin(a[i]), math.atan2(a[i], b[i])
        return c, s, t

    g = np.random.default_rng(18)
    a, b = g.uniform(-4, 4, 200_000), g.uniform(-2000, 2000, 200_000)
    c, s, t = libm(a, b)
    assert c.tobytes() == np.cos(a).tobytes()
    assert s.tobytes() == np.sin(a).tobytes()
    assert t.tobytes() == np.arctan2(a, b).tobytes()


def test_fan_runs_circles_are_the_numpy_runs_and_circles():
    """Runs, splits and covering circles (Eqs. 26-29) of random fans, level runs included."""
    from rnmpc_verify.sim.sonar import SonarOptions, _covering_circle, _fan_runs

    g = np.random.default_rng(19)
    for t in range(200):
        m, n = int(g.integers(1, 6)), int(g.integers(1, 80))
        valid = g.uniform(size=(m, n)) < g.uniform(0.3, 1.0)
        pts = np.cumsum(g.normal(size=(m, n, 2)) * g.choice([1.0, 8.0], size=(m, n, 1)), axis=1) + 1000.0
        if t % 3 == 0:
            pts[..., 1] = 1200.0  # level: Eq. (26)
        pts[~valid] = np.nan
        opt = SonarOptions(split_distance=None if t % 4 == 1 else 10.0)
        want_runs = _fan_runs(valid, pts, opt)
        want = [(f, a, b, _covering_circle(pts[f, a:b], opt.level_tol))
                for f, runs in enumerate(want_runs) for a, b in runs]
        split = -1.0 if opt.split_distance is None else opt.split_distance
        rr, cc = K.fan_runs_circles(valid, pts, split, opt.level_tol, 2.0)
        got = [(f, a, b, (x, z, r)) for (f, a, b), (x, z, r) in zip(rr.tolist(), cc.tolist(), strict=True)]
        assert [(f, a, b, (c.x, c.z, c.radius)) for f, a, b, c in want] == got
