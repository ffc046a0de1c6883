"""Property 1 (Eq. 7) as obligations: the preset's statuses, and the for-all steps on drawn designs."""

from __future__ import annotations

from proof_helpers import assert_expected, for_all_test

EXPECTED = {"property1.difference": "held", "property1.increment_norm": "held",
            "property1.chord_arc": "held", "property1.constant": "held"}


def test_preset(preset_run) -> None:  # noqa: ANN001
    assert_expected(preset_run, "Property 1", EXPECTED)


test_for_all_designs = for_all_test("Property 1")
