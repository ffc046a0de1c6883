"""Hypothesis strategies and closed-loop property checks, for your own design's tests.

Point the strategies at your design file and let hypothesis drive the plant and the controller:

.. code-block:: python

    from hypothesis import given, settings
    from rnmpc_verify import load_design
    from rnmpc_verify import testing as rt

    MINE = load_design("my_auv.toml")
    N = MINE.mpc.horizon

    @given(rt.initial_states(MINE), rt.input_sequences(MINE, N), rt.disturbance_sequences(MINE, N))
    def test_lemma1_bounds_my_prediction_error(x0, inputs, heave):
        chk = rt.prediction_error_check(MINE, x0, inputs, heave, "structural")
        assert chk.euler.holds, chk.euler.violations   # the Euler plant of Eq. (4)

    @settings(max_examples=20, deadline=None)
    @given(rt.disturbance_sequences(MINE, 45, segments=3))
    def test_my_rnmpc_keeps_d_min_for_45_s(heave):
        chk = rt.closed_loop_check(MINE, heave, t_max=45.0)
        assert chk.holds, (chk.margin_clearance, chk.worst_clearance_time, chk.end_reason)

For the preset (``load_design(None)``) the first test passes and the second fails: hypothesis
finds w = +w_bar held (Assumption 1 holds) under which the clearance over the first seamount
drops to about 6.66 m, below d_min = 7 m. :func:`designs` varies the design itself
(``@given(rt.designs(base=MINE, vary=("mpc.dt", "limits.heave_max")))``).

Every strategy builds valid values by construction (no ``assume``): :func:`designs` draws
variants of a design with parameters inside their valid ranges (every draw is a validated
:class:`~rnmpc_verify.design.Design`), :func:`input_sequences` draws inputs inside U (14),
:func:`disturbance_sequences` draws heave samples with |w| <= w_bar (Assumption 1) or within a
``bound`` you give (above w_bar breaks the assumption on purpose), :func:`initial_states` and
:func:`observations` draw states and controller observations. The bounds themselves are drawn
often (worst cases sit on them). The checks return frozen dataclasses with per-step residuals
(positive: the bound holds with that room), never bare booleans, so a failing test shows the
numbers.

Symbols (the model comes from :mod:`rnmpc_verify.model`, the radii from
:func:`rnmpc_verify.theory.lemma1.tightening_radii`; nothing is retyped):

=====================================  ==========================================  ==================================
paper                                   meaning                                     code
=====================================  ==========================================  ==================================
x_{k+1} = x_k + (J + K) dt  (4)         Euler plant with heave w_k                  ``PredictionErrorCheck.euler``
x_dot = J + K  (2), RK4 sub-steps       the closed loop's plant (zero-order hold)   ``PredictionErrorCheck.continuous``
x_hat(k+i|k) = f(x_hat, u)  (5)-(6)     nominal prediction, same inputs             (computed in the checks)
gamma (L_f^i - 1)/(L_f - 1)  (8)        Lemma 1 radius, literal reading             ``radius_position`` (= pitch)
i gamma / 0  (structural)               position / pitch radius, structural         ``radius_position``, ``radius_pitch``
U = {u_min <= u <= u_bar, |q|<=q_bar}   input set (14)                              :func:`input_sequences`
|w| <= w_bar  (Assumption 1)            heave bound                                 :func:`disturbance_sequences`
dist >= d_min  (31)                     clearance of the collision disc             ``ClosedLoopCheck.clearance_residual``
=====================================  ==========================================  ==================================

Residual of a prediction step i. Literal reading (a 3-D ball, Remark 3): radius_i - ||e_i||.
Structural reading (separate position and pitch tightenings): min(position_i - ||e_pos,i||,
pitch_i - |e_theta,i|). A step violates the bound when its residual is below
``-PROPERTY_CHECK_TOL * max(1, radius_i, error_i)`` (round-off only).

What the checks measured on the preset (sampled, not certified): the Euler plant stays inside
both readings' radii for every admissible sequence drawn; the continuous plant the closed loop
simulates does not: with q = +-q_bar and w = -+w_bar the zero-order-hold pitch drift adds
about u_bar q_bar dt^2 / 2 (0.87 m) along the heave direction in every step, so the error after
one step is 2.87 m against gamma = 2 m (Lemma 1 covers Eq. 4, not the sampled Eq. 2).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any, Callable, Sequence

import numpy as np
import sympy as sp

try:
    from hypothesis import strategies as st
    from hypothesis.errors import InvalidArgument
except ImportError as exc:  # hypothesis is a test dependency, not a runtime one
    raise ImportError("rnmpc_verify.testing needs hypothesis: pip install 'rnmpc-verify[test]'") from exc

from . import model
from .design import MAX_MAGNITUDE, Design, load_preset
from .errors import SimulationError
from .settings import PROPERTY_CHECK_TOL, READINGS

__all__ = [
    "VARIABLE_KEYS",
    "DEFAULT_VARY",
    "designs",
    "input_sequences",
    "disturbance_sequences",
    "initial_states",
    "observations",
    "sequence_disturbance",
    "PlantError",
    "PredictionErrorCheck",
    "prediction_error_check",
    "PlanContainmentCheck",
    "plan_containment_check",
    "ClosedLoopCheck",
    "closed_loop_check",
]


# =========================================================================== strategies

@dataclass(frozen=True)
class _Key:
    """How one file key of a design is varied: a factor range around the base value, intersected
    with the key's valid range (which may depend on the design drawn so far)."""

    factor: tuple[float, float]
    valid: Callable[[Design], tuple[float, float, bool, bool]]  # lo, hi, exclude lo, exclude hi
    integer: bool = False
    matrix: bool = False  # a weight: scaled as a whole by a positive factor (stays PD)


