"""Falsifier bookkeeping, the report section built from a small campaign, the report hook."""

import pytest

from rnmpc_verify.campaign.falsify import falsify
from rnmpc_verify.campaign.rows import run_row
from rnmpc_verify.campaign.scenario import Scenario, draw_scenario
from rnmpc_verify.errors import RnmpcError


@pytest.mark.parametrize("method", ["cma", "random"])
def test_falsifier_keeps_the_best_candidate_within_the_bound(short_design, method):
    res = falsify(short_design, controller="dva", segments=3, budget=3, seed=1, method=method)
    assert len(res.history) == 3 and res.best_robustness == min(res.history)
    assert res.best_so_far[-1] == res.best_robustness
    wb = short_design.limits.heave_max
    assert max(abs(v) for v in res.best_values) <= wb
    again = run_row("t", 0, short_design.raw, Scenario.from_row(res.best_row).to_row())
    assert again["rob_clearance"] == res.best_robustness
    assert again["traj_sha256"] == res.best_row["traj_sha256"]


def test_falsifier_rejects_bad_arguments(short_design):
    with pytest.raises(RnmpcError, match="unknown specification"):
        falsify(short_design, spec="nope")
    with pytest.raises(RnmpcError, match="integers >= 1"):
        falsify(short_design, budget=0)


@pytest.fixture(scope="module")
def small_campaign(short_design, tmp_path_factory):
    """Three DVA rows written through the store, without a cluster."""
    import json

    from rnmpc_verify.campaign.runner import campaign_metadata
    from rnmpc_verify.campaign.store import META_FILE, CampaignStore

    d = tmp_path_factory.mktemp("camp") / "c"
    meta = campaign_metadata(short_design, 3, 5, ("dva",), "structural")
    store = CampaignStore(d)
    (d / META_FILE).write_text(json.dumps(meta))
    for i in range(3):
        scn = draw_scenario(short_design, 5, i, "dva")
        store.append(run_row(meta["campaign_id"], i, short_design.raw, scn.to_row()))
    store.consolidate()
    return d


def test_report_section_says_what_the_rows_say(small_campaign, tmp_path):
    from rnmpc_verify.campaign.cli import summarize
    from rnmpc_verify.campaign.report import campaign_section, render_html, render_markdown

    sec = campaign_section(small_campaign, tmp_path / "figures")
    s = summarize(small_campaign)
    assert sec.rows == 3 and len(sec.statistics) == len(s["statistics"])
    for line, st in zip(sec.statistics, s["statistics"], strict=True):
        assert (line.spec, line.n, line.violations) == (st["spec"], st["n"], st["violations"])
    for f in sec.figures:
        assert (tmp_path / f.path).is_file()
    md = render_markdown(sec)
    assert "Clopper-Pearson" in md and "heave" in md and "| dva | clearance | 3 |" in md
    page = render_html(sec, {f.path: (tmp_path / f.path).read_bytes() for f in sec.figures})
    assert page.count("data:image/png;base64,") == 3 and "<script" not in page


def test_report_hook_fails_fast_on_a_bad_campaign_dir(short_design, tmp_path):
    from rnmpc_verify.report.writer import write_report

    with pytest.raises(RnmpcError, match="not a campaign directory"):
        write_report(short_design, tmp_path / "rep", sim=False, campaign=tmp_path / "nothing")
    assert not (tmp_path / "rep").exists()
