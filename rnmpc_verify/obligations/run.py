"""Run every obligation for a design: the proof run behind ``rnmpc-verify prove`` and the
report's proof section.

A theorem's proof "holds" for a design only when every one of its steps (and of the results it
uses: Property 1, Lemma 1, Lemma 2, Remark 3) is ``held``; ``not_applicable`` steps are listed
but do not count as proved.

What decides is what the design claims. A design of the paper's formulation claims Theorems 1-3.
A path-following design claims the path-following chain (:mod:`.pathfollow`: terminal
ingredients, recursive feasibility, ISS, leg switch, progress, terrain), and only that: its
controller solves the path-following OCP, not the paper's (9), so the paper's Theorems 1-3 are
not what its guarantee rests on. Their steps are still checked for its numbers and listed apart,
as not claimed (they say what the paper's controller would get with these parameters, and why
the design leaves it), but they do not decide the run: a design is proved by the proof of the
controller it runs, and a failing step of another controller's proof is no defect of it.
"""

from __future__ import annotations

import re
import sys
from collections.abc import Callable
from dataclasses import dataclass
from typing import TextIO

from ..design import Design
from .core import FAILS, HELD, REGISTRY, Exact, Obligation, ObligationResult, Outcome
from .pathfollow import CHAIN_THEOREM, chain_ids, chain_results, claims

__all__ = ["ProofRun", "run_proofs", "render_proof_run", "prove_command", "THEOREMS"]

#: section order of the output: the results the theorems use, then the theorems
THEOREMS = ("Property 1", "Lemma 1", "Lemma 2", "Remark 3", "Theorem 1", "Theorem 2", "Theorem 3")
PAPER = "paper"


@dataclass(frozen=True)
class ProofRun:
    """Every obligation's result for one design: ``results``, the steps its formulation claims
    (they decide :attr:`holds` and the exit code: the paper's, in registry order within
    :data:`THEOREMS`, or the path-following chain), and ``not_claimed``, the paper's steps checked
    for a path-following design (listed apart, never counted)."""

    design_name: str
    results: tuple[ObligationResult, ...]
    formulation: str = PAPER
    not_claimed: tuple[ObligationResult, ...] = ()

    @property
    def holds(self) -> bool:
        return all(r.status == HELD for r in self.results)

    @property
    def failing(self) -> tuple[str, ...]:
        return tuple(r.id for r in self.results if r.status == FAILS)

    def by_theorem(self) -> dict[str, tuple[ObligationResult, ...]]:
        """The claimed steps by section (the paper's theorems, or the path-following chain)."""
        return {t: tuple(r for r in self.results if r.theorem == t) for t in (*THEOREMS, CHAIN_THEOREM)}

    def not_claimed_by_theorem(self) -> dict[str, tuple[ObligationResult, ...]]:
        return {t: tuple(r for r in self.not_claimed if r.theorem == t) for t in THEOREMS}

    def result(self, oid: str) -> ObligationResult:
        for r in self.results:
            if r.id == oid:
                return r
        raise KeyError(oid)

    @property
    def exit_code(self) -> int:
        return 0 if self.holds else 1

    def to_dict(self) -> dict[str, object]:
        """Plain JSON types (exact values as strings), for a report's proof section."""
        doc: dict[str, object] = {
            "design": self.design_name,
            "holds": self.holds,
            "failing": list(self.failing),
            "steps": [_step(r) for r in self.results],
        }
        if self.formulation != PAPER:
            doc["formulation"] = self.formulation
            doc["not_claimed"] = [_step(r) for r in self.not_claimed]
        return doc


def _step(r: ObligationResult) -> dict[str, object]:
    step: dict[str, object] = {
        "id": r.id,
        "theorem": r.theorem,
        "equation": r.equation,
        "title": r.title,
        "status": r.status,
        "reason": r.reason,
        "missing_premise": r.missing_premise,
        "counterexample": {k: str(v) for k, v in r.counterexample},
    }
    if r.theorem == CHAIN_THEOREM:
        step["evidence"] = dict(r.evidence)
        step["rests_on"] = dict(r.rests_on)
    return step


def run_proofs(
    design: Design,
    only: tuple[str, ...] | None = None,
    checklist: object = None,
    progress: Callable[[str], None] | None = None,
) -> ProofRun:
    """Check every registered obligation (or those of ``only``) for ``design``, exactly; for a
    path-following design, its chain too (from ``checklist`` where it decided the chain: the
    report's, so the chain is not decided twice), the paper's steps then not claimed."""
    paper = _paper_steps(design, only)
    if not claims(design):
        return ProofRun(design.name, paper)
    if only is not None and not set(only) & set(chain_ids()):
        return ProofRun(design.name, (), design.formulation.kind, paper)  # no step of the chain asked for
    chain = chain_results(design, checklist, progress)
    if only is not None:
        chain = tuple(r for r in chain if r.id in only)
    return ProofRun(design.name, chain, design.formulation.kind, paper)


