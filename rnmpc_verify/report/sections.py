"""The report document -> :class:`~rnmpc_verify.report.entries.Report` (display strings only).

:func:`build_document` reads a report document (``report.json``, validated against
:class:`~rnmpc_verify.documents.report.ReportDocument`) and formats every value the templates
show: verdicts with their margins (absolute, relative to the bound, tight at 0), the one-line
"why" of each condition, the flag on conditions no design can satisfy, derivations as MathML,
counterexamples simplified in decimals beside their exact point, the fixes and what they break,
and the paper's claims phrased as claims. Nothing here runs a checker or a solver.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import replace
from typing import Any

from .entries import (
    ClaimEntry,
    ComparisonSection,
    ConditionEntry,
    Counterexample,
    Figure,
    Fix,
    Formula,
    ProblemLine,
    ReadingEntry,
    Report,
    SeedRow,
    Summary,
    SummaryRow,
    TerminalEntry,
)
from .tables import (
    design_rows,
    evidence_label,
    fix_breaks,
    fix_checked,
    fix_cost,
    fix_practical,
    fix_text,
    fix_unsettled,
    fmt,
    is_fix,
    margin_pair,
    metric_rows,
    most_useful_text,
    no_design_can,
    no_design_label,
    seed_cells,
    why,
)

__all__ = ["build_document", "anchor", "margin_text", "claim_sentence", "MAX_COUNTEREXAMPLES"]

MAX_COUNTEREXAMPLES = 4  # per reading; the rest are counted, and all of them are in evidence.json


def anchor(cid: str) -> str:
    """The HTML id of a condition's section."""
    return "c-" + "".join(ch if ch.isalnum() else "-" for ch in cid)


def _number(v: Any) -> float | None:
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return None
    return float(v)


def margin_text(
    margin: Any, bound: Any = None, unit: str = "", bound_name: str = ""
) -> tuple[str, str, bool]:
    """(absolute, relative, tight) display of a margin against the bound it was measured from.

    ``unit`` is the condition's declared unit (:data:`..theory.units.UNITS`), written after the
    number; ``bound`` the value of the bound in that same unit the condition names
    (``margin_relative_to``), ``bound_name`` its name. ``relative`` is margin / |bound|: a
    percentage, or a multiple once it passes 10 times the bound ("" when there is no bound or it
    is 0); ``tight`` is True only for a margin of exactly 0.
    """
    from ..theory.units import unit_label

    m = _number(margin)
    if m is None:
        return fmt(margin), "", False
    label = unit_label(unit)
    absolute = ("0" if m == 0 else f"{m:+.4g}") + (f" {label}" if label else "")
    b = _number(bound)
    if b is None or b == 0.0 or m == 0:  # a tight margin is marked tight, not "+0%"
        return absolute, "", m == 0
    ratio = m / abs(b)
    of = f"{bound_name} = {fmt(b)}" if bound_name else f"the bound {fmt(b)}"
    of += f" {label}" if label and not label.startswith("(") else ""
    relative = f"{ratio:+.3g} x {of}" if abs(ratio) >= 10 else f"{100 * ratio:+.3g}% of {of}"
    return absolute, relative, m == 0


def margin_bound(res: Mapping[str, Any]) -> tuple[float | None, str]:
    """The bound a margin is shown relative to, and its name: the one the condition names
    (``margin_relative_to``, in the margin's own unit), never one guessed from the numbers."""
    from ..theory.units import lookup

    path = res.get("margin_relative_to")
    if not isinstance(path, str) or not path:
        return None, ""
    key = path.partition(".")[2]
    return _number(lookup(res, path)), "" if key in ("rhs", "lhs") else key


def _counterexamples(evidence: Mapping[str, Any]) -> list[tuple[Mapping[str, Any], str]]:
    """Every counterexample in a reading's evidence, direct or inside its problems (raw; only
    those shown are formatted)."""
    found: list[tuple[Mapping[str, Any], str]] = []

    def visit(ev: Any, name: str) -> None:
        if not isinstance(ev, dict):
            return
        if ev.get("kind") == "counterexample" and "point" in ev:
            found.append((ev, name))
            return
        for p in ev.get("problems", []) or []:
            if isinstance(p, dict):
                visit(p.get("evidence"), p.get("name", name))

    visit(evidence, "")
    return found


