"""The report's proof section: every step of the proofs of Theorems 1-3 (and the results they
use) as checked exactly by :func:`rnmpc_verify.obligations.run_proofs` -- the run that
``rnmpc-verify prove`` prints -- rendered as Markdown and as self-contained HTML."""

from __future__ import annotations

import html

from ..obligations import ObligationResult, ProofRun

__all__ = ["render_markdown", "render_html"]

TITLE = "Proofs, step by step"
#: the verdict badge (the report's .v classes) of a step's status
_BADGE = {"held": "v-holds", "fails": "v-fails"}


def _intro(run: ProofRun) -> str:
    n = len(run.results)
    held = sum(r.status == "held" for r in run.results)
    tail = "every step holds" if run.holds else f"failing: {', '.join(run.failing)}"
    return (
        f"{held} of {n} steps hold (each checked exactly from its premises: sympy identities "
        f"reduced to 0, rational or arb inequalities); {tail}. The same run as `rnmpc-verify prove`."
    )


#: the heading of the paper's steps for a design that does not claim them (path following)
NOT_CLAIMED = "Not claimed by this design: the paper's Theorems 1-3 (listed, never counted)"


def _groups(run: ProofRun) -> list[tuple[str, str, tuple[ObligationResult, ...]]]:
    """(level, title, steps) per table: the claimed sections, then the steps not claimed."""
    out = [("###", t, rs) for t, rs in run.by_theorem().items() if rs]
    extra = [("####", t, rs) for t, rs in run.not_claimed_by_theorem().items() if rs]
    return out + ([("###", NOT_CLAIMED, ())] + extra if extra else [])


def render_markdown(run: ProofRun) -> str:
    """A Markdown section: one table per theorem, status, reason and missing premise per step."""
    out = [f"\n## {TITLE}\n", _intro(run) + "\n"]
    for level, theorem, results in _groups(run):
        out.append(f"\n{level} {theorem}\n")
        if not results:
            continue
        out += ["| step | equation | status | reason | missing premise |", "|---|---|---|---|---|"]
        for r in results:
            cells = [r.id, r.equation, r.status, r.reason, r.missing_premise or ""]
            out.append("| " + " | ".join(c.replace("|", "\\|").replace("\n", " ") for c in cells) + " |")
    return "\n".join(out) + "\n"


def render_html(run: ProofRun) -> str:
    """The same section as HTML; wide tables scroll inside their own box."""
    e = html.escape
    parts = [f'<section id="proofs"><h2>{e(TITLE)}</h2><p>{e(_intro(run))}</p>']
    for level, theorem, results in _groups(run):
        tag = "h3" if level == "###" else "h4"
        if not results:
            parts.append(f"<{tag}>{e(theorem)}</{tag}>")
            continue
        rows = "".join(
            f"<tr><td><code>{e(r.id)}</code></td><td>{e(r.equation)}</td>"
            f'<td class="{e(r.status.replace(" ", "-"))}">'
            f'<span class="v {_BADGE.get(r.status, "v-inconclusive")}">{e(r.status)}</span></td>'
            f"<td>{e(r.reason)}</td>"
            f"<td>{e(r.missing_premise or '')}</td></tr>"
            for r in results
        )
        parts.append(
            f'<{tag}>{e(theorem)}</{tag}><div style="overflow-x:auto"><table><thead><tr><th>step</th>'
            f"<th>equation</th><th>status</th><th>reason</th><th>missing premise</th></tr></thead>"
            f"<tbody>{rows}</tbody></table></div>"
        )
    return "".join(parts) + "</section>"
