"""Remark 3 (tightened sets) as obligations: on the preset X_1 is empty in pitch (r_1 = 2 >
pi/4), re-checked here with mpmath intervals; the radii step holds for every design."""

from __future__ import annotations

import mpmath
from proof_helpers import assert_expected, for_all_test

EXPECTED = {"remark3.radii_step": "held", "remark3.nonempty": "fails"}


def test_preset(preset_run) -> None:  # noqa: ANN001
    assert_expected(preset_run, "Remark 3", EXPECTED)
    cx = preset_run.result("remark3.nonempty").exhibit()
    assert cx["i"] == 1 and cx["r_i"] == 2
    # independent: the preset file's w_bar dt = 2 against theta_bar = 45 deg
    assert (mpmath.iv.pi / 4 - 2).b < 0


test_for_all_designs = for_all_test("Remark 3")
