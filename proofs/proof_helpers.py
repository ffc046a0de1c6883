"""Helpers of the proof wrappers (imported by name: pytest puts proofs/ on sys.path)."""

from __future__ import annotations

from typing import Callable

from hypothesis import HealthCheck, given, settings

from rnmpc_verify import testing as rt
from rnmpc_verify.obligations import HELD, REGISTRY, ProofRun, run_proofs

#: hypothesis-drawn designs per for-all step: a few (each draw is a sympy reduction)
FOR_ALL = settings(max_examples=max(2, min(6, settings.default.max_examples // 8)), deadline=None,
                   suppress_health_check=[HealthCheck.too_slow])


def assert_expected(run: ProofRun, theorem: str, expected: dict[str, str]) -> None:
    """Every obligation of ``theorem`` has the expected status; a failing one names its missing
    premise and gives a reason; the expected table lists every registered step."""
    ids = {o.id for o in REGISTRY.values() if o.theorem == theorem}
    assert ids == set(expected), (ids ^ set(expected))
    for oid, status in expected.items():
        r = run.result(oid)
        assert r.status == status, (oid, r.status, r.reason)
        if status != HELD:
            assert r.reason and (status != "fails" or r.missing_premise), oid


def for_all_test(theorem: str) -> Callable[[], None]:
    """A hypothesis test: every for-all step of ``theorem`` holds on drawn designs."""
    ids = tuple(o.id for o in REGISTRY.values() if o.theorem == theorem and o.for_all)

    @FOR_ALL
    @given(rt.designs(vary=rt.VARIABLE_KEYS))
    def test(d) -> None:  # noqa: ANN001
        """Property: the steps claimed for every design hold on a drawn design."""
        run = run_proofs(d, only=ids)
        bad = [(r.id, r.reason) for r in run.results if r.status != HELD]
        assert not bad and len(run.results) == len(ids), bad

    return test
