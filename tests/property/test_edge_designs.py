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
import random
import resource
import shutil
import subprocess
import sys
import time
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

import pytest
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import seed as hyp_seed
from hypothesis import strategies as st

from rnmpc_verify import load_preset
from rnmpc_verify.design import MAX_HORIZON, MAX_MAGNITUDE, MAX_WAYPOINTS, MIN_MAGNITUDE, design_from_dict
from rnmpc_verify.errors import DesignError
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
    "disturbance.amplitude",  # 1e30 m/s pushed the vehicle to z = 1e26 m: the figure's transform was singular
    "dva.gain",
    "dva.lookahead",
    "dva.margin",
    "dva.blend_time",
    "dva.trigger_distance",
    "limits.pitch_max_deg",
    "terminal.pitch_max_deg",
    "sonar.half_swath_deg",
]

#: values just past an edge: validation must refuse them by name (exit 2).
PAST_EDGES = [
    5e-324,
    2.2250738585072014e-308,
    1e-300,
    MIN_MAGNITUDE * 0.99,
    1e300,
    MAX_MAGNITUDE * 1.01,
    -1e-300,
    10**400,
]
#: values at an edge the rules accept (for most keys): the computation must answer them.
AT_EDGES = [
    MIN_MAGNITUDE,
    MIN_MAGNITUDE * 1.01,
    1e-60,
    1e-15,
    0.0,
    3,
    10**30,
    MAX_MAGNITUDE,
]
EDGE_VALUES = PAST_EDGES + AT_EDGES
#: keys whose value is negative in a valid design (the terminal gains): an edge is drawn negated.
NEGATIVE_KEYS = {"terminal.k1", "terminal.k2"}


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
    """A design file with one to three numbers at an edge, or a size at or past its limit.

    Half the draws put every number at an edge the rules accept and sizes at their limit, so
    that about half the designs reach the computation (drawn from all edges alike, six in seven
    were refused by validation and the commands' work was hardly exercised); the other half
    mix in values and sizes just past an edge."""
    raw = copy.deepcopy(PRESET_RAW)
    accepted = draw(st.booleans())
    values = AT_EDGES if accepted else EDGE_VALUES
    kind = draw(st.sampled_from(["numbers", "numbers", "numbers", "horizon", "waypoints"]))
    if kind == "horizon":
        at = [1, 2, MAX_HORIZON]
        raw["mpc"]["horizon"] = draw(
            st.sampled_from(at if accepted else [*at, MAX_HORIZON + 1, 500, 100_000, 10**6, 10**9])
        )
    elif kind == "waypoints":
        n = draw(st.sampled_from([MAX_WAYPOINTS] if accepted else [MAX_WAYPOINTS, MAX_WAYPOINTS + 1]))
        raw["mission"]["waypoints"] = [[1600.0 + 5.0 * i, 1300.0] for i in range(n)]
    for key in draw(st.lists(st.sampled_from(NUMERIC_KEYS), min_size=1, max_size=3, unique=True)):
        value = draw(st.sampled_from(values))
        _set(raw, key, -value if key in NEGATIVE_KEYS and accepted else value)
    return raw


def _limits() -> None:
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_BYTES, MEMORY_BYTES))
    resource.setrlimit(resource.RLIMIT_CPU, (CPU_S, CPU_S))


@dataclass(frozen=True)
class Answer:
    """What one CLI run answered: exit status (a signal is negative), last stderr line, and the
    CPU seconds (user + system) and peak resident memory of the process."""

    rc: int
    line: str
    cpu_s: float
    rss_mb: float


def run_cli(args: list[str], cwd: Path) -> Answer:
    """``rnmpc-verify ARGS`` in a subprocess under the limits, reaped with wait4 for its own
    resource use."""
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join([str(Path(__file__).parents[2]), os.environ.get("PYTHONPATH", "")]),
    }
    with open(cwd / "stdout.txt", "w") as out, open(cwd / "stderr.txt", "w") as err:
        p = subprocess.Popen(
            [sys.executable, "-m", "rnmpc_verify.cli", *args],
            cwd=cwd,
            stdout=out,
            stderr=err,
            stdin=subprocess.DEVNULL,
            preexec_fn=_limits,
            env=env,
        )
        end = time.monotonic() + WALL_S
        while True:  # a hang guard, not a timing: past WALL_S the run is killed (a signal)
            pid, status, use = os.wait4(p.pid, os.WNOHANG)
            if pid:
                break
            if time.monotonic() > end:
                p.kill()
            time.sleep(0.05)
        p.returncode = os.waitstatus_to_exitcode(status)  # reaped here, not by Popen
    lines = (cwd / "stderr.txt").read_text(errors="replace").strip().splitlines()
    return Answer(
        p.returncode,
        lines[-1] if lines else "",
        use.ru_utime + use.ru_stime,
        use.ru_maxrss / 1024,  # KiB on Linux
    )


COMMANDS = {
    "design show": lambda f, d: ["design", "show", str(f)],
    "check": lambda f, d: ["check", str(f), "--budget", "0.01"],
    "prove": lambda f, d: ["prove", str(f)],
    "simulate": lambda f, d: ["simulate", str(f), "--controller", "dva", "-o", str(d / "sim")],
    "simulate rnmpc": lambda f, d: ["simulate", str(f), "-o", str(d / "sim")],  # the paper's controller
    "report": lambda f, d: ["report", str(f), "--no-sim", "--budget", "0.01", "-o", str(d / "report")],
}


