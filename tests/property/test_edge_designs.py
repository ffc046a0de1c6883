"""Designs at the edges of what the computation can take get an answer: exit 0, 1 or 2, never
an internal error (exit 3) nor a signal, within a memory and time bound.

The CLI runs in a subprocess under resource limits (address space, CPU time) and a generous
hang guard; the edges are denormals, 1e+-300, the smallest accepted magnitude and just below
it, huge integers, sizes at and past their limits. ``test_edge_design_sweep`` is the big sweep
(slow, nightly); the default run has the issue's reproductions and a few drawn designs.
"""

from __future__ import annotations

import copy
import os
import resource
import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from rnmpc_verify import load_preset
from rnmpc_verify.design import MAX_HORIZON, MAX_WAYPOINTS, MIN_MAGNITUDE
from rnmpc_verify.pathfollow.repair import to_toml

PRESET_RAW = load_preset().raw
MEMORY_BYTES = 4 * 2**30  # a run that needs more is refused, not allowed to exhaust the machine
CPU_S = 900  # generous hang guards, never an assertion on time
WALL_S = 1800

#: the keys a design's numbers sit at (file units), with a scalar or list shape.
NUMERIC_KEYS = [
    "vehicle.collision_radius",
    "vehicle.sonar_offset",
    "limits.surge_min",
    "limits.surge_max",
    "limits.pitch_rate_max_deg",
    "limits.heave_max",
    "mpc.dt",
    "mpc.safe_distance",
    "mpc.Q",
    "mpc.R",
    "mpc.P",
    "terminal.k1",
    "terminal.k2",
    "terminal.epsilon",
    "terminal.epsilon_f",
    "sonar.beam_step_deg",
    "sonar.range",
    "sonar.rate_hz",
    "mission.arrival_radius",
    "mission.waypoint_x",
    "disturbance.period",
    "dva.gain",
]

EDGE_VALUES = [
    5e-324,
    2.2250738585072014e-308,
    1e-300,
    MIN_MAGNITUDE * 0.99,
    MIN_MAGNITUDE,
    MIN_MAGNITUDE * 1.01,
    1e-60,
    1e-15,
    1e30,
    1e300,
    -1e-300,
    0.0,
    10**400,
    10**30,
    3,
]


def _set(raw: dict, key: str, value: object) -> None:
    if key == "mission.waypoint_x":  # the first leg's length: the first waypoint's x
        try:
            raw["mission"]["waypoints"][0][0] = raw["mission"]["start"][0] + value
        except OverflowError:  # a 400-digit integer: the value itself
            raw["mission"]["waypoints"][0][0] = value
        return
    sec, leaf = key.split(".")
    old = raw[sec].get(leaf)
    if isinstance(old, list):
        value = [value] * len(old)
    raw[sec][leaf] = value


@st.composite
def edge_raw(draw) -> dict:
    """A design file with one to three numbers at an edge, or a size at or past its limit."""
    raw = copy.deepcopy(PRESET_RAW)
    kind = draw(st.sampled_from(["numbers", "numbers", "numbers", "horizon", "waypoints"]))
    if kind == "horizon":
        raw["mpc"]["horizon"] = draw(
            st.sampled_from([1, MAX_HORIZON, MAX_HORIZON + 1, 500, 100_000, 10**6, 10**9])
        )
    elif kind == "waypoints":
        n = draw(st.sampled_from([MAX_WAYPOINTS, MAX_WAYPOINTS + 1]))
        raw["mission"]["waypoints"] = [[1600.0 + 5.0 * i, 1300.0] for i in range(n)]
    for key in draw(st.lists(st.sampled_from(NUMERIC_KEYS), min_size=1, max_size=3, unique=True)):
        _set(raw, key, draw(st.sampled_from(EDGE_VALUES)))
    return raw


def _limits() -> None:
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_BYTES, MEMORY_BYTES))
    resource.setrlimit(resource.RLIMIT_CPU, (CPU_S, CPU_S))


