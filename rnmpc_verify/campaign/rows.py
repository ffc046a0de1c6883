"""One campaign row: run a scenario in closed loop and score it (this is what a worker executes).

A row holds the scenario's parameters (:class:`~.scenario.Scenario`, ``scn_*`` columns), the
signed STL robustness of every specification (``rob_<name>``, :mod:`.specs`), the run's outcome
(min clearance, completion, end reason), solver statistics (solve-time median, p95 and max,
steps not ok, controller failures, and every scalar of ``sim.Metrics`` in ``metrics_json``), the
events (``events_json``: counts per kind and the first :data:`EVENTS_KEPT`; a controller call
slower than dt is a ``deadline_missed`` event, a wall-clock measurement only), and
``traj_sha256``, the digest of the trajectory's arrays that ``simulate --from DIR --row K``
re-computes. The run monitor's slacks (:mod:`rnmpc_verify.sim.monitor`) are the ``mon_*`` columns
(:data:`MONITOR_COLUMNS`, each with its unit in its name and in the field's ``unit`` metadata) and
``monitor_json``; a negative slack is also a ``negative_slack`` event of the row. A run that
raises is still a row: its robustness is NaN, ``error`` says why, and the statistics count it as
a violation of every specification.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import socket
import time
from functools import lru_cache
from typing import TYPE_CHECKING, Any

import numpy as np

from ..sim.disturbance import StateFeedbackHeave
from .scenario import Scenario, build, scenario_design
from .specs import SPEC_NAMES, evaluate_specs

if TYPE_CHECKING:
    from ..sim import Trajectory

__all__ = [
    "run_row",
    "run_scenario",
    "row_schema",
    "trajectory_digest",
    "error_row",
    "EVENTS_KEPT",
    "ROBUSTNESS_COLUMNS",
    "MONITOR_COLUMNS",
    "monitor_columns",
    "run_monitor",
]

#: how many events a row keeps verbatim (all are counted per kind)
EVENTS_KEPT = 40
ROBUSTNESS_COLUMNS = tuple(f"rob_{n}" for n in SPEC_NAMES)
#: the monitor's columns: name -> (Parquet type, unit, meaning)
MONITOR_COLUMNS: dict[str, tuple[str, str, str]] = {
    "mon_applies": ("bool", "", "whether the run monitor speaks of this run (path-following RNMPC)"),
    "mon_corridor_m": ("float", "m", "e_bar, the certified cross-track bound"),
    "mon_cross_track_slack_m": ("float", "m", "min_k>=1 e_bar - |e_k|"),
    "mon_max_cross_track_ratio": ("float", "1", "max_k>=1 |e_k| / e_bar"),
    "mon_switch_slack": ("float", "1", "min over leg switches of 1 - xi' P_T xi (state in T_l)"),
    "mon_switches": ("int", "", "leg switches in the run"),
    "mon_progress_slack_m": ("float", "m", "min over plant steps of ds - v_floor h (no falling back)"),
    "mon_terrain_reach_slack_m": ("float", "m", "min room in terrain_clearance's along-track range"),
    "mon_arrival_slack_s": ("float", "s", "min over legs of the certified leaving time - the time left"),
    "mon_tube_slack_m": ("float", "m", "min_k gamma - |one-step prediction error of e|"),
    "mon_tube_gamma_m": ("float", "m", "gamma = r_1, the tightening's per-step radius"),
    "mon_cruise_pitch_slack_deg": (
        "float",
        "deg",
        "min over plant steps of psi_c - |psi|, pathfollow.sensing's premise (nan: no [world.unknown])",
    ),
    "mon_negative": ("int", "", "how many of the slacks are negative"),
    "monitor_json": ("string", "", "the monitor's result (every slack, its time, counts, the bounds)"),
}


@lru_cache(maxsize=1)
def row_schema() -> Any:
    """The Parquet schema of a row (one schema for every part, so parts concatenate)."""
    from dataclasses import fields

    import pyarrow as pa

    cols: list[tuple[str, Any]] = [("campaign_id", pa.string()), ("row", pa.int64())]
    for f in fields(Scenario):
        name = f.name if f.name in ("index", "seed", "controller", "source") else f"scn_{f.name}"
        typ = (
            pa.list_(pa.float64())
            if f.type.startswith("tuple")
            else pa.int64()
            if f.type == "int"
            else pa.float64()
            if f.type == "float"
            else pa.string()
        )
        cols.append((name, typ))
    cols += [(c, pa.float64()) for c in ROBUSTNESS_COLUMNS]
    cols += [
        ("min_clearance", pa.float64()),
        ("completed", pa.bool_()),
        ("end_reason", pa.string()),
        ("completion_time", pa.float64()),
        ("heave_peak", pa.float64()),
        ("steps", pa.int64()),
        ("solve_median", pa.float64()),
        ("solve_p95", pa.float64()),
        ("solve_max", pa.float64()),
        ("failed_steps", pa.int64()),
        ("controller_failures", pa.int64()),
        ("n_events", pa.int64()),
        ("events_json", pa.string()),
        ("metrics_json", pa.string()),
        ("retries", pa.int64()),
        ("worker", pa.string()),
        ("wall_s", pa.float64()),
        ("error", pa.string()),
        ("traj_sha256", pa.string()),
    ]
    typ = {"bool": pa.bool_(), "float": pa.float64(), "int": pa.int64(), "string": pa.string()}
    fields_ = [pa.field(n, t) for n, t in cols]
    fields_ += [
        pa.field(n, typ[t], metadata={"unit": u, "meaning": m}) for n, (t, u, m) in MONITOR_COLUMNS.items()
    ]
    return pa.schema(fields_)


def trajectory_digest(traj: Trajectory) -> str:
    """sha256 of the run's plant times, states, inputs and control statuses (bitwise)."""
    h = hashlib.sha256()
    for a in (traj.t, traj.states, traj.inputs, traj.disturbance):
        h.update(np.ascontiguousarray(a, dtype=np.float64).tobytes())
    h.update("|".join(traj.status).encode())
    return h.hexdigest()


