"""``rnmpc-verify tolerance``: how far one design key may move before a condition stops holding.

For a key of the design file (``limits.heave_max``, ``mpc.dt``, ``formulation.corridor``, ...) and
a set of target conditions (every registered condition of the design's formulation, or those
named), the search walks out from the file's value on each side, with steps that double
(a factor 1 + 0.01 * 2^k on a nonzero value, +-0.01 * 2^k from 0, +-2^k on an integer), until a
value where the targets do not all hold, then bisects between the last value where they hold
and the first where they do not. Each value is one check of the varied design (the targets and
every condition they rest on, :func:`..theory.dependencies.closure`; no fix search), so each
verdict is the checklist's: certified, refuted with evidence, or undecided.

Each side's end is a pair:

=============  =================================================================================
inside         the value nearest the end where every target holds (certified, in every reading)
outside        the first value beyond it where they do not, and why: ``refuted`` (a condition
               fails there, with its counterexample or exact closed form), ``gap`` (undecided:
               the engines did not settle a claim), ``invalid`` (the design file is not valid
               there: the key's own range); no outside value when the search reached its last
               step with every target holding (``searched``)
=============  =================================================================================

Only the probed values are decided. The values between two probes that hold are not proved to
hold (a condition need not be monotone in a key): that needs the key as a variable of the
for-all problems, a parameter box, which this command does not build. The document lists every
probe, so a reader sees where the claim was checked.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from .certify.checklist import run_checklist
from .certify.results import Checklist
from .design import Design
from .errors import DesignError, RnmpcError
from .settings import FAILS, HOLDS, READINGS
from .theory import dependencies, registry

__all__ = [
    "Probe",
    "End",
    "ParameterTolerance",
    "Tolerance",
    "ToleranceError",
    "tolerance",
    "probe",
    "candidates",
    "param_value",
    "STEPS",
    "BISECTIONS",
    "REL_TOL",
]

#: outward steps per side, bisections per end, and the width at which bisection stops (relative
#: to the file's value, or absolute from 0)
STEPS = 16
BISECTIONS = 8
REL_TOL = 1e-3

HOLDS_ALL, REFUTED, GAP, INVALID, SEARCHED = "holds", "refuted", "gap", "invalid", "searched"


class ToleranceError(RnmpcError):
    """A key or condition the search cannot use (exit 2)."""


@dataclass(frozen=True)
class Probe:
    """One value of the key: the targets' outcome there, the condition that decides it and why.
    ``checklist`` is the scoped check of the varied design (None where the design is invalid)."""

    value: float | int
    outcome: str  # holds | refuted | gap | invalid
    condition: str | None
    reason: str
    checklist: Checklist | None

    def to_json(self) -> dict[str, Any]:
        return {
            "value": self.value,
            "outcome": self.outcome,
            "condition": self.condition,
            "reason": self.reason,
        }


@dataclass(frozen=True)
class End:
    """One side's end: ``inside`` holds, ``outside`` (None: ``searched``) does not, for ``kind``."""

    side: str  # lower | upper
    kind: str  # refuted | gap | invalid | searched
    inside: Probe
    outside: Probe | None

    @property
    def condition(self) -> str | None:
        return None if self.outside is None else self.outside.condition

    @property
    def reason(self) -> str:
        if self.outside is None:
            return f"every target holds at each value tried, out to {self.inside.value!r}"
        return self.outside.reason


@dataclass(frozen=True)
class ParameterTolerance:
    key: str
    value: float | int
    ends: tuple[End, ...]  # (lower, upper); empty when the file's value is outside
    probes: tuple[Probe, ...]

    @property
    def decided(self) -> bool:
        """Both ends bound (refuted, invalid or searched), none a gap."""
        return len(self.ends) == 2 and all(e.kind != GAP for e in self.ends)


@dataclass(frozen=True)
class Tolerance:
    design: Design
    targets: tuple[str, ...]
    readings: tuple[str, ...]
    base: Probe
    parameters: tuple[ParameterTolerance, ...]

    @property
    def exit_code(self) -> int:
        """0: the file's value holds and every end is bound; 1: it does not, or an end is a gap."""
        ok = self.base.outcome == HOLDS_ALL and all(p.decided for p in self.parameters)
        return 0 if ok else 1


def param_value(design: Design, key: str) -> float | int:
    """The file's value of ``key`` (a number; a list, table or flag is not a tolerance key)."""
    node: Any = design.raw
    for part in key.split("."):
        if not isinstance(node, dict) or part not in node:
            raise ToleranceError(f"--param {key}: the design file has no key {key!r}")
        node = node[part]
    if isinstance(node, bool) or not isinstance(node, (int, float)):
        raise ToleranceError(
            f"--param {key}: a tolerance key is one number, the file has {type(node).__name__}"
        )
    if isinstance(node, float) and not math.isfinite(node):
        raise ToleranceError(f"--param {key}: the file's value {node!r} is not finite")
    return node


def candidates(v0: float | int, side: str, steps: int = STEPS) -> list[float | int]:
    """The outward values tried on ``side`` (see the module docstring), nearest first."""
    sign = 1 if side == "upper" else -1
    out: list[float | int] = []
    for k in range(steps):
        if isinstance(v0, int):
            v: float | int = v0 + sign * 2**k
        elif v0 == 0:
            v = sign * 0.01 * 2**k
        else:
            f = 1 + 0.01 * 2**k
            grow = (side == "upper") == (v0 > 0)  # away from 0 on this side
            v = v0 * f if grow else v0 / f
        if not out or v != out[-1]:
            out.append(v)
    return out


