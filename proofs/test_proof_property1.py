"""Property 1 (Eq. 7) as obligations: the preset's statuses, and the for-all steps on drawn designs."""

from __future__ import annotations

from proof_helpers import assert_expected, for_all_test

from rnmpc_verify import load_preset
from rnmpc_verify.obligations import HELD

EXPECTED = {"property1.difference": "held", "property1.increment_norm": "held",
            "property1.chord_arc": "held", "property1.constant": "held"}


def test_preset(preset_run) -> None:  # noqa: ANN001
    assert_expected(preset_run, "Property 1", EXPECTED)


test_for_all_designs = for_all_test("Property 1")


def test_increment_norm_fails_on_a_wrong_model(monkeypatch) -> None:  # noqa: ANN001
    """A J whose rows do not give ||J1 - J2|| = 2 u |sin(d/2)| is refused, whether the residual
    cancels on expansion (a pitch row that depends on theta) or only under simplify (a surge
    row scaled by 2: the half-angle identity then leaves 3 u^2 (cos t1 - cos t2)^2)."""
    import sympy as sp

    from rnmpc_verify import model
    from rnmpc_verify.obligations.core import Exact
    from rnmpc_verify.obligations.lemmas import p1_increment

    ex = Exact(load_preset())
    assert p1_increment(ex).status == HELD
    for wrong in (
        sp.Matrix([model.u_s * sp.cos(model.th_s), -model.u_s * sp.sin(model.th_s), model.th_s]),
        sp.Matrix([2 * model.u_s * sp.cos(model.th_s), -model.u_s * sp.sin(model.th_s), model.q_s]),
    ):
        monkeypatch.setattr(model, "actuated", lambda w=wrong: w)
        o = p1_increment(ex)
        assert o.status == "fails" and "residual" in o.reason, o
