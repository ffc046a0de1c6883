"""Outcomes are named the same by every command that runs a closed loop: ``simulate --from DIR
--row K`` exits 1 and says so when the re-run breaks d_min or collides, the campaign summary
counts collisions, and a controller call slower than dt is a (measured) event of the row."""

import hashlib
import io
import json
import math

import pytest

from rnmpc_verify.campaign.cli import outcome_counts, render_summary, summarize
from rnmpc_verify.campaign.rows import run_row
from rnmpc_verify.campaign.runner import plan_campaign
from rnmpc_verify.campaign.store import CampaignStore
from rnmpc_verify.cli import main
from rnmpc_verify.outcome import run_outcome


def _campaign(design, directory, rows=1, d_min=None):
    """A campaign written without dask: the plan's rows run in this process (``d_min`` set in
    the campaign's design after the scenarios are drawn)."""
    plan = plan_campaign(design, directory, scenarios=rows, seed=3, controllers=("dva",))
    if d_min is not None:  # the metadata stays bound to its design (load_meta checks the digest)
        plan.meta["design_raw"]["mpc"]["safe_distance"] = d_min
        raw = json.dumps(plan.meta["design_raw"], sort_keys=True).encode()
        plan.meta["design_sha256"] = hashlib.sha256(raw).hexdigest()
    directory.mkdir(parents=True)
    (directory / "campaign.json").write_text(json.dumps(plan.meta))
    store = CampaignStore(directory)
    out = []
    for row, scn in plan.scenarios:
        r = run_row(
            plan.meta["campaign_id"], row, plan.meta["design_raw"], scn.to_row(), plan.meta["reading"]
        )
        store.append(r)
        out.append(r)
    store.consolidate()
    return out


@pytest.fixture(scope="module")
def strict_campaign(short_design, tmp_path_factory):
    """d_min = 2000 m: every run goes below it (a real run, scored as it is)."""
    path = tmp_path_factory.mktemp("camp") / "c"
    return path, _campaign(short_design, path, d_min=2000.0)


def test_simulate_from_a_row_below_d_min_exits_1_and_names_it(strict_campaign, tmp_path):
    path, rows = strict_campaign
    out = io.StringIO()
    rc = main(
        ["simulate", "--from", str(path), "--row", "0", "-o", str(tmp_path / "r")], out=out, err=io.StringIO()
    )
    text = out.getvalue()
    assert rc == 1, text
    assert "matches the row's" in text  # the same run: exit 1 is for the outcome
    assert "below d_min" in text and "outcome:" in text
    assert (tmp_path / "r" / "trajectory.png").stat().st_size > 0


def test_campaign_summary_counts_what_the_rows_broke(strict_campaign):
    path, rows = strict_campaign
    s = summarize(path)
    got = s["outcomes"]["dva"]
    assert got["rows"] == 1 and got["below d_min"] == 1
    text = render_summary(s)
    assert "collision" in text and "1 below d_min" in text


def test_outcome_counts_name_a_collision():
    row = {
        "controller": "rnmpc",
        "error": "",
        "completed": False,
        "min_clearance": -0.152,
        "end_reason": "collision",
        "metrics_json": json.dumps({"min_clearance": -0.152, "d_min": 7.0, "end_reason": "collision"}),
        "events_json": json.dumps({"counts": {"deadline_missed": 3}}),
    }
    c = outcome_counts([row])["rnmpc"]
    assert c["collision"] == 1 and c["below d_min"] == 1 and c["incomplete"] == 1
    assert c["deadline missed"] == 1
    got = run_outcome(json.loads(row["metrics_json"]), False)
    assert got.collision and not got.ok and "collision: min clearance -0.152 m < 0" in got.sentence()


def test_a_slow_controller_call_is_a_measured_deadline_event(short_design, monkeypatch):
    """The solve time is measured wall time: it becomes an event and a count, and the trajectory
    (its digest) and the robustness are the same as without it."""
    from rnmpc_verify.campaign.scenario import draw_scenario

    scn = draw_scenario(short_design, 0, 0, "dva").to_row()
    fast = run_row("t", 0, short_design.raw, scn)
    from rnmpc_verify.sim import trajectory as trajectory_mod

    real = trajectory_mod.Trajectory.__init__

    def slow(self, *a, **kw):  # every call "took" 2 dt
        real(self, *a, **kw)
        object.__setattr__(self, "solve_time", self.solve_time * 0 + 2 * self.dt)

    monkeypatch.setattr(trajectory_mod.Trajectory, "__init__", slow)
    late = run_row("t", 0, short_design.raw, scn)
    ev = json.loads(late["events_json"])
    assert ev["counts"]["deadline_missed"] == late["steps"] > 0
    assert "measured wall time" in ev["wall_clock"][0]["detail"]
    assert "deadline_missed" not in json.loads(fast["events_json"])["counts"]
    assert late["n_events"] == fast["n_events"] and ev["first"] == json.loads(fast["events_json"])["first"]
    assert late["traj_sha256"] == fast["traj_sha256"]
    assert late["rob_clearance"] == fast["rob_clearance"] or (
        math.isnan(late["rob_clearance"]) and math.isnan(fast["rob_clearance"])
    )
