"""The world: a vertical ocean section with a seabed, seamounts, wrecks, and exact geometry on it.

A world is a 10 km x 10 km vertical section (x along track, **z down**, the frame of Eq. 2).
Solid matter is

* the **seabed**: everything below a piecewise-linear profile ``z = seabed(x)`` sampled on a
  uniform grid (the smooth, seeded seamount function of :func:`seabed_profile`, sampled once);
  the sampled polyline *is* the true seabed, so ray casts and distances on it are exact;
* **wrecks**: closed polygons resting on (slightly embedded in) the seabed;
* **discs**: circular obstacles (used by analytic tests; none in the named worlds).

Nothing touches the surface (z = 0): building a world whose solid reaches z <= 0 is an error.

Symbols:

=========================  ================================================  ===================
paper                       meaning                                           code
=========================  ================================================  ===================
B(p, R) (12)                AUV collision disc, R = collision radius          ``radius`` argument
dist(B(p,R), obstacles)     exact clearance of the disc to the true solid     :meth:`World.clearance`
sonar altimeter (Sec. IV)   range from O_B straight down the body Z axis      :meth:`World.altimeter`
J(theta) (25)               body-to-inertial rotation, body Z = (sin, cos)    ``model.body_to_inertial``
=========================  ================================================  ===================

Named worlds (``[world].name``): ``tase2024`` (the paper's scenario, Sec. IV), ``flat`` (a flat
seabed at the base depth), ``seamounts`` (seeded random seamounts and wrecks).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from ..errors import SimulationError
from .geometry import (
    _box_distance,
    _fan_segments,
    _inside_polygon,
    _inside_polygons,
    _march_seabed,
    _point_distance_pre,
    _ray_discs,
    _ray_segments,
    _segment_point_distance,
    kernels,
)

if TYPE_CHECKING:
    from ..design import Design

__all__ = [
    "Seamount",
    "World",
    "seabed_profile",
    "wreck_polygon",
    "make_world",
    "tase2024_world",
    "flat_world",
    "seamounts_world",
    "SECTION_SIZE",
    "BASE_DEPTH",
    "SEABED_DX",
]

#: side of the square vertical section [m]
SECTION_SIZE = 10_000.0
#: depth of the abyssal plain of the named worlds [m]
BASE_DEPTH = 1450.0
#: grid spacing of the sampled seabed polyline [m]
SEABED_DX = 2.0
#: depth by which a wreck's keel is sunk into the seabed so that it rests on it [m]
WRECK_EMBED = 3.0


@dataclass(frozen=True)
class Seamount:
    """A Gaussian seamount: the seabed rises by ``height`` at ``x`` with standard width ``width``."""

    x: float
    height: float
    width: float


def seabed_profile(
    x: np.ndarray,
    seamounts: tuple[Seamount, ...],
    base_depth: float = BASE_DEPTH,
    roughness: float = 0.0,
    seed: int = 0,
) -> np.ndarray:
    """Depth of the seabed at ``x``: base depth minus Gaussian seamounts plus seeded roughness.

    The roughness is a sum of six sinusoids of wavelength 60-600 m with random phases whose
    amplitudes add up to ``roughness`` metres, so the profile stays smooth.
    """
    x = np.asarray(x, dtype=float)
    z = np.full_like(x, base_depth)
    for s in seamounts:
        z -= s.height * np.exp(-0.5 * ((x - s.x) / s.width) ** 2)
    if roughness > 0:
        rng = np.random.default_rng(seed)
        wl = rng.uniform(60.0, 600.0, 6)
        ph = rng.uniform(0.0, 2 * np.pi, 6)
        amp = rng.dirichlet(np.ones(6)) * roughness
        for a, lam, p in zip(amp, wl, ph, strict=True):
            z += a * np.sin(2 * np.pi * x / lam + p)
    return z


def wreck_polygon(
    x_center: float,
    length: float,
    height: float,
    seabed_x: np.ndarray,
    seabed_z: np.ndarray,
    superstructure: float | None = None,
) -> np.ndarray:
    """Side-view polygon of a wreck resting on the seabed at ``x_center`` (vertices, (n, 2)).

    The keel follows the seabed, sunk ``WRECK_EMBED`` m into it; the deck lies ``height`` m above
    the seabed at the centre; a bridge of height ``superstructure`` (default height/2) sits
    just aft of the centre. Vertices run aft-to-bow along the keel, then back along the deck.
    """
    if not (length > 0 and height > 0):
        raise SimulationError(f"a wreck needs length > 0 and height > 0; got {length}, {height}")
    sup = 0.5 * height if superstructure is None else superstructure
    half = 0.5 * length
    bed_c = float(np.interp(x_center, seabed_x, seabed_z))
    deck = bed_c - height
    keel_x = np.linspace(x_center - half, x_center + half, 13)
    keel = np.column_stack([keel_x, np.interp(keel_x, seabed_x, seabed_z) + WRECK_EMBED])
    bx0, bx1 = x_center - 0.25 * half, x_center + 0.05 * half
    upper = np.array(
        [
            [x_center + half + 0.08 * length, deck + 0.15 * height],  # bow overhang
            [x_center + half, deck],
            [bx1, deck],
            [bx1, deck - sup],  # bridge
            [bx0, deck - sup],
            [bx0, deck],
            [x_center - half, deck],
            [x_center - half - 0.03 * length, deck + 0.3 * height],  # stern
        ]
    )
    return np.vstack([keel, upper])


def _ro(a: np.ndarray) -> np.ndarray:
    a = np.ascontiguousarray(a, dtype=float)
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class World:
    """Solid geometry of a vertical section; every query is exact on the stored geometry.

    ``seabed_x`` must be a uniform, increasing grid. ``polygons`` are (n_i, 2) vertex arrays;
    ``discs`` are (x, z, r) triples.
    """

    name: str
    seabed_x: np.ndarray
    seabed_z: np.ndarray
    polygons: tuple[np.ndarray, ...] = ()
    discs: tuple[tuple[float, float, float], ...] = ()
    seamounts: tuple[Seamount, ...] = ()
    bounds: tuple[tuple[float, float], tuple[float, float]] = ((0.0, SECTION_SIZE), (0.0, SECTION_SIZE))
    _cache: dict = field(default_factory=dict, repr=False, compare=False)

    def __post_init__(self) -> None:
        sx, sz = np.asarray(self.seabed_x, float), np.asarray(self.seabed_z, float)
        if not (sx.ndim == 1 and sx.shape == sz.shape and sx.size >= 2):
            raise SimulationError("seabed_x and seabed_z must be 1-D arrays of the same length >= 2")
        d = np.diff(sx)
        if not (np.all(d > 0) and np.allclose(d, d[0], rtol=1e-9, atol=1e-9)):
            raise SimulationError("seabed_x must be a uniform increasing grid")
        if not np.all(np.isfinite(sz)):
            raise SimulationError("seabed_z must be finite")
        polys = tuple(_ro(p) for p in self.polygons)
        for i, p in enumerate(polys):
            if not (p.ndim == 2 and p.shape[1] == 2 and p.shape[0] >= 3):
                raise SimulationError(f"polygon {i} must be an (n >= 3, 2) vertex array")
        tops = (
            [float(sz.min())]
            + [float(p[:, 1].min()) for p in polys]
            + [float(z - r) for _, z, r in self.discs]
        )
        if not (min(tops) > 0):
            raise SimulationError(
                f"world {self.name!r}: an obstacle reaches the surface (top at "
                f"z = {min(tops):.3f} m); every obstacle must stay below z = 0"
            )
        object.__setattr__(self, "seabed_x", _ro(sx))
        object.__setattr__(self, "seabed_z", _ro(sz))
        object.__setattr__(self, "polygons", polys)
        object.__setattr__(self, "discs", tuple((float(a), float(b), float(c)) for a, b, c in self.discs))
        # polygon edges, stacked: a (M, 2) starts, b (M, 2) ends
        if polys:
            ea = np.vstack(polys)
            eb = np.vstack([np.roll(p, -1, axis=0) for p in polys])
        else:
            ea = eb = np.zeros((0, 2))
        self._cache["edges"] = (_ro(ea), _ro(eb))
        self._cache["poly_edges"] = tuple(
            (
                p,
                _ro(np.roll(p, -1, axis=0)),
                (float(p[:, 0].min()), float(p[:, 0].max()), float(p[:, 1].min()), float(p[:, 1].max())),
            )
            for p in polys
        )
        self._cache["dx"] = float(d[0])
        # seabed segments [a_j, b_j], stacked once (per-query stacking dominated the queries' time)
        self._cache["bed_a"] = _ro(np.column_stack([sx[:-1], sz[:-1]]))
        self._cache["bed_b"] = _ro(np.column_stack([sx[1:], sz[1:]]))
        self._cache["bed_zmin"] = _ro(np.minimum(sz[:-1], sz[1:]))
        e = self._cache["bed_b"] - self._cache["bed_a"]
        self._cache["bed_e"] = _ro(e)
        self._cache["bed_ee"] = _ro(np.einsum("ij,ij->i", e, e))
        # the same segments as contiguous columns, for the compiled loops (geometry.kernels)
        self._cache["bed_cols"] = tuple(
            _ro(v) for v in (sx[:-1], sz[:-1], sx[1:], sz[1:], e[:, 0], e[:, 1], self._cache["bed_ee"])
        )
        self._cache["bed_list"] = (sx.tolist(), sz.tolist())  # plain floats for the scalar ray march
        self._cache["disc_arr"] = _ro(np.array(self.discs, float).reshape(-1, 3))
        # every candidate segment of a fan, stacked once: the seabed's, then each polygon's edges
        # (rows [start, stop) per polygon), so that a batch of fans gathers its segments in one go
        nb = sx.size - 1
        self._cache["seg_a"] = _ro(np.vstack([self._cache["bed_a"], ea]))
        self._cache["seg_b"] = _ro(np.vstack([self._cache["bed_b"], eb]))
        starts = np.cumsum([0, *(p.shape[0] for p in polys)])
        self._cache["poly_rows"] = tuple(
            (box, np.arange(nb + starts[k], nb + starts[k + 1]))
            for k, (_, _, box) in enumerate(self._cache["poly_edges"])
        )
        # the compiled loops' view (geometry.kernels): segment columns, each polygon's rows and box
        sa, sb = self._cache["seg_a"], self._cache["seg_b"]
        self._cache["seg_cols"] = tuple(_ro(v) for v in (sa[:, 0], sa[:, 1], sb[:, 0], sb[:, 1]))
        self._cache["poly_lo"] = _ro(np.asarray(nb + starts[:-1], np.int64))
        self._cache["poly_hi"] = _ro(np.asarray(nb + starts[1:], np.int64))
        self._cache["poly_box"] = _ro(
            np.array([box for _, _, box in self._cache["poly_edges"]], float).reshape(-1, 4)
        )

    # ------------------------------------------------------------------ seabed helpers
    def seabed_depth(self, x: np.ndarray | float) -> np.ndarray:
        """Depth of the (piecewise-linear) seabed at ``x``."""
        return np.interp(x, self.seabed_x, self.seabed_z)

    def _seabed_slice(self, x_lo: float, x_hi: float) -> tuple[int, int]:
        """Index range [i0, i1) of grid points whose segments can lie in [x_lo, x_hi]."""
        x0, dx = float(self.seabed_x[0]), self._cache["dx"]
        n = self.seabed_x.size
        i0 = int(max(0, min(n - 1, math.floor((x_lo - x0) / dx))))
        i1 = int(max(0, min(n, math.ceil((x_hi - x0) / dx) + 2)))
        return i0, i1

    # ------------------------------------------------------------------ ray casting
    def _starts_in_solid(self, ox: float, oz: float) -> bool:
        """Whether a ray from (ox, oz) starts in solid: below the seabed, or inside a wreck.

        Such a ray's range is 0. Inside a wreck the ray would otherwise leave through the wreck's
        edges only after crossing the seabed under its sunk keel, a point inside the solid. A point
        exactly on a wreck's edge may count as inside (the even-odd test): 0 there too."""
        if oz >= float(self.seabed_depth(ox)):
            return True
        for poly, _, (x0, x1, z0, z1) in self._cache["poly_edges"]:
            if x0 <= ox <= x1 and z0 <= oz <= z1 and _inside_polygon(poly, ox, oz):
                return True
        return False

    def _inside_wrecks(self, points: np.ndarray, among: np.ndarray) -> np.ndarray:
        """Which of ``points`` (n, 2) with ``among`` set lie inside a wreck (the even-odd test of
        :meth:`_starts_in_solid`, per point), tested only inside each wreck's box."""
        out = np.zeros(points.shape[0], bool)
        for poly, _, (x0, x1, z0, z1) in self._cache["poly_edges"]:
            px, pz = points[:, 0], points[:, 1]
            near = among & ~out & (px >= x0) & (px <= x1) & (pz >= z0) & (pz <= z1)
            if np.any(near):
                out[near] = _inside_polygons(poly, points[near])
        return out

    def ray_cast(self, origin: np.ndarray, directions: np.ndarray, max_range: float) -> np.ndarray:
        """Distance along each unit direction (n, 2) from ``origin`` to the first solid hit.

        Returns ``inf`` where nothing is hit within ``max_range``. A ray starting inside solid
        (the seabed, a wreck or a disc) returns 0. Vectorised over beams and candidate segments.
        """
        o = np.asarray(origin, float)
        d = np.asarray(directions, float).reshape(-1, 2)
        best = np.full(d.shape[0], np.inf)
        ox, oz = float(o[0]), float(o[1])
        if self._starts_in_solid(ox, oz):
            best[:] = 0.0
            return best
        # only segments within the rays' x extent can be hit
        i0, i1 = self._seabed_slice(
            ox + max_range * min(0.0, float(d[:, 0].min())), ox + max_range * max(0.0, float(d[:, 0].max()))
        )
        # segments i0 .. i1 - 2 join the grid points i0 .. i1 - 1
        if i1 - i0 >= 2:
            j = slice(i0, i1 - 1)
            # a seabed segment can be hit only if some part of it is within reach vertically
            keep = self._cache["bed_zmin"][j] <= oz + max_range
            if np.any(keep):
                a = self._cache["bed_a"][j][keep]
                b = self._cache["bed_b"][j][keep]
                best = np.minimum(best, _ray_segments(o, d, a, b))
        for pa, pb, box in self._cache["poly_edges"]:
            if _box_distance(box, ox, oz) <= max_range:
                near = _segment_point_distance(pa, pb, o) <= max_range
                if np.any(near):
                    best = np.minimum(best, _ray_segments(o, d, pa[near], pb[near]))
        discs = self._cache["disc_arr"]
        if discs.shape[0]:
            best = np.minimum(best, _ray_discs(o, d, discs))
        best[best > max_range] = np.inf
        return best

    def fan_cast(
        self, origin: np.ndarray, first_angle: float, step: float, count: int, max_range: float
    ) -> np.ndarray:
        """Ray cast of a uniform fan: beam i points along (cos a_i, -sin a_i), a_i = first - i step.

        Same answers as :meth:`ray_cast`, faster: each candidate segment is tested only against
        the beams inside the angle it subtends from ``origin`` (plus one beam either side).
        """
        o = np.asarray(origin, float)
        ox, oz = float(o[0]), float(o[1])
        best = np.full(count, np.inf)
        if self._starts_in_solid(ox, oz):
            best[:] = 0.0
            return best
        i0, i1 = self._seabed_slice(ox - max_range, ox + max_range)
        parts_a, parts_b = [], []
        if i1 - i0 >= 2:
            j = slice(i0, i1 - 1)
            keep = self._cache["bed_zmin"][j] <= oz + max_range
            parts_a.append(self._cache["bed_a"][j][keep])
            parts_b.append(self._cache["bed_b"][j][keep])
        for pa, pb, box in self._cache["poly_edges"]:
            if _box_distance(box, ox, oz) <= max_range:
                parts_a.append(pa)
                parts_b.append(pb)
        if parts_a:
            a, b = np.vstack(parts_a), np.vstack(parts_b)
            near = _segment_point_distance(a, b, o) <= max_range
            a, b = a[near], b[near]
            if a.shape[0]:
                best = np.minimum(best, _fan_segments(o, first_angle, step, count, a, b))
        discs = self._cache["disc_arr"]
        if discs.shape[0]:
            ang = first_angle - step * np.arange(count)
            d = np.column_stack([np.cos(ang), -np.sin(ang)])
            best = np.minimum(best, _ray_discs(o, d, discs))
        best[best > max_range] = np.inf
        return best

    def fan_casts(
        self, origins: np.ndarray, first_angles: np.ndarray, step: float, count: int, max_range: float
    ) -> np.ndarray:
        """:meth:`fan_cast` from each of m origins (m, 2), fan i starting at ``first_angles[i]``:
        (m, count), the same numbers, in one pass (the closed loop casts a control interval's
        scans together). Each origin keeps its own candidate segments (the order in which they are
        tested does not matter: each beam keeps the least hit); the per-(beam, segment) arithmetic
        is :meth:`fan_cast`'s, run over all origins' pairs at once."""
        org = np.asarray(origins, float).reshape(-1, 2)
        first = np.asarray(first_angles, float).reshape(-1)
        m = org.shape[0]
        solid = org[:, 1] >= np.interp(org[:, 0], self.seabed_x, self.seabed_z)
        solid |= self._inside_wrecks(org, ~solid)
        if not self.discs:  # the whole cast compiled (geometry.kernels), the same numbers
            return kernels().fan_casts(
                org[:, 0].copy(),
                org[:, 1].copy(),
                first,
                solid,
                float(step),
                int(count),
                float(max_range),
                float(self.seabed_x[0]),
                self._cache["dx"],
                self._cache["bed_zmin"],
                *self._cache["seg_cols"],
                self._cache["poly_lo"],
                self._cache["poly_hi"],
                self._cache["poly_box"],
            )
        best = np.full((m, count), np.inf)
        rows: list[np.ndarray] = []
        owner: list[int] = []
        zmin = self._cache["bed_zmin"]
        for i in range(m):
            if solid[i]:
                best[i] = 0.0
                continue
            ox, oz = float(org[i, 0]), float(org[i, 1])
            i0, i1 = self._seabed_slice(ox - max_range, ox + max_range)
            if i1 - i0 >= 2:
                rows.append(np.flatnonzero(zmin[i0 : i1 - 1] <= oz + max_range) + i0)
            for box, prow in self._cache["poly_rows"]:
                if _box_distance(box, ox, oz) <= max_range:
                    rows.append(prow)
            owner.extend([i] * (len(rows) - len(owner)))
        if rows:
            sizes = [r.size for r in rows]
            idx = np.concatenate(rows)
            io = np.repeat(np.array(owner, np.int64), sizes)
            best = np.minimum(best, self._fans_hits(org, first, step, count, max_range, idx, io))
        discs = self._cache["disc_arr"]
        if discs.shape[0]:
            for i in np.flatnonzero(~solid).tolist():
                ang = first[i] - step * np.arange(count)
                d = np.column_stack([np.cos(ang), -np.sin(ang)])
                best[i] = np.minimum(best[i], _ray_discs(org[i], d, discs))
        best[best > max_range] = np.inf
        return best

    def _fans_hits(
        self,
        org: np.ndarray,
        first: np.ndarray,
        step: float,
        count: int,
        max_range: float,
        idx: np.ndarray,
        io: np.ndarray,
    ) -> np.ndarray:
        """:func:`._fans_segments` of the candidate segments ``idx`` of fans ``io`` nearer than
        ``max_range`` to their origins, the pair loops compiled (:mod:`._kernels`, the same
        arithmetic): the segments' subtended beam ranges and the beams' directions in numpy."""
        k = kernels()
        sa, sb = self._cache["seg_a"], self._cache["seg_b"]
        ax, az, bx, bz = sa[idx, 0], sa[idx, 1], sb[idx, 0], sb[idx, 1]
        near = k.segments_points_distance(ax, az, bx, bz, org[io, 0], org[io, 1]) <= max_range
        ax, az, bx, bz, io = ax[near], az[near], bx[near], bz[near], io[near]
        best = np.full((org.shape[0], count), np.inf)
        if not io.size:
            return best
        ox, oz, fj = org[io, 0], org[io, 1], first[io]
        pa = np.arctan2(oz - az, ax - ox)  # angle in the pitch convention
        pb = np.arctan2(oz - bz, bx - ox)
        lo, hi = np.minimum(pa, pb), np.maximum(pa, pb)
        wraps = hi - lo > np.pi  # straddles the branch cut: test every beam
        ilo = np.where(wraps, 0, np.floor((fj - hi) / step) - 1)
        ihi = np.where(wraps, count - 1, np.ceil((fj - lo) / step) + 1)
        ilo = np.clip(ilo, 0, count - 1).astype(np.int64)
        ihi = np.clip(ihi, -1, count - 1).astype(np.int64)
        ang = first[:, None] - step * np.arange(count)[None, :]
        return k.fans_segments_min(
            org[:, 0].copy(), org[:, 1].copy(), ax, az, bx, bz, io, ilo, ihi, np.cos(ang), np.sin(ang), best
        )

    def altimeter(self, state: np.ndarray, max_range: float = 1000.0) -> float | None:
        """Sonar altimeter: range from O_B down the body Z axis (sin theta, cos theta), Eq. (25).

        ``None`` when nothing is within ``max_range``.
        """
        x, z, th = float(state[0]), float(state[1]), float(state[2])
        r = self._altimeter_ray(x, z, math.sin(th), math.cos(th), max_range)
        return None if not math.isfinite(r) else float(r)

    def altimeters(self, states: np.ndarray, max_range: float = 1000.0) -> np.ndarray:
        """:meth:`altimeter` of each row of ``states`` (n, 3), NaN for None, the same numbers.

        The seabed part is one vectorised ray cast of all n rays over the union of their seabed
        segments (with the per-pair arithmetic of the march of :meth:`_altimeter_ray`; the extra
        segments lie beyond each ray's first hit or outside its x-extent); rays that start in
        solid or point up, wrecks and discs go through the per-ray code.
        """
        S = np.asarray(states, float).reshape(-1, 3)
        n = S.shape[0]
        out = np.full(n, np.nan)
        if n == 0:
            return out
        ox, oz = S[:, 0], S[:, 1]
        # the scalar path takes math.sin/math.cos of the pitch: use the same values
        dx = np.array([math.sin(float(v)) for v in S[:, 2]])
        dz = np.array([math.cos(float(v)) for v in S[:, 2]])
        easy = (dz > 0) & (oz < np.interp(ox, self.seabed_x, self.seabed_z))
        easy &= ~self._inside_wrecks(S[:, :2], easy)  # inside a wreck: the per-ray code's 0
        if not self.discs and np.all(easy):  # compiled (geometry.kernels), the same numbers
            xe = ox + max_range * dx
            i0, i1 = self._seabed_slice(
                float(min(ox.min(), xe.min())) - self._cache["dx"],
                float(max(ox.max(), xe.max())) + self._cache["dx"],
            )
            return kernels().altimeters(
                ox.copy(),
                oz.copy(),
                dx,
                dz,
                i0,
                max(i0, i1 - 1),
                *self._cache["bed_cols"][:4],
                *self._cache["seg_cols"],
                self._cache["poly_lo"],
                self._cache["poly_hi"],
                self._cache["poly_box"],
                float(max_range),
            )
        best = np.full(n, np.inf)
        if np.any(easy):
            xe = ox[easy] + max_range * dx[easy]
            i0, i1 = self._seabed_slice(
                float(min(ox[easy].min(), xe.min())) - self._cache["dx"],
                float(max(ox[easy].max(), xe.max())) + self._cache["dx"],
            )
            j1 = max(i0, i1 - 1)
            if j1 > i0:
                ax, az, bx, bz = self._cache["bed_cols"][:4]
                best[easy] = kernels().rays_segments_min(
                    ax, az, bx, bz, i0, j1, ox[easy], oz[easy], dx[easy], dz[easy]
                )
        # an easy ray needs the per-ray code only near a wreck (its box nearer than the seabed
        # hit; np.hypot and math.hypot may differ in the last bit, hence the margin) or a disc
        thr = np.minimum(best, max_range)
        slow = ~easy
        if self.discs:
            slow[:] = True
        for _, _, (x0, x1, z0, z1) in self._cache["poly_edges"]:
            bd = np.hypot(
                np.maximum(np.maximum(x0 - ox, 0.0), ox - x1), np.maximum(np.maximum(z0 - oz, 0.0), oz - z1)
            )
            slow |= bd * (1.0 - 1e-12) <= thr
        fast = ~slow
        out[fast] = np.where(best[fast] <= max_range, best[fast], np.nan)
        for k in np.flatnonzero(slow).tolist():
            x, z, sx, cz = float(ox[k]), float(oz[k]), float(dx[k]), float(dz[k])
            if easy[k]:
                r = self._ray_solids(x, z, sx, cz, max_range, float(best[k]))
            else:
                r = self._altimeter_ray(x, z, sx, cz, max_range)
            out[k] = r if math.isfinite(r) else np.nan
        return out

    def _altimeter_ray(self, ox: float, oz: float, dx: float, dz: float, max_range: float) -> float:
        """:meth:`ray_cast` of the one ray (dx, dz), dz > 0, with the same arithmetic per segment.

        The seabed is a graph z(x) and the ray starts above it, so along the ray x moves one way
        and the first seabed segment hit in that order is the nearest: the march stops there
        (after also testing the next segment, which shares the hit's end point). A polygon is
        tested only if its box is nearer than that hit (the box distance bounds its hits from below).
        """
        if not (dz > 0) or self._starts_in_solid(ox, oz):
            return float(self.ray_cast(np.array([ox, oz]), np.array([[dx, dz]]), max_range)[0])
        best = _march_seabed(self._cache["bed_list"], self._cache["dx"], ox, oz, dx, dz, max_range)
        return self._ray_solids(ox, oz, dx, dz, max_range, best)

    def _ray_solids(self, ox: float, oz: float, dx: float, dz: float, max_range: float, best: float) -> float:
        """The one ray's hit: min(best, first hit on the wrecks and discs), inf past max_range."""
        o = np.array([ox, oz])
        for pa, pb, box in self._cache["poly_edges"]:
            if _box_distance(box, ox, oz) <= min(best, max_range):
                near = _segment_point_distance(pa, pb, o) <= max_range
                if np.any(near):
                    best = min(best, float(_ray_segments(o, np.array([[dx, dz]]), pa[near], pb[near])[0]))
        discs = self._cache["disc_arr"]
        if discs.shape[0]:
            best = min(best, float(_ray_discs(o, np.array([[dx, dz]]), discs)[0]))
        return best if best <= max_range else math.inf

    # ------------------------------------------------------------------ distances
    def distance(self, p: np.ndarray) -> float:
        """Signed distance from point ``p`` to the solid: > 0 in water, < 0 inside solid."""
        px, pz = float(p[0]), float(p[1])
        gap = float(self.seabed_depth(px)) - pz  # vertical gap: an upper bound on the distance
        reach = abs(gap) + self._cache["dx"]
        i0, i1 = self._seabed_slice(px - reach, px + reach)
        j = slice(i0, max(i0, i1 - 1))
        a = self._cache["bed_a"][j]
        dbed = (
            float(np.min(_point_distance_pre(a, self._cache["bed_e"][j], self._cache["bed_ee"][j], px, pz)))
            if a.size
            else abs(gap)
        )
        return self._solids_distance(px, pz, dbed if gap >= 0 else -dbed)

    def _solids_distance(self, px: float, pz: float, best: float) -> float:
        """min(best, signed distance to the wrecks and discs) at (px, pz)."""
        for poly, eb, box in self._cache["poly_edges"]:
            if _box_distance(box, px, pz) > best:
                continue  # the box bounds the distance from below: cannot be nearer
            dp = float(np.min(_segment_point_distance(poly, eb, np.array([px, pz]))))
            if _inside_polygon(poly, px, pz):
                dp = -dp
            best = min(best, dp)
        for cx, cz, r in self.discs:
            best = min(best, math.hypot(px - cx, pz - cz) - r)
        return best

    def clearance(self, state: np.ndarray, radius: float) -> float:
        """Exact clearance of the collision disc B(p, radius) to the solid (negative: overlap)."""
        return self.distance(np.asarray(state, float)[:2]) - radius

    def clearances(self, states: np.ndarray, radius: float) -> np.ndarray:
        """:meth:`clearance` of each row of ``states`` (n, >= 2), the same numbers, in one pass.

        The seabed part runs once over the union of the points' segment slices (a superset of
        each point's own: the extra segments lie beyond its vertical gap, so they never give its
        minimum), with the per-pair arithmetic of :meth:`distance`; wrecks and discs as there.
        """
        P = np.ascontiguousarray(np.asarray(states, float)[:, :2])
        if P.shape[0] == 0:
            return np.zeros(0)
        px, pz = P[:, 0], P[:, 1]
        gap = np.interp(px, self.seabed_x, self.seabed_z) - pz
        reach = np.abs(gap) + self._cache["dx"]
        # the union of the points' slices: _seabed_slice is monotone in each bound, so the
        # lowest start is the start of the lowest x - reach (and the highest end likewise)
        i0 = self._seabed_slice(float(np.min(px - reach)), 0.0)[0]
        i1 = self._seabed_slice(0.0, float(np.max(px + reach)))[1]
        ax, az, _, _, ex, ez, ee = self._cache["bed_cols"]
        # seabed over the union slice (|gap| where it is empty), then each polygon whose box is
        # within the distance so far (the box bounds the distance from below), negative inside
        out = kernels().clearances(
            px.copy(),
            pz.copy(),
            gap,
            i0,
            max(i0, i1 - 1),
            ax,
            az,
            ex,
            ez,
            ee,
            *self._cache["seg_cols"],
            self._cache["poly_lo"],
            self._cache["poly_hi"],
            self._cache["poly_box"],
        )
        for k in range(P.shape[0] if self.discs else 0):
            for cx, cz, r in self.discs:
                out[k] = min(out[k], math.hypot(px[k] - cx, pz[k] - cz) - r)
        return out - radius

    def top_depth(self, x_lo: float, x_hi: float) -> float:
        """Shallowest solid depth over x in [x_lo, x_hi] (for plots and scenario checks)."""
        i0, i1 = self._seabed_slice(x_lo, x_hi)
        top = float(self.seabed_z[i0:i1].min())
        for p in self.polygons:
            m = (p[:, 0] >= x_lo) & (p[:, 0] <= x_hi)
            if np.any(m):
                top = min(top, float(p[m, 1].min()))
        for cx, cz, r in self.discs:
            if x_lo - r <= cx <= x_hi + r:
                top = min(top, cz - r)
        return top


