"""The design file's structure: one strict pydantic model per TOML section (see :mod:`.design`).

pydantic checks structure and types (strict: no "1" for 1.0, no bool for a number, no unknown key);
the semantic checks of :mod:`.design` name the key path themselves.
"""

from __future__ import annotations

from typing import Any

from pydantic import BaseModel, ConfigDict, FiniteFloat, StrictInt, StrictStr

from .pathfollow.spec import FormulationSection

__all__ = ["DesignFileModel", "SECTIONS"]


class _Section(BaseModel):
    model_config = ConfigDict(strict=True, extra="forbid", frozen=True)


class _Vehicle(_Section):
    collision_radius: FiniteFloat
    sonar_offset: FiniteFloat


class _Limits(_Section):
    surge_min: FiniteFloat
    surge_max: FiniteFloat
    pitch_rate_max_deg: FiniteFloat
    pitch_max_deg: FiniteFloat
    heave_max: FiniteFloat


class _Mpc(_Section):
    dt: FiniteFloat
    horizon: StrictInt
    Q: list[Any]
    R: list[Any]
    P: list[Any]
    safe_distance: FiniteFloat


class _Terminal(_Section):
    k1: FiniteFloat
    k2: FiniteFloat
    pitch_max_deg: FiniteFloat
    epsilon: FiniteFloat | None = None
    epsilon_f: FiniteFloat | None = None


class _Sonar(_Section):
    half_swath_deg: FiniteFloat
    beam_step_deg: FiniteFloat
    range: FiniteFloat
    rate_hz: FiniteFloat


class _Mission(_Section):
    start: list[FiniteFloat]
    waypoints: list[list[FiniteFloat]]
    arrival_radius: FiniteFloat
    workspace: list[list[FiniteFloat]]


class _Dva(_Section):
    # Defaults are the preset's tuning (see presets/tase2024.toml for how it was chosen).
    gain: FiniteFloat = 1.0
    lookahead: FiniteFloat = 1.0
    margin: FiniteFloat = 40.0
    blend_time: FiniteFloat = 2.0
    trigger_distance: FiniteFloat = 120.0


class _Disturbance(_Section):
    kind: StrictStr = "heave_dynamics"
    seed: StrictInt = 0
    amplitude: FiniteFloat | None = None
    period: FiniteFloat = 30.0
    values: list[FiniteFloat] = []


class _Unknown(_Section):
    # [world.unknown]: the uncharted bump field on the charted seabed (sim/uncharted.py)
    max_slope_deg: FiniteFloat
    max_height: FiniteFloat


class _World(_Section):
    name: StrictStr = "tase2024"
    seed: StrictInt = 0
    unknown: _Unknown | None = None


class _File(_Section):
    name: StrictStr
    vehicle: _Vehicle
    limits: _Limits
    mpc: _Mpc
    terminal: _Terminal
    sonar: _Sonar
    mission: _Mission
    dva: _Dva = _Dva()
    disturbance: _Disturbance = _Disturbance()
    world: _World = _World()
    formulation: FormulationSection = FormulationSection()
    # the practical ranges a fix may propose (rnmpc_verify.practical); checked there
    practical: dict[str, Any] | None = None


#: the file's sections, in order (every key but ``name``).
SECTIONS = tuple(k for k in _File.model_fields if k != "name")
#: the design file's pydantic model (documents.design publishes its JSON Schema).
DesignFileModel = _File
