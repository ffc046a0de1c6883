"""A path-following condition that holds says so as a proof: "holds = proved" in the legend, so
its why-line never reads "holds: sampled" (the aggregate evidence kind where a problem that is
only searched for counterexamples stays open)."""

from __future__ import annotations

import pytest

from rnmpc_verify.pathfollow.condition import PathFollowingCondition
from rnmpc_verify.pathfollow.registered import CONDITIONS
from rnmpc_verify.theory.common import ReadingResult

FOR_ALL = [c for c in CONDITIONS if isinstance(c, PathFollowingCondition)]


@pytest.mark.parametrize("cond", FOR_ALL, ids=[c.id for c in FOR_ALL])
@pytest.mark.parametrize("kind", ["sampled", "certificate", "closed_form"])
def test_a_holds_summary_names_no_sampling(cond: PathFollowingCondition, kind: str) -> None:
    line = cond.summary(ReadingResult("holds", {}, 1.27, {"kind": kind}))
    assert line.startswith("holds: ") and "sampled" not in line and "certified claims" in line, line
    assert cond.summary(ReadingResult("inconclusive", {}, None, {"kind": "sampled"})).startswith(
        "inconclusive: sampled"
    )
