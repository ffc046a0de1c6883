"""Compiled loops of the closed loop (numba): the geometry of :mod:`.world` and :mod:`.sonar`,
the RK4 of :mod:`.plant`, the waypoint pre-test of :mod:`.loop`, each the arithmetic of the code it
replaces, term by term, without its pair arrays and array calls.

Why loops. A control interval queries 20 plant states and 5 sonar fans against a few hundred
segments each; as numpy the pair arrays and the dozens of array calls per query cost more than the
arithmetic. Each loop does, per (point or ray, segment) pair, the floating-point operations of
its twin in the same order, and keeps the least value, which does not depend on the order the
pairs are visited in: the answers are the same bits. The functions the loops call are those the
twins call: libm's cos, sin, atan2, exp and hypot, which CPython's ``math`` and, on this
project's machines (x86-64 without AVX-512), numpy use too (tests/unit/sim/test_kernels.py checks
it); the squares of Eq. (28) are libm's pow with an exponent passed at run time, as numpy's scalar
``** 2`` computes them (a constant exponent would be compiled to x * x). Where the twin decided a
comparison with CPython's own ``math.hypot`` (not libm's), the loop decides with libm's and asks
CPython's (``objmode``) only within 1e-12 relative of the threshold, where the two could differ.
``error_model="numpy"``: a division by zero gives inf or NaN as in numpy (the callers then discard
it, as the twin does), never an exception.

This module imports numba, so it is imported on first use (:func:`.geometry.kernels`), not with
the package: a command that never simulates never pays for the import (about half a second) or
the loading (``cache=True`` keeps the compiled code beside this file for the next process).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, objmode


@njit(cache=True, nogil=True, error_model="numpy")
def segments_points_distance(ax, az, bx, bz, px, pz):
    """Each segment's distance to its own point: ``_segments_points_distance(a, b, p)``."""
    m = ax.size
    out = np.empty(m)
    for j in range(m):
        ex = bx[j] - ax[j]
        ez = bz[j] - az[j]
        wx = px[j] - ax[j]
        wz = pz[j] - az[j]
        ee = ex * ex + ez * ez
        s = (wx * ex + wz * ez) / ee
        if s < 0.0:
            s = 0.0
        elif s > 1.0:
            s = 1.0
        if not (ee > 0.0):
            s = 0.0
        out[j] = math.hypot(px[j] - (ax[j] + s * ex), pz[j] - (az[j] + s * ez))
    return out


@njit(cache=True, nogil=True, error_model="numpy")
def _ray_segments_first(ax, az, bx, bz, j0, j1, ox, oz, dx, dz):
    """The least t >= 0 of one ray o + t d on the segments j0 <= j < j1 (inf where none)."""
    best = math.inf
    for j in range(j0, j1):
        ex = bx[j] - ax[j]
        ez = bz[j] - az[j]
        rx = ax[j] - ox
        rz = az[j] - oz
        denom = dx * ez - dz * ex
        t = (rx * ez - rz * ex) / denom
        s = (rx * dz - rz * dx) / denom
        if denom != 0.0 and t >= 0.0 and s >= 0.0 and s <= 1.0 and t < best:
            best = t
    return best


@njit(cache=True, nogil=True, error_model="numpy")
def rays_segments_min(ax, az, bx, bz, j0, j1, ox, oz, dx, dz):
    """First hit of each ray o_k + t d_k on the segments j0 <= j < j1: ``_rays_segments`` (t =
    cross(r, e) / cross(d, e), s = cross(r, d) / cross(d, e), a hit where cross(d, e) != 0,
    t >= 0 and 0 <= s <= 1); inf where none."""
    n = ox.size
    out = np.empty(n)
    for k in range(n):
        out[k] = _ray_segments_first(ax, az, bx, bz, j0, j1, ox[k], oz[k], dx[k], dz[k])
    return out


