"""``rnmpc-verify prove`` on a path-following design: the chain terminal ingredients -> recursive
feasibility -> ISS -> leg switch -> progress -> terrain decides, each step the condition's own
result with the steps it rests on; a proved claim over a step not held is never held; the paper's
Theorems 1-3 are listed apart, not claimed, and never decide the exit code."""

from __future__ import annotations

import io
import json
from pathlib import Path

import pytest

from rnmpc_verify import load_preset
from rnmpc_verify.certify.results import Checklist, Condition
from rnmpc_verify.cli import main
from rnmpc_verify.obligations import FAILS, HELD, NOT_ESTABLISHED, REGISTRY, run_proofs
from rnmpc_verify.pathfollow.registered import CHAIN
from rnmpc_verify.pathfollow.repair import to_toml
from rnmpc_verify.settings import FAILS as VERDICT_FAILS
from rnmpc_verify.settings import HOLDS, INCONCLUSIVE
from rnmpc_verify.theory.common import ReadingResult

REPAIRED = Path(__file__).parents[1] / "rnmpc_verify" / "presets" / "tase2024_repaired.toml"
IDS = (
    "pathfollow.terminal_ingredients",
    "pathfollow.recursive_feasibility",
    "pathfollow.iss",
    "pathfollow.leg_switch",
    "pathfollow.progress",
    "pathfollow.terrain_clearance",
)


def _pf():  # noqa: ANN202
    return load_preset().replace("formulation.kind", "path_following").replace("formulation.corridor", 35.0)


def _checklist(design, own: dict[str, str]) -> Checklist:  # noqa: ANN001
    """A checklist of the chain whose own claims have the verdicts ``own`` (default holds), each
    a closed form with an exact margin (what the chain reads: verdict, summary, evidence)."""
    conds = []
    for c in CHAIN:
        v = own.get(c.id, HOLDS)
        res = ReadingResult(
            v,
            {"legs": [], "arrival_times_s": [40.0]},
            1.0 if v == HOLDS else None,
            {"kind": "closed_form", "inequality": "a <= b", "lhs": 0.0, "rhs": 1.0},
            margin_found=2.0 if v == HOLDS else None,
            margin_unit="m",
        )
        conds.append(Condition(c, {"structural": res}))
    return Checklist(design, ("structural",), tuple(conds))


def test_the_chain_is_the_path_following_conditions_in_order() -> None:
    assert tuple(c.id for c in CHAIN) == IDS
    for i, c in enumerate(CHAIN):  # each step rests on earlier steps only
        assert set(c.depends_on) <= set(IDS[:i]), c.id


def test_every_step_held_exits_0_whatever_the_paper_steps_say() -> None:
    d = _pf()
    run = run_proofs(d, checklist=_checklist(d, {}))
    assert [r.id for r in run.results] == list(IDS)
    assert all(r.status == HELD for r in run.results) and run.exit_code == 0
    # the paper's steps are checked and listed apart: some fail for these numbers, none counts
    assert {r.id for r in run.not_claimed} == set(REGISTRY)
    assert any(r.status == FAILS for r in run.not_claimed) and not run.failing
    ti = run.result("pathfollow.terminal_ingredients")
    assert dict(ti.evidence)["margin"].startswith("[certified, found] = [1, 2] m")
    assert dict(run.result("pathfollow.terrain_clearance").rests_on) == {
        "pathfollow.iss": HELD,
        "pathfollow.leg_switch": HELD,
        "pathfollow.progress": HELD,
    }


def test_a_proved_claim_over_an_undecided_step_is_not_established() -> None:
    """The leg switch undecided: progress and terrain prove their own claims, but rest on it."""
    d = _pf()
    run = run_proofs(d, checklist=_checklist(d, {"pathfollow.leg_switch": INCONCLUSIVE}))
    st = {r.id: r.status for r in run.results}
    assert st == {
        **dict.fromkeys(IDS[:3], HELD),
        "pathfollow.leg_switch": NOT_ESTABLISHED,
        "pathfollow.progress": NOT_ESTABLISHED,
        "pathfollow.terrain_clearance": NOT_ESTABLISHED,
    }
    prog = run.result("pathfollow.progress")
    assert "rests on pathfollow.leg_switch, which is not_established" in prog.reason
    assert prog.missing_premise == "pathfollow.leg_switch held"
    assert run.exit_code == 1


