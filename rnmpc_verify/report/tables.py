"""The tables every output shares: metrics, design, seeds, fixes; and their rich rendering.

The rows are plain tuples of display strings, built once here from JSON-ready dicts (what
``Metrics.to_dict()``, ``Design.to_dict()`` and the checklist document hold), so the terminal,
the Markdown and the HTML show the same cells. :func:`rich_table` lays rows out for a terminal:
every column wraps (``overflow="fold"``), so a narrow terminal shows every character of every
cell on more lines instead of cutting it.
"""

from __future__ import annotations

import io
import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any

from rich import box
from rich.console import Console, RenderableType
from rich.table import Table

from .formulas import decimal_text

__all__ = [
    "fmt",
    "why",
    "evidence_label",
    "no_design_can",
    "no_design_label",
    "metric_rows",
    "design_rows",
    "seed_cells",
    "fix_text",
    "fix_practical",
    "most_useful_text",
    "fix_breaks",
    "is_fix",
    "rich_table",
    "render",
    "terminal_width",
    "MAX_LIST",
]

MAX_LIST = 6  # items of a list value shown before "..."
_DEG = 180.0 / math.pi
_ANGLE_KEYS = ("pitch", "half_swath", "beam_step")


def fmt(v: Any, digits: int = 4) -> str:
    """A value as a short display string: decimals (never raw rationals), lists cut after
    :data:`MAX_LIST` items. Exact values stay in the JSON documents."""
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
        return decimal_text(v, digits)
    if isinstance(v, (list, tuple)):
        items = [fmt(x, digits) for x in v[:MAX_LIST]]
        more = f", ... ({len(v)} in all)" if len(v) > MAX_LIST else ""
        return "[" + ", ".join(items) + more + "]"
    if isinstance(v, dict):
        if {"side", "value", "source"} <= set(v):
            return f"{v['side']} {fmt(v['value'], digits)} ({v['source']})"
        return "; ".join(f"{k}={fmt(x, digits)}" for k, x in v.items())
    return str(v)


# --------------------------------------------------------------------------- rows


def metric_rows(ms: Sequence[Mapping[str, Any]]) -> tuple[tuple[str, tuple[str, ...]], ...]:
    """The closed-loop metrics, one row per metric and one cell per run (``Metrics.to_dict()``)."""

    def col(key: str, f: Callable[[Any], str]) -> tuple[str, ...]:
        return tuple(f(m.get(key)) for m in ms)

    def num(d: int, scale: float = 1.0) -> Callable[[Any], str]:
        return lambda v: "-" if not isinstance(v, (int, float)) else f"{v * scale:.{d}f}"

    n_wp = max(len(m.get("closest_approach") or []) for m in ms)
    rows: list[tuple[str, tuple[str, ...]]] = [
        ("end", col("end_reason", str)),
        ("completion time [s]", col("completion_time", num(1))),
    ]
    for i in range(n_wp):
        rows.append(
            (
                f"closest approach wp{i + 1} [m]",
                tuple(num(2)((list(m.get("closest_approach") or []) + [None] * n_wp)[i]) for m in ms),
            )
        )
    rows += [
        ("min clearance [m]", col("min_clearance", num(2))),
        ("d_min [m]", col("d_min", num(2))),
        ("time below d_min [s]", col("time_below_d_min", num(2))),
        ("time in collision [s]", col("time_in_collision", num(2))),
        ("min altimeter [m]", col("min_altimeter", num(2))),
        ("input violations", col("input_violations", str)),
        ("max |pitch| [deg]", col("pitch_max_abs", num(2, _DEG))),
        ("time |pitch| > bound [s]", col("time_pitch_violation", num(2))),
        ("plans breaking a bound", col("plan_violations", str)),
        ("solve median [ms]", col("solve_median", num(3, 1e3))),
        ("solve p95 [ms]", col("solve_p95", num(3, 1e3))),
        ("solve max [ms]", col("solve_max", num(3, 1e3))),
        (
            "calls slower than dt (measured)",
            tuple(str(_deadline(m)) for m in ms),
        ),
        (
            "steps not ok / failures",
            tuple(f"{m.get('failed_steps')} / {m.get('controller_failures')}" for m in ms),
        ),
        ("control steps", col("steps", str)),
    ]
    return tuple(rows)


