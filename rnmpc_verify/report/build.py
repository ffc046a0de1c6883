"""Verification report: results -> a JSON document -> a document model the renderers lay out.

Three steps, each a plain function (computation never renders, renderers never compute):

* :func:`gather` runs the checklist (``certify.checklist.run_checklist``), re-checks the check
  document it yields with the kernel's bound re-check (:func:`bound_recheck`), and, unless told
  not to, the closed-loop comparison (``sim.compare``, RNMPC vs DVA) for
  one or more disturbance seeds; it returns :class:`Results` (the live objects, trajectories
  included, for the plots; the derivations as presentation MathML).
* :func:`report_json` turns :class:`Results` into the report document
  (:class:`~rnmpc_verify.documents.report.ReportDocument`, ``schema_version`` included): the
  checklist JSON unchanged under ``"checklist"`` (what ``rnmpc-verify recheck`` re-verifies), the
  comparison under ``"comparison"``, the MathML under ``"formulas"``, metadata under ``"report"``.
* :func:`build_document` (:mod:`.sections`) turns that document (freshly made, or read back from
  ``report.json``) into :class:`Report`, a tree of frozen dataclasses (:mod:`.entries`) whose
  leaves are display strings.

Report symbols (those of ``checklist``): a *margin* > 0 means the condition holds with that much
room; *lhs* / *rhs* are the two sides of the inequality the condition compared, lhs <= rhs
required; *epsilon*, *epsilon_f* are the terminal levels of Eq. (23).

The files are written by :mod:`rnmpc_verify.report.writer`; the reference report for the paper's
parameters is regenerated with ``rnmpc-verify report -o reports/tase2024``.
"""

from __future__ import annotations

import datetime as _dt
import math
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from ..documents.report import REPORT_SCHEMA_VERSION, ReportDocument
from .entries import (
    ClaimEntry,
    ComparisonSection,
    ConditionEntry,
    Counterexample,
    Figure,
    Fix,
    Formula,
    ProblemLine,
    ReadingEntry,
    Report,
    SeedRow,
    Summary,
    SummaryRow,
    TerminalEntry,
)
from .sections import anchor, build_document

if TYPE_CHECKING:
    from ..design import Design
    from ..sim.closed_loop import Comparison
    from ..sim.world import World

__all__ = [
    "Results",
    "bound_recheck",
    "gather",
    "report_json",
    "build_document",
    "check_budget",
    "check_seeds",
    "seed_designs",
    "no_stage",
    "anchor",
    "Stage",
    "REPORT_SCHEMA_VERSION",
    "Report",
    "Summary",
    "SummaryRow",
    "ConditionEntry",
    "ReadingEntry",
    "Counterexample",
    "ProblemLine",
    "Fix",
    "Formula",
    "TerminalEntry",
    "ComparisonSection",
    "ClaimEntry",
    "SeedRow",
    "Figure",
]

Stage = Callable[[str, "float | None"], None]  # (stage, None) on start, (stage, seconds) on end


def no_stage(stage: str, seconds: float | None) -> None:
    """The default ``on_stage``: report nothing."""
    return None


def check_budget(budget_s: float | None) -> float | None:
    """The time budget per for-all condition: None (the default) or a number > 0 seconds."""
    from ..errors import RnmpcError

    if budget_s is not None and not (budget_s > 0):
        raise RnmpcError(f"--budget must be > 0 seconds; got {budget_s}")
    return budget_s


#: disturbance seeds of one comparison: every run is kept for the tables and figures (and
#: --seeds 10**11 ran for ever); a larger sample is a campaign
MAX_SEEDS = 1000


def check_seeds(seeds: int) -> int:
    """The number of disturbance seeds of a comparison: an integer in 1..:data:`MAX_SEEDS`."""
    from ..errors import RnmpcError

    if isinstance(seeds, bool) or not isinstance(seeds, int) or not (1 <= seeds <= MAX_SEEDS):
        raise RnmpcError(f"--seeds must lie in 1..{MAX_SEEDS} (a larger sample is a campaign); got {seeds}")
    return seeds


def seed_designs(design: Design, seeds: int) -> Iterator[tuple[int, Design]]:
    """``(seed, design)`` for the seeds ``[disturbance].seed + 0..seeds-1`` (each a validated
    variant of ``design``; the first is ``design`` itself)."""
    base = design.disturbance.seed
    for s in range(base, base + check_seeds(seeds)):
        yield s, (design if s == base else design.replace("disturbance.seed", s))


# --------------------------------------------------------------------------- gathering


@dataclass(frozen=True, eq=False)
class Results:
    """What the report reports: the checklist document and the comparisons (one per seed)."""

    design: Design
    checklist: dict[str, Any]
    comparisons: tuple[Comparison, ...]
    seeds: tuple[int, ...]
    world: World | None  # the world the comparison ran on
    timings_s: dict[str, float]
    options: dict[str, Any]
    recheck: dict[str, Any] = field(default_factory=dict)  # bound_recheck of the checklist document
    formulas: dict[str, dict[str, dict[str, str]]] = field(default_factory=dict)
    # the checklist run itself (certify.checklist's result), so that `prove`'s path-following chain
    # reads the decisions the report shows instead of deciding them again
    live: Any = field(default=None, repr=False)


