"""The README's timing table, measured: every command it times, one fresh process each (a script,
never a timed test).

Each workload is the command as a user types it (``python -m rnmpc_verify.cli ...`` in a fresh
interpreter, output into a temporary directory). Per workload it records the wall time, the CPU time
of the child (user + sys: the work, which the machine's load does not change much) and the machine's
load around it: the 1-minute load average just before the run (the others' load: this script is idle
then) and the others' load over the run, estimated as the 1-minute average at its end less the run's
own mean parallelism (CPU / wall). A row is labelled ``quiet`` only when both stay below
``QUIET_LOAD`` (half a core); otherwise ``loaded``, with the numbers, so that a wall time measured
under load is never read as a quiet machine's.

``--write-readme`` replaces the table between the README's two ``timings`` markers with the rows
measured now (a workload not run this time keeps its old row, with its old date and load), so the
README's figures come from this script only.

Usage::

    python benchmarks/bench_readme.py                       # the fast workloads (a few minutes)
    python benchmarks/bench_readme.py --workloads all       # also check/report of the repaired preset
    python benchmarks/bench_readme.py --workloads check,report --write-readme

The slow workloads (``check-repaired``, ``report-repaired``: minutes each; ``repair`` and
``campaign-adversarial``: an hour and a quarter of an hour on two cores) run only when named.
"""

from __future__ import annotations

import argparse
import datetime as dt
import json
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import asdict, dataclass
from pathlib import Path

from _measure import Span, precompile

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
REPAIRED = "rnmpc_verify/presets/tase2024_repaired.toml"
#: the load (runnable processes besides this run, 1-minute average) below which a row is "quiet"
QUIET_LOAD = 0.5
BEGIN = "<!-- timings: begin (written by benchmarks/bench_readme.py --write-readme) -->"
END = "<!-- timings: end -->"


@dataclass(frozen=True)
class Workload:
    name: str
    args: tuple[
        str, ...
    ]  # after ``rnmpc-verify``; "{out}" is a fresh directory, "{evidence}" a check document
    what: str
    slow: bool = False
    needs_evidence: bool = False


WORKLOADS: tuple[Workload, ...] = (
    Workload(
        "report", ("report", "-o", "{out}"), "`report -o DIR` (the main job: checklist, proofs, RNMPC vs DVA)"
    ),
    Workload("report-no-sim", ("report", "--no-sim", "-o", "{out}"), "`report --no-sim -o DIR`"),
    Workload("check", ("check",), "`check` (the preset, both readings)"),
    Workload("check-all", ("check", "--reading", "all"), "`check --reading all`"),
    Workload("recheck", ("recheck", "{evidence}"), "`recheck DIR/evidence.json`", needs_evidence=True),
    Workload("prove", ("prove",), "`prove`"),
    Workload(
        "simulate", ("simulate", "--controller", "rnmpc", "-o", "{out}"), "`simulate --controller rnmpc`"
    ),
    Workload("compare", ("compare", "-o", "{out}"), "`compare` (RNMPC vs DVA, one seed)"),
    Workload("check-repaired", ("check", REPAIRED), "`check` of the repaired preset", slow=True),
    Workload(
        "report-repaired",
        ("report", "-o", "{out}", "--repaired", REPAIRED),
        "`report -o DIR --repaired` (the reference report)",
        slow=True,
    ),
    Workload("repair", ("repair", "-o", "{out}"), "`repair` of the preset", slow=True),
    Workload(
        "campaign-adversarial",
        (
            "campaign",
            REPAIRED,
            "--adversarial-heave",
            "--scenarios",
            "240",
            "--falsify",
            "30",
            "--segments",
            "24",
            "--workers",
            "1",
            "-o",
            "{out}",
        ),
        "`campaign --adversarial-heave` (300 runs, one worker)",
        slow=True,
    ),
)
BY_NAME = {w.name: w for w in WORKLOADS}