def _counterexample(ev: Mapping[str, Any], name: str) -> Counterexample:
    import sympy as sp

    from .formulas import inequality_parts, mathml, simplified

    exact = dict(ev.get("point") or {})
    floats = dict(ev.get("point_float") or {})
    shown_pt = [(str(k), fmt(floats.get(k, _as_float(v)), 6), str(v)) for k, v in exact.items()]
    # the exact value beside the decimal, unless they read the same ("0")
    point = tuple((k, d, "" if e == d else e) for k, d, e in shown_pt)
    text = str(ev.get("inequality", ""))
    shown, ml = fmt(text, 4), ""
    parts = inequality_parts(text)
    if parts is not None:
        lhs, op, rhs = parts
        rel = {"<=": sp.Le, ">=": sp.Ge, "<": sp.Lt, ">": sp.Gt, "==": sp.Eq}[op]
        ls, rs = simplified(lhs), simplified(rhs)
        shown, ml = f"{sp.sstr(ls)} {op} {sp.sstr(rs)}", mathml(rel(ls, rs, evaluate=False))
    cons = tuple(
        f"{fmt(str(c.get('constraint', '?')))}  (value {fmt(_as_float(c.get('value')))})"
        for c in ev.get("constraints_at_point", [])
        if isinstance(c, dict)
    )
    return Counterexample(
        problem=name or str((ev.get("problem") or {}).get("name", "")),
        point=point,
        inequality=shown,
        inequality_mathml=ml,
        exact_inequality=text,
        lhs=fmt(_as_float(ev.get("lhs_float", ev.get("lhs"))), 6),
        rhs=fmt(_as_float(ev.get("rhs")), 6),
        constraints=cons,
        found_by=str(ev.get("found_by", ev.get("method", ""))),
    )


def _as_float(v: Any) -> Any:
    """An exact rational string ("3/50") or an enclosure ("[-0.6168492824324845 +/- 9.47e-17]",
    its midpoint) as a float for display; anything else unchanged."""
    import re

    if isinstance(v, str) and (m := re.fullmatch(r"\[\s*([-+0-9.eE]+)\s*\+/-\s*[-+0-9.eE]+\s*\]", v.strip())):
        try:
            return float(m.group(1))
        except ValueError:
            return v
    if isinstance(v, str):
        try:
            from fractions import Fraction

            return float(Fraction(v))
        except (ValueError, ZeroDivisionError):
            return v
    return v


def _problems(evidence: Mapping[str, Any]) -> list[ProblemLine]:
    probs = evidence.get("problems") or (evidence.get("engines") or {}).get("problems") or []
    return [
        ProblemLine(
            name=str(p.get("name", "")),
            status=str(p.get("status", "")),
            method=str(p.get("method", "")),
            max_found=fmt(p.get("max_found")),
            sup_bound=fmt(p.get("sup_bound")),
            elapsed=f"{p['elapsed_s']:.2f} s" if isinstance(p.get("elapsed_s"), (int, float)) else "-",
        )
        for p in probs
        if isinstance(p, dict)
    ]


def _fixes(fixes: Sequence[Mapping[str, Any]], design: Mapping[str, Any]) -> list[Fix]:
    out = []
    for f in fixes:
        if not is_fix(f):
            continue
        rel, cur, val = f.get("relative_change"), f.get("from"), f.get("value", f.get("factor"))
        change = "-"
        if (
            isinstance(cur, (int, float))
            and isinstance(val, (int, float))
            and cur != 0
            and val != 0
            and not 0.01 <= val / cur <= 100
        ):
            change = f"x {val / cur:.3g}"  # a percentage would round to -100%
        elif isinstance(rel, (int, float)):
            change = f"{rel * 100:+.4g}%"
        out.append(
            Fix(
                parameter=str(f.get("param", f.get("parameter")) or "-"),
                text=fix_text(f, design),
                current=fmt(cur, 6),
                value=fmt(val, 6),
                change=change,
                note=str(f.get("method") or ""),
                breaks=fix_breaks(f),
                unsettled=fix_unsettled(f),
                breaks_known=fix_checked(f),
                cost=fix_cost(f),
                practical=fix_practical(f),
            )
        )
    return out


def _no_fix(fixes: Sequence[Mapping[str, Any]]) -> tuple[tuple[str, tuple[str, ...]], ...]:
    none_can: dict[str, list[str]] = {}
    for f in fixes:
        if is_fix(f):
            continue
        reason = fmt(str(f.get("reason") or "no value found"))
        why_not = reason.removeprefix("no value of this parameter can: ")
        param = f.get("param", f.get("parameter"))
        none_can.setdefault(why_not, []).extend([str(param)] if param else [])
    return tuple((w, tuple(ps)) for w, ps in none_can.items())