def derivation_mathml(checklist: Any) -> dict[str, dict[str, dict[str, str]]]:
    """Presentation MathML of every derivation a checklist's readings carry as sympy
    expressions: condition id -> reading -> name -> MathML (empty where none is available)."""
    import sympy as sp

    from .formulas import mathml

    out: dict[str, dict[str, dict[str, str]]] = {}
    for cond in getattr(checklist, "conditions", ()):
        for reading, res in (getattr(cond, "readings", None) or {}).items():
            exprs = getattr(res, "derivation", None) or {}
            shown = {str(k): mathml(v) for k, v in exprs.items() if isinstance(v, (sp.Basic, sp.MatrixBase))}
            if shown:
                out.setdefault(str(cond.id), {})[str(reading)] = shown
    return out


def gather(
    design: Design,
    *,
    sim: bool = True,
    budget_s: float | None = None,
    seeds: int = 1,
    on_stage: Stage = no_stage,
    progress: Callable[[str], None] | None = None,
) -> Results:
    """Run the checklist and (``sim``) the comparison for seeds ``[disturbance].seed + 0..seeds-1``.

    ``on_stage(stage, None)`` / ``on_stage(stage, seconds)`` mark each stage's start and end;
    ``progress(message)`` is the checklist's finer progress (each for-all problem, each fix).
    """
    from ..certify.checklist import run_checklist

    check_budget(budget_s)
    check_seeds(seeds)
    timings: dict[str, float] = {}
    t_all = time.perf_counter()

    def stage(name: str, fn: Callable[[], Any]) -> Any:
        on_stage(name, None)
        t0 = time.perf_counter()
        value = fn()
        timings[name] = time.perf_counter() - t0
        on_stage(name, timings[name])
        return value

    live = stage("checklist", lambda: run_checklist(design, budget_s=budget_s, progress=progress))
    checklist = live.to_json()
    # the very document evidence.json holds, re-checked as `rnmpc-verify recheck` does
    recheck = stage("recheck", lambda: bound_recheck(checklist))
    comparisons: list[Comparison] = []
    seed_list: tuple[int, ...] = ()
    world = None
    if sim:
        from ..sim.closed_loop import compare
        from ..sim.disturbance import make_disturbance
        from ..sim.world import make_world

        world = make_world(design)
        variants = list(seed_designs(design, seeds))
        seed_list = tuple(s for s, _ in variants)
        comparisons = stage(
            "comparison",
            lambda: [compare(d, world=world, disturbance=make_disturbance(d)) for _, d in variants],
        )
    timings["total"] = time.perf_counter() - t_all
    return Results(
        design,
        checklist,
        tuple(comparisons),
        seed_list,
        world,
        timings,
        {"sim": sim, "budget_s": budget_s, "seeds": seeds if sim else 0},
        recheck,
        derivation_mathml(live),
        live,
    )


def bound_recheck(check_doc: Any) -> dict[str, Any]:
    """The kernel's bound re-check of a check document (``rnmpc-verify recheck``'s API): every
    claim rebuilt from the document's own design and its certificate or counterexample verified
    against the rebuilt claim. Counts are claims (condition, reading): ``verified``, ``failed``
    (rejected), ``skipped`` (unverified: inconclusive, nothing proved either way); ``failures``
    names each rejection. A document the kernel refuses outright (malformed, over a limit) is
    itself a rejection, never a crash."""
    from ..errors import CertificateError
    from ..kernel import REJECTED, UNVERIFIED, VERIFIED, recheck_check_document

    try:
        rep = recheck_check_document(check_doc)
    except CertificateError as exc:
        return {"verified": 0, "failed": 1, "skipped": 0, "failures": [f"document refused: {exc}"]}
    lines = rep.lines
    return {
        "verified": sum(x.status == VERIFIED for x in lines),
        "failed": sum(x.status == REJECTED for x in lines),
        "skipped": sum(x.status == UNVERIFIED for x in lines),
        "failures": [
            f"{x.condition}[{x.reading}]: rebuilt {x.rebuilt}; {x.message}"
            for x in lines
            if x.status == REJECTED
        ],
    }


def _finite(obj: Any) -> Any:
    """JSON-ready without NaN/inf (strict JSON): non-finite floats become strings, as checklist does."""
    if isinstance(obj, dict):
        return {str(k): _finite(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_finite(v) for v in obj]
    if isinstance(obj, float) and not math.isfinite(obj):
        return str(obj)
    if hasattr(obj, "item") and not isinstance(obj, (str, bytes)):  # numpy scalar
        return _finite(obj.item())
    return obj


def report_json(
    results: Results, *, figures: Sequence[Mapping[str, str]] = (), generated: str | None = None
) -> dict[str, Any]:
    """The report document as strict JSON (no NaN/inf), validated by :class:`ReportDocument`."""
    from .. import __version__

    d = results.design
    comparison = None
    if results.comparisons:
        comparison = {
            "world": results.world.name if results.world is not None else None,
            "seeds": list(results.seeds),
            "runs": [c.to_dict() for c in results.comparisons],
        }
    meta = {
        "tool": "rnmpc-verify",
        "version": __version__,
        "generated": generated or _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
        "design": d.name,
        "source": d.to_dict().get("source"),
        "options": dict(results.options),
        "timings_s": dict(results.timings_s),
        "recheck": dict(results.recheck),
        "figures": [dict(f) for f in figures],
    }
    doc = _finite(
        {
            "schema_version": REPORT_SCHEMA_VERSION,
            "report": meta,
            "checklist": results.checklist,
            "comparison": comparison,
            "formulas": results.formulas,
        }
    )
    ReportDocument.model_validate(doc)  # the contract, checked where the document is made
    return doc