def test_a_refuted_step_fails_and_everything_above_it_is_not_established() -> None:
    d = _pf()
    run = run_proofs(d, checklist=_checklist(d, {"pathfollow.recursive_feasibility": VERDICT_FAILS}))
    st = [r.status for r in run.results]
    assert st == [HELD, FAILS, *[NOT_ESTABLISHED] * 4]
    assert run.failing == ("pathfollow.recursive_feasibility",) and run.exit_code == 1
    doc = json.loads(json.dumps(run.to_dict()))
    assert doc["formulation"] == "path_following" and doc["holds"] is False
    assert [s["id"] for s in doc["steps"]] == list(IDS) and len(doc["not_claimed"]) == len(REGISTRY)
    assert doc["steps"][2]["rests_on"] == {"pathfollow.recursive_feasibility": FAILS}


def test_prove_cli_on_a_cheap_path_following_design(tmp_path, monkeypatch) -> None:  # noqa: ANN001
    """Every for-all claim left undecided (an engine that decides nothing): the chain is listed
    in order, no step held over a step that is not, exit 1; the paper's steps follow, apart."""
    import rnmpc_verify.certify.checklist as checklist
    from rnmpc_verify.certify import UNDECIDED, Decision

    def undecided(problem, budget_s=5.0, progress=None):  # noqa: ANN001, ANN202
        return Decision(status=UNDECIDED, method="test", evidence={"kind": "sampled", "method": "test"})

    monkeypatch.setattr(checklist, "decide", undecided)
    d = _pf().replace("mission.waypoints", [[1600.0, 1300.0], [3000.0, 1300.0]])
    f = tmp_path / "pf.toml"
    f.write_text(to_toml(d.raw))
    out, err = io.StringIO(), io.StringIO()
    assert main(["prove", str(f)], out=out, err=err) == 1
    text = out.getvalue()
    assert "Path following chain: not proved" in text
    pos = [text.index(f" {cid}  ") for cid in IDS]
    assert pos == sorted(pos)
    not_claimed = text.index("Not claimed by this design")
    assert max(pos) < not_claimed and all(f" {oid} " in text[not_claimed:] for oid in REGISTRY)
    for line in text[:not_claimed].splitlines():
        assert not line.lstrip().startswith(HELD + " "), line  # nothing decided: nothing held
    assert "not established: pathfollow.terminal_ingredients" in text.strip().splitlines()[-1]


@pytest.mark.slow
def test_prove_the_repaired_preset_holds_every_step_of_the_chain() -> None:
    """The issue's "done when": the chain listed, every step held, exit 0 (minutes: the leg
    switch's claims are decided as check decides them)."""
    out, err = io.StringIO(), io.StringIO()
    assert main(["prove", str(REPAIRED)], out=out, err=err) == 0, out.getvalue()
    text = out.getvalue()
    assert "Path following chain: every step holds" in text
    lines = text.splitlines()
    steps = [i for i, x in enumerate(lines) if any(x.endswith(f"{cid}  ") or f" {cid}  " in x for cid in IDS)]
    assert [lines[i].split()[:2] for i in steps[:6]] == [[HELD, cid] for cid in IDS]
    for i in steps[:6]:  # each step says what proved it
        assert lines[i + 1].strip().startswith(("rests on:", "proof:")), lines[i : i + 3]
    assert text.strip().splitlines()[-1] == "6 of 6 steps of the chain hold"


def test_the_reports_proof_section_shows_the_chain_and_the_paper_steps_apart() -> None:
    """The report's section for a path-following design: the chain's table counted in its intro,
    the paper's Theorem 1-3 steps under their own heading (never counted), in Markdown and HTML; a
    paper design's section has no such heading."""
    from rnmpc_verify.report.proofs import NOT_CLAIMED, render_html, render_markdown

    design = _pf()
    run = run_proofs(design, checklist=_checklist(design, {}))
    md, page = render_markdown(run), render_html(run)
    assert run.holds and run.not_claimed
    assert "6 of 6 steps hold" in md and "every step holds" in md
    assert "### Path following" in md and f"### {NOT_CLAIMED}" in md
    assert md.index("### Path following") < md.index(NOT_CLAIMED)
    for r in run.not_claimed[:3]:
        assert f"| {r.id} |" in md and f"<code>{r.id}</code>" in page
    assert "<h4>" in page and NOT_CLAIMED.replace("'", "&#x27;") in page
    paper = run_proofs(load_preset(), only=("lemma1.radius",) if "lemma1.radius" in REGISTRY else None)
    assert NOT_CLAIMED not in render_markdown(paper)