def _reading(
    name: str, res: Mapping[str, Any], formulas: Mapping[str, str], design: Mapping[str, Any]
) -> ReadingEntry:
    ev = res.get("evidence") or {}
    cex = _counterexamples(ev)
    lhs, rhs = ev.get("lhs"), ev.get("rhs")
    if isinstance(lhs, dict) and isinstance(rhs, dict):  # several inequalities: name each side
        lhs_s = "; ".join(f"{k}: {fmt(v)}" for k, v in lhs.items())
        rhs_s = "; ".join(f"{k}: {fmt(v)}" for k, v in rhs.items())
    else:
        lhs_s, rhs_s = fmt(lhs, 6), fmt(rhs, 6)
    unit = str(res.get("margin_unit") or "")
    bound, bound_name = margin_bound(res)
    absolute, relative, tight = margin_text(res.get("margin"), bound, unit, bound_name)
    bare = margin_text(res.get("margin"))[0]  # the number, before its unit
    if absolute.startswith(bare):  # [certified, found] or >= certified, then the unit
        absolute = margin_pair(res, bare) + absolute[len(bare) :]
    fixes = list(res.get("fix") or [])
    return ReadingEntry(
        reading=name,
        verdict=str(res.get("verdict", "")),
        margin=absolute,
        relative=relative,
        unit=unit,
        quantity=str(res.get("margin_quantity") or ""),
        tight=tight,
        why=why(res),
        evidence_kind=evidence_label(res),
        inequality=fmt(str(ev.get("inequality", ""))),
        lhs=lhs_s if lhs is not None else "",
        rhs=rhs_s if rhs is not None else "",
        argument=fmt(str(ev.get("argument", ""))),
        derivation=tuple(
            Formula(str(k), str(v), formulas.get(str(k), ""))
            for k, v in (res.get("derivation") or {}).items()
        ),
        counterexamples=tuple(_counterexample(ev, n) for ev, n in cex[:MAX_COUNTEREXAMPLES]),
        more_counterexamples=max(0, len(cex) - MAX_COUNTEREXAMPLES),
        problems=tuple(_problems(ev)),
        fixes=tuple(_fixes(fixes, design)),
        no_fix=_no_fix(fixes),
    )


def _condition(
    c: Mapping[str, Any], readings: Sequence[str], formulas: Mapping[str, Any], design: Mapping[str, Any]
) -> ConditionEntry:
    rs = c.get("readings", {})
    cf = formulas.get(str(c["id"])) or {}
    entries = tuple(_reading(r, rs[r], cf.get(r) or {}, design) for r in readings if r in rs)
    keys: list[str] = []
    for r in readings:
        for k in rs.get(r, {}).get("values") or {}:
            if k not in keys:
                keys.append(k)
    values = tuple(
        (k, tuple(fmt((rs.get(r, {}).get("values") or {}).get(k)) for r in readings)) for k in keys
    )
    ndc = c.get("no_design_can") if isinstance(c.get("no_design_can"), Mapping) else {}
    return ConditionEntry(
        id=str(c["id"]),
        anchor=anchor(str(c["id"])),
        title=str(c.get("title", "")),
        equation=str(c.get("equation", "")),
        statement=fmt(str(c.get("statement", ""))),
        depends_on=tuple(c.get("depends_on", [])),
        readings=entries,
        values=values,
        readings_differ=len({e.verdict for e in entries}) > 1,
        readings_same=len(entries) > 1
        and all(replace(e, reading="") == replace(entries[0], reading="") for e in entries[1:]),
        same_label="both readings" if len(entries) == 2 else f"all {len(entries)} readings",
        no_design_can=no_design_can(c) or "",
        no_design_label=no_design_label(c),
        obligation=str((ndc or {}).get("obligation") or ""),
    )


#: the summary table's cell for a reading a condition is not posed in
NOT_POSED = "not posed"


