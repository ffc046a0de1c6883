"""Issue 24's sweeps as a script that prints its figures (never a timed test).

``--edge N``: N edge designs (the strategy of ``tests/property/test_edge_designs.py``: numbers at
denormals, 1e+-300, the smallest accepted magnitude and just below it, huge integers; sizes at and
past their limits), each answered by the CLI commands of ``--commands`` (default: every one of
``design show``, ``prove``, ``check``, ``simulate``, ``report``). ``--heavy M`` gives ``check``,
``simulate`` and ``report`` only the first M designs that validate (every design refused by
name is still given to every command: that is cheap). Commands run one after the other over the
designs, ``design show`` first (it tells the valid designs). Each command runs in a forked child
of this process (the package imported once), under a 4 GiB address space and a CPU-time guard, so a
signal shows as a signal and a memory blow-up as a refusal; printed per command: the count, the
exit-code histogram (0, 1, 2; 3 an internal error; "signal N"), the largest wall time, CPU time
and RSS of one run.

``--recheck N``: recheck of check's own document on N random valid designs (the strategy of
``tests/property/test_recheck_own_document.py``), each in a forked child: the exit code and the
claims that were not verified.

Both write ``--out`` (JSON) after every design, so a run stopped by ``--minutes`` still reports
what ran. The properties are the nightly tests ``test_edge_design_sweep`` and
``test_recheck_sweep``; this is the same sweep with figures:

    nice -n 19 python benchmarks/edge_sweep.py --edge 500 --heavy 100 --recheck 200 --out sweep.json
"""

from __future__ import annotations

import argparse
import collections
import io
import json
import os
import resource
import signal
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):  # one thread: children fork
    os.environ.setdefault(_v, "1")

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "tests" / "property"))

from _measure import load_average  # noqa: E402

MEMORY_BYTES = 4 * 2**30
CPU_S = 900
WALL_S = 1800
HEAVY = ("check", "simulate", "report")


def _child(fn: Any, result: Path) -> int:
    """Run ``fn() -> (exit status, payload)`` in a forked child under the limits; (status, payload,
    wall s, CPU s, max RSS MiB); a signal is status -N."""
    t0 = time.perf_counter()
    pid = os.fork()
    if pid == 0:  # the child: limits, run, exit with the status (never return into the parent's code)
        code = 3
        try:
            resource.setrlimit(resource.RLIMIT_AS, (MEMORY_BYTES, MEMORY_BYTES))
            resource.setrlimit(resource.RLIMIT_CPU, (CPU_S, CPU_S))
            code, payload = fn()
            result.write_text(json.dumps(payload, default=str))
        except BaseException as e:  # noqa: BLE001 - reported as the internal error it is
            result.write_text(json.dumps(f"{type(e).__name__}: {str(e)[:300]}"))
        finally:
            os._exit(code)
    deadline = time.monotonic() + WALL_S
    while True:
        done, status, usage = os.wait4(pid, os.WNOHANG)
        if done:
            break
        if time.monotonic() > deadline:
            os.kill(pid, signal.SIGKILL)
        time.sleep(0.05)
    wall = time.perf_counter() - t0
    rc = -os.WTERMSIG(status) if os.WIFSIGNALED(status) else os.WEXITSTATUS(status)
    payload = json.loads(result.read_text()) if result.exists() and result.stat().st_size else None
    result.unlink(missing_ok=True)
    return rc, payload, wall, usage.ru_utime + usage.ru_stime, usage.ru_maxrss / 1024


def _cli(args: list[str]) -> Any:
    def run() -> tuple[int, str]:
        from rnmpc_verify.cli import main

        out, err = io.StringIO(), io.StringIO()
        rc = main(args, out, err)
        lines = err.getvalue().strip().splitlines()
        return rc, lines[-1] if lines else ""

    return run


def _draw(strategy: Any, n: int, seed_: int) -> list[Any]:
    """n examples of ``strategy`` from one seeded hypothesis run (reproducible by the seed)."""
    from hypothesis import HealthCheck, given, seed, settings

    got: list[Any] = []

    @seed(seed_)
    @settings(
        max_examples=n,
        deadline=None,
        database=None,
        suppress_health_check=list(HealthCheck),
    )
    @given(x=strategy)
    def collect(x: Any) -> None:
        got.append(x)

    collect()
    return got[:n]