# ---------------------------------------------------------------------- named worlds


def _grid() -> np.ndarray:
    return np.arange(0.0, SECTION_SIZE + 0.5 * SEABED_DX, SEABED_DX)


def flat_world(
    depth: float = BASE_DEPTH, discs: tuple[tuple[float, float, float], ...] = (), name: str = "flat"
) -> World:
    """A flat seabed at ``depth`` (and optional disc obstacles)."""
    x = _grid()
    return World(name=name, seabed_x=x, seabed_z=np.full_like(x, depth), discs=discs)


#: The paper's scenario (Sec. IV): seamount A before waypoint 1; seamount B on leg 3
#: (waypoint 2 -> 3) carrying a wreck whose bridge stands above the leg, so the vehicle must
#: climb. The paper says only "seamounts and shipwrecks are located randomly"; its Fig. 4
#: times (first seamount before 82 s, wreck at about 155-168 s at 20 m/s) fix the x positions.
TASE2024_SEAMOUNTS = (
    Seamount(x=800.0, height=188.0, width=340.0),  # crest at z ~ 1262, 38 m above the leg
    Seamount(x=3300.0, height=150.0, width=250.0),  # crest at z ~ 1300 under leg 3 (z ~ 1279)
    Seamount(x=6500.0, height=260.0, width=600.0),  # scenery beyond the mission
)
TASE2024_WRECK = dict(x_center=3300.0, length=90.0, height=22.0, superstructure=10.0)