def run_cli(args: list[str], cwd: Path) -> tuple[int, str]:
    """(exit status, last stderr line) of ``rnmpc-verify ARGS`` under the limits; a signal is a
    negative status."""
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join([str(Path(__file__).parents[2]), os.environ.get("PYTHONPATH", "")]),
    }
    p = subprocess.run(
        [sys.executable, "-m", "rnmpc_verify.cli", *args],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=WALL_S,
        preexec_fn=_limits,
        env=env,
    )
    lines = p.stderr.strip().splitlines()
    return p.returncode, lines[-1] if lines else ""


COMMANDS = {
    "design show": lambda f, d: ["design", "show", str(f)],
    "check": lambda f, d: ["check", str(f), "--budget", "0.01"],
    "prove": lambda f, d: ["prove", str(f)],
    "simulate": lambda f, d: ["simulate", str(f), "--controller", "dva", "-o", str(d / "sim")],
    "report": lambda f, d: ["report", str(f), "--no-sim", "--budget", "0.01", "-o", str(d / "report")],
}


def answer(raw: dict, command: str, tmp: Path) -> tuple[int, str]:
    f = tmp / "edge.toml"
    f.write_text(to_toml(raw))
    return run_cli(COMMANDS[command](f, tmp), tmp)


def _assert_answered(rc: int, line: str, what: str) -> None:
    assert rc in (0, 1, 2), f"{what}: exit {rc} ({line})"


# --------------------------------------------------------------------------- the reproductions

REPRODUCTIONS = [
    ("sonar.beam_step_deg", 5e-324, "[sonar].beam_step_deg"),
    ("mpc.Q", 10**400, "[mpc].Q[0]"),
    ("mpc.horizon", 10**6, "[mpc].horizon"),
    ("mpc.horizon", 10**9, "[mpc].horizon"),
    ("mpc.horizon", 100_000, "[mpc].horizon"),
    ("mpc.horizon", 500, "[mpc].horizon"),
    ("terminal.epsilon", 1e-300, "[terminal].epsilon"),
    ("mpc.dt", 5e-324, "[mpc].dt"),
]


def _main(args: list[str]) -> tuple[int, str]:
    """(exit status, stderr) of the CLI in this process (validation refuses before any work)."""
    import io

    from rnmpc_verify.cli import main

    out, err = io.StringIO(), io.StringIO()
    return main(args, out, err), err.getvalue()


@pytest.mark.parametrize(
    "key,value,named", REPRODUCTIONS, ids=[f"{k}={str(v)[:12]}" for k, v, _ in REPRODUCTIONS]
)
def test_the_reported_designs_are_refused_by_name(key, value, named, tmp_path):
    """Each design the review crashed or aborted with is refused, exit 2, naming the key."""
    raw = copy.deepcopy(PRESET_RAW)
    if key == "mpc.Q":
        raw["mpc"]["Q"] = [value, 0.06, 0.06]
    else:
        _set(raw, key, value)
    f = tmp_path / "edge.toml"
    f.write_text(to_toml(raw))
    for command in ("design show", "check"):
        rc, err = _main(COMMANDS[command](f, tmp_path))
        assert rc == 2, (command, rc, err)
        assert named in err and "Traceback" not in err and len(err.strip().splitlines()) == 1


@pytest.mark.parametrize("budget", ["inf", "1e400", "nan", "-inf"])
def test_a_non_finite_budget_is_refused(budget):
    """--budget inf (or 1e400) is a usage error (exit 2), not an OverflowError (exit 3)."""
    rc, err = _main(["check", "--budget", budget])
    assert rc == 2 and "--budget" in err


@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(raw=edge_raw())
def test_design_show_answers_every_edge_design(raw, tmp_path):
    """Property: design show answers every edge design with exit 0 or 2, within the limits."""
    rc, line = answer(raw, "design show", tmp_path)
    assert rc in (0, 2), f"exit {rc} ({line})"


@pytest.mark.slow
@pytest.mark.nightly
@settings(
    max_examples=int(os.environ.get("RNMPC_EDGE_SWEEP", "500")),
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(raw=edge_raw(), command=st.sampled_from(sorted(COMMANDS)))
def test_edge_design_sweep(raw, command, tmp_path):
    """Property: every command answers every edge design with exit 0, 1 or 2 (never 3, never a
    signal) under a 4 GiB address space and a CPU-time guard."""
    rc, line = answer(raw, command, tmp_path)
    _assert_answered(rc, line, command)
