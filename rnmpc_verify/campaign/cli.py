"""The ``campaign`` command and ``simulate --from DIR --row K``: argparse lines and handlers.

``rnmpc_verify/cli.py`` registers these; every argument is checked before any work starts (bad
arguments exit 2 through :class:`~rnmpc_verify.errors.RnmpcError`).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, TextIO

from ..errors import RnmpcError

__all__ = [
    "add_campaign_arguments",
    "cmd_campaign",
    "add_from_arguments",
    "cmd_simulate_from",
    "summarize",
    "outcome_counts",
    "render_summary",
]

SUMMARY_FILE = "summary.json"
#: a campaign's size: every scenario is drawn before the first row runs (about 20 ms and 30 kB
#: each), so --scenarios 10**20 planned for ever; larger samples are several campaigns (--seed)
MAX_SCENARIOS = 100_000
#: the falsifier's simulations and heave segments (the CMA-ES dimension)
MAX_FALSIFY = 100_000
MAX_SEGMENTS = 1_000
#: local worker processes (each a Python process of about 200 MB that starts before any row:
#: --workers 100000 spawned for ever); more is a dask cluster of its own, --scheduler
MAX_WORKERS = 64
FALSIFY_FILE = "falsify.json"


def add_campaign_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "file", nargs="?", default=None, help="design file (TOML); default: the embedded preset tase2024"
    )
    p.add_argument("--scenarios", type=int, required=True, metavar="N", help="number of random scenarios")
    p.add_argument("--seed", type=int, default=0, metavar="S", help="campaign seed (default 0)")
    p.add_argument(
        "--controller",
        choices=("rnmpc", "dva", "both"),
        default="rnmpc",
        help="rnmpc: the paper's robust NMPC (default); dva: the DVA baseline; both: each scenario "
        "with each controller",
    )
    where = p.add_mutually_exclusive_group()
    where.add_argument(
        "--workers",
        type=int,
        default=None,
        metavar="K",
        help="LocalCluster worker processes (default: one per core)",
    )
    where.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="an existing dask scheduler, e.g. tcp://host:8786 (its workers need rnmpc-verify)",
    )
    p.add_argument("--resume", action="store_true", help="continue the campaign in DIR")
    p.add_argument(
        "--adversarial-heave",
        action="store_true",
        help="instead of random scenarios: N admissible adversarial heave profiles (|w| <= w_bar: held, "
        "state feedback, bang-bang 2-40 s, sinusoids, random piecewise constant) on the design's world, "
        "then two CMA-ES searches of --falsify RUNS each (min clearance, max |e|/e_bar), every run a row",
    )
    p.add_argument(
        "--uncharted",
        choices=("inside", "outside"),
        default=None,
        help="instead of random seamounts: the design's own chart with a seeded field of bumps of its "
        "[world.unknown] class (inside: flanks at the class's slope, plateaus up to its height; "
        "outside: 1.5 times both), under the random family's heave; i.i.d. rows, counted in the "
        "bounds; then the falsifier searches heave and --falsify-bumps bumps of the same class together",
    )
    p.add_argument(
        "--confidence",
        type=float,
        default=0.95,
        metavar="P",
        help="confidence of the Clopper-Pearson violation bounds, in (0, 1) (default 0.95)",
    )
    p.add_argument(
        "--falsify",
        type=int,
        default=40,
        metavar="RUNS",
        help="falsifier budget in simulations (default 40; 0 skips it)",
    )
    from .specs import SPEC_NAMES

    p.add_argument(
        "--falsify-spec",
        default="clearance",
        metavar="SPEC",
        help="the specification whose robustness the falsifier minimises: "
        + ", ".join(SPEC_NAMES)
        + ", cross_track (1 - max |e|/e_bar, the run monitor's), or cruise_pitch (psi_c - max |psi| "
        "[deg], the monitor's slack of the sensing condition's premise; a design with [world.unknown]) "
        "(default clearance)",
    )
    p.add_argument(
        "--segments",
        type=int,
        default=12,
        metavar="K",
        help="piecewise-constant heave segments of the falsifier (default 12)",
    )
    p.add_argument(
        "--falsify-mounts",
        type=int,
        default=0,
        metavar="M",
        help="seamounts the falsifier varies with the heave (0..8; default 0: the design's world)",
    )
    p.add_argument(
        "--falsify-bumps",
        type=int,
        default=None,
        metavar="B",
        help="with --uncharted: bumps of the class the falsifier varies with the heave (1..8; default 4)",
    )
    p.add_argument(
        "--falsify-method",
        choices=("cma", "random"),
        default="cma",
        help="the falsifier's search: CMA-ES, or uniform random search as its baseline (default cma)",
    )
    p.add_argument(
        "-o",
        "--output",
        required=True,
        metavar="DIR",
        help="campaign directory: rows.parquet, campaign.json, summary.json (new, empty, or a "
        "campaign to --resume)",
    )


def _check_args(args: argparse.Namespace) -> None:
    from ..design import MAX_SEED
    from .falsify import OBJECTIVES

    if not (1 <= args.scenarios <= MAX_SCENARIOS):
        raise RnmpcError(
            f"--scenarios must lie in 1..{MAX_SCENARIOS} (a larger sample is several campaigns with "
            f"other --seed); got {args.scenarios}"
        )
    if not (0 <= args.seed <= MAX_SEED):
        raise RnmpcError(f"--seed must lie in 0..2^63 - 1; got {args.seed}")
    if args.workers is not None and not (1 <= args.workers <= MAX_WORKERS):
        raise RnmpcError(
            f"--workers must lie in 1..{MAX_WORKERS} (local processes; for more, start a dask "
            f"cluster and pass --scheduler); got {args.workers}"
        )
    if not (0.0 < args.confidence < 1.0):
        raise RnmpcError(f"--confidence must be in (0, 1); got {args.confidence}")
    if not (0 <= args.falsify <= MAX_FALSIFY):
        raise RnmpcError(f"--falsify must lie in 0..{MAX_FALSIFY}; got {args.falsify}")
    if not (0 <= args.falsify_mounts <= 8):
        raise RnmpcError(f"--falsify-mounts must be in 0..8; got {args.falsify_mounts}")
    bumps = getattr(args, "falsify_bumps", None)  # None: not given (4 with --uncharted)
    if bumps is not None and not (1 <= bumps <= 8):
        raise RnmpcError(f"--falsify-bumps must be in 1..8; got {bumps}")
    if bumps is not None and getattr(args, "uncharted", None) is None:
        raise RnmpcError("--falsify-bumps varies bumps of [world.unknown]: it needs --uncharted")
    if getattr(args, "falsify_method", "cma") != "cma" and getattr(args, "adversarial_heave", False):
        raise RnmpcError("--adversarial-heave runs CMA-ES searches only: drop --falsify-method")
    if getattr(args, "uncharted", None) is not None and args.falsify_mounts:
        raise RnmpcError("--uncharted varies bumps of the class, not seamounts: drop --falsify-mounts")
    if not (1 <= args.segments <= MAX_SEGMENTS):
        raise RnmpcError(f"--segments must lie in 1..{MAX_SEGMENTS}; got {args.segments}")
    if getattr(args, "uncharted", None) is not None and getattr(args, "adversarial_heave", False):
        raise RnmpcError("--uncharted and --adversarial-heave are two families of rows; choose one")
    if args.falsify_spec not in OBJECTIVES:
        raise RnmpcError(f"--falsify-spec {args.falsify_spec!r}: specifications are {', '.join(OBJECTIVES)}")


def cmd_campaign(args: argparse.Namespace, out: TextIO) -> int:
    """Exit 0 once the rows and the summary are written; 1 when a row collides or goes below d_min
    (the summary and rows are written first, a ``collision:`` line names the counts); 2 for bad
    arguments or an unreachable scheduler; 130 on Ctrl-C (finished rows kept)."""
    from ..design import load_design
    from .runner import check_workers, connect, execute, plan_campaign

    _check_args(args)
    design = load_design(args.file)
    if args.falsify_spec == "cruise_pitch" and design.world.unknown is None:
        raise RnmpcError(
            "--falsify-spec cruise_pitch: the run monitor measures the sensing premise only for a "
            "design with [world.unknown] (without it the sensing claim rests on nothing)"
        )
    controllers = ("rnmpc", "dva") if args.controller == "both" else (args.controller,)
    adversarial = bool(getattr(args, "adversarial_heave", False))
    uncharted = getattr(args, "uncharted", None)
    family = "adversarial_heave" if adversarial else "random"
    if uncharted is not None:
        family = "uncharted" if uncharted == "inside" else "uncharted_outside"
    plan = plan_campaign(
        design,
        args.output,
        scenarios=args.scenarios,
        seed=args.seed,
        controllers=controllers,
        resume=args.resume,
        family=family,
    )
    from ..report.console_progress import ProgressDisplay

    client, cluster = connect(args.scheduler, args.workers)
    try:
        check_workers(client)
        with ProgressDisplay("campaign") as display:
            display.count("scenarios", plan.done, plan.done + len(plan.scenarios), "rows")
            run = execute(plan, client, progress=lambda k, n: display.count("scenarios", k, n, "rows"))
            fals, search = None, None
            if args.falsify and adversarial:
                search = _adversarial_search(design, plan, client, controllers[0], args, display)
            elif args.falsify:
                fals = _falsify(design, plan, client, controllers[0], args, display)
    finally:
        # on Ctrl-C the workers may be gone already: closing must not mask the interrupt
        with contextlib.suppress(Exception):
            client.close()
        if cluster is not None:
            with contextlib.suppress(Exception):
                cluster.close()
    summary = summarize(
        plan.directory,
        confidence=args.confidence,
        throughput={
            "rows": run.rows_written,
            "wall_s": run.wall_s,
            "scenarios_per_s": run.scenarios_per_s,
            "workers": args.workers if args.scheduler is None else None,
            "scheduler": args.scheduler,
        },
        falsifier=fals,
        search=search,
    )
    (plan.directory / SUMMARY_FILE).write_text(json.dumps(_clean(summary), indent=1) + "\n", "utf-8")
    out.write(render_summary(summary))
    out.write(f"wrote {plan.directory / 'rows.parquet'}, {plan.directory / SUMMARY_FILE}\n")
    return _collision_status(summary.get("outcomes") or {}, out)


def _collision_status(outcomes: dict[str, dict[str, int]], out: TextIO) -> int:
    """1 when any row collides or goes below d_min, with one line per controller that did; else 0."""
    bad = {c: n for c, n in outcomes.items() if n.get("collision", 0) or n.get("below d_min", 0)}
    for ctrl, n in bad.items():
        out.write(
            f"collision: {ctrl}: {n['collision']} of {n['rows']} rows collide, "
            f"{n['below d_min']} go below d_min\n"
        )
    return 1 if bad else 0


def _clean(o: Any) -> Any:
    """JSON-ready: non-finite floats become the strings "inf", "-inf", "nan"."""
    if isinstance(o, float) and not math.isfinite(o):
        return str(o)
    if isinstance(o, dict):
        return {k: _clean(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_clean(v) for v in o]
    return o


def _falsify(
    design: Any, plan: Any, client: Any, controller: str, args: argparse.Namespace, display: Any = None
) -> dict:
    """Run the CMA-ES falsifier on the cluster, then re-simulate its best candidate as a row;
    ``display.count`` is told how many of its ``--falsify`` simulations have run."""
    from .falsify import falsify, objective_value
    from .rows import run_row
    from .runner import CampaignPlan, execute
    from .scenario import Scenario
    from .store import load_rows

    path = plan.directory / FALSIFY_FILE
    rows = load_rows(plan.directory)
    if path.is_file() and any(r["source"] == "falsify" for r in rows):
        return json.loads(path.read_text("utf-8"))  # a resumed campaign keeps its falsifier
    meta = plan.meta
    ran = [0]

    def map_rows(scns: Sequence[Scenario]) -> list[dict]:
        futs = [
            client.submit(
                run_row, meta["campaign_id"], -1, meta["design_raw"], s.to_row(), meta["reading"], pure=False
            )
            for s in scns
        ]
        got = client.gather(futs)
        ran[0] += len(got)
        if display is not None:
            display.count("falsifier", ran[0], args.falsify, "simulations", f"{label} on {args.falsify_spec}")
        return got

    method = getattr(args, "falsify_method", "cma")
    label = "CMA-ES" if method == "cma" else "random search"
    res = falsify(
        design,
        controller=controller,
        spec=args.falsify_spec,
        segments=args.segments,
        budget=args.falsify,
        seed=args.seed,
        method=method,
        map_rows=map_rows,
        world_mounts=args.falsify_mounts,
        uncharted=getattr(args, "uncharted", None) or "",
        bumps=getattr(args, "falsify_bumps", None) or 4,
    )
    row = len(meta["controllers"]) * int(meta["scenarios"]) + sum(r["source"] == "falsify" for r in rows)
    best = Scenario.from_row(res.best_row)
    execute(CampaignPlan(plan.directory, meta, ((row, best),), len(rows)), client)
    again = next(r for r in load_rows(plan.directory) if int(r["row"]) == row)
    doc = {
        **res.to_dict(),
        "best_row": row,
        "resimulated_robustness": objective_value(again, res.spec),
        "reproduced": again["traj_sha256"] == res.best_row["traj_sha256"],
    }
    path.write_text(json.dumps(_clean(doc), indent=1) + "\n", "utf-8")
    return doc


def _adversarial_search(
    design: Any, plan: Any, client: Any, controller: str, args: argparse.Namespace, display: Any = None
) -> dict:
    """The adversarial family's two CMA-ES searches (min clearance robustness, min 1 - max |e|/e_bar),
    ``--falsify`` candidates each, every candidate stored as a row after the family's rows (a
    resumed campaign re-runs only the rows it lacks: the searches are deterministic)."""
    from .falsify import falsify
    from .runner import CampaignPlan, execute
    from .store import load_rows

    meta = plan.meta
    base = len(meta["controllers"]) * int(meta["scenarios"])
    out: dict[str, Any] = {}
    for j, spec in enumerate(("clearance", "cross_track")):
        first = base + j * args.falsify
        cursor = [first]

        def map_rows(
            scns: Sequence[Any], spec: str = spec, cursor: list[int] = cursor, first: int = first
        ) -> list[dict]:
            part = []
            for sc in scns:
                part.append((cursor[0], sc))
                cursor[0] += 1
            have = {int(r["row"]) for r in load_rows(plan.directory)}
            missing = tuple((r, sc) for r, sc in part if r not in have)
            if missing:
                execute(CampaignPlan(plan.directory, meta, missing, len(have)), client)
            got = {int(r["row"]): r for r in load_rows(plan.directory)}
            if display is not None:
                display.count(f"CMA-ES {spec}", cursor[0] - first, args.falsify, "simulations")
            return [got[r] for r, _ in part]

        res = falsify(
            design,
            controller=controller,
            spec=spec,
            segments=args.segments,
            budget=args.falsify,
            seed=args.seed + j,
            method="cma",
            map_rows=map_rows,
        )
        out[spec] = {
            **res.to_dict(),
            "best_row": int(res.best_row["row"]),
            "rows": [first, first + args.falsify - 1],
        }
    (plan.directory / FALSIFY_FILE).write_text(json.dumps(_clean(out), indent=1) + "\n", "utf-8")
    return out


def summarize(
    directory: str | Path,
    *,
    confidence: float = 0.95,
    throughput: dict | None = None,
    falsifier: dict | None = None,
    search: dict | None = None,
) -> dict[str, Any]:
    """The campaign's statistics per controller and specification (see :mod:`.stats`)."""
    from dataclasses import asdict

    from .scenario import distribution_text
    from .specs import SPEC_NAMES
    from .stats import campaign_statistics
    from .store import load_meta, load_rows

    d = Path(directory)
    meta = load_meta(d)
    rows = load_rows(d)
    adversarial = meta.get("family") == "adversarial_heave"
    if falsifier is None and search is None and (d / FALSIFY_FILE).is_file():
        doc = json.loads((d / FALSIFY_FILE).read_text("utf-8"))
        search, falsifier = (doc, None) if adversarial else (None, doc)
    old = json.loads((d / SUMMARY_FILE).read_text("utf-8")) if (d / SUMMARY_FILE).is_file() else {}
    # the distribution the rows were drawn from (campaign.json's), not the random family's text
    dist = meta.get("distribution")
    text = "; ".join(f"{k}: {v}" for k, v in dist.items()) if isinstance(dist, dict) else distribution_text()
    stats = campaign_statistics(rows, SPEC_NAMES, text, confidence)
    return {
        "campaign_id": meta["campaign_id"],
        "design": meta["design_name"],
        "seed": meta["seed"],
        "scenarios": meta["scenarios"],
        "rows": len(rows),
        "errors": sum(bool(r["error"]) for r in rows),
        "retried_rows": sum(int(r["retries"]) > 0 for r in rows),
        "confidence": confidence,
        "distribution": meta["distribution"],
        "specifications": meta["specifications"],
        "statistics": [asdict(s) for s in stats],
        "family": meta.get("family", "random"),
        "outcomes": outcome_counts(rows),
        "monitor": monitor_counts(rows),
        "throughput": throughput or old.get("throughput"),
        "falsifier": falsifier,
        "adversarial_search": search,
    }


