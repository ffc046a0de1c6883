"""Seeded uncharted worlds of ``[world.unknown]``'s class, and just outside it.

A draw is a bump field b on the world's seabed grid: a few trapezoidal bumps whose flanks rise at
the slope ``slope`` (tan alpha of the class, or 1.5 alpha* just outside it) to plateaus no higher
than ``height``. The field is piecewise linear on the grid, so |b'| <= tan(alpha) and 0 <= b <= H
hold exactly where the simulator's seabed polyline is sampled. The bumped seabed is the chart's
minus b (z down); wrecks and discs stay as charted. The sonar and the clearance see it because
it *is* the world's seabed polyline (:class:`.world.World` casts and measures on it).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .world import World

__all__ = ["BumpField", "bump_field", "draw_bumps", "uncharted_world", "OUTSIDE_FACTOR"]

#: how far outside the class the "just outside" draws lie (slope 1.5 alpha*, height 1.5 H*)
OUTSIDE_FACTOR = 1.5


@dataclass(frozen=True)
class BumpField:
    """b on the seabed grid, with the class it was drawn for."""

    x: np.ndarray
    b: np.ndarray
    slope_deg: float
    height: float
    seed: int

    def max_slope(self) -> float:
        """The largest |b'| of the field (tan of the steepest flank)."""
        return float(np.max(np.abs(np.diff(self.b) / np.diff(self.x)))) if self.b.size > 1 else 0.0


def draw_bumps(
    x: np.ndarray,
    slope_deg: float,
    height: float,
    seed: int,
    count: int = 4,
    span: tuple[float, float] | None = None,
) -> BumpField:
    """``count`` bumps of the class (slope_deg, height) at seeded places of ``span`` (default: the
    grid): each a plateau of a seeded height in [H/2, H] between flanks at the class's slope. The
    field is the pointwise max of the bumps, which keeps both bounds."""
    _check_class(slope_deg, height)
    rng = np.random.default_rng(seed)
    lo, hi = span if span is not None else (float(x[0]), float(x[-1]))
    bumps = []
    for _ in range(count):
        top = float(rng.uniform(0.5, 1.0)) * height
        width = float(rng.uniform(0.0, 200.0))  # plateau
        bumps.append((float(rng.uniform(lo, hi)), width, top))
    return bump_field(x, slope_deg, height, bumps, seed)


def _check_class(slope_deg: float, height: float) -> None:
    if not (0 < slope_deg < 90 and 0 < height < math.inf):
        raise ValueError(f"a bump class needs 0 < slope < 90 deg and height > 0; got {slope_deg}, {height}")


def bump_field(
    x: np.ndarray,
    slope_deg: float,
    height: float,
    bumps: Sequence[tuple[float, float, float]],
    seed: int = -1,
) -> BumpField:
    """The field of the given bumps, each (centre [m], plateau width [m], plateau height [m])
    with 0 <= height <= H, between flanks at ``slope_deg`` (the falsifier's explicit worlds; a
    seeded draw is :func:`draw_bumps`, ``seed`` -1 when there is none). In the class by
    construction: the pointwise max of the bumps, clipped step by step to the slope."""
    _check_class(slope_deg, height)
    tan = math.tan(math.radians(slope_deg))
    b = np.zeros_like(x, dtype=float)
    for centre, width, top in bumps:
        if not (math.isfinite(centre) and 0.0 <= width < math.inf and 0.0 <= top <= height):
            raise ValueError(
                f"a bump needs a finite centre, a plateau width >= 0 and 0 <= height <= {height:g}; "
                f"got {(centre, width, top)}"
            )
        ramp = top / tan
        d = np.abs(x - centre) - 0.5 * width
        b = np.maximum(b, np.clip(top - tan * np.maximum(d, 0.0), 0.0, top) * (d < ramp))
    # on the grid the field is piecewise linear: clip each step to the slope (a plateau's edge or
    # the max of two flanks can steepen a step by rounding); from the left, then the right
    dx = np.diff(x)
    for i in range(1, b.size):
        b[i] = min(b[i], b[i - 1] + tan * dx[i - 1])
    for i in range(b.size - 2, -1, -1):
        b[i] = min(b[i], b[i + 1] + tan * dx[i])
    return BumpField(np.asarray(x, float), np.clip(b, 0.0, height), slope_deg, height, seed)


def uncharted_world(chart: World, field: BumpField) -> World:
    """The chart with its seabed raised by the field (the field's grid must be the chart's)."""
    if not np.array_equal(field.x, chart.seabed_x):
        raise ValueError("the bump field must be drawn on the chart's seabed grid")
    return World(
        name=f"{chart.name}+uncharted",
        seabed_x=chart.seabed_x,
        seabed_z=np.asarray(chart.seabed_z) - field.b,
        polygons=chart.polygons,
        discs=chart.discs,
        seamounts=chart.seamounts,
        bounds=chart.bounds,
    )
