"""The report's layout: a card the two readings share is shown once ("both readings"), the
summary carries a narrow form (one verdict column per reading, margin and why inside the cells)
and the most useful change, condition ids break only after a dot or an underscore, and every
step of the proof tables has a verdict badge."""

from __future__ import annotations

import copy
import re

import pytest

from rnmpc_verify.report import build
from rnmpc_verify.report.html import render_html
from rnmpc_verify.report.markdown import render_markdown


@pytest.fixture(scope="module")
def doc(results: build.Results) -> dict:
    return build.report_json(results, figures=[], generated="2026-01-01T00:00:00+00:00")


def _shared(doc: dict, cid: str) -> dict:
    """``doc`` with the structural reading of ``cid`` made the literal one."""
    out = copy.deepcopy(doc)
    for c in out["checklist"]["conditions"]:
        if c["id"] == cid:
            c["readings"]["structural"] = copy.deepcopy(c["readings"]["literal"])
    f = out.get("formulas", {}).get(cid)
    if f and "literal" in f:
        f["structural"] = copy.deepcopy(f["literal"])
    return out


def test_a_card_both_readings_share_is_shown_once(doc: dict) -> None:
    cid = "lemma2.cost_bounds"
    rep = build.build_document(_shared(doc, cid))
    entry = next(c for c in rep.conditions if c.id == cid)
    assert entry.readings_same
    assert not any(c.readings_same for c in build.build_document(doc).conditions if c.readings_differ)
    page = render_html(rep)
    card = page[page.index(f'id="{entry.anchor}"') :]
    card = card[: card.index("</section>")]
    assert card.count('<div class="side">') == 1 and "both readings" in card
    assert "both readings" in render_markdown(rep) or not entry.readings[0].derivation


def test_the_summary_has_its_narrow_form_and_breakable_ids(doc: dict) -> None:
    rep = build.build_document(doc)
    page = render_html(rep)
    summary = page[
        page.index('<table class="summary">') : page.index("</table>", page.index('<table class="summary">'))
    ]
    rows = len(rep.summary.rows)
    assert summary.count('class="narrow-why"') == rows
    assert summary.count('class="narrow-margin"') == rows * len(rep.summary.readings)
    assert "@media (max-width: 600px)" in page
    assert "theorem2.<wbr>recursive_<wbr>feasibility" in summary
    assert not re.search(r"recursi<wbr>", summary)


def test_the_summary_carries_the_most_useful_change(doc: dict) -> None:
    d = copy.deepcopy(doc)
    d["checklist"]["most_useful_change"] = {
        "parameter": None,
        "advice": "repair",
        "failing": 3,
        "reason": "no single-parameter change inside the practical ranges ...; use 'rnmpc-verify repair'",
    }
    rep = build.build_document(d)
    assert rep.summary.most_useful.startswith("Most useful change: none inside the practical ranges")
    assert rep.summary.most_useful in render_html(rep).replace("&#39;", "'")
    assert rep.summary.most_useful in render_markdown(rep)


def test_every_proof_step_has_a_badge() -> None:
    from rnmpc_verify import load_preset
    from rnmpc_verify.obligations import run_proofs
    from rnmpc_verify.report import proofs

    run = run_proofs(load_preset())
    page = proofs.render_html(run)
    steps = page.count("<tr><td><code>")
    assert steps == len(run.results) > 0
    assert page.count('<span class="v v-') == steps
    assert page.count('class="v v-holds"') == sum(r.status == "held" for r in run.results)


def test_a_collision_and_a_missed_deadline_are_lines_of_the_report(doc: dict) -> None:
    """A run of the closed-loop section that collides says "collision" in its outcome line, and a
    controller call slower than dt is a line of the report (a measured wall time, beside the
    outcome), in the document model, the HTML and the Markdown."""
    bad = copy.deepcopy(doc)
    m = bad["comparison"]["runs"][0]["metrics"]["rnmpc"]
    m.update(min_clearance=-0.152, end_reason="collision", completion_time=None)
    m["solver"]["deadline_misses"] = 3
    report = build.build_document(bad)
    line = next(o for o in report.comparison.outcomes if o.startswith("rnmpc:"))
    assert "collision: min clearance -0.152 m < 0" in line and "below d_min" in line
    assert f"missed the control deadline at 3 of {m['solver']['calls']} controller calls" in line
    for page in (render_html(report), render_markdown(report)):
        assert "collision: min clearance -0.152 m" in page and "missed the control deadline at 3" in page
    # the unchanged run names neither
    ok = next(o for o in build.build_document(doc).comparison.outcomes if o.startswith("rnmpc:"))
    assert "collision" not in ok


def test_a_proved_card_never_says_its_evidence_is_sampled(doc: dict) -> None:
    """The legend says "holds: proved". A holds whose aggregate evidence kind is "sampled" (a
    problem only searched stays open beside the certified claims that prove it, as in
    pathfollow.terminal_ingredients) names the certified claims, in the HTML and Markdown cards;
    an open ("inconclusive") reading keeps the word."""
    d = copy.deepcopy(doc)
    c = next(c for c in d["checklist"]["conditions"] if c["id"] == "eq21.terminal_gains")
    c["readings"]["literal"]["evidence"]["kind"] = "sampled"  # holds, its aggregate kind "sampled"
    c["readings"]["structural"] = {
        **c["readings"]["structural"],
        "verdict": "inconclusive",
        "claim": "inconclusive",
    }
    c["readings"]["structural"]["evidence"] = {**c["readings"]["structural"]["evidence"], "kind": "sampled"}
    report = build.build_document(d)
    card = next(x for x in report.conditions if x.id == "eq21.terminal_gains")
    lit, struct = (e.evidence_kind for e in card.readings)
    assert lit.startswith("certified claims") and "sampled" not in lit
    assert struct == "sampled"
    assert "| evidence | certified claims" in render_markdown(report)
    assert "<td>certified claims" in render_html(report)
