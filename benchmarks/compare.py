"""Run the current tree against an older commit in the same run and print the ratios (a script,
never a timed test): a regression shows up here before it lands.

The older commit is exported with ``git archive`` into a temporary directory; every measurement
runs in a fresh interpreter (``PYTHONPATH`` the tree under test, the shared virtual environment's
packages), the two trees alternating run by run so that a change of load hits both alike. Each
workload prints the CPU time (user + sys) and the wall time of its timed part; the table gives
the medians, the whole process's CPU, the ratio current / old of each, and the load average.

Workloads (``--workloads``, comma separated):

* ``sim-rnmpc``, ``sim-dva``: one mission of the paper scenario (the preset), after a warm-up run
  in the same process (solvers built);
* ``campaign-row``: ``--rows`` campaign rows (``run_row``, the preset, seed 0, rnmpc) after one
  warm-up row, CPU per row;
* ``check``: ``rnmpc-verify check`` on the preset, the whole process;
* ``check-repaired``: ``rnmpc-verify check`` on the repaired preset with ``--format json``, the
  whole process; the note is the digest of its document without ``elapsed_s`` (the same digest
  on both trees: the same answers);
* ``recheck-repaired``: ``rnmpc-verify recheck`` of the committed check document of the repaired
  preset (``reports/tase2024_repaired/evidence.json``), the whole process;
* ``check-designs``: ``check``'s work in-process (run_checklist with fixes, then the JSON) on the
  first ``--designs`` designs of ``rnmpc_verify.testing.any_design`` from seed 0 (bench_check's
  generator), CPU per design.

Usage: python benchmarks/compare.py OLD_COMMIT [--workloads sim-rnmpc,sim-dva] [--repeats 3]
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _measure import load_average, precompile

ROOT = Path(__file__).resolve().parent.parent

_SIM = """
import json, time
from rnmpc_verify.design import load_preset
from rnmpc_verify.sim import make_controller, simulate
d = load_preset(); c = make_controller(d, {name!r})
if hasattr(c, "prepare"): c.prepare()
simulate(d, c, name={name!r})
c0, t0 = time.process_time(), time.perf_counter()
tr = simulate(d, c, name={name!r})
print(json.dumps({{"cpu": time.process_time() - c0, "wall": time.perf_counter() - t0,
                  "note": f"{{tr.end_reason}} at {{tr.t[-1]:.1f}} s"}}))
"""

_ROWS = """
import json, time
from rnmpc_verify.design import load_preset
from rnmpc_verify.campaign.rows import run_row
from rnmpc_verify.campaign.scenario import draw_scenario
d = load_preset()
run_row("cmp", 0, d.raw, draw_scenario(d, 0, 0, "rnmpc").to_row())
c0, t0 = time.process_time(), time.perf_counter()
digests = [run_row("cmp", i, d.raw, draw_scenario(d, 0, i, "rnmpc").to_row())["traj_sha256"][:8]
           for i in range(1, {rows} + 1)]
print(json.dumps({{"cpu": (time.process_time() - c0) / {rows}, "wall": (time.perf_counter() - t0) / {rows},
                  "note": "per row; digests " + " ".join(digests)}}))
"""


_DESIGNS = """
import json, time
from hypothesis import HealthCheck, Phase, given, settings, seed
from rnmpc_verify.certify.checklist import run_checklist
from rnmpc_verify.testing import any_design
out = []
@seed(0)
@settings(max_examples={designs}, database=None, phases=[Phase.generate],
          suppress_health_check=list(HealthCheck), deadline=None)
@given(any_design())
def collect(d):
    if len(out) < {designs}:
        out.append(d)
collect()
cpu, wall = [], []
for d in out:
    c0, t0 = time.process_time(), time.perf_counter()
    run_checklist(d).to_json()
    cpu.append(time.process_time() - c0); wall.append(time.perf_counter() - t0)
cpu.sort()
print(json.dumps({{"cpu": sum(cpu) / len(cpu), "wall": sum(wall) / len(wall),
                  "note": f"per design, mean; CPU max {{cpu[-1]:.2f}} s, p50 {{cpu[len(cpu) // 2]:.2f}} s"}}))
