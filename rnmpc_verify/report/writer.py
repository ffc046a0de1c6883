"""Write a verification report directory, all or nothing.

``write_report(design, "DIR")`` writes, into a temporary directory beside DIR::

    report.html     one self-contained file (figures embedded as base64 PNG, no network assets)
    report.md       the same content as Markdown (figures referenced under figures/)
    report.json     {"report": metadata, "checklist": the checklist JSON, "comparison": metrics}
    evidence.json   the checklist JSON alone: ``rnmpc-verify recheck DIR/evidence.json``
    figures/comparison.png   RNMPC and DVA: section, closest approaches, clearance, pitch, inputs,
                             heave and solve time against their bounds (unless sim=False)
    figures/repaired.png     the same for the paper and the repaired formulation (with --repaired)

and only when every file is written moves it into place (a previous DIR is moved aside first
and removed after). Any failure removes the temporary directory and leaves a previous DIR as
it was. A DIR that exists and does not hold a report is refused, never replaced.

The reference report for the paper's parameters: ``rnmpc-verify report -o reports/tase2024``.
"""

from __future__ import annotations

import contextlib
import errno
import json
import os
import shutil
import tempfile
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from ..errors import RnmpcError
from . import build

if TYPE_CHECKING:
    from ..design import Design

__all__ = ["write_report", "ReportFiles", "REPORT_FILES", "check_output_dir", "output_dir"]

REPORT_FILES = ("report.html", "report.md", "report.json", "evidence.json")
FIGURE = "figures/comparison.png"


@dataclass(frozen=True)
class ReportFiles:
    directory: Path
    files: tuple[Path, ...]
    report: build.Report


_ERRNO_WORDS = {
    errno.EROFS: "read-only file system",
    errno.EACCES: "permission denied",
    errno.EPERM: "operation not permitted",
    errno.ENOSPC: "no space left on device",
    errno.ENOENT: "no such file or directory",
    errno.ENOTDIR: "not a directory",
    errno.EDQUOT: "disk quota exceeded",
}


def _cannot(shown: str | Path, why: str) -> RnmpcError:
    return RnmpcError(f"cannot write {shown}: {why}")


def check_output_dir(path: str | Path, marker: str) -> Path:
    """Validate an output directory before any work; return it absolute.

    Every command that writes calls this first, so an unwritable ``-o`` costs nothing: the parent
    must exist and accept a new entry (probed by creating and removing a hidden directory there,
    which is what the writer does), and DIR must be absent, empty, or a previous output of the
    same command (it holds ``marker``), since it is replaced as a whole. Raises
    :class:`RnmpcError` ``cannot write DIR: <reason>`` (exit 2 in the CLI).
    """
    try:
        return _checked_output_dir(path, marker)
    except (OSError, RuntimeError) as exc:  # too long a name, a loop of links (RuntimeError)
        why = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
        raise _cannot(str(path)[:200], why.lower() if isinstance(exc, OSError) else why) from None


def _checked_output_dir(path: str | Path, marker: str) -> Path:
    shown = path
    outdir = Path(os.path.abspath(path))
    if outdir.is_symlink():
        # replacing the output replaces the link with a directory, and leaves the old link behind
        raise _cannot(shown, "it is a symbolic link; give the directory it names, or a new one")
    cwd = Path.cwd().resolve()
    if outdir.resolve() == cwd or outdir.resolve() in cwd.parents:
        raise _cannot(
            shown,
            "it is the current directory or holds it; the output directory is "
            "replaced as a whole, so choose a subdirectory such as -o out",
        )
    parent = outdir.parent
    if not parent.exists():
        raise _cannot(shown, f"its parent {parent} does not exist")
    if not parent.is_dir():
        raise _cannot(shown, f"{parent} is a file, not a directory")
    if outdir.exists():
        if not outdir.is_dir():
            raise _cannot(shown, "a file is in the way (it exists and is not a directory)")
        try:
            entries = any(outdir.iterdir())
        except OSError as exc:
            raise _cannot(shown, _ERRNO_WORDS.get(exc.errno or 0, str(exc))) from None
        if entries and not (outdir / marker).is_file():
            raise _cannot(
                shown,
                f"the directory holds files but no {marker}, so it is not "
                "replaced (choose an empty or new directory, or a previous output)",
            )
    try:
        probe = tempfile.mkdtemp(dir=parent, prefix=f".{outdir.name}.probe-")
        os.rmdir(probe)
    except OSError as exc:
        raise _cannot(shown, _ERRNO_WORDS.get(exc.errno or 0, (exc.strerror or str(exc)).lower())) from None
    return outdir


