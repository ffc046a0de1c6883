"""The verification report: document model, Markdown, HTML, JSON, and ``rnmpc-verify report``.

The shared :func:`gather` and the patched ``cached_gather`` are in ``conftest.py``.
"""

from __future__ import annotations

import io
import json
import re
from fractions import Fraction
from html import escape as html_escape
from pathlib import Path

import pytest

from rnmpc_verify.cli import main
from rnmpc_verify.report import build
from rnmpc_verify.report.html import render_html
from rnmpc_verify.report.markdown import render_markdown
from rnmpc_verify.settings import FAILS, HOLDS, INCONCLUSIVE

VERDICTS = (HOLDS, FAILS, INCONCLUSIVE)


@pytest.fixture(scope="module")
def doc(results: build.Results) -> dict:
    return build.report_json(
        results,
        figures=[{"path": "figures/comparison.png", "caption": "cap"}],
        generated="2026-01-01T00:00:00+00:00",
    )


@pytest.fixture(scope="module")
def report(doc: dict) -> build.Report:
    return build.build_document(doc)


# --------------------------------------------------------------------------- document model


def test_document_has_every_condition_with_both_readings(
    report: build.Report, results: build.Results
) -> None:
    conds = results.checklist["conditions"]
    assert [c.id for c in report.conditions] == [c["id"] for c in conds]
    assert len(conds) == 13
    for entry, c in zip(report.conditions, conds, strict=True):
        assert [e.reading for e in entry.readings] == ["literal", "structural"]
        for e in entry.readings:
            assert e.verdict == c["readings"][e.reading]["verdict"]
            assert e.verdict in VERDICTS
        assert entry.readings_differ == (len({e.verdict for e in entry.readings}) > 1)
    for reading, h, f, u, ne in report.summary.counts:
        assert h + f + u + ne == 13
        assert h == sum(c["readings"][reading]["verdict"] == HOLDS for c in conds)


def test_document_counterexamples_show_point_and_both_sides(report: build.Report) -> None:
    by = {c.id: c for c in report.conditions}
    lit = by["assumption3.terminal_decrease"].readings[0]
    assert lit.verdict == FAILS and lit.counterexamples
    for x in lit.counterexamples:
        assert {k for k, _, _ in x.point} == {"e_x", "e_z", "e_theta"}
        assert "<= 0" in x.inequality
        assert float(x.lhs) > float(Fraction(x.rhs))  # the violated inequality: lhs > rhs


def test_document_fixes_margins_and_derivations(report: build.Report, results: build.Results) -> None:
    by = {c.id: c for c in report.conditions}
    lit = by["remark3.tightened_sets"].readings[0]
    assert lit.verdict == FAILS
    raw = {f["parameter"]: f for f in results.checklist["conditions"][2]["readings"]["literal"]["fix"]}
    shown = {f.parameter: f for f in lit.fixes}
    assert shown, "a failing closed-form condition has a value that makes it hold"
    for p, f in shown.items():
        assert float(f.value) == pytest.approx(raw[p]["value"], rel=1e-5)
    assert all(params for _, params in lit.no_fix)
    assert float(lit.margin.split()[0]) == pytest.approx(
        results.checklist["conditions"][2]["readings"]["literal"]["margin"], rel=1e-3
    )
    assert any("\\" in f.latex for f in lit.derivation)  # LaTeX, from the checklist
    # remark3's margin is already a ratio of each slack to its own bound (its quantity says so)
    assert lit.margin.endswith("(dimensionless)") and "relative slack" in lit.quantity
    # the values compared, side by side: one cell per reading
    assert all(len(cells) == 2 for _, cells in by["remark3.tightened_sets"].values)


def test_document_comparison(report: build.Report, results: build.Results) -> None:
    cmp = report.comparison
    assert cmp is not None and cmp.controllers == ("rnmpc", "dva")
    first = results.comparisons[0]
    assert [c.claim for c in cmp.claims] == [c.claim for c in first.claims]
    assert [c.verdict for c in cmp.claims] == [c.verdict for c in first.claims]
    rows = dict(cmp.rows)
    assert rows["min clearance [m]"] == tuple(f"{m.min_clearance:.2f}" for m in first.metrics)
    assert report.figures == (build.Figure("figures/comparison.png", "cap"),)


