"""Named tolerances and verdicts, in one place (after cvxpy's ``settings.py``).

Every comparison in the toolkit that needs a tolerance takes it from here, so a reader can see
what "holds" means numerically.
"""

from __future__ import annotations

from enum import StrEnum
from typing import Final

__all__ = [
    "HOLDS",
    "FAILS",
    "INCONCLUSIVE",
    "NOT_ESTABLISHED",
    "Verdict",
    "VERDICTS",
    "READINGS",
    "Reading",
    "EvidenceKind",
    "EVIDENCE_KINDS",
    "FIX_CHECK_BUDGET_S",
    "MODEL_AGREEMENT_TOL",
    "PD_EIG_TOL",
    "BEAM_COUNT_TOL",
    "FLIP_STEP_REL",
    "DEFAULT_BUDGET_S",
]


class Verdict(StrEnum):
    """A condition's answer in one reading (a str: JSON writes the value).

    ``not established``: the condition's own claim is proved, but a condition it depends on
    (``depends_on``) does not hold in the same reading (:mod:`.theory.dependencies`)."""

    HOLDS = "holds"
    FAILS = "fails"
    INCONCLUSIVE = "inconclusive"
    NOT_ESTABLISHED = "not established"


class Reading(StrEnum):
    """literal: the formulas as printed; structural: bounds from the model's structure (both for
    the Euler model (4)); sampled: the continuous plant (2) with zero-order-hold inputs and any
    measurable |w(t)| <= w_bar, the vehicle the simulator integrates (the conditions that read
    the prediction error: Property 1, Lemma 1, Remark 3)."""

    LITERAL = "literal"
    STRUCTURAL = "structural"
    SAMPLED = "sampled"


class EvidenceKind(StrEnum):
    """What backs a verdict: only the first three can settle a for-all statement."""

    CLOSED_FORM = "closed_form"
    CERTIFICATE = "certificate"
    COUNTEREXAMPLE = "counterexample"
    SAMPLED = "sampled"


HOLDS: Final = Verdict.HOLDS
FAILS: Final = Verdict.FAILS
INCONCLUSIVE: Final = Verdict.INCONCLUSIVE
NOT_ESTABLISHED: Final = Verdict.NOT_ESTABLISHED
VERDICTS: Final = tuple(Verdict)
READINGS: Final = tuple(Reading)
#: the readings of the Euler model (4): a condition's readings unless it declares the sampled one
EULER_READINGS: Final = (Reading.LITERAL, Reading.STRUCTURAL)
EVIDENCE_KINDS: Final = tuple(EvidenceKind)

#: numpy, CasADi and sympy evaluations of the same model must agree to this (absolute).
MODEL_AGREEMENT_TOL: Final = 1e-12
#: smallest eigenvalue a weight matrix may have and still count as positive definite.
PD_EIG_TOL: Final = 0.0
#: 2*beta/delta_beta must be this close to an integer for the beam count to be exact.
BEAM_COUNT_TOL: Final = 1e-6
#: relative step past a condition's boundary that must flip its verdict (tests and sensitivity).
FLIP_STEP_REL: Final = 1e-6
#: default time budget per for-all condition [s].
DEFAULT_BUDGET_S: Final = 5.0
#: budget per for-all condition when an offered fix's variant is re-checked for what it breaks
#: (only refutations count there, and those are exact whatever the budget) [s].
FIX_CHECK_BUDGET_S: Final = 0.05
#: a controller's plan counts as satisfying a constraint of Eq. (9) when violated by at most this
#: (absolute, in the constraint's units: m, m/s, rad); the solvers run at tol_pr 1e-8.
RNMPC_FEASIBILITY_TOL: Final = 1e-6
__all__ += ["RNMPC_FEASIBILITY_TOL"]
#: a property check (rnmpc_verify.testing) counts a step as violating its bound when the residual
#: is below -PROPERTY_CHECK_TOL * max(1, radius, error): round-off of the plant and prediction only.
PROPERTY_CHECK_TOL: Final = 1e-9
__all__ += ["PROPERTY_CHECK_TOL"]
