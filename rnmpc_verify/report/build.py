"""Verification report: results -> a JSON document -> a document model the renderers lay out.

Three steps, each a plain function (computation never renders, renderers never compute):

* :func:`gather` runs the checklist (``certify.checklist.run_checklist``) and, unless told not
  to, the closed-loop comparison (``sim.compare``, RNMPC vs DVA) for one or more disturbance
  seeds; it returns :class:`Results` (the live objects, trajectories included, for the plots).
* :func:`report_json` turns :class:`Results` into the report's JSON document: the checklist JSON
  unchanged under ``"checklist"`` (what ``rnmpc-verify recheck`` re-verifies), the comparison
  metrics and claims under ``"comparison"``, and metadata (design, version, date, timings) under
  ``"report"``.
* :func:`build_document` turns that JSON document (freshly made, or read back from
  ``report.json``) into :class:`Report`, a tree of frozen dataclasses whose leaves are display
  strings: the verdict summary, one :class:`ConditionEntry` per condition with both readings side
  by side (verdict, margin, the numbers compared, the LaTeX derivation, counterexamples with the
  point and both sides of the violated inequality, the "what would make it hold" fixes), the
  terminal-set choice, the comparison table and its claims, and the figure paths.

Report symbols (those of ``checklist``): a *margin* > 0 means the condition holds with that much
room; *lhs* / *rhs* are the two sides of the inequality the condition compared, lhs <= rhs
required; *epsilon*, *epsilon_f* are the terminal levels of Eq. (23).

The files are written by :mod:`rnmpc_verify.report.writer`; the reference report for the paper's
parameters is regenerated with ``rnmpc-verify report -o reports/tase2024``.
"""

from __future__ import annotations

import datetime as _dt
import math
import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Callable, Mapping, Sequence

if TYPE_CHECKING:
    from ..design import Design
    from ..sim.closed_loop import Comparison
    from ..sim.world import World

__all__ = [
    "Results", "gather", "report_json", "build_document", "Report", "Summary", "SummaryRow",
    "ConditionEntry", "ReadingEntry", "Counterexample", "ProblemLine", "Fix", "TerminalEntry",
    "ComparisonSection", "ClaimEntry", "SeedRow", "Figure", "REPORT_FORMAT",
]

REPORT_FORMAT = "rnmpc-verify-report/1"
MAX_COUNTEREXAMPLES = 4   # per reading; the rest are counted, and all of them are in evidence.json
MAX_LIST = 6              # items of a list value shown before "..."

Stage = Callable[[str, "float | None"], None]   # (stage, None) on start, (stage, seconds) on end


# --------------------------------------------------------------------------- gathering

@dataclass(frozen=True, eq=False)
class Results:
    """What the report reports: the checklist document and the comparisons (one per seed)."""

    design: Design
    checklist: dict[str, Any]
    comparisons: tuple[Comparison, ...]
    seeds: tuple[int, ...]
    world: World | None          # the world the comparison ran on
    timings_s: dict[str, float]
    options: dict[str, Any]
    recheck: dict[str, Any] = field(default_factory=dict)   # verified / failed / skipped counts


def _noop(stage: str, seconds: float | None) -> None:
    return None


