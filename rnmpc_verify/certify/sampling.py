"""Random and corner sampling of a ForallProblem (refutes only, never certifies).

Kept as the sampling-only entry point of the first build; it is now
:func:`falsify.falsify` without the local optimiser, so a violation it reports is re-checked
exactly by the same code as every other counterexample (:func:`interval.counterexample_evidence`).
"""

from __future__ import annotations

from .falsify import falsify
from .problem import Decision, ForallProblem

__all__ = ["sample_decide"]


def sample_decide(
    problem: ForallProblem, budget_s: float = 5.0, n_random: int = 20000, seed: int = 0
) -> Decision:
    """Sample ``problem``: refuted (exactly re-checked point) or inconclusive."""
    return falsify(problem, budget_s=budget_s, n_random=n_random, seed=seed, local=False)
