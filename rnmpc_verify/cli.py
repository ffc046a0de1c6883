"""``rnmpc-verify``: a thin command-line shell over the Python API.

``main(argv) -> int`` never raises: a user error prints one line on stderr and returns 2; an
unexpected failure prints one line and returns 3 (set ``RNMPC_VERIFY_DEBUG=1`` for the
traceback). Each command is one entry of :data:`COMMANDS`: a function adding its arguments and a
handler of a few lines that calls the API and prints what it returns. The shared options
(design file, ``-o DIR``, ``--budget``, ``--seeds``, ``--disturbance``) are added by the
``*_arg`` helpers, which check their values once, while parsing; a command with ``-o`` has its
directory checked (:func:`rnmpc_verify.report.writer.check_output_dir`) before any work.
"""

from __future__ import annotations

import argparse
import contextlib
import errno
import io
import json
import os
import sys
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any, TextIO

from .errors import DesignError, RnmpcError

__all__ = [
    "main",
    "run",
    "build_parser",
    "COMMANDS",
    "Command",
    "EXIT_OK",
    "EXIT_FAIL",
    "EXIT_USAGE",
    "EXIT_INTERNAL",
]

EXIT_OK, EXIT_FAIL, EXIT_USAGE, EXIT_INTERNAL = 0, 1, 2, 3

DESCRIPTION = """\
Checks whether the theorems of the robust NMPC of Yu, Qiao & Shen (IEEE T-ASE 2024) for an
underactuated AUV hold for a design's numbers: the Lipschitz constant and prediction-error
bound, the tightened sets, the cost bounds, the terminal gains, set and level, recursive
feasibility and the ISS region, each in the literal and the structural reading, with a margin,
a re-checkable certificate or counterexample, and the smallest single change that would make a
failing condition hold. It also runs the controller in closed loop against the DVA baseline.
"""

EPILOG = """\
exit status:
  0  check: every condition holds; other commands: done
  1  check: a condition fails or is inconclusive; recheck: evidence rejected;
     simulate (also --from DIR --row K): the run collided, went below d_min or broke a bound
     (also a certified bound or premise the run monitor watches);
     compare, campaign, report: a run collided or went below d_min (after writing the output);
     repair: no repaired design was found;
     prove: a step of a proof fails or does not apply
  2  bad design file, bad option or an output directory that cannot be written
  3  internal error (RNMPC_VERIFY_DEBUG=1 shows the traceback)

FILE is a TOML design file; without it the embedded preset tase2024 (the paper's Sec. IV) is used.
"""

Handler = Callable[[argparse.Namespace, TextIO], int]


class _Parser(argparse.ArgumentParser):
    """argparse that raises instead of exiting, so main() controls output and exit codes."""

    def error(self, message: str) -> None:  # type: ignore[override]
        raise _UsageError(f"{self.prog}: {message}")

    def exit(self, status: int = 0, message: str | None = None) -> None:  # type: ignore[override]
        if message:
            sys.stderr.write(message)
        raise _Exit(status)


class _UsageError(Exception):
    pass


class _Exit(Exception):
    def __init__(self, status: int) -> None:
        super().__init__(status)
        self.status = status


# --------------------------------------------------------------------------- shared options


