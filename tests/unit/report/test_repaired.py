"""The report's paper-vs-repaired section (issue 11, Part 4): its numbers and its rendering."""

from __future__ import annotations

import io
import json
import sys
from pathlib import Path

import numpy as np
import pytest

from rnmpc_verify.cli import main
from rnmpc_verify.design import load_preset
from rnmpc_verify.report import repaired as rep
from rnmpc_verify.sim import SimOptions, make_controller, simulate
from rnmpc_verify.sim.disturbance import make_disturbance

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "control"))
from test_pathfollow import repaired  # noqa: E402


def _held_run(design, t_max: float):  # noqa: ANN001, ANN202
    dist = make_disturbance(design, kind="constant", amplitude=design.limits.heave_max)
    ctrl = make_controller(design, "rnmpc", solver="sqp_qrqp", compiler=None)
    return simulate(design, ctrl, disturbance=dist, options=SimOptions(t_max=t_max))


@pytest.mark.parametrize("which", ["paper", "repaired"])
def test_cross_track_on_the_level_first_leg_is_the_depth_error(which: str) -> None:
    """On the first leg (level, z = 1300 m) e = z - 1300: the section's cross-track is checked
    against that closed form, sample by sample, for both formulations."""
    d = load_preset() if which == "paper" else repaired()
    tr = _held_run(d, 6.0)
    # still on the first leg, before any switch point (the repaired first leg ends at x = 185.6 m)
    assert np.all(tr.states[:, 0] < (1000.0 if which == "paper" else 150.0))
    e_ctrl, e_plant = rep.cross_track(d, tr)
    assert e_ctrl == pytest.approx(float(np.max(np.abs(tr.states_ctrl[1:, 1] - 1300.0))), abs=1e-9)
    assert e_plant == pytest.approx(float(np.max(np.abs(tr.states[:, 1] - 1300.0))), abs=1e-9)
    assert e_plant > 0  # the heave moved it: the number is measured, not a default


def test_the_paper_formulation_has_no_certified_bound() -> None:
    bound, why = rep.iss_bound(load_preset())
    assert bound is None and "Theorem 3" in why


def _section() -> rep.RepairedSection:
    # renderer input only: the renderers format whatever they are given
    def run(label: str, form: str, clearance: float, done: float | None, bound: float | None):  # noqa: ANN202
        return rep.FormulationRun(
            label, "d", form, "completed", 230.0, clearance, 7.0, 1.5, done, bound, "src", 12.5, 13.0,
            "holds (margin 2.00 m, rho 65.86 m)" if bound else "n/a", 40.25 if bound else None,
            0.001, 0.002, 0.25, 100, {"ok": 98, "safe_stop": 2},
        )  # fmt: skip

    from dataclasses import replace

    return rep.RepairedSection(
        {"kind": "constant", "amplitude": 2.0, "peak": 2.0},
        "tase2024",
        (
            run("paper", "paper", 6.66, 217.7, None),
            replace(
                run("repaired", "path_following", 7.5, None, 30.0),
                negative_slacks="tube -0.86 m at t = 83.0 s",
            ),
        ),
    )


def test_renderers_show_every_row_and_json_is_strict() -> None:
    sec = _section()
    md, page = rep.render_markdown(sec), rep.render_html(sec)
    for row in ("min clearance", "completion time", "cross-track bound", "max cross-track", "solve time"):
        assert row in md and row in page
    assert "6.66 m (7 m)" in md and "7.50 m (7 m)" in md
    assert "| keeps d_min | no | yes |" in md
    assert "| max cross-track within the bound | n/a | yes |" in md
    assert "1.0 / 2.0 / 250.0 ms" in md
    assert "| terrain clearance (certified) | n/a | holds (margin 2.00 m, rho 65.86 m) |" in md
    assert "| along-track premise slack (measured) | n/a | 40.25 m |" in md
    # a negative slack of the run monitor is a red line
    assert "| run monitor: negative slacks | n/a | tube -0.86 m at t = 83.0 s |" in md
    assert 'class="negative-slack"' in page and page.count('class="negative-slack"') == 1
    doc = sec.to_json()
    json.dumps(doc, allow_nan=False)
    assert [r["keeps_d_min"] for r in doc["runs"]] == [False, True]
    assert doc["runs"][1]["within_bound"] is True and doc["runs"][0]["within_bound"] is None


def test_report_repaired_refuses_a_paper_design_in_one_line(tmp_path: Path) -> None:
    """Bad input: exit 2, one line naming the option, no report written."""
    paper = Path(__file__).resolve().parents[3] / "rnmpc_verify" / "presets" / "tase2024.toml"
    err = io.StringIO()
    rc = main(
        ["report", "-o", str(tmp_path / "r"), "--no-sim", "--repaired", str(paper)],
        out=io.StringIO(),
        err=err,
    )
    assert rc == 2
    lines = err.getvalue().strip().splitlines()
    assert len(lines) == 1 and "--repaired" in lines[0] and "path_following" in lines[0]
    assert not (tmp_path / "r" / "report.json").exists()


def test_the_section_has_its_figure_with_each_closest_approach(tmp_path: Path, monkeypatch) -> None:  # noqa: ANN001
    """``report --repaired``'s figure: both runs (named paper and repaired) over the mission, a zoom
    on each one's closest approach, every panel labelled, each design's surge floor and every other
    bound in a legend; embedded in the HTML section with its caption, linked from the Markdown."""
    import matplotlib.pyplot as plt

    import rnmpc_verify.sim as sim_pkg

    real_make = sim_pkg.make_controller
    monkeypatch.setattr(  # no C compilation in a unit test
        sim_pkg, "make_controller", lambda d, kind, **kw: real_make(d, kind, solver="sqp_qrqp", compiler=None)
    )
    caught = []
    real_close = plt.close
    monkeypatch.setattr(plt, "close", lambda fig=None: (caught.append(fig), real_close(fig))[1])
    paper, fixed = load_preset(), repaired()
    sec, trajs, world = rep.repaired_runs(paper, fixed, options=SimOptions(t_max=6.0))
    assert [t.controller for t in trajs] == ["paper", "repaired"]
    png = rep.plot_section(paper, fixed, trajs, world, tmp_path / rep.FIGURE)
    fig = caught[-1]
    titles = [ax.get_title() for ax in fig.axes]
    assert "paper: closest approach (zoom, equal axes)" in titles
    assert "repaired: closest approach (zoom, equal axes)" in titles
    for ax in fig.axes:
        assert ax.get_xlabel() and ax.get_ylabel() and ax.get_title(), ax
    legends = " | ".join(
        t.get_text() for ax in fig.axes if ax.get_legend() for t in ax.get_legend().get_texts()
    )
    for bound in ("u_under = 0 m/s (paper)", "u_under = 5 m/s (repaired)", "u_bar = 20 m/s", "+-q_bar",
                  "+-w_bar = 2 m/s", "d_min = 7 m", "+-theta_bar", "dt = 1 s"):  # fmt: skip
        assert bound in legends, bound
    page = rep.render_html(sec, png.read_bytes())
    assert page.count("data:image/png;base64,") == 1 and "<figcaption>" in page and "closest approach" in page
    md = rep.render_markdown(sec, rep.FIGURE)
    assert f"]({rep.FIGURE})" in md
    assert "data:image" not in rep.render_html(sec)  # no figure given, none shown
