"""``rnmpc-verify repair``: from a design, the nearest path-following design whose conditions hold.

Same vehicle, sonar, weights and limits, and every waypoint of the mission; the changes, each
with its reason, are: the formulation (``[formulation] kind = "path_following"``), a cross-track
corridor e_bar and, where needed, a lower cruise speed u_r, chosen from :data:`CORRIDORS` x cruise
speeds in that order (smallest corridor first: the tightest cross-track bound), screened by the
synthesis and the sampled leg switch; the synthesized terminal ingredients are written into the
file, so the check certifies exactly those numbers; and, where a leg's reach meets the charted
solid (``pathfollow.terrain_clearance``), waypoints inserted to lift it over (:func:`_lifted`,
ramps of :data:`RAMPS_DEG` in that order); and, where the surge bound lets the heave hold the
vehicle (``pathfollow.progress``: no positive along-track floor, e.g. u_min = 0), a surge floor
u_min that gives :data:`PROGRESS_SPEED` of certified along-track speed on every leg
(:func:`_surge_floor`). The chosen design is then checked in full; nothing is
reported as repaired unless every condition holds. Otherwise the blocking condition is named.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..design import Design, design_from_dict
from ..errors import RnmpcError, SolverError
from ..progress import Step

__all__ = [
    "RepairResult",
    "repair",
    "write_repair",
    "to_toml",
    "CORRIDORS",
    "SPEED_FACTORS",
    "RAMPS_DEG",
    "PROGRESS_SPEED",
]

#: corridors tried [m], and cruise speeds as fractions of u_bar, in order (the held-input term of
#: the sampled plant, u_bar q_bar dt^2 / 2, widens the tightening: 40 m is there for it).
CORRIDORS = (25.0, 30.0, 35.0, 40.0)
SPEED_FACTORS = (1.0, 0.9, 0.8)
#: ramp angles to the leg [deg] tried, in order, where a leg must be lifted over the charted solid
#: (terrain.lift_legs); the shortest new leg [m] (a leg must be longer than its entry reach
#: |s_sw| + (u_bar + w_bar) dt + e_bar plus its own |s_sw|, terrain.unbounded: the corridor the
#: sampled plant's term asks for, 35 m on the preset, needs 200 m where 150 m did at 30 m); the
#: clearance the plan keeps beyond rho [m].
RAMPS_DEG = (15.0, 20.0, 10.0)
MIN_LEG = 200.0
LIFT_PAD = 2.0
#: the certified along-track speed [m/s] a raised surge floor gives on every leg (pathfollow.progress),
#: and the step [m/s] the floor is rounded up to
PROGRESS_SPEED = 0.5
SURGE_STEP = 0.5


@dataclass(frozen=True)
class RepairResult:
    design: Design | None
    changes: tuple[dict[str, Any], ...]
    checklist: Any | None  # certify.checklist.Checklist of the repaired design
    blocking: str | None = None
    tried: tuple[dict[str, Any], ...] = field(default_factory=tuple)

    @property
    def ok(self) -> bool:
        return self.checklist is not None and self.checklist.exit_code == 0


def _screen(d: Design) -> tuple[Any, str | None]:
    """(ingredients, None) when the synthesis and the sampled leg switch pass, else a reason."""
    from .conditions import tightening
    from .legswitch import plan_switch
    from .synthesis import synthesize

    try:
        ti = synthesize(d)
    except SolverError as exc:
        return None, f"pathfollow.terminal_ingredients: {exc}"
    radii = tightening(d, "structural")
    e_bar = d.formulation.corridor
    assert e_bar is not None  # every candidate sets formulation.corridor
    th = d.mission.reference_pitches()
    for j in range(len(th) - 1):
        if th[j + 1] != th[j] and plan_switch(d, ti, j, e_bar, radii) is None:
            return None, (
                f"pathfollow.leg_switch: legs {j}->{j + 1}: no switching point where the "
                f"saturated law's plan meets every sampled state"
            )
    return ti, None


def _num(v: float) -> float:
    return float(f"{v:.12g}")  # the decimals the certificates use (certificates.rational)


def _changes(
    fixed: Design, corr: float, u_r: float, u_bar: float, tried: list[dict[str, Any]]
) -> list[dict[str, Any]]:
    """Each change of the chosen candidate with its reason (what blocked the smaller steps)."""
    narrower = sorted({(t["corridor"], str(t["blocked_by"])) for t in tried if t["corridor"] < corr})
    faster = [
        (t["cruise_speed"], t["blocked_by"])
        for t in tried
        if t["corridor"] == corr and t["cruise_speed"] > u_r
    ]
    fm = fixed.raw["formulation"]
    why_c = (
        "; narrower corridors tried: " + "; ".join(f"{c} m ({b})" for c, b in narrower) if narrower else ""
    )
    why_u = (
        "; faster speeds at this corridor: " + "; ".join(f"{u:.4g} m/s ({b})" for u, b in faster)
        if faster
        else ""
    )
    return [
        {
            "key": "formulation.corridor",
            "from": None,
            "to": corr,
            "reason": "the OCP's cross-track constraint |e| <= e_bar: the terminal set must fit inside it "
            "less the tightening (N-1) gamma (gamma = w_bar dt + u_bar q_bar dt^2/2: heave plus the "
            "sampled plant's held-input term), and every leg switch's plan inside it less r_k; the "
            "smallest tried that lets every condition hold" + why_c,
        },
        {
            "key": "formulation.cruise_speed",
            "from": None,
            "to": u_r,
            "reason": (
                "u_bar: the terminal surge needs no slowing"
                if u_r == u_bar
                else "terminal surge u_r below u_bar = " + f"{u_bar:.4g} m/s"
            )
            + why_u,
        },
        *(
            {
                "key": f"formulation.{k}",
                "from": None,
                "to": fm[k],
                "reason": "synthesized by the SDP over the sector inclusion (robust invariance under "
                "|w| <= w_bar, |K xi| <= q_bar, pitch on every leg, nominal decrease); written "
                "into the file so that check certifies exactly these decimals",
            }
            for k in ("gain", "terminal_set", "terminal_cost")
        ),
    ]


def _with_ingredients(cand: Design, ti: Any) -> Design:
    return design_from_dict(
        cand.replace("formulation.gain", [_num(g) for g in ti.gain])
        .replace("formulation.terminal_set", [[_num(v) for v in r] for r in ti.terminal_set])
        .replace("formulation.terminal_cost", [[_num(v) for v in r] for r in ti.terminal_cost])
        .raw,
        source="repaired.toml",  # the file repair writes (a provenance recheck accepts)
    )


def _terrain(d: Design) -> Any:
    from .terrain import evaluate

    return evaluate(d, "structural")


def _lifted(fixed: Design, tell: Callable[[str], None]) -> tuple[Design | None, dict[str, Any] | None, str]:
    """``fixed`` itself when every leg's reach is clear of the chart; else the legs lifted over
    what blocks them (ramps of :data:`RAMPS_DEG`), re-synthesized and clear, with the change;
    else (None, None, why)."""
    from .terrain import lift_legs

    res = _terrain(fixed)
    if res.verdict == "holds":
        return fixed, None, ""
    v = res.values
    if "legs" not in v:
        return None, None, f"pathfollow.terrain_clearance: {v.get('blocking')}"
    bad = [leg for leg in v["legs"] if leg["status"] != "clear"]
    lim, dt, n = fixed.limits, fixed.mpc.dt, fixed.mpc.horizon
    w = (lim.surge_max + lim.heave_max) * dt
    reaches = (w + n * lim.surge_max * dt, w + v["corridor"] + 100.0)  # |s_sw| <= 100 m assumed; checked
    why = "no lift tried"
    for ramp in RAMPS_DEG:
        tell(f"repair: lifting legs {[b['leg'] for b in bad]} over the chart, ramps of {ramp:g} deg")
        wps = lift_legs(fixed, v["rho"], ramp, MIN_LEG, reaches, pad=LIFT_PAD)
        if wps is None:
            why = f"ramps of {ramp:g} deg would start before a leg does or end after it"
            continue
        cand = fixed.replace("mission.waypoints", [[round(x, 3), round(z, 3)] for x, z in wps])
        ti, why_s = _screen(cand)
        if ti is None:
            why = f"ramps of {ramp:g} deg: {why_s}"
            continue
        out = _with_ingredients(cand, ti)
        res2 = _terrain(out)
        if res2.verdict != "holds":
            why = f"ramps of {ramp:g} deg: pathfollow.terrain_clearance {res2.verdict} (margin {res2.margin})"
            continue
        blocked = "; ".join(
            f"leg {b['leg']} {tuple(b['from'])}->{tuple(b['to'])}: margin {b['margin']:.2f} m, nearest solid "
            f"({b['nearest_solid'][0]:.1f}, {b['nearest_solid'][1]:.1f})"
            for b in bad
            if b["nearest_solid"] is not None
        )
        th = out.mission.reference_pitches()
        steep = max(abs(math.degrees(b - a)) for a, b in zip(th, th[1:], strict=False))
        change = {
            "key": "mission.waypoints",
            "from": [list(p) for p in fixed.raw["mission"]["waypoints"]],
            "to": out.raw["mission"]["waypoints"],
            "reason": f"a certified cross-track bound keeps d_min only where every position the legs let "
            f"the vehicle take is rho = {v['rho']:.2f} m from the charted solid of [world] "
            f"(pathfollow.terrain_clearance); blocked: {blocked}. Each blocked part is lifted over it "
            f"(terrain.lift_legs: ramps of at most {ramp:g} deg to the leg, a stretch parallel to it, "
            f"a ramp back; the largest pitch change is now {steep:.2f} deg); every original "
            f"waypoint is kept; terrain margin now {res2.margin:.2f} m",
        }
        return out, change, ""
    return None, None, f"pathfollow.terrain_clearance: legs {[b['leg'] for b in bad]} blocked; {why}"


def _surge_floor(d: Design) -> tuple[Design, dict[str, Any] | None]:
    """``d`` itself where pathfollow.progress holds; else d with limits.surge_min raised to the
    least multiple of :data:`SURGE_STEP` whose along-track floor is :data:`PROGRESS_SPEED` on every
    leg (u_min cos psi_bar - w_bar sin psi_bar, psi_bar = theta_bar + |theta_l|), and the change."""
    from .progress import evaluate, surge_floor

    res = evaluate(d, "structural")
    if res.verdict == "holds":
        return d, None
    need = surge_floor(d, PROGRESS_SPEED)
    u_min = math.ceil(need / SURGE_STEP) * SURGE_STEP
    u_r = d.formulation.cruise_speed
    if u_r is None or not (u_min <= u_r):
        return d, None  # no floor fits below the cruise surge: the full check names progress
    out = design_from_dict(d.replace("limits.surge_min", u_min).raw, source="repaired.toml")
    worst = max(abs(math.degrees(t)) for t in d.mission.reference_pitches())
    change = {
        "key": "limits.surge_min",
        "from": d.limits.surge_min,
        "to": u_min,
        "reason": f"pathfollow.progress: {res.values.get('blocking', 'no positive along-track floor')}. "
        f"The floor u_min = {u_min:g} m/s (rounded up to {SURGE_STEP:g} m/s from {need:.4g}) gives "
        f"s_dot >= u_min cos(theta_bar + |theta_l|) - w_bar sin(theta_bar + |theta_l|) >= "
        f"{PROGRESS_SPEED:g} m/s on every leg (steepest leg {worst:.2f} deg), hence certified arrival "
        "times; the cruise surge and the terminal ingredients do not depend on it",
    }
    return out, change


def repair(
    design: Design, progress: Callable[[str], None] | None = None, budget_s: float | None = None
) -> RepairResult:
    from ..certify.checklist import run_checklist

    tell = progress or (lambda m: None)
    base = design
    changes: list[dict[str, Any]] = []
    if not design.formulation.path_following:
        base = base.replace("formulation.kind", "path_following")
        changes.append(
            {
                "key": "formulation.kind",
                "from": "paper",
                "to": "path_following",
                "reason": "no paper-form design can: (17) fails on every Phi and, under "
                "held heave with theta_bar < theta*, no compact set around a "
                "waypoint is kept (proofs/test_proof_impossibility.py); "
                "following the leg needs no point to be held",
            }
        )
    tried = []
    u_bar = design.limits.surge_max
    plan = [(c, f) for c in CORRIDORS for f in SPEED_FACTORS if u_bar * f >= design.limits.surge_min]
    # (a surge floor raised for progress is at most the cruise surge: _surge_floor)
    for i, (corr, f) in enumerate(plan):
        u_r = u_bar * f
        cand = base.replace("formulation.corridor", corr).replace("formulation.cruise_speed", u_r)
        tell(
            Step(
                "repair",
                i,
                len(plan),
                f"repair: corridor {corr} m, cruise speed {u_r:.4g} m/s",
                unit="candidates",
            )
        )
        ti, why = _screen(cand)
        tried.append({"corridor": corr, "cruise_speed": u_r, "blocked_by": why})
        if ti is None:
            continue
        lifted, lift, why = _lifted(_with_ingredients(cand, ti), tell)
        if lifted is None:
            tried[-1]["blocked_by"] = why
            continue
        fixed, floor = _surge_floor(lifted)
        tell("repair: full check of the candidate")
        cl = run_checklist(fixed, budget_s=budget_s, fixes=False, progress=tell)
        ch = changes + _changes(fixed, corr, u_r, u_bar, tried) + ([lift] if lift else [])
        ch += [floor] if floor else []
        if cl.exit_code == 0:
            return RepairResult(fixed, tuple(ch), cl, None, tuple(tried))
        bad = [c for c in cl.conditions if any(r.verdict != "holds" for r in c.readings.values())]
        tried[-1]["blocked_by"] = ", ".join(c.spec.id for c in bad) + " (full check)"
    last = next((t["blocked_by"] for t in reversed(tried) if t["blocked_by"]), "no candidate tried")
    return RepairResult(None, tuple(changes), None, f"no repair found; blocking: {last}", tuple(tried))


def to_toml(raw: dict[str, Any]) -> str:
    """A design's file-unit dictionary as TOML (the types a design holds: str, numbers, lists)."""

    def val(v: Any) -> str:
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, (int, float)):
            if isinstance(v, float) and not math.isfinite(v):
                raise RnmpcError(f"cannot write a non-finite number {v!r}")
            return repr(v)
        if isinstance(v, str):
            return json.dumps(v)
        if isinstance(v, list):
            return "[" + ", ".join(val(x) for x in v) + "]"
        raise RnmpcError(f"cannot write {type(v).__name__} to TOML")

    def table(name: str, d: dict[str, Any]) -> list[str]:
        # a table's values, then its subtables ([world.unknown] under [world])
        out = [f"\n[{name}]"] if name else []
        out += [f"{k} = {val(v)}" for k, v in d.items() if not isinstance(v, dict)]
        for k, sub in d.items():
            if isinstance(sub, dict):
                out += table(f"{name}.{k}" if name else k, sub)
        return out

    return "\n".join(table("", raw)) + "\n"