def _checked(check: Callable[[Any], Any], convert: Callable[[str], Any]) -> Callable[[str], Any]:
    """An argparse ``type`` that converts and then applies the API's own check."""

    def parse(text: str) -> Any:
        try:
            value = convert(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
        try:
            return check(value)
        except RnmpcError as exc:
            raise argparse.ArgumentTypeError(str(exc).removeprefix("rnmpc-verify: ")) from None

    return parse


def design_arg(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "file",
        nargs="?",
        default=None,
        metavar="FILE",
        help="design file (TOML); default: the embedded preset tase2024",
    )


def output_arg(p: argparse.ArgumentParser, marker: str) -> None:
    """``-o DIR``, checked before the handler runs; ``marker`` is the file a previous output of
    the command holds (such a DIR is replaced, any other non-empty DIR refused)."""
    p.add_argument(
        "-o",
        "--output",
        required=True,
        metavar="DIR",
        help=f"output directory, replaced as a whole (new, empty, or holding {marker})",
    )
    p.set_defaults(output_marker=marker)


#: the largest --budget [s]: the work it buys is counted in integers, and beyond this a run is
#: a hang, not an answer.
MAX_BUDGET_S = 1e6


def _budget(text: str) -> float:
    """--budget's number: finite and at most :data:`MAX_BUDGET_S` ("inf" or 1e400 overflowed
    the work count)."""
    import math

    value = float(text)
    if not math.isfinite(value) or value > MAX_BUDGET_S:
        raise argparse.ArgumentTypeError(
            f"--budget must be a finite number of seconds <= {MAX_BUDGET_S:g}; got {text!r}"
        )
    return value


def budget_arg(p: argparse.ArgumentParser) -> None:
    from .report.build import check_budget

    p.add_argument(
        "--budget",
        type=_checked(check_budget, _budget),
        default=None,
        metavar="SECONDS",
        help="work budget per for-all condition, in seconds at nominal speed (> 0); "
        "spent as counted work, so any machine gives the same answer",
    )


def seeds_arg(p: argparse.ArgumentParser, what: str) -> None:
    from .report.build import check_seeds

    p.add_argument(
        "--seeds",
        type=_checked(check_seeds, int),
        default=1,
        metavar="N",
        help=f"{what} with N disturbance seeds, [disturbance].seed + 0..N-1 (default 1)",
    )


def disturbance_arg(p: argparse.ArgumentParser) -> None:
    from .design import DISTURBANCE_KINDS

    p.add_argument(
        "--disturbance",
        default=None,
        metavar="KIND",
        choices=DISTURBANCE_KINDS,
        help="override [disturbance].kind: " + ", ".join(DISTURBANCE_KINDS),
    )


def format_arg(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--format",
        choices=("text", "json"),
        default="text",
        help="text: wrapped tables for a reader (default); json: the one document, for a program",
    )


def progress(title: str) -> Any:
    """The display of a long command on stderr (:class:`~.report.console_progress.ProgressDisplay`):
    rich bars with counts and an estimate in a terminal, timestamped lines otherwise; stdout
    (the machine-read output) stays clean either way."""
    from .report.console_progress import ProgressDisplay

    return ProgressDisplay(title)


def _write_json(out: TextIO, doc: Any) -> None:
    out.write(json.dumps(doc, indent=2, allow_nan=False) + "\n")


# --------------------------------------------------------------------------- commands


def _args_design_show(p: argparse.ArgumentParser) -> None:
    design_arg(p)
    format_arg(p)


def _cmd_design_show(args: argparse.Namespace, out: TextIO) -> int:
    from .design import load_design
    from .report.tables import design_rows, render, rich_table

    data = load_design(args.file).to_dict()
    if args.format == "json":
        _write_json(out, data)
    else:
        out.write(
            render(
                f"design {data['name']}  ({data['source']})",
                rich_table(["section", "key", "value"], design_rows(data)),
            )
        )
    return EXIT_OK


def _args_check(p: argparse.ArgumentParser) -> None:
    design_arg(p)
    p.add_argument(
        "--reading",
        choices=("literal", "structural", "sampled", "both", "all"),
        default="both",
        help="literal: the paper's bounds as printed; structural: the same theorems with bounds "
        "from the model's structure (which states the heave enters); sampled: the prediction "
        "error of the continuous plant with held inputs (Property 1, Lemma 1, Remark 3); both "
        "(default): literal and structural; all: every reading",
    )
    p.add_argument(
        "--box",
        action="append",
        type=_box,
        default=None,
        metavar="KEY=LO:HI",
        help="prove the conditions for every value of KEY in [LO, HI], not for a sample "
        "(limits.heave_max); the file's other keys are kept; with --format json a box document",
    )
    format_arg(p)
    budget_arg(p)


def _box(text: str) -> Any:
    from .box import BoxError, parse_box

    try:
        return parse_box(text)
    except BoxError as exc:
        raise argparse.ArgumentTypeError(str(exc).removeprefix("rnmpc-verify: ")) from None


def _cmd_box(args: argparse.Namespace, design: Any, readings: tuple[str, ...], out: TextIO) -> int:
    from .box import BoxError, box_check
    from .documents.box import box_document
    from .report.box import render_box

    if len(args.box) > 1:
        raise BoxError("--box: one box at a time (only limits.heave_max has a route)")
    with progress("check --box") as tick:
        result = box_check(design, args.box[0], readings=readings, budget_s=args.budget, progress=tick)
    doc = box_document(result)
    if args.format == "json":
        _write_json(out, doc)
    else:
        out.write(render_box(doc))
    return result.exit_code


def _cmd_check(args: argparse.Namespace, out: TextIO) -> int:
    from .certify.checklist import run_checklist
    from .design import load_design
    from .report.console import render_check

    design = load_design(args.file)
    from .settings import READINGS

    readings = (
        ("literal", "structural")
        if args.reading == "both"
        else READINGS
        if args.reading == "all"
        else (args.reading,)
    )
    if args.box:
        return _cmd_box(args, design, readings, out)
    with progress("check") as tick:
        checklist = run_checklist(design, readings=readings, budget_s=args.budget, progress=tick)
    doc = checklist.to_json()
    if args.format == "json":
        _write_json(out, doc)
    else:
        out.write(render_check(doc))
    return checklist.exit_code


def _args_tolerance(p: argparse.ArgumentParser) -> None:
    from .settings import READINGS

    design_arg(p)
    p.add_argument(
        "--param",
        action="append",
        required=True,
        metavar="KEY",
        help="a design key, as in the file (e.g. limits.heave_max, formulation.corridor, mpc.dt); "
        "repeat for several",
    )
    p.add_argument(
        "--condition",
        action="append",
        metavar="ID",
        help="a target condition (repeatable); default: every condition of the design's formulation",
    )
    p.add_argument(
        "--reading",
        choices=(*READINGS, "all"),
        default="all",
        help="the reading the targets must hold in; all (default): every reading",
    )
    p.add_argument(
        "--steps",
        type=_count(1, 40),
        default=None,
        help="outward steps per side (doubling), default 16",
    )
    p.add_argument(
        "--bisections",
        type=_count(0, 40),
        default=None,
        help="bisection steps per end, default 8",
    )
    format_arg(p)
    budget_arg(p)


def _count(lo: int, hi: int) -> Callable[[str], int]:
    def parse(text: str) -> int:
        if not (text.isascii() and text.isdecimal()) or not lo <= int(text) <= hi:
            raise argparse.ArgumentTypeError(f"an integer from {lo} to {hi}, got {text!r}")
        return int(text)

    return parse


def _cmd_tolerance(args: argparse.Namespace, out: TextIO) -> int:
    from . import tolerance as tol
    from .design import load_design
    from .documents.tolerance import tolerance_document
    from .report.tolerance import render_tolerance
    from .settings import READINGS

    design = load_design(args.file)
    readings = READINGS if args.reading == "all" else (args.reading,)
    with progress("tolerance") as tick:
        result = tol.tolerance(
            design,
            args.param,
            conditions=args.condition,
            readings=readings,
            budget_s=args.budget,
            steps=args.steps or tol.STEPS,
            bisections=tol.BISECTIONS if args.bisections is None else args.bisections,
            progress=tick,
        )
    if args.format == "json":
        _write_json(out, tolerance_document(result))
    else:
        out.write(render_tolerance(result))
    return result.exit_code


def _args_atlas(p: argparse.ArgumentParser) -> None:
    from .settings import READINGS

    design_arg(p)
    p.add_argument(
        "--x",
        required=True,
        metavar="KEY=LO:HI",
        help="the x axis, every value of it proved as a parameter box (limits.heave_max)",
    )
    p.add_argument(
        "--y",
        required=True,
        metavar="KEY=LO:HI",
        help="the y axis, a real design key (e.g. formulation.cruise_speed, limits.surge_max): the "
        "rows are the designs at --rows values of it, nothing is claimed between them",
    )
    p.add_argument("--rows", type=_count(1, 16), default=None, help="values of the y key, default 3")
    p.add_argument(
        "--condition",
        action="append",
        metavar="ID",
        help="a condition to map (repeatable), with every condition it rests on; default: all",
    )
    p.add_argument(
        "--reading",
        choices=(*READINGS, "both"),
        default="both",
        help="both (default): literal and structural; or one reading",
    )
    p.add_argument(
        "--bisections",
        type=_count(0, 8),
        default=None,
        help="bisections per condition a row's box does not prove at its upper end, default 4",
    )
    p.add_argument(
        "--probes",
        type=_count(1, 32),
        default=None,
        help="checks per row at most (its upper end first), default 32",
    )
    output_arg(p, "atlas.json")
    budget_arg(p)


def _cmd_atlas(args: argparse.Namespace, out: TextIO) -> int:
    """Exit 0 once written, whatever its cells; 2 for a bad file or option (before any work)."""
    from . import atlas as at
    from .design import load_design
    from .report.atlas import render_atlas, write_atlas

    design = load_design(args.file)
    with progress("atlas") as tick:
        result = at.atlas_of_axes(
            design,
            args.x,
            args.y,
            rows=args.rows,
            conditions=args.condition,
            reading=args.reading,
            bisections=args.bisections,
            probes=args.probes,
            budget_s=args.budget,
            progress=tick,
        )
    doc, files = write_atlas(result, args.output)
    out.write(render_atlas(doc))
    out.write("wrote " + ", ".join(str(f) for f in files) + "\n")
    return EXIT_OK


def _args_prove(p: argparse.ArgumentParser) -> None:
    design_arg(p)


def _cmd_prove(args: argparse.Namespace, out: TextIO) -> int:
    from .obligations import prove_command

    with progress("prove") as tick:  # a path-following chain is decided as check decides it
        return prove_command(args.file, out, progress=tick)


def _args_recheck(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "evidence",
        metavar="EVIDENCE.json",
        help="a check document: DIR/evidence.json written by 'rnmpc-verify report', or "
        "the output of 'rnmpc-verify check --format json' saved to a file; or a tolerance "
        "document ('rnmpc-verify tolerance --format json'); or a box document ('rnmpc-verify "
        "check --box KEY=LO:HI --format json'); or an atlas, DIR/atlas.json ('rnmpc-verify atlas', "
        "its rows' box documents beside it)",
    )


def _cmd_recheck(args: argparse.Namespace, out: TextIO) -> int:
    from .errors import CertificateError
    from .kernel import recheck_path

    try:
        report = recheck_path(args.evidence)  # CertificateError (malformed, a limit) -> exit 2
    except CertificateError as exc:
        if not str(exc).startswith("not a check document"):
            raise
        raise CertificateError(f"{args.evidence}: {_not_a_check_document(args.evidence)}") from None
    out.write(report.render())
    return report.exit_code


def _not_a_check_document(path: str) -> str:
    """What the user gave ``recheck`` instead of a check document, and what to give it (the
    kernel has read the file within its size limit already)."""
    from pathlib import Path

    try:
        doc = json.loads(Path(path).read_text("utf-8"))
    except (OSError, ValueError):
        doc = None
    wanted = (
        "recheck reads a check document: DIR/evidence.json written by 'rnmpc-verify report', or "
        "'rnmpc-verify check --format json' saved to a file"
    )
    if isinstance(doc, dict) and "report" in doc and "checklist" in doc:
        return (
            "this is the report document (report.json), not a check document; use "
            f"{Path(path).with_name('evidence.json')}, the evidence written beside it"
        )
    if isinstance(doc, dict) and doc.get("kind") == "rnmpc-verify trajectory":
        return f"this is a saved trajectory, not a check document; {wanted}"
    return f"not a check document; {wanted}"


def _args_schema(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "kind",
        choices=("design", "check", "report", "trajectory", "tolerance", "box", "atlas"),
        help="design: the TOML design file; check: check --format json and evidence.json; "
        "report: report.json; trajectory: a saved trajectory's .json; tolerance: tolerance "
        "--format json; box: check --box ... --format json; atlas: DIR/atlas.json of atlas",
    )


def _cmd_schema(args: argparse.Namespace, out: TextIO) -> int:
    from .documents import schema_text

    out.write(schema_text(args.kind))  # DocumentError (model not present yet) -> exit 2
    return EXIT_OK


def _args_simulate(p: argparse.ArgumentParser) -> None:
    design_arg(p)
    p.add_argument(
        "--controller",
        choices=("rnmpc", "dva"),
        default="rnmpc",
        help="rnmpc: the paper's robust NMPC (default); dva: the DVA baseline of Eqs. 37-41",
    )
    output_arg(p, "metrics.json")
    disturbance_arg(p)
    from .campaign.cli import add_from_arguments

    add_from_arguments(p)  # --from DIR --row K: one campaign row


def _cmd_simulate(args: argparse.Namespace, out: TextIO) -> int:
    """Exit 0 when the run completed with clearance >= d_min, no input or pitch violation and no
    negative slack of the run monitor (``sim.monitor``: a certified path-following bound or premise
    broken), 1 otherwise: the outcome and monitor lines name it; the files are written either way."""
    from .design import load_design
    from .report.runs import metrics_table, monitor_lines, monitor_table, write_run
    from .report.tables import render

    if args.from_dir is not None or args.row is not None:
        from .campaign.cli import cmd_simulate_from

        return cmd_simulate_from(args, out)

    from .outcome import run_outcome

    written = write_run(
        load_design(args.file), args.output, controller=args.controller, disturbance=args.disturbance
    )
    out.write(render(metrics_table([written.metrics])))
    if written.monitor is not None and written.monitor["applies"]:
        out.write(render(monitor_table(written.monitor)))
    out.write(run_outcome(written.metrics, written.completed).sentence() + "\n")
    out.write("".join(line + "\n" for line in monitor_lines(written.monitor)))
    out.write("wrote " + ", ".join(str(p) for p in written.files) + "\n")
    return EXIT_OK if written.ok else EXIT_FAIL


def _args_compare(p: argparse.ArgumentParser) -> None:
    design_arg(p)
    output_arg(p, "comparison.json")
    disturbance_arg(p)
    seeds_arg(p, "repeat")


def _cmd_compare(args: argparse.Namespace, out: TextIO) -> int:
    """Exit 0 once the comparison is written and no run of any seed collided or went below
    d_min, whichever way the paper's claims go; 1 when a run did (its outcome line says which)."""
    from .design import load_design
    from .report.runs import comparison_outcomes, metrics_table, seed_table, write_comparison
    from .report.sections import claim_sentence
    from .report.tables import render

    w = write_comparison(load_design(args.file), args.output, seeds=args.seeds, disturbance=args.disturbance)
    first = w.runs[0]
    dist = first["disturbance"]
    claims = [claim_sentence(c) for c in first["claims"]]
    more = [seed_table(w.seeds, w.runs)] if len(w.seeds) > 1 else []
    out.write(
        render(
            f"disturbance {dist['kind']} seed {dist['seed']}",
            metrics_table(list(first["metrics"].values())),
            *claims,
            *more,
        )
    )
    lines, broken = comparison_outcomes(w)
    out.write("".join(line + "\n" for line in lines))
    out.write(f"wrote {', '.join(str(p) for p in w.files)} and the trajectories under {w.directory}\n")
    return EXIT_FAIL if broken else EXIT_OK


def _args_report(p: argparse.ArgumentParser) -> None:
    design_arg(p)
    output_arg(p, "report.json")
    p.add_argument("--no-sim", action="store_true", help="skip the closed-loop comparison")
    budget_arg(p)
    seeds_arg(p, "compare")
    p.add_argument("--campaign", default=None, metavar="DIR", help="add the campaign in DIR to the report")
    p.add_argument(
        "--repaired",
        default=None,
        metavar="FILE",
        help="add the paper formulation vs this path-following design (e.g. repair's repaired.toml), "
        "both in closed loop under held heave +w_bar",
    )
    p.add_argument(
        "--atlas",
        default=None,
        metavar="DIR",
        help="add the atlas in DIR ('rnmpc-verify atlas' of this design), re-checked first",
    )


def _cmd_report(args: argparse.Namespace, out: TextIO) -> int:
    """Exit 0 once written, whatever its verdicts; 1 when a run in it collides or goes below d_min
    (a ``collision:`` line each); 2 bad file or option; 3 internal. A failure keeps a previous DIR."""
    from .design import load_design
    from .report.writer import write_report

    design = load_design(args.file)
    with progress("report") as display:
        written = write_report(
            design,
            args.output,
            sim=not args.no_sim,
            budget_s=args.budget,
            seeds=args.seeds,
            on_stage=display.stage,
            progress=display,
            campaign=args.campaign,
            repaired=args.repaired,
            atlas=args.atlas,
        )
    out.write(f"{written.report.summary.headline}\nwrote {', '.join(str(p) for p in written.files)}\n")
    from .report.runs import written_report_collisions

    hits = written_report_collisions(written.files)
    out.writelines(line + "\n" for line in hits)
    return EXIT_FAIL if hits else EXIT_OK


def _args_repair(p: argparse.ArgumentParser) -> None:
    design_arg(p)
    output_arg(p, "changes.json")
    budget_arg(p)


def _cmd_repair(args: argparse.Namespace, out: TextIO) -> int:
    """Exit 0 when the repaired design's check holds everywhere, 1 when no repair was found
    (changes.json names the blocking condition), 2 for a bad file or option."""
    from .pathfollow.repair import run_cli

    with progress("repair") as tick:
        return run_cli(args.file, args.output, args.budget, out, tick)


def _args_campaign(p: argparse.ArgumentParser) -> None:
    from .campaign.cli import add_campaign_arguments

    add_campaign_arguments(p)


def _cmd_campaign(args: argparse.Namespace, out: TextIO) -> int:
    from .campaign.cli import cmd_campaign

    return cmd_campaign(args, out)


@dataclass(frozen=True)
class Command:
    """One command: its name (``"design show"`` for a sub-action), help, arguments, handler."""

    name: str
    help: str
    add_args: Callable[[argparse.ArgumentParser], None]
    handler: Handler


COMMANDS: tuple[Command, ...] = (
    Command(
        "design show",
        "print the normalised design (SI units, radians) with derived quantities",
        _args_design_show,
        _cmd_design_show,
    ),
    Command("check", "check every theorem condition of the paper for a design", _args_check, _cmd_check),
    Command(
        "tolerance",
        "how far each named design key may move with the conditions holding: each end a value "
        "where they are certified and one beyond where a condition is refuted (or a stated gap)",
        _args_tolerance,
        _cmd_tolerance,
    ),
    Command(
        "atlas",
        "a 2-D slice of the design space: rows of parameter boxes, each cell certified to hold, "
        "refuted (the condition named) or undecided, with a figure and re-checkable documents in DIR",
        _args_atlas,
        _cmd_atlas,
    ),
    Command(
        "prove",
        "check every step of the proofs a design claims, exactly: Theorems 1-3 for the paper's "
        "formulation, the path-following chain for a path-following design (exit 0 only if every "
        "claimed step holds)",
        _args_prove,
        _cmd_prove,
    ),
    Command(
        "recheck",
        "rebuild every claim of a check document from its design and re-verify its proofs",
        _args_recheck,
        _cmd_recheck,
    ),
    Command("schema", "print the JSON Schema of a document kind", _args_schema, _cmd_schema),
    Command(
        "simulate",
        "run one closed loop and write its trajectory, metrics and plot",
        _args_simulate,
        _cmd_simulate,
    ),
    Command(
        "compare",
        "RNMPC vs DVA on the design's world with the same disturbance: metrics, "
        "the paper's claims, trajectories, plot",
        _args_compare,
        _cmd_compare,
    ),
    Command(
        "repair",
        "the nearest path-following design whose conditions hold: repaired.toml, check.json, "
        "changes.json in DIR (exit 0 repaired, 1 no repaired design found: changes.json names the "
        "condition that blocks it, 2 bad file or option)",
        _args_repair,
        _cmd_repair,
    ),
    Command(
        "report",
        "write the verification report (HTML, Markdown, JSON, evidence, figures) into DIR, all or nothing",
        _args_report,
        _cmd_report,
    ),
    Command(
        "campaign",
        "many closed loops over random scenarios on dask: STL robustness, violation bounds, "
        "falsification, Parquet rows",
        _args_campaign,
        _cmd_campaign,
    ),
)


# --------------------------------------------------------------------------- entry points


def build_parser(argv: Sequence[str] | None = None) -> argparse.ArgumentParser:
    """The whole parser; given ``argv`` whose command is known, the other commands get their
    help line but not their arguments (building them imports what only they use: the campaign's
    and the report's modules cost a ``check`` a fifth of a second)."""
    heads = {c.name.partition(" ")[0] for c in COMMANDS}
    first = next((a for a in argv or () if not a.startswith("-")), None)
    wanted = first if first in heads else None
    parser = _Parser(
        prog="rnmpc-verify",
        description=DESCRIPTION,
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--version", action="store_true", help="print the version and exit")
    sub = parser.add_subparsers(dest="command", parser_class=_Parser, metavar="COMMAND")
    groups: dict[str, Any] = {}
    for cmd in COMMANDS:
        head, _, action = cmd.name.partition(" ")
        if action:  # "design show": a sub-action of a command group
            if head not in groups:
                group = sub.add_parser(head, help=f"{head} commands")
                groups[head] = group.add_subparsers(
                    dest=f"{head}_command", parser_class=_Parser, metavar="ACTION"
                )
            p = groups[head].add_parser(action, help=cmd.help, description=cmd.help)
        else:
            p = sub.add_parser(head, help=cmd.help, description=cmd.help)
        if wanted is None or head == wanted:
            cmd.add_args(p)
        p.set_defaults(handler=cmd.handler)
    return parser


def _dispatch(argv: list[str], out: TextIO) -> int:
    parser = build_parser(argv)
    with contextlib.redirect_stdout(out):  # --help goes to ``out``
        args = parser.parse_args(argv)
    if args.version:
        from . import __version__

        out.write(f"rnmpc-verify {__version__}\n")
        return EXIT_OK
    handler: Handler | None = getattr(args, "handler", None)
    if handler is None and args.command is not None:  # a command group without its action
        actions = sorted(c.name.partition(" ")[2] for c in COMMANDS if c.name.startswith(args.command + " "))
        raise _UsageError(
            f"rnmpc-verify {args.command}: name an action ({', '.join(actions)}), e.g. "
            f"'rnmpc-verify {args.command} {actions[0]} [FILE]'; "
            f"'rnmpc-verify {args.command} --help' lists them"
        )
    if handler is None:
        parser.print_help(out)
        return EXIT_USAGE
    if getattr(args, "output_marker", None):  # an unwritable -o costs no work
        from .report.writer import check_output_dir

        check_output_dir(args.output, args.output_marker)
    return handler(args, out)


def main(argv: Sequence[str] | None = None, out: TextIO | None = None, err: TextIO | None = None) -> int:
    # a closed standard stream is None in Python (``>&-``): errors then go nowhere, and the output
    # is refused before any work
    err = err or sys.stderr or open(os.devnull, "w", encoding="utf-8")  # noqa: SIM115
    out = out or _whole_writes(sys.stdout)
    if out is None:
        with contextlib.suppress(OSError):
            err.write("rnmpc-verify: cannot write the output: standard output is closed\n")
        return EXIT_USAGE
    try:
        with _warnings_as_notes(err):
            code = _dispatch(list(sys.argv[1:] if argv is None else argv), out)
            out.flush()  # a full disk or a closed pipe is met here, not in the interpreter's exit
            return code
    except _Exit as exc:
        return exc.status
    except _UsageError as exc:
        err.write(f"{exc}\n")
        return EXIT_USAGE
    except DesignError as exc:
        err.write(f"rnmpc-verify: design error: {exc}\n")
        return EXIT_USAGE
    except RnmpcError as exc:
        err.write(f"rnmpc-verify: {_user_message(exc)}\n")
        return EXIT_USAGE
    except KeyboardInterrupt:
        err.write("rnmpc-verify: interrupted\n")
        return 130
    except OSError as exc:
        if exc.errno in _OUTPUT_ERRNOS:
            # the environment, not the tool: standard output or a file that could not be written
            what = repr(exc.filename) if exc.filename else "the output (standard output or a file)"
            with contextlib.suppress(OSError):
                err.write(f"rnmpc-verify: cannot write {what}: {exc.strerror or exc}\n")
            return EXIT_USAGE
        if exc.filename is not None:  # a path the user gave (too long a name, a loop, ...)
            with contextlib.suppress(OSError):
                err.write(f"rnmpc-verify: cannot use {str(exc.filename)[:200]!r}: {exc.strerror or exc}\n")
            return EXIT_USAGE
        return _internal(err, exc)
    except Exception as exc:  # noqa: BLE001 - the CLI promises no traceback
        return _internal(err, exc)


def _internal(err: TextIO, exc: BaseException) -> int:
    """Exit 3 with one line naming the error (the traceback with RNMPC_VERIFY_DEBUG=1)."""
    if os.environ.get("RNMPC_VERIFY_DEBUG"):
        raise exc
    with contextlib.suppress(OSError):
        err.write(
            f"rnmpc-verify: internal error: {type(exc).__name__}: {_one_line(exc)} "
            "(set RNMPC_VERIFY_DEBUG=1 for the traceback)\n"
        )
    return EXIT_INTERNAL


def _whole_writes(stream: TextIO | None) -> TextIO | None:
    """``stream``, or where its bytes go to an unbuffered raw file (``python -u``,
    PYTHONUNBUFFERED), the same file behind a buffered writer: a raw write to a pipe may take only
    part of the bytes and say so by its count, which the text layer ignores, so a reader that
    closed early got a cut document and no error; a buffered writer writes the rest or raises."""
    raw = getattr(stream, "buffer", None)
    if stream is None or not isinstance(raw, io.RawIOBase):
        return stream
    try:  # a duplicate of the descriptor: closing this writer leaves the stream's own open
        dup = io.FileIO(os.dup(raw.fileno()), "wb")
    except (OSError, ValueError):
        return stream
    # a one-byte buffer: every write goes out at once, in order with the stream's own writes
    return io.TextIOWrapper(
        io.BufferedWriter(dup, buffer_size=1),
        encoding=stream.encoding,
        errors=stream.errors,
        write_through=True,
    )


#: errors of writing that come from the machine (a full disk or quota, a closed pipe, a read-only
#: or failing device, a file over the size limit), never from the tool
_OUTPUT_ERRNOS = frozenset({errno.ENOSPC, errno.EDQUOT, errno.EPIPE, errno.EIO, errno.EROFS, errno.EFBIG})


#: what a library warning means here, by the words it starts with
_WARNING_NOTES = {
    "Solution may be inaccurate": "the SDP solver's answer is approximate; an SOS/LMI certificate "
    "counts only once its residual is re-checked exactly, so this can cost a certificate, not a "
    "wrong verdict",
}


@contextlib.contextmanager
def _warnings_as_notes(err: TextIO) -> Iterator[None]:
    """Library warnings for the user (``UserWarning`` and ``RuntimeWarning``: cvxpy's "Solution
    may be inaccurate", ...) become one ``note:`` line each on stderr, with how often they came
    and what they mean here, instead of a raw warning with a source line; other categories
    (deprecations) are shown as Python shows them. The interpreter's filters still decide."""
    import warnings

    caught: list[warnings.WarningMessage] = []
    try:
        with warnings.catch_warnings(record=True) as caught:
            yield
    finally:
        seen: dict[str, int] = {}
        for w in caught:
            if not issubclass(w.category, (UserWarning, RuntimeWarning)):
                warnings.showwarning(w.message, w.category, w.filename, w.lineno)
                continue
            text = " ".join(str(w.message).split())
            seen[text] = seen.get(text, 0) + 1
        for text, n in seen.items():
            meaning = next((m for k, m in _WARNING_NOTES.items() if text.startswith(k)), None)
            times = f" ({n} times)" if n > 1 else ""
            err.write(f"rnmpc-verify: note: {text}{times}{': ' + meaning if meaning else ''}\n")


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split()) or type(exc).__name__


def _user_message(exc: RnmpcError) -> str:
    """``cannot write DIR: reason`` as it is; anything else as ``error: ...``."""
    text = _one_line(exc)
    return text if text.startswith("cannot write ") else f"error: {text}"


def run() -> None:
    """Console-script entry point."""
    sys.exit(main())


if __name__ == "__main__":
    run()
