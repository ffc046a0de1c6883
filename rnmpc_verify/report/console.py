"""The readable tables of ``rnmpc-verify check``: one row per condition, a column per reading
(its verdict above its margin), and the one-line "why".

Renders a check document (the JSON of ``check --format json``, so the text and the JSON show the
same numbers) with rich: every column wraps, so nothing is cut at any terminal width. Numbers
are decimals; the exact values stay in the JSON. Computes nothing.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from .tables import (
    fix_cost,
    fix_practical,
    fix_text,
    fmt,
    is_fix,
    margin_pair,
    most_useful_text,
    no_design_can,
    no_design_label,
    render,
    rich_table,
    terminal_width,
    why,
)

__all__ = ["render_check"]

_MARK = {"holds": "HOLDS", "fails": "FAILS", "inconclusive": "INCONCL", "not established": "NOT ESTAB"}


def _margin(res: Mapping[str, Any], narrow: bool = False) -> str:
    """A margin in decimals, as its pair (:func:`.tables.margin_pair`), then its condition's unit
    ("(no unit)" for a pure number in a narrow column); exactly 0 is marked tight (the bound is
    met with no room)."""
    from ..theory.units import unit_label

    m = res.get("margin")
    tight = isinstance(m, (int, float)) and not isinstance(m, bool) and m == 0
    label = unit_label(res.get("margin_unit")) if m is not None else ""
    if narrow and label == "(dimensionless)":
        label = "(no unit)"
    return margin_pair(res, "0 (tight)" if tight else None) + (f" {label}" if label else "")


def _rows(doc: Mapping[str, Any], readings: Sequence[str], narrow: bool = False) -> list[list[str]]:
    rows = []
    for c in doc["conditions"]:
        row = [f"{c['id']}\n{c.get('equation', '')}"]
        for r in readings:
            res = c["readings"].get(r)
            row.append(
                "" if res is None else f"{_MARK.get(res['verdict'], res['verdict'])}\n{_margin(res, narrow)}"
            )
        first: Mapping[str, Any] = c["readings"].get(readings[0]) or next(iter(c["readings"].values()), {})
        reason = no_design_can(c)
        row.append(why(first) + (f" [{no_design_label(c)}: {reason}]" if reason else ""))
        rows.append(row)
    return rows


def _fix_rows(doc: Mapping[str, Any], readings: Sequence[str]) -> list[list[str]]:
    rows = []
    design = doc.get("design") or {}
    for c in doc["conditions"]:
        for r in readings:
            res = c["readings"].get(r)
            if not res or not res.get("fix"):
                continue
            found = [f for f in res["fix"] if is_fix(f)]
            if found:
                for f in found:
                    beyond = fix_practical(f)
                    text = fix_text(f, design) + (f"\n({beyond})" if beyond else "")
                    rows.append([f"{c['id']}\n[{r}]", text, fix_cost(f)])
            else:
                reasons = sorted({str(f.get("reason", "")) for f in res["fix"] if f.get("reason")})
                rows.append(
                    [f"{c['id']}\n[{r}]", "no single-parameter change", " | ".join(fmt(x) for x in reasons)]
                )
    return rows


def render_check(doc: Mapping[str, Any], width: int | None = None) -> str:
    """The check document as wrapped tables: verdicts, then each failure's fixes, then the
    terminal choice. ``width`` columns (default: the terminal's)."""
    readings = list(doc.get("readings") or ["literal", "structural"])
    d = doc["design"]
    head = f"rnmpc-verify check: design {d['name']} ({d['source']}); readings: {', '.join(readings)}"
    width = width or terminal_width()
    # ids stay on one line when the other columns can still wrap in what is left (a column's
    # minimum may not push the table past the width: rich would crop it)
    id_len = max((len(str(c["id"])) for c in doc["conditions"]), default=10)
    n_cols = len(readings) + 2
    # a reading's column fits a verdict, a margin and its unit ("(dimensionless)" is 15 wide;
    # where that leaves the why too little room, 11 and "(no unit)")
    col = 15 if width - (3 * n_cols + 1) - id_len - 15 * len(readings) >= 40 else 11
    why_room = width - (3 * n_cols + 1) - id_len - col * len(readings)
    keep = why_room >= 12
    table = rich_table(
        ["condition, equation", *readings, "why"],
        _rows(doc, readings, narrow=col < 15),
        lines=True,
        min_widths={0: id_len} if keep else None,
        max_widths={**{1 + i: col for i in range(len(readings))}, **({n_cols - 1: why_room} if keep else {})},
    )
    items: list[Any] = [head, table]
    # eps and eps_f of (23) are the paper formulation's; a path-following design has its own set
    paper = ((doc.get("design") or {}).get("formulation") or {}).get("kind", "paper") == "paper"
    for r in readings if paper else ():
        tp = (doc.get("terminal_parameters") or {}).get(r)
        if tp:
            items.append(
                f"terminal parameters [{r}]: eps={fmt(tp.get('epsilon'))} "
                f"eps_f={fmt(tp.get('epsilon_f'))} admissible={tp.get('admissible')}: "
                f"{fmt(str(tp.get('reason', '')))}"
            )
    fixes = _fix_rows(doc, readings)
    room = width - id_len - 10  # for the two text columns once the ids fit on one line
    if fixes:
        items += [
            "",
            rich_table(
                ["condition [reading]", "what would make it hold", "what it breaks, or why none can"],
                fixes,
                lines=True,
                title="what would make it hold (smallest single-parameter change)",
                min_widths={0: id_len} if room >= 36 else None,
                max_widths={1: room // 2, 2: room - room // 2} if room >= 36 else None,
            ),
        ]
    verdicts = [res["verdict"] for c in doc["conditions"] for res in c["readings"].values()]
    counts = (
        f"{verdicts.count('holds')} hold, {verdicts.count('fails')} fail, "
        f"{verdicts.count('inconclusive')} inconclusive"
    )
    n_open = verdicts.count("not established")
    items.append(counts + (f", {n_open} not established (a premise does not hold)" if n_open else ""))
    useful = most_useful_text(doc.get("most_useful_change"))
    if useful:
        items.append(useful)
    return render(*items, width=width)
