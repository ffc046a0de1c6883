"""Named tolerances and verdicts, in one place (after cvxpy's ``settings.py``).

Every comparison in the toolkit that needs a tolerance takes it from here, so a reader can see
what "holds" means numerically.
"""

from __future__ import annotations

from typing import Final, Literal

__all__ = [
    "HOLDS",
    "FAILS",
    "INCONCLUSIVE",
    "Verdict",
    "VERDICTS",
    "READINGS",
    "Reading",
    "MODEL_AGREEMENT_TOL",
    "PD_EIG_TOL",
    "BEAM_COUNT_TOL",
    "FLIP_STEP_REL",
    "DEFAULT_BUDGET_S",
]

HOLDS: Final = "holds"
FAILS: Final = "fails"
INCONCLUSIVE: Final = "inconclusive"
Verdict = Literal["holds", "fails", "inconclusive"]
VERDICTS: Final = (HOLDS, FAILS, INCONCLUSIVE)

READINGS: Final = ("literal", "structural")
Reading = Literal["literal", "structural"]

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
#: a controller's plan counts as satisfying a constraint of Eq. (9) when violated by at most this
#: (absolute, in the constraint's units: m, m/s, rad); the solvers run at tol_pr 1e-8.
RNMPC_FEASIBILITY_TOL: Final = 1e-6
__all__ += ["RNMPC_FEASIBILITY_TOL"]
#: a property check (rnmpc_verify.testing) counts a step as violating its bound when the residual
#: is below -PROPERTY_CHECK_TOL * max(1, radius, error): round-off of the plant and prediction only.
PROPERTY_CHECK_TOL: Final = 1e-9
__all__ += ["PROPERTY_CHECK_TOL"]