@njit(cache=True, nogil=True, error_model="numpy")
def fans_segments_min(ox, oz, ax, az, bx, bz, io, ilo, ihi, cosb, sinb, best):
    """``_fans_segments``' pair loop: segment j against the beams ilo[j] <= i <= ihi[j] of the fan
    io[j] from (ox, oz)[io[j]], beam i pointing along (cosb, -sinb)[io[j], i]; the least hit
    distance per (fan, beam) into ``best`` (m, count), in place."""
    for j in range(ax.size):
        f = io[j]
        ex = bx[j] - ax[j]
        ez = bz[j] - az[j]
        rx = ax[j] - ox[f]
        rz = az[j] - oz[f]
        for i in range(ilo[j], ihi[j] + 1):
            dx = cosb[f, i]
            dz = -sinb[f, i]
            denom = dx * ez - dz * ex
            t = (rx * ez - rz * ex) / denom
            s = (rx * dz - rz * dx) / denom
            if denom != 0.0 and t >= 0.0 and s >= 0.0 and s <= 1.0 and t < best[f, i]:
                best[f, i] = t
    return best


@njit(cache=True, error_model="numpy")
def _python_hypot(dx, dz):
    """CPython's ``math.hypot`` (its own rounding, not libm's), for the rare pair near a threshold."""
    with objmode(r="float64"):
        r = math.hypot(dx, dz)
    return r


@njit(cache=True, error_model="numpy")
def greedy_containers(x, z, r):
    """``prune_circles``' greedy pass over circles sorted largest first: circle i is kept unless
    it lies in a kept circle before it, hypot(x_i - x_j, z_i - z_j) + r_i <= r_j, decided with
    libm's hypot (numpy's) and, within 1e-9 relative of equality, with CPython's ``math.hypot``
    as before. Only kept circles are tested against: the same keep mask as the full matrix."""
    n = x.size
    keep = np.zeros(n, np.bool_)
    kept = np.empty(n, np.int64)
    nk = 0
    for i in range(n):
        inside = False
        for q in range(nk):
            j = kept[q]
            lhs = math.hypot(x[i] - x[j], z[i] - z[j]) + r[i]
            if abs(lhs - r[j]) <= 1e-9 * (1.0 + abs(lhs)):
                lhs = _python_hypot(x[i] - x[j], z[i] - z[j]) + r[i]
            if lhs <= r[j]:
                inside = True
                break
        if not inside:
            keep[i] = True
            kept[nk] = i
            nk += 1
    return keep


@njit(cache=True, nogil=True, error_model="numpy")
def _box_hypot_within(x0, x1, z0, z1, px, pz, thr):
    """``_box_distance(box, px, pz) <= thr`` as CPython decides it (its ``math.hypot``): libm's
    hypot, and CPython's where the two could disagree (within 1e-12 relative of ``thr``)."""
    dx = max(max(x0 - px, 0.0), px - x1)
    dz = max(max(z0 - pz, 0.0), pz - z1)
    h = math.hypot(dx, dz)
    if abs(h - thr) <= 1e-12 * abs(thr):
        h = _python_hypot(dx, dz)
    return h <= thr


@njit(cache=True, nogil=True, error_model="numpy")
def _edges_point_min(sax, saz, sbx, sbz, lo, hi, x, z):
    """min over the polygon edges lo <= j < hi of the point's distance (``_points_distance_pre``
    with e = b - a, ee = e . e)."""
    best = math.inf
    for j in range(lo, hi):
        ex = sbx[j] - sax[j]
        ez = sbz[j] - saz[j]
        ee = ex * ex + ez * ez
        wx = x - sax[j]
        wz = z - saz[j]
        s = (wx * ex + wz * ez) / ee
        if s < 0.0:
            s = 0.0
        elif s > 1.0:
            s = 1.0
        if not (ee > 0.0):
            s = 0.0
        d = math.hypot(x - (sax[j] + s * ex), z - (saz[j] + s * ez))
        if d < best:
            best = d
    return best


@njit(cache=True, nogil=True, error_model="numpy")
def _inside_edges(sax, saz, sbx, sbz, lo, hi, x, z):
    """``_inside_polygon``: the even-odd crossing test over the edges lo <= j < hi."""
    cnt = 0
    for j in range(lo, hi):
        z0, z1 = saz[j], sbz[j]
        if (z0 > z) != (z1 > z):
            xi = sax[j] + (z - z0) * (sbx[j] - sax[j]) / (z1 - z0)
            if x < xi:
                cnt += 1
    return cnt % 2 == 1