def _leg_slope_deg(d: Design) -> float:
    """The steepest leg pitch of the mission [deg]: pitch_max_deg may not go below it."""
    pts = [d.mission.start[:2], *d.mission.waypoints]
    slopes = [math.degrees(math.atan(abs(z1 - z0) / (x1 - x0))) for (x0, z0), (x1, z1) in zip(pts, pts[1:])]
    return max([abs(math.degrees(d.mission.start[2])), *slopes])


_INF = math.inf
_KEYS: dict[str, _Key] = {
    "limits.surge_max": _Key((0.025, 1.5), lambda d: (d.limits.surge_min, _INF, d.limits.surge_min == 0, False)),
    "limits.surge_min": _Key((0.0, 1.0), lambda d: (0.0, d.limits.surge_max, False, False)),
    "limits.heave_max": _Key((0.0, 2.5), lambda d: (0.0, _INF, False, False)),
    "limits.pitch_rate_max_deg": _Key((0.2, 3.0), lambda d: (0.0, _INF, True, False)),
    "limits.pitch_max_deg": _Key((0.5, 1.5), lambda d: (_leg_slope_deg(d), 90.0, _leg_slope_deg(d) == 0, True)),
    "mpc.dt": _Key((0.05, 2.0), lambda d: (0.0, _INF, True, False)),
    "mpc.horizon": _Key((0.2, 2.0), lambda d: (1, _INF, False, False), integer=True),
    "mpc.safe_distance": _Key((0.0, 2.0), lambda d: (0.0, _INF, False, False)),
    "vehicle.collision_radius": _Key((0.25, 2.0), lambda d: (0.0, _INF, True, False)),
    "mpc.Q": _Key((0.1, 10.0), lambda d: (0.0, _INF, True, False), matrix=True),
    "mpc.R": _Key((0.1, 10.0), lambda d: (0.0, _INF, True, False), matrix=True),
    "mpc.P": _Key((0.1, 10.0), lambda d: (0.0, _INF, True, False), matrix=True),
    "terminal.k1": _Key((0.25, 4.0), lambda d: (-_INF, _INF, False, False)),
    "terminal.k2": _Key((0.25, 4.0), lambda d: (-_INF, _INF, False, False)),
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


def _range(d: Design, key: str, ranges: dict[str, tuple[float, float]]) -> tuple[float, float, bool, bool]:
    spec = _KEYS[key]
    vlo, vhi, xlo, xhi = spec.valid(d)
    if key in ranges:
        lo, hi = ranges[key]
    else:
        base = float(_raw_value(d, key)) if not spec.matrix else 1.0
        a, b = sorted((base * spec.factor[0], base * spec.factor[1]))
        lo, hi = a, b
    if lo > vlo or (lo == vlo and not xlo):
        xlo = False
    else:
        lo = vlo
    if hi < vhi or (hi == vhi and not xhi):
        xhi = False
    else:
        hi = vhi
    if not (lo < hi or (lo == hi and not (xlo or xhi))):
        raise InvalidArgument(f"designs: no valid value of {key} in the requested range {ranges.get(key)} "
                              f"(valid: {'(' if xlo else '['}{vlo}, {vhi}{')' if xhi else ']'}); widen it")
    return lo, hi, xlo, xhi


@st.composite
def _design_draw(draw: Any, base: Design, vary: tuple[str, ...],
                 ranges: dict[str, tuple[float, float]]) -> Design:
    d = base
    for key in vary:
        spec = _KEYS[key]
        lo, hi, xlo, xhi = _range(d, key, ranges)
        if spec.integer:
            ilo = math.ceil(lo) + (1 if xlo and lo == math.ceil(lo) else 0)
            ihi = (math.floor(hi) - (1 if xhi and hi == math.floor(hi) else 0)) if math.isfinite(hi) else ilo + 10
            if ihi < ilo:
                raise InvalidArgument(f"designs: no integer value of {key} in [{lo}, {hi}]; widen the range")
            v: Any = draw(st.integers(int(ilo), int(ihi)))
        else:
            v = draw(st.floats(lo, hi, exclude_min=xlo and lo != hi, exclude_max=xhi and lo != hi,
                               allow_nan=False, allow_infinity=False))
        if spec.matrix:
            v = _scaled_matrix(_raw_value(d, key), v)
        d = d.replace(key, v)
    return d


def designs(base: Design | None = None, vary: Sequence[str] = DEFAULT_VARY,
            ranges: dict[str, tuple[float, float]] | None = None) -> st.SearchStrategy[Design]:
    """Valid variants of ``base`` (default: the preset ``tase2024``).

    Each key of ``vary`` (file key names, see :data:`VARIABLE_KEYS`) is drawn, in order, from its
    factor range around the base value (surge_max x[0.025, 1.5], heave_max x[0, 2.5], dt
    x[0.05, 2], horizon x[0.2, 2], weights Q/R/P scaled as a whole by x[0.1, 10], ...) or from
    ``ranges[key] = (lo, hi)`` in file units, intersected with the key's valid range given the
    design drawn so far (e.g. surge_max >= surge_min, pitch_max_deg above the steepest leg and
    below 90). Every draw is re-validated by :meth:`Design.replace`.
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
            raise InvalidArgument(f"designs: ranges names unknown key {k!r}; variable keys are "
                                  f"{', '.join(VARIABLE_KEYS)}")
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
    return st.one_of(st.sampled_from((float(lo), float(hi))),
                     st.floats(lo, hi, allow_nan=False, allow_infinity=False))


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
    step = st.tuples(_bounded(lim.surge_min, lim.surge_max),
                     _bounded(-lim.pitch_rate_max, lim.pitch_rate_max))
    return st.lists(step, min_size=n, max_size=n).map(lambda v: np.array(v, dtype=float).reshape(n, 2))


def disturbance_sequences(design: Design, n: int, bound: float | None = None,
                          segments: int | None = None) -> st.SearchStrategy[np.ndarray]:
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
    return st.builds(_piecewise, st.lists(value, min_size=1, max_size=min(segments, n)),
                     st.lists(st.integers(1, n), min_size=min(segments, n), max_size=min(segments, n)),
                     st.just(n))


def _piecewise(values: list[float], lengths: list[int], n: int) -> np.ndarray:
    """Runs of ``values`` with the given lengths, the last run filling up to n samples."""
    out: list[float] = []
    for v, m in zip(values, lengths):
        out += [v] * m
    out += [values[-1]] * max(0, n - len(out))
    return np.array(out[:n], dtype=float)


def initial_states(design: Design) -> st.SearchStrategy[np.ndarray]:
    """States [x, z, theta] in the workspace with |theta| <= theta_bar (13)."""
    _check_design(design, "initial_states")
    (x0, x1), (z0, z1) = design.mission.workspace
    tb = design.limits.pitch_max
    return st.tuples(st.floats(x0, x1), st.floats(z0, z1), _bounded(-tb, tb)).map(
        lambda v: np.array(v, dtype=float))


@st.composite
def _observation_draw(draw: Any, design: Design, max_circles: int) -> Any:
    from .control.base import Circle, Observation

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
    return Observation(t=0.0, state=x, waypoint_index=wp, target=(float(tx), float(tz), float(refs[wp])),
                       circles=tuple(circles))


def observations(design: Design, max_circles: int = 3) -> st.SearchStrategy[Any]:
    """Controller observations: a state from :func:`initial_states`, a waypoint of the mission as
    target (with its Eq. 1 pitch), and up to ``max_circles`` obstacle circles within reach of the
    horizon, overlapping the vehicle or not (a controller must answer inside U either way)."""
    _check_design(design, "observations")
    if not (isinstance(max_circles, int) and max_circles >= 0):
        raise InvalidArgument(f"observations: max_circles must be an integer >= 0; got {max_circles!r}")
    return _observation_draw(design, max_circles)


def sequence_disturbance(design: Design, values: Sequence[float]) -> Any:
    """The heave samples ``values`` as a :class:`~rnmpc_verify.sim.disturbance.Disturbance`
    (kind ``sequence``, each held for dt, the last held on), w_bar recorded as its bound."""
    from .sim.disturbance import Disturbance

    v = tuple(float(w) for w in np.asarray(values, dtype=float).reshape(-1))
    if not v or not all(math.isfinite(w) for w in v):
        raise SimulationError(f"a heave sequence needs at least one finite value; got {values!r}")
    return Disturbance(kind="sequence", amplitude=max(abs(w) for w in v), dt=design.mpc.dt, values=v,
                       bound=design.limits.heave_max)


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
    "vehicle.collision_radius": (-3, 4), "vehicle.sonar_offset": (-3, 3),
    "limits.surge_max": (-4, 4), "limits.pitch_rate_max_deg": (-4, 4),
    "limits.heave_max": (-9, 3), "mpc.dt": (-3, 1), "mpc.safe_distance": (-3, 3),
    "terminal.epsilon": (-9, 6), "terminal.epsilon_f": (-12, 9),
    "terminal.k1": (-9, 6), "terminal.k2": (-9, 6), "sonar.range": (-2, 5),
    "sonar.rate_hz": (-3, 3), "mission.arrival_radius": (-4, 5), "weights": (-9, 9),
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


@st.composite
def _mission(draw: Any, pitch_max_deg: float) -> dict[str, Any]:
    """Workspace, start and waypoints obeying the mission rules: inside the box, strictly ahead
    in x, no leg steeper than ``pitch_max_deg`` (kept 0.1 % inside, so round-off cannot cross)."""
    x0 = draw(st.floats(-1e4, 1e4))
    z0 = draw(st.floats(-1e4, 1e4))
    wx = float(10.0 ** draw(st.floats(0, 5)))
    wz = float(10.0 ** draw(st.floats(0, 5)))
    x1, z1 = x0 + wx, z0 + wz
    n = draw(st.integers(1, 5))
    xs = sorted(set(draw(st.lists(st.floats(0.0, 1.0), min_size=n + 1, max_size=n + 1))))
    if len(xs) < 2:
        xs = [0.0, 1.0]
    pts = [[x0 + wx * xs[0], z0 + wz * draw(st.floats(0.0, 1.0))]]
    slope_max = 0.999 * math.tan(math.radians(pitch_max_deg))
    for xf in xs[1:]:
        x = x0 + wx * xf
        if not (x > pts[-1][0]):
            continue
        dz = draw(st.floats(-1.0, 1.0)) * slope_max * (x - pts[-1][0])
        z = min(max(pts[-1][1] + dz, z0), z1)
        pts.append([x, z])
    if len(pts) < 2:  # rounding merged every x: one level leg across the box
        pts.append([x1, pts[0][1]])
    start_pitch = draw(st.floats(-1.0, 1.0)) * pitch_max_deg
    return {"start": [pts[0][0], pts[0][1], start_pitch], "waypoints": pts[1:],
            "arrival_radius": draw(_magnitude("mission.arrival_radius")),
            "workspace": [[x0, x1], [z0, z1]]}


@st.composite
def _any_design_draw(draw: Any) -> Design:
    from .design import design_from_dict

    m = _magnitude
    surge_max = draw(m("limits.surge_max"))
    pitch_max = draw(m("limits.pitch_max_deg"))
    half_swath = draw(m("sonar.half_swath_deg"))
    terminal: dict[str, Any] = {"k1": draw(m("terminal.k1")), "k2": draw(m("terminal.k2")),
                                "pitch_max_deg": draw(m("terminal.pitch_max_deg"))}
    for key in ("epsilon", "epsilon_f"):
        if draw(st.booleans()):
            terminal[key] = draw(m(f"terminal.{key}"))
    data = {
        "name": "any_design",
        "vehicle": {"collision_radius": draw(m("vehicle.collision_radius")),
                    "sonar_offset": draw(m("vehicle.sonar_offset"))},
        "limits": {"surge_min": draw(st.one_of(st.just(0.0), st.just(surge_max),
                                               st.floats(0.0, 1.0).map(lambda f: f * surge_max))),
                   "surge_max": surge_max,
                   "pitch_rate_max_deg": draw(m("limits.pitch_rate_max_deg")),
                   "pitch_max_deg": pitch_max, "heave_max": draw(m("limits.heave_max"))},
        "mpc": {"dt": draw(m("mpc.dt")), "horizon": draw(st.integers(1, ANY_DESIGN_MAX_HORIZON)),
                "Q": draw(_weight(3)), "R": draw(_weight(2)), "P": draw(_weight(3)),
                "safe_distance": draw(m("mpc.safe_distance"))},
        "terminal": terminal,
        "sonar": {"half_swath_deg": half_swath,
                  "beam_step_deg": draw(st.floats(1e-3, 1.0)) * 2 * half_swath,
                  "range": draw(m("sonar.range")), "rate_hz": draw(m("sonar.rate_hz"))},
        "mission": draw(_mission(pitch_max)),
    }
    return design_from_dict(data, source="any_design")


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


__all__ += ["any_design", "ANY_DESIGN_RULES", "ANY_DESIGN_DECADES", "ANY_DESIGN_MAX_HORIZON",
            "ANY_DESIGN_MIN_ANGLE_DEG"]


# =========================================================================== prediction error

@lru_cache(maxsize=None)
def _euler_fn() -> Callable[..., Any]:
    """Eq. (4), lambdified once from ``model.euler_step()``."""
    return sp.lambdify((*model.X_SYM, *model.U_SYM, model.W_SYM, model.DT_SYM), list(model.euler_step()),
                       modules="math")


def _tol(radius: float, error: float) -> float:
    return PROPERTY_CHECK_TOL * max(1.0, abs(radius), abs(error))


@dataclass(frozen=True)
class PlantError:
    """One plant's deviation from the nominal prediction, step i = 0..n, against the radii."""

    plant: str                          # "euler" (Eq. 4) or "continuous" (Eq. 2, RK4 sub-steps)
    states: tuple[tuple[float, float, float], ...]   # plant states x_i, i = 0..n
    error_position: tuple[float, ...]   # ||p_i - p_hat_i|| [m]
    error_pitch: tuple[float, ...]      # |theta_i - theta_hat_i| [rad]
    error_norm: tuple[float, ...]       # ||x_i - x_hat_i|| (mixed units, as the paper's ball)
    residual: tuple[float, ...]         # the reading's radius minus error (see the module docstring)
    tolerance: tuple[float, ...]        # round-off allowance per step

    @property
    def margin(self) -> float:
        """Smallest residual (> 0: the bound holds with this room)."""
        return float(min(self.residual))

    @property
    def violations(self) -> tuple[tuple[int, float], ...]:
        """(step, residual) of every step beyond the round-off allowance."""
        return tuple((i, r) for i, (r, t) in enumerate(zip(self.residual, self.tolerance)) if r < -t)

    @property
    def holds(self) -> bool:
        return not self.violations


@dataclass(frozen=True)
class PredictionErrorCheck:
    """Lemma 1 on one sequence: the Euler and the continuous plant against the nominal prediction."""

    reading: str
    radius_position: tuple[float, ...]  # i = 0..n
    radius_pitch: tuple[float, ...]
    nominal: tuple[tuple[float, float, float], ...]  # x_hat_i of Eq. (6)
    euler: PlantError
    continuous: PlantError
    heave_peak: float                   # max |w| the plants saw [m/s]
    heave_bound: float                  # w_bar [m/s]
    substeps: int

    @property
    def within_assumption1(self) -> bool:
        return self.heave_peak <= self.heave_bound

    @property
    def margin(self) -> float:
        return min(self.euler.margin, self.continuous.margin)


def _as_heave(heave: Any, n: int, dt: float, who: str) -> tuple[Callable[[float], float], np.ndarray]:
    """A heave callable w(t) and its samples w(i dt), from samples (held for dt) or a callable."""
    if callable(heave):
        fn = heave
        samples = np.array([float(fn(i * dt)) for i in range(n)])
    else:
        samples = np.asarray(heave, dtype=float).reshape(-1)
        if samples.size < n:
            raise SimulationError(f"{who}: heave needs at least {n} samples (one per input); got {samples.size}")
        samples = samples[:n]
        vals = samples

        def fn(t: float) -> float:
            return float(vals[min(max(int(math.floor(t / dt + 1e-12)), 0), n - 1)])
    if not np.all(np.isfinite(samples)):
        raise SimulationError(f"{who}: heave samples must be finite; got {samples.tolist()}")
    return fn, samples


def _rollouts(design: Design, x0: np.ndarray, inputs: np.ndarray, w_fn: Callable[[float], float],
              w_samples: np.ndarray, substeps: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Nominal (Eq. 6), Euler plant (Eq. 4) and continuous plant (Eq. 2) from x0 under the same inputs."""
    from .sim.closed_loop import rk4_step  # the closed loop's own integrator: the plant its runs see

    dt = design.mpc.dt
    n = inputs.shape[0]
    eul = _euler_fn()
    nom, ex, cx = [x0.copy()], [x0.copy()], [x0.copy()]
    h = dt / substeps
    xc = x0.copy()
    for i in range(n):
        u = inputs[i]
        nom.append(model.nominal_numpy(nom[-1], u, dt))
        xe = ex[-1]
        ex.append(np.array(eul(xe[0], xe[1], xe[2], u[0], u[1], float(w_samples[i]), dt), dtype=float))
        for j in range(substeps):
            xc = rk4_step(xc, u, w_fn, i * dt + j * h, h)
        cx.append(xc.copy())
    return np.array(nom), np.array(ex), np.array(cx)


def _plant_error(name: str, states: np.ndarray, nom: np.ndarray, reading: str, pos: Sequence[float],
                 pit: Sequence[float]) -> PlantError:
    e = states - nom
    ep = np.hypot(e[:, 0], e[:, 1])
    eth = np.abs(e[:, 2])
    en = np.linalg.norm(e, axis=1)
    res, tol = [], []
    for i in range(states.shape[0]):
        if reading == "literal":
            res.append(float(pos[i] - en[i]))
            tol.append(_tol(pos[i], en[i]))
        else:
            rp, rt = float(pos[i] - ep[i]), float(pit[i] - eth[i])
            res.append(min(rp, rt))
            tol.append(_tol(pos[i], ep[i]) if rp <= rt else _tol(pit[i], eth[i]))
    return PlantError(name, tuple(tuple(map(float, s)) for s in states), tuple(map(float, ep)),
                      tuple(map(float, eth)), tuple(map(float, en)), tuple(res), tuple(tol))


def _radii(design: Design, reading: str, n: int) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """Lemma 1 radii for i = 0..n (n may exceed the horizon: the closed form is extended)."""
    from .theory import lemma1

    if reading not in READINGS:
        raise SimulationError(f"reading must be one of {', '.join(READINGS)}; got {reading!r}")
    if n <= design.mpc.horizon:
        r = lemma1.tightening_radii(design, reading)
        return tuple(r.position[: n + 1]), tuple(r.pitch[: n + 1])
    r = lemma1.tightening_radii(design.replace("mpc.horizon", n), reading)
    return tuple(r.position), tuple(r.pitch)


def _validate_state_inputs(x0: Any, inputs: Any, who: str) -> tuple[np.ndarray, np.ndarray]:
    x = np.asarray(x0, dtype=float).reshape(-1)
    u = np.asarray(inputs, dtype=float)
    if x.shape != (3,) or not np.all(np.isfinite(x)):
        raise SimulationError(f"{who}: x0 must be 3 finite numbers [x, z, theta]; got {x0!r}")
    if u.ndim != 2 or u.shape[1] != 2 or u.shape[0] < 1 or not np.all(np.isfinite(u)):
        raise SimulationError(f"{who}: inputs must be a finite (n, 2) array of [u, q] with n >= 1; "
                              f"got shape {u.shape}")
    return x, u


def prediction_error_check(design: Design, x0: Any, inputs: Any, heave: Any, reading: str = "structural",
                           substeps: int = 20) -> PredictionErrorCheck:
    """Lemma 1 on one sequence: drive the Euler plant (4) and the continuous plant (2) (RK4,
    ``substeps`` per dt, zero-order-hold inputs, as the closed loop) from ``x0`` with ``inputs``
    ``(n, 2)`` and ``heave`` (n samples held for dt each, or a callable w(t)); compare each with
    the nominal prediction (6) from the same x0 and inputs against the radii of ``reading``.

    The inputs are not required to lie in U: outside U the radii do not apply (literal L_f uses
    u_bar), and the check reports what happens.
    """
    x, u = _validate_state_inputs(x0, inputs, "prediction_error_check")
    if not (isinstance(substeps, int) and substeps >= 1):
        raise SimulationError(f"prediction_error_check: substeps must be an integer >= 1; got {substeps!r}")
    n = u.shape[0]
    pos, pit = _radii(design, reading, n)
    w_fn, w = _as_heave(heave, n, design.mpc.dt, "prediction_error_check")
    nom, ex, cx = _rollouts(design, x, u, w_fn, w, substeps)
    peak = float(np.max(np.abs(w)))
    if callable(heave):  # the RK4 stages see w between samples too
        h = design.mpc.dt / substeps
        peak = max(peak, max(abs(float(w_fn(k * h / 2))) for k in range(2 * n * substeps + 1)))
    return PredictionErrorCheck(reading, pos, pit, tuple(tuple(map(float, s)) for s in nom),
                                _plant_error("euler", ex, nom, reading, pos, pit),
                                _plant_error("continuous", cx, nom, reading, pos, pit),
                                peak, design.limits.heave_max, substeps)


# =========================================================================== closed loop

def _as_disturbance(design: Design, disturbance: Any) -> Any:
    from .sim.disturbance import Disturbance, make_disturbance

    if disturbance is None:
        return make_disturbance(design)
    if isinstance(disturbance, Disturbance):
        return disturbance
    return sequence_disturbance(design, disturbance)


def _run(design: Design, disturbance: Any, controller: Any, t_max: float | None, world: Any,
         options: Any) -> tuple[Any, Any, Any]:
    from .sim.closed_loop import SimOptions, make_controller, simulate

    dist = _as_disturbance(design, disturbance)
    ctrl = make_controller(design, controller) if isinstance(controller, str) else controller
    opt = options if options is not None else SimOptions()
    if t_max is not None:
        if not (t_max > 0):
            raise SimulationError(f"t_max must be > 0; got {t_max!r}")
        opt = SimOptions(**{**opt.__dict__, "t_max": float(t_max)})
    name = controller if isinstance(controller, str) else type(ctrl).__name__
    return simulate(design, ctrl, world=world, disturbance=dist, options=opt, name=name), dist, opt


@dataclass(frozen=True, eq=False)  # holds the trajectory (arrays)
class ClosedLoopCheck:
    """One closed-loop run against d_min (31) and U (14), residual per sample (> 0: room)."""

    t: tuple[float, ...]                    # plant sample times [s]
    clearance_residual: tuple[float, ...]   # clearance - d_min at each plant sample [m]
    t_ctrl: tuple[float, ...]               # control sample times [s]
    input_residual: tuple[float, ...]       # min(u - u_min, u_bar - u, q_bar - |q|) per control step
    d_min: float
    heave_peak: float                       # sup |w| of the disturbance [m/s]
    heave_bound: float                      # w_bar
    end_reason: str
    statuses: tuple[str, ...]
    metrics: Any                            # sim.closed_loop.Metrics
    trajectory: Any = field(repr=False)     # sim.closed_loop.Trajectory

    @property
    def margin_clearance(self) -> float:
        return float(min(self.clearance_residual))

    @property
    def margin_input(self) -> float:
        return float(min(self.input_residual)) if self.input_residual else math.inf

    @property
    def worst_clearance_time(self) -> float:
        return float(self.t[int(np.argmin(self.clearance_residual))])

    @property
    def within_assumption1(self) -> bool:
        return self.heave_peak <= self.heave_bound

    @property
    def holds(self) -> bool:
        """Clearance >= d_min at every sample and every applied input in U (within INPUT_TOL)."""
        from .sim.closed_loop import INPUT_TOL

        return self.margin_clearance >= 0 and self.margin_input >= -INPUT_TOL


def _input_residual(design: Design, u: np.ndarray) -> np.ndarray:
    lim = design.limits
    if u.size == 0:
        return np.zeros(0)
    return np.minimum.reduce([u[:, 0] - lim.surge_min, lim.surge_max - u[:, 0],
                              lim.pitch_rate_max - np.abs(u[:, 1])])


def closed_loop_check(design: Design, disturbance: Any = None, controller: Any = "rnmpc",
                      t_max: float | None = None, world: Any = None, options: Any = None) -> ClosedLoopCheck:
    """Run ``controller`` (a name of ``sim.closed_loop.CONTROLLERS`` or a Controller) in closed loop
    under ``disturbance`` (a Disturbance, heave samples held for dt each, or None: ``[disturbance]``)
    on ``world`` (default ``[world]``) up to ``t_max`` (default: the mission's), and return the
    clearance and input residuals of :func:`~rnmpc_verify.sim.simulate` and its metrics."""
    from .sim.closed_loop import compute_metrics

    tr, dist, _ = _run(design, disturbance, controller, t_max, world, options)
    d_min = design.mpc.safe_distance
    return ClosedLoopCheck(
        t=tuple(map(float, tr.t)), clearance_residual=tuple(map(float, tr.clearance - d_min)),
        t_ctrl=tuple(map(float, tr.t_ctrl)),
        input_residual=tuple(map(float, _input_residual(design, tr.inputs))),
        d_min=d_min, heave_peak=float(dist.peak()), heave_bound=design.limits.heave_max,
        end_reason=tr.end_reason, statuses=tuple(tr.status), metrics=compute_metrics(tr, design),
        trajectory=tr)


@dataclass(frozen=True, eq=False)  # holds the trajectory (arrays)
class PlanContainmentCheck:
    """Realised states against the plans made i = 1..N steps earlier, residual[k][i-1] per plan k
    (radius_i minus the error, as in :class:`PlantError`; NaN where the run ended first or plan k
    is not a solver answer). Three realisations:

    * ``closed_loop``: the state the run reached at t_k + i dt (inputs re-planned every step:
      Lemma 1 does not claim this; it is what the tightening is used for);
    * ``replay_euler`` / ``replay_continuous``: plan k's own inputs applied from x_k under the
      run's heave, to the Euler plant (4) and the continuous plant (2), against the exact nominal
      rollout (6) of those inputs: Lemma 1's setting.
    """

    reading: str
    radius_position: tuple[float, ...]
    radius_pitch: tuple[float, ...]
    plan_steps: tuple[int, ...]              # control steps k whose plan was checked
    closed_loop: tuple[tuple[float, ...], ...]
    replay_euler: tuple[tuple[float, ...], ...]
    replay_continuous: tuple[tuple[float, ...], ...]
    heave_peak: float
    heave_bound: float
    end_reason: str
    trajectory: Any = field(repr=False)

    @staticmethod
    def _margin(rows: tuple[tuple[float, ...], ...]) -> float:
        a = np.array(rows, dtype=float)
        return float(np.nanmin(a)) if a.size and np.any(np.isfinite(a)) else math.inf

    @staticmethod
    def _worst(rows: tuple[tuple[float, ...], ...]) -> tuple[int, int] | None:
        a = np.array(rows, dtype=float)
        if not (a.size and np.any(np.isfinite(a))):
            return None
        r, c = np.unravel_index(int(np.nanargmin(a)), a.shape)
        return int(r), int(c) + 1

    @property
    def margin_closed_loop(self) -> float:
        return self._margin(self.closed_loop)

    @property
    def margin_replay_euler(self) -> float:
        return self._margin(self.replay_euler)

    @property
    def margin_replay_continuous(self) -> float:
        return self._margin(self.replay_continuous)

    def worst(self, which: str = "closed_loop") -> tuple[int, int] | None:
        """(control step k, prediction step i) of the smallest residual of ``which``."""
        row = self._worst(getattr(self, which))
        return None if row is None else (self.plan_steps[row[0]], row[1])


def plan_containment_check(design: Design, disturbance: Any = None, controller: Any = "rnmpc",
                           t_max: float | None = 30.0, reading: str = "structural", world: Any = None,
                           options: Any = None, trajectory: Any = None) -> PlanContainmentCheck:
    """Run a short closed loop (or take ``trajectory`` with its ``disturbance``) and compare each
    realised state with the plan made i steps earlier against the Lemma 1 radius of ``reading``
    (see :class:`PlanContainmentCheck`)."""
    if trajectory is None:
        tr, dist, opt = _run(design, disturbance, controller, t_max, world, options)
        substeps = opt.substeps
    else:
        tr, dist = trajectory, _as_disturbance(design, disturbance)
        substeps = int(tr.info.get("substeps", 20))
    N, dt = design.mpc.horizon, design.mpc.dt
    pos, pit = _radii(design, reading, N)
    K = tr.t_ctrl.size
    steps, cl_rows, re_rows, rc_rows = [], [], [], []

    def resid(err: np.ndarray, i: int) -> float:
        ep, eth, en = float(np.hypot(err[0], err[1])), abs(float(err[2])), float(np.linalg.norm(err))
        return pos[i] - en if reading == "literal" else min(pos[i] - ep, pit[i] - eth)

    for k in range(K):
        plan, pu = tr.plans[k], tr.plan_inputs[k]
        if tr.status[k] != "ok" or plan.shape[0] < N + 1 or not np.all(np.isfinite(plan[: N + 1])) \
                or not np.all(np.isfinite(pu[:N])):
            continue
        steps.append(k)
        tk = float(tr.t_ctrl[k])
        cl = [resid(tr.states_ctrl[k + i] - plan[i], i) if k + i < K else math.nan for i in range(1, N + 1)]
        w_fn = (lambda t, tk=tk: float(dist(tk + t)))  # noqa: E731 - the run's heave from t_k
        samples = np.array([w_fn(i * dt) for i in range(N)])
        nom, ex, cx = _rollouts(design, tr.states_ctrl[k].copy(), np.asarray(pu[:N], float), w_fn,
                                samples, substeps)
        cl_rows.append(tuple(cl))
        # replays against the exact nominal rollout of the plan's inputs (Lemma 1 compares with
        # Eq. 6, and the solver's plan satisfies (9c) only to its tolerance)
        re_rows.append(tuple(resid(ex[i] - nom[i], i) for i in range(1, N + 1)))
        rc_rows.append(tuple(resid(cx[i] - nom[i], i) for i in range(1, N + 1)))
    return PlanContainmentCheck(reading, pos, pit, tuple(steps), tuple(cl_rows), tuple(re_rows),
                                tuple(rc_rows), float(dist.peak()), design.limits.heave_max,
                                tr.end_reason, tr)