def _summary(
    conds: Sequence[ConditionEntry],
    readings: Sequence[str],
    most_useful: Mapping[str, Any] | None = None,
    whose: str = "The paper's",
) -> Summary:
    """The counts, rows and headline; ``whose``: whose guarantees the conditions are (the paper's,
    or a path-following design's own chain)."""
    from ..settings import FAILS, HOLDS, INCONCLUSIVE, NOT_ESTABLISHED

    # a condition is posed in some readings only (a path-following one in the structural alone):
    # each reading counts, and each column shows, the conditions posed in it, found by name
    by_reading = [{e.reading: e for e in c.readings} for c in conds]
    counts, posed = [], []
    for r in readings:
        vs = [es[r].verdict for es in by_reading if r in es]
        posed.append(len(vs))
        counts.append(
            (r, vs.count(HOLDS), vs.count(FAILS), vs.count(INCONCLUSIVE), vs.count(NOT_ESTABLISHED))
        )
    rows = []
    for c, es in zip(conds, by_reading, strict=True):
        whys = [e.why for e in c.readings if e.why]
        text = whys[0] if len(set(whys)) <= 1 else "; ".join(f"{e.reading}: {e.why}" for e in c.readings)
        cells = [es.get(r) for r in readings]
        rows.append(
            SummaryRow(
                c.id,
                c.anchor,
                c.title,
                c.equation,
                tuple(NOT_POSED if e is None else e.verdict for e in cells),
                tuple(
                    ""
                    if e is None
                    else " ".join(x for x in (e.relative, f"({e.margin})" if e.relative else e.margin) if x)
                    for e in cells
                ),
                tuple(e is not None and e.tight for e in cells),
                text if whys else "",
                c.no_design_can,
                c.no_design_label,
            )
        )
    parts = [
        f"{h} of {n} hold in the {r} reading ({f} fail, {u} inconclusive"
        + (f", {ne} not established: a premise does not hold)" if ne else ")")
        for (r, h, f, u, ne), n in zip(counts, posed, strict=True)
    ]
    all_hold = all(h == n for (_, h, _, _, _), n in zip(counts, posed, strict=True))
    head = (
        (
            "Every condition holds in every reading: "
            if all_hold
            else f"{whose} guarantees are not established for this design: "
        )
        + "; ".join(parts)
        + "."
    )
    return Summary(tuple(readings), tuple(counts), tuple(rows), head, all_hold, most_useful_text(most_useful))


def _terminal(tp: Mapping[str, Any], readings: Sequence[str]) -> tuple[TerminalEntry, ...]:
    out = []
    for r in readings:
        t = tp.get(r)
        if not isinstance(t, dict):
            continue
        out.append(
            TerminalEntry(
                reading=r,
                epsilon=fmt(t.get("epsilon"), 6),
                epsilon_f=fmt(t.get("epsilon_f"), 6),
                admissible=bool(t.get("admissible")),
                reason=fmt(str(t.get("reason", ""))),
                bounds=tuple(
                    (str(b.get("side")), fmt(b.get("value"), 6), fmt(str(b.get("source"))))
                    for b in t.get("bounds", [])
                ),
            )
        )
    return tuple(out)


_WORD = {"holds": "confirmed", "fails": "refuted", "inconclusive": "not decided"}


def claim_sentence(c: Mapping[str, Any]) -> str:
    """The paper's claim as a claim, its verdict and the numbers: "the paper says the DVA loses
    clearance: refuted, DVA kept 27.7 m >= 7 m" (no double negatives)."""
    claim, verdict = str(c.get("claim", "")), str(c.get("verdict", ""))
    v = c.get("values") or {}
    word = _WORD.get(verdict, verdict)
    clr, dmin = _number(v.get("min_clearance")), _number(v.get("d_min"))
    who = claim.split(" ", 1)[0].upper()
    if clr is not None and dmin is not None:
        kept = (
            f"{who} kept {clr:.3g} m >= {dmin:.3g} m"
            if clr >= dmin
            else f"{who} came to {clr:.3g} m < {dmin:.3g} m"
        )
        says = (
            f"the {who} loses clearance (comes closer than d_min)"
            if "does not keep" in claim
            else f"the {who} keeps clearance >= d_min"
        )
        return f"the paper says {says}: {word}, {kept}"
    diff = v.get("dva_minus_rnmpc")
    if isinstance(diff, list) and diff:
        nums = [x for x in (_number(d) for d in diff) if x is not None]
        detail = f"smallest advantage of the RNMPC over the waypoints {min(nums):+.3g} m" if nums else ""
        if verdict == "inconclusive" and v.get("both_completed") is False:
            detail = "a run did not reach every waypoint, so tracking is not compared"
        return f"the paper says the RNMPC passes closer to every waypoint than the DVA: {word}" + (
            f", {detail}" if detail else ""
        )
    return f"the paper says: {claim}: {word}"