def _mid(a: float | int, b: float | int) -> float | int | None:
    """The bisection point of (a, b), None when nothing lies between them."""
    if isinstance(a, int) and isinstance(b, int):
        return None if abs(b - a) <= 1 else (a + b) // 2
    m = a + (b - a) / 2
    return None if m in (a, b) else m


def probe(
    design: Design,
    key: str,
    value: float | int,
    targets: Sequence[str],
    readings: Sequence[str],
    budget_s: float | None,
    seen: dict[Any, Any] | None = None,
) -> Probe:
    """The targets at ``key = value``: a scoped check of the varied design, classified (``seen``:
    decisions by statement shared across the variants, so an unchanged claim is decided once)."""
    try:
        variant = design.replace(key, value)
    except DesignError as exc:
        return Probe(value, INVALID, None, f"not a valid design: {exc}", None)
    cl = run_checklist(
        variant, readings=tuple(readings), budget_s=budget_s, fixes=False, conditions=targets, seen=seen
    )
    return _classify(value, cl, targets)


def _classify(value: float | int, cl: Checklist, targets: Sequence[str]) -> Probe:
    bad = [(c.id, r, res) for c in cl.conditions for r, res in c.readings.items() if res.verdict != HOLDS]
    if not any(cid in targets for cid, _, _ in bad):
        return Probe(value, HOLDS_ALL, None, "every target holds", cl)
    refuted = [(cid, r) for cid, r, res in bad if res.claim_verdict == FAILS]
    if refuted:  # a failing target or premise: evidence that the targets are not all proved
        cid, r = refuted[0]
        return Probe(value, REFUTED, cid, f"{cid} fails in the {r} reading", cl)
    cid, r, res = next((b for b in bad if b[0] in targets), bad[0])
    why = res.verdict if not res.rests_on else f"{res.verdict}: rests on {res.rests_on[0]['condition']}"
    return Probe(value, GAP, cid, f"{cid} is {why} in the {r} reading (not decided)", cl)


Tell = Callable[[str], None]


def _side(
    look: Callable[[float | int], Probe],
    v0: float | int,
    side: str,
    base: Probe,
    steps: int,
    bisections: int,
    width: float,
) -> tuple[End, list[Probe]]:
    seen: list[Probe] = []
    inside, outside = base, None
    for v in candidates(v0, side, steps):
        p = look(v)
        seen.append(p)
        if p.outcome != HOLDS_ALL:
            outside = p
            break
        inside = p
    if outside is None:
        return End(side, SEARCHED, inside, None), seen
    for _ in range(bisections):
        m = _mid(inside.value, outside.value)
        if m is None or abs(outside.value - inside.value) <= width:
            break
        p = look(m)
        seen.append(p)
        if p.outcome == HOLDS_ALL:
            inside = p
        else:
            outside = p
    return End(side, outside.outcome, inside, outside), seen


def tolerance(
    design: Design,
    keys: Sequence[str],
    conditions: Sequence[str] | None = None,
    readings: Sequence[str] = READINGS,
    budget_s: float | None = None,
    steps: int = STEPS,
    bisections: int = BISECTIONS,
    progress: Tell | None = None,
) -> Tolerance:
    """Each key's ends (see the module docstring) for the ``conditions`` (default: every
    condition of the design's formulation), in ``readings``."""
    from .progress import Step

    tell: Tell = progress or (lambda m: None)
    kind = design.formulation.kind
    known = registry.ids(kind)
    targets = tuple(conditions) if conditions else known
    for cid in targets:
        if cid not in known:
            raise ToleranceError(
                f"--condition {cid}: not a condition of the {kind} formulation ({', '.join(known)})"
            )
    for cid in targets:
        if not set(registry.get(cid).readings) & set(readings):
            have = ", ".join(registry.get(cid).readings)
            raise ToleranceError(f"--condition {cid} has no {'/'.join(readings)} reading (it has {have})")
    values = {k: param_value(design, k) for k in keys}  # every key checked before any work
    targets = tuple(c for c in dependencies.closure(registry.conditions(kind), targets) if c in targets)
    tell(Step("tolerance", 0, 1, "the file's value", unit="values"))
    seen: dict[Any, Any] = {}
    base = probe(design, keys[0], values[keys[0]], targets, readings, budget_s, seen)
    out = []
    if base.outcome == HOLDS_ALL:
        for i, key in enumerate(keys):
            v0 = values[key]
            memo: dict[float | int, Probe] = {v0: base}
            width = REL_TOL * (abs(v0) if v0 else 1.0)
            n = [0]

            def look(v: float | int, key: str = key, memo: dict = memo, n: list = n, i: int = i) -> Probe:
                if v not in memo:
                    n[0] += 1
                    tell(Step("tolerance", i, len(keys), f"{key} = {v!r} (value {n[0]})", unit="keys"))
                    memo[v] = probe(design, key, v, targets, readings, budget_s, seen)
                return memo[v]

            lo, seen_lo = _side(look, v0, "lower", base, steps, bisections, width)
            hi, seen_hi = _side(look, v0, "upper", base, steps, bisections, width)
            probes = sorted([*seen_lo, *seen_hi], key=lambda p: p.value)
            out.append(ParameterTolerance(key, v0, (lo, hi), tuple(probes)))
    else:
        out = [ParameterTolerance(k, values[k], (), ()) for k in keys]
    tell(Step("tolerance", len(keys), len(keys), "done", unit="keys"))
    return Tolerance(design, targets, tuple(readings), base, tuple(out))