@dataclass(frozen=True)
class Row:
    name: str
    what: str
    wall_s: float
    cpu_s: float
    load_before: float
    load_others: float  # over the run: the 1-min average at its end less its own parallelism
    exit_code: int
    date: str
    cores: int

    @property
    def quiet(self) -> bool:
        return self.load_before < QUIET_LOAD and self.load_others < QUIET_LOAD

    def cells(self) -> tuple[str, ...]:
        state = "quiet" if self.quiet else "loaded"
        return (
            self.what,
            duration(self.wall_s),
            duration(self.cpu_s),
            f"{state}: {self.load_before:.2f} before, {self.load_others:.2f} others during, "
            f"{self.cores} cores",
            str(self.exit_code),
            self.date,
        )


HEADER = ("command", "wall", "CPU (user + sys)", "machine load (1-min average)", "exit", "measured")


def duration(s: float) -> str:
    """``8.4 s``, ``3 min 12 s``, ``1 h 10 min``: the figure a reader compares with a stopwatch."""
    if s < 60:
        return f"{s:.1f} s"
    if s < 3600:
        m, sec = divmod(round(s), 60)
        return f"{m} min {sec} s"
    h, m = divmod(round(s / 60), 60)
    return f"{h} h {m} min"


def settle(limit_s: float) -> None:
    """Wait (at most ``limit_s``) for the 1-minute load average to fall below QUIET_LOAD: the
    previous workload's own run lifts it for about a minute, which is not another process's load."""
    t_end = time.monotonic() + limit_s
    while os.getloadavg()[0] >= QUIET_LOAD and time.monotonic() < t_end:
        time.sleep(2.0)


def measure(w: Workload, evidence: Path | None, keep: Path | None = None, settle_s: float = 0.0) -> Row:
    settle(settle_s)
    with tempfile.TemporaryDirectory(prefix="bench-readme-") as tmp:
        out = keep or Path(tmp) / "out"
        args = [a.replace("{out}", str(out)).replace("{evidence}", str(evidence or "")) for a in w.args]
        cmd = [sys.executable, "-m", "rnmpc_verify.cli", *args]
        before = os.getloadavg()[0]
        with Span() as sp:
            proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, env=dict(os.environ))
        after = os.getloadavg()[0]
    if proc.returncode not in (0, 1):
        raise SystemExit(f"{w.name} failed ({proc.returncode}): {proc.stderr[-2000:]}")
    own = sp.cpu / sp.wall if sp.wall > 0 else 0.0
    return Row(
        w.name,
        w.what,
        sp.wall,
        sp.cpu,
        before,
        max(0.0, after - own),
        proc.returncode,
        dt.date.today().isoformat(),
        os.cpu_count() or 0,
    )


def table(rows: list[Row]) -> str:
    lines = ["| " + " | ".join(HEADER) + " |", "|" + "---|" * len(HEADER)]
    lines += ["| " + " | ".join(r.cells()) + " |" for r in rows]
    return "\n".join(lines)


def machine() -> str:
    model = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{model}, {os.cpu_count()} cores, Python {platform.python_version()}"


def _old_rows(text: str) -> dict[str, str]:
    """The README table's current rows by their command cell (kept for workloads not re-run)."""
    if BEGIN not in text:
        return {}
    block = text.split(BEGIN, 1)[1].split(END, 1)[0]
    rows = {}
    for line in block.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) == len(HEADER) and cells[0] not in (HEADER[0], "---"):
            rows[cells[0]] = line
    return rows


def readme_block(rows: list[Row], old_text: str, where: str) -> str:
    """The README's block: the table (the rows measured now in workload order; older rows of other
    workloads kept) and one line on the machine."""
    new = {r.what: "| " + " | ".join(r.cells()) + " |" for r in rows}
    kept = _old_rows(old_text)
    lines = [BEGIN, "| " + " | ".join(HEADER) + " |", "|" + "---|" * len(HEADER)]
    for w in WORKLOADS:
        line = new.get(w.what) or kept.get(w.what)
        if line:
            lines.append(line)
    lines += [
        "",
        f"Last written on {where}. A row is `quiet` when the 1-minute load average before the run",
        "and the others' load during it (the average at its end less the run's own CPU/wall) are both",
        f"below {QUIET_LOAD}; a `loaded` row's wall time includes waiting for the cores, its CPU time",
        "is the work.",
        END,
    ]
    return "\n".join(lines)