def _comparison(cmp: Mapping[str, Any] | None) -> ComparisonSection | None:
    if not cmp or not cmp.get("runs"):
        return None
    runs, seeds = cmp["runs"], cmp.get("seeds", [])
    first = runs[0]
    ctrls = tuple(first["metrics"].keys())
    dist = first.get("disturbance", {})
    claims = tuple(
        ClaimEntry(
            str(c["claim"]),
            claim_sentence(c),
            _WORD.get(str(c["verdict"]), str(c["verdict"])),
            str(c["verdict"]),
            margin_text(c.get("margin"))[0],
            tuple((str(k), fmt(v)) for k, v in (c.get("values") or {}).items()),
        )
        for c in first.get("claims", [])
    )
    seed_rows = (
        tuple(
            SeedRow(int(s), seed_cells(r["metrics"]), tuple(str(c["verdict"]) for c in r["claims"]))
            for s, r in zip(seeds, runs, strict=False)
        )
        if len(runs) > 1
        else ()
    )
    held = tuple(
        (str(c["claim"]), sum(r["claims"][i]["verdict"] == "holds" for r in runs), len(runs))
        for i, c in enumerate(first.get("claims", []))
    )
    wall = tuple(
        (str(k), f"{v:.2f} s")
        for k, v in (first.get("wall_time_s") or {}).items()
        if isinstance(v, (int, float))
    )
    disturbance = (
        f"{dist.get('kind', '?')} (amplitude {fmt(dist.get('amplitude'))} m/s, period "
        f"{fmt(dist.get('period'))} s, seed {fmt(dist.get('seed'))}"
        + (f"; seeds {seeds[0]}..{seeds[-1]}" if len(runs) > 1 else "")
        + ")"
    )
    return ComparisonSection(
        world=str(cmp.get("world")),
        disturbance=disturbance,
        controllers=ctrls,
        rows=metric_rows([first["metrics"][c] for c in ctrls]),
        claims=claims,
        seed_rows=seed_rows,
        claims_held=held,
        wall_time=wall,
        outcomes=tuple(_outcome_line(c, first["metrics"][c]) for c in ctrls),
    )


def _outcome_line(controller: str, m: Mapping[str, Any]) -> str:
    """``rnmpc: outcome: collision: ...; 3 of 400 controller calls slower than dt = 1 s``."""
    from ..outcome import deadline_misses, run_outcome

    line = f"{controller}: {run_outcome(m, m.get('completion_time') is not None).sentence()}"
    late, calls = deadline_misses(m), (m.get("solver") or {}).get("calls")
    if late:
        line += (
            f"; missed the control deadline at {late} of {calls} controller calls (solve time > dt, "
            "measured wall time on the machine that wrote the report)"
        )
    return line


def build_document(doc: Mapping[str, Any]) -> Report:
    """The document model of a report document (see :func:`.build.report_json`)."""
    from pydantic import ValidationError

    from ..documents.report import ReportDocument
    from ..errors import RnmpcError

    if not isinstance(doc, Mapping) or "checklist" not in doc or "report" not in doc:
        raise RnmpcError(
            "not a report document: expected the keys 'report' and 'checklist' "
            "(a report.json written by rnmpc-verify report)"
        )
    try:
        model = ReportDocument.model_validate(doc)
    except ValidationError as exc:
        first = exc.errors()[0]
        where = ".".join(str(x) for x in first.get("loc", ()))
        raise RnmpcError(f"not a report document of this version: {where}: {first.get('msg')}") from None
    meta, chk = model.report, model.checklist
    readings = tuple(chk.get("readings") or ("literal", "structural"))
    design = chk.get("design") or {}
    conds = tuple(_condition(c, readings, model.formulas, design) for c in chk.get("conditions", []))
    rc = meta.recheck
    notes = [] if meta.options.get("sim", True) else ["The closed-loop comparison was not run (--no-sim)."]
    return Report(
        title=f"Verification report: {meta.design}",
        design=meta.design,
        source=str(meta.source),
        version=meta.version,
        generated=meta.generated,
        timings=tuple((k, f"{v:.1f} s") for k, v in meta.timings_s.items()),
        options=tuple((k, fmt(v)) for k, v in meta.options.items()),
        summary=_summary(
            conds,
            readings,
            chk.get("most_useful_change"),
            "The path-following chain's"
            if (design.get("formulation") or {}).get("kind") == "path_following"
            else "The paper's",
        ),
        conditions=conds,
        terminal=_terminal(chk.get("terminal_parameters") or {}, readings),
        comparison=_comparison(model.comparison),
        figures=tuple(Figure(f.path, f.caption) for f in meta.figures),
        design_table=design_rows(design),
        notes=tuple(notes),
        recheck=(
            f"{rc.verified} of {rc.verified + rc.failed + rc.skipped} claims rebuilt from the design "
            f"and verified, {rc.failed} rejected, {rc.skipped} unverified (inconclusive)"
        ),
        recheck_failures=tuple(rc.failures),
        schema_version=model.schema_version,
    )
