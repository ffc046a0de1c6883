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


@pytest.mark.parametrize("method", ["cma", "random"])
def test_falsifier_varies_the_world_within_the_stated_bounds(short_design, method):
    """Property: with world_mounts the candidates' seamounts stay inside the bounds the output
    states, a world the campaign would redraw is never simulated, and the best row reproduces."""
    from rnmpc_verify.campaign.falsify import CREST_OFFSET, MOUNT_WIDTH, world_from_unit
    from rnmpc_verify.campaign.scenario import path_depth

    res = falsify(short_design, controller="dva", segments=2, budget=6, seed=2, method=method, world_mounts=2)
    space = dict(res.search_space)
    assert "2 Gaussian seamounts" in space["world"] and "heave" in space
    xs, zs = path_depth(short_design)
    assert len(res.best_world) == 2 or res.best_row["error"].startswith("inadmissible")
    for x, _h, w in res.best_world:
        assert xs[0] + 400.0 <= x <= xs[-1] and MOUNT_WIDTH[0] <= w <= MOUNT_WIDTH[1]
    # the corners of the cube map onto the bounds
    lo = world_from_unit(short_design, [-1.0, -1.0, -1.0])[0]
    hi = world_from_unit(short_design, [1.0, 1.0, 1.0])[0]
    assert (lo[0], lo[2], hi[0], hi[2]) == (xs[0] + 400.0, MOUNT_WIDTH[0], xs[-1], MOUNT_WIDTH[1])
    assert CREST_OFFSET == (-40.0, 80.0)
    if not res.best_row["error"]:
        again = run_row("t", 0, short_design.raw, Scenario.from_row(res.best_row).to_row())
        assert again["traj_sha256"] == res.best_row["traj_sha256"]
        assert again["rob_clearance"] == res.best_robustness


def test_falsifier_does_not_simulate_an_inadmissible_world(short_design):
    """A world the campaign would redraw never reaches the simulator: its row is an error row
    scored +inf, and it counts against the budget."""
    from rnmpc_verify.campaign.falsify import piecewise_scenario, world_from_unit
    from rnmpc_verify.campaign.scenario import world_admissible

    # the crest 40 m above the path at the waypoint: the seabed stands on the waypoint
    bad = piecewise_scenario(short_design, [0.0], 10.0, "dva", 0, 0, world_from_unit(short_design, [1, -1, 1]))
    assert bad.world_kind == "random" and not world_admissible(short_design, bad)
    sent = []

    def mapper(scns):
        assert all(world_admissible(short_design, s) for s in scns)
        sent.extend(scns)
        return [{"rob_clearance": 1.0, "row": -1} for _ in scns]

    res = falsify(short_design, controller="dva", segments=1, budget=24, seed=0, method="random",
                  world_mounts=1, map_rows=mapper)
    n_inf = sum(h == float("inf") for h in res.history)
    assert len(res.history) == 24 and n_inf + len(sent) == 24 and n_inf > 0 and sent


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
    assert page.count("data:image/png;base64,") == len(sec.figures) == 4 and "<script" not in page


def test_report_hook_fails_fast_on_a_bad_campaign_dir(short_design, tmp_path):
    from rnmpc_verify.report.writer import write_report

    with pytest.raises(RnmpcError, match="not a campaign directory"):
        write_report(short_design, tmp_path / "rep", sim=False, campaign=tmp_path / "nothing")
    assert not (tmp_path / "rep").exists()
