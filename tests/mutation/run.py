"""Mutation testing of the kernel, the terrain and leg-switch code, the theory and the proof
obligations with mutmut 3 (``.ci/mutation [GROUP ...]``; the nightly profile, never the default
test run).

Each group of ``groups.toml`` runs on a scratch copy of the work tree (tracked and untracked,
not ignored, files), with ``[tool.mutmut]`` of pyproject.toml narrowed to the group's modules
and targeted tests, so a mutant runs in seconds. The score of a group is
(killed + timed out) / (mutants checked - those recorded as equivalent in ``equivalent.md``)
(``--minutes`` stops a group early: its unchecked mutants are reported, not scored;
``--sample N`` checks a seeded random sample of N of the group's mutants, and the score is then an
estimate with its 95 % Wilson interval, for groups whose tests are too slow to run every mutant); a mutant
that survives and is not recorded there is a finding: kill it with a test that says why it is
wrong, or record why it is equivalent.
"""

from __future__ import annotations

import argparse
import fnmatch
import json
import math
import os
import random
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import tomllib
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
NAME = re.compile(r"`(rnmpc_verify\.[\w.]+__mutmut_\d+)`")


def _toml_value(v: object) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(f"no TOML form for {v!r}")


def _narrow(pyproject: Path, mutate: list[str], tests: list[str]) -> None:
    """Replace the [tool.mutmut] table (the file's last) by the group's."""
    text = pyproject.read_text("utf-8")
    cfg = dict(tomllib.loads(text)["tool"]["mutmut"])
    cfg["only_mutate"], cfg["pytest_add_cli_args_test_selection"] = mutate, tests
    head = text[: text.index("[tool.mutmut]")]
    body = "".join(f"{k} = {_toml_value(v)}\n" for k, v in cfg.items())
    pyproject.write_text(head + "[tool.mutmut]\n" + body, "utf-8")


def _copy_tree(dest: Path) -> None:
    files = subprocess.run(
        ["git", "ls-files", "-co", "--exclude-standard", "-z"], cwd=ROOT, check=True, capture_output=True
    ).stdout.split(b"\0")
    for f in files:
        if not f:
            continue
        src = ROOT / os.fsdecode(f)
        if src.is_file():
            (dest / os.fsdecode(f)).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dest / os.fsdecode(f))


def equivalent() -> set[str]:
    """The names recorded as equivalent (or as work limits); those after a line that starts with
    "Not equivalent" (up to the next heading) are findings, which stay in the score."""
    names: set[str] = set()
    finding = False
    for line in (HERE / "equivalent.md").read_text("utf-8").splitlines():
        if line.startswith("#"):
            finding = False
        elif line.startswith("Not equivalent"):
            finding = True
        if not finding:
            names.update(NAME.findall(line))
    return names


STATUSES = ("killed", "timeout", "survived", "no tests", "not checked", "suspicious", "skipped", "segfault")


def run_group(
    name: str,
    spec: dict,
    work: Path,
    children: int,
    minutes: float | None,
    rescore: bool = False,
    sample: tuple[int, int] | None = None,
    only: list[str] | None = None,
) -> dict:
    dest = work / name
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}  # the copy, not the tree
    exe = Path(sys.executable).with_name("mutmut")
    if not rescore:
        _mutate(dest, spec, env, exe, children, minutes, sample, only)
    return _score(name, spec, dest, env, exe)


# no mutant has this name: `mutmut run` with it generates the mutants and runs the clean tests
# (mutmut's per-function test selection) and checks none
NO_MUTANT = "rnmpc_verify.__no_such_function__mutmut_0"


def _mutmut(dest: Path, env: dict, exe: Path, args: list[str], log_name: str, minutes: float | None) -> None:
    with open(dest / log_name, "w") as log:
        proc = subprocess.Popen(
            ["nice", "-n", "10", str(exe), "run", *args],
            cwd=dest,
            env=env,
            stdout=log,
            stderr=subprocess.STDOUT,
            start_new_session=True,
        )
        try:
            proc.wait(timeout=None if minutes is None else 60 * minutes)
        except subprocess.TimeoutExpired:  # a partial run: the unchecked mutants are counted so
            os.killpg(proc.pid, signal.SIGTERM)
            proc.wait()


def sample_names(names: list[str], n: int, seed: int) -> list[str]:
    """A seeded sample of ``n`` mutant names: the same names for the same mutants and seed."""
    return sorted(random.Random(seed).sample(sorted(names), min(n, len(names))))