def test_json_round_trips(doc: dict, report: build.Report) -> None:
    text = json.dumps(doc, allow_nan=False)  # strict JSON: no NaN / inf
    back = json.loads(text)
    assert back == doc
    assert build.build_document(back) == report  # the document model rebuilds from report.json
    assert back["report"]["version"] and back["report"]["design"] == "tase2024"
    assert set(back["report"]["timings_s"]) == {"checklist", "recheck", "comparison", "total"}
    rc = back["report"]["recheck"]
    assert rc["failed"] == 0 and rc["verified"] > 0 and not rc["failures"]
    assert report.recheck.startswith(f"{rc['verified']} of ")
    assert ", 0 rejected" in report.recheck
    assert back["checklist"]["conditions"][0]["id"] == "property1.lipschitz"


def test_build_document_rejects_other_json() -> None:
    from rnmpc_verify.errors import RnmpcError

    with pytest.raises(RnmpcError, match="not a report document"):
        build.build_document({"design": {}, "conditions": []})


# --------------------------------------------------------------------------- renderers


def _sections(text: str, ids: list[str], marker: str) -> dict[str, str]:
    """The text of each condition's section, from its heading to the next."""
    starts = [(text.index(marker.format(cid)), cid) for cid in ids]
    starts.sort()
    out = {}
    for (pos, cid), nxt in zip(starts, [p for p, _ in starts[1:]] + [len(text)], strict=True):
        out[cid] = text[pos:nxt]
    return out


def test_markdown_has_every_condition_and_its_verdicts(report: build.Report) -> None:
    md = render_markdown(report)
    ids = [c.id for c in report.conditions]
    secs = _sections(md, ids, "</a>`{}`")
    for c in report.conditions:
        row = re.search(r"\| \[`" + re.escape(c.id) + r"`\].*", md)
        assert row, c.id
        assert re.findall(r"\*\*(holds|fails|inconclusive)\*\*", row.group(0)) == [
            e.verdict for e in c.readings
        ]
        verdict_line = re.search(r"\| verdict \|(.*)", secs[c.id])
        assert verdict_line, c.id
        assert re.findall(r"\*\*(\w+)\*\*", verdict_line.group(1)) == [e.verdict for e in c.readings]
    assert "## Closed loop: RNMPC vs DVA" in md and "](figures/comparison.png)" in md


def test_html_has_every_condition_and_its_verdicts_and_no_network(report: build.Report) -> None:
    html = render_html(report, {"figures/comparison.png": b"\x89PNG fake"})
    ids = [c.id for c in report.conditions]
    for c in report.conditions:
        sec = html[html.index(f'<section class="cond" id="{c.anchor}">') :]
        sec = sec[: sec.index("</section>")]
        # the id may break after its dots and underscores only
        assert f"<code>{c.id.replace('.', '.<wbr>').replace('_', '_<wbr>')}</code>" in sec
        got = re.findall(r'<h4>([\w ]+?) <span class="v v-(\w+)">', sec)
        if c.readings_same:  # one card for both readings, as each would read the same
            assert got == [("both readings", c.readings[0].verdict)]
        else:
            assert got == [(e.reading, e.verdict) for e in c.readings]
    assert len(ids) == 13
    assert 'src="data:image/png;base64,' in html
    # nothing is loaded from the network: no external src/href/import/url()
    assert not re.search(r'(src|href)\s*=\s*"(https?:)?//', html)
    assert "@import" not in html and not re.search(r"url\(\s*['\"]?(https?:)?//", html)
    assert "<script" not in html


def test_html_escapes_text(report: build.Report) -> None:
    html = render_html(report)
    # inequalities contain "<=": they must arrive escaped, not as tags
    assert "&lt;=" in html
    assert 'src="figures/comparison.png"' in html  # no bytes given: referenced relatively


# --------------------------------------------------------------------------- CLI