def _paper_steps(design: Design, only: tuple[str, ...] | None) -> tuple[ObligationResult, ...]:
    from . import lemmas, theorem1, theorem2, theorem3  # noqa: F401  (register the obligations)

    ex = Exact(design)
    out = []
    for theorem in THEOREMS:
        for ob in REGISTRY.values():
            if ob.theorem != theorem or (only is not None and ob.id not in only):
                continue
            o = _checked(ob, ex)
            out.append(
                ObligationResult(
                    ob.id,
                    ob.theorem,
                    ob.equation,
                    ob.title,
                    o.status,
                    o.reason,
                    o.missing_premise,
                    o.counterexample,
                )
            )
    return tuple(out)


#: a digit run longer than this in a step's text is shortened to its ends and its length
LONG_DIGITS = 60
_DIGIT_RUN = re.compile(r"\d{" + str(LONG_DIGITS + 1) + ",}", re.ASCII)


def _shorten(text: str) -> str:
    return _DIGIT_RUN.sub(lambda m: f"{m.group()[:12]}...{m.group()[-12:]} ({len(m.group())} digits)", text)


def _checked(ob: Obligation, ex: Exact) -> Outcome:
    """``ob.check(ex)``; where its text or a counterexample value holds an exact number past the
    interpreter's 4300-digit limit of str() (L_f^(N-1) at dt = 1e30 and N = 200 has 12 000), the
    step is run again with the limit lifted, and every long digit run of its text and of its
    counterexample (then as text) is shortened: the verdict is the same and the message readable."""
    try:
        o = ob.check(ex)
        for _, v in o.counterexample:  # printed later, by the text and the JSON
            str(v)
        return o
    except ValueError as exc:
        if "integer string conversion" not in str(exc):
            raise
    old = sys.get_int_max_str_digits()
    sys.set_int_max_str_digits(0)
    try:
        o = ob.check(ex)
        cx = tuple((k, _shorten(str(v))) for k, v in o.counterexample)
        missing = None if o.missing_premise is None else _shorten(o.missing_premise)
        return Outcome(o.status, _shorten(o.reason), missing, cx)
    finally:
        sys.set_int_max_str_digits(old)


def _section(lines: list[str], results: tuple[ObligationResult, ...], head: str, width: int) -> None:
    ok = all(r.status == HELD for r in results)
    lines.append(f"{head}: {'every step holds' if ok else 'not proved'}")
    for r in results:
        lines.append(f"  {r.status:<{width}} {r.id}  {r.equation}: {r.title}")
        if r.rests_on:
            lines.append("      rests on: " + ", ".join(f"{d} ({st})" for d, st in r.rests_on))
        if r.theorem == CHAIN_THEOREM:  # a chain step says what proved it, held or not
            lines.append(f"      {'proof' if r.status == HELD else 'why'}: {r.reason}")
            lines.extend(f"      {label}: {text}" for label, text in r.evidence)
        elif r.status != HELD:
            lines.append(f"      why: {r.reason}")
        if r.missing_premise:
            lines.append(f"      missing premise: {r.missing_premise}")
        if r.counterexample:
            lines.append("      counterexample: " + ", ".join(f"{k} = {v}" for k, v in r.counterexample))


def render_proof_run(run: ProofRun) -> str:
    """Plain text: per theorem, each step with its status, reason and missing premise (a chain
    step with its evidence and the steps it rests on); the steps not claimed apart, after."""
    lines = [f"proofs for design {run.design_name}"]
    width = max((14, *(len(r.status) for r in (*run.results, *run.not_claimed))))
    if run.formulation != PAPER:
        lines[0] += f" (formulation {run.formulation}: its guarantee is the {CHAIN_THEOREM.lower()} chain)"
    for theorem, results in run.by_theorem().items():
        if results:
            head = f"{theorem} chain" if theorem == CHAIN_THEOREM else theorem
            _section(lines, results, head, width)
    if run.not_claimed:
        n_nc = sum(r.status == HELD for r in run.not_claimed)
        lines.append(
            f"Not claimed by this design: the paper's Theorems 1-3 (for its OCP (9), which this "
            f"{run.formulation} design does not run): listed, not counted; "
            f"{n_nc} of {len(run.not_claimed)} of their steps hold for these numbers"
        )
        for theorem, results in run.not_claimed_by_theorem().items():
            if results:
                _section(lines, results, f"(not claimed) {theorem}", width)
    n_held = sum(r.status == HELD for r in run.results)
    what = "steps of the chain" if run.formulation != PAPER else "steps"
    undecided = [r.id for r in run.results if r.status not in (HELD, FAILS)]
    lines.append(
        f"{n_held} of {len(run.results)} {what} hold"
        + (f"; failing: {', '.join(run.failing)}" if run.failing else "")
        + (f"; not established: {', '.join(undecided)}" if undecided and run.formulation != PAPER else "")
    )
    return "\n".join(lines) + "\n"


def prove_command(file: str | None, out: TextIO, progress: Callable[[str], None] | None = None) -> int:
    """``rnmpc-verify prove [FILE]``: print the proof run; 0 only if every claimed step holds
    (``progress``: the chain's checklist stages, for a display)."""
    from ..design import load_design

    run = run_proofs(load_design(file), progress=progress)
    out.write(render_proof_run(run))
    return run.exit_code
