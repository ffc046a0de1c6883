"""A failing run is a row with its error; a controller failure is an event in its row."""

import json
import math

from rnmpc_verify.campaign.rows import ROBUSTNESS_COLUMNS, run_row
from rnmpc_verify.campaign.scenario import draw_scenario
from rnmpc_verify.control import ControlOutput


def test_a_run_that_raises_is_an_error_row(short_design):
    scn = draw_scenario(short_design, 0, 0, "dva").to_row()
    row = run_row("t", 0, short_design.raw, {**scn, "scn_heave_kind": "nonsense"})
    assert "unknown heave kind" in row["error"] and row["end_reason"] == "error"
    assert all(math.isnan(row[c]) for c in ROBUSTNESS_COLUMNS)
    assert json.loads(row["events_json"])["counts"] == {"run_error": 1}


class _Broken:
    """A controller whose solver fails on every call."""

    def reset(self):
        pass

    def __call__(self, obs):
        raise RuntimeError("solver failed")


def test_solver_failures_are_events_not_lost_runs(short_design, monkeypatch):
    import rnmpc_verify.sim as sim

    monkeypatch.setattr(sim, "make_controller", lambda design, name, **kw: _Broken())
    scn = draw_scenario(short_design, 0, 1, "rnmpc").to_row()
    row = run_row("t", 1, short_design.raw, scn)
    assert row["error"] == "" and row["controller_failures"] > 0
    ev = json.loads(row["events_json"])
    assert ev["counts"]["controller_failure"] == row["controller_failures"]
    assert "solver failed" in ev["first"][0]["detail"]
    assert all(not math.isnan(row[c]) for c in ROBUSTNESS_COLUMNS)


def test_rows_are_deterministic(short_design):
    scn = draw_scenario(short_design, 4, 0, "rnmpc").to_row()
    a, b = run_row("t", 0, short_design.raw, scn), run_row("t", 0, short_design.raw, scn)
    assert a["traj_sha256"] == b["traj_sha256"] and a["rob_clearance"] == b["rob_clearance"]
    assert isinstance(ControlOutput, type)


def test_a_failing_rnmpc_solver_is_an_event_in_the_row(short_design, monkeypatch):
    """The RNMPC's own solves fail (no answer): each failure is an event of the row, the fallback
    chain applies its safe command, and the row is written like any other."""
    from rnmpc_verify.control.solvers import Solve, SolverSet

    calls = []

    def failing(self, stage, *args):
        calls.append(stage)
        return Solve(None, None, None, "forced failure", 0.0)

    monkeypatch.setattr(SolverSet, "solve", failing)
    scn = draw_scenario(short_design, 0, 1, "rnmpc").to_row()
    row = run_row("t", 1, short_design.raw, scn)
    assert calls and row["error"] == "" and row["failed_steps"] == row["steps"] > 0
    ev = json.loads(row["events_json"])
    assert ev["counts"]["controller_status"] == row["steps"]
    assert any(e["detail"].startswith("solve_failed:") for e in ev["first"])
    assert all(not math.isnan(row[c]) for c in ROBUSTNESS_COLUMNS)