@njit(cache=True, nogil=True, error_model="numpy")
def clearances(px, pz, gap, j0, j1, ax, az, ex, ez, ee, sax, saz, sbx, sbz, poly_lo, poly_hi, boxes):
    """``World.clearances`` before the discs and the radius: the signed seabed distance over the
    union slice j0 <= j < j1 (|gap| where it is empty), then each polygon whose box is within it
    (np.hypot's box distance), its edges' distance, negative inside."""
    n = px.size
    out = np.empty(n)
    for k in range(n):
        x, z = px[k], pz[k]
        if j1 > j0:
            d = math.inf
            for j in range(j0, j1):
                wx = x - ax[j]
                wz = z - az[j]
                s = (wx * ex[j] + wz * ez[j]) / ee[j]
                if s < 0.0:
                    s = 0.0
                elif s > 1.0:
                    s = 1.0
                if not (ee[j] > 0.0):
                    s = 0.0
                dj = math.hypot(x - (ax[j] + s * ex[j]), z - (az[j] + s * ez[j]))
                if dj < d:
                    d = dj
        else:
            d = abs(gap[k])
        o = d if gap[k] >= 0 else -d
        for p in range(poly_lo.size):
            bx = max(max(boxes[p, 0] - x, 0.0), x - boxes[p, 1])
            bz = max(max(boxes[p, 2] - z, 0.0), z - boxes[p, 3])
            if math.hypot(bx, bz) <= o:
                dp = _edges_point_min(sax, saz, sbx, sbz, poly_lo[p], poly_hi[p], x, z)
                if _inside_edges(sax, saz, sbx, sbz, poly_lo[p], poly_hi[p], x, z):
                    dp = -dp
                if dp < o:
                    o = dp
        out[k] = o
    return out


@njit(cache=True, nogil=True, error_model="numpy")
def _ray_edges_min(sax, saz, sbx, sbz, lo, hi, ox, oz, dx, dz, max_range, best):
    """min(best, the ray's first hit on the edges lo <= j < hi nearer than max_range to o):
    ``_ray_segments`` on the edges ``_segment_point_distance`` keeps."""
    for j in range(lo, hi):
        ex = sbx[j] - sax[j]
        ez = sbz[j] - saz[j]
        wx = ox - sax[j]
        wz = oz - saz[j]
        ee = ex * ex + ez * ez
        s = (wx * ex + wz * ez) / ee
        if s < 0.0:
            s = 0.0
        elif s > 1.0:
            s = 1.0
        if not (ee > 0.0):
            s = 0.0
        if not (math.hypot(ox - (sax[j] + s * ex), oz - (saz[j] + s * ez)) <= max_range):
            continue
        rx = sax[j] - ox
        rz = saz[j] - oz
        denom = dx * ez - dz * ex
        t = (rx * ez - rz * ex) / denom
        u = (rx * dz - rz * dx) / denom
        if denom != 0.0 and t >= 0.0 and u >= 0.0 and u <= 1.0 and t < best:
            best = t
    return best


@njit(cache=True, nogil=True, error_model="numpy")
def altimeters(
    ox, oz, dx, dz, j0, j1, ax, az, bx, bz, sax, saz, sbx, sbz, poly_lo, poly_hi, boxes, max_range
):
    """``World.altimeters`` of rays that start above the seabed pointing down, in a world without
    discs: the seabed hit over the union slice j0 <= j < j1, then, where a wreck's box is nearer
    than it (np.hypot, with the 1e-12 margin), ``World._ray_solids``' polygon tests; NaN where
    nothing is hit within max_range."""
    n = ox.size
    out = np.empty(n)
    for k in range(n):
        best = _ray_segments_first(ax, az, bx, bz, j0, j1, ox[k], oz[k], dx[k], dz[k])
        thr = min(best, max_range)
        slow = False
        for p in range(poly_lo.size):
            hx = max(max(boxes[p, 0] - ox[k], 0.0), ox[k] - boxes[p, 1])
            hz = max(max(boxes[p, 2] - oz[k], 0.0), oz[k] - boxes[p, 3])
            if math.hypot(hx, hz) * (1.0 - 1e-12) <= thr:
                slow = True
        if slow:
            for p in range(poly_lo.size):
                lim = min(best, max_range)
                if _box_hypot_within(boxes[p, 0], boxes[p, 1], boxes[p, 2], boxes[p, 3], ox[k], oz[k], lim):
                    best = _ray_edges_min(
                        sax,
                        saz,
                        sbx,
                        sbz,
                        poly_lo[p],
                        poly_hi[p],
                        ox[k],
                        oz[k],
                        dx[k],
                        dz[k],
                        max_range,
                        best,
                    )
        out[k] = best if best <= max_range else np.nan
    return out


