"""Design files: load, validate and normalise a TOML design into an immutable :class:`Design`.

Every key, with its unit, is in ``presets/tase2024.toml``. Units are SI; a key ending in ``_deg`` holds
degrees and becomes radians on load (its name loses the suffix). The paper uses some symbols
twice, so the code gives them two names:

=======================  ===================================== ==========================
paper                    meaning                               code
=======================  ===================================== ==========================
R (Eqs. 12, 30-32)       AUV collision radius                  ``vehicle.collision_radius``
R (sonar model, 33)      sonar range                           ``sonar.range``
l_B (24b)                sonar offset ahead of O_B             ``vehicle.sonar_offset``
u_bar, q_bar (14)        surge and pitch-rate bounds           ``limits.surge_max``, ``limits.pitch_rate_max``
theta_bar (13)           pitch bound of X                      ``limits.pitch_max``
w_bar (Assumption 1)     heave-velocity bound                  ``limits.heave_max``
gamma = w_bar*dt (4)     disturbance bound of W                ``Design.gamma``
Delta t, N               sample time, horizon                  ``mpc.dt``, ``mpc.horizon``
Q, R, P (10)             stage / input / terminal weights      ``mpc.Q``, ``mpc.R``, ``mpc.P``
d_min (31)               safety distance                       ``mpc.safe_distance``
k1, k2 (19)              terminal-controller gains             ``terminal.k1``, ``terminal.k2``
k1 (41)                  DVA pitch gain (a different k1)       ``dva.gain``
gamma (38)               DVA bearing angle (a different gamma) (computed in control/dva.py)
|theta| <= pi/4 (22)     terminal-region pitch bound           ``terminal.pitch_max``
epsilon, epsilon_f (23)  terminal radius and level             ``terminal.epsilon``, ``terminal.epsilon_f``
beta, Delta beta         half swath, beam spacing              ``sonar.half_swath``, ``sonar.beam_step``
2 beta/Delta beta + 1    beam count                            ``Design.beam_count``
R_d                      waypoint arrival radius               ``mission.arrival_radius``
=======================  ===================================== ==========================
"""

from __future__ import annotations

import difflib
import math
import sys
import tomllib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any, Literal, get_args

import numpy as np
from pydantic import BaseModel, ValidationError

from .design_file import SECTIONS as _SECTIONS
from .design_file import DesignFileModel
from .errors import DesignError
from .pathfollow.spec import Formulation, build_formulation
from .settings import BEAM_COUNT_TOL, PD_EIG_TOL

__all__ = [
    "Design",
    "DesignFileModel",
    "Vehicle",
    "Limits",
    "Mpc",
    "Terminal",
    "Sonar",
    "Mission",
    "Dva",
    "DisturbanceSpec",
    "WorldSpec",
    "UnknownTerrain",
    "load_design",
    "load_preset",
    "design_from_dict",
    "PRESETS",
    "DISTURBANCE_KINDS",
    "WORLD_NAMES",
    "MAX_MAGNITUDE",
    "MIN_MAGNITUDE",
    "MAX_HORIZON",
    "MAX_WAYPOINTS",
    "MAX_SEQUENCE",
    "MAX_BEAMS",
    "MAX_SEED",
]

PRESETS = ("tase2024",)
#: size of a design file (the presets are about 2 kB).
MAX_DESIGN_BYTES = 1 << 20
#: nesting of tables and arrays in a design file (the schema needs 4: a matrix in a section)
MAX_DESIGN_DEPTH = 16
DISTURBANCE_KINDS = ("heave_dynamics", "constant", "sinusoid", "bang_bang", "sequence")
WORLD_NAMES = ("tase2024", "flat", "seamounts")

Matrix = tuple[tuple[float, ...], ...]


_File = DesignFileModel


# --------------------------------------------------------------------------- the Design


@dataclass(frozen=True)
class Vehicle:
    collision_radius: float
    sonar_offset: float


@dataclass(frozen=True)
class Limits:
    surge_min: float
    surge_max: float
    pitch_rate_max: float  # rad/s
    pitch_max: float  # rad
    heave_max: float


