"""Hypothesis strategies: designs, inputs in U, heave sequences, states and observations.

Every strategy builds valid values by construction (no ``assume``); the bounds a design key may
take come from the design's own validation (:func:`_valid_range` asks it), not a second copy of
its rules. This module needs hypothesis; the checks of :mod:`.checks` do not.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from hypothesis import strategies as st
from hypothesis.errors import InvalidArgument

from ..design import MAX_MAGNITUDE, MIN_MAGNITUDE, Design, load_preset
from ..errors import DesignError

_INF = math.inf

__all__ = [
    "VARIABLE_KEYS",
    "DEFAULT_VARY",
    "designs",
    "input_sequences",
    "disturbance_sequences",
    "initial_states",
    "observations",
    "next_height",
]


@dataclass(frozen=True)
class _Key:
    """How one file key of a design is varied: a factor range around the base value. Which values
    are valid is not restated here: :func:`_valid_range` asks the design's own validation."""

    factor: tuple[float, float]
    integer: bool = False
    matrix: bool = False  # a weight: scaled as a whole by a positive factor (stays PD)


_KEYS: dict[str, _Key] = {
    "limits.surge_max": _Key((0.025, 1.5)),
    "limits.surge_min": _Key((0.0, 1.0)),
    "limits.heave_max": _Key((0.0, 2.5)),
    "limits.pitch_rate_max_deg": _Key((0.2, 3.0)),
    "limits.pitch_max_deg": _Key((0.5, 1.5)),
    "mpc.dt": _Key((0.05, 2.0)),
    "mpc.horizon": _Key((0.2, 2.0), integer=True),
    "mpc.safe_distance": _Key((0.0, 2.0)),
    "vehicle.collision_radius": _Key((0.25, 2.0)),
    "mpc.Q": _Key((0.1, 10.0), matrix=True),
    "mpc.R": _Key((0.1, 10.0), matrix=True),
    "mpc.P": _Key((0.1, 10.0), matrix=True),
    "terminal.k1": _Key((0.25, 4.0)),
    "terminal.k2": _Key((0.25, 4.0)),
}
#: the file keys :func:`designs` can vary
VARIABLE_KEYS: tuple[str, ...] = tuple(_KEYS)
#: the keys varied by default: those Lemma 1, Property 1 and (33) depend on
DEFAULT_VARY: tuple[str, ...] = ("limits.surge_max", "limits.heave_max", "mpc.dt", "mpc.horizon")


def _raw_value(d: Design, key: str) -> Any:
    node: Any = d.raw
    for part in key.split("."):
        node = node[part]
    return node


def _scaled_matrix(value: Any, s: float) -> Any:
    return [_scaled_matrix(v, s) for v in value] if isinstance(value, list) else float(value) * s


def _file_value(d: Design, key: str, v: float) -> Any:
    """The file value for draw ``v`` (a factor for weights, an int for integer keys)."""
    spec = _KEYS[key]
    if spec.matrix:
        return _scaled_matrix(_raw_value(d, key), v)
    return int(v) if spec.integer else float(v)


def _valid(d: Design, key: str, v: float) -> bool:
    """Whether the design's validation accepts ``v`` for ``key`` (the one source of the rules)."""
    try:
        d.replace(key, _file_value(d, key, v))
    except DesignError:
        return False
    return True


def _boundary(d: Design, key: str, good: float, bad: float) -> float:
    """The valid value nearest ``bad`` on the segment from a valid ``good`` (every rule on one key
    is an interval, so bisection finds its end; to a relative 2^-40)."""
    integer = _KEYS[key].integer
    for _ in range(80):
        if integer and abs(bad - good) <= 1:
            return good
        mid = 0.5 * (good + bad)
        if integer:
            mid = float(math.floor(mid) if bad > good else math.ceil(mid))
        if mid in (good, bad) or abs(bad - good) <= 2.0**-40 * max(1.0, abs(good)):
            return good
        if _valid(d, key, mid):
            good = mid
        else:
            bad = mid
    return good


