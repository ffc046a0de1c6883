"""The readable table of ``rnmpc-verify check``: one row per condition, a column per reading.

Renders a :class:`~rnmpc_verify.certify.checklist.Checklist`'s JSON document (so the text and
``--format json`` show the same numbers); computes nothing.
"""

from __future__ import annotations

from typing import Any

__all__ = ["render_check"]

_MARK = {"holds": "HOLDS", "fails": "FAILS", "inconclusive": "INCONCL"}


def _num(v: Any) -> str:
    if v is None:
        return "-"
    if isinstance(v, str):
        return v
    if isinstance(v, bool):
        return str(v)
    if isinstance(v, (int, float)):
        return f"{v:.4g}"
    return str(v)


def _compared(res: dict[str, Any]) -> str:
    """Why the verdict is what it is: the condition's one-line summary (the numbers compared
    where a document carries none)."""
    if res.get("summary"):
        return str(res["summary"])
    ev = res.get("evidence", {})
    vals = res.get("values", {})
    if ev.get("kind") == "closed_form" and "lhs" in ev and not isinstance(ev["lhs"], dict):
        if isinstance(ev["lhs"], list):
            return ", ".join(f"{_num(a)} <= {_num(b)}" for a, b in zip(ev["lhs"], ev["rhs"]))
        return f"{_num(ev['lhs'])} vs {_num(ev['rhs'])}"
    if "problems" in vals:
        return (f"{vals.get('refuted', 0)} refuted, {vals.get('certified', 0)} certified "
                f"of {vals['problems']} ({ev.get('kind', '?')})")
    return ""


def render_check(doc: dict[str, Any], width: int = 100) -> str:
    """The check document as a text table, then each failure's fixes and the terminal choice."""
    readings = doc.get("readings", ["literal", "structural"])
    d = doc["design"]
    lines = [f"rnmpc-verify check: design {d['name']} ({d['source']}); readings: "
             f"{', '.join(readings)}", ""]
    head = f"{'condition':<31} {'eq.':<14}"
    for r in readings:
        head += f" {r:<9} {'margin':>10}"
    lines += [head + "  compared", "-" * min(width + 40, len(head) + 40)]
    for c in doc["conditions"]:
        row = f"{c['id']:<31} {c['equation'][:14]:<14}"
        for r in readings:
            res = c["readings"].get(r)
            if res is None:
                row += f" {'':<9} {'':>10}"
                continue
            row += f" {_MARK.get(res['verdict'], res['verdict']):<9} {_num(res.get('margin')):>10}"
        first = c["readings"].get(readings[0], {})
        row += "  " + _compared(first)
        lines.append(row)
    lines.append("")
    for r in readings:
        tp = doc.get("terminal_parameters", {}).get(r)
        if tp:
            lines.append(f"terminal parameters [{r}]: eps={_num(tp['epsilon'])} "
                         f"eps_f={_num(tp['epsilon_f'])} admissible={tp['admissible']}: "
                         f"{tp['reason']}")
    fixes = []
    for c in doc["conditions"]:
        for r in readings:
            res = c["readings"].get(r)
            if not res or not res.get("fix"):
                continue
            found = [f for f in res["fix"] if f.get("value") is not None]
            if found:
                parts = [f"{f['parameter']} {_num(f.get('from'))} -> {_num(f['value'])}"
                         for f in found]
                fixes.append(f"  {c['id']} [{r}]: " + "; ".join(parts))
            else:
                reasons = {f.get("reason", "") for f in res["fix"]}
                fixes.append(f"  {c['id']} [{r}]: no single-parameter change: "
                             + " | ".join(sorted(reasons))[:200])
    if fixes:
        lines += ["", "what would make it hold (smallest single-parameter change):", *fixes]
    verdicts = [res["verdict"] for c in doc["conditions"] for res in c["readings"].values()]
    lines += ["", f"{verdicts.count('holds')} hold, {verdicts.count('fails')} fail, "
                  f"{verdicts.count('inconclusive')} inconclusive"]
    return "\n".join(lines) + "\n"
