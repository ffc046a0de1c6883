"""Certificates for for-all conditions, and the chain :func:`decide` that the checklist calls.

Engines, each usable on its own (all take a :class:`ForallProblem`, return a :class:`Decision`):

* :func:`falsify.falsify` — corner/random sampling and CasADi multi-start maximisation;
  refutes only with a point re-checked exactly.
* :func:`interval.interval_decide` — branch and bound with outward-rounded arb arithmetic;
  certifies, refutes (a violating cell) or reports the undecided share of the set.
* :func:`sos.sos_decide` — SOS / S-procedure certificates (cvxpy + Clarabel) rounded to rationals
  and re-checked exactly, for the polynomial (or cos/sin-polynomial) forms.

:func:`decide` runs them in that order (cheap falsification first) within the time budget.
Every certificate or counterexample is a self-contained JSON document that
:func:`evidence.recheck_document` re-verifies without the producing solver.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

from ..errors import CertificateError
from .problem import CERTIFIED, REFUTED, UNDECIDED, Decision, ForallProblem

__all__ = ["ForallProblem", "Decision", "decide", "CERTIFIED", "REFUTED", "UNDECIDED", "run_checklist"]


def __getattr__(name: str) -> Any:
    # the checklist imports the theory modules; load it only when asked for
    if name == "run_checklist":
        from .checklist import run_checklist

        return run_checklist
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


Progress = Callable[[str, float], None]


def decide(problem: ForallProblem, budget_s: float = 5.0, progress: Progress | None = None) -> Decision:
    """Decide ``problem`` with a work budget of ``budget_s`` seconds at nominal speed.

    The budget buys counts of work (:mod:`rnmpc_verify.certify.work`), so the decision is the same
    on a loaded or a slow machine; the wall clock only caps it at ``max(WALL_CAP * budget_s, WALL_FLOOR_S)``.
    Order: falsification (a tenth of the budget, at most 2 s), then interval branch and bound,
    then SOS when the problem is polynomial after the cos/sin substitution and budget is left.
    ``progress(stage, fraction_of_budget_used)`` is called between stages (for a display).
    """
    from .falsify import falsify
    from .interval import interval_decide
    from .sos import sos_applicable, sos_decide

    if not (budget_s > 0):
        raise ValueError(f"budget_s must be > 0, got {budget_s!r}")
    t0 = time.perf_counter()
    # the shares are work, not wall time (certify/work.py): the answer does not depend on load
    f_share = min(0.1 * budget_s, 2.0)
    spent = f_share

    def tick(stage: str) -> None:
        if progress is not None:
            progress(stage, min(1.0, spent / budget_s))

    notes: list[str] = []
    tick("falsification")
    fz = falsify(problem, budget_s=f_share)
    if fz.status == REFUTED:
        return _finish(fz, t0, notes)
    notes.extend(fz.notes[1:])
    use_sos = sos_applicable(problem)
    tick("interval branch and bound")
    try:
        iv_share = max(0.05, (budget_s - f_share) * (0.6 if use_sos else 1.0))
        spent += iv_share
        iv = interval_decide(problem, budget_s=iv_share)
    except CertificateError as exc:  # a function with no interval extension (e.g. sign)
        iv = Decision(
            status=UNDECIDED,
            method="interval_bnb",
            evidence={"kind": "sampled", "method": "interval_bnb", "reason": str(exc)},
            notes=(f"interval: {exc}",),
        )
    max_found = fz.max_found if iv.max_found is None else iv.max_found
    if iv.status in (CERTIFIED, REFUTED):
        return _finish(iv, t0, notes, max_found=max_found)
    notes.extend(iv.notes)
    sos: Decision | None = None
    if use_sos and budget_s - spent > 0.05:
        tick("SOS")
        sos = sos_decide(problem, budget_s=budget_s - spent)
        spent = budget_s
        if sos.status == CERTIFIED:
            return _finish(sos, t0, notes, max_found=max_found)
        notes.extend(sos.notes)
    tick("done")
    evidence: dict[str, Any] = {
        "kind": "sampled",
        "method": "chain",
        "falsification": fz.evidence,
        "interval": {
            k: iv.evidence.get(k)
            for k in ("boxes_processed", "undecided_count", "undecided_fraction", "reduction")
        },
        "undecided_boxes": iv.evidence.get("undecided", [])[:50],
        "sos": None if sos is None else sos.evidence.get("reason", sos.status),
        "max_found": max_found,
        "undecided_fraction": iv.undecided_fraction,
    }
    return Decision(
        status=UNDECIDED,
        method="chain",
        evidence=evidence,
        sup_bound=iv.sup_bound,
        max_found=max_found,
        undecided_fraction=iv.undecided_fraction,
        elapsed_s=time.perf_counter() - t0,
        notes=tuple(notes) + (f"{100 * iv.undecided_fraction:.3g}% of the set undecided",),
    )


def _finish(d: Decision, t0: float, notes: list[str], max_found: float | None = None) -> Decision:
    from dataclasses import replace

    return replace(
        d,
        elapsed_s=time.perf_counter() - t0,
        max_found=d.max_found if d.max_found is not None else max_found,
        notes=tuple(notes) + d.notes,
    )
