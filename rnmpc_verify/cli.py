"""``rnmpc-verify``: a thin command-line shell over the Python API.

``main(argv) -> int`` never raises: a user error prints one line on stderr and returns 2; an
unexpected failure prints one line and returns 3 (set ``RNMPC_VERIFY_DEBUG=1`` for the
traceback). Each command's handler only parses, calls the API and prints what it returns.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import sys
from typing import Any, Callable, Iterator, Sequence, TextIO

from .errors import DesignError, RnmpcError

__all__ = ["main", "run", "build_parser"]

EXIT_OK, EXIT_FAIL, EXIT_USAGE, EXIT_INTERNAL = 0, 1, 2, 3


class _Parser(argparse.ArgumentParser):
    """argparse that raises instead of exiting, so main() controls output and exit codes."""

    def error(self, message: str) -> None:  # type: ignore[override]
        raise _UsageError(f"{self.prog}: {message}")


class _UsageError(Exception):
    pass


def _design_arg(p: argparse.ArgumentParser) -> None:
    p.add_argument("file", nargs="?", default=None,
                   help="design file (TOML); default: the embedded preset tase2024")


def _disturbance_arg(p: argparse.ArgumentParser) -> None:
    from .design import DISTURBANCE_KINDS

    p.add_argument("--disturbance", default=None, metavar="KIND", choices=DISTURBANCE_KINDS,
                   help="override [disturbance].kind")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="rnmpc-verify", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", parser_class=_Parser, metavar="COMMAND")

    design = sub.add_parser("design", help="inspect design files")
    dsub = design.add_subparsers(dest="design_command", parser_class=_Parser, metavar="ACTION")
    show = dsub.add_parser("show", help="print the normalised design with derived quantities")
    _design_arg(show)
    show.add_argument("--format", choices=("text", "json"), default="text")
    show.set_defaults(handler=_cmd_design_show)

    check = sub.add_parser("check", help="check every theorem condition of the paper for a design")
    _design_arg(check)
    check.add_argument("--reading", choices=("literal", "structural", "both"), default="both")
    check.add_argument("--format", choices=("text", "json"), default="text")
    check.add_argument("--budget", type=float, default=None, metavar="SECONDS",
                       help="time budget per for-all condition")
    check.set_defaults(handler=_cmd_check)

    recheck = sub.add_parser("recheck", help="re-verify a certificate or counterexample JSON file")
    recheck.add_argument("evidence", help="evidence JSON written by check")
    recheck.set_defaults(handler=_cmd_recheck)
    schema = sub.add_parser("schema", help="print the JSON Schema of a document kind")
    schema.add_argument("kind", choices=("design", "check", "report", "trajectory"))
    schema.set_defaults(handler=_cmd_schema)

    sim = sub.add_parser("simulate", help="run one closed loop and write its trajectory and plot")
    _design_arg(sim)
    sim.add_argument("--controller", choices=("rnmpc", "dva"), default="rnmpc")
    sim.add_argument("-o", "--output", required=True, metavar="DIR")
    _disturbance_arg(sim)
    sim.set_defaults(handler=_cmd_simulate)

    cmp_ = sub.add_parser("compare", help="RNMPC vs DVA on the design's world with the same "
                                          "disturbance: metrics table, trajectories, plot")
    _design_arg(cmp_)
    cmp_.add_argument("-o", "--output", required=True, metavar="DIR")
    _disturbance_arg(cmp_)
    cmp_.add_argument("--seeds", type=int, default=1, metavar="N",
                      help="repeat with N disturbance seeds, [disturbance].seed + 0..N-1 (default 1)")
    cmp_.set_defaults(handler=_cmd_compare)

    rep = sub.add_parser("report", help="write the verification report (HTML, Markdown, JSON, "
                                        "evidence, figures) into DIR, all or nothing")
    _design_arg(rep)
    rep.add_argument("-o", "--output", required=True, metavar="DIR")
    rep.add_argument("--no-sim", action="store_true", help="skip the closed-loop comparison")
    rep.add_argument("--budget", type=float, default=None, metavar="SECONDS",
                     help="time budget per for-all condition")
    rep.add_argument("--seeds", type=int, default=1, metavar="N",
                     help="compare with N disturbance seeds, [disturbance].seed + 0..N-1 (default 1)")
    rep.set_defaults(handler=_cmd_report)
    return parser


# --------------------------------------------------------------------------- handlers
# Each handler: (args, stdout) -> exit code. Errors propagate to main() as RnmpcError.

def _cmd_design_show(args: argparse.Namespace, out: TextIO) -> int:
    from .design import load_design

    design = load_design(args.file)
    data = design.to_dict()
    if args.format == "json":
        out.write(json.dumps(data, indent=2) + "\n")
        return EXIT_OK
    out.write(_design_text(data))
    return EXIT_OK


def _design_text(data: dict[str, Any]) -> str:
    import math

    lines = [f"design {data['name']}  ({data['source']})"]
    for section, values in data.items():
        if not isinstance(values, dict):
            continue
        lines.append(f"[{section}]")
        for key, val in values.items():
            shown = val
            if isinstance(val, float) and key.startswith(("pitch", "half_swath", "beam_step")):
                shown = f"{val:.6g} rad ({math.degrees(val):.6g} deg)"
            lines.append(f"  {key:<{max(22, len(key))}} {shown}")
    return "\n".join(lines) + "\n"


@contextlib.contextmanager
def _progress(title: str) -> Iterator[Callable[[str], None] | None]:
    """A transient rich status line on stderr while long work runs; nothing when stderr is
    not a terminal (pipes, CI), so machine-read output stays clean."""
    if not sys.stderr.isatty():
        yield None
        return
    from rich.console import Console
    from rich.markup import escape

    with Console(stderr=True).status(f"{title}: starting") as status:
        yield lambda message: status.update(escape(f"{title}: {message}"))


def _cmd_check(args: argparse.Namespace, out: TextIO) -> int:
    from .certify.checklist import run_checklist
    from .design import load_design

    design = load_design(args.file)
    readings = ("literal", "structural") if args.reading == "both" else (args.reading,)
    if args.budget is not None and not (args.budget > 0):
        raise RnmpcError(f"--budget must be > 0 seconds; got {args.budget}")
    with _progress("check") as progress:
        checklist = run_checklist(design, readings=readings, budget_s=args.budget,
                                  progress=progress)
    doc = checklist.to_json()
    if args.format == "json":
        out.write(json.dumps(doc, indent=2, allow_nan=False) + "\n")
    else:
        from .report.console import render_check

        out.write(render_check(doc))
    return checklist.exit_code


def _cmd_recheck(args: argparse.Namespace, out: TextIO) -> int:
    from .kernel import recheck_path

    report = recheck_path(args.evidence)  # CertificateError (malformed, a limit) -> exit 2
    out.write(report.render())
    return report.exit_code


def _cmd_schema(args: argparse.Namespace, out: TextIO) -> int:
    from .documents import schema_text

    out.write(schema_text(args.kind))  # DocumentError (model not present yet) -> exit 2
    return EXIT_OK


def _cmd_simulate(args: argparse.Namespace, out: TextIO) -> int:
    """Exit 0 when the run completed with clearance >= d_min and no input or pitch violation,
    1 otherwise (the files are written either way)."""
    from pathlib import Path

    from .design import load_design
    from .report.plots import plot_runs
    from .sim.closed_loop import compute_metrics, make_controller, simulate
    from .sim.disturbance import make_disturbance
    from .sim.world import make_world

    design = load_design(args.file)
    world = make_world(design)
    dist = make_disturbance(design, kind=args.disturbance)
    ctrl = make_controller(design, args.controller)
    traj = simulate(design, ctrl, world=world, disturbance=dist, name=args.controller)
    metrics = compute_metrics(traj, design)
    outdir = Path(args.output)
    npz, js = traj.save(outdir)
    (outdir / "metrics.json").write_text(json.dumps(metrics.to_dict(), indent=2) + "\n", encoding="utf-8")
    png = plot_runs([traj], world, outdir / "trajectory.png", d_min=design.mpc.safe_distance,
                    pitch_bound=design.limits.pitch_max, arrival_radius=design.mission.arrival_radius,
                    title=f"{design.name}: {args.controller} on world {world.name}")
    out.write(_metrics_table([metrics]))
    out.write(f"wrote {npz}, {js}, {outdir / 'metrics.json'}, {png}\n")
    ok = (traj.completed and metrics.min_clearance >= design.mpc.safe_distance
          and metrics.input_violations == 0 and metrics.time_pitch_violation == 0)
    return EXIT_OK if ok else EXIT_FAIL


def _cmd_compare(args: argparse.Namespace, out: TextIO) -> int:
    """Exit 0 once the comparison is written, whichever way its claims go."""
    from pathlib import Path

    from .design import load_design
    from .report.plots import plot_runs
    from .sim.closed_loop import compare
    from .sim.disturbance import make_disturbance
    from .sim.world import make_world

    if not (args.seeds >= 1):
        raise RnmpcError(f"--seeds must be >= 1; got {args.seeds}")
    base = load_design(args.file)
    world = make_world(base)
    outdir = Path(args.output)
    outdir.mkdir(parents=True, exist_ok=True)
    seeds = [base.disturbance.seed + i for i in range(args.seeds)]
    results = []
    for seed in seeds:
        design = base if seed == base.disturbance.seed else base.replace("disturbance.seed", seed)
        res = compare(design, world=world, disturbance=make_disturbance(design, kind=args.disturbance))
        results.append(res)
        sub = outdir if len(seeds) == 1 else outdir / f"seed_{seed}"
        for traj in res.runs:
            traj.save(sub / traj.controller)
    first = results[0]
    table = _metrics_table(list(first.metrics))
    claims = "".join(f"claim: {c.claim}: {c.verdict} (margin {c.margin:+.3f})\n" for c in first.claims)
    summary = _seed_table(seeds, results) if len(seeds) > 1 else ""
    doc = first.to_dict() if len(seeds) == 1 else {
        "seeds": {str(s): r.to_dict() for s, r in zip(seeds, results)},
        "claims_held": {c.claim: sum(r.claims[i].verdict == "holds" for r in results)
                        for i, c in enumerate(first.claims)},
        "runs": len(seeds)}
    (outdir / "comparison.json").write_text(json.dumps(doc, indent=2) + "\n", encoding="utf-8")
    dist = first.disturbance
    (outdir / "comparison.md").write_text(
        f"# {base.name}: RNMPC vs DVA on world {world.name}\n\ndisturbance: {dist['kind']} "
        f"(amplitude {dist['amplitude']} m/s, seed {dist['seed']})\n\n```\n{table}```\n\n{claims}"
        + (f"\n## {len(seeds)} disturbance seeds\n\n```\n{summary}```\n" if summary else ""),
        encoding="utf-8")
    png = plot_runs(list(first.runs), world, outdir / "comparison.png", d_min=base.mpc.safe_distance,
                    pitch_bound=base.limits.pitch_max, arrival_radius=base.mission.arrival_radius,
                    title=f"{base.name}: RNMPC vs DVA, disturbance {dist['kind']} seed {dist['seed']}")
    out.write(f"disturbance {dist['kind']} seed {dist['seed']}\n" + table + claims + summary)
    out.write(f"wrote {outdir / 'comparison.json'}, {outdir / 'comparison.md'}, {png} and the "
              f"trajectories under {outdir}\n")
    return EXIT_OK


def _cmd_report(args: argparse.Namespace, out: TextIO) -> int:
    """Exit 0 once the report is written, whatever its verdicts (they are its content); 2 for a bad
    file or option, 3 for an internal failure. Any failure leaves a previous DIR untouched."""
    from rich.console import Console
    from rich.markup import escape

    from .design import load_design
    from .report.writer import write_report

    if args.budget is not None and not (args.budget > 0):
        raise RnmpcError(f"--budget must be > 0 seconds; got {args.budget}")
    if not (args.seeds >= 1):
        raise RnmpcError(f"--seeds must be >= 1; got {args.seeds}")
    design = load_design(args.file)
    console = Console(file=sys.stderr, highlight=False)
    labels = {"checklist": "checking the conditions", "recheck": "re-checking the evidence",
              "comparison": "running RNMPC vs DVA", "writing": "writing the report"}
    status: list[Any] = []

    def on_stage(stage: str, seconds: float | None) -> None:
        if status:
            status.pop().stop()
        if seconds is None:
            if console.is_terminal:
                status.append(console.status(labels.get(stage, stage) + " ..."))
                status[-1].start()
        elif stage != "writing":
            console.print(f"{labels.get(stage, stage)}: done in {seconds:.1f} s")

    def progress(message: str) -> None:
        if status:
            status[-1].update(escape(f"{labels['checklist']}: {message}"))

    try:
        written = write_report(design, args.output, sim=not args.no_sim, budget_s=args.budget,
                               seeds=args.seeds, on_stage=on_stage, progress=progress)
    finally:
        if status:
            status.pop().stop()
    out.write(written.report.summary.headline + "\n")
    out.write("wrote " + ", ".join(str(p) for p in written.files) + "\n")
    return EXIT_OK


def _seed_table(seeds: list[int], results: list[Any]) -> str:
    """One row per seed: end, min clearance and mean closest approach per controller, claims."""
    names = [m.controller for m in results[0].metrics]
    head = "seed  " + "  ".join(f"{n + ' end':>12} {n + ' min clr':>13} {n + ' mean ca':>13}" for n in names)
    lines = [head + "  claims (H holds, F fails, I inconclusive)"]
    for s, r in zip(seeds, results):
        cells = "  ".join(f"{m.end_reason:>12} {m.min_clearance:>13.2f} "
                          f"{sum(m.closest_approach) / len(m.closest_approach):>13.2f}" for m in r.metrics)
        lines.append(f"{s:>4}  {cells}  {''.join(c.verdict[0].upper() for c in r.claims)}")
    held = [sum(r.claims[i].verdict == "holds" for r in results) for i in range(len(results[0].claims))]
    for i, c in enumerate(results[0].claims):
        lines.append(f"claim {i + 1} ({c.claim}): holds in {held[i]} of {len(results)} runs")
    return "\n".join(lines) + "\n"


def _metrics_table(metrics: list[Any]) -> str:
    """Rows: the metrics of the issue; one column per run."""
    def f(v: Any, fmt: str = "{:.3f}") -> str:
        return "-" if v is None else fmt.format(v)

    rows: list[tuple[str, list[str]]] = [
        ("end", [m.end_reason for m in metrics]),
        ("completion time [s]", [f(m.completion_time, "{:.1f}") for m in metrics]),
    ]
    for i in range(len(metrics[0].closest_approach)):
        rows.append((f"closest approach wp{i + 1} [m]", [f(m.closest_approach[i], "{:.2f}") for m in metrics]))
    rows += [
        ("min clearance [m]", [f(m.min_clearance, "{:.2f}") for m in metrics]),
        ("d_min [m]", [f(m.d_min, "{:.2f}") for m in metrics]),
        ("time below d_min [s]", [f(m.time_below_d_min, "{:.2f}") for m in metrics]),
        ("time in collision [s]", [f(m.time_in_collision, "{:.2f}") for m in metrics]),
        ("min altimeter [m]", [f(m.min_altimeter, "{:.2f}") for m in metrics]),
        ("input violations", [str(m.input_violations) for m in metrics]),
        ("max |pitch| [deg]", [f(m.pitch_max_abs * 57.29577951308232, "{:.2f}") for m in metrics]),
        ("time |pitch| > bound [s]", [f(m.time_pitch_violation, "{:.2f}") for m in metrics]),
        ("plans breaking a bound", [str(m.plan_violations) for m in metrics]),
        ("solve median [ms]", [f(m.solve_median * 1e3) for m in metrics]),
        ("solve p95 [ms]", [f(m.solve_p95 * 1e3) for m in metrics]),
        ("solve max [ms]", [f(m.solve_max * 1e3) for m in metrics]),
        ("steps not ok / failures", [f"{m.failed_steps} / {m.controller_failures}" for m in metrics]),
        ("control steps", [str(m.steps) for m in metrics]),
    ]
    w0 = max(len(r[0]) for r in rows)
    ws = [max(len(m.controller), *(len(r[1][j]) for r in rows)) for j, m in enumerate(metrics)]
    head = "  ".join([" " * w0] + [m.controller.rjust(w) for m, w in zip(metrics, ws)])
    lines = [head] + ["  ".join([name.ljust(w0)] + [v.rjust(w) for v, w in zip(vals, ws)])
                      for name, vals in rows]
    return "\n".join(lines) + "\n"


# --------------------------------------------------------------------------- entry points

def main(argv: Sequence[str] | None = None, out: TextIO | None = None,
         err: TextIO | None = None) -> int:
    out = out or sys.stdout
    err = err or sys.stderr
    try:
        args = build_parser().parse_args(list(sys.argv[1:] if argv is None else argv))
        handler: Callable[[argparse.Namespace, TextIO], int] | None = getattr(args, "handler", None)
        if handler is None:
            build_parser().print_help(out)
            return EXIT_USAGE
        return handler(args, out)
    except _UsageError as exc:
        err.write(f"{exc}\n")
        return EXIT_USAGE
    except DesignError as exc:
        err.write(f"rnmpc-verify: design error: {exc}\n")
        return EXIT_USAGE
    except RnmpcError as exc:
        err.write(f"rnmpc-verify: error: {exc}\n")
        return EXIT_USAGE
    except KeyboardInterrupt:
        err.write("rnmpc-verify: interrupted\n")
        return 130
    except Exception as exc:  # noqa: BLE001 - the CLI promises no traceback
        if os.environ.get("RNMPC_VERIFY_DEBUG"):
            raise
        err.write(f"rnmpc-verify: internal error: {type(exc).__name__}: {exc} "
                  "(set RNMPC_VERIFY_DEBUG=1 for the traceback)\n")
        return EXIT_INTERNAL


def run() -> None:
    """Console-script entry point."""
    sys.exit(main())


if __name__ == "__main__":
    run()
