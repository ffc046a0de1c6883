"""Campaigns on a 2-worker LocalCluster: Ctrl-C and --resume lose and duplicate no row; a row
reproduces its run; a worker that dies has its row retried and recorded; faults exit 2."""

import json
import os
import signal
import subprocess
import sys
import time
from functools import partial

import cloudpickle
import pyarrow.parquet as pq
import pytest

from rnmpc_verify.campaign.cli import outcome_counts
from rnmpc_verify.campaign.rows import run_row
from rnmpc_verify.campaign.store import load_rows
from rnmpc_verify.cli import main

cloudpickle.register_pickle_by_value(sys.modules[__name__])   # the crash wrapper runs on the workers

N = 80   # enough rows that a Ctrl-C sent after the first part file lands mid-campaign on a fast machine


def _cli(*args: str) -> list[str]:
    return [sys.executable, "-m", "rnmpc_verify.cli", *args]


@pytest.fixture(scope="module")
def interrupted_and_resumed(short_toml, tmp_path_factory):
    """Start a 2-worker campaign, Ctrl-C it once a row is on disk, check the file, resume it."""
    out = tmp_path_factory.mktemp("camp") / "c"
    args = ["campaign", str(short_toml), "--scenarios", str(N), "--seed", "11", "--controller", "dva",
            "--workers", "2", "--falsify", "0", "-o", str(out)]
    # a terminal's Ctrl-C: SIGINT at its default in the child, even where this run inherited it
    # ignored (a suite started in the background, `nohup ... &`, has SIGINT set to SIG_IGN)
    proc = subprocess.Popen(
        _cli(*args),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and proc.poll() is None:
        if list((out / "rows").glob("part-*.parquet")):
            break
        time.sleep(0.05)
    seen = {int(r["row"]) for r in load_rows(out)}
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    first = pq.read_table(out / "rows.parquet").to_pylist()     # a valid Parquet file, whole
    res = subprocess.run(_cli(*args, "--resume"), capture_output=True, text=True, timeout=180)
    return out, proc.returncode, err, seen, first, res


def test_ctrl_c_keeps_every_finished_row_and_resume_completes(interrupted_and_resumed):
    out, rc, err, seen, first, res = interrupted_and_resumed
    assert rc == 130 and "interrupted" in err
    ids = [int(r["row"]) for r in first]
    assert len(ids) == len(set(ids)) and seen <= set(ids) and len(ids) < N
    final = pq.read_table(out / "rows.parquet").to_pylist()
    # exit 1 exactly when a row collides or goes below d_min (the summary's counts), else 0
    counts = outcome_counts(final)["dva"]
    bad = counts["collision"] + counts["below d_min"] > 0
    assert res.returncode == (1 if bad else 0), res.stderr
    assert ("collision: dva:" in res.stdout) == bad
    rows = sorted(int(r["row"]) for r in final)
    assert rows == list(range(N))                                   # none lost, none duplicated
    again = {int(r["row"]): r for r in final}
    for r in first:                                                 # finished rows are kept as they were
        assert again[int(r["row"])]["traj_sha256"] == r["traj_sha256"]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["rows"] == N and "heave" in summary["distribution"]
    assert "scenarios/s" in res.stdout and "Clopper-Pearson" in res.stdout


def test_a_row_reproduces_its_run(interrupted_and_resumed, tmp_path, capsys):
    out = interrupted_and_resumed[0]
    from rnmpc_verify.outcome import run_outcome

    row = next(r for r in load_rows(out) if int(r["row"]) == 3)
    ok = run_outcome(json.loads(row["metrics_json"]), bool(row["completed"])).ok
    assert main(["simulate", "--from", str(out), "--row", "3", "-o", str(tmp_path / "r3")]) == (0 if ok else 1)
    assert "matches the row's" in capsys.readouterr().out
    assert (tmp_path / "r3" / "trajectory.npz").is_file()
    assert main(["simulate", "--from", str(out), "--row", "99", "-o", str(tmp_path / "x")]) == 2


def crash_once(marker, campaign_id, row, *rest):
    """Kill this worker process the first time row 1 runs (a worker dying mid-campaign)."""
    if row == 1 and not os.path.exists(marker):
        open(marker, "w").close()
        os._exit(1)
    return run_row(campaign_id, row, *rest)


def test_a_dying_worker_has_its_row_retried_and_recorded(short_design, tmp_path):
    from rnmpc_verify.campaign.runner import connect, execute, plan_campaign

    plan = plan_campaign(short_design, tmp_path / "c", scenarios=3, seed=2, controllers=("dva",))
    client, cluster = connect(None, 2)
    try:
        run = execute(plan, client, task=partial(crash_once, str(tmp_path / "crashed")))
    finally:
        client.close()
        cluster.close()
    rows = {int(r["row"]): r for r in load_rows(tmp_path / "c")}
    assert sorted(rows) == [0, 1, 2] and (tmp_path / "crashed").exists()
    assert rows[1]["retries"] >= 1 and rows[1]["error"] == ""
    assert "worker_lost" in json.loads(rows[1]["events_json"])["counts"]
    assert run.retried >= 1


def test_unreachable_scheduler_exits_2_without_waiting_for_dask(short_toml, tmp_path, capsys):
    t0 = time.monotonic()
    rc = main(["campaign", str(short_toml), "--scenarios", "2", "--scheduler", "tcp://127.0.0.1:9",
               "-o", str(tmp_path / "c")])
    # a hang guard, not a timing: under dask's own 30 s connect timeout, 5x CONNECT_TIMEOUT_S
    assert rc == 2 and time.monotonic() - t0 < 25
    assert "no scheduler answered" in capsys.readouterr().err


@pytest.mark.parametrize("extra,says", [
    (["--scenarios", "0"], "--scenarios must lie in 1..100000"),
    # each scenario is drawn before the first row runs: 10**20 of them planned for ever
    (["--scenarios", str(10**20)], "--scenarios must lie in 1..100000"),
    (["--scenarios", "2", "--seed", "-1"], "--seed must lie in 0..2^63 - 1"),  # numpy's ValueError, exit 3
    (["--scenarios", "2", "--falsify", str(10**9)], "--falsify must lie in 0..100000"),
    (["--scenarios", "2", "--segments", str(10**9)], "--segments must lie in 1..1000"),
    (["--scenarios", "2", "--workers", "0"], "--workers must lie in 1..64"),
    (["--scenarios", "2", "--confidence", "1.5"], "--confidence must be in (0, 1)"),
    (["--scenarios", "2", "--scheduler", "not an address"], "not a scheduler address"),
    (["--scenarios", "2", "--workers", "2", "--scheduler", "tcp://h:1"], "not allowed with argument"),
    (["--scenarios", "2", "--falsify-spec", "nope"], "--falsify-spec 'nope'"),
    (["--scenarios", "2", "--resume"], "not a campaign directory")])
def test_bad_arguments_exit_2_before_work(short_toml, tmp_path, capsys, extra, says):
    # before work: no row was written (the count, not the seconds, says so)
    assert main(["campaign", str(short_toml), *extra, "-o", str(tmp_path / "c")]) == 2
    assert not (tmp_path / "c" / "rows").exists()
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err and says in err


def test_a_non_empty_directory_is_refused(short_toml, tmp_path, capsys):
    (tmp_path / "c").mkdir()
    (tmp_path / "c" / "keep.txt").write_text("x")
    assert main(["campaign", str(short_toml), "--scenarios", "2", "-o", str(tmp_path / "c")]) == 2
    assert "--resume" in capsys.readouterr().err


def test_a_ctrl_c_during_the_final_write_waits_for_it():
    """A Ctrl-C that lands while the finished rows are consolidated interrupts after the write,
    not in it (it used to leave no rows.parquet: the Ctrl-C test's fixture, now and then)."""
    from rnmpc_verify.campaign import runner

    done = []
    # the handler the run started with is restored (SIG_IGN where the suite runs in the background)
    before = signal.getsignal(signal.SIGINT)
    with pytest.raises(KeyboardInterrupt):
        with runner._sigint_deferred():
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.05)
            done.append("written")
    assert done == ["written"]
    assert signal.getsignal(signal.SIGINT) is before
