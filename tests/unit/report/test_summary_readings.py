"""The summary table and headline count each reading over the conditions posed in it, and show
each condition's verdict under its own reading, found by name. A path-following condition is posed
in the structural reading alone; by position, its structural verdict was shown (and counted) under
"literal", and the repaired preset, every condition holding, was headed "not established: 7 of 7
hold in the literal reading; 1 of 7 in the structural"."""

from __future__ import annotations

import copy
import json
from pathlib import Path

from rnmpc_verify.report.markdown import render_markdown
from rnmpc_verify.report.sections import NOT_POSED, build_document

REPORT = Path(__file__).resolve().parents[3] / "reports" / "tase2024" / "report.json"


def _doc_with_one_condition_structural_only() -> tuple[dict, str, str]:
    doc = json.loads(REPORT.read_text("utf-8"))
    doc = copy.deepcopy(doc)
    conds = doc["checklist"]["conditions"]
    # a condition whose two readings differ, so that a shift shows
    c = next(c for c in conds if c["readings"]["literal"]["verdict"] != c["readings"]["structural"]["verdict"])
    kept = c["readings"]["structural"]["verdict"]
    del c["readings"]["literal"]
    return doc, c["id"], kept


def test_a_condition_is_shown_under_its_own_reading_and_not_posed_under_the_other() -> None:
    doc, cid, kept = _doc_with_one_condition_structural_only()
    rep = build_document(doc)
    assert rep.summary.readings == ("literal", "structural")
    row = next(r for r in rep.summary.rows if r.id == cid)
    assert row.verdicts == (NOT_POSED, kept)
    assert row.margins[0] == "" and row.tight[0] is False
    md = render_markdown(rep)
    line = next(ln for ln in md.splitlines() if ln.startswith(f"| [`{cid}`]"))
    assert line.count(" | ") == next(ln for ln in md.splitlines() if ln.startswith("| condition |")).count(" | ")


def test_each_reading_counts_the_conditions_posed_in_it() -> None:
    doc, cid, kept = _doc_with_one_condition_structural_only()
    full = build_document(json.loads(REPORT.read_text("utf-8")))
    rep = build_document(doc)
    n = len(doc["checklist"]["conditions"])
    lit, struct = rep.summary.counts
    assert sum(lit[1:]) == n - 1 and sum(struct[1:]) == n
    assert struct == full.summary.counts[1]
    assert f"of {n - 1} hold in the literal reading" in rep.summary.headline
    assert f"of {n} hold in the structural reading" in rep.summary.headline


def test_every_condition_holding_where_it_is_posed_is_every_condition_holding() -> None:
    doc = json.loads(REPORT.read_text("utf-8"))
    conds = doc["checklist"]["conditions"]
    for i, c in enumerate(conds):
        for r in c["readings"].values():
            r["verdict"] = "holds"
        if i % 2:
            del c["readings"]["literal"]
    rep = build_document(doc)
    assert rep.summary.all_hold
    assert rep.summary.headline.startswith("Every condition holds in every reading")


def test_the_headline_names_whose_guarantees_are_not_established() -> None:
    doc = json.loads(REPORT.read_text("utf-8"))
    assert build_document(doc).summary.headline.startswith("The paper's guarantees are not established")
    doc["checklist"]["design"]["formulation"] = {"kind": "path_following"}
    assert build_document(doc).summary.headline.startswith(
        "The path-following chain's guarantees are not established"
    )
