"""The proofs as obligations that can fail, checked exactly for a design (``rnmpc-verify
prove``): every step of the paper's Theorems 1-3 and of the results they use, and for a
path-following design the chain of its conditions (:mod:`.pathfollow`), which is what it claims."""

from . import lemmas, theorem1, theorem2, theorem3  # noqa: F401  (register the obligations)
from .core import (
    FAILS,
    HELD,
    NOT_APPLICABLE,
    NOT_ESTABLISHED,
    REGISTRY,
    STATUSES,
    Exact,
    Obligation,
    ObligationResult,
    Outcome,
)
from .run import THEOREMS, ProofRun, prove_command, render_proof_run, run_proofs

__all__ = [
    "HELD",
    "FAILS",
    "NOT_APPLICABLE",
    "NOT_ESTABLISHED",
    "STATUSES",
    "REGISTRY",
    "Exact",
    "Obligation",
    "ObligationResult",
    "Outcome",
    "THEOREMS",
    "ProofRun",
    "run_proofs",
    "render_proof_run",
    "prove_command",
]