def _range(d: Design, key: str, ranges: dict[str, tuple[float, float]]) -> tuple[float, float]:
    """[lo, hi] of valid draws for ``key``: the factor range around the base value (or
    ``ranges[key]``), cut where the design's validation starts rejecting."""
    spec = _KEYS[key]
    base = 1.0 if spec.matrix else float(_raw_value(d, key))
    if key in ranges:
        lo, hi = (float(v) for v in ranges[key])
    else:
        lo, hi = sorted((base * spec.factor[0], base * spec.factor[1]))
    if spec.integer:
        lo, hi = float(math.ceil(lo)), float(math.floor(hi))
    inside = [
        v
        for v in (base, lo, hi, 0.5 * (lo + hi))
        if lo <= v <= hi and (not spec.integer or v == math.floor(v))
    ]
    good = next((v for v in inside if _valid(d, key, v)), None)
    if good is None:
        raise InvalidArgument(
            f"designs: no valid value of {key} in the requested range "
            f"{ranges.get(key, (lo, hi))} (the design's validation rejects "
            "its ends and its middle); widen it"
        )
    lo = lo if _valid(d, key, lo) else _boundary(d, key, good, lo)
    hi = hi if _valid(d, key, hi) else _boundary(d, key, good, hi)
    return lo, hi


@st.composite
def _design_draw(
    draw: Any, base: Design, vary: tuple[str, ...], ranges: dict[str, tuple[float, float]]
) -> Design:
    d = base
    for key in vary:
        lo, hi = _range(d, key, ranges)
        if _KEYS[key].integer:
            v: float = float(draw(st.integers(int(lo), int(hi))))
        else:
            v = draw(st.floats(lo, hi, allow_nan=False, allow_infinity=False))
            if 0 < abs(v) < MIN_MAGNITUDE:  # the rules take 0 or a magnitude >= MIN_MAGNITUDE
                v = 0.0 if lo <= 0.0 <= hi else math.copysign(MIN_MAGNITUDE, v)
        d = d.replace(key, _file_value(d, key, v))
    return d


def designs(
    base: Design | None = None,
    vary: Sequence[str] = DEFAULT_VARY,
    ranges: dict[str, tuple[float, float]] | None = None,
) -> st.SearchStrategy[Design]:
    """Valid variants of ``base`` (default: the preset ``tase2024``).

    Each key of ``vary`` (file key names, see :data:`VARIABLE_KEYS`) is drawn, in order, from its
    factor range around the base value (surge_max x[0.025, 1.5], heave_max x[0, 2.5], dt
    x[0.05, 2], horizon x[0.2, 2], weights Q/R/P scaled as a whole by x[0.1, 10], ...) or from
    ``ranges[key] = (lo, hi)`` in file units, cut to the values the design's own validation
    accepts given the design drawn so far (e.g. surge_max >= surge_min, pitch_max_deg above the
    steepest leg and below 90): the rules live in :mod:`rnmpc_verify.design` only. Every draw
    is re-validated by :meth:`Design.replace`.
    """
    base = base if base is not None else load_preset()
    if not isinstance(base, Design):
        raise InvalidArgument(f"designs: base must be a Design (load_design(...)); got {type(base).__name__}")
    vary = tuple(vary)
    bad = [k for k in vary if k not in _KEYS]
    if bad:
        raise InvalidArgument(f"designs: cannot vary {bad}; variable keys are {', '.join(VARIABLE_KEYS)}")
    ranges = dict(ranges or {})
    for k, r in ranges.items():
        if k not in _KEYS:
            raise InvalidArgument(
                f"designs: ranges names unknown key {k!r}; variable keys are {', '.join(VARIABLE_KEYS)}"
            )
        lo, hi = r
        if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi):
            raise InvalidArgument(f"designs: ranges[{k!r}] must be finite (lo, hi) with lo <= hi; got {r}")
        if k not in vary:
            vary = vary + (k,)
        _range(base, k, ranges)  # an empty intersection fails now, not at the first draw
    return _design_draw(base, vary, ranges)


def _bounded(lo: float, hi: float) -> st.SearchStrategy[float]:
    """A float in [lo, hi], the endpoints drawn often (worst cases sit on the bounds)."""
    if lo == hi:
        return st.just(float(lo))
    return st.one_of(
        st.sampled_from((float(lo), float(hi))), st.floats(lo, hi, allow_nan=False, allow_infinity=False)
    )