def _run(argv: list[str]) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    code = main(argv, out=out, err=err)
    return code, out.getvalue(), err.getvalue()


def test_cli_writes_every_file(
    tmp_path: Path, cached_gather: list[dict], capsys: pytest.CaptureFixture[str]
) -> None:
    from rnmpc_verify.kernel import recheck_path

    d = tmp_path / "rep"
    code, out, err = _run(["report", "-o", str(d), "--budget", "0.5"])
    assert code == 0, err
    assert cached_gather == [{"sim": True, "budget_s": 0.5, "seeds": 1}]
    for name in ("report.html", "report.md", "report.json", "evidence.json", "figures/comparison.png"):
        assert (d / name).is_file() and (d / name).stat().st_size > 0, name
    assert (d / "figures/comparison.png").read_bytes()[:4] == b"\x89PNG"
    assert "data:image/png;base64," in (d / "report.html").read_text()
    doc = json.loads((d / "report.json").read_text())
    assert json.loads((d / "evidence.json").read_text()) == doc["checklist"]
    assert build.build_document(doc).summary.headline in out
    assert "wrote" in out and str(d / "report.html") in out
    assert "checking the conditions: done" in capsys.readouterr().err  # rich progress, stderr
    bound = recheck_path(d / "evidence.json")  # `rnmpc-verify recheck` agrees with the report
    assert doc["report"]["recheck"] == build.bound_recheck(doc["checklist"])
    assert bound.lines and not any(x.status == "rejected" for x in bound.lines)
    assert [p.name for p in tmp_path.iterdir()] == ["rep"]  # no temporary directory left beside


def test_cli_no_sim_replaces_previous_report(tmp_path: Path, cached_gather: list[dict]) -> None:
    d = tmp_path / "rep"
    assert _run(["report", "-o", str(d)])[0] == 0
    code, _, err = _run(["report", "-o", str(d), "--no-sim"])
    assert code == 0, err
    assert cached_gather[-1]["sim"] is False
    assert not (d / "figures").exists()  # the old report is gone, not merged
    assert json.loads((d / "report.json").read_text())["comparison"] is None
    assert "Not run." in (d / "report.md").read_text()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rep"]


def test_cli_failure_leaves_previous_report_untouched(
    tmp_path: Path, cached_gather: list[dict], monkeypatch: pytest.MonkeyPatch
) -> None:
    d = tmp_path / "rep"
    assert _run(["report", "-o", str(d)])[0] == 0
    before = {p.relative_to(d): p.read_bytes() for p in d.rglob("*") if p.is_file()}

    def boom(doc):  # noqa: ANN001, ANN202
        raise RuntimeError("builder exploded")

    monkeypatch.setattr(build, "build_document", boom)
    code, out, err = _run(["report", "-o", str(d)])
    assert code == 3
    assert err.count("\n") == 1 and "builder exploded" in err and "Traceback" not in err
    after = {p.relative_to(d): p.read_bytes() for p in d.rglob("*") if p.is_file()}
    assert after == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rep"]  # the partial directory is removed


def test_cli_refuses_a_directory_that_is_not_a_report(tmp_path: Path, cached_gather: list[dict]) -> None:
    d = tmp_path / "mine"
    d.mkdir()
    (d / "notes.txt").write_text("keep me")
    code, _, err = _run(["report", "-o", str(d)])
    assert code == 2 and "not replaced" in err and err.count("\n") == 1
    assert (d / "notes.txt").read_text() == "keep me" and cached_gather == []


