"""Determinism by work: the same answers, byte for byte, on a quiet machine and with every core busy.

Budgets are counted work (certify/work.py) and every solver stops by its iteration count (control/solvers.py),
so neither a verdict, a margin, a certificate nor a trajectory may move when another process takes the
CPUs. Each test runs its job quietly, then again beside one busy loop per core, and compares the bytes
(the check document without its ``elapsed_s`` fields, the only wall-clock numbers it holds).
"""

from __future__ import annotations

import contextlib
import json
import os
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SIM_TESTS = ROOT / "tests" / "unit" / "sim"


@contextlib.contextmanager
def cpu_hog() -> Iterator[None]:
    """One busy Python loop per core (at least two), ended on exit."""
    procs = [
        subprocess.Popen([sys.executable, "-c", "while True: pass"])
        for _ in range(max(2, os.cpu_count() or 2))
    ]
    try:
        yield
    finally:
        for p in procs:
            p.kill()
        for p in procs:
            p.wait()


def _env() -> dict[str, str]:
    return {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), str(SIM_TESTS)])}


def _strip_times(obj):  # noqa: ANN001, ANN202
    if isinstance(obj, dict):
        return {k: _strip_times(v) for k, v in obj.items() if k != "elapsed_s"}
    if isinstance(obj, list):
        return [_strip_times(v) for v in obj]
    return obj


def _leaves(obj, path=""):  # noqa: ANN001, ANN202
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield from _leaves(v, f"{path}/{k}")
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            yield from _leaves(v, f"{path}/{i}")
    else:
        yield path, obj


def _first_differences(a: str, b: str, n: int = 8) -> list[str]:
    la, lb = dict(_leaves(json.loads(a))), dict(_leaves(json.loads(b)))
    keys = sorted(set(la) | set(lb))
    return [f"{k}: {la.get(k)!r} != {lb.get(k)!r}" for k in keys if la.get(k) != lb.get(k)][:n]


def _check_bytes(preset: str) -> tuple[int, str]:
    cmd = [sys.executable, "-m", "rnmpc_verify.cli", "check", preset, "--format", "json"]
    out = subprocess.run(cmd, cwd=ROOT, env=_env(), capture_output=True, text=True, timeout=3600)
    assert out.returncode in (0, 1), out.stderr[-2000:]
    return out.returncode, json.dumps(_strip_times(json.loads(out.stdout)), sort_keys=True)


_LOOP = (
    "import json, sys; from make_loop_golden import run; from rnmpc_verify.design import load_preset; "
    "sys.stdout.write(json.dumps(run(load_preset(), sys.argv[1]), sort_keys=True))"
)


def _loop_bytes(name: str) -> str:
    out = subprocess.run(
        [sys.executable, "-c", _LOOP, name],
        cwd=ROOT,
        env=_env(),
        capture_output=True,
        text=True,
        timeout=3600,
    )
    assert out.returncode == 0, out.stderr[-2000:]
    return out.stdout


@pytest.mark.slow
@pytest.mark.parametrize("name", ["rnmpc", "dva"])
def test_loop_golden_is_the_same_with_every_core_busy(name):
    """The preset's closed loop (the loop golden's run: statuses, fallback events, commands, metrics)."""
    quiet = _loop_bytes(name)
    with cpu_hog():
        loaded = _loop_bytes(name)
    assert loaded == quiet
    gold = json.loads((SIM_TESTS / "loop_golden.json").read_text("utf-8"))
    assert json.loads(quiet)["chain"] == gold[f"{name}/seed0"]["chain"]


@pytest.mark.slow
@pytest.mark.parametrize(
    "preset", ["rnmpc_verify/presets/tase2024.toml", "rnmpc_verify/presets/tase2024_repaired.toml"]
)
def test_check_is_the_same_with_every_core_busy(preset):
    """`check --format json`: verdicts, margins, evidence and certificates, byte for byte."""
    quiet = _check_bytes(preset)
    with cpu_hog():
        loaded = _check_bytes(preset)
    assert loaded[0] == quiet[0]
    assert loaded[1] == quiet[1], _first_differences(quiet[1], loaded[1])