def _deadline(m: Mapping[str, Any]) -> str:
    """Controller calls whose measured solve time exceeded dt ("-" where not measured)."""
    from ..outcome import deadline_misses

    got = deadline_misses(m)
    return "-" if got is None else str(got)


def design_rows(d: Mapping[str, Any]) -> tuple[tuple[str, str, str], ...]:
    """(section, key, value) for every key of ``Design.to_dict()``; angles also in degrees."""
    rows = []
    for section, values in d.items():
        if not isinstance(values, dict):
            continue
        for k, v in values.items():
            shown = fmt(v, 6)
            if isinstance(v, float) and k.startswith(_ANGLE_KEYS):
                shown = f"{v:.6g} rad ({v * _DEG:.6g} deg)"
            rows.append((section, k, shown))
    return tuple(rows)


def seed_cells(metrics: Mapping[str, Mapping[str, Any]]) -> tuple[tuple[str, str, str], ...]:
    """Per controller of one seed's run: (end, min clearance, mean closest approach)."""
    cells = []
    for m in metrics.values():
        ca = [v for v in m.get("closest_approach") or [] if isinstance(v, (int, float))]
        cells.append(
            (str(m.get("end_reason")), fmt(m.get("min_clearance")), fmt(sum(ca) / len(ca)) if ca else "-")
        )
    return tuple(cells)


# --------------------------------------------------------------------------- conditions


def margin_pair(res: Mapping[str, Any], text: str | None = None) -> str:
    """A reading's margin as what it is: ``[certified, found]`` where the room found (sampling,
    optimisation) differs from the certified bound, ``>= certified`` where nothing was searched,
    the value alone where it is exact (closed form: both ends agree) or a failure's violation.
    ``text``: the certified end as already formatted (default :func:`fmt`)."""
    m, found = res.get("margin"), res.get("margin_found")
    shown = fmt(m) if text is None else text
    if m is None or isinstance(m, str):
        return shown
    if found is None:
        return f">= {shown}" if res.get("claim", res.get("verdict")) == "holds" else shown
    if found == m or fmt(found) == fmt(m):  # exact, or known to the digits shown
        return shown
    return f"[{shown}, {fmt(found)}]"


def rests_on_text(res: Mapping[str, Any]) -> str:
    """'own claim holds, but rests on X, which fails; Y, which is inconclusive' for a reading that
    is not established ('' otherwise)."""
    if res.get("verdict") != "not established":
        return ""

    def which(v: str) -> str:
        return {"fails": "fails", "not checked": "is not checked in this reading"}.get(v, f"is {v}")

    parts = [f"{r.get('condition')}, which {which(str(r.get('verdict')))}" for r in res.get("rests_on") or ()]
    return "own claim holds, but rests on " + "; ".join(parts)


def why(res: Mapping[str, Any]) -> str:
    """One reading's one-line "why": its ``summary`` when the checklist gives one, else the two
    sides it compared, or how its for-all problems were decided; a reading that is not
    established says first what it rests on."""
    rests = rests_on_text(res)
    if rests:
        return f"{rests}. {_why(res)}"
    return _why(res)


def _why(res: Mapping[str, Any]) -> str:
    if res.get("summary"):
        return fmt(str(res["summary"]))
    ev = res.get("evidence") or {}
    lhs, rhs = ev.get("lhs"), ev.get("rhs")
    if lhs is not None and rhs is not None and not isinstance(lhs, dict):
        if isinstance(lhs, list) and isinstance(rhs, list):
            return ", ".join(f"{fmt(a)} <= {fmt(b)}" for a, b in zip(lhs, rhs, strict=False))
        return f"{fmt(lhs)} vs {fmt(rhs)}"
    vals = res.get("values") or {}
    if "problems" in vals:
        return (
            f"{vals.get('refuted', 0)} refuted, {vals.get('certified', 0)} certified "
            f"of {vals['problems']} for-all problems ({ev.get('kind', '?')})"
        )
    shown = [f"{k}={fmt(v)}" for k, v in vals.items() if not isinstance(v, (list, dict))][:3]
    return "; ".join(shown)


