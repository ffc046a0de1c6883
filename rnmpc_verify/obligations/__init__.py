"""The paper's proofs as obligations that can fail: every step of Theorems 1-3 and of the
results they use, checked exactly for a design (``rnmpc-verify prove``)."""

from . import lemmas, theorem1, theorem2, theorem3  # noqa: F401  (register the obligations)
from .core import (
    FAILS,
    HELD,
    NOT_APPLICABLE,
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
