"""Write closed-loop outputs, all or nothing: one run (``simulate``) or RNMPC vs DVA (``compare``).

Both validate the output directory before simulating (:func:`.writer.check_output_dir`), write
into a temporary sibling and move it into place only when every file is written
(:func:`.writer.output_dir`), so an unwritable ``-o`` costs no simulation and a failure leaves
no half-written directory.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..outcome import BELOW_D_MIN, COLLISION, run_outcome
from .build import seed_designs
from .tables import metric_rows, render, rich_table, seed_cells
from .writer import output_dir

if TYPE_CHECKING:
    from ..design import Design

__all__ = [
    "RunFiles",
    "ComparisonFiles",
    "write_run",
    "write_comparison",
    "metrics_table",
    "seed_table",
    "comparison_outcomes",
    "monitor_table",
    "monitor_lines",
    "report_collisions",
    "written_report_collisions",
]


@dataclass(frozen=True)
class RunFiles:
    directory: Path
    files: tuple[Path, ...]
    metrics: dict[str, Any]  # Metrics.to_dict()
    ok: bool  # completed, clearance >= d_min, no input or pitch violation (run_outcome)
    completed: bool = True  # every waypoint reached
    monitor: dict[str, Any] | None = None  # sim.monitor's result (MonitorResult.to_json())


@dataclass(frozen=True)
class ComparisonFiles:
    directory: Path
    files: tuple[Path, ...]
    seeds: tuple[int, ...]
    runs: tuple[dict[str, Any], ...]  # Comparison.to_dict() per seed
    world: str


def metrics_table(metrics: list[dict[str, Any]]) -> Any:
    """The metrics of some runs as a rich table: one row per metric, one column per run."""
    rows = metric_rows(metrics)
    return rich_table(
        ["metric", *(str(m.get("controller")) for m in metrics)],
        [[name, *cells] for name, cells in rows],
        numeric=tuple(range(1, len(metrics) + 1)),
    )


def monitor_table(mon: dict[str, Any]) -> Any:
    """The run monitor's slacks as a rich table (one row per slack; NEGATIVE where broken)."""
    from ..sim.monitor import SLACKS

    rows = []
    for sl in mon["slacks"]:
        v, t = sl["value"], sl["t"]
        rows.append(
            [
                ("NEGATIVE " if sl["negative"] else "") + sl["name"],
                "n/a" if v is None else f"{v:+.4g}",
                sl["unit"],
                "-" if t is None else f"{t:.2f}",
                f"{sl['negative']} / {sl['samples']}",
                SLACKS[sl["name"]][1] if v is not None else sl["why"],
            ]
        )
    return rich_table(["slack", "min", "unit", "at t [s]", "< 0 / samples", "bound"], rows, numeric=(1, 3))


def monitor_lines(mon: dict[str, Any] | None) -> list[str]:
    """One line: what the monitor found (or why it did not monitor the run)."""
    if mon is None or not mon["applies"]:
        return [f"monitor: not applied ({'n/a' if mon is None else mon['reason']})"]
    neg = mon["negative"]
    if not neg:
        return ["monitor: every certified bound and premise kept (every slack >= 0)"]
    return [f"monitor: NEGATIVE slack of {', '.join(neg)} (a certified bound or premise broken on this run)"]


def seed_table(seeds: tuple[int, ...], runs: tuple[dict[str, Any], ...]) -> Any:
    """One row per seed: end, min clearance and mean closest approach per controller, claims."""
    names = list(runs[0]["metrics"])
    cols = [
        "seed",
        *(f"{n} {what}" for n in names for what in ("end", "min clearance [m]", "mean closest [m]")),
        "claims (H holds, F fails, I inconclusive)",
    ]
    rows = [
        [
            str(s),
            *(x for cell in seed_cells(r["metrics"]) for x in cell),
            "".join(str(c["verdict"])[0].upper() for c in r["claims"]),
        ]
        for s, r in zip(seeds, runs, strict=True)
    ]
    return rich_table(cols, rows)


def comparison_outcomes(w: ComparisonFiles) -> tuple[list[str], bool]:
    """One outcome line per run of every seed, and whether a run collided or went below d_min."""
    lines, broken = [], False
    for seed, run in zip(w.seeds, w.runs, strict=True):
        for name, m in run["metrics"].items():
            got = run_outcome(m, m.get("completion_time") is not None)
            broken = broken or bool({COLLISION, BELOW_D_MIN} & set(got.problems))
            lines.append(f"{name}{f' seed {seed}' if len(w.seeds) > 1 else ''}: {got.sentence()}")
    return lines, broken