def evidence_label(res: Mapping[str, Any]) -> str:
    """What a reading's verdict rests on, in the legend's words: the evidence ``kind`` as stored,
    except where it would contradict the verdict. A "holds" (or a "not established" whose own
    claim holds) whose aggregate kind is "sampled" (a problem only searched for counterexamples
    stays open, e.g. a decrease implied by certified sector claims) is proved from its certified
    claims, not by sampling."""
    kind = str((res.get("evidence") or {}).get("kind", "-"))
    if kind == "sampled" and "holds" in (res.get("verdict"), res.get("claim")):
        return "certified claims (the problems only searched for counterexamples are not what proves it)"
    return kind


def no_design_can(c: Mapping[str, Any]) -> str | None:
    """The reason no design can satisfy condition ``c`` (checklist key ``no_design_can``), or None."""
    ndc = c.get("no_design_can")
    if isinstance(ndc, Mapping):
        reason = fmt(str(ndc.get("reason") or "no design can satisfy it"))
        return reason.removeprefix("no design can: ")  # the renderers label it already
    return None


def no_design_label(c: Mapping[str, Any]) -> str:
    """The label of a ``no_design_can`` flag, as strong as its proof: the premises it rests on
    and what cannot hold ("no design with w_bar > 0 and theta_bar < theta* = 47.3 deg gets its
    conclusion"); "" when the condition has no flag."""
    ndc = c.get("no_design_can")
    if not isinstance(ndc, Mapping):
        return ""
    premises = str(ndc.get("premises") or "").strip()
    who = f"no design with {fmt(premises)}" if premises else "no design"
    if ndc.get("scope") == "conclusion":
        return f"{who} gets its conclusion"
    return f"{who} can satisfy it"


# --------------------------------------------------------------------------- fixes


def _edit(f: Mapping[str, Any]) -> Mapping[str, Any]:
    """The change itself: the fix's ``edit`` (the checklist's data form), else the fix."""
    e = f.get("edit")
    return e if isinstance(e, Mapping) else f


def _param(f: Mapping[str, Any]) -> str | None:
    e = _edit(f)
    p = e.get("param", e.get("parameter", f.get("parameter")))
    return None if p is None else str(p)


def is_fix(f: Mapping[str, Any]) -> bool:
    """True when the entry proposes a change (as opposed to saying why no value can help)."""
    e = _edit(f)
    if e.get("action") in ("scale", "set"):
        return e.get("factor") is not None or e.get("value") is not None
    return _param(f) is not None and f.get("value") is not None


def _is_array(design: Mapping[str, Any], param: str) -> bool:
    section, _, key = param.partition(".")
    return isinstance((design.get(section) or {}).get(key), list)


def fix_text(f: Mapping[str, Any], design: Mapping[str, Any] | None = None) -> str:
    """What a proposed fix does, in words: "scale mpc.Q by 7.16", "set mpc.Q[1][1] to 0.5",
    "set mpc.dt to 0.02954 (now 1)".

    Read from the fix's ``edit`` (``{"param", "action": "scale"|"set", "factor" |
    "index"/"value"}``), or from a fix without one (``{"parameter", "from", "value"}``, where a
    vector or matrix parameter's ``from`` of 1 means ``value`` is a factor on the whole array).
    """
    e = _edit(f)
    p = _param(f) or "?"
    now = f" (now {fmt(f.get('from'))})" if f.get("from") is not None else ""
    action = e.get("action")
    if action == "scale":
        return f"scale {p} by {fmt(e.get('factor'))}"
    if action == "set":
        idx = e.get("index")
        where = p + (
            "".join(f"[{i}]" for i in idx)
            if isinstance(idx, (list, tuple))
            else ""
            if idx is None
            else f"[{idx}]"
        )
        return f"set {where} to {fmt(e.get('value'))}" + ("" if idx is not None else now)
    if design is not None and _is_array(design, p) and f.get("from") in (1, 1.0):
        return f"scale {p} by {fmt(f.get('value'))}"
    return f"set {p} to {fmt(f.get('value'))}{now}"


def _pairs(items: Any) -> tuple[tuple[str, str], ...]:
    out = []
    for x in items if isinstance(items, (list, tuple)) else ():
        if isinstance(x, Mapping):
            out.append((str(x.get("id", "?")), str(x.get("reading") or "")))
        else:
            out.append((str(x), ""))
    return tuple(out)