@njit(cache=True, nogil=True, error_model="numpy")
def fan_casts(
    ox,
    oz,
    first,
    solid,
    step,
    count,
    max_range,
    grid_x0,
    grid_dx,
    zmin,
    sax,
    saz,
    sbx,
    sbz,
    poly_lo,
    poly_hi,
    boxes,
):
    """``World.fan_casts`` in a world without discs: per fan from (ox, oz)_i (0 where it starts in
    solid), its seabed segments (``_seabed_slice`` of x +- max_range, those reaching oz +
    max_range) and the polygons whose box is within max_range (``_box_distance``, as CPython
    decides it), those of their segments nearer than max_range to the origin, each against the
    beams of the angle it subtends plus one either side (``_fans_segments``' arithmetic); inf
    where nothing is hit within max_range."""
    m = ox.size
    nseg_bed = zmin.size
    n = nseg_bed + 1  # grid points
    best = np.full((m, count), np.inf)
    for i in range(m):
        if solid[i]:
            best[i, :] = 0.0
            continue
        x, z, fj = ox[i], oz[i], first[i]
        lo_x, hi_x = x - max_range, x + max_range
        i0 = int(max(0, min(n - 1, math.floor((lo_x - grid_x0) / grid_dx))))
        i1 = int(max(0, min(n, math.ceil((hi_x - grid_x0) / grid_dx) + 2)))
        cosb = np.empty(count)
        sinb = np.empty(count)
        done = np.zeros(count, np.bool_)
        for part in range(poly_lo.size + 1):
            if part == 0:
                if i1 - i0 < 2:
                    continue
                lo, hi = i0, i1 - 1
            else:
                q = part - 1
                if not _box_hypot_within(boxes[q, 0], boxes[q, 1], boxes[q, 2], boxes[q, 3], x, z, max_range):
                    continue
                lo, hi = poly_lo[q], poly_hi[q]
            for j in range(lo, hi):
                if part == 0 and not (zmin[j] <= z + max_range):
                    continue
                ax, az, bx, bz = sax[j], saz[j], sbx[j], sbz[j]
                ex = bx - ax
                ez = bz - az
                wx = x - ax
                wz = z - az
                ee = ex * ex + ez * ez
                s = (wx * ex + wz * ez) / ee
                if s < 0.0:
                    s = 0.0
                elif s > 1.0:
                    s = 1.0
                if not (ee > 0.0):
                    s = 0.0
                if not (math.hypot(x - (ax + s * ex), z - (az + s * ez)) <= max_range):
                    continue
                pa = math.atan2(z - az, ax - x)
                pb = math.atan2(z - bz, bx - x)
                plo, phi = min(pa, pb), max(pa, pb)
                if phi - plo > math.pi:
                    blo, bhi = 0, count - 1
                else:
                    flo = min(max(np.floor((fj - phi) / step) - 1.0, 0.0), count - 1.0)
                    fhi = min(max(np.ceil((fj - plo) / step) + 1.0, -1.0), count - 1.0)
                    blo, bhi = int(flo), int(fhi)
                rx = ax - x
                rz = az - z
                for b in range(blo, bhi + 1):
                    if not done[b]:
                        ang = fj - step * b
                        cosb[b] = math.cos(ang)
                        sinb[b] = math.sin(ang)
                        done[b] = True
                    ddx = cosb[b]
                    ddz = -sinb[b]
                    denom = ddx * ez - ddz * ex
                    t = (rx * ez - rz * ex) / denom
                    u = (rx * ddz - rz * ddx) / denom
                    if denom != 0.0 and t >= 0.0 and u >= 0.0 and u <= 1.0 and t < best[i, b]:
                        best[i, b] = t
        for b in range(count):
            if best[i, b] > max_range:
                best[i, b] = np.inf
    return best


