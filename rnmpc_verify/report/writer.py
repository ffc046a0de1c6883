"""Write a verification report directory, all or nothing.

``write_report(design, "DIR")`` writes, into a temporary directory beside DIR::

    report.html     one self-contained file (figures embedded as base64 PNG, no network assets)
    report.md       the same content as Markdown (figures referenced under figures/)
    report.json     {"report": metadata, "checklist": the checklist JSON, "comparison": metrics}
    evidence.json   the checklist JSON alone: ``rnmpc-verify recheck DIR/evidence.json``
    figures/comparison.png   trajectories, clearance and pitch of RNMPC and DVA (unless sim=False)

and only when every file is written moves it into place (a previous DIR is moved aside first
and removed after). Any failure removes the temporary directory and leaves a previous DIR as
it was. A DIR that exists and does not hold a report is refused, never replaced.

The reference report for the paper's parameters: ``rnmpc-verify report -o reports/tase2024``.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Callable

from . import build

if TYPE_CHECKING:
    from ..design import Design

__all__ = ["write_report", "ReportFiles", "REPORT_FILES"]

REPORT_FILES = ("report.html", "report.md", "report.json", "evidence.json")
FIGURE = "figures/comparison.png"


@dataclass(frozen=True)
class ReportFiles:
    directory: Path
    files: tuple[Path, ...]
    report: build.Report


def _check_target(outdir: Path) -> None:
    from ..errors import RnmpcError

    cwd = Path.cwd().resolve()
    if outdir == cwd or outdir in cwd.parents:
        raise RnmpcError(f"-o {outdir}: is the current directory or holds it; the report directory "
                         "is replaced as a whole, so choose a subdirectory such as -o report")
    if outdir.exists() and not outdir.is_dir():
        raise RnmpcError(f"-o {outdir}: exists and is not a directory; choose another path")
    if outdir.is_dir() and any(outdir.iterdir()) and not (outdir / "report.json").is_file():
        raise RnmpcError(f"-o {outdir}: the directory holds files but no report.json; it is not "
                         "replaced (choose an empty or new directory, or a previous report's)")


def _dump(path: Path, doc: object, indent: int | None) -> None:
    path.write_text(json.dumps(doc, indent=indent, allow_nan=False) + "\n", encoding="utf-8")


def _swap_in(tmp: Path, outdir: Path) -> None:
    """Move ``tmp`` to ``outdir``; a previous ``outdir`` is restored if the move fails."""
    old = None
    if outdir.exists():
        old = Path(tempfile.mkdtemp(dir=outdir.parent, prefix=f".{outdir.name}.old-"))
        os.rmdir(old)
        os.replace(outdir, old)
    try:
        os.replace(tmp, outdir)
    except BaseException:
        if old is not None:
            os.replace(old, outdir)
        raise
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


def write_report(design: Design, outdir: str | Path, *, sim: bool = True,
                 budget_s: float | None = None, seeds: int = 1,
                 on_stage: build.Stage = build._noop,
                 progress: Callable[[str], None] | None = None,
                 campaign: str | Path | None = None) -> ReportFiles:
    """Gather, build and render the report of ``design`` into ``outdir`` (see the module doc);
    ``campaign``: a campaign directory whose section (``campaign.report``) is appended."""
    from .html import render_html
    from .markdown import render_markdown

    shown = Path(outdir)
    outdir = shown.resolve()
    _check_target(outdir)
    outdir.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(dir=outdir.parent, prefix=f".{outdir.name}.partial-"))
    try:
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o777 & ~umask)   # mkdtemp makes it 0700; the report is an ordinary directory
        section = None
        if campaign is not None:        # first, so that a bad campaign DIR fails before the long work
            from ..campaign import report as camp

            section = camp.campaign_section(campaign, tmp / "figures")
        results = build.gather(design, sim=sim, budget_s=budget_s, seeds=seeds, on_stage=on_stage,
                               progress=progress)
        on_stage("writing", None)
        figures = []
        if results.comparisons:
            from .plots import plot_runs

            first, dist = results.comparisons[0], results.comparisons[0].disturbance
            (tmp / "figures").mkdir(exist_ok=True)
            caption = (f"{design.name}: RNMPC vs DVA on world {results.world.name}, disturbance "
                       f"{dist.get('kind')} seed {dist.get('seed')}: section, clearance against "
                       "d_min, pitch against its bound")
            plot_runs(list(first.runs), results.world, tmp / FIGURE,
                      d_min=design.mpc.safe_distance, pitch_bound=design.limits.pitch_max,
                      arrival_radius=design.mission.arrival_radius,
                      title=f"{design.name}: RNMPC vs DVA, disturbance {dist.get('kind')} seed "
                            f"{dist.get('seed')}")
            figures.append({"path": FIGURE, "caption": caption})
        doc = build.report_json(results, figures=figures)
        if section is not None:
            doc["campaign"] = section.to_json()
        _dump(tmp / "evidence.json", results.checklist, indent=None)
        _dump(tmp / "report.json", doc, indent=1)
        report = build.build_document(doc)
        extra = tuple(f.path for f in section.figures) if section is not None else ()
        pngs = {p: (tmp / p).read_bytes() for p in [f["path"] for f in figures] + list(extra)}
        md, page = render_markdown(report), render_html(report, pngs)
        if section is not None:
            md += camp.render_markdown(section)
            page = page.replace("</body>", camp.render_html(section, pngs) + "</body>", 1)
        (tmp / "report.md").write_text(md, encoding="utf-8")
        (tmp / "report.html").write_text(page, encoding="utf-8")
        _swap_in(tmp, outdir)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    files = tuple(shown / f for f in REPORT_FILES) + tuple(shown / f["path"] for f in figures) + \
        tuple(shown / p for p in extra)
    on_stage("writing", 0.0)
    return ReportFiles(shown, files, report)