#: event kinds that measure the wall clock: counted under ``counts`` and kept apart (``wall_clock``,
#: the first EVENTS_KEPT), never in ``n_events`` or ``first``, so that a row's other columns do not
#: depend on the machine's load
WALL_CLOCK_EVENTS = ("deadline_missed",)


def _events(traj_events: Any, extra: list[dict[str, Any]]) -> tuple[int, str]:
    counts: dict[str, int] = {}
    kept: list[dict[str, Any]] = [e for e in extra if e["kind"] not in WALL_CLOCK_EVENTS]
    wall = [e for e in extra if e["kind"] in WALL_CLOCK_EVENTS][:EVENTS_KEPT]
    for e in traj_events:
        counts[e.kind] = counts.get(e.kind, 0) + 1
        if len(kept) < EVENTS_KEPT:
            kept.append({"t": e.t, "kind": e.kind, "detail": e.detail})
    for e in extra:
        counts[e["kind"]] = counts.get(e["kind"], 0) + 1
    n = sum(v for k, v in counts.items() if k not in WALL_CLOCK_EVENTS)
    return n, json.dumps({"counts": counts, "first": kept, "wall_clock": wall}, default=float)


def _deadline_events(traj: Trajectory) -> list[dict[str, Any]]:
    """A ``deadline_missed`` event per controller call whose measured solve time exceeded dt.

    Wall time is a measurement of the worker that ran the row: these events are recorded beside
    the run and never feed back into it (the trajectory, its digest and the robustness do not
    depend on them)."""
    times = np.asarray(traj.t_ctrl, float)
    return [
        {
            "t": float(times[k]) if k < times.size else math.nan,
            "kind": "deadline_missed",
            "detail": f"solve took {float(s):.3g} s > dt = {traj.dt:g} s (measured wall time)",
        }
        for k, s in enumerate(np.asarray(traj.solve_time, float))
        if s > traj.dt
    ]


def _finite_or_none(v: Any) -> Any:
    return None if isinstance(v, float) and not math.isfinite(v) else v


def run_scenario(design: Any, scn: Scenario, notes: list[str] | None = None) -> tuple[Trajectory, Any, Any]:
    """(trajectory, metrics, disturbance) of the scenario's closed loop (no scoring); a
    state-feedback heave is returned as the profile the run met (its realised sequence).

    The controller's solvers are built (compiled or loaded) before the run, so a first-use build
    is not timed as a controller call; what the build did is appended to ``notes``.
    """
    from ..sim import compute_metrics, make_controller, simulate

    d, world, dist = build(design, scn)
    ctrl = make_controller(d, scn.controller)
    prepare = getattr(ctrl, "prepare", None)
    built = prepare() if prepare is not None else ()
    if notes is not None:
        notes.extend(built)
    traj = simulate(d, ctrl, world=world, disturbance=dist, name=scn.controller)
    if isinstance(dist, StateFeedbackHeave):
        dist = dist.realised(traj.info["disturbance"]["realised"])
    return traj, compute_metrics(traj, d), dist


def run_monitor(design: Any, scn: Scenario, traj: Trajectory, reading: str = "structural") -> Any:
    """The run monitor's result on the scenario's run (:mod:`rnmpc_verify.sim.monitor`): it
    speaks of the path-following RNMPC only."""
    from ..sim.monitor import monitor, not_monitored

    if scn.controller != "rnmpc":
        return not_monitored(
            f"controller {scn.controller}: the certified bounds are the path-following RNMPC's"
        )
    return monitor(scenario_design(design, scn), traj, reading)


