"""Eq. (21)'s k1, k2 < 0 of (19) on the float side of the verdict (a mutant dropped k2 < 0 and
no test noticed).

The sign half is what (19) asks of the terminal controller: kappa must push e back, and the
verdict's explanation names it. The float verdict line itself cannot be told apart from one
without k2 < 0 (tests/mutation/equivalent.md): for k2 >= 0 the second condition is >= q3 > 0,
so the margin already fails. The test of that implication below keeps the equivalence honest.
"""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rnmpc_verify import load_preset
from rnmpc_verify.theory import eq21, registry
from rnmpc_verify.theory.condition import ReadingContext


@pytest.mark.parametrize("reading", ["literal", "structural"])
@pytest.mark.parametrize("k2", [0.0, 0.5])
def test_a_non_negative_pitch_gain_fails_for_its_sign(reading: str, k2: float) -> None:
    """Mutant: k2 < 0 dropped from the float side (``sign_ok`` and the verdict). A gain k2 >= 0
    does not steer e_theta to 0 (e_theta' = (1 + k2 dt) e_theta), so (19)'s sign condition
    fails and the summary must say so, not only that a condition of (21) is positive."""
    d = load_preset().replace("terminal.k2", k2)
    res = eq21.evaluate(d, reading)
    assert res.verdict == "fails"
    assert res.values["sign_ok"] is False
    c = registry.get("eq21.terminal_gains")
    assert "k1, k2 < 0 of (19) fails" in c.summary(c.evaluate(ReadingContext(d, reading)))


def test_negative_gains_keep_the_sign_condition() -> None:
    res = eq21.evaluate(load_preset(), "literal")
    assert res.values["sign_ok"] is True and res.verdict == "holds"


@settings(max_examples=40, deadline=None)
@given(
    k2=st.one_of(st.just(0.0), st.floats(2.0**-256, 1e3)),  # the design's magnitude rule
    dt=st.floats(1e-3, 10.0),
    q3=st.floats(1e-6, 10.0),
    r2=st.floats(1e-6, 10.0),
    p3=st.floats(1e-6, 10.0),
    reading=st.sampled_from(["literal", "structural"]),
)
def test_a_non_negative_pitch_gain_never_meets_the_second_condition(
    k2: float, dt: float, q3: float, r2: float, p3: float, reading: str
) -> None:
    """Why the verdict line's k2 < 0 is redundant (the recorded equivalent mutant): with k2 >= 0,
    dt > 0 and positive definite weights, every term of the second condition is >= 0 and q3 > 0,
    so (21) fails by its margin whatever the sign rule says."""
    d = load_preset().replace("terminal.k2", k2).replace("mpc.dt", dt)
    d = d.replace("mpc.Q", [0.06, 0.06, q3]).replace("mpc.R", [1e-4, r2]).replace("mpc.P", [0.5, 0.5, p3])
    res = eq21.evaluate(d, reading)
    assert res.values["second"] > 0
    assert res.verdict == "fails" and res.margin < 0