@njit(cache=True, nogil=True, error_model="numpy")
def hit_points(hx, hz, th, angles, r, valid):
    """``MultibeamSonar.scans``' hit points: head + r (cos a, -sin a), a = theta + beta_i, where a
    beam is valid; NaN elsewhere."""
    m, n = r.shape
    pts = np.full((m, n, 2), np.nan)
    for i in range(m):
        for b in range(n):
            if valid[i, b]:
                a = th[i] + angles[b]
                pts[i, b, 0] = hx[i] + r[i, b] * math.cos(a)
                pts[i, b, 1] = hz[i] + r[i, b] * -math.sin(a)
    return pts


@njit(cache=True, nogil=True, error_model="numpy")
def _field(th, u, q, w):
    """x_dot of Eq. (2), as ``model.continuous()`` lambdified: [u cos + w sin, -u sin + w cos, q]."""
    c = math.cos(th)
    s = math.sin(th)
    return u * c + w * s, -u * s + w * c, q


@njit(cache=True, nogil=True, error_model="numpy")
def _rk4(x0, z0, th0, u0, u1, h, wa, wm, wb):
    """One RK4 step of length h with the heave wa at its start, wm at its middle, wb at its end
    (``plant.rk4_steps``' arithmetic, term by term)."""
    a0, a1, a2 = _field(th0, u0, u1, wa)
    b0, b1, b2 = _field(th0 + 0.5 * h * a2, u0, u1, wm)
    c0, c1, c2 = _field(th0 + 0.5 * h * b2, u0, u1, wm)
    d0, d1, d2 = _field(th0 + h * c2, u0, u1, wb)
    return (
        x0 + (h / 6.0) * (a0 + 2 * b0 + 2 * c0 + d0),
        z0 + (h / 6.0) * (a1 + 2 * b1 + 2 * c1 + d1),
        th0 + (h / 6.0) * (a2 + 2 * b2 + 2 * c2 + d2),
    )


@njit(cache=True, nogil=True, error_model="numpy")
def _heave(kind, amp, period, phase, kt, kd, kw, rudder_max, tau, t):
    """``Disturbance._scalar`` of the continuous kinds: 0 constant, 1 sinusoid, 2 heave_dynamics
    (t within the schedule: the caller checks)."""
    if kind == 0:
        return amp
    if kind == 1:
        return amp * math.sin(2 * math.pi * t / period + phase)
    k = np.searchsorted(kt, t, side="right") - 1
    k = min(max(k, 0), kd.size - 1)
    w_inf = amp * kd[k] / rudder_max
    return w_inf + (kw[k] - w_inf) * math.exp(-(t - kt[k]) / tau)


@njit(cache=True, nogil=True, error_model="numpy")
def rk4_continuous(x0, z0, th0, u0, u1, ts, h, kind, amp, period, phase, kt, kd, kw, rudder_max, tau):
    """``plant.rk4_steps`` for a continuous heave kind: the states after each step from ts[i]."""
    out = np.empty((ts.size, 3))
    for i in range(ts.size):
        t = ts[i]
        wm = _heave(kind, amp, period, phase, kt, kd, kw, rudder_max, tau, t + 0.5 * h)
        wa = _heave(kind, amp, period, phase, kt, kd, kw, rudder_max, tau, t)
        wb = _heave(kind, amp, period, phase, kt, kd, kw, rudder_max, tau, t + h)
        x0, z0, th0 = _rk4(x0, z0, th0, u0, u1, h, wa, wm, wb)
        out[i, 0], out[i, 1], out[i, 2] = x0, z0, th0
    return out


@njit(cache=True, nogil=True, error_model="numpy")
def rk4_held(x0, z0, th0, u0, u1, hs, ws, emit):
    """``plant._piecewise_steps``' pieces: RK4 over hs[i] with w held at ws[i]; the state after
    each piece with emit[i] (a plant step's end)."""
    out = np.empty((int(np.sum(emit)), 3))
    r = 0
    for i in range(hs.size):
        x0, z0, th0 = _rk4(x0, z0, th0, u0, u1, hs[i], ws[i], ws[i], ws[i])
        if emit[i]:
            out[r, 0], out[r, 1], out[r, 2] = x0, z0, th0
            r += 1
    return out