def gather(design: Design, *, sim: bool = True, budget_s: float | None = None, seeds: int = 1,
           on_stage: Stage = _noop, progress: Callable[[str], None] | None = None) -> Results:
    """Run the checklist and (``sim``) the comparison for seeds ``[disturbance].seed + 0..seeds-1``.

    ``on_stage(stage, None)`` / ``on_stage(stage, seconds)`` mark each stage's start and end;
    ``progress(message)`` is the checklist's finer progress (each for-all problem, each fix).
    """
    from ..certify.checklist import run_checklist
    from ..errors import RnmpcError

    if budget_s is not None and not (budget_s > 0):
        raise RnmpcError(f"--budget must be > 0 seconds; got {budget_s}")
    if not (seeds >= 1):
        raise RnmpcError(f"--seeds must be >= 1; got {seeds}")
    timings: dict[str, float] = {}
    t_all = time.perf_counter()
    on_stage("checklist", None)
    t0 = time.perf_counter()
    checklist = run_checklist(design, budget_s=budget_s, progress=progress).to_json()
    timings["checklist"] = time.perf_counter() - t0
    on_stage("checklist", timings["checklist"])
    # re-check every certificate and counterexample exactly, as `rnmpc-verify recheck` would
    from ..certify.evidence import recheck_tree

    on_stage("recheck", None)
    t0 = time.perf_counter()
    rc = recheck_tree(checklist)
    timings["recheck"] = time.perf_counter() - t0
    on_stage("recheck", timings["recheck"])
    recheck = {"verified": sum(r.status == "verified" for r in rc), "failed": sum(not r.ok for r in rc),
               "skipped": sum(r.ok and r.status != "verified" for r in rc),
               "failures": [f"{r.problem or r.kind} at {r.where}: {r.message}" for r in rc if not r.ok]}
    comparisons: list[Comparison] = []
    seed_list: tuple[int, ...] = ()
    world = None
    if sim:
        from ..sim.closed_loop import compare
        from ..sim.disturbance import make_disturbance
        from ..sim.world import make_world

        world = make_world(design)
        seed_list = tuple(design.disturbance.seed + i for i in range(seeds))
        on_stage("comparison", None)
        t0 = time.perf_counter()
        for s in seed_list:
            d = design if s == design.disturbance.seed else design.replace("disturbance.seed", s)
            comparisons.append(compare(d, world=world, disturbance=make_disturbance(d)))
        timings["comparison"] = time.perf_counter() - t0
        on_stage("comparison", timings["comparison"])
    timings["total"] = time.perf_counter() - t_all
    return Results(design, checklist, tuple(comparisons), seed_list, world, timings,
                   {"sim": sim, "budget_s": budget_s, "seeds": seeds if sim else 0}, recheck)


