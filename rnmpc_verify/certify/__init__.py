"""Certificates for for-all conditions: sampling (refute only), falsification, interval
branch-and-bound and SOS engines, and the chain :func:`decide` that the checklist calls.

Until the sound engines land, :func:`decide` samples: it can refute (with a point re-checked
in exact arithmetic) or leave the condition inconclusive, never certify.
"""

from __future__ import annotations

from .problem import CERTIFIED, REFUTED, UNDECIDED, Decision, ForallProblem
from .sampling import sample_decide

__all__ = ["ForallProblem", "Decision", "decide", "CERTIFIED", "REFUTED", "UNDECIDED"]


def decide(problem: ForallProblem, budget_s: float = 5.0) -> Decision:
    """Decide ``problem`` within about ``budget_s`` seconds."""
    return sample_decide(problem, budget_s=budget_s)