def tase2024_world(seed: int = 0) -> World:
    """The paper's scenario. ``seed`` only changes the seabed roughness (2 m amplitude)."""
    x = _grid()
    z = seabed_profile(x, TASE2024_SEAMOUNTS, BASE_DEPTH, roughness=2.0, seed=seed)
    wreck = wreck_polygon(seabed_x=x, seabed_z=z, **TASE2024_WRECK)
    return World(name="tase2024", seabed_x=x, seabed_z=z, polygons=(wreck,), seamounts=TASE2024_SEAMOUNTS)


def seamounts_world(seed: int = 0, count: int = 8) -> World:
    """Seeded random seamounts (heights 60-220 m) along the section, a wreck on every other one."""
    rng = np.random.default_rng(seed)
    xs = np.sort(rng.uniform(400.0, SECTION_SIZE - 400.0, count))
    mounts = tuple(
        Seamount(float(c), float(rng.uniform(60.0, 220.0)), float(rng.uniform(150.0, 450.0))) for c in xs
    )
    x = _grid()
    z = seabed_profile(x, mounts, BASE_DEPTH, roughness=3.0, seed=seed)
    wrecks = tuple(
        wreck_polygon(
            m.x + float(rng.uniform(-0.3, 0.3)) * m.width,
            float(rng.uniform(40.0, 120.0)),
            float(rng.uniform(10.0, 25.0)),
            x,
            z,
        )
        for m in mounts[::2]
    )
    return World(name="seamounts", seabed_x=x, seabed_z=z, polygons=wrecks, seamounts=mounts)


def make_world(design: Design) -> World:
    """The world named by ``[world]`` of a design."""
    name, seed = design.world.name, design.world.seed
    if name == "tase2024":
        return tase2024_world(seed)
    if name == "flat":
        return flat_world()
    if name == "seamounts":
        return seamounts_world(seed)
    raise SimulationError(f"unknown world {name!r}; worlds are tase2024, flat, seamounts")
