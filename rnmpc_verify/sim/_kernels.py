"""Compiled loops of :mod:`.geometry` (numba): the per-pair arithmetic of the numpy kernels there,
term by term, without the pair arrays.

Why loops. A control interval queries 20 plant states and 5 sonar fans against a few hundred
segments each; as numpy the pair arrays and the dozens of array calls per query cost more than the
arithmetic. Each loop here does, per (point or ray, segment) pair, exactly the floating-point
operations of its numpy twin, in the same order (+, -, *, / and libm's ``hypot``, which is also
numpy's), and keeps the least value, which does not depend on the order the pairs are visited in:
the answers are the same bits. Transcendental functions other than ``hypot`` (the beam directions'
cos and sin, the segments' arctan2) stay in numpy, outside these loops, so that both sides read
the same values. ``error_model="numpy"``: a division by zero gives inf or NaN as in numpy (the
callers then discard it, as the numpy code does), never an exception.

This module imports numba, so it is imported on first use (:func:`.geometry.kernels`), not with
the package: a command that never simulates never pays for the import or the compilation
(``cache=True`` keeps the compiled code beside this file for the next process).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, objmode


@njit(cache=True, nogil=True, error_model="numpy")
def points_segments_min(ax, az, ex, ez, ee, j0, j1, px, pz):
    """min over segments j0 <= j < j1 of each point's distance: ``_points_distance_pre(a, e, ee,
    p).min(axis=1)`` (w = p - a, s = clip(w . e / ee, 0, 1), 0 where ee <= 0, q = a + s e,
    hypot(p - q)); NaN propagates as in ``np.min``. Needs j1 > j0."""
    n = px.size
    out = np.empty(n)
    for k in range(n):
        x, z = px[k], pz[k]
        best = math.inf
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
            qx = ax[j] + s * ex[j]
            qz = az[j] + s * ez[j]
            d = math.hypot(x - qx, z - qz)
            if d < best or d != d:
                best = d
                if d != d:
                    break
        out[k] = best
    return out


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
def rays_segments_min(ax, az, bx, bz, j0, j1, ox, oz, dx, dz):
    """First hit of each ray o_k + t d_k on the segments j0 <= j < j1: ``_rays_segments`` (t =
    cross(r, e) / cross(d, e), s = cross(r, d) / cross(d, e), a hit where cross(d, e) != 0,
    t >= 0 and 0 <= s <= 1); inf where none."""
    n = ox.size
    out = np.empty(n)
    for k in range(n):
        best = math.inf
        for j in range(j0, j1):
            ex = bx[j] - ax[j]
            ez = bz[j] - az[j]
            rx = ax[j] - ox[k]
            rz = az[j] - oz[k]
            denom = dx[k] * ez - dz[k] * ex
            t = (rx * ez - rz * ex) / denom
            s = (rx * dz[k] - rz * dx[k]) / denom
            if denom != 0.0 and t >= 0.0 and s >= 0.0 and s <= 1.0 and t < best:
                best = t
        out[k] = best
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