def fix_breaks(f: Mapping[str, Any]) -> tuple[tuple[str, str], ...]:
    """(condition id, reading) of what held before and fails with the fix (empty when none, or
    when not checked: see :func:`fix_checked`)."""
    return _pairs(f.get("breaks"))


def fix_unsettled(f: Mapping[str, Any]) -> tuple[tuple[str, str], ...]:
    """(condition id, reading) of what held before and the short re-check could not settle."""
    return _pairs(f.get("unsettled"))


def fix_checked(f: Mapping[str, Any]) -> bool:
    """True when the checklist re-ran the conditions that held on the changed design."""
    return isinstance(f.get("breaks"), list)


def fix_practical(f: Mapping[str, Any]) -> str:
    """ "outside the practical range [low, high]" for a fix beyond its parameter's practical
    range (:mod:`rnmpc_verify.practical`), else ""."""
    if f.get("practical") is not False:
        return ""
    lo, hi = (f.get("practical_range") or [None, None])[:2]
    return f"outside the practical range [{fmt(lo)}, {fmt(hi)}]"


def most_useful_text(mu: Mapping[str, Any] | None) -> str:
    """The summary's one line: the most useful change (``most_useful_change`` of a check
    document), or the advice to use repair; "" when nothing fails."""
    if not mu:
        return ""
    if mu.get("parameter") is None:
        return f"Most useful change: none inside the practical ranges; {fmt(str(mu.get('reason', '')))}"
    held = mu.get("makes_hold") or []
    names = ", ".join(f"{h.get('id')} [{h.get('reading')}]" for h in held)
    breaks = mu.get("breaks") or []
    cost = "breaks nothing"
    if breaks:
        cost = "breaks " + ", ".join(f"{b.get('id')} [{b.get('reading')}]" for b in breaks)
    return (
        f"Most useful change: {fix_text(mu)}, inside its practical range "
        f"[{', '.join(fmt(x) for x in (mu.get('practical_range') or []))}]: makes {len(held)} of the "
        f"{mu.get('failing')} failing (condition, reading) pairs hold ({names}); {cost}"
    )


def fix_cost(f: Mapping[str, Any]) -> str:
    """What the fix costs, in words: what it breaks, what is left unsettled."""
    if not fix_checked(f):
        why = f.get("check")
        return "not checked against the other conditions" + (f" ({why})" if why else "")
    label = ", ".join
    breaks, unsettled = fix_breaks(f), fix_unsettled(f)
    text = ("breaks " + label(f"{i} [{r}]" if r else i for i, r in breaks)) if breaks else "breaks nothing"
    if unsettled:
        text += "; not settled again: " + label(f"{i} [{r}]" if r else i for i, r in unsettled)
    return text


# --------------------------------------------------------------------------- rich rendering


def rich_table(
    columns: Sequence[str],
    rows: Sequence[Sequence[str]],
    *,
    title: str | None = None,
    numeric: Sequence[int] = (),
    lines: bool = False,
    max_widths: Mapping[int, int] | None = None,
    min_widths: Mapping[int, int] | None = None,
) -> Table:
    """A rich table whose every column wraps and folds (no cell is ever cut); ``max_widths``
    caps some columns so that the free text columns get the room, ``min_widths`` keeps
    identifiers on one line."""
    t = Table(title=title, box=box.SQUARE, show_lines=lines, title_justify="left", expand=False)
    for i, name in enumerate(columns):
        t.add_column(
            name,
            overflow="fold",
            no_wrap=False,
            max_width=(max_widths or {}).get(i),
            min_width=(min_widths or {}).get(i),
            justify="right" if i in numeric else "left",
        )
    for row in rows:
        t.add_row(*row)
    return t


def render(*items: RenderableType | str, width: int | None = None) -> str:
    """Render tables and text to a plain string, ``width`` columns wide (default: the terminal's,
    or 80 when not a terminal)."""
    buf = io.StringIO()
    console = Console(
        file=buf,
        width=width or terminal_width(),
        color_system=None,
        highlight=False,
        markup=False,
        emoji=False,
        soft_wrap=False,
    )
    for item in items:
        console.print(item)
    return buf.getvalue()


def terminal_width() -> int:
    """The terminal's width in columns (COLUMNS, else the terminal, else 80), at least 40."""
    import shutil

    return max(40, shutil.get_terminal_size((80, 24)).columns)