def _finite(obj: Any) -> Any:
    """JSON-ready without NaN/inf (strict JSON): non-finite floats become strings, as checklist does."""
    if isinstance(obj, dict):
        return {str(k): _finite(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_finite(v) for v in obj]
    if isinstance(obj, float) and not math.isfinite(obj):
        return str(obj)
    if hasattr(obj, "item") and not isinstance(obj, (str, bytes)):   # numpy scalar
        return _finite(obj.item())
    return obj


def report_json(results: Results, *, figures: Sequence[Mapping[str, str]] = (),
                generated: str | None = None) -> dict[str, Any]:
    """The report's JSON document (strict JSON: no NaN/inf)."""
    from .. import __version__

    d = results.design
    comparison = None
    if results.comparisons:
        comparison = {"world": results.world.name if results.world is not None else None, "seeds": list(results.seeds),
                      "runs": [c.to_dict() for c in results.comparisons]}
    meta = {
        "format": REPORT_FORMAT,
        "tool": "rnmpc-verify",
        "version": __version__,
        "generated": generated or _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
        "design": d.name,
        "source": d.to_dict().get("source"),
        "options": dict(results.options),
        "timings_s": dict(results.timings_s),
        "recheck": dict(results.recheck),
        "figures": [dict(f) for f in figures],
    }
    return _finite({"report": meta, "checklist": results.checklist, "comparison": comparison})


# --------------------------------------------------------------------------- document model

@dataclass(frozen=True)
class Figure:
    path: str       # relative to the report directory
    caption: str


@dataclass(frozen=True)
class Fix:
    """One "what would make it hold" answer: a parameter and the value where the margin reaches 0."""

    parameter: str
    current: str
    value: str        # "-" when no value of the parameter can
    change: str       # relative change, e.g. "-97.4%"
    note: str         # why none can, or how the value was found


@dataclass(frozen=True)
class Counterexample:
    """A point where the claimed inequality is violated, with both sides' values."""

    problem: str
    point: tuple[tuple[str, str], ...]
    inequality: str
    lhs: str
    rhs: str
    constraints: tuple[str, ...]     # the constraints of the set at the point (value <= 0: inside)
    found_by: str


@dataclass(frozen=True)
class ProblemLine:
    """One for-all problem a condition was decided by."""

    name: str
    status: str        # certified | refuted | inconclusive
    method: str
    max_found: str
    sup_bound: str
    elapsed: str


@dataclass(frozen=True)
class ReadingEntry:
    reading: str
    verdict: str
    margin: str
    evidence_kind: str
    inequality: str
    lhs: str
    rhs: str
    argument: str
    derivation: tuple[tuple[str, str], ...]     # (name, LaTeX)
    counterexamples: tuple[Counterexample, ...]
    more_counterexamples: int                   # not shown here (all are in evidence.json)
    problems: tuple[ProblemLine, ...]
    fixes: tuple[Fix, ...]                               # a value where the margin reaches 0
    no_fix: tuple[tuple[str, tuple[str, ...]], ...]      # (why none can, the parameters)


@dataclass(frozen=True)
class ConditionEntry:
    id: str
    anchor: str
    title: str
    equation: str
    statement: str
    depends_on: tuple[str, ...]
    readings: tuple[ReadingEntry, ...]
    values: tuple[tuple[str, tuple[str, ...]], ...]   # (name, one value per reading), side by side
    readings_differ: bool


@dataclass(frozen=True)
class SummaryRow:
    id: str
    anchor: str
    title: str
    equation: str
    verdicts: tuple[str, ...]     # one per reading
    margins: tuple[str, ...]


@dataclass(frozen=True)
class Summary:
    readings: tuple[str, ...]
    counts: tuple[tuple[str, int, int, int], ...]    # (reading, holds, fails, inconclusive)
    rows: tuple[SummaryRow, ...]
    headline: str
    all_hold: bool


@dataclass(frozen=True)
class TerminalEntry:
    """The terminal level chosen for one reading (Eq. 23) and the bounds that constrain it."""

    reading: str
    epsilon: str
    epsilon_f: str
    admissible: bool
    reason: str
    bounds: tuple[tuple[str, str, str], ...]    # (side, value, source)


@dataclass(frozen=True)
class ClaimEntry:
    claim: str
    verdict: str
    margin: str
    values: tuple[tuple[str, str], ...]


@dataclass(frozen=True)
class SeedRow:
    seed: int
    cells: tuple[tuple[str, str, str], ...]     # per controller: (end, min clearance, mean closest)
    claims: tuple[str, ...]                     # verdict per claim


@dataclass(frozen=True)
class ComparisonSection:
    world: str
    disturbance: str
    controllers: tuple[str, ...]
    rows: tuple[tuple[str, tuple[str, ...]], ...]   # (metric, one cell per controller)
    claims: tuple[ClaimEntry, ...]
    seed_rows: tuple[SeedRow, ...]                   # only with more than one seed
    claims_held: tuple[tuple[str, int, int], ...]    # (claim, runs where it holds, runs)
    wall_time: tuple[tuple[str, str], ...]


@dataclass(frozen=True)
class Report:
    title: str
    design: str
    source: str
    version: str
    generated: str
    timings: tuple[tuple[str, str], ...]
    options: tuple[tuple[str, str], ...]
    summary: Summary
    conditions: tuple[ConditionEntry, ...]
    terminal: tuple[TerminalEntry, ...]
    comparison: ComparisonSection | None
    figures: tuple[Figure, ...]
    design_table: tuple[tuple[str, str, str], ...]   # (section, key, value)
    evidence_file: str = "evidence.json"
    notes: tuple[str, ...] = field(default=())
    recheck: str = ""                 # the exact re-check of the evidence, in one line
    recheck_failures: tuple[str, ...] = ()


# --------------------------------------------------------------------------- formatting

def fmt(v: Any, digits: int = 4) -> str:
    """A value as a short display string (lists and dicts compactly, long lists cut)."""
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if v == 0:
            return "0"
        if not math.isfinite(v):
            return str(v)
        return f"{v:.{digits}g}"
    if isinstance(v, str):
        return v
    if isinstance(v, (list, tuple)):
        items = [fmt(x, digits) for x in v[:MAX_LIST]]
        more = f", ... ({len(v)} in all)" if len(v) > MAX_LIST else ""
        return "[" + ", ".join(items) + more + "]"
    if isinstance(v, dict):
        if {"side", "value", "source"} <= set(v):
            return f"{v['side']} {fmt(v['value'], digits)} ({v['source']})"
        return "; ".join(f"{k}={fmt(x, digits)}" for k, x in v.items())
    return str(v)


def _margin(v: Any) -> str:
    if isinstance(v, (int, float)) and not isinstance(v, bool):
        return "0" if v == 0 else f"{v:+.4g}"
    return fmt(v)


def _anchor(cid: str) -> str:
    return "c-" + "".join(ch if ch.isalnum() else "-" for ch in cid)


# --------------------------------------------------------------------------- building

def _counterexamples(evidence: Mapping[str, Any]) -> list[Counterexample]:
    """Every counterexample in a reading's evidence, direct or inside its problems."""
    found: list[Counterexample] = []

    def visit(ev: Any, name: str) -> None:
        if not isinstance(ev, dict):
            return
        if ev.get("kind") == "counterexample" and "point" in ev:
            pt = ev.get("point_float") or ev.get("point") or {}
            lhs = ev.get("lhs_float", ev.get("lhs"))
            cons = tuple(f"{c.get('constraint', '?')}  (value {fmt(_as_float(c.get('value')))})"
                         for c in ev.get("constraints_at_point", []))
            found.append(Counterexample(
                problem=name or (ev.get("problem") or {}).get("name", ""),
                point=tuple((str(k), fmt(v, 6)) for k, v in pt.items()),
                inequality=str(ev.get("inequality", "")),
                lhs=fmt(_as_float(lhs), 6), rhs=fmt(_as_float(ev.get("rhs")), 6),
                constraints=cons, found_by=str(ev.get("found_by", ev.get("method", "")))))
            return
        for p in ev.get("problems", []) or []:
            visit(p.get("evidence"), p.get("name", name))

    visit(evidence, "")
    return found


def _as_float(v: Any) -> Any:
    """An exact rational string ("3/50") as a float for display; anything else unchanged."""
    if isinstance(v, str):
        try:
            from fractions import Fraction

            return float(Fraction(v))
        except (ValueError, ZeroDivisionError):
            return v
    return v


def _problems(evidence: Mapping[str, Any]) -> list[ProblemLine]:
    probs = evidence.get("problems") or (evidence.get("engines") or {}).get("problems") or []
    return [ProblemLine(name=str(p.get("name", "")), status=str(p.get("status", "")),
                        method=str(p.get("method", "")), max_found=fmt(p.get("max_found")),
                        sup_bound=fmt(p.get("sup_bound")),
                        elapsed=f"{p['elapsed_s']:.2f} s" if isinstance(p.get("elapsed_s"), (int, float))
                        else "-")
            for p in probs if isinstance(p, dict)]


def _fixes(fixes: Sequence[Mapping[str, Any]]) -> list[Fix]:
    out = []
    for f in fixes:
        rel, cur, val = f.get("relative_change"), f.get("from"), f.get("value")
        change = "-"
        if isinstance(cur, (int, float)) and isinstance(val, (int, float)) and cur != 0 and val != 0 \
                and not 0.01 <= val / cur <= 100:
            change = f"x {val / cur:.3g}"      # a percentage would round to -100%
        elif isinstance(rel, (int, float)):
            change = f"{rel * 100:+.4g}%"
        out.append(Fix(parameter=str(f.get("parameter") or "-"), current=fmt(cur, 6),
                       value=fmt(val, 6), change=change,
                       note=str(f.get("reason") or f.get("method") or "")))
    return out


def _reading(name: str, res: Mapping[str, Any]) -> ReadingEntry:
    ev = res.get("evidence") or {}
    cex = _counterexamples(ev)
    fixes = _fixes(res.get("fix") or [])
    none_can: dict[str, list[str]] = {}
    for f in fixes:
        if f.value == "-":
            why = f.note.removeprefix("no value of this parameter can: ")
            none_can.setdefault(why, []).append(f.parameter)
    lhs, rhs = ev.get("lhs"), ev.get("rhs")
    if isinstance(lhs, dict) and isinstance(rhs, dict):   # several inequalities: name each side
        lhs_s = "; ".join(f"{k}: {fmt(v)}" for k, v in lhs.items())
        rhs_s = "; ".join(f"{k}: {fmt(v)}" for k, v in rhs.items())
    else:
        lhs_s, rhs_s = fmt(lhs, 6), fmt(rhs, 6)
    return ReadingEntry(
        reading=name, verdict=str(res.get("verdict", "")), margin=_margin(res.get("margin")),
        evidence_kind=str(ev.get("kind", "-")), inequality=str(ev.get("inequality", "")),
        lhs=lhs_s if lhs is not None else "", rhs=rhs_s if rhs is not None else "",
        argument=str(ev.get("argument", "")),
        derivation=tuple((str(k), str(v)) for k, v in (res.get("derivation") or {}).items()),
        counterexamples=tuple(cex[:MAX_COUNTEREXAMPLES]),
        more_counterexamples=max(0, len(cex) - MAX_COUNTEREXAMPLES),
        problems=tuple(_problems(ev)), fixes=tuple(f for f in fixes if f.value != "-"),
        no_fix=tuple((why, tuple(ps)) for why, ps in none_can.items()))


def _condition(c: Mapping[str, Any], readings: Sequence[str]) -> ConditionEntry:
    rs = c.get("readings", {})
    entries = tuple(_reading(r, rs[r]) for r in readings if r in rs)
    keys: list[str] = []
    for r in readings:
        for k in (rs.get(r, {}).get("values") or {}):
            if k not in keys:
                keys.append(k)
    values = tuple((k, tuple(fmt((rs.get(r, {}).get("values") or {}).get(k)) for r in readings))
                   for k in keys)
    verdicts = {e.verdict for e in entries}
    return ConditionEntry(id=str(c["id"]), anchor=_anchor(str(c["id"])), title=str(c.get("title", "")),
                          equation=str(c.get("equation", "")), statement=str(c.get("statement", "")),
                          depends_on=tuple(c.get("depends_on", [])), readings=entries,
                          values=values, readings_differ=len(verdicts) > 1)


def _summary(conds: Sequence[ConditionEntry], readings: Sequence[str]) -> Summary:
    from ..settings import FAILS, HOLDS, INCONCLUSIVE

    counts = []
    for i, r in enumerate(readings):
        vs = [c.readings[i].verdict for c in conds if i < len(c.readings)]
        counts.append((r, vs.count(HOLDS), vs.count(FAILS), vs.count(INCONCLUSIVE)))
    rows = tuple(SummaryRow(c.id, c.anchor, c.title, c.equation,
                            tuple(e.verdict for e in c.readings), tuple(e.margin for e in c.readings))
                 for c in conds)
    n = len(conds)
    parts = [f"{h} of {n} hold in the {r} reading ({f} fail, {u} inconclusive)" for r, h, f, u in counts]
    all_hold = all(h == n for _, h, _, _ in counts)
    head = ("Every condition holds in every reading: " if all_hold
            else "The paper's guarantees are not established for this design: ") + "; ".join(parts) + "."
    return Summary(tuple(readings), tuple(counts), rows, head, all_hold)


def _terminal(tp: Mapping[str, Any], readings: Sequence[str]) -> tuple[TerminalEntry, ...]:
    out = []
    for r in readings:
        t = tp.get(r)
        if not isinstance(t, dict):
            continue
        out.append(TerminalEntry(
            reading=r, epsilon=fmt(t.get("epsilon"), 6), epsilon_f=fmt(t.get("epsilon_f"), 6),
            admissible=bool(t.get("admissible")), reason=str(t.get("reason", "")),
            bounds=tuple((str(b.get("side")), fmt(b.get("value"), 6), str(b.get("source")))
                         for b in t.get("bounds", []))))
    return tuple(out)


_DEG = 180.0 / math.pi


def _metric_rows(ms: Sequence[Mapping[str, Any]]) -> tuple[tuple[str, tuple[str, ...]], ...]:
    """The rows of ``rnmpc-verify compare``'s table, one cell per controller."""
    def col(key: str, f: Callable[[Any], str]) -> tuple[str, ...]:
        return tuple(f(m.get(key)) for m in ms)

    def num(d: int) -> Callable[[Any], str]:
        return lambda v: "-" if not isinstance(v, (int, float)) else f"{v:.{d}f}"

    def ms_(v: Any) -> str:
        return "-" if not isinstance(v, (int, float)) else f"{v * 1e3:.3f}"

    rows: list[tuple[str, tuple[str, ...]]] = [
        ("end", col("end_reason", str)),
        ("completion time [s]", col("completion_time", num(1))),
    ]
    n_wp = max(len(m.get("closest_approach") or []) for m in ms)
    for i in range(n_wp):
        rows.append((f"closest approach wp{i + 1} [m]",
                     tuple(num(2)((m.get("closest_approach") or [None] * n_wp)[i]) for m in ms)))
    rows += [
        ("min clearance [m]", col("min_clearance", num(2))),
        ("d_min [m]", col("d_min", num(2))),
        ("time below d_min [s]", col("time_below_d_min", num(2))),
        ("time in collision [s]", col("time_in_collision", num(2))),
        ("min altimeter [m]", col("min_altimeter", num(2))),
        ("input violations", col("input_violations", str)),
        ("max |pitch| [deg]", tuple(num(2)(m["pitch_max_abs"] * _DEG)
                                    if isinstance(m.get("pitch_max_abs"), (int, float)) else "-"
                                    for m in ms)),
        ("time |pitch| > bound [s]", col("time_pitch_violation", num(2))),
        ("plans breaking a bound", col("plan_violations", str)),
        ("solve median [ms]", col("solve_median", ms_)),
        ("solve p95 [ms]", col("solve_p95", ms_)),
        ("solve max [ms]", col("solve_max", ms_)),
        ("steps not ok / failures", tuple(f"{m.get('failed_steps')} / {m.get('controller_failures')}"
                                          for m in ms)),
        ("control steps", col("steps", str)),
    ]
    return tuple(rows)


def _comparison(cmp: Mapping[str, Any] | None) -> ComparisonSection | None:
    if not cmp or not cmp.get("runs"):
        return None
    runs, seeds = cmp["runs"], cmp.get("seeds", [])
    first = runs[0]
    ctrls = tuple(first["metrics"].keys())
    ms = [first["metrics"][c] for c in ctrls]
    dist = first.get("disturbance", {})
    claims = tuple(ClaimEntry(str(c["claim"]), str(c["verdict"]), _margin(c.get("margin")),
                              tuple((str(k), fmt(v)) for k, v in (c.get("values") or {}).items()))
                   for c in first.get("claims", []))
    seed_rows: list[SeedRow] = []
    if len(runs) > 1:
        for s, r in zip(seeds, runs):
            cells = []
            for c in ctrls:
                m = r["metrics"][c]
                ca = [v for v in m.get("closest_approach") or [] if isinstance(v, (int, float))]
                cells.append((str(m.get("end_reason")), fmt(m.get("min_clearance")),
                              fmt(sum(ca) / len(ca)) if ca else "-"))
            seed_rows.append(SeedRow(int(s), tuple(cells), tuple(str(c["verdict"]) for c in r["claims"])))
    held = tuple((str(c["claim"]), sum(r["claims"][i]["verdict"] == "holds" for r in runs), len(runs))
                 for i, c in enumerate(first.get("claims", [])))
    wall = tuple((str(k), f"{v:.2f} s") for k, v in (first.get("wall_time_s") or {}).items()
                 if isinstance(v, (int, float)))
    disturbance = (f"{dist.get('kind', '?')} (amplitude {fmt(dist.get('amplitude'))} m/s, period "
                   f"{fmt(dist.get('period'))} s, seed {fmt(dist.get('seed'))}"
                   + (f"; seeds {seeds[0]}..{seeds[-1]}" if len(runs) > 1 else "") + ")")
    return ComparisonSection(world=str(cmp.get("world")), disturbance=disturbance, controllers=ctrls,
                             rows=_metric_rows(ms), claims=claims, seed_rows=tuple(seed_rows),
                             claims_held=held, wall_time=wall)


def _design_table(d: Mapping[str, Any]) -> tuple[tuple[str, str, str], ...]:
    rows = []
    for section, values in d.items():
        if not isinstance(values, dict):
            continue
        for k, v in values.items():
            shown = fmt(v, 6)
            if isinstance(v, float) and k.startswith(("pitch", "half_swath", "beam_step")):
                shown = f"{v:.6g} rad ({v * _DEG:.6g} deg)"
            rows.append((section, k, shown))
    return tuple(rows)


def build_document(doc: Mapping[str, Any]) -> Report:
    """The document model of a report JSON document (see :func:`report_json`)."""
    from ..errors import RnmpcError

    if not isinstance(doc, Mapping) or "checklist" not in doc or "report" not in doc:
        raise RnmpcError("not a report document: expected the keys 'report' and 'checklist' "
                         "(a report.json written by rnmpc-verify report)")
    meta, chk = doc["report"], doc["checklist"]
    readings = tuple(chk.get("readings") or ("literal", "structural"))
    conds = tuple(_condition(c, readings) for c in chk.get("conditions", []))
    timings = tuple((k, f"{v:.1f} s") for k, v in (meta.get("timings_s") or {}).items()
                    if isinstance(v, (int, float)))
    opts = meta.get("options") or {}
    options = tuple((k, fmt(v)) for k, v in opts.items())
    notes = []
    if not opts.get("sim", True):
        notes.append("The closed-loop comparison was not run (--no-sim).")
    figures = tuple(Figure(str(f["path"]), str(f.get("caption", ""))) for f in meta.get("figures", []))
    rc = meta.get("recheck") or {}
    recheck = (f"{rc.get('verified', 0)} verified, {rc.get('failed', 0)} failed, {rc.get('skipped', 0)} "
               "skipped (sampling evidence)") if rc else "not re-checked"
    design = chk.get("design") or {}
    return Report(
        title=f"Verification report: {meta.get('design', design.get('name', '?'))}",
        design=str(meta.get("design", design.get("name", "?"))), source=str(meta.get("source")),
        version=str(meta.get("version")), generated=str(meta.get("generated")),
        timings=timings, options=options, summary=_summary(conds, readings), conditions=conds,
        terminal=_terminal(chk.get("terminal_parameters") or {}, readings),
        comparison=_comparison(doc.get("comparison")), figures=figures,
        design_table=_design_table(design), notes=tuple(notes), recheck=recheck,
        recheck_failures=tuple(str(x) for x in rc.get("failures", [])))
