"""Random scenarios of a campaign: a world, a heave disturbance and an initial state per run.

Let w_bar denote ``limits.heave_max``, theta_bar ``limits.pitch_max``, dt ``mpc.dt``, N the
horizon, R the collision radius, d_min the safe distance and z_path(x) the mission's path depth
(piecewise linear through the start and the waypoints). The distribution (:data:`DISTRIBUTION`)
is what every statistic of the campaign holds for; it is written into the campaign's metadata.

A scenario is drawn from ``numpy.random.default_rng([seed, index])``, so row ``index`` of a
campaign with seed ``seed`` is the same whoever draws it; its parameters are stored in its row
and :func:`build` rebuilds the run from them alone.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import SimulationError

if TYPE_CHECKING:
    from ..design import Design
    from ..sim import Disturbance, World
    from ..sim.disturbance import StateFeedbackHeave

__all__ = [
    "Scenario",
    "HEAVE_KINDS",
    "DISTRIBUTION",
    "draw_scenario",
    "path_depth",
    "world_admissible",
    "build",
    "heave_disturbance",
    "distribution_text",
    "ADVERSARIAL_KINDS",
    "run_horizon",
    "scenario_design",
    "UNCHARTED_DISTRIBUTION",
    "uncharted_class",
    "UNCHARTED_MARGIN",
    "draw_uncharted",
    "CHART_WORLD",
]

#: heave processes and their probabilities in a random scenario
HEAVE_KINDS = {"heave_dynamics": 0.4, "held": 0.2, "bang_bang": 0.2, "resonant": 0.2}

DISTRIBUTION = {
    "world": "1-4 Gaussian seamounts (count uniform), centres uniform on the mission's x-span "
    "[x_start + 400 m, x_last_waypoint] inside the workspace, widths U(150, 450) m, crest depth "
    "z_path(x) + U(-40, +80) m (negative: the crest stands above the path), base depth "
    "max(z_path) + U(100, 200) m, 2 m seeded roughness; on each seamount with probability 1/2 "
    "a wreck of length U(40, 120) m and height U(10, 25) m at centre +- 0.3 width; worlds whose "
    "seabed or wreck comes within R + d_min + 20 m of the start or a waypoint are redrawn",
    "heave": "heave_dynamics (p 0.4, the paper's Fig. 3 process, amplitude U(0, w_bar], random seed); "
    "held (p 0.2, w = +w_bar or -w_bar for the whole run); bang_bang (p 0.2, +-w_bar square "
    "wave, period U(10, 120) s); resonant (p 0.2, w_bar sinusoid, period log-uniform in "
    "[2 dt, 4 N dt]: from the controller's Nyquist period to four horizons, where the "
    "prediction cannot follow the heave); |w| <= w_bar always (Assumption 1)",
    "initial_state": "the mission start with depth offset U(-20, 20) m and pitch U(-10, 10) deg "
    "(clipped to 0.9 theta_bar)",
    "independence": "scenarios are i.i.d. draws (row index i uses numpy default_rng([seed, i]))",
}


#: the heave kinds of the adversarial family (:mod:`.adversarial`) beside those of :data:`HEAVE_KINDS`
ADVERSARIAL_KINDS = ("square", "sinusoid", "feedback")

#: Scenario fields stored under their own name; the others are stored as ``scn_<field>``
_PLAIN = ("index", "seed", "controller", "source")


#: fields added after campaigns were first written (their rows read with the default)
_ADDED = ("heave_phase", "heave_law", "bump_seed", "bump_slope_deg", "bump_height", "bumps")

#: the bumps' distribution of ``campaign --uncharted`` (its heave and initial state are the random
#: family's, :data:`DISTRIBUTION`)
UNCHARTED_DISTRIBUTION = {
    "world": "the design's own [world] (the chart), its seabed raised by a seeded field of 4 "
    "trapezoidal bumps (sim.uncharted.draw_bumps): centres uniform on [x_start + 300 m, "
    "x_last_waypoint], plateaus U(0, 200) m wide at heights U(H/2, H), flanks at the slope "
    "alpha (less 1e-9 relative, for the grid's rounding): the class's limit. inside: (alpha, H) "
    "of [world.unknown]; outside: "
    "1.5 alpha and 1.5 H (sim.uncharted.OUTSIDE_FACTOR). Wrecks and discs stay as charted",
}


def distribution_text() -> str:
    return "; ".join(f"{k}: {v}" for k, v in DISTRIBUTION.items())


@dataclass(frozen=True)
class Scenario:
    """The parameters of one run, flat so that they are Parquet columns (SI units, radians)."""

    index: int
    seed: int
    controller: str
    mounts_x: tuple[float, ...]
    mounts_height: tuple[float, ...]
    mounts_width: tuple[float, ...]
    wrecks_x: tuple[float, ...]
    wrecks_length: tuple[float, ...]
    wrecks_height: tuple[float, ...]
    base_depth: float
    roughness_seed: int
    heave_kind: str  # one of HEAVE_KINDS, "piecewise" (falsifier), or one of ADVERSARIAL_KINDS
    heave_amplitude: float  # sup |w| of the profile [m/s]
    heave_sign: float  # held, square: +1 or -1 (the first value's sign)
    heave_period: float  # bang_bang / resonant / square / sinusoid [s]
    heave_seed: int  # heave_dynamics
    heave_values: tuple[float, ...]  # piecewise: segment values [m/s]
    heave_segment: float  # piecewise: segment length [s]
    start_dz: float  # [m]
    start_pitch: float  # [rad]
    source: str = "random"  # "random" (i.i.d., counted in the statistics) or "falsify"
    # "random" (the mounts above), "design" (the design's [world]) or "uncharted" (the design's
    # [world] with the bump field below)
    world_kind: str = "random"
    heave_phase: float = 0.0  # sinusoid: phi [rad]
    heave_law: str = ""  # feedback: a law of sim.disturbance.FEEDBACK_LAWS
    bump_seed: int = 0  # world_kind "uncharted": the bump field's seed
    bump_slope_deg: float = 0.0  # its flanks' slope [deg]
    bump_height: float = 0.0  # its largest plateau height H [m]
    # the falsifier's explicit bumps, (centre, plateau width, plateau height) flat; () draws by bump_seed
    bumps: tuple[float, ...] = ()

    def to_row(self) -> dict[str, Any]:
        d = asdict(self)
        return {
            f"scn_{k}" if k not in _PLAIN else k: (list(v) if isinstance(v, tuple) else v)
            for k, v in d.items()
        }

    @classmethod
    def from_row(cls, row: dict[str, Any]) -> Scenario:
        kw: dict[str, Any] = {}  # Scenario fields by name
        for f in fields(cls):
            key = f.name if f.name in _PLAIN else f"scn_{f.name}"
            if f.name in _ADDED and row.get(key) is None:
                # a row written before the column existed (or consolidated since, as null): the default
                continue
            if key not in row:
                raise SimulationError(f"campaign row lacks the column {key!r}")
            v = row[key]
            if f.type.startswith("tuple"):
                # rows are read from files: a damaged column is a refusal naming it, not a TypeError
                if not isinstance(v, (list, tuple)) or not all(
                    isinstance(x, (int, float)) and not isinstance(x, bool) for x in v
                ):
                    raise SimulationError(f"campaign row: {key} must be a list of numbers; got {v!r:.80}")
                v = tuple(float(x) for x in v)
            kw[f.name] = v
        for k in ("index", "seed", "roughness_seed", "heave_seed", "bump_seed"):
            if k in kw:
                kw[k] = int(kw[k])
        return cls(**kw)


def path_depth(design: Design) -> tuple[np.ndarray, np.ndarray]:
    mis = design.mission
    pts = np.vstack([np.array(mis.start[:2]), np.array(mis.waypoints, float)])
    return pts[:, 0], pts[:, 1]


def _world_ok(design: Design, world: World) -> bool:
    R, d_min = design.vehicle.collision_radius, design.mpc.safe_distance
    xs, zs = path_depth(design)
    return all(world.distance(np.array([x, z])) >= R + d_min + 20.0 for x, z in zip(xs, zs, strict=True))


def world_admissible(design: Design, scn: Scenario) -> bool:
    """Whether the scenario's random world keeps R + d_min + 20 m from the start and every
    waypoint (the campaign redraws a world that does not)."""
    return _world_ok(design, _world(scn))


def draw_scenario(design: Design, seed: int, index: int, controller: str) -> Scenario:
    """Scenario ``index`` of a campaign with ``seed`` (see :data:`DISTRIBUTION`)."""
    rng = np.random.default_rng([int(seed), int(index)])
    mis = design.mission
    xs, zs = path_depth(design)
    (x_lo, x_hi), (z_lo, z_hi) = mis.workspace
    lo, hi = max(x_lo, xs[0] + 400.0), min(x_hi, float(xs[-1]))
    for _ in range(100):
        n = int(rng.integers(1, 5))
        mx = np.sort(rng.uniform(lo, hi, n)) if hi > lo else np.full(n, 0.5 * (lo + hi))
        width = rng.uniform(150.0, 450.0, n)
        base = min(float(zs.max()) + float(rng.uniform(100.0, 200.0)), z_hi)
        crest = np.interp(mx, xs, zs) + rng.uniform(-40.0, 80.0, n)
        height = np.clip(base - np.maximum(crest, 20.0), 1.0, None)
        wx, wl, wh = [], [], []
        for c, w in zip(mx, width, strict=True):
            if rng.uniform() < 0.5:
                wx.append(float(c + rng.uniform(-0.3, 0.3) * w))
                wl.append(float(rng.uniform(40.0, 120.0)))
                wh.append(float(rng.uniform(10.0, 25.0)))
        scn = Scenario(
            index=int(index),
            seed=int(seed),
            controller=controller,
            mounts_x=tuple(map(float, mx)),
            mounts_height=tuple(map(float, height)),
            mounts_width=tuple(map(float, width)),
            wrecks_x=tuple(wx),
            wrecks_length=tuple(wl),
            wrecks_height=tuple(wh),
            base_depth=float(base),
            roughness_seed=int(rng.integers(2**31)),
            heave_kind="",
            heave_amplitude=0.0,
            heave_sign=1.0,
            heave_period=0.0,
            heave_seed=0,
            heave_values=(),
            heave_segment=0.0,
            start_dz=0.0,
            start_pitch=0.0,
        )
        if _world_ok(design, _world(scn)):
            break
    else:
        raise SimulationError(
            f"no admissible random world for scenario {index} in 100 draws: the "
            "mission leaves no room for seamounts below its path"
        )
    return Scenario(**{**asdict(scn), **_heave_and_start(design, rng)})


def _heave_and_start(design: Design, rng: np.random.Generator) -> dict[str, Any]:
    """The heave profile and initial offsets of :data:`DISTRIBUTION`, drawn from ``rng``."""
    lim = design.limits
    kinds = list(HEAVE_KINDS)
    kind = kinds[int(rng.choice(len(kinds), p=list(HEAVE_KINDS.values())))]
    wb, dt, N = lim.heave_max, design.mpc.dt, design.mpc.horizon
    amp, sign, period, hseed = wb, 1.0, 0.0, 0
    if kind == "heave_dynamics":
        amp = float(wb * (1.0 - rng.uniform()))  # U(0, w_bar]
        hseed = int(rng.integers(2**31))
    elif kind == "held":
        sign = float(rng.choice([-1.0, 1.0]))
    elif kind == "bang_bang":
        period = float(rng.uniform(10.0, 120.0))
    else:
        period = float(math.exp(rng.uniform(math.log(2 * dt), math.log(4 * N * dt))))
    pitch = float(np.clip(math.radians(rng.uniform(-10.0, 10.0)), -0.9 * lim.pitch_max, 0.9 * lim.pitch_max))
    return {
        "heave_kind": kind,
        "heave_amplitude": amp,
        "heave_sign": sign,
        "heave_period": period,
        "heave_seed": hseed,
        "start_dz": float(rng.uniform(-20.0, 20.0)),
        "start_pitch": pitch,
    }


#: the random family's world fields, empty: a scenario on the design's own chart (or a bump field of it)
CHART_WORLD: dict[str, Any] = {
    "mounts_x": (),
    "mounts_height": (),
    "mounts_width": (),
    "wrecks_x": (),
    "wrecks_length": (),
    "wrecks_height": (),
    "base_depth": 0.0,
    "roughness_seed": 0,
}


#: the uncharted bumps' centres lie on [x_start + UNCHARTED_MARGIN, x_last_waypoint] [m]
UNCHARTED_MARGIN = 300.0


def uncharted_class(design: Design, outside: bool = False) -> tuple[float, float]:
    """(slope [deg], height [m]) of the bumps ``campaign --uncharted`` draws: the class of
    ``[world.unknown]`` at its limit, or 1.5 times both just outside it."""
    from ..sim.uncharted import OUTSIDE_FACTOR

    un = design.world.unknown
    if un is None:
        raise SimulationError("the design has no [world.unknown]: no class of uncharted terrain to draw")
    slope, height = math.degrees(un.max_slope), float(un.max_height)
    if outside:
        return min(OUTSIDE_FACTOR * slope, 89.0), OUTSIDE_FACTOR * height
    # below the limit by the grid's rounding, so that every step's slope stays inside the class:
    # 1e-9 relative, or the rounding of the chart's depths minus the field (a few ulps of the
    # deepest depth over one grid step) where the class is so shallow that this is larger
    from ..sim.world import SEABED_DX

    depth = max(abs(float(z)) for z in design.mission.workspace[1])
    rel = max(1e-9, 8.0 * math.ulp(depth) / (SEABED_DX * math.tan(math.radians(slope))))
    if rel >= 0.5:
        raise SimulationError(
            f"[world.unknown] max_slope_deg = {slope:g}: too shallow to draw on the seabed grid "
            f"({SEABED_DX:g} m steps at depths to {depth:g} m)"
        )
    return slope * (1.0 - rel), height


def draw_uncharted(design: Design, seed: int, index: int, controller: str, outside: bool = False) -> Scenario:
    """Scenario ``index`` of an ``--uncharted`` campaign (:data:`UNCHARTED_DISTRIBUTION`): the
    design's chart with a seeded bump field of the class, the random family's heave and start."""
    rng = np.random.default_rng([int(seed), int(index)])
    slope, height = uncharted_class(design, outside)
    return Scenario(
        index=int(index),
        seed=int(seed),
        controller=controller,
        **CHART_WORLD,
        heave_values=(),
        heave_segment=0.0,
        world_kind="uncharted",
        bump_seed=int(rng.integers(2**31)),
        bump_slope_deg=slope,
        bump_height=height,
        **_heave_and_start(design, rng),
    )


def _uncharted_world(design: Design, scn: Scenario) -> World:
    from ..sim import make_world
    from ..sim.uncharted import bump_field, draw_bumps, uncharted_world

    # a row is read from a file: its bump fields are checked here, so that a damaged or forged
    # row is a one-line refusal naming the column, not the generator's own error
    slope, height, seed = scn.bump_slope_deg, scn.bump_height, scn.bump_seed
    if not (0.0 < slope < 90.0 and 0.0 < height < math.inf and 0 <= seed <= 2**63 - 1):
        raise SimulationError(
            f"campaign row: an uncharted world needs 0 < scn_bump_slope_deg < 90, a finite "
            f"scn_bump_height > 0 and 0 <= scn_bump_seed < 2^63; got {slope!r}, {height!r}, {seed!r}"
        )
    chart = make_world(design)
    if scn.bumps:
        flat = scn.bumps
        triples = [tuple(flat[i : i + 3]) for i in range(0, len(flat), 3)]
        try:
            if len(flat) % 3:
                raise ValueError(f"{len(flat)} numbers, not (centre, width, height) triples")
            field = bump_field(chart.seabed_x, slope, height, triples)  # type: ignore[arg-type]
        except ValueError as e:
            raise SimulationError(f"campaign row: scn_bumps: {e}") from None
        return uncharted_world(chart, field)
    xs, _ = path_depth(design)
    span = (float(xs[0]) + UNCHARTED_MARGIN, float(xs[-1]))
    field = draw_bumps(chart.seabed_x, scn.bump_slope_deg, scn.bump_height, scn.bump_seed, span=span)
    return uncharted_world(chart, field)


def _world(scn: Scenario) -> World:
    from ..sim import World
    from ..sim.world import SEABED_DX, SECTION_SIZE, Seamount, seabed_profile, wreck_polygon

    x = np.arange(0.0, SECTION_SIZE + 0.5 * SEABED_DX, SEABED_DX)
    mounts = tuple(
        Seamount(a, b, c) for a, b, c in zip(scn.mounts_x, scn.mounts_height, scn.mounts_width, strict=True)
    )
    z = seabed_profile(x, mounts, scn.base_depth, roughness=2.0, seed=scn.roughness_seed)
    wrecks = tuple(
        wreck_polygon(c, L, H, x, z)
        for c, L, H in zip(scn.wrecks_x, scn.wrecks_length, scn.wrecks_height, strict=True)
    )
    return World(
        name=f"random-{scn.seed}-{scn.index}", seabed_x=x, seabed_z=z, polygons=wrecks, seamounts=mounts
    )


def heave_disturbance(design: Design, scn: Scenario) -> Disturbance | StateFeedbackHeave:
    """The scenario's heave profile (|w| <= its amplitude; the bound w_bar is recorded)."""
    from ..sim import Disturbance
    from ..sim.disturbance import StateFeedbackHeave

    wb, dt = design.limits.heave_max, design.mpc.dt
    k = scn.heave_kind
    if k == "heave_dynamics":
        return Disturbance("heave_dynamics", scn.heave_amplitude, dt=dt, seed=scn.heave_seed, bound=wb)
    if k == "held":
        return Disturbance(
            "sequence", scn.heave_amplitude, dt=dt, values=(scn.heave_sign * scn.heave_amplitude,), bound=wb
        )
    if k == "bang_bang":
        return Disturbance("bang_bang", scn.heave_amplitude, period=scn.heave_period, dt=dt, bound=wb)
    if k == "resonant":
        return Disturbance("sinusoid", scn.heave_amplitude, period=scn.heave_period, dt=dt, bound=wb)
    if k == "piecewise":
        return Disturbance(
            "sequence", scn.heave_amplitude, dt=scn.heave_segment, values=scn.heave_values, bound=wb
        )
    if k == "square":  # +-A alternating every half period from heave_sign * A, to past t_max
        half = 0.5 * scn.heave_period
        n = int(math.ceil(run_horizon(design) / half)) + 2
        vals = tuple(scn.heave_sign * scn.heave_amplitude * (1.0 if i % 2 == 0 else -1.0) for i in range(n))
        return Disturbance("sequence", scn.heave_amplitude, dt=half, values=vals, bound=wb)
    if k == "sinusoid":
        return Disturbance(
            "sinusoid", scn.heave_amplitude, period=scn.heave_period, dt=dt, bound=wb, phase=scn.heave_phase
        )
    if k == "feedback":
        return StateFeedbackHeave(scn.heave_law, scn.heave_amplitude, dt=dt, bound=wb)
    raise SimulationError(f"unknown heave kind {k!r} in a campaign row")