def outcome_counts(rows: Sequence[dict[str, Any]]) -> dict[str, dict[str, int]]:
    """Per controller: rows, collisions, rows below d_min, other broken bounds, incomplete runs,
    rows without an answer, and rows with a missed control deadline (measured wall time)."""
    from ..outcome import run_outcome

    out: dict[str, dict[str, int]] = {}
    for r in rows:
        c = out.setdefault(
            str(r["controller"]),
            {
                "rows": 0,
                "collision": 0,
                "below d_min": 0,
                "input bound broken": 0,
                "pitch bound broken": 0,
                "incomplete": 0,
                "error": 0,
                "deadline missed": 0,
            },
        )
        c["rows"] += 1
        if r.get("error"):
            c["error"] += 1
            continue
        met = json.loads(r.get("metrics_json") or "{}")
        met.setdefault("min_clearance", r.get("min_clearance"))
        met.setdefault("end_reason", r.get("end_reason"))
        for p in run_outcome(met, bool(r.get("completed"))).problems:
            c[p] = c.get(p, 0) + 1
        events = json.loads(r.get("events_json") or "{}").get("counts", {})
        c["deadline missed"] += int(events.get("deadline_missed", 0) > 0)
    return out


#: the monitor's slack columns and the summary's name for a negative one
_PREMISES = {
    "mon_switch_slack": "switch",
    "mon_progress_slack_m": "progress",
    "mon_terrain_reach_slack_m": "terrain_reach",
    "mon_tube_slack_m": "tube",
    "mon_cruise_pitch_slack_deg": "cruise_pitch",
}