@njit(cache=True, nogil=True, error_model="numpy")
def fan_runs_circles(valid, pts, split, level_tol, two):
    """``_fan_runs`` (no ``max_circle_radius``) and each run's ``_covering_circle``: rows (fan,
    start, stop) and (x_o, z_o, r_o), fans and their runs in order. ``split`` < 0: no splitting.
    ``two`` is 2.0 passed at run time, so that (28)'s squares are libm's pow as numpy's scalar
    ``** 2`` computes them (a constant exponent would be compiled to x * x, not the same bits)."""
    m, n = valid.shape
    runs = np.empty((m * n, 3), np.int64)
    circ = np.empty((m * n, 3))
    nr = 0
    for f in range(m):
        b = 0
        while b < n:
            if not valid[f, b]:
                b += 1
                continue
            a = b
            while b < n and valid[f, b]:
                b += 1
            # the run [a, b), cut where neighbouring hit points are more than split apart
            a2 = a
            for c in range(a + 1, b + 1):
                cut = c == b
                if not cut and split >= 0 and b - a >= 2:
                    dx = pts[f, c, 0] - pts[f, c - 1, 0]
                    dz = pts[f, c, 1] - pts[f, c - 1, 1]
                    cut = math.hypot(dx, dz) > split
                if cut:
                    if c - a2 >= 2:
                        xa, za = pts[f, a2, 0], pts[f, a2, 1]
                        xe, ze = pts[f, c - 1, 0], pts[f, c - 1, 1]
                        dzr = ze - za
                        if abs(dzr) <= level_tol:
                            xo, zo = 0.5 * (xa + xe), za  # (26)
                        else:
                            xo = xa if za < ze else xe  # (27)
                            zo = (math.pow(xo - xe, two) - math.pow(xo - xa, two)) / (2.0 * dzr) + 0.5 * (
                                ze + za
                            )
                        r = -math.inf
                        for i in range(a2, c):
                            d = math.hypot(pts[f, i, 0] - xo, pts[f, i, 1] - zo)
                            if d > r:
                                r = d
                        runs[nr, 0], runs[nr, 1], runs[nr, 2] = f, a2, c
                        circ[nr, 0], circ[nr, 1], circ[nr, 2] = xo, zo, r
                        nr += 1
                    a2 = c
    return runs[:nr], circ[:nr]


@njit(cache=True, nogil=True, error_model="numpy")
def first_waypoint_step(x0, z0, xs, zs, wx, wz, lx, lz, leg_len, rd):
    """The first plant step j whose chord (x, z)_{j-1} -> (x, z)_j (from (x0, z0) for j = 0) may
    reach the waypoint (wx, wz) or passes it by more than rd along its leg (lx, lz): ``_Run.
    _waypoints``' tests, the chord's distance by libm's hypot with a 1e-12 relative margin
    (CPython's decides there), the progress exactly; len(xs) where none."""
    for j in range(xs.size):
        x1, z1 = xs[j], zs[j]
        ex, ez = x1 - x0, z1 - z0
        ee = ex * ex + ez * ez
        s = 0.0 if ee == 0 else min(1.0, max(0.0, ((wx - x0) * ex + (wz - z0) * ez) / ee))
        d = math.hypot(wx - (x0 + s * ex), wz - (z0 + s * ez))
        progress = ((x1 - wx) * lx + (z1 - wz) * lz) / leg_len
        if d <= rd * (1.0 + 1e-12) or progress > rd or d != d or progress != progress:
            return j
        x0, z0 = x1, z1
    return xs.size


@njit(cache=True, nogil=True, error_model="numpy")
def heave_at(ts, kind, amp, period, phase, kt, kd, kw, rudder_max, tau):
    """``Disturbance._scalar`` at each of ts (continuous kinds, within the schedule)."""
    out = np.empty(ts.size)
    for i in range(ts.size):
        out[i] = _heave(kind, amp, period, phase, kt, kd, kw, rudder_max, tau, ts[i])
    return out