def _mutate(
    dest: Path,
    spec: dict,
    env: dict,
    exe: Path,
    children: int,
    minutes: float | None,
    sample: tuple[int, int] | None = None,
    only: list[str] | None = None,
) -> None:
    shutil.rmtree(dest, ignore_errors=True)
    dest.mkdir(parents=True)
    _copy_tree(dest)
    _narrow(dest / "pyproject.toml", spec["mutate"], spec["tests"])
    if sample is None and only is None:
        _mutmut(dest, env, exe, ["--max-children", str(children)], "mutmut.log", minutes)
        return
    _mutmut(dest, env, exe, ["--max-children", str(children), NO_MUTANT], "mutmut_generate.log", None)
    names = [n for n in _statuses(dest, env, exe) if only is None or any(fnmatch.fnmatchcase(n, g) for g in only)]
    chosen = sorted(names) if sample is None else sample_names(names, *sample)
    if not chosen:  # mutmut runs every mutant when given none: refuse, never a silent full run
        raise SystemExit(f"{dest.name}: no mutant matches --only {only} (or the sample is empty)")
    (dest / "sample.json").write_text(
        json.dumps({"n": None if sample is None else sample[0], "seed": None if sample is None else sample[1],
                    "only": only, "mutants": chosen})
    )
    _mutmut(dest, env, exe, ["--max-children", str(children), *chosen], "mutmut.log", minutes)


def _statuses(dest: Path, env: dict, exe: Path) -> dict[str, str]:
    res = subprocess.run(
        [str(exe), "results", "--all", "true"], cwd=dest, env=env, capture_output=True, text=True, check=False
    ).stdout
    return dict((m.group(1), m.group(2).strip()) for m in re.finditer(r"^\s*(\S+): (.+)$", res, re.M))


def recheck_fresh(
    dest: Path, spec: dict, env: dict, names: list[str], timeout: float = 900.0
) -> dict[str, int]:
    """Run the group's whole test selection once per mutant in ``names``, each in a fresh pytest
    process (``MUTANT_UNDER_TEST`` set), and write a failing run into mutmut's results as killed.

    mutmut picks a mutant's tests by which tests called the function in its clean run, and a
    session or module fixture's calls are charged to the first test that used it: a mutant in
    code that only a fixture reaches is run against tests that never look at its result, and
    "survives". A fresh process with every test of the selection has no such blind spot (nor any
    memo of the clean run). Returns each mutant's pytest exit code (1: killed)."""
    mutants = dest / "mutants"
    metas = {}
    for meta in mutants.rglob("*.py.meta"):
        for k in json.loads(meta.read_text())["exit_code_by_key"]:
            metas[k] = meta
    out = {}
    for name in names:
        run_env = {**env, "MUTANT_UNDER_TEST": name}
        try:
            rc = subprocess.run(
                ["nice", "-n", "10", sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider",
                 "-p", "no:randomly", *spec["tests"]],
                cwd=mutants, env=run_env, capture_output=True, timeout=timeout, check=False,
            ).returncode  # fmt: skip
        except subprocess.TimeoutExpired:
            rc = 36  # mutmut's timeout
        out[name] = rc
        if rc in (1, 36) and name in metas:
            data = json.loads(metas[name].read_text())
            data["exit_code_by_key"][name] = rc
            metas[name].write_text(json.dumps(data, indent=4))
    return out