class Stats:
    def __init__(self) -> None:
        self.rows: dict[str, dict[str, Any]] = {}

    def add(self, what: str, rc: int, wall: float, cpu: float, rss: float, line: str) -> None:
        r = self.rows.setdefault(
            what,
            {
                "runs": 0,
                "exit": collections.Counter(),
                "max_wall_s": 0.0,
                "max_cpu_s": 0.0,
                "max_rss_mib": 0.0,
                "bad": [],
            },
        )
        r["runs"] += 1
        r["exit"][str(rc) if rc >= 0 else f"signal {-rc}"] += 1
        r["max_wall_s"] = round(max(r["max_wall_s"], wall), 2)
        r["max_cpu_s"] = round(max(r["max_cpu_s"], cpu), 2)
        r["max_rss_mib"] = round(max(r["max_rss_mib"], rss), 1)
        if rc not in (0, 1, 2):
            r["bad"].append({"exit": rc, "line": line})

    def json(self) -> dict[str, Any]:
        return {k: {**v, "exit": dict(sorted(v["exit"].items()))} for k, v in self.rows.items()}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--edge", type=int, default=0, help="edge designs to draw")
    ap.add_argument("--heavy", type=int, default=None, help="valid edge designs the heavy commands answer")
    ap.add_argument("--commands", default="design show,prove,check,simulate,report")
    ap.add_argument("--recheck", type=int, default=0, help="valid designs whose own document is re-checked")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--minutes", type=float, default=None, help="stop after this long (partial counts)")
    ap.add_argument("--out", type=Path, default=Path("edge_sweep.json"))
    a = ap.parse_args()
    t_start = time.monotonic()
    stats = Stats()
    res: dict[str, Any] = {"edge_designs": 0, "valid_edge_designs": 0, "recheck": {}}
    commands = [c.strip() for c in a.commands.split(",") if c.strip()]

    def over() -> bool:
        return a.minutes is not None and time.monotonic() - t_start > 60 * a.minutes

    def write() -> None:
        res["commands"] = stats.json()
        res["wall_s"] = round(time.monotonic() - t_start, 1)
        res["machine"] = load_average()
        a.out.write_text(json.dumps(res, indent=1))

    import rnmpc_verify.cli  # noqa: F401 - imported once, before the children fork
    from rnmpc_verify.pathfollow.repair import to_toml

    tmp = Path(tempfile.mkdtemp(prefix="edge_sweep_"))
    if a.edge:
        from test_edge_designs import COMMANDS, edge_raw

        heavy_left = a.heavy if a.heavy is not None else a.edge
        raws = _draw(edge_raw(), a.edge, a.seed)
        files = []
        for i, raw in enumerate(raws):
            d = tmp / f"e{i}"
            d.mkdir()
            (d / "edge.toml").write_text(to_toml(raw))
            files.append(d / "edge.toml")
        res["edge_designs"] = len(files)
        valid: dict[int, bool] = {}
        # command by command, the cheap ones first over every design: a run stopped by --minutes
        # has answered the cheap commands for all of them
        for c in sorted(commands, key=lambda c: (c in HEAVY, commands.index(c))):
            done = 0
            for i, f in enumerate(files):
                if over():
                    break
                if c in HEAVY and valid.get(i) and done >= heavy_left:
                    continue
                rc, line, wall, cpu, rss = _child(_cli(COMMANDS[c](f, f.parent)), f.parent / "r.json")
                stats.add(c, rc, wall, cpu, rss, f"design {i}: {line}")
                done += bool(valid.get(i))
                if c == "design show":
                    valid[i] = rc == 0
                    res["valid_edge_designs"] = sum(valid.values())
                write()
    if a.recheck:
        from test_recheck_own_document import recheck_own, valid_designs

        rec = {
            "designs": 0,
            "exit": collections.Counter(),
            "not_verified": [],
            "max_wall_s": 0.0,
            "max_cpu_s": 0.0,
            "max_rss_mib": 0.0,
        }
        for i, design in enumerate(_draw(valid_designs(), a.recheck, a.seed + 1)):
            if over():
                break

            def run(design: Any = design) -> tuple[int, list]:
                _, rep = recheck_own(design)
                lines = [x for x in rep.lines if x.status != "verified"]
                return rep.exit_code, [[x.condition, x.reading, x.status, x.message[:160]] for x in lines]

            rc, bad, wall, cpu, rss = _child(run, tmp / "r.json")
            rec["designs"] += 1
            rec["exit"][str(rc) if rc >= 0 else f"signal {-rc}"] += 1
            rec["max_wall_s"] = round(max(rec["max_wall_s"], wall), 2)
            rec["max_cpu_s"] = round(max(rec["max_cpu_s"], cpu), 2)
            rec["max_rss_mib"] = round(max(rec["max_rss_mib"], rss), 1)
            if rc != 0:
                rec["not_verified"].append({"design": i, "exit": rc, "claims": bad})
            res["recheck"] = {**rec, "exit": dict(rec["exit"])}
            write()
    write()
    print(json.dumps({k: v for k, v in res.items()}, indent=1, default=str))
    bad = any(r["bad"] for r in stats.rows.values()) or any(k != "0" for k in res["recheck"].get("exit", {}))
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