"""


def workloads(rows: int, designs: int) -> dict[str, tuple[str, list[str] | str]]:
    return {
        "sim-rnmpc": ("py", _SIM.format(name="rnmpc")),
        "sim-dva": ("py", _SIM.format(name="dva")),
        "campaign-row": ("py", _ROWS.format(rows=rows)),
        "check": ("cmd", ["-m", "rnmpc_verify.cli", "check"]),
        "check-repaired": (
            "cmd",
            ["-m", "rnmpc_verify.cli", "check", "rnmpc_verify/presets/tase2024_repaired.toml", "--format", "json"],
        ),
        "recheck-repaired": ("cmd", ["-m", "rnmpc_verify.cli", "recheck", "reports/tase2024_repaired/evidence.json"]),
        "check-designs": ("py", _DESIGNS.format(designs=designs)),
    }


def export(commit: str, into: Path) -> Path:
    """The tree of ``commit`` under ``into`` (git archive | tar)."""
    into.mkdir(parents=True)
    arch = subprocess.run(["git", "-C", str(ROOT), "archive", commit], capture_output=True, check=False)
    if arch.returncode != 0:
        raise SystemExit(f"compare: git archive {commit}: {arch.stderr.decode().strip()}")
    subprocess.run(["tar", "-x", "-C", str(into)], input=arch.stdout, check=True)
    return into


def _digest(text: str) -> str:
    """sha256 (12 hex digits) of a JSON document without its ``elapsed_s`` fields (run times)."""

    def strip(o: object) -> object:
        if isinstance(o, dict):
            return {k: strip(v) for k, v in o.items() if k != "elapsed_s"}
        return [strip(v) for v in o] if isinstance(o, list) else o

    try:
        doc = json.loads(text)
    except ValueError:
        return "not JSON"
    return hashlib.sha256(json.dumps(strip(doc), sort_keys=True).encode()).hexdigest()[:12]


def measure(tree: Path, kind: str, what: list[str] | str) -> dict:
    """One fresh interpreter on ``tree``: the timed part's CPU and wall, the whole process's CPU."""
    env = {**os.environ, "PYTHONPATH": str(tree)}
    argv = [sys.executable, "-c", what] if kind == "py" else [sys.executable, *what]
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run(argv, cwd=tree, env=env, capture_output=True, text=True, check=False)
    wall = time.perf_counter() - t0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    proc_cpu = (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
    if kind == "cmd":
        ok = proc.returncode in (0, 1)  # check: 1 is a verdict, not a failure
        note = f"exit {proc.returncode}" if ok else proc.stderr.strip()[-200:]
        if ok and "--format" in what:
            note += f", document {_digest(proc.stdout)}"
        elif ok and proc.stdout.strip():
            note += f": {proc.stdout.strip().splitlines()[-1][:120]}"
        return {"ok": ok, "cpu": proc_cpu, "wall": wall, "proc_cpu": proc_cpu, "note": note}
    try:
        out = json.loads(proc.stdout.strip().splitlines()[-1])
    except (IndexError, ValueError):
        return {"ok": False, "cpu": float("nan"), "wall": float("nan"), "proc_cpu": proc_cpu,
                "note": (proc.stderr.strip().splitlines() or ["no output"])[-1][:200]}
    return {"ok": True, **out, "proc_cpu": proc_cpu}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("old", help="the older commit (any git revision)")
    ap.add_argument("--workloads", default="sim-rnmpc,sim-dva")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--rows", type=int, default=4, help="campaign rows per campaign-row run")
    ap.add_argument("--designs", type=int, default=5, help="random designs per check-designs run")
    a = ap.parse_args()
    table = workloads(a.rows, a.designs)
    names = [w.strip() for w in a.workloads.split(",") if w.strip()]
    bad = [w for w in names if w not in table]
    if bad:
        raise SystemExit(f"compare: unknown workload(s) {', '.join(bad)}; workloads are {', '.join(table)}")
    rev = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", a.old], capture_output=True,
                         text=True, check=False).stdout.strip() or a.old
    print(f"current tree {ROOT} against {a.old} ({rev}); {a.repeats} runs each, alternating; "
          f"{load_average()} at the start")
    with tempfile.TemporaryDirectory(prefix="rnmpc-compare-") as tmp:
        old = export(a.old, Path(tmp) / "old")
        trees = {"current": ROOT, "old": old}
        for t in trees.values():
            print(precompile(t))
        print(f"{'workload':<14} {'tree':<8} {'CPU [s]':>9} {'wall [s]':>9} {'process CPU':>12}  note")
        for w in names:
            kind, what = table[w]
            got: dict[str, list[dict]] = {"current": [], "old": []}
            for r in range(a.repeats):
                for t in (("old", "current") if r % 2 == 0 else ("current", "old")):
                    got[t].append(measure(trees[t], kind, what))
            med = {}
            for t in ("old", "current"):
                runs = [g for g in got[t] if g["ok"]]
                if not runs:
                    print(f"{w:<14} {t:<8} {'failed':>9}  {got[t][-1]['note']}")
                    continue
                med[t] = {k: statistics.median(g[k] for g in runs) for k in ("cpu", "wall", "proc_cpu")}
                m = med[t]
                print(f"{w:<14} {t:<8} {m['cpu']:>9.3f} {m['wall']:>9.3f} {m['proc_cpu']:>12.3f}  "
                      f"{runs[-1].get('note', '')}")
            if len(med) == 2:
                o, c = med["old"], med["current"]
                print(f"{w:<14} {'ratio':<8} {c['cpu'] / o['cpu']:>9.2f} {c['wall'] / o['wall']:>9.2f} "
                      f"{c['proc_cpu'] / o['proc_cpu']:>12.2f}  current / old (below 1: faster)")
    print(f"{load_average()} at the end")


if __name__ == "__main__":
    main()
