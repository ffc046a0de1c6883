"""Lemma 1 (Eq. 8) as obligations: the preset's statuses, and the for-all steps on drawn designs."""

from __future__ import annotations

from proof_helpers import assert_expected, for_all_test

EXPECTED = {"lemma1.plant_split": "held", "lemma1.recursion": "held"}


def test_preset(preset_run) -> None:  # noqa: ANN001
    assert_expected(preset_run, "Lemma 1", EXPECTED)


test_for_all_designs = for_all_test("Lemma 1")
