"""Vectorised geometry kernels of :mod:`.world`: rays against segments and discs, point-segment
distances, the seabed march of the altimeter, point in polygon (exact float arithmetic, no tolerance
beyond what each docstring states). The closed loop runs their compiled twins (:func:`kernels`,
the same bits); these stay the reference, and the path of worlds with discs."""

from __future__ import annotations

import math
from types import ModuleType

import numpy as np

_KERNELS: list[ModuleType] = []


def kernels() -> ModuleType:
    """The compiled loops of :mod:`._kernels` (numba), imported on first use."""
    if not _KERNELS:
        from . import _kernels

        _KERNELS.append(_kernels)
    return _KERNELS[0]


def _ray_segments(o: np.ndarray, d: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """First hit distance of rays o + t d (n rays) on segments [a_j, b_j] (m segments)."""
    ex = b[:, 0] - a[:, 0]
    ez = b[:, 1] - a[:, 1]
    rx = a[:, 0] - o[0]
    rz = a[:, 1] - o[1]
    dx = d[:, 0:1]
    dz = d[:, 1:2]
    denom = dx * ez - dz * ex  # cross(d, e), (n, m)
    num_t = rx * ez - rz * ex  # cross(r, e), (m,)
    num_s = rx * dz - rz * dx  # cross(r, d), (n, m)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = num_t / denom
        s = num_s / denom
    ok = (denom != 0) & (t >= 0) & (s >= 0) & (s <= 1)
    t = np.where(ok, t, np.inf)
    return t.min(axis=1) if t.shape[1] else np.full(d.shape[0], np.inf)


def _fan_segments(
    o: np.ndarray, first: float, step: float, count: int, a: np.ndarray, b: np.ndarray
) -> np.ndarray:
    """First hit distance of each fan beam on segments [a_j, b_j], testing only the beam pairs
    whose angle lies in the angular interval the segment subtends (exact test on each pair)."""
    pa = np.arctan2(o[1] - a[:, 1], a[:, 0] - o[0])  # angle in the pitch convention
    pb = np.arctan2(o[1] - b[:, 1], b[:, 0] - o[0])
    lo, hi = np.minimum(pa, pb), np.maximum(pa, pb)
    wraps = hi - lo > np.pi  # straddles the branch cut: test every beam
    ilo = np.where(wraps, 0, np.floor((first - hi) / step) - 1)
    ihi = np.where(wraps, count - 1, np.ceil((first - lo) / step) + 1)
    ilo = np.clip(ilo, 0, count - 1).astype(np.int64)
    ihi = np.clip(ihi, -1, count - 1).astype(np.int64)
    cnt = np.maximum(ihi - ilo + 1, 0)
    total = int(cnt.sum())
    best = np.full(count, np.inf)
    if total == 0:
        return best
    seg = np.repeat(np.arange(a.shape[0]), cnt)
    offs = np.arange(total) - np.repeat(np.cumsum(cnt) - cnt, cnt)
    beam = ilo[seg] + offs
    ang = first - step * beam
    dx, dz = np.cos(ang), -np.sin(ang)
    ex = b[seg, 0] - a[seg, 0]
    ez = b[seg, 1] - a[seg, 1]
    rx = a[seg, 0] - o[0]
    rz = a[seg, 1] - o[1]
    denom = dx * ez - dz * ex
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (rx * ez - rz * ex) / denom
        s = (rx * dz - rz * dx) / denom
    ok = (denom != 0) & (t >= 0) & (s >= 0) & (s <= 1)
    np.minimum.at(best, beam[ok], t[ok])
    return best


def _fans_segments(
    o: np.ndarray, first: np.ndarray, step: float, count: int, a: np.ndarray, b: np.ndarray, io: np.ndarray
) -> np.ndarray:
    """:func:`_fan_segments` of m fans at once: segment j belongs to the fan from o[io[j]] starting
    at first[io[j]]; (m, count), the same arithmetic per (beam, segment) pair."""
    m = o.shape[0]
    ox, oz, fj = o[io, 0], o[io, 1], first[io]
    pa = np.arctan2(oz - a[:, 1], a[:, 0] - ox)
    pb = np.arctan2(oz - b[:, 1], b[:, 0] - ox)
    lo, hi = np.minimum(pa, pb), np.maximum(pa, pb)
    wraps = hi - lo > np.pi
    ilo = np.where(wraps, 0, np.floor((fj - hi) / step) - 1)
    ihi = np.where(wraps, count - 1, np.ceil((fj - lo) / step) + 1)
    ilo = np.clip(ilo, 0, count - 1).astype(np.int64)
    ihi = np.clip(ihi, -1, count - 1).astype(np.int64)
    cnt = np.maximum(ihi - ilo + 1, 0)
    total = int(cnt.sum())
    best = np.full(m * count, np.inf)
    if total == 0:
        return best.reshape(m, count)
    seg = np.repeat(np.arange(a.shape[0]), cnt)
    offs = np.arange(total) - np.repeat(np.cumsum(cnt) - cnt, cnt)
    beam = ilo[seg] + offs
    ang = fj[seg] - step * beam
    dx, dz = np.cos(ang), -np.sin(ang)
    ex = b[seg, 0] - a[seg, 0]
    ez = b[seg, 1] - a[seg, 1]
    rx = a[seg, 0] - ox[seg]
    rz = a[seg, 1] - oz[seg]
    denom = dx * ez - dz * ex
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (rx * ez - rz * ex) / denom
        s = (rx * dz - rz * dx) / denom
    ok = (denom != 0) & (t >= 0) & (s >= 0) & (s <= 1)
    np.minimum.at(best, io[seg[ok]] * count + beam[ok], t[ok])
    return best.reshape(m, count)


def _box_distance(box: tuple[float, float, float, float], px: float, pz: float) -> float:
    """Distance from a point to an axis-aligned box (0 inside): a lower bound for its contents."""
    x0, x1, z0, z1 = box
    dx = max(x0 - px, 0.0, px - x1)
    dz = max(z0 - pz, 0.0, pz - z1)
    return math.hypot(dx, dz)


def _ray_discs(o: np.ndarray, d: np.ndarray, discs: np.ndarray) -> np.ndarray:
    cx = discs[:, 0] - o[0]
    cz = discs[:, 1] - o[1]
    r = discs[:, 2]
    bq = d[:, 0:1] * cx + d[:, 1:2] * cz  # d . (c - o)
    cq = cx * cx + cz * cz - r * r
    disc = bq * bq - cq
    with np.errstate(invalid="ignore"):
        root = np.sqrt(disc)
    t1 = bq - root
    inside = cq <= 0
    t = np.where(disc >= 0, np.where(inside, 0.0, np.where(t1 >= 0, t1, np.inf)), np.inf)
    return t.min(axis=1)


def _segment_point_distance(a: np.ndarray, b: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Each segment's distance to the one point ``p`` (2,): the same elementwise arithmetic as
    :func:`_segments_points_distance` with ``p`` repeated."""
    return _segments_points_distance(a, b, np.broadcast_to(p, a.shape))


def _segments_points_distance(a: np.ndarray, b: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Each segment's distance to its own point (p: (m, 2))."""
    e = b - a
    w = p - a
    ee = np.einsum("ij,ij->i", e, e)
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.clip(np.einsum("ij,ij->i", w, e) / ee, 0.0, 1.0)
    s = np.where(ee > 0, s, 0.0)
    q = a + s[:, None] * e
    return np.hypot(p[:, 0] - q[:, 0], p[:, 1] - q[:, 1])


def _point_distance_pre(a: np.ndarray, e: np.ndarray, ee: np.ndarray, px: float, pz: float) -> np.ndarray:
    """:func:`_segment_point_distance` with e = b - a and ee = e . e computed once (same arithmetic)."""
    p = np.array([px, pz])
    w = p - a
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.clip(np.einsum("ij,ij->i", w, e) / ee, 0.0, 1.0)
    s = np.where(ee > 0, s, 0.0)
    q = a + s[:, None] * e
    return np.hypot(p[0] - q[:, 0], p[1] - q[:, 1])


def _march_seabed(
    bed: tuple[list[float], list[float]],
    step: float,
    ox: float,
    oz: float,
    dx: float,
    dz: float,
    max_range: float,
) -> float:
    """First hit of the ray o + t d (dz > 0, o above the seabed) on the seabed polyline, marching
    segment by segment from the one under o in the direction of dx; inf when none within
    ``max_range``. Per segment the arithmetic of :func:`_ray_segments`, in Python floats."""
    sx, sz = bed
    n = len(sx)
    i = int(max(0, min(n - 2, math.floor((ox - sx[0]) / step))))
    di = 1 if dx > 0 else -1
    x_far = ox + max_range * dx  # the ray's x at max_range
    first = -1.0
    j = max(0, i - 1)  # a start on a grid point may need the segment before (rounding)
    stop = n - 1 if di > 0 else -1
    if dx == 0.0:
        cand: range | list[int] = [k for k in (i - 1, i, i + 1) if 0 <= k < n - 1]
    else:
        cand = range(j if di > 0 else min(n - 2, i + 1), stop, di)
    best = math.inf
    for k in cand:
        ax, az, bx, bz = sx[k], sz[k], sx[k + 1], sz[k + 1]
        if dx != 0.0 and (ax > x_far if di > 0 else bx < x_far):
            break  # beyond max_range along x
        ex, ez = bx - ax, bz - az
        rx, rz = ax - ox, az - oz
        denom = dx * ez - dz * ex
        if denom == 0:
            continue
        t = (rx * ez - rz * ex) / denom
        s = (rx * dz - rz * dx) / denom
        if t >= 0 and s >= 0 and s <= 1:
            if t < best:
                best = t
            if first >= 0:
                break  # the segment after the first hit was tested too
            first = t
        elif first >= 0:
            break
    return best


def _inside_polygon(poly: np.ndarray, px: float, pz: float) -> bool:
    """Even-odd crossing test."""
    x0, z0 = poly[:, 0], poly[:, 1]
    x1, z1 = np.roll(x0, -1), np.roll(z0, -1)
    crosses = (z0 > pz) != (z1 > pz)
    with np.errstate(divide="ignore", invalid="ignore"):
        xi = x0 + (pz - z0) * (x1 - x0) / (z1 - z0)
    return bool(np.count_nonzero(crosses & (px < xi)) % 2)


def _points_distance_pre(a: np.ndarray, e: np.ndarray, ee: np.ndarray, p: np.ndarray) -> np.ndarray:
    """:func:`_point_distance_pre` for n points ``p`` (n, 2) at once: (n, m), the same arithmetic
    per (point, segment) pair (the same einsum over rows of two, the same clip and hypot)."""
    n, m = p.shape[0], a.shape[0]
    w = (p[:, None, :] - a[None, :, :]).reshape(n * m, 2)
    et = np.broadcast_to(e, (n, m, 2)).reshape(n * m, 2)
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.clip(np.einsum("ij,ij->i", w, et).reshape(n, m) / ee, 0.0, 1.0)
    s = np.where(ee > 0, s, 0.0)
    qx = a[:, 0] + s * e[:, 0]
    qz = a[:, 1] + s * e[:, 1]
    return np.hypot(p[:, 0:1] - qx, p[:, 1:2] - qz)


def _rays_segments(o: np.ndarray, d: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """First hit of each ray o_k + t d_k (k = 1..n, one origin per ray) on segments [a_j, b_j]:
    :func:`_ray_segments` with per-ray origins, the same arithmetic per (ray, segment) pair."""
    ex = b[:, 0] - a[:, 0]
    ez = b[:, 1] - a[:, 1]
    rx = a[:, 0] - o[:, 0:1]
    rz = a[:, 1] - o[:, 1:2]
    dx = d[:, 0:1]
    dz = d[:, 1:2]
    denom = dx * ez - dz * ex
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (rx * ez - rz * ex) / denom
        s = (rx * dz - rz * dx) / denom
    ok = (denom != 0) & (t >= 0) & (s >= 0) & (s <= 1)
    t = np.where(ok, t, np.inf)
    return t.min(axis=1) if t.shape[1] else np.full(d.shape[0], np.inf)


def _inside_polygons(poly: np.ndarray, p: np.ndarray) -> np.ndarray:
    """:func:`_inside_polygon` for n points ``p`` (n, 2): the same crossings, per point."""
    x0, z0 = poly[:, 0], poly[:, 1]
    x1, z1 = np.roll(x0, -1), np.roll(z0, -1)
    pz = p[:, 1:2]
    crosses = (z0 > pz) != (z1 > pz)
    with np.errstate(divide="ignore", invalid="ignore"):
        xi = x0 + (pz - z0) * (x1 - x0) / (z1 - z0)
    return np.count_nonzero(crosses & (p[:, 0:1] < xi), axis=1) % 2 == 1