def wilson(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """The 95 % Wilson score interval of a proportion k / n (a sampled mutation score)."""
    if n == 0:
        return (0.0, 1.0)
    p = k / n
    c = (p + z * z / (2 * n)) / (1 + z * z / n)
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return (max(0.0, c - h), min(1.0, c + h))


def _score(name: str, spec: dict, dest: Path, env: dict, exe: Path) -> dict:
    status = _statuses(dest, env, exe)
    picked = dest / "sample.json"
    chosen = json.loads(picked.read_text()) if picked.exists() else None
    sampled = chosen["mutants"] if chosen is not None else None
    # a random sample has an interval; an --only selection alone is every mutant of its functions
    is_sample = chosen is not None and chosen.get("n") is not None
    if sampled is not None:  # the sample's mutants alone are scored
        status = {k: v for k, v in status.items() if k in set(sampled)}
    stats = {k: sum(v == k for v in status.values()) for k in STATUSES}
    stats["total"] = len(status)
    eq = equivalent()
    live = sorted(n for n, s in status.items() if s in ("survived", "no tests"))
    recorded = [n for n in live if n in eq]
    unexplained = [n for n in live if n not in eq]
    detected = stats["killed"] + stats["timeout"]
    scored = stats["total"] - stats["not checked"] - stats["skipped"] - len(recorded)
    return {
        "group": name,
        "modules": spec["mutate"],
        **stats,
        "equivalent": len(recorded),
        "score": detected / scored if scored else 1.0,
        "sampled": is_sample,
        "selected": None if chosen is None else chosen.get("only"),
        "interval": wilson(detected, scored) if is_sample else None,
        "unexplained_survivors": unexplained,
        "survivors": live,
        "work": str(dest),
    }


def main(argv: list[str] | None = None) -> int:
    groups = tomllib.loads((HERE / "groups.toml").read_text("utf-8"))
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("groups", nargs="*", help=f"groups to run (default: all of {', '.join(groups)})")
    ap.add_argument("--work", type=Path, default=Path(tempfile.gettempdir()) / "rnmpc-mutation")
    ap.add_argument("--max-children", type=int, default=1)
    ap.add_argument("--target", type=float, default=0.95, help="exit 1 below this score")
    ap.add_argument(
        "--rescore",
        action="store_true",
        help="score the last run of each group again (after equivalent.md changed)",
    )
    ap.add_argument(
        "--minutes",
        type=float,
        default=None,
        help="stop each group after this long (a partial score: its unchecked mutants are counted)",
    )
    ap.add_argument(
        "--sample",
        type=int,
        default=None,
        metavar="N",
        help="check a seeded random sample of N mutants per group (the score is an estimate)",
    )
    ap.add_argument("--seed", type=int, default=0, help="the sample's seed")
    ap.add_argument(
        "--only",
        action="append",
        default=None,
        metavar="GLOB",
        help="check only the mutants whose names match one of these globs (repeatable; e.g. "
        "'rnmpc_verify.kernel.certs.x__complete__mutmut_*'): the functions a change touched; the score is theirs",
    )
    ap.add_argument(
        "--recheck-survivors",
        action="store_true",
        help="after the run, re-run each survivor against the group's whole test selection in a "
        "fresh process (mutmut's per-test selection misses what only a fixture reaches)",
    )
    a = ap.parse_args(argv)
    unknown = [g for g in a.groups if g not in groups]
    if unknown:
        print(f"unknown group {unknown[0]!r}; groups are {', '.join(groups)}", file=sys.stderr)
        return 2
    out = []
    for g in a.groups or groups:
        sample = None if a.sample is None else (a.sample, a.seed)
        res = run_group(g, groups[g], a.work, a.max_children, a.minutes, a.rescore, sample, a.only)
        if a.recheck_survivors and res["unexplained_survivors"]:
            env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
            got = recheck_fresh(a.work / g, groups[g], env, res["unexplained_survivors"])
            print(f"{g}: {sum(rc in (1, 36) for rc in got.values())} of {len(got)} survivors killed afresh")
            exe = Path(sys.executable).with_name("mutmut")
            res = _score(g, groups[g], a.work / g, env, exe)
        out.append(res)
        (a.work / "summary.json").write_text(json.dumps(out, indent=2))
    (a.work / "summary.json").write_text(json.dumps(out, indent=2))
    print(
        f"{'group':<12} {'mutants':>7} {'checked':>7} {'killed':>6} {'timeout':>7} {'survived':>8} "
        f"{'no tests':>8} {'equiv.':>6} {'score':>7}"
    )
    for r in out:
        checked = r["total"] - r["not checked"] - r["skipped"]
        print(
            f"{r['group']:<12} {r['total']:>7} {checked:>7} {r['killed']:>6} {r['timeout']:>7} "
            f"{r['survived']:>8} {r['no tests']:>8} {r['equivalent']:>6} {100 * r['score']:>6.1f}%"
            + (
                f"  (a sample: 95 % interval {100 * r['interval'][0]:.1f} to {100 * r['interval'][1]:.1f} %)"
                if r["sampled"]
                else f"  (every mutant of the functions matching {', '.join(r['selected'])})"
                if r.get("selected")
                else ""
            )
        )
        for n in r["unexplained_survivors"]:
            print(f"  survived, not recorded as equivalent: {n}  (mutmut show {n}, in {r['work']})")
    return 0 if all(r["score"] >= a.target for r in out) else 1


if __name__ == "__main__":
    sys.exit(main())