def write_run(
    design: Design, outdir: str | Path, *, controller: str = "rnmpc", disturbance: str | None = None
) -> RunFiles:
    """One closed loop of ``controller`` into ``outdir``: trajectory (.npz + .json),
    metrics.json and trajectory.png."""
    from ..sim.closed_loop import compute_metrics, make_controller, simulate
    from ..sim.disturbance import make_disturbance
    from ..sim.world import make_world
    from .plots import plot_design_runs

    shown = Path(outdir)
    with output_dir(shown, "metrics.json") as tmp:
        world = make_world(design)
        traj = simulate(
            design,
            make_controller(design, controller),
            world=world,
            disturbance=make_disturbance(design, kind=disturbance),
            name=controller,
        )
        metrics = compute_metrics(traj, design)
        mon = _monitor(design, traj, controller)
        traj.save(tmp)
        (tmp / "metrics.json").write_text(json.dumps(metrics.to_dict(), indent=2) + "\n", encoding="utf-8")
        (tmp / "monitor.json").write_text(json.dumps(mon, indent=2) + "\n", encoding="utf-8")
        plot_design_runs(
            design,
            [traj],
            world,
            tmp / "trajectory.png",
            f"{design.name}: {controller} on world {world.name}",
        )
    outcome = run_outcome(metrics.to_dict(), traj.completed)
    names = ("trajectory.npz", "trajectory.json", "metrics.json", "monitor.json", "trajectory.png")
    ok = outcome.ok and not mon["negative"]
    return RunFiles(shown, tuple(shown / n for n in names), metrics.to_dict(), ok, traj.completed, mon)


def _monitor(design: Design, traj: Any, controller: str) -> dict[str, Any]:
    """The run monitor's result as JSON (it speaks of the path-following RNMPC only)."""
    from ..sim.monitor import monitor, not_monitored

    if controller != "rnmpc":
        res = not_monitored(f"controller {controller}: the certified bounds are the path-following RNMPC's")
    else:
        res = monitor(design, traj)
    return res.to_json() | {"events": [e.__dict__ for e in res.events()]}


def write_comparison(
    design: Design, outdir: str | Path, *, seeds: int = 1, disturbance: str | None = None
) -> ComparisonFiles:
    """RNMPC vs DVA on the design's world and the same disturbance, for ``seeds`` disturbance
    seeds: comparison.json, comparison.md, comparison.png and each run's trajectory."""
    from ..sim.closed_loop import compare
    from ..sim.disturbance import make_disturbance
    from ..sim.world import make_world
    from .plots import plot_design_runs
    from .sections import claim_sentence

    shown = Path(outdir)
    with output_dir(shown, "comparison.json") as tmp:
        world = make_world(design)
        seed_list, results = [], []
        for seed, d in seed_designs(design, seeds):
            res = compare(d, world=world, disturbance=make_disturbance(d, kind=disturbance))
            seed_list.append(seed)
            results.append(res)
            for traj in res.runs:
                traj.save((tmp if seeds == 1 else tmp / f"seed_{seed}") / traj.controller)
        runs = tuple(r.to_dict() for r in results)
        first = runs[0]
        doc = (
            first
            if seeds == 1
            else {
                "seeds": {str(s): r for s, r in zip(seed_list, runs, strict=True)},
                "claims_held": {
                    c["claim"]: sum(r["claims"][i]["verdict"] == "holds" for r in runs)
                    for i, c in enumerate(first["claims"])
                },
                "runs": len(seed_list),
            }
        )
        (tmp / "comparison.json").write_text(json.dumps(doc, indent=2) + "\n", encoding="utf-8")
        dist = first["disturbance"]
        table = render(metrics_table(list(first["metrics"].values())), width=100)
        claims = "".join(f"- {claim_sentence(c)}\n" for c in first["claims"])
        more = (
            (
                f"\n## {len(seed_list)} disturbance seeds\n\n```\n"
                f"{render(seed_table(tuple(seed_list), runs), width=140)}```\n"
            )
            if seeds > 1
            else ""
        )
        (tmp / "comparison.md").write_text(
            f"# {design.name}: RNMPC vs DVA on world {world.name}\n\ndisturbance: {dist['kind']} "
            f"(amplitude {dist['amplitude']} m/s, seed {dist['seed']})\n\n```\n{table}```\n\n"
            f"{claims}{more}",
            encoding="utf-8",
        )
        plot_design_runs(
            design,
            list(results[0].runs),
            world,
            tmp / "comparison.png",
            f"{design.name}: RNMPC vs DVA, disturbance {dist['kind']} seed {dist['seed']}",
        )
    files = tuple(shown / n for n in ("comparison.json", "comparison.md", "comparison.png"))
    return ComparisonFiles(shown, files, tuple(seed_list), runs, world.name)


def report_collisions(doc: dict[str, Any]) -> tuple[str, ...]:
    """One line per closed-loop run of a written report (``report.json``: the comparison's runs per
    seed and controller, the repaired section's runs) that collides or goes below d_min."""
    lines: list[str] = []
    runs: list[tuple[str, dict[str, Any]]] = []
    for k, run in enumerate((doc.get("comparison") or {}).get("runs") or ()):
        for ctrl, met in (run.get("metrics") or {}).items():
            runs.append((f"comparison run {k + 1}, {ctrl}", met))
    for run in (doc.get("repaired") or {}).get("runs") or ():
        runs.append((f"repaired section, {run.get('label')}", run))
    for label, met in runs:
        out = run_outcome(met, met.get("completion_time") is not None)
        hits = [d for p, d in zip(out.problems, out.details, strict=True) if p in (COLLISION, BELOW_D_MIN)]
        if hits:
            lines.append(f"collision: {label}: " + "; ".join(hits))
    return tuple(lines)


def written_report_collisions(files: tuple[Path, ...]) -> tuple[str, ...]:
    """:func:`report_collisions` of the ``report.json`` among a written report's files."""
    doc = next((p for p in files if p.name == "report.json"), None)
    return report_collisions(json.loads(doc.read_text("utf-8"))) if doc is not None else ()