def _f(v: Any) -> float:
    return float(v) if isinstance(v, (int, float)) and v is not None else math.nan


def row_violations(r: Mapping[str, Any]) -> tuple[list[str], list[str]]:
    """What the run monitor counts as broken in one row: clearance < d_min, |e| > e_bar, a premise
    slack < 0, arrival later than certified; and the premises whose slack is negative."""
    met = json.loads(r.get("metrics_json") or "{}")
    bad = []
    if _f(r.get("min_clearance")) < _f(met.get("d_min")):
        bad.append("clearance < d_min")
    if _f(r.get("mon_cross_track_slack_m")) < 0:
        bad.append("|e| > e_bar")
    neg = [name for col, name in _PREMISES.items() if _f(r.get(col)) < 0]
    if neg:
        bad.append("premise slack < 0")
    if _f(r.get("mon_arrival_slack_s")) < 0:
        bad.append("arrival later than certified")
    return bad, neg


def monitor_counts(rows: Sequence[dict[str, Any]]) -> dict[str, dict[str, Any]]:
    """Per controller, over the rows the run monitor speaks of: runs with clearance < d_min,
    |e| > e_bar (cross-track slack < 0), a premise slack < 0 (and which), arrival later than
    certified, any of these; the least value of each slack; rows with certified arrival times."""
    out: dict[str, dict[str, Any]] = {}
    for r in rows:
        if not r.get("mon_applies"):
            continue
        c = out.setdefault(
            str(r["controller"]),
            {
                "monitored": 0,
                "clearance < d_min": 0,
                "|e| > e_bar": 0,
                "premise slack < 0": 0,
                "arrival later than certified": 0,
                "any": 0,
                "arrival checked": 0,
                "by_premise": dict.fromkeys(_PREMISES.values(), 0),
                "least": {},
            },
        )
        c["monitored"] += 1
        bad, neg = row_violations(r)
        for name in neg:
            c["by_premise"][name] += 1
        c["arrival checked"] += int(math.isfinite(_f(r.get("mon_arrival_slack_s"))))
        for b in bad:
            c[b] += 1
        c["any"] += int(bool(bad))
        for col in ("mon_cross_track_slack_m", "mon_arrival_slack_s", "min_clearance", *_PREMISES):
            v = _f(r.get(col))
            if math.isfinite(v):
                c["least"][col] = min(c["least"].get(col, math.inf), v)
    return out


