"""Theorem 3 (ISS, Eq. 35) and the Delta J chain after (36) as obligations: preset statuses; the
terminal bracket's value in the chain's situation re-derived by hand (q2 (w dt)^2)."""

from __future__ import annotations

import sympy as sp
from proof_helpers import assert_expected, for_all_test

EXPECTED = {"theorem3.bookkeeping": "held", "theorem3.stage_domain": "fails",
            "theorem3.terminal_bracket": "fails", "theorem3.coefficient": "held"}


def test_preset(preset_run) -> None:  # noqa: ANN001
    assert_expected(preset_run, "Theorem 3", EXPECTED)


def test_bracket_equals_q2_times_the_heave_step_squared(preset_run) -> None:  # noqa: ANN001
    """At e = (0, w dt, 0), theta = 0 (preset, leg 1) the derived Delta is q2 (w dt)^2: e+ =
    (0, w dt, 0) (kappa gives u = q = 0), V(e+) = V(e), L = q2 (w dt)^2 with q2 = 3/50."""
    cx = preset_run.result("theorem3.terminal_bracket").exhibit()
    ex_, ez, eth = (sp.Rational(v) for v in cx["e"])
    assert ex_ == 0 and eth == 0 and cx["theta"] == 0
    assert sp.Rational(cx["bracket"]) == sp.Rational(3, 50) * ez**2


test_for_all_designs = for_all_test("Theorem 3")