@dataclass(frozen=True)
class Mpc:
    dt: float
    horizon: int
    Q: Matrix
    R: Matrix
    P: Matrix
    safe_distance: float

    def weights(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Q, R, P as fresh numpy arrays."""
        return np.array(self.Q), np.array(self.R), np.array(self.P)


@dataclass(frozen=True)
class Terminal:
    k1: float
    k2: float
    pitch_max: float  # rad
    epsilon: float | None
    epsilon_f: float | None


@dataclass(frozen=True)
class Sonar:
    half_swath: float  # rad
    beam_step: float  # rad
    range: float
    rate_hz: float


@dataclass(frozen=True)
class Mission:
    start: tuple[float, float, float]  # x, z, pitch [rad]
    waypoints: tuple[tuple[float, float], ...]
    arrival_radius: float
    workspace: tuple[tuple[float, float], tuple[float, float]]

    def reference_pitches(self) -> tuple[float, ...]:
        """theta_l of Eq. (1) for each leg; the first leg starts at the start position."""
        pts = [self.start[:2], *self.waypoints]
        return tuple(
            0.0 - math.atan((z1 - z0) / (x1 - x0)) for (x0, z0), (x1, z1) in zip(pts, pts[1:], strict=False)
        )


@dataclass(frozen=True)
class Dva:
    gain: float
    lookahead: float
    margin: float
    blend_time: float
    trigger_distance: float


@dataclass(frozen=True)
class DisturbanceSpec:
    kind: Literal["heave_dynamics", "constant", "sinusoid", "bang_bang", "sequence"]
    seed: int
    amplitude: float
    period: float
    values: tuple[float, ...]


@dataclass(frozen=True)
class UnknownTerrain:
    """``[world.unknown]``: the uncharted part of the world, a bump field b(x) on the charted
    seabed (the solid rises to seabed(x) - b(x), z down) with 0 <= b <= ``max_height`` and
    |b'| <= tan(``max_slope``): a Lipschitz height function, single-valued (no overhangs, no
    floating obstacles). Wrecks and discs stay as charted."""

    max_slope: float  # rad, in (0, pi/2)
    max_height: float  # m, > 0


@dataclass(frozen=True)
class WorldSpec:
    name: str
    seed: int
    #: the uncharted class; None: the chart is the whole world (no ``[world.unknown]``)
    unknown: UnknownTerrain | None = None


@dataclass(frozen=True)
class Design:
    """A validated design, SI units and radians. Immutable; derive variants with :meth:`replace`."""

    name: str
    vehicle: Vehicle
    limits: Limits
    mpc: Mpc
    terminal: Terminal
    sonar: Sonar
    mission: Mission
    dva: Dva
    disturbance: DisturbanceSpec
    world: WorldSpec
    source: str  # preset name or file path, for reports
    raw_toml: tuple[tuple[str, Any], ...]  # the file's content in file units, for replace()
    formulation: Formulation = Formulation()  # [formulation]; the paper's RNMPC by default

    # ---- derived quantities
    @property
    def gamma(self) -> float:
        """gamma = w_bar * dt, the radius of W in Eq. (4)."""
        return self.limits.heave_max * self.mpc.dt

    @property
    def beam_count(self) -> int:
        """Number of beams 2 beta / Delta beta + 1 (512 for the paper's sonar)."""
        ratio = 2.0 * self.sonar.half_swath / self.sonar.beam_step
        return int(math.floor(ratio + BEAM_COUNT_TOL)) + 1

    @property
    def raw(self) -> dict[str, Any]:
        """The design as a file-unit dictionary (a deep copy), as it would be written to TOML."""
        # _thaw builds every table and list afresh, and the leaves _build froze are immutable
        # (validated numbers, strings, booleans), so no deep copy is needed
        return _thaw(self.raw_toml)

    def replace(self, path: str, value: Any) -> Design:
        """A new, re-validated Design with one file key changed, e.g. ``replace("mpc.dt", 0.5)``.

        ``path`` uses the file's key names (``limits.pitch_max_deg``, not radians).
        """
        raw = self.raw
        node = raw
        *parents, leaf = path.split(".")
        for p in parents:
            node = node.setdefault(p, {})
            if not isinstance(node, dict):
                raise DesignError(f"{path}: {p} is not a section", key=path)
        node[leaf] = value
        return design_from_dict(raw, source=f"{self.source} with {path}={value!r}")

    def to_dict(self) -> dict[str, Any]:
        """The normalised design (SI, radians) with derived quantities, JSON-ready."""

        def sec(obj: Any) -> dict[str, Any]:
            return {k: _jsonable(v) for k, v in obj.__dict__.items()}

        return {
            "name": self.name,
            "source": self.source,
            "vehicle": sec(self.vehicle),
            "limits": sec(self.limits),
            "mpc": sec(self.mpc),
            "terminal": sec(self.terminal),
            "sonar": sec(self.sonar),
            "mission": {**sec(self.mission), "reference_pitches": list(self.mission.reference_pitches())},
            "dva": sec(self.dva),
            "disturbance": sec(self.disturbance),
            # [world.unknown] is listed only where the file has it, so chart-only designs keep
            # their documents
            "world": {
                k: v for k, v in sec(self.world).items() if k != "unknown" or self.world.unknown is not None
            },
            # only a non-default formulation is listed, so paper designs keep their documents
            **({"formulation": self.formulation.to_dict()} if self.formulation.path_following else {}),
            "derived": {
                "gamma": self.gamma,
                "beam_count": self.beam_count,
                "step_length_max": self.limits.surge_max * self.mpc.dt,
                # A simulated disturbance larger than w_bar is allowed (to break the bounds on
                # purpose); this flag says whether Assumption 1 holds for it.
                "disturbance_within_assumption1": self.disturbance.amplitude <= self.limits.heave_max,
            },
        }


def _jsonable(v: Any) -> Any:
    if isinstance(v, tuple):
        return [_jsonable(x) for x in v]
    if isinstance(v, UnknownTerrain):
        return {"max_slope": v.max_slope, "max_height": v.max_height}
    return v


def _freeze(obj: Any) -> Any:
    if isinstance(obj, dict):
        return tuple((k, _freeze(v)) for k, v in obj.items())
    if isinstance(obj, list):
        return ("__list__", tuple(_freeze(v) for v in obj))
    return obj


def _thaw(obj: Any) -> Any:
    if isinstance(obj, tuple) and len(obj) == 2 and obj[0] == "__list__":
        return [_thaw(v) for v in obj[1]]
    if isinstance(obj, tuple):
        return {k: _thaw(v) for k, v in obj}
    return obj


# --------------------------------------------------------------------------- loading


def load_preset(name: str = "tase2024") -> Design:
    """The embedded preset ``name`` (the paper's Section IV parameters for ``tase2024``)."""
    if name not in PRESETS:
        hint = _suggest(name, PRESETS)
        raise DesignError(f"unknown preset {name!r}{hint}; presets are {', '.join(PRESETS)}")
    text = resources.files("rnmpc_verify.presets").joinpath(f"{name}.toml").read_text("utf-8")
    return design_from_dict(tomllib.loads(text), source=f"preset:{name}")


def load_design(path: str | Path | None = None) -> Design:
    """Load a design file; ``None`` or a preset name gives the embedded preset."""
    if path is None:
        return load_preset()
    if str(path) in PRESETS:
        return load_preset(str(path))
    from .documents.files import read_text

    p = Path(path)
    try:
        missing = not p.exists() and not p.is_symlink()
    except OSError as exc:  # too long a name, a loop of links, ...
        raise DesignError(f"design file {str(p)[:200]!r}: {exc.strerror or exc}") from None
    if missing:
        raise DesignError(f"design file {str(p)!r} does not exist")
    # a regular file within the limit only: a FIFO, device or socket is refused before reading
    text = read_text(p, MAX_DESIGN_BYTES, DesignError, "design file")
    return design_from_dict(parse_design_text(text, str(p)), source=str(p))


def parse_design_text(text: str, where: str) -> dict[str, Any]:
    """A design file's TOML text as a dictionary: a leading byte-order mark (which some editors
    write) is dropped, and tables or arrays nested deeper than :data:`MAX_DESIGN_DEPTH` are refused
    (the TOML parser recurses per level: a file nested thousands deep exhausted Python's stack)."""
    from .documents.files import json_depth

    if text.startswith("\ufeff"):
        text = text[1:]
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise DesignError(f"{where}: not valid TOML: {exc}") from None
    except RecursionError:
        raise DesignError(f"{where}: tables or arrays nested deeper than {MAX_DESIGN_DEPTH}") from None
    except ValueError:  # Python's own limit on the digits of an integer it converts
        raise DesignError(
            f"{where}: a number has more than {sys.get_int_max_str_digits()} digits, more than can be read"
        ) from None
    if json_depth(data) > MAX_DESIGN_DEPTH:
        raise DesignError(f"{where}: tables or arrays nested deeper than {MAX_DESIGN_DEPTH}")
    return data


def design_from_dict(data: Any, source: str = "<dict>") -> Design:
    """Validate a file-unit dictionary (as parsed from TOML) into a :class:`Design`."""
    if not isinstance(data, dict):
        raise DesignError(f"a design must be a table of sections, got {type(data).__name__}")
    try:
        f = _File.model_validate(data)
    except ValidationError as exc:
        raise DesignError(*_first_error(exc, data)) from None
    return _build(f, data, source)


def _path(loc: tuple[Any, ...]) -> str:
    """('mission', 'waypoints', 2, 0) -> '[mission].waypoints[2][0]'; ('name',) -> 'name'."""
    if not loc:
        return "<design>"
    if len(loc) >= 2 and loc[:2] == ("world", "unknown"):  # the sub-table [world.unknown]
        loc = ("world.unknown", *loc[2:])
    head, *rest = loc
    out = f"[{head}]" if head in _SECTIONS or head == "world.unknown" else str(head)
    for part in rest:
        out += f"[{part}]" if isinstance(part, int) else f".{part}"
    return out


def _first_error(exc: ValidationError, data: dict[str, Any]) -> tuple[str, str]:
    errors = exc.errors()
    # A misspelt key also makes its correct spelling "missing": report the typo, with its hint.
    err = next((e for e in errors if e["type"] == "extra_forbidden"), errors[0])
    loc = tuple(err["loc"])
    path = _path(loc)
    kind = err["type"]
    if kind == "extra_forbidden":
        parent_model: type[BaseModel] = _File
        for part in loc[:-1]:
            ann = parent_model.model_fields[str(part)].annotation  # extra_forbidden: str keys
            # an optional sub-table ([world.unknown]) is annotated `Model | None`
            ann = next((a for a in get_args(ann) if isinstance(a, type) and issubclass(a, BaseModel)), ann)
            parent_model = ann if isinstance(ann, type) and issubclass(ann, BaseModel) else parent_model
        valid = list(parent_model.model_fields)
        hint = _suggest(str(loc[-1]), valid)
        where = "the design" if len(loc) == 1 else _path(loc[:-1])
        return (f"{path}: unknown key in {where}{hint}; valid keys are {', '.join(valid)}", path)
    if kind == "missing":
        return (f"{path} is required but missing", path)
    got = err.get("input")
    if kind == "finite_number":
        return (f"{path} must be a finite number; got {got!r}", path)
    if kind in ("float_type", "float_parsing"):
        if isinstance(got, int) and not isinstance(got, bool):  # an integer past the float range
            return (f"{path} must be at most {MAX_MAGNITUDE:g} in magnitude; got {_short(got)}", path)
        return (f"{path} must be a number; got {got!r} ({type(got).__name__})", path)
    if kind in ("int_type", "int_parsing", "int_from_float"):
        return (f"{path} must be an integer; got {got!r} ({type(got).__name__})", path)
    if kind in ("model_type", "model_attributes_type", "dict_type"):
        return (f"{path} must be a table (a [section]); got {got!r}", path)
    if kind == "list_type":
        return (f"{path} must be a list; got {got!r}", path)
    return (f"{path}: {err['msg'].lower()}; got {got!r}", path)


def _suggest(word: str, options: Any) -> str:
    close = difflib.get_close_matches(word, list(options), n=1, cutoff=0.6)
    return f" (did you mean {close[0]!r}?)" if close else ""


def _check(cond: bool, path: str, message: str) -> None:
    # Written as `if not cond` so that NaN comparisons, which are all False, fail too.
    if not cond:
        raise DesignError(f"{path} {message}", key=path)


def _matrix(value: list[Any], n: int, path: str) -> Matrix:
    def num(v: Any, where: str) -> float:
        _check(isinstance(v, (int, float)) and not isinstance(v, bool), where, f"must be a number; got {v!r}")
        _check(isinstance(v, int) or math.isfinite(v), where, f"must be finite; got {v!r}")
        return float(v)

    if len(value) == n and all(not isinstance(v, list) for v in value):
        diag = [num(v, f"{path}[{i}]") for i, v in enumerate(value)]
        m = np.diag(diag)
    elif len(value) == n and all(isinstance(r, list) for r in value):
        rows = []
        for i, row in enumerate(value):
            _check(
                len(row) == n, f"{path}[{i}]", f"must have {n} entries (an {n}x{n} matrix); got {len(row)}"
            )
            rows.append([num(v, f"{path}[{i}][{j}]") for j, v in enumerate(row)])
        m = np.array(rows)
        _check(np.allclose(m, m.T, rtol=0, atol=1e-12), path, f"must be symmetric; got {rows}")
    else:
        raise DesignError(
            f"{path} must be a diagonal list of {n} numbers or an {n}x{n} matrix; got {value!r}", key=path
        )
    eig = np.linalg.eigvalsh(m)
    if not bool(np.all(eig > PD_EIG_TOL)):
        _check(False, path, f"must be positive definite; eigenvalues are {[float(e) for e in eig]}")
    return tuple(tuple(float(x) for x in row) for row in m)


#: largest magnitude of a number in a design file. "Finite" alone let through values whose
#: squares and products (k1^2 dt^2, u_bar^2 dt^2, 2 Q, ...) leave the float range, so the
#: theorems' closed forms could not be evaluated; 1e30 keeps products of ten of them finite.
MAX_MAGNITUDE = 1e30
#: smallest non-zero magnitude of a number in a design file, 2^-256 (about 8.6e-78). Below
#: the smallest normal float (2.2e-308) a value has lost its precision and the computation's
#: divisions by steps and rates overflow or divide by zero (a 5e-324 beam step); and every
#: statement ``check`` writes must re-check: the exact binary value of a float of magnitude
#: 2^-k has a (52 + k)-bit denominator, and the posed problems hold products of up to six
#: such values (eps^2, q_bar^2, (k1 dt)^2 eps^2), which must fit the re-check kernel's
#: 2048-bit integers (eps = 1e-300 gave a 2099-bit one, and recheck refused check's own
#: document; eps, q_bar, dt and u_bar all at 2.5e-181 a 2401-bit one).
MIN_MAGNITUDE = 2.0**-256
#: largest horizon N: the fix search builds N + 200 horizons' exact radii (N = 500 took 1 GB,
#: N = 100000 grew to 23.8 GB, N = 10^6 aborted in GNU MP); the paper's N is 5.
MAX_HORIZON = 200
#: most waypoints: each leg poses its own for-all problems and exact terms.
MAX_WAYPOINTS = 256
#: most samples of a "sequence" disturbance.
MAX_SEQUENCE = 100_000
#: most sonar beams 2 beta / delta beta + 1 (the paper's sonar has 512): every scan casts each.
MAX_BEAMS = 65_536
#: largest seed: numpy's generators take any integer, a seed is kept as a 64-bit one in rows.
MAX_SEED = 2**63 - 1
_INT_KEYS = {("mpc", "horizon"), ("disturbance", "seed"), ("world", "seed")}


def _check_magnitudes(node: Any, loc: tuple[Any, ...]) -> None:
    if isinstance(node, dict):
        for k, v in node.items():
            _check_magnitudes(v, (*loc, k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            _check_magnitudes(v, (*loc, i))
    elif isinstance(node, (int, float)) and not isinstance(node, bool) and loc[:2] not in _INT_KEYS:
        # an int compares with the float bounds exactly (float() of a 400-digit one overflows);
        # non-finite values are named by the checks below ("must be finite")
        finite = isinstance(node, int) or math.isfinite(node)
        # the messages are written only for a failing value (a fix search builds a thousand
        # variants, and formatting every number's message was a quarter of each build)
        if not (not finite or abs(node) <= MAX_MAGNITUDE):
            _check(
                False,
                _path(loc),
                f"must be at most {MAX_MAGNITUDE:g} in magnitude (products of design values must "
                f"stay within the float range); got {_short(node)}",
            )
        if not (not finite or node == 0 or abs(node) >= MIN_MAGNITUDE):
            _check(
                False,
                _path(loc),
                f"must be 0 or at least 2^-256 = {MIN_MAGNITUDE:.6g} in magnitude (the exact values of "
                f"the statements check poses, products of up to six design values, must fit the "
                f"re-check kernel's 2048-bit integers; a subnormal step divides by zero); got {node!r}",
            )


def _short(v: Any) -> str:
    """A number for an error line (a 400-digit integer is shown by its digit count)."""
    if isinstance(v, int) and abs(v) > 10**30:
        return f"an integer of {len(str(abs(v)))} digits"
    return repr(v)


def _build(f: _File, data: dict[str, Any], source: str) -> Design:
    v, lim, mpc, ter, son, mis = f.vehicle, f.limits, f.mpc, f.terminal, f.sonar, f.mission
    _check(len(f.name.strip()) > 0, "name", "must not be empty")
    _check_magnitudes(data, ())

    _check(v.collision_radius > 0, "[vehicle].collision_radius", f"must be > 0; got {v.collision_radius}")
    _check(v.sonar_offset >= 0, "[vehicle].sonar_offset", f"must be >= 0; got {v.sonar_offset}")

    _check(lim.surge_min >= 0, "[limits].surge_min", f"must be >= 0; got {lim.surge_min}")
    _check(lim.surge_max > 0, "[limits].surge_max", f"must be > 0; got {lim.surge_max}")
    _check(
        lim.surge_min <= lim.surge_max,
        "[limits].surge_min",
        f"must be <= [limits].surge_max ({lim.surge_max}); got {lim.surge_min}",
    )
    _check(
        lim.pitch_rate_max_deg > 0,
        "[limits].pitch_rate_max_deg",
        f"must be > 0; got {lim.pitch_rate_max_deg}",
    )
    _check(
        0 < lim.pitch_max_deg < 90,
        "[limits].pitch_max_deg",
        f"must lie in (0, 90) degrees (no Euler singularity, Eq. 13); got {lim.pitch_max_deg}",
    )
    _check(lim.heave_max >= 0, "[limits].heave_max", f"must be >= 0; got {lim.heave_max}")

    _check(mpc.dt > 0, "[mpc].dt", f"must be > 0; got {mpc.dt}")
    _check(mpc.horizon >= 1, "[mpc].horizon", f"must be an integer >= 1; got {_short(mpc.horizon)}")
    _check(
        mpc.horizon <= MAX_HORIZON,
        "[mpc].horizon",
        f"must be at most {MAX_HORIZON} (the exact radii and the fix search's horizons must fit "
        f"in memory); got {_short(mpc.horizon)}",
    )
    Q = _matrix(mpc.Q, 3, "[mpc].Q")
    R = _matrix(mpc.R, 2, "[mpc].R")
    P = _matrix(mpc.P, 3, "[mpc].P")
    _check(mpc.safe_distance >= 0, "[mpc].safe_distance", f"must be >= 0; got {mpc.safe_distance}")

    _check(
        0 < ter.pitch_max_deg < 90,
        "[terminal].pitch_max_deg",
        f"must lie in (0, 90) degrees; got {ter.pitch_max_deg}",
    )
    if ter.epsilon is not None:
        _check(ter.epsilon > 0, "[terminal].epsilon", f"must be > 0; got {ter.epsilon}")
    if ter.epsilon_f is not None:
        _check(ter.epsilon_f > 0, "[terminal].epsilon_f", f"must be > 0; got {ter.epsilon_f}")

    _check(
        0 < son.half_swath_deg < 180,
        "[sonar].half_swath_deg",
        f"must lie in (0, 180) degrees; got {son.half_swath_deg}",
    )
    _check(
        0 < son.beam_step_deg <= 2 * son.half_swath_deg,
        "[sonar].beam_step_deg",
        f"must lie in (0, 2*half_swath_deg = {2 * son.half_swath_deg}]; got {son.beam_step_deg}",
    )
    beams = 2 * son.half_swath_deg / son.beam_step_deg + 1
    _check(
        beams <= MAX_BEAMS,
        "[sonar].beam_step_deg",
        f"makes 2*half_swath_deg/beam_step_deg + 1 = {beams:.6g} beams, more than {MAX_BEAMS} "
        f"(every scan casts each); got {son.beam_step_deg}",
    )
    _check(son.range > 0, "[sonar].range", f"must be > 0; got {son.range}")
    _check(son.rate_hz > 0, "[sonar].rate_hz", f"must be > 0; got {son.rate_hz}")

    ws = mis.workspace
    _check(
        len(ws) == 2 and all(len(r) == 2 for r in ws),
        "[mission].workspace",
        f"must be [[x_min, x_max], [z_min, z_max]]; got {ws}",
    )
    (x0, x1), (z0, z1) = ws
    _check(x0 < x1, "[mission].workspace[0]", f"must have x_min < x_max (non-empty); got {ws[0]}")
    _check(z0 < z1, "[mission].workspace[1]", f"must have z_min < z_max (non-empty); got {ws[1]}")

    def inside(p: list[float]) -> bool:
        return x0 <= p[0] <= x1 and z0 <= p[1] <= z1

    _check(len(mis.start) == 3, "[mission].start", f"must be [x, z, pitch_deg]; got {mis.start}")
    _check(
        inside(mis.start), "[mission].start", f"must lie inside [mission].workspace {ws}; got {mis.start[:2]}"
    )
    _check(
        abs(mis.start[2]) <= lim.pitch_max_deg,
        "[mission].start[2]",
        f"(pitch) must satisfy |pitch| <= [limits].pitch_max_deg = {lim.pitch_max_deg}; got {mis.start[2]}",
    )
    _check(len(mis.waypoints) >= 1, "[mission].waypoints", "must hold at least one waypoint")
    _check(
        len(mis.waypoints) <= MAX_WAYPOINTS,
        "[mission].waypoints",
        f"must hold at most {MAX_WAYPOINTS} waypoints; got {len(mis.waypoints)}",
    )
    prev = mis.start[:2]
    seen: list[list[float]] = []
    for i, wp in enumerate(mis.waypoints):
        path = f"[mission].waypoints[{i}]"
        _check(len(wp) == 2, path, f"must be [x, z]; got {wp}")
        _check(inside(wp), path, f"must lie inside [mission].workspace {ws}; got {wp}")
        _check(wp not in seen, path, f"repeats waypoint {seen.index(wp) if wp in seen else ''}: {wp}")
        _check(
            wp[0] > prev[0],
            path,
            f"must lie ahead of the previous point in x (x = {prev[0]}): the vehicle has "
            f"u >= 0 and |pitch| < 90 deg, and Eq. (1) needs x_l != x_(l-1); got {wp}",
        )
        slope = math.degrees(math.atan(abs(wp[1] - prev[1]) / (wp[0] - prev[0])))
        _check(
            slope <= lim.pitch_max_deg,
            path,
            f"makes a leg of pitch {slope:.6g} deg (Eq. 1), steeper than "
            f"[limits].pitch_max_deg = {lim.pitch_max_deg}; got {wp}",
        )
        seen.append(wp)
        prev = wp
    _check(mis.arrival_radius > 0, "[mission].arrival_radius", f"must be > 0; got {mis.arrival_radius}")

    d, dist, w = f.dva, f.disturbance, f.world
    for key in ("gain", "lookahead", "blend_time", "trigger_distance"):
        val = getattr(d, key)
        _check(val > 0, f"[dva].{key}", f"must be > 0; got {val}")
    _check(d.margin >= 0, "[dva].margin", f"must be >= 0; got {d.margin}")

    if dist.kind not in DISTURBANCE_KINDS:  # the suggestion only for a failing kind
        _check(
            False,
            "[disturbance].kind",
            f"must be one of {', '.join(DISTURBANCE_KINDS)}{_suggest(dist.kind, DISTURBANCE_KINDS)}; "
            f"got {dist.kind!r}",
        )
    _check(
        0 <= dist.seed <= MAX_SEED,
        "[disturbance].seed",
        f"must lie in [0, 2^63 - 1]; got {_short(dist.seed)}",
    )
    amplitude = lim.heave_max if dist.amplitude is None else dist.amplitude
    _check(amplitude >= 0, "[disturbance].amplitude", f"must be >= 0; got {amplitude}")
    _check(dist.period > 0, "[disturbance].period", f"must be > 0; got {dist.period}")
    _check(
        len(dist.values) <= MAX_SEQUENCE,
        "[disturbance].values",
        f"must hold at most {MAX_SEQUENCE} samples; got {len(dist.values)}",
    )
    if dist.kind == "sequence":
        _check(
            len(dist.values) > 0,
            "[disturbance].values",
            'must hold at least one sample when kind = "sequence"',
        )
    if w.name not in WORLD_NAMES:
        _check(
            False,
            "[world].name",
            f"must be one of {', '.join(WORLD_NAMES)}{_suggest(w.name, WORLD_NAMES)}; got {w.name!r}",
        )
    _check(0 <= w.seed <= MAX_SEED, "[world].seed", f"must lie in [0, 2^63 - 1]; got {_short(w.seed)}")
    unknown = None
    if w.unknown is not None:
        un = w.unknown
        _check(
            0 < un.max_slope_deg < 90,
            "[world.unknown].max_slope_deg",
            f"must lie in (0, 90) degrees (a Lipschitz height function: no cliffs); got {un.max_slope_deg}",
        )
        _check(un.max_height > 0, "[world.unknown].max_height", f"must be > 0; got {un.max_height}")
        unknown = UnknownTerrain(math.radians(un.max_slope_deg), un.max_height)

    # ---- [practical]: the ranges a fix may propose (rnmpc_verify.practical); read from the raw
    # file by the fix search, so the Design's fields and its canonical JSON do not change
    from .practical import check_practical

    check_practical(data.get("practical"), _check)
    # ---- end [practical]

    rad = math.radians
    return Design(
        name=f.name,
        vehicle=Vehicle(v.collision_radius, v.sonar_offset),
        limits=Limits(
            lim.surge_min, lim.surge_max, rad(lim.pitch_rate_max_deg), rad(lim.pitch_max_deg), lim.heave_max
        ),
        mpc=Mpc(mpc.dt, mpc.horizon, Q, R, P, mpc.safe_distance),
        terminal=Terminal(ter.k1, ter.k2, rad(ter.pitch_max_deg), ter.epsilon, ter.epsilon_f),
        sonar=Sonar(rad(son.half_swath_deg), rad(son.beam_step_deg), son.range, son.rate_hz),
        mission=Mission(
            start=(mis.start[0], mis.start[1], rad(mis.start[2])),
            waypoints=tuple((p[0], p[1]) for p in mis.waypoints),
            arrival_radius=mis.arrival_radius,
            workspace=((x0, x1), (z0, z1)),
        ),
        dva=Dva(d.gain, d.lookahead, d.margin, d.blend_time, d.trigger_distance),
        # kind: a str checked against DISTURBANCE_KINDS above, the spec's Literal
        disturbance=DisturbanceSpec(
            dist.kind,  # type: ignore[arg-type]
            dist.seed,
            amplitude,
            dist.period,
            tuple(dist.values),
        ),
        world=WorldSpec(w.name, w.seed, unknown),
        source=source,
        raw_toml=_freeze(data),  # new tuples throughout; the validated leaves are immutable
        formulation=build_formulation(f.formulation, lim.surge_min, lim.surge_max, lim.pitch_max_deg, _check),
    )