def monitor_columns(res: Any) -> dict[str, Any]:
    """The ``mon_*`` columns of a monitor result (NaN where a slack was not measured)."""
    sl = {s.name: s.value for s in res.slacks}
    b = res.bounds
    return {
        "mon_applies": bool(res.applies),
        "mon_corridor_m": math.nan if b is None else float(b.corridor),
        "mon_cross_track_slack_m": sl.get("cross_track", math.nan),
        "mon_max_cross_track_ratio": float(res.max_cross_track_ratio),
        "mon_switch_slack": sl.get("switch", math.nan),
        "mon_switches": int(res.switches),
        "mon_progress_slack_m": sl.get("progress", math.nan),
        "mon_terrain_reach_slack_m": sl.get("terrain_reach", math.nan),
        "mon_arrival_slack_s": sl.get("arrival", math.nan),
        "mon_tube_slack_m": sl.get("tube", math.nan),
        "mon_tube_gamma_m": math.nan if b is None else float(b.gamma),
        "mon_cruise_pitch_slack_deg": sl.get("cruise_pitch", math.nan),
        "mon_negative": len(res.negative),
        "monitor_json": json.dumps(res.to_json()),
    }


def _base(campaign_id: str, row: int, scn: Scenario) -> dict[str, Any]:
    return {
        "campaign_id": campaign_id,
        "row": int(row),
        **scn.to_row(),
        "worker": f"{socket.gethostname()}:{os.getpid()}",
    }


def _unmonitored(why: str) -> Any:
    from ..sim.monitor import not_monitored

    return not_monitored(f"the run gave no trajectory: {why}")


def error_row(
    campaign_id: str, row: int, scn: Scenario, error: str, wall_s: float = 0.0, retries: int = 0
) -> dict[str, Any]:
    """The row of a run that produced no trajectory (robustness NaN; counted as a violation)."""
    n, ev = _events((), [{"t": 0.0, "kind": "run_error", "detail": error}])
    return {
        **_base(campaign_id, row, scn),
        **{c: math.nan for c in ROBUSTNESS_COLUMNS},
        "min_clearance": math.nan,
        "completed": False,
        "end_reason": "error",
        "completion_time": math.nan,
        "heave_peak": math.nan,
        "steps": 0,
        "solve_median": math.nan,
        "solve_p95": math.nan,
        "solve_max": math.nan,
        "failed_steps": 0,
        "controller_failures": 0,
        "n_events": n,
        "events_json": ev,
        "metrics_json": "{}",
        "retries": int(retries),
        "wall_s": float(wall_s),
        "error": error,
        "traj_sha256": "",
        **monitor_columns(_unmonitored(error)),
    }


def run_row(
    campaign_id: str,
    row: int,
    design_raw: dict[str, Any],
    scn_row: dict[str, Any],
    reading: str = "structural",
) -> dict[str, Any]:
    """Run and score one scenario; never raises for a failing run (see the module doc)."""
    from ..design import design_from_dict

    t0 = time.perf_counter()
    scn = Scenario.from_row(scn_row)
    try:
        design = design_from_dict(design_raw, source="campaign")
        notes: list[str] = []
        traj, met, dist = run_scenario(design, scn, notes)
        specs = evaluate_specs(design, traj, dist, reading)
        mon = run_monitor(design, scn, traj, reading)
    except Exception as exc:  # noqa: BLE001 - a failing run is a row with its error, never a lost run
        return error_row(campaign_id, row, scn, f"{type(exc).__name__}: {exc}", time.perf_counter() - t0)
    n, ev = _events(
        traj.events,
        [{"t": 0.0, "kind": "solver_build", "detail": x} for x in notes]
        + _deadline_events(traj)
        + [{"t": e.t, "kind": e.kind, "detail": e.detail} for e in mon.events()],
    )
    mdict = {
        k: _finite_or_none(v)
        for k, v in met.to_dict().items()
        if isinstance(v, (int, float, str, bool)) or v is None
    }
    return {
        **_base(campaign_id, row, scn),
        **{f"rob_{s.name}": s.robustness for s in specs},
        "min_clearance": met.min_clearance,
        "completed": bool(traj.completed),
        "end_reason": traj.end_reason,
        "completion_time": math.nan if met.completion_time is None else float(met.completion_time),
        "heave_peak": float(dist.peak()),
        "steps": int(met.steps),
        "solve_median": met.solve_median,
        "solve_p95": met.solve_p95,
        "solve_max": met.solve_max,
        "failed_steps": int(met.failed_steps),
        "controller_failures": int(met.controller_failures),
        "n_events": n,
        "events_json": ev,
        "metrics_json": json.dumps(mdict),
        "retries": 0,
        "wall_s": time.perf_counter() - t0,
        "error": "",
        "traj_sha256": trajectory_digest(traj),
        **monitor_columns(mon),
    }