def write_readme(rows: list[Row], path: Path = README) -> None:
    text = path.read_text(encoding="utf-8")
    if BEGIN not in text or END not in text:
        raise SystemExit(f"{path} has no timings markers ({BEGIN!r} ... {END!r})")
    head, rest = text.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    path.write_text(head + readme_block(rows, text, machine()) + tail, encoding="utf-8")


def parse_workloads(spec: str) -> list[Workload]:
    if spec == "all":
        return [w for w in WORKLOADS if w.name not in ("repair", "campaign-adversarial")]
    if spec == "fast":
        return [w for w in WORKLOADS if not w.slow]
    names = [n.strip() for n in spec.split(",") if n.strip()]
    bad = [n for n in names if n not in BY_NAME]
    if bad:
        raise SystemExit(f"unknown workload {bad[0]!r}; workloads: {', '.join(BY_NAME)}, fast, all")
    return [BY_NAME[n] for n in names]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--workloads", default="fast", help="comma-separated names, 'fast' (default) or 'all'")
    ap.add_argument("--write-readme", action="store_true", help="replace the README's timing table")
    ap.add_argument(
        "--settle",
        type=float,
        default=120.0,
        metavar="SECONDS",
        help="before each command, wait up to SECONDS for the 1-minute load to fall below "
        f"{QUIET_LOAD} (the previous command's own load; default 120, 0 = no wait)",
    )
    ap.add_argument("--save", metavar="FILE", help="also write the measured rows to FILE (JSON)")
    ap.add_argument(
        "--load", metavar="FILE", help="take the rows from FILE (written by --save) instead of measuring"
    )
    ap.add_argument(
        "--keep",
        metavar="NAME=DIR",
        action="append",
        default=[],
        help="write workload NAME's output into DIR instead of a temporary directory (e.g. "
        "report-repaired=reports/tase2024: the reference report, timed)",
    )
    args = ap.parse_args(argv)
    keep = {}
    for k in args.keep:
        name, sep, where = k.partition("=")
        if not sep or name not in BY_NAME or "{out}" not in BY_NAME[name].args:
            raise SystemExit(f"--keep {k!r}: expected NAME=DIR with NAME a workload that writes a directory")
        keep[name] = Path(where).resolve()
    print(f"machine: {machine()}")
    if not args.load:
        print(precompile(ROOT))
    if args.load:
        rows = [Row(**r) for r in json.loads(Path(args.load).read_text(encoding="utf-8"))]
    else:
        rows = run(parse_workloads(args.workloads), keep, args.settle)
    print()
    print(table(rows))
    if args.save:
        Path(args.save).write_text(json.dumps([asdict(r) for r in rows], indent=1) + "\n", encoding="utf-8")
    if args.write_readme:
        write_readme(rows)
        print(f"\nwrote the timing table into {README}")
    return 0


def run(todo: list[Workload], keep: dict[str, Path], settle_s: float = 0.0) -> list[Row]:
    evidence = None
    scratch = None
    if any(w.needs_evidence for w in todo):
        scratch = Path(tempfile.mkdtemp(prefix="bench-readme-ev-"))
        subprocess.run(
            [sys.executable, "-m", "rnmpc_verify.cli", "report", "--no-sim", "-o", str(scratch / "r")],
            cwd=ROOT,
            check=True,
            capture_output=True,
        )
        evidence = scratch / "r" / "evidence.json"
    rows = []
    try:
        for w in todo:
            r = measure(w, evidence, keep.get(w.name), settle_s)
            rows.append(r)
            print(" | ".join((w.name, *r.cells())), flush=True)
    finally:
        if scratch is not None:
            shutil.rmtree(scratch, ignore_errors=True)
    return rows


if __name__ == "__main__":
    sys.exit(main())
