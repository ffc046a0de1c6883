"""Lemma 2 (Eqs. 15-16) as obligations: preset statuses, for-all steps, and a weight ordering
that fails."""

from __future__ import annotations

from proof_helpers import assert_expected, for_all_test

from rnmpc_verify import load_preset
from rnmpc_verify.obligations import run_proofs

EXPECTED = {"lemma2.zero_at_target": "held", "lemma2.lower_bound": "held",
            "lemma2.stage_lipschitz": "held", "lemma2.terminal_lipschitz": "held",
            "lemma2.eigen_order": "held"}


def test_preset(preset_run) -> None:  # noqa: ANN001
    assert_expected(preset_run, "Lemma 2", EXPECTED)


def test_eigen_order_fails_when_P_is_below_Q() -> None:
    r = run_proofs(load_preset().replace("mpc.P", [0.05, 0.05, 0.05]),
                   only=("lemma2.eigen_order",)).result("lemma2.eigen_order")
    assert r.status == "fails" and "3/50 >= lambda_max(P) = 1/20" in r.reason


test_for_all_designs = for_all_test("Lemma 2")
