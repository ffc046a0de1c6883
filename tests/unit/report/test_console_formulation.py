"""The check table's terminal-parameter lines (eps, eps_f of (23)) belong to the paper formulation."""

from __future__ import annotations

from rnmpc_verify.report.console import render_check

TP = {"epsilon": 0.08718, "epsilon_f": 0.003344, "admissible": False, "reason": "no eps: (34) ..."}


def _doc(kind: str | None) -> dict:
    design = {"name": "d", "source": "test"}
    if kind is not None:
        design["formulation"] = {"kind": kind}
    return {
        "design": design,
        "readings": ["literal"],
        "terminal_parameters": {"literal": TP},
        "conditions": [],
    }


def test_paper_designs_show_the_terminal_parameters():
    assert "terminal parameters [literal]: eps=0.08718" in render_check(_doc("paper"), 100)
    assert "terminal parameters [literal]" in render_check(_doc(None), 100)


def test_path_following_designs_do_not_show_the_papers_terminal_parameters():
    assert "terminal parameters" not in render_check(_doc("path_following"), 100)