def _check_design(d: Any, who: str) -> None:
    if not isinstance(d, Design):
        raise InvalidArgument(f"{who}: design must be a Design (load_design(...)); got {type(d).__name__}")


def _check_n(n: Any, who: str) -> None:
    if not (isinstance(n, int) and not isinstance(n, bool) and n >= 1):
        raise InvalidArgument(f"{who}: n must be an integer >= 1; got {n!r}")


def input_sequences(design: Design, n: int) -> st.SearchStrategy[np.ndarray]:
    """Input sequences ``(n, 2)`` = [u, q] inside U (14): u_min <= u <= u_bar, |q| <= q_bar."""
    _check_design(design, "input_sequences")
    _check_n(n, "input_sequences")
    lim = design.limits
    step = st.tuples(
        _bounded(lim.surge_min, lim.surge_max), _bounded(-lim.pitch_rate_max, lim.pitch_rate_max)
    )
    return st.lists(step, min_size=n, max_size=n).map(lambda v: np.array(v, dtype=float).reshape(n, 2))


def disturbance_sequences(
    design: Design, n: int, bound: float | None = None, segments: int | None = None
) -> st.SearchStrategy[np.ndarray]:
    """Heave samples ``(n,)`` with |w_k| <= ``bound`` (default w_bar: Assumption 1 by construction).

    A ``bound`` above w_bar breaks Assumption 1 on purpose (to see a bound fail). With
    ``segments``, the sequence is piecewise constant with at most that many runs (a sustained
    heave, which is what drives a closed loop off its plan, is then a likely draw).
    """
    _check_design(design, "disturbance_sequences")
    _check_n(n, "disturbance_sequences")
    b = design.limits.heave_max if bound is None else bound
    if not (isinstance(b, (int, float)) and math.isfinite(b) and b >= 0):
        raise InvalidArgument(f"disturbance_sequences: bound must be a finite number >= 0; got {bound!r}")
    value = _bounded(-float(b), float(b))
    if segments is None:
        return st.lists(value, min_size=n, max_size=n).map(lambda v: np.array(v, dtype=float))
    if not (isinstance(segments, int) and segments >= 1):
        raise InvalidArgument(f"disturbance_sequences: segments must be an integer >= 1; got {segments!r}")
    return st.builds(
        _piecewise,
        st.lists(value, min_size=1, max_size=min(segments, n)),
        st.lists(st.integers(1, n), min_size=min(segments, n), max_size=min(segments, n)),
        st.just(n),
    )


def _piecewise(values: list[float], lengths: list[int], n: int) -> np.ndarray:
    """Runs of ``values`` with the given lengths, the last run filling up to n samples."""
    out: list[float] = []
    for v, m in zip(values, lengths, strict=False):
        out += [v] * m
    out += [values[-1]] * max(0, n - len(out))
    return np.array(out[:n], dtype=float)


def initial_states(design: Design) -> st.SearchStrategy[np.ndarray]:
    """States [x, z, theta] in the workspace with |theta| <= theta_bar (13)."""
    _check_design(design, "initial_states")
    (x0, x1), (z0, z1) = design.mission.workspace
    tb = design.limits.pitch_max
    return st.tuples(st.floats(x0, x1), st.floats(z0, z1), _bounded(-tb, tb)).map(
        lambda v: np.array(v, dtype=float)
    )


@st.composite
def _observation_draw(draw: Any, design: Design, max_circles: int) -> Any:
    from ..control.base import Circle, Observation

    x = draw(initial_states(design))
    refs = design.mission.reference_pitches()
    wp = draw(st.integers(0, len(design.mission.waypoints) - 1))
    tx, tz = design.mission.waypoints[wp]
    reach = design.mpc.horizon * design.limits.surge_max * design.mpc.dt + design.vehicle.collision_radius
    circles = []
    for _ in range(draw(st.integers(0, max_circles))):
        ang = draw(st.floats(-math.pi, math.pi))
        dist = draw(st.floats(0.0, 2.0 * reach + 50.0))
        r = draw(st.floats(0.5, 150.0))
        circles.append(Circle(float(x[0] + dist * math.cos(ang)), float(x[1] + dist * math.sin(ang)), r))
    return Observation(
        t=0.0,
        state=x,
        waypoint_index=wp,
        target=(float(tx), float(tz), float(refs[wp])),
        circles=tuple(circles),
    )