def test_cli_refuses_the_current_directory(
    tmp_path: Path, cached_gather: list[dict], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    code, _, err = _run(["report", "-o", "."])
    assert code == 2 and "subdirectory" in err
    assert list(tmp_path.iterdir()) == [] and cached_gather == []


@pytest.mark.parametrize(
    "argv, msg",
    [
        (["--budget", "0"], "--budget must be > 0"),
        (["--budget", "nan"], "--budget must be a finite number"),
        (["--seeds", "0"], "--seeds must lie in 1..1000"),
    ],
)
def test_cli_bad_options_exit_2(tmp_path: Path, cached_gather: list[dict], argv: list[str], msg: str) -> None:
    code, _, err = _run(["report", "-o", str(tmp_path / "r"), *argv])
    assert code == 2 and msg in err
    assert not (tmp_path / "r").exists()


def test_cli_bad_design_file_exit_2(tmp_path: Path) -> None:
    code, _, err = _run(["report", str(tmp_path / "missing.toml"), "-o", str(tmp_path / "r")])
    assert code == 2 and "design error" in err
    assert not (tmp_path / "r").exists()


# --------------------------------------------------------------------------- at a glance


def _with(doc: dict, cid: str, **changes) -> dict:  # noqa: ANN003
    """A deep copy of ``doc`` with condition ``cid`` changed (keys as the registry adds them)."""
    new = json.loads(json.dumps(doc))
    for c in new["checklist"]["conditions"]:
        if c["id"] == cid:
            for k, v in changes.items():
                if k == "readings":
                    for r in c["readings"].values():
                        r.update(v)
                else:
                    c[k] = v
    return new


def test_summary_why_column_from_each_condition(doc: dict) -> None:
    new = _with(doc, "eq33.horizon", readings={"summary": "N = 5 <= 5.97 steps fit in the sonar range"})
    rep = build.build_document(new)
    row = next(r for r in rep.summary.rows if r.id == "eq33.horizon")
    assert row.why == "N = 5 <= 5.97 steps fit in the sonar range"
    html, md = render_html(rep), render_markdown(rep)
    assert '<td class="why">N = 5 &lt;= 5.97 steps fit in the sonar range' in html
    assert re.search(r"\| \[`eq33\.horizon`\].*\| N = 5 <= 5\.97 steps fit in the sonar range \|", md)
    # before the registry's summaries land, every row still has a why (the numbers compared)
    assert all(r.why for r in build.build_document(doc).summary.rows)


def test_no_design_can_is_flagged_with_its_reason(doc: dict, report: build.Report) -> None:
    reason = "the e_z^2 coefficient of (20) is Q[1][1] > 0 for every design"
    new = _with(
        doc,
        "assumption3.terminal_decrease",
        no_design_can={"reason": reason, "obligation": "proofs/assumption3.py::ez_term"},
    )
    rep = build.build_document(new)
    c = next(c for c in rep.conditions if c.id == "assumption3.terminal_decrease")
    assert c.no_design_can == reason and c.obligation.endswith("ez_term")
    html = render_html(rep)
    sec = html[html.index(f'id="{c.anchor}"') :]
    card = sec[: sec.index("</section>")]
    assert "no design can satisfy it" in card and html_escape(reason) in card
    row = next(r for r in rep.summary.rows if r.id == c.id)
    assert row.no_design_can == reason and "no design can" in render_markdown(rep)
    # flagged exactly where the checklist says so (absent or null: no flag; the report never
    # claims it on its own)
    said = {c["id"] for c in doc["checklist"]["conditions"] if c.get("no_design_can")}
    assert {c.id for c in report.conditions if c.no_design_can} == said
    cleared = json.loads(json.dumps(doc))
    for c in cleared["checklist"]["conditions"]:
        c["no_design_can"] = None
    rep = build.build_document(cleared)
    assert not any(c.no_design_can for c in rep.conditions)
    assert "no design can satisfy it" not in render_html(rep).split('<h2 id="conditions">')[1]


def test_margins_relative_absolute_and_tight(doc: dict, report: build.Report) -> None:
    by = {c.id: c for c in report.conditions}
    raw = {c["id"]: c["readings"]["literal"] for c in doc["checklist"]["conditions"]}
    # each relative figure divides by the bound its condition names, in the margin's own unit
    for cid, bound, of in (
        ("eq33.horizon", "n_max", "n_max = "),
        ("theorem3.iss_region", "rhs", "the bound "),
    ):
        e, res = by[cid].readings[0], raw[cid]
        b = res["values"][bound] if bound in res["values"] else res["evidence"][bound]
        ratio = res["margin"] / abs(b)
        unit = {"eq33.horizon": "steps", "theorem3.iss_region": "m"}[cid]
        tail = f"{of}{b:.4g} {unit}"
        want = f"{ratio:+.3g} x {tail}" if abs(ratio) >= 10 else f"{100 * ratio:+.3g}% of {tail}"
        assert e.relative == want and e.margin == f"{res['margin']:+.4g} {unit}", cid
    assert by["theorem3.iss_region"].readings[0].relative.endswith("x the bound 5 m")  # -4.3e3 x
    assert by["eq33.horizon"].readings[0].relative.endswith("% of n_max = 5.97 steps")
    th3 = by["theorem3.iss_region"].readings[0]
    # a margin of exactly 0 is marked tight, nowhere else
    tight = [(c.id, e.reading) for c in report.conditions for e in c.readings if e.tight]
    zero = [
        (c["id"], r)
        for c in doc["checklist"]["conditions"]
        for r, v in c["readings"].items()
        if v.get("margin") == 0
    ]
    assert tight == zero and zero, "the preset has tight margins (Lemma 1, structural Property 1)"
    html = render_html(report)
    assert html.count('<span class="tight">tight</span>') >= 2 * len(zero)
    row = next(r for r in report.summary.rows if r.id == "theorem3.iss_region")
    assert "x the bound" in row.margins[0] and f"({th3.margin})" in row.margins[0]


def test_no_condition_prints_a_unitless_margin(doc: dict, report: build.Report) -> None:
    """Every margin in the JSON has its condition's unit and quantity; the terminal, the
    Markdown and the HTML print the unit after it (dimensionless ones say so), in decimals."""
    from rnmpc_verify.report.console import render_check
    from rnmpc_verify.theory.units import UNITS, unit_label

    raw = {c["id"]: c["readings"] for c in doc["checklist"]["conditions"]}
    for cid, rs in raw.items():
        for r, res in rs.items():
            if res["margin"] is not None:
                assert res["margin_unit"] in UNITS and res["margin_quantity"], (cid, r)
    for c in report.conditions:
        for e in c.readings:
            res = raw[c.id][e.reading]
            if res["margin"] is None:
                continue
            assert e.margin.endswith(unit_label(res["margin_unit"])), (c.id, e.reading, e.margin)
            assert e.quantity == res["margin_quantity"]
            assert "/" not in e.margin.split(" ")[0] and len(e.margin) < 60, e.margin  # no rationals
    text = render_check(doc["checklist"], width=200)
    md = render_markdown(report)
    # exact rationals and long digit strings stay in the JSON (MathML aside: it is the formulas)
    page = re.sub(r"<math.*?</math>", "", render_html(report), flags=re.S)
    for out in (text, md, page):
        assert not re.search(r"[1-9]\d{8,}", out), re.search(r".{60}[1-9]\d{8,}.{20}", out)
    for c in report.conditions:
        for e in c.readings:
            if raw[c.id][e.reading]["margin"] is not None:
                assert e.margin in md, (c.id, e.margin)
    assert "(dimensionless)" in text and " steps" in text and " rad" in text
    assert "measured on" in md and "measured on" in render_html(report)


def test_formulas_are_mathml(report: build.Report, doc: dict) -> None:
    assert doc["formulas"], "the derivations' MathML travels in report.json"
    html = render_html(report)
    n = sum(1 for c in report.conditions for e in c.readings for f in e.derivation if f.mathml)
    assert n > 0 and html.count('<math xmlns="http://www.w3.org/1998/Math/MathML"') >= n
    assert "<mfrac>" in html


def test_counterexamples_simplified_in_decimals_with_exact_point(report: build.Report) -> None:
    by = {c.id: c for c in report.conditions}
    xs = [x for e in by["assumption3.terminal_decrease"].readings for x in e.counterexamples]
    assert xs
    for x in xs:
        assert not re.search(r"\d{5,}/\d{5,}", x.inequality), x.inequality  # decimals
        assert x.inequality_mathml.startswith("<math")
        assert re.search(r"\d/\d|^0$|^-?\d+$", " ".join(exact for _, _, exact in x.point))  # exact
        for _, dec, exact in x.point:
            assert float(dec) == pytest.approx(float(Fraction(exact or dec)), rel=1e-5, abs=1e-12)


def test_claims_read_as_claims(report: build.Report) -> None:
    cmp = report.comparison
    assert cmp is not None
    for c in cmp.claims:
        assert c.sentence.startswith("the paper says ") and "does not" not in c.sentence
        assert c.outcome in ("confirmed", "refuted", "not decided") and c.outcome in c.sentence
    dva = next(c for c in cmp.claims if c.claim.startswith("dva"))
    assert "the DVA loses clearance" in dva.sentence and " m " in dva.sentence + " "


def test_report_document_is_versioned(doc: dict) -> None:
    from rnmpc_verify.documents.report import REPORT_SCHEMA_VERSION, ReportDocument
    from rnmpc_verify.errors import RnmpcError

    assert doc["schema_version"] == REPORT_SCHEMA_VERSION
    assert ReportDocument.model_validate(doc).schema_version == REPORT_SCHEMA_VERSION
    assert "schema_version" in ReportDocument.model_json_schema()["properties"]
    old = dict(doc, schema_version="rnmpc-verify-report/1")
    with pytest.raises(RnmpcError, match="schema_version"):
        build.build_document(old)
    with pytest.raises(RnmpcError, match="not a report document"):
        build.build_document(dict(doc, surprise=1))


def test_formulas_from_a_file_cannot_inject_markup(doc: dict) -> None:
    cid = doc["checklist"]["conditions"][1]["id"]
    new = json.loads(json.dumps(doc))
    new["formulas"] = {cid: {"literal": {"radius": "<math><mi>x</mi></math><script>alert(1)</script>"}}}
    html = render_html(build.build_document(new))
    assert "<script" not in html


def test_report_recheck_is_the_bound_recheck(doc: dict) -> None:
    """The report's counts are the kernel's bound re-check of the very check document it writes:
    every claim rebuilt from the design, none rejected, and they add up to the kernel's lines."""
    from rnmpc_verify.kernel import VERIFIED, recheck_check_document

    rep = recheck_check_document(doc["checklist"])
    rc = doc["report"]["recheck"]
    assert rc["failed"] == 0 and not rc["failures"]
    assert rc["verified"] == sum(x.status == VERIFIED for x in rep.lines) > 0
    assert rc["verified"] + rc["skipped"] == len(rep.lines)
    # an unverified claim is one the document itself leaves inconclusive, never a proved one
    by = {
        (c["id"], r): rd["verdict"] for c in doc["checklist"]["conditions"] for r, rd in c["readings"].items()
    }
    for x in rep.lines:
        if x.status != VERIFIED:
            assert by.get((x.condition, x.reading)) == "inconclusive", x


def test_tampered_check_document_is_reported_rejected(doc: dict) -> None:
    """A check document whose claim no longer matches its design (a proof of something else) is
    counted as a rejection by the same function, and the report says so."""
    import copy

    bad = copy.deepcopy(doc["checklist"])
    first = next(
        c for c in bad["conditions"] if any(rd["verdict"] == "holds" for rd in c["readings"].values())
    )
    reading = next(r for r, rd in first["readings"].items() if rd["verdict"] == "holds")
    first["readings"][reading]["margin"] = 1e6  # claims far more room than proved
    rc = build.bound_recheck(bad)
    assert rc["failed"] >= 1 and any(first["id"] in f for f in rc["failures"])
    tampered = copy.deepcopy(doc)
    tampered["checklist"], tampered["report"]["recheck"] = bad, rc
    shown = build.build_document(tampered)
    assert f", {rc['failed']} rejected" in shown.recheck and shown.recheck_failures
    # a document the kernel refuses outright is a rejection too, never a crash
    refused = build.bound_recheck({"conditions": []})
    assert refused["failed"] == 1 and refused["verified"] == 0
    # a design edited under the document's claims: the hash no longer binds them
    moved = copy.deepcopy(doc["checklist"])
    moved["design_sha256"] = "0" * 64
    assert build.bound_recheck(moved)["failed"] >= 1 and build.bound_recheck(moved)["verified"] == 0
