"""The dependency rule (theory.dependencies.settle): a proved claim over a premise that does not
hold in the same reading is not established; its own verdict is kept beside it."""

from __future__ import annotations

from dataclasses import dataclass

import pytest

from rnmpc_verify.settings import FAILS, HOLDS, INCONCLUSIVE, NOT_ESTABLISHED
from rnmpc_verify.theory.dependencies import NOT_CHECKED, settle


@dataclass(frozen=True)
class _S:
    id: str
    depends_on: tuple[str, ...] = ()


# c depends on b, b on a; listed dependents first: the rule may not rely on the order
SPECS = (_S("c", ("b",)), _S("b", ("a",)), _S("a"))


@pytest.mark.parametrize(
    ("a", "want_b", "want_c"),
    [
        (HOLDS, HOLDS, HOLDS),
        (FAILS, NOT_ESTABLISHED, NOT_ESTABLISHED),
        (INCONCLUSIVE, NOT_ESTABLISHED, NOT_ESTABLISHED),
    ],
)
def test_a_premise_that_does_not_hold_propagates(a: str, want_b: str, want_c: str) -> None:
    own = {("a", "r"): a, ("b", "r"): HOLDS, ("c", "r"): HOLDS}
    out = settle(SPECS, own)
    assert out["b", "r"][0] == want_b and out["c", "r"][0] == want_c
    if a != HOLDS:
        assert out["b", "r"][1] == ({"condition": "a", "verdict": a},)
        # c rests on b, whose verdict is b's own after its premises: not established
        assert out["c", "r"][1] == ({"condition": "b", "verdict": NOT_ESTABLISHED},)


def test_an_own_failure_or_doubt_keeps_its_verdict() -> None:
    own = {("a", "r"): FAILS, ("b", "r"): FAILS, ("c", "r"): INCONCLUSIVE}
    out = settle(SPECS, own)
    assert [out[k, "r"][0] for k in "abc"] == [FAILS, FAILS, INCONCLUSIVE]
    assert out["b", "r"][1] == ({"condition": "a", "verdict": FAILS},)


def test_readings_are_separate_and_an_unchecked_premise_establishes_nothing() -> None:
    own = {("a", "x"): HOLDS, ("a", "y"): FAILS, ("b", "x"): HOLDS, ("b", "y"): HOLDS, ("c", "x"): HOLDS}
    out = settle(SPECS, own)
    assert out["b", "x"][0] == HOLDS and out["b", "y"][0] == NOT_ESTABLISHED
    assert out["c", "x"][0] == HOLDS
    only = settle(SPECS, {("b", "z"): HOLDS})
    assert only["b", "z"] == (NOT_ESTABLISHED, ({"condition": "a", "verdict": NOT_CHECKED},))


def test_a_cycle_is_an_error() -> None:
    with pytest.raises(ValueError, match="cycle"):
        settle((_S("a", ("b",)), _S("b", ("a",))), {("a", "r"): HOLDS, ("b", "r"): HOLDS})