def render_monitor(s: dict[str, Any]) -> list[str]:
    """The summary's monitor lines (a line with a violation starts with "VIOLATED")."""
    lines = []
    for ctrl, c in (s.get("monitor") or {}).items():
        bp = ", ".join(f"{k} {v}" for k, v in c["by_premise"].items())
        flag = "VIOLATED " if c["any"] else ""
        lines.append(
            f"{flag}monitor ({ctrl}, {c['monitored']} runs monitored): {c['clearance < d_min']} with "
            f"clearance < d_min, {c['|e| > e_bar']} with |e| > e_bar, {c['premise slack < 0']} with a "
            f"premise slack < 0 ({bp}), {c['arrival later than certified']} arriving later than certified "
            f"({c['arrival checked']} with certified arrival times); {c['any']} runs with any"
        )
        least = ", ".join(f"{k} {v:+.4g}" for k, v in sorted(c["least"].items()))
        lines.append(f"  least slacks: {least}")
    return lines


def render_summary(s: dict[str, Any]) -> str:
    lines = [
        f"campaign {s['campaign_id']}: {s['rows']} rows ({s['errors']} without an answer, "
        f"{s['retried_rows']} retried after a worker loss)",
        f"{'controller':<10} {'specification':<18} {'N':>5} {'k':>4} {'CP upper':>9} "
        f"{'worst rob.':>11}  statement",
    ]
    for st in s["statistics"]:
        cp = "-" if st["n"] == 0 else f"{st['cp_upper']:.4f}"
        wr = "-" if st["worst_robustness"] is None or st["n"] == 0 else f"{st['worst_robustness']:+.4g}"
        lines.append(
            f"{st['controller']:<10} {st['spec']:<18} {st['n']:>5} {st['violations']:>4} {cp:>9} "
            f"{wr:>11}  {st['statement']}"
        )
    for ctrl, c in (s.get("outcomes") or {}).items():
        lines.append(
            f"{ctrl}: {c['collision']} collision{'s' if c['collision'] != 1 else ''}, "
            f"{c['below d_min']} below d_min, {c['input bound broken']} input bound broken, "
            f"{c['pitch bound broken']} pitch bound broken, {c['incomplete']} incomplete, "
            f"{c['error']} without an answer, of {c['rows']} rows; {c['deadline missed']} rows "
            "missed a control deadline (solve > dt, measured wall time)"
        )
    lines += render_monitor(s)
    if str(s.get("family", "")).startswith("uncharted"):
        where = "at its limit" if s["family"] == "uncharted" else "1.5 times its slope and height"
        lines.append(
            f"rows: bump fields of the design's [world.unknown] class, {where}, on its own chart "
            "(campaign.json 'distribution')"
        )
    if s.get("family") == "adversarial_heave":
        lines.append(
            "rows: the adversarial heave family (deterministic profiles, campaign.json 'distribution'); "
            "no violation bound is drawn from them"
        )
    else:
        lines.append(
            f"bounds: one-sided Clopper-Pearson at confidence {s['confidence']}, over the distribution "
            "in campaign.json ('distribution')"
        )
    tp = s.get("throughput") or {}
    if tp.get("scenarios_per_s") is not None:
        lines.append(
            f"throughput: {tp['rows']} rows in {tp['wall_s']:.1f} s = {tp['scenarios_per_s']:.3f} scenarios/s"
        )
    f = s.get("falsifier")
    if f:
        how = "CMA-ES" if f.get("method", "cma") == "cma" else "random search"
        lines.append(
            f"falsifier ({how}, {f['budget']} runs, {f['segments']} heave segments): min "
            f"{f['spec']} robustness {f['best_robustness']:+.4g}, re-simulated as row "
            f"{f['best_row']} "
            f"({f['resimulated_robustness']:+.4g}, trajectory reproduced: {f['reproduced']})"
            + (
                f"; {f['unanswered']} of {f['budget']} candidates without an answer (scored +inf: not "
                "counterexamples, and not searched)"
                if f.get("unanswered")
                else ""
            )
        )
        lines += [f"  searched {k}: {v}" for k, v in (f.get("search_space") or {}).items()]
        if f.get("best_bumps"):
            lines.append(
                "  worst bumps (centre, plateau width, plateau height) [m]: "
                + "; ".join(f"({c:.0f}, {w:.0f}, {h:.2f})" for c, w, h in f["best_bumps"])
            )
    for spec, a in (s.get("adversarial_search") or {}).items():
        what = "clearance robustness" if spec == "clearance" else "1 - max |e|/e_bar"
        lines.append(
            f"CMA-ES on {what}: {a['budget']} runs (rows {a['rows'][0]}..{a['rows'][1]}, "
            f"{a['segments']} heave segments of {a['segment_s']:.1f} s), least {a['best_robustness']:+.4g} "
            f"at row {a['best_row']}"
        )
    return "\n".join(lines) + "\n"