def observations(design: Design, max_circles: int = 3) -> st.SearchStrategy[Any]:
    """Controller observations: a state from :func:`initial_states`, a waypoint of the mission as
    target (with its Eq. 1 pitch), and up to ``max_circles`` obstacle circles within reach of the
    horizon, overlapping the vehicle or not (a controller must answer inside U either way)."""
    _check_design(design, "observations")
    if not (isinstance(max_circles, int) and max_circles >= 0):
        raise InvalidArgument(f"observations: max_circles must be an integer >= 0; got {max_circles!r}")
    return _observation_draw(design, max_circles)


# =========================================================================== the whole design space

#: Every scalar rule of :func:`rnmpc_verify.design.design_from_dict`, as (valid lo, valid hi,
#: lo excluded, hi excluded), and the decades :func:`any_design` reaches inside it (log-uniform
#: magnitudes; a closed end is also drawn exactly). tests/property/test_every_design.py checks each
#: end against the validator, so a rule changed there fails here. Every number is also at most
#: :data:`~rnmpc_verify.design.MAX_MAGNITUDE` in magnitude (the horizon excepted).
ANY_DESIGN_RULES: dict[str, tuple[float, float, bool, bool]] = {
    "vehicle.collision_radius": (0.0, MAX_MAGNITUDE, True, False),
    "vehicle.sonar_offset": (0.0, MAX_MAGNITUDE, False, False),
    "limits.surge_max": (0.0, MAX_MAGNITUDE, True, False),
    "limits.pitch_rate_max_deg": (0.0, MAX_MAGNITUDE, True, False),
    "limits.pitch_max_deg": (0.0, 90.0, True, True),
    "limits.heave_max": (0.0, MAX_MAGNITUDE, False, False),
    "mpc.dt": (0.0, MAX_MAGNITUDE, True, False),
    "mpc.horizon": (1, _INF, False, False),  # an int: no magnitude rule
    "mpc.safe_distance": (0.0, MAX_MAGNITUDE, False, False),
    "terminal.pitch_max_deg": (0.0, 90.0, True, True),
    "terminal.epsilon": (0.0, MAX_MAGNITUDE, True, False),
    "terminal.epsilon_f": (0.0, MAX_MAGNITUDE, True, False),
    "terminal.k1": (-MAX_MAGNITUDE, MAX_MAGNITUDE, False, False),
    "terminal.k2": (-MAX_MAGNITUDE, MAX_MAGNITUDE, False, False),
    "sonar.half_swath_deg": (0.0, 180.0, True, True),
    "sonar.range": (0.0, MAX_MAGNITUDE, True, False),
    "sonar.rate_hz": (0.0, MAX_MAGNITUDE, True, False),
    "mission.arrival_radius": (0.0, MAX_MAGNITUDE, True, False),
}
#: the decades drawn for each unbounded magnitude (10**lo .. 10**hi); horizon: 1 .. 200
ANY_DESIGN_DECADES: dict[str, tuple[float, float]] = {
    "vehicle.collision_radius": (-3, 4),
    "vehicle.sonar_offset": (-3, 3),
    "limits.surge_max": (-4, 4),
    "limits.pitch_rate_max_deg": (-4, 4),
    "limits.heave_max": (-9, 3),
    "mpc.dt": (-3, 1),
    "mpc.safe_distance": (-3, 3),
    "terminal.epsilon": (-9, 6),
    "terminal.epsilon_f": (-12, 9),
    "terminal.k1": (-9, 6),
    "terminal.k2": (-9, 6),
    "sonar.range": (-2, 5),
    "sonar.rate_hz": (-3, 3),
    "mission.arrival_radius": (-4, 5),
    "weights": (-9, 9),
}
ANY_DESIGN_MAX_HORIZON = 200
#: smallest angle drawn [deg] (a subnormal angle in degrees is 0 in radians)
ANY_DESIGN_MIN_ANGLE_DEG = 1e-6