def write_repair(res: RepairResult, out_dir: str | Path) -> list[Path]:
    """Write repaired.toml, check.json (the checklist document, its evidence inline) and
    changes.json into ``out_dir``; every file is written whole (temp file, then rename)."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    files: dict[str, str] = {
        "changes.json": json.dumps(
            {
                "repaired": res.ok,
                "blocking": res.blocking,
                "changes": list(res.changes),
                "tried": list(res.tried),
            },
            indent=2,
            default=str,
        )
        + "\n"
    }
    if res.design is not None and res.checklist is not None:
        files["repaired.toml"] = to_toml(res.design.raw)
        files["check.json"] = json.dumps(res.checklist.to_json(), indent=2, allow_nan=False) + "\n"
    written = []
    for name, text in files.items():
        tmp = out / f".{name}.tmp"
        tmp.write_text(text, encoding="utf-8")
        os.replace(tmp, out / name)
        written.append(out / name)
    return written


def run_cli(
    file: str | None,
    out_dir: str,
    budget_s: float | None,
    out: Any,
    progress: Callable[[str], None] | None = None,
) -> int:
    """The ``repair`` command: 0 when the repaired design's check holds everywhere, 1 when no
    repair was found (changes.json names the blocking condition); bad input raises (exit 2)."""
    from ..design import load_design

    design = load_design(file)
    if budget_s is not None and not (budget_s > 0):
        raise RnmpcError(f"--budget must be > 0 seconds; got {budget_s}")
    res = repair(design, progress=progress, budget_s=budget_s)
    written = write_repair(res, out_dir)
    for c in res.changes:
        out.write(f"change {c['key']}: {c['from']!r} -> {c['to']!r}  ({c['reason']})\n")
    if res.ok:
        out.write(
            f"repaired: every condition of {out_dir}/repaired.toml holds "
            f"(rnmpc-verify check {out_dir}/repaired.toml)\n"
        )
    else:
        out.write(f"not repaired: {res.blocking}\n")
    out.write("wrote " + ", ".join(str(p) for p in written) + "\n")
    return 0 if res.ok else 1
