"""Dask runs batches of rows, not single runs; the rows are the unbatched rows, digests included."""

import json

import pytest

from rnmpc_verify.campaign.rows import WALL_CLOCK_EVENTS, _events, run_row
from rnmpc_verify.campaign.runner import MAX_BATCH, batch_size, connect, execute, plan_campaign
from rnmpc_verify.campaign.store import load_rows
from rnmpc_verify.errors import RnmpcError

#: what differs between two runs of the same row: where it ran and the wall-clock times
_WALL = ("wall_s", "worker", "solve_median", "solve_p95", "solve_max")


def _content(row: dict) -> dict:
    """The row without its wall-clock columns, NaN as a string (so that equal rows compare equal)."""
    out = {k: ("nan" if v != v else v) for k, v in row.items() if k not in _WALL}
    out["metrics_json"] = {k: v for k, v in json.loads(row["metrics_json"]).items() if k not in _WALL}
    events = json.loads(row["events_json"])
    for kind in WALL_CLOCK_EVENTS:  # a count of calls slower than dt: the load's, not the row's
        events["counts"].pop(kind, None)
    events.pop("wall_clock", None)
    out["events_json"] = events
    return out


def test_batch_size_gives_each_worker_about_four_batches_and_at_most_max_batch():
    assert batch_size(3, 2) == 1
    assert batch_size(80, 2) == MAX_BATCH
    assert batch_size(24, 2) == 3
    assert batch_size(10_000, 2) == MAX_BATCH
    assert batch_size(5, 0) == 1        # no worker reported yet: one row per task


@pytest.mark.slow
def test_batched_rows_equal_the_unbatched_rows(short_design, tmp_path):
    n = 5
    plan = plan_campaign(short_design, tmp_path / "b", scenarios=n, seed=4, controllers=("dva", "rnmpc"))
    one = plan_campaign(short_design, tmp_path / "one", scenarios=n, seed=4, controllers=("dva", "rnmpc"))
    client, cluster = connect(None, 2)
    try:
        run = execute(plan, client, batch=3)                    # 10 rows in batches of 3, 3, 3, 1
        execute(one, client, batch=1)
        with pytest.raises(RnmpcError, match="batch size"):
            execute(one, client, batch=0)
    finally:
        client.close()
        cluster.close()
    assert run.rows_written == 2 * n and run.errors == 0
    batched = {int(r["row"]): r for r in load_rows(tmp_path / "b")}
    single = {int(r["row"]): r for r in load_rows(tmp_path / "one")}
    assert sorted(batched) == sorted(single) == list(range(2 * n))
    meta = plan.meta
    for row, scn in plan.scenarios:
        here = run_row(meta["campaign_id"], row, meta["design_raw"], scn.to_row(), meta["reading"])
        assert _content(batched[row]) == _content(single[row]) == _content(here), row
        assert batched[row]["traj_sha256"] and batched[row]["traj_sha256"] == here["traj_sha256"]


_FRESH = """
import json, sys
from rnmpc_verify.campaign.rows import run_row
print(json.dumps(run_row(*json.load(sys.stdin))))
"""


@pytest.mark.slow
def test_a_batch_in_one_process_gives_the_rows_of_fresh_processes(short_design, tmp_path):
    """A worker runs a batch's rows one after another, reusing its built solvers, the compiled
    simulator loops and every cache; each row is still the row a fresh interpreter computes."""
    import os
    import subprocess
    import sys
    from pathlib import Path

    from rnmpc_verify.campaign.runner import run_batch

    plan = plan_campaign(short_design, tmp_path / "b", scenarios=3, seed=9, controllers=("rnmpc", "dva"))
    meta = plan.meta
    rows = [(row, scn.to_row()) for row, scn in plan.scenarios]
    batched = run_batch(run_row, meta["campaign_id"], meta["design_raw"], rows, meta["reading"])
    root = str(Path(__file__).resolve().parents[3])
    env = {**os.environ, "PYTHONPATH": root + os.pathsep + os.environ.get("PYTHONPATH", "")}
    for (row, scn_row), got in zip(rows, batched, strict=True):
        args = json.dumps([meta["campaign_id"], row, meta["design_raw"], scn_row, meta["reading"]])
        out = subprocess.run([sys.executable, "-c", _FRESH], input=args, capture_output=True, text=True,
                             env=env, check=True, timeout=600)
        fresh = json.loads(out.stdout.strip().splitlines()[-1])
        assert _content(json.loads(json.dumps(got))) == _content(fresh), row
        assert got["traj_sha256"] and got["traj_sha256"] == fresh["traj_sha256"]


def test_a_rows_events_apart_from_the_deadline_count_do_not_depend_on_the_clock():
    """A controller call slower than dt (a wall-clock measurement, so the load's) is counted, but it
    changes neither n_events nor the kept first events: the row's other columns are the same on an
    idle and on a loaded machine."""
    from types import SimpleNamespace

    traj = [SimpleNamespace(t=float(k), kind="solve_rejected", detail=str(k)) for k in range(40)]
    late = [{"t": 3.0, "kind": "deadline_missed", "detail": "solve 1.2 s > dt"}] * 7
    n_idle, ev_idle = _events(traj, [])
    n_loaded, ev_loaded = _events(traj, late)
    idle, loaded = json.loads(ev_idle), json.loads(ev_loaded)
    assert n_idle == n_loaded == 40 and idle["first"] == loaded["first"]
    assert loaded["counts"] == {"solve_rejected": 40, "deadline_missed": 7}
    assert idle["wall_clock"] == [] and loaded["wall_clock"] == late