def answer(raw: dict, command: str, tmp: Path) -> Answer:
    f = tmp / "edge.toml"
    f.write_text(to_toml(raw))
    return run_cli(COMMANDS[command](f, tmp), tmp)


# --------------------------------------------------------------------------- the reproductions

REPRODUCTIONS = [
    ("sonar.beam_step_deg", 5e-324, "[sonar].beam_step_deg"),
    ("mpc.Q", 10**400, "[mpc].Q[0]"),
    (
        "sonar.range",
        10**400,
        "[sonar].range must be at most 1e+30 in magnitude; got an integer of 401 digits",
    ),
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
    a = answer(raw, "design show", tmp_path)
    assert a.rc in (0, 2), f"exit {a.rc} ({a.line})"


def _draw(strategy: st.SearchStrategy, n: int, seed: int) -> list:
    """n distinct examples of a strategy (hypothesis as a generator: the sweep runs each example
    in a subprocess, where shrinking a failure would rerun hundreds of them)."""
    seen: dict[str, object] = {}

    @hyp_seed(seed)
    @settings(max_examples=4 * n, deadline=None, database=None, phases=[Phase.generate])
    @given(x=strategy)
    def collect(x):
        if len(seen) < n:
            seen.setdefault(to_toml(x), x)

    collect()
    return list(seen.values())


def _valid(raw: dict) -> bool:
    try:
        design_from_dict(copy.deepcopy(raw), source="edge.toml")
    except DesignError:
        return False
    return True


def _log(text: str) -> None:
    """One line per answer to RNMPC_SWEEP_LOG, if set (a sweep cut short still has its figures)."""
    if os.environ.get("RNMPC_SWEEP_LOG"):
        with open(os.environ["RNMPC_SWEEP_LOG"], "a") as f:
            f.write(text + "\n")


def _print(request: pytest.FixtureRequest, text: str) -> None:
    """The tally, printed past pytest's capture (the closing note quotes it)."""
    capman = request.config.pluginmanager.getplugin("capturemanager")
    with capman.global_and_fixture_disabled():
        print(text, flush=True)
    _log(text)


@pytest.mark.slow
@pytest.mark.nightly
def test_edge_design_sweep(tmp_path, request):
    """Property: every command answers every edge design with exit 0, 1 or 2 (never 3, never a
    signal) under a 4 GiB address space and a CPU-time guard.

    RNMPC_EDGE_SWEEP designs (default 500) are drawn; design i is answered by command i mod 6
    (simulate twice: the DVA and the RNMPC), so each command answers a sixth of them. The tally
    (designs, valid ones, exit codes per command, the largest CPU time and RSS of one answer) is
    printed; a failing design is kept as a file named in the failure. The sweep is not vacuous:
    at least a fifth of the designs pass validation, and each command answers some of them."""
    n = int(os.environ.get("RNMPC_EDGE_SWEEP", "500"))
    seed = int(os.environ.get("RNMPC_SWEEP_SEED", str(random.randrange(2**32))))
    designs = _draw(edge_raw(), n, seed)
    names = sorted(COMMANDS)
    codes: dict[str, Counter] = {c: Counter() for c in names}
    valid: Counter = Counter()
    worst_cpu: tuple[float, str] = (0.0, "")
    worst_rss: tuple[float, str] = (0.0, "")
    failures = []
    for i, raw in enumerate(designs):
        command = names[i % len(names)]
        ok = _valid(raw)
        valid[command] += ok
        work = tmp_path / f"d{i}"
        work.mkdir()
        a = answer(raw, command, work)
        codes[command][a.rc] += 1
        where = f"design {i} ({command}, exit {a.rc})"
        _log(f"{where}: {a.cpu_s:.1f} s CPU, {a.rss_mb:.0f} MiB, valid={ok}: {a.line[:200]}")
        worst_cpu = max(worst_cpu, (a.cpu_s, where))
        worst_rss = max(worst_rss, (a.rss_mb, where))
        # exit 0, 1 or 2, a refused design exit 2, and an exit 2 the tool's own one line
        if (
            a.rc not in (0, 1, 2)
            or (not ok and a.rc != 2)
            or (a.rc == 2 and not a.line.startswith("rnmpc-verify: "))
        ):
            failures.append(f"{where}: {a.line} [{work / 'edge.toml'}]")
        else:
            shutil.rmtree(work)
    lines = [
        f"edge sweep (seed {seed}): {len(designs)} designs, {sum(valid.values())} pass validation",
        *(
            f"  {c:12s} {sum(codes[c].values()):4d} designs ({valid[c]} valid): "
            + ", ".join(f"exit {rc}: {k}" for rc, k in sorted(codes[c].items()))
            for c in names
        ),
        f"  largest CPU time of one answer: {worst_cpu[0]:.1f} s, {worst_cpu[1]}",
        f"  largest peak RSS of one answer: {worst_rss[0]:.0f} MiB, {worst_rss[1]}",
        f"  failures: {len(failures)}",
        *(f"    {f}" for f in failures),
    ]
    _print(request, "\n".join(lines))
    assert not failures, "\n".join(lines)
    assert len(designs) >= n, f"only {len(designs)} distinct designs drawn of {n}"
    assert 5 * sum(valid.values()) >= len(designs), "\n".join(lines)
    assert all(valid[c] > 0 for c in names), "\n".join(lines)
