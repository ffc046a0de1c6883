"""Margins that mean what they say: a certificate first proved with little room (the first bound
that sufficed) is tightened towards the largest value found, and the tighter certificate is
one the kernel re-checks."""

from __future__ import annotations

import math

import sympy as sp

from rnmpc_verify.certify.interval import TIGHTEN_TO, interval_decide, recheck_certificate, tighten
from rnmpc_verify.certify.problem import CERTIFIED, ForallProblem
from rnmpc_verify.kernel.certs import check_interval
from rnmpc_verify.kernel.claims import Claim

X, Y = sp.symbols("x y", real=True)
# sup of x + y - 2 on the unit disc is sqrt(2) - 2 = -0.586; the root cell already proves <= 0
DISC = ForallProblem(
    name="disc",
    variables=(X, Y),
    box=((sp.Integer(-1), sp.Integer(1)), (sp.Integer(-1), sp.Integer(1))),
    objective=X + Y - 2,
    constraints=(X**2 + Y**2 - 1,),
)
TRUE_SUP = math.sqrt(2) - 2


def test_the_first_certificate_has_little_room_and_the_tightened_one_agrees_with_the_found() -> None:
    first = interval_decide(DISC, budget_s=1.0)
    assert first.status == CERTIFIED and first.sup_bound is not None and first.sup_bound > 0.5 * TRUE_SUP
    found = TRUE_SUP - 1e-3  # what a search would see: a little below the true sup
    tight = tighten(DISC, first, found, budget_s=2.0)
    assert tight.status == CERTIFIED and tight.sup_bound is not None
    assert TRUE_SUP <= tight.sup_bound <= TIGHTEN_TO * found  # within 5 % of the room found
    ok, msg = recheck_certificate(tight.evidence, DISC)
    assert ok, msg
    # the kernel proves the tightened bound itself, not only "<= 0"
    v = check_interval(tight.evidence, Claim.of(DISC), "t", tight.sup_bound)
    assert v.ok and v.sup_bound is not None and v.sup_bound <= tight.sup_bound


def test_a_target_below_the_true_sup_keeps_the_first_certificate() -> None:
    """A poor search (found -0.7, true sup -0.586): 0.95 of it lies below the sup, no certificate
    can prove it, and the first one stands, said so."""
    first = interval_decide(DISC, budget_s=1.0)
    kept = tighten(DISC, first, -0.7, budget_s=0.2)
    assert kept.sup_bound == first.sup_bound and "not tightened" in kept.notes[-1]