@contextlib.contextmanager
def output_dir(path: str | Path, marker: str) -> Iterator[Path]:
    """Write into a temporary sibling of ``path`` and move it into place only on success.

    ``with output_dir("DIR", "metrics.json") as tmp: ...`` validates DIR
    (:func:`check_output_dir`), yields the temporary directory, and on a clean exit replaces DIR
    with it (a previous DIR is moved aside first and removed after). Any exception removes the
    temporary directory and leaves a previous DIR as it was: nothing is half-written.
    """
    outdir = check_output_dir(path, marker)
    try:
        tmp = Path(tempfile.mkdtemp(dir=outdir.parent, prefix=f".{outdir.name}.partial-"))
    except OSError as exc:
        raise _cannot(path, _ERRNO_WORDS.get(exc.errno or 0, str(exc))) from None
    try:
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o777 & ~umask)  # mkdtemp makes it 0700; the output is an ordinary directory
        yield tmp
        _swap_in(tmp, outdir)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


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


def write_report(
    design: Design,
    outdir: str | Path,
    *,
    sim: bool = True,
    budget_s: float | None = None,
    seeds: int = 1,
    on_stage: build.Stage = build.no_stage,
    progress: Callable[[str], None] | None = None,
    campaign: str | Path | None = None,
    repaired: str | Path | None = None,
    atlas: str | Path | None = None,
) -> ReportFiles:
    """Gather, build and render the report of ``design`` into ``outdir`` (see the module doc);
    ``campaign``: a campaign directory whose section (``campaign.report``) is appended;
    ``repaired``: a path-following design file, compared with ``design`` (:mod:`.repaired`);
    ``atlas``: an atlas directory of ``design`` (:mod:`.atlas`), re-checked, its files copied under
    ``atlas/`` and its section appended."""
    from ..obligations import run_proofs
    from . import proofs as proof_section
    from .html import render_html
    from .markdown import render_markdown

    shown = Path(outdir)
    figures: list[dict[str, str]] = []
    extra: tuple[str, ...] = ()
    with output_dir(shown, "report.json") as tmp:  # checks DIR before any work
        section = None
        if campaign is not None:  # first, so that a bad campaign DIR fails before the long work
            from ..campaign import report as camp

            on_stage("campaign", None)
            t0 = time.perf_counter()
            section = camp.campaign_section(campaign, tmp / "figures", design_raw=design.raw)
            on_stage("campaign", time.perf_counter() - t0)
            extra = tuple(f.path for f in section.figures)
        rep_design = _repaired_design(repaired) if repaired is not None else None  # before the long work
        atlas_doc = None
        if atlas is not None:  # re-checked before the long work: a report shows verified cells only
            from . import atlas as atl

            on_stage("atlas", None)
            t0 = time.perf_counter()
            atlas_doc = atl.load_atlas(atlas, design.raw, tmp / "atlas")
            (tmp / "figures").mkdir(exist_ok=True)
            atl.plot_atlas(atlas_doc, tmp / "figures" / atl.FIGURE)
            extra += (
                f"figures/{atl.FIGURE}",
                *(f"atlas/{f.name}" for f in sorted((tmp / "atlas").iterdir())),
            )
            on_stage("atlas", time.perf_counter() - t0)
        results = build.gather(
            design, sim=sim, budget_s=budget_s, seeds=seeds, on_stage=on_stage, progress=progress
        )
        on_stage("writing", None)
        if results.comparisons and results.world is not None:
            from .plots import plot_design_runs

            first, dist = results.comparisons[0], results.comparisons[0].disturbance
            (tmp / "figures").mkdir(exist_ok=True)
            caption = (
                f"{design.name}: RNMPC vs DVA on world {results.world.name}, disturbance "
                f"{dist.get('kind')} seed {dist.get('seed')}: the whole mission (equal axes) and a zoom "
                "(equal axes) on each run's closest approach; clearance against d_min; pitch against "
                "+-theta_bar; the inputs u and q against their bounds; the heave w(t) against +-w_bar; "
                "each controller call's solve time against dt"
            )
            plot_design_runs(
                design,
                list(first.runs),
                results.world,
                tmp / FIGURE,
                f"{design.name}: RNMPC vs DVA, disturbance {dist.get('kind')} seed {dist.get('seed')}",
            )
            figures.append({"path": FIGURE, "caption": caption})
        doc = build.report_json(results, figures=figures)
        on_stage("proofs", None)
        t0 = time.perf_counter()
        # the run `prove` prints: the section and report.json share it (and the checklist's decisions)
        proofs = run_proofs(design, checklist=results.live)
        on_stage("proofs", time.perf_counter() - t0)
        doc["proofs"] = proofs.to_dict()
        if section is not None:
            doc["campaign"] = section.to_json()
        rsec = None
        if rep_design is not None:
            from . import repaired as rep

            on_stage("repaired", None)
            t0 = time.perf_counter()
            rsec, trajectories, world = rep.repaired_runs(design, rep_design)
            (tmp / "figures").mkdir(exist_ok=True)
            rep.plot_section(design, rep_design, trajectories, world, tmp / rep.FIGURE)
            extra += (rep.FIGURE,)
            on_stage("repaired", time.perf_counter() - t0)
            doc["repaired"] = rsec.to_json()
        tol = None
        if atlas_doc is not None:
            own = atl.own_row_box(atlas_doc, tmp / "atlas")
            tol = None if own is None else atl.tolerances(atlas_doc, own, results.checklist)
            doc["atlas"] = {
                **{k: atlas_doc[k] for k in ("x_key", "x_lo", "x_hi", "y_key", "y_lo", "y_hi", "rows")},
                "tolerances": tol,
            }
        _dump(tmp / "evidence.json", results.checklist, indent=None)
        _dump(tmp / "report.json", doc, indent=1)
        report = build.build_document(doc)
        pngs = {
            p: (tmp / p).read_bytes()
            for p in [f["path"] for f in figures] + list(extra)
            if p.endswith(".png")
        }
        md, page = render_markdown(report), render_html(report, pngs)
        md += proof_section.render_markdown(proofs)
        page = page.replace("</body>", proof_section.render_html(proofs) + "</body>", 1)
        if section is not None:
            md += camp.render_markdown(section)
            page = page.replace("</body>", camp.render_html(section, pngs) + "</body>", 1)
        if rsec is not None:
            md += rep.render_markdown(rsec, rep.FIGURE)
            page = page.replace("</body>", rep.render_html(rsec, pngs[rep.FIGURE]) + "</body>", 1)
        if atlas_doc is not None:
            fig = f"figures/{atl.FIGURE}"
            md += atl.render_markdown(atlas_doc, "atlas/atlas.json", fig, tol)
            page = page.replace(
                "</body>", atl.render_html(atlas_doc, "atlas/atlas.json", pngs[fig], tol) + "</body>", 1
            )
        (tmp / "report.md").write_text(md, encoding="utf-8")
        (tmp / "report.html").write_text(page, encoding="utf-8")
    files = tuple(shown / f for f in REPORT_FILES) + tuple(shown / f["path"] for f in figures)
    files += tuple(shown / p for p in extra)
    on_stage("writing", 0.0)
    return ReportFiles(shown, files, report)


def _repaired_design(path: str | Path) -> Design:
    """The ``--repaired`` design, loaded and checked to be path-following (DesignError: exit 2)."""
    from ..design import load_design
    from ..errors import DesignError

    d = load_design(str(path))
    if not d.formulation.path_following:
        raise DesignError(
            f'--repaired {path}: [formulation] kind must be "path_following"; got {d.formulation.kind!r}'
        )
    return d