def run_horizon(design: Design) -> float:
    """The closed loop's default t_max [s]: 2 x path length / u_bar + 60 s (``sim.loop``)."""
    pts = np.vstack([np.array(design.mission.start[:2]), np.array(design.mission.waypoints, float)])
    return 2.0 * float(np.sum(np.hypot(*np.diff(pts, axis=0).T))) / design.limits.surge_max + 60.0


def scenario_design(design: Design, scn: Scenario) -> Design:
    """The design with the scenario's initial state (what its run's controller is built for)."""
    x0, z0, _ = design.mission.start
    return design.replace(
        "mission.start", [float(x0), float(z0 + scn.start_dz), math.degrees(scn.start_pitch)]
    )


def build(design: Design, scn: Scenario) -> tuple[Design, World, Disturbance | StateFeedbackHeave]:
    """The design with the scenario's initial state, its world and its heave profile."""
    from ..sim import make_world

    start_design = scenario_design(design, scn)
    if scn.world_kind == "design":
        world = make_world(design)
    elif scn.world_kind == "random":
        world = _world(scn)
    elif scn.world_kind == "uncharted":
        world = _uncharted_world(design, scn)
    else:
        raise SimulationError(f"unknown world kind {scn.world_kind!r} in a campaign row")
    return start_design, world, heave_disturbance(design, scn)