def _magnitude(key: str) -> st.SearchStrategy[float]:
    """A value of ``key`` inside its rule: log-uniform over its decades, the closed end exactly."""
    vlo, vhi, xlo, xhi = ANY_DESIGN_RULES[key]
    if vhi <= 180.0:  # an angle in (0, hi): uniform, its open upper end approached
        return st.floats(ANY_DESIGN_MIN_ANGLE_DEG, vhi, exclude_max=xhi)
    a, b = ANY_DESIGN_DECADES[key]
    mags = st.floats(a, b).map(lambda e: float(10.0**e))
    if vlo < 0:  # a gain: either sign, and 0
        return st.one_of(st.just(0.0), mags.map(lambda v: -v), mags)
    return st.one_of(st.just(vlo), mags) if not xlo else mags


def _weight(n: int) -> st.SearchStrategy[Any]:
    """A positive-definite weight: a diagonal list, or a full symmetric matrix
    D^(1/2) (I + C/n) D^(1/2) with |C_ij| <= 0.9 (diagonally dominant, so PD by construction)."""
    a, b = ANY_DESIGN_DECADES["weights"]
    diag = st.lists(st.floats(a, b).map(lambda e: float(10.0**e)), min_size=n, max_size=n)

    @st.composite
    def full(draw: Any) -> list[list[float]]:
        s = float(10.0 ** draw(st.floats(a + 3, b - 3)))
        d = [s * float(10.0 ** draw(st.floats(-3, 3))) for _ in range(n)]
        m = [[0.0] * n for _ in range(n)]
        for i in range(n):
            m[i][i] = d[i]
            for j in range(i + 1, n):
                m[i][j] = m[j][i] = draw(st.floats(-0.9, 0.9)) * math.sqrt(d[i] * d[j]) / n
        return m

    return st.one_of(diag, full())


def next_height(
    prev: list[float], x: float, dz: float, zs: tuple[float, float], pitch_max_deg: float
) -> float:
    """The next waypoint's z: ``prev``'s plus ``dz``, inside ``zs``; level when round-off of the sum
    would make the leg steeper than ``pitch_max_deg`` (decided by the validator's own formula)."""
    z = min(max(prev[1] + dz, zs[0]), zs[1])
    if math.degrees(math.atan(abs(z - prev[1]) / (x - prev[0]))) > pitch_max_deg:
        return prev[1]
    return z


@st.composite
def _mission(draw: Any, pitch_max_deg: float) -> dict[str, Any]:
    """Workspace, start and waypoints obeying the mission rules: inside the box, strictly ahead
    in x, no leg steeper than ``pitch_max_deg`` (kept 0.1 % inside, and each leg re-checked with the
    validator's formula after rounding)."""
    tidy = _snap_tiny  # coordinates the rules take: 0 or a magnitude >= MIN_MAGNITUDE
    x0 = tidy(draw(st.floats(-1e4, 1e4)))
    z0 = tidy(draw(st.floats(-1e4, 1e4)))
    wx = float(10.0 ** draw(st.floats(0, 5)))
    wz = float(10.0 ** draw(st.floats(0, 5)))
    x1, z1 = x0 + wx, z0 + wz
    n = draw(st.integers(1, 5))
    xs = sorted(set(draw(st.lists(st.floats(0.0, 1.0), min_size=n + 1, max_size=n + 1))))
    if len(xs) < 2:
        xs = [0.0, 1.0]
    pts = [[tidy(x0 + wx * xs[0]), tidy(z0 + wz * draw(st.floats(0.0, 1.0)))]]
    slope_max = 0.999 * math.tan(math.radians(pitch_max_deg))
    for xf in xs[1:]:
        x = tidy(x0 + wx * xf)
        if not (x > pts[-1][0]):
            continue
        dz = draw(st.floats(-1.0, 1.0)) * slope_max * (x - pts[-1][0])
        pts.append([x, tidy(next_height(pts[-1], x, dz, (z0, z1), pitch_max_deg))])
    if len(pts) < 2:  # rounding merged every x: one level leg across the box
        pts.append([x1, pts[0][1]])
    start_pitch = tidy(draw(st.floats(-1.0, 1.0)) * pitch_max_deg)
    return {
        "start": [pts[0][0], pts[0][1], start_pitch],
        "waypoints": pts[1:],
        "arrival_radius": draw(_magnitude("mission.arrival_radius")),
        "workspace": [[x0, x1], [z0, z1]],
    }


