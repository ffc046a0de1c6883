"""The ``[formulation]`` section of a design file: which RNMPC formulation the design uses.

``kind = "paper"`` (the default) is the paper's point-regulating RNMPC of Eq. (9).
``kind = "path_following"`` follows each leg instead (:mod:`rnmpc_verify.pathfollow`): the state
is the cross-track error e, the pitch error psi = theta - theta_l and a free along-track s.

======================  ===============================================  =====================
symbol                   meaning                                          key
======================  ===============================================  =====================
u_r                      cruise surge held by the terminal law [m/s]      ``cruise_speed``
K = (k_e, k_psi)         terminal pitch-rate law q = K (e, psi)           ``gain``
P_T                      terminal set {xi^T P_T xi <= 1}, xi = (e, psi)   ``terminal_set``
P_V                      terminal cost V = xi^T P_V xi                    ``terminal_cost``
e_bar                    cross-track corridor |e| <= e_bar [m]            ``corridor``
psi_s                    sector of the inclusion sin psi / psi [deg]      ``sector_deg``
======================  ===============================================  =====================

Any of the path-following keys left out is synthesized (:func:`pathfollow.synthesis.synthesize`);
every key given is checked, never trusted. This module holds only the schema and its checks, so
that :mod:`rnmpc_verify.design` can import it without the solvers.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from pydantic import BaseModel, ConfigDict, FiniteFloat, StrictStr

__all__ = ["FORMULATION_KINDS", "FormulationSection", "Formulation", "build_formulation"]

FORMULATION_KINDS = ("paper", "path_following")
_PF_KEYS = ("cruise_speed", "gain", "terminal_set", "terminal_cost", "corridor", "sector_deg")

Matrix2 = tuple[tuple[float, float], tuple[float, float]]


class FormulationSection(BaseModel):
    """File schema of ``[formulation]`` (strict, no unknown keys)."""

    model_config = ConfigDict(strict=True, extra="forbid", frozen=True)
    kind: StrictStr = "paper"
    cruise_speed: FiniteFloat | None = None
    gain: list[FiniteFloat] | None = None
    terminal_set: list[Any] | None = None
    terminal_cost: list[Any] | None = None
    corridor: FiniteFloat | None = None
    sector_deg: FiniteFloat | None = None


@dataclass(frozen=True)
class Formulation:
    """The validated section; path-following values in SI units and radians (None: synthesized)."""

    kind: str = "paper"
    cruise_speed: float | None = None
    gain: tuple[float, float] | None = None
    terminal_set: Matrix2 | None = None
    terminal_cost: Matrix2 | None = None
    corridor: float | None = None
    sector: float | None = None  # rad

    @property
    def path_following(self) -> bool:
        return self.kind == "path_following"

    def to_dict(self) -> dict[str, Any]:
        return {k: (None if v is None else _plain(v)) for k, v in self.__dict__.items()}


def _plain(v: Any) -> Any:
    return [_plain(x) for x in v] if isinstance(v, tuple) else v


Check = Callable[[bool, str, str], None]


def _matrix2(value: list[Any], path: str, check: Check) -> Matrix2:
    ok_num = lambda v: isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)  # noqa: E731
    if len(value) == 2 and all(ok_num(v) for v in value):
        m = np.diag([float(v) for v in value])
    else:
        check(
            len(value) == 2
            and all(isinstance(r, list) and len(r) == 2 and all(ok_num(v) for v in r) for r in value),
            path,
            f"must be a diagonal list of 2 numbers or a 2x2 matrix of finite numbers; got {value!r}",
        )
        m = np.array(value, dtype=float)
        check(bool(m[0, 1] == m[1, 0]), path, f"must be symmetric; got {value!r}")
    eig = np.linalg.eigvalsh(m)
    check(
        bool(np.all(eig > 0)), path, f"must be positive definite; eigenvalues are {[float(e) for e in eig]}"
    )
    return ((float(m[0, 0]), float(m[0, 1])), (float(m[1, 0]), float(m[1, 1])))


def build_formulation(
    sec: FormulationSection, surge_min: float, surge_max: float, pitch_max_deg: float, check: Check
) -> Formulation:
    """Semantic checks of ``[formulation]`` (``check(cond, key_path, message)`` raises)."""
    hint = ""
    if sec.kind not in FORMULATION_KINDS:
        import difflib

        close = difflib.get_close_matches(sec.kind, FORMULATION_KINDS, n=1, cutoff=0.6)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
    check(
        sec.kind in FORMULATION_KINDS,
        "[formulation].kind",
        f"must be one of {', '.join(FORMULATION_KINDS)}{hint}; got {sec.kind!r}",
    )
    if sec.kind == "paper":
        for key in _PF_KEYS:
            check(
                getattr(sec, key) is None,
                f"[formulation].{key}",
                'applies only to kind = "path_following"; remove it or set kind',
            )
        return Formulation()
    u_r = sec.cruise_speed
    if u_r is not None:
        check(
            u_r > 0 and surge_min <= u_r <= surge_max,
            "[formulation].cruise_speed",
            f"must be > 0 and lie in [surge_min, surge_max] = [{surge_min}, {surge_max}]; got {u_r}",
        )
    gain = None
    if sec.gain is not None:
        check(len(sec.gain) == 2, "[formulation].gain", f"must be [k_e, k_psi]; got {sec.gain}")
        gain = (float(sec.gain[0]), float(sec.gain[1]))
    pt = None if sec.terminal_set is None else _matrix2(sec.terminal_set, "[formulation].terminal_set", check)
    pv = (
        None
        if sec.terminal_cost is None
        else _matrix2(sec.terminal_cost, "[formulation].terminal_cost", check)
    )
    if sec.corridor is not None:
        check(sec.corridor > 0, "[formulation].corridor", f"must be > 0; got {sec.corridor}")
    sector = None
    if sec.sector_deg is not None:
        check(
            0 < sec.sector_deg < pitch_max_deg,
            "[formulation].sector_deg",
            f"must lie in (0, [limits].pitch_max_deg = {pitch_max_deg}); got {sec.sector_deg}",
        )
        sector = math.radians(sec.sector_deg)
    return Formulation("path_following", u_r, gain, pt, pv, sec.corridor, sector)
