"""The campaign section's figures show the rows they are drawn from: the robustness histograms
of an adversarial-heave campaign (whose rows are "adversarial", not "random") are not empty, a
specification every row meets by the same amount is a visible bar with its value written, and the
inputs u, q and the heave w(t) of the worst rows are drawn against their bounds, with every row's
peak heave and pitch against theirs."""

from __future__ import annotations

import json

import matplotlib.pyplot as plt
import pytest

from rnmpc_verify.campaign import report as camp
from rnmpc_verify.campaign.rows import run_row
from rnmpc_verify.campaign.runner import campaign_metadata
from rnmpc_verify.campaign.scenario import Scenario, draw_scenario
from rnmpc_verify.campaign.specs import SPEC_NAMES


@pytest.fixture()
def caught(monkeypatch):
    """The figures the plotting functions close (they write a PNG and close it)."""
    got = []
    real = plt.close

    def keep(fig=None):
        got.append(fig)
        return real(fig)

    monkeypatch.setattr(plt, "close", keep)
    return got


@pytest.fixture(scope="module")
def rows(short_design):
    """Three DVA rows of the short mission, relabelled as the adversarial family's (the label is all
    the figures read of it)."""
    out = []
    for i in range(3):
        r = run_row("t", i, short_design.raw, draw_scenario(short_design, 5, i, "dva").to_row())
        out.append({**r, "source": "adversarial"})
    return out


def _bars(ax) -> list[float]:
    return [p.get_height() for p in ax.patches if p.get_height() > 0]


def test_an_adversarial_campaign_has_its_histograms(rows, caught, tmp_path) -> None:
    camp._plot_histograms(rows, tmp_path / "h.png")
    fig = caught[0]
    by_title = {ax.get_title(): ax for ax in fig.axes}
    for spec in ("clearance", "pitch", "inputs"):
        ax = by_title[spec]
        assert sum(_bars(ax)) == 3, (spec, _bars(ax))  # every row counted once
        assert ax.get_xlabel() and ax.get_ylabel() == "rows"
        assert "0 (< 0: violated)" in [t.get_text() for t in ax.get_legend().get_texts()]


def test_a_spec_every_row_meets_alike_is_a_bar_with_its_value(rows, caught, tmp_path) -> None:
    same = [{**r, "rob_inputs": 0.25} for r in rows]
    camp._plot_histograms(same, tmp_path / "h.png")
    ax = next(a for a in caught[0].axes if a.get_title() == "inputs")
    width = sum(p.get_width() for p in ax.patches if p.get_height() > 0)
    lo, hi = ax.get_xlim()
    assert width >= 0.02 * (hi - lo)  # a bar, not a sliver under the zero line
    assert any("every row: +0.25" in t.get_text() for t in ax.texts)


def test_the_inputs_figure_draws_u_q_w_against_their_bounds(short_design, rows, caught, tmp_path) -> None:
    from rnmpc_verify.campaign.rows import run_scenario

    meta = campaign_metadata(short_design, 3, 5, ("dva",), "structural")
    runs = [(f"row {r['row']}", run_scenario(short_design, Scenario.from_row(r))[0]) for r in rows[:2]]
    camp._plot_inputs(rows, meta, runs, tmp_path / "i.png")
    assert (tmp_path / "i.png").stat().st_size > 0
    fig = caught[0]
    for ax in fig.axes:
        assert ax.get_xlabel() and ax.get_ylabel() and ax.get_title(), ax
    legends = " | ".join(t.get_text() for ax in fig.axes for t in ax.get_legend().get_texts())
    for bound in (
        "u_bar = 20 m/s",
        "u_under = 0 m/s",
        "+-q_bar = 5 deg/s",
        "+-w_bar = 2 m/s",
        "1: the bound",
    ):
        assert bound in legends, bound
    # the worst rows' traces are drawn (a line per run in each time panel)
    for ax in fig.axes[:3]:
        assert len([ln for ln in ax.get_lines() if ln.get_label().startswith("row ")]) == 2
    # every row's peak heave (|w| <= w_bar: at most 1) and pitch ratio is in the histogram
    hist = fig.axes[3]
    assert sum(_bars(hist)) == 2 * len(rows)
    peaks = [r["heave_peak"] / short_design.limits.heave_max for r in rows]
    assert all(0 < p <= 1 + 1e-12 for p in peaks)
    assert all(json.loads(r["metrics_json"])["pitch_bound"] > 0 for r in rows)


def test_the_section_lists_the_inputs_figure() -> None:
    assert "campaign_inputs.png" in camp.FIGURES and len(set(camp.FIGURES)) == len(camp.FIGURES)
    assert len(SPEC_NAMES) == 6  # the histogram grid is 2 x 3


def test_every_table_of_the_section_scrolls_inside_its_own_box() -> None:
    """At 420 px a wide table must not widen the page: each sits in a ``div.scroll`` (the report's
    class for a box that scrolls sideways on its own)."""
    import re

    sec = camp.CampaignSection(
        title="Campaign c", campaign_id="c", rows=2, errors=0, retried=0, confidence=0.95,
        distribution=(("heave", "uniform"),), specifications=(("clearance", "always(c >= 7)", "d_min"),),
        statistics=(camp.StatLine("rnmpc", "clearance", 2, 0, "0.7764", "+12.5", "no violation"),),
        falsifier=(), throughput="2 rows", worst_rows=(), figures=(),
        monitor=(camp.MonitorLine("rnmpc", "clearance < d_min", "0 of 2", "", False),),
    )  # fmt: skip
    page = camp.render_html(sec, {})
    tables = page.count("<table")
    assert tables == 2
    assert len(re.findall(r"<div class=['\"]scroll['\"]><table", page)) == tables


def test_every_campaign_panel_is_labelled_with_its_bounds(short_design, rows, caught, tmp_path) -> None:
    """The worst rows' and the clearance-against-heave figures: every panel has axis labels and a
    title, and d_min (and w_bar) are legend entries."""
    meta = campaign_metadata(short_design, 3, 5, ("dva",), "structural")
    shown, runs = camp._plot_worst(meta, rows[:1], tmp_path / "w.png")
    camp._plot_clearance_heave(rows, meta, tmp_path / "c.png")
    assert len(shown) == len(runs) == 1
    for fig in caught:
        for ax in fig.axes:
            assert ax.get_xlabel() and ax.get_ylabel() and ax.get_title(), ax
    legends = " | ".join(t.get_text() for f in caught for ax in f.axes for t in ax.get_legend().get_texts())
    assert legends.count("d_min = 7 m") == 2 and "w_bar = 2 m/s" in legends