# --------------------------------------------------------------------------- simulate --from


def add_from_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--from",
        dest="from_dir",
        default=None,
        metavar="DIR",
        help="re-run one row of the campaign in DIR (with --row)",
    )
    p.add_argument("--row", type=int, default=None, metavar="K", help="row index of --from DIR")


def cmd_simulate_from(args: argparse.Namespace, out: TextIO) -> int:
    """Re-run row K of a campaign and write its trajectory, metrics and plot; exit 0 when the
    trajectory's digest equals the row's (the same run) and the run is ok, 1 when it differs or
    the run collides, goes below d_min, breaks an input or pitch bound or misses a waypoint
    (:func:`rnmpc_verify.outcome.run_outcome`, as plain ``simulate``) or the run monitor records a
    negative slack (``sim.monitor``)."""
    from ..design import design_from_dict
    from ..outcome import run_outcome
    from ..report.plots import plot_design_runs
    from ..report.runs import monitor_lines
    from .rows import run_monitor, run_scenario, trajectory_digest
    from .scenario import Scenario, build
    from .store import load_meta, load_rows

    if args.from_dir is None:
        raise RnmpcError(
            f"--row {args.row} picks a row of a campaign: add --from DIR (a directory written by "
            "'rnmpc-verify campaign'), or drop --row to simulate FILE"
        )
    if args.row is None:
        raise RnmpcError(f"--from {args.from_dir} needs --row K, the index of the row to re-run")
    given = [x for x, v in (("FILE", args.file), ("--disturbance", args.disturbance)) if v is not None]
    if given:
        raise RnmpcError(
            "simulate --from DIR --row K takes the design, world and heave from the campaign row; "
            f"drop {' and '.join(given)}"
        )
    if args.controller != "rnmpc":
        raise RnmpcError(
            f"--controller {args.controller}: simulate --from DIR --row K re-runs the row's own "
            "controller; drop --controller"
        )
    meta = load_meta(args.from_dir)
    rows = {int(r["row"]): r for r in load_rows(args.from_dir)}
    if args.row not in rows:
        raise RnmpcError(
            f"--row {args.row}: the campaign in {args.from_dir} has no such row "
            f"({len(rows)} rows{', ' + str(min(rows)) + '..' + str(max(rows)) if rows else ''})"
        )
    row = rows[args.row]
    design = design_from_dict(meta["design_raw"], source=f"campaign {meta['campaign_id']}")
    scn = Scenario.from_row(row)
    traj, met, _ = run_scenario(design, scn)
    mon = run_monitor(design, scn, traj, meta.get("reading", "structural"))
    digest = trajectory_digest(traj)
    outdir = Path(args.output)
    npz, js = traj.save(outdir)
    (outdir / "metrics.json").write_text(json.dumps(met.to_dict(), indent=2) + "\n", encoding="utf-8")
    mon_doc = mon.to_json() | {"events": [e.__dict__ for e in mon.events()]}
    (outdir / "monitor.json").write_text(json.dumps(mon_doc, indent=2) + "\n", encoding="utf-8")
    d, world, _ = build(design, scn)
    png = outdir / "trajectory.png"
    plot_design_runs(
        d,
        [traj],
        world,
        png,
        f"campaign {meta['campaign_id']} row {args.row}: {row['controller']} on world {world.name}",
    )
    same = digest == row["traj_sha256"]
    outcome = run_outcome(met.to_dict(), traj.completed)
    out.write(
        f"row {args.row}: {row['controller']} {row['scn_heave_kind']} heave, end {traj.end_reason}, "
        f"min clearance {met.min_clearance:.3f} m (row: {row['min_clearance']:.3f} m)\n"
    )
    out.write(outcome.sentence() + "\n")
    out.write("".join(line + "\n" for line in monitor_lines(mon_doc)))
    out.write(f"trajectory sha256 {digest[:16]}... {'matches' if same else 'DIFFERS FROM'} the row's\n")
    out.write(f"wrote {npz}, {js}, {outdir / 'metrics.json'}, {outdir / 'monitor.json'}, {png}\n")
    return 0 if same and outcome.ok and not mon.negative else 1