def _snap_tiny(node: Any) -> Any:
    """``node`` with every number of magnitude in (0, MIN_MAGNITUDE) set to 0 (a fraction of a
    drawn value, e.g. an off-diagonal weight or a start pitch, may be 1e-310; the rules take 0
    or a magnitude >= MIN_MAGNITUDE)."""
    if isinstance(node, dict):
        return {k: _snap_tiny(v) for k, v in node.items()}
    if isinstance(node, list):
        return [_snap_tiny(v) for v in node]
    if isinstance(node, float) and 0 < abs(node) < MIN_MAGNITUDE:
        return 0.0
    return node


@st.composite
def _any_design_draw(draw: Any) -> Design:
    from ..design import design_from_dict

    m = _magnitude
    surge_max = draw(m("limits.surge_max"))
    pitch_max = draw(m("limits.pitch_max_deg"))
    half_swath = draw(m("sonar.half_swath_deg"))
    terminal: dict[str, Any] = {
        "k1": draw(m("terminal.k1")),
        "k2": draw(m("terminal.k2")),
        "pitch_max_deg": draw(m("terminal.pitch_max_deg")),
    }
    for key in ("epsilon", "epsilon_f"):
        if draw(st.booleans()):
            terminal[key] = draw(m(f"terminal.{key}"))
    data = {
        "name": "any_design",
        "vehicle": {
            "collision_radius": draw(m("vehicle.collision_radius")),
            "sonar_offset": draw(m("vehicle.sonar_offset")),
        },
        "limits": {
            "surge_min": draw(
                st.one_of(st.just(0.0), st.just(surge_max), st.floats(0.0, 1.0).map(lambda f: f * surge_max))
            ),
            "surge_max": surge_max,
            "pitch_rate_max_deg": draw(m("limits.pitch_rate_max_deg")),
            "pitch_max_deg": pitch_max,
            "heave_max": draw(m("limits.heave_max")),
        },
        "mpc": {
            "dt": draw(m("mpc.dt")),
            "horizon": draw(st.integers(1, ANY_DESIGN_MAX_HORIZON)),
            "Q": draw(_weight(3)),
            "R": draw(_weight(2)),
            "P": draw(_weight(3)),
            "safe_distance": draw(m("mpc.safe_distance")),
        },
        "terminal": terminal,
        "sonar": {
            "half_swath_deg": half_swath,
            "beam_step_deg": draw(st.floats(1e-3, 1.0)) * 2 * half_swath,
            "range": draw(m("sonar.range")),
            "rate_hz": draw(m("sonar.rate_hz")),
        },
        "mission": draw(_mission(pitch_max)),
    }
    return design_from_dict(_snap_tiny(data), source="any_design")


def any_design() -> st.SearchStrategy[Design]:
    """Valid designs drawn from the whole design space of the file rules, not around a base.

    Every key the checklist reads is drawn: magnitudes log-uniform over wide decades
    (:data:`ANY_DESIGN_DECADES`: dt 1e-3..10 s, heave 0 and 1e-9..1e3, gains 0 and +-1e-9..1e6,
    eps 1e-9..1e6, surge and pitch rate 1e-4..1e4, weights 1e-9..1e9, horizon 1..200), angles
    anywhere in their open ranges, weights diagonal or full PD matrices, missions of 1 to 5 legs
    obeying the leg rules. Built constructively (no ``assume``); every draw is validated by
    :func:`~rnmpc_verify.design.design_from_dict`.
    """
    return _any_design_draw()


__all__ += [
    "any_design",
    "ANY_DESIGN_RULES",
    "ANY_DESIGN_DECADES",
    "ANY_DESIGN_MAX_HORIZON",
    "ANY_DESIGN_MIN_ANGLE_DEG",
]
