"""Kill tests for the obligations' sampled mutants (``tests/mutation/run.py obligations --sample``):
each says what the mutated line gets wrong."""

from __future__ import annotations

import pytest
import sympy as sp

from rnmpc_verify.obligations.core import HELD, ObligationResult, arb_sign, to_arb
from rnmpc_verify.obligations.pathfollow import CHAIN_THEOREM
from rnmpc_verify.obligations.run import LONG_DIGITS, ProofRun, _shorten, _step, render_proof_run


def test_an_enclosure_around_zero_proves_no_sign() -> None:
    # pi minus its 400-digit decimal is about 1e-400: at 256 bits its ball contains 0, and a sign
    # read from it would be a guess (an undecided enclosure called "0" would prove equalities)
    near = sp.pi - sp.Rational(str(sp.N(sp.pi, 400)))
    assert near != 0 and not near.is_Rational
    assert arb_sign(near) is None
    assert (arb_sign(sp.Integer(0)), arb_sign(sp.pi - 3), arb_sign(3 - sp.pi)) == (0, 1, -1)


def test_to_arb_names_what_it_cannot_enclose() -> None:
    with pytest.raises(ValueError, match=r"^to_arb: cannot enclose x$"):
        to_arb(sp.Symbol("x"))


def test_a_long_number_keeps_twelve_digits_at_each_end_and_its_length() -> None:
    digits = "".join(str(i % 10) for i in range(LONG_DIGITS + 30))
    assert _shorten(f"x = {digits};") == f"x = {digits[:12]}...{digits[-12:]} ({len(digits)} digits);"
    assert _shorten("x = 123;") == "x = 123;"


def _result(status: str, theorem: str, premise: str | None = None) -> ObligationResult:
    return ObligationResult("s.id", theorem, "(1)", "a step", status, "why", premise, ())


def test_a_step_lists_its_missing_premise() -> None:
    assert _step(_result("fails", "Theorem 1", "k1 < 0"))["missing_premise"] == "k1 < 0"


def test_the_chain_rendering_names_the_formulation_and_counts_steps_of_the_chain() -> None:
    run = ProofRun("d", (_result(HELD, CHAIN_THEOREM),), "path_following", ())
    text = render_proof_run(run)
    lines = text.splitlines()
    assert (
        lines[0]
        == "proofs for design d (formulation path_following: its guarantee is the path following chain)"
    )
    assert lines[-1] == "1 of 1 steps of the chain hold" and text.endswith("hold\n") and "XX" not in text


def test_the_paper_rendering_counts_steps() -> None:
    text = render_proof_run(ProofRun("d", (_result(HELD, "Theorem 1"),)))
    assert text.splitlines()[0] == "proofs for design d" and text.splitlines()[-1] == "1 of 1 steps hold"
