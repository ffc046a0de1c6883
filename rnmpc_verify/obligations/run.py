"""Run every obligation for a design: the proof run behind ``rnmpc-verify prove`` and the
report's proof section.

A theorem's proof "holds" for a design only when every one of its steps (and of the results it
uses: Property 1, Lemma 1, Lemma 2, Remark 3) is ``held``; ``not_applicable`` steps are listed
but do not count as proved.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TextIO

from ..design import Design
from .core import FAILS, HELD, REGISTRY, Exact, ObligationResult

__all__ = ["ProofRun", "run_proofs", "render_proof_run", "prove_command", "THEOREMS"]

#: section order of the output: the results the theorems use, then the theorems
THEOREMS = ("Property 1", "Lemma 1", "Lemma 2", "Remark 3", "Theorem 1", "Theorem 2", "Theorem 3")


@dataclass(frozen=True)
class ProofRun:
    """Every obligation's result for one design, in registry order within :data:`THEOREMS`."""

    design_name: str
    results: tuple[ObligationResult, ...]

    @property
    def holds(self) -> bool:
        return all(r.status == HELD for r in self.results)

    @property
    def failing(self) -> tuple[str, ...]:
        return tuple(r.id for r in self.results if r.status == FAILS)

    def by_theorem(self) -> dict[str, tuple[ObligationResult, ...]]:
        return {t: tuple(r for r in self.results if r.theorem == t) for t in THEOREMS}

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
        return {
            "design": self.design_name,
            "holds": self.holds,
            "failing": list(self.failing),
            "steps": [
                {
                    "id": r.id,
                    "theorem": r.theorem,
                    "equation": r.equation,
                    "title": r.title,
                    "status": r.status,
                    "reason": r.reason,
                    "missing_premise": r.missing_premise,
                    "counterexample": {k: str(v) for k, v in r.counterexample},
                }
                for r in self.results
            ],
        }


def run_proofs(design: Design, only: tuple[str, ...] | None = None) -> ProofRun:
    """Check every registered obligation (or those of ``only``) for ``design``, exactly."""
    from . import lemmas, theorem1, theorem2, theorem3  # noqa: F401  (register the obligations)

    ex = Exact(design)
    out = []
    for theorem in THEOREMS:
        for ob in REGISTRY.values():
            if ob.theorem != theorem or (only is not None and ob.id not in only):
                continue
            o = ob.check(ex)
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
    return ProofRun(design.name, tuple(out))


def render_proof_run(run: ProofRun) -> str:
    """Plain text: per theorem, each step with its status, reason and missing premise."""
    lines = [f"proofs for design {run.design_name}"]
    for theorem, results in run.by_theorem().items():
        if not results:
            continue
        ok = all(r.status == HELD for r in results)
        lines.append(f"{theorem}: {'every step holds' if ok else 'not proved'}")
        for r in results:
            lines.append(f"  {r.status:<14} {r.id}  {r.equation}: {r.title}")
            if r.status != HELD:
                lines.append(f"      why: {r.reason}")
            if r.missing_premise:
                lines.append(f"      missing premise: {r.missing_premise}")
            if r.counterexample:
                lines.append("      counterexample: " + ", ".join(f"{k} = {v}" for k, v in r.counterexample))
    n_held = sum(r.status == HELD for r in run.results)
    lines.append(
        f"{n_held} of {len(run.results)} steps hold"
        + (f"; failing: {', '.join(run.failing)}" if run.failing else "")
    )
    return "\n".join(lines) + "\n"


def prove_command(file: str | None, out: TextIO) -> int:
    """``rnmpc-verify prove [FILE]``: print the proof run; 0 only if every step holds."""
    from ..design import load_design

    run = run_proofs(load_design(file))
    out.write(render_proof_run(run))
    return run.exit_code
