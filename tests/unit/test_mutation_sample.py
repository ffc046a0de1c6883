"""The mutation runner's sampled score (``tests/mutation/run.py --sample N``): the sample is a
function of the mutants and the seed alone, and its interval is Wilson's."""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path

_spec = importlib.util.spec_from_file_location(
    "mutation_run", Path(__file__).resolve().parents[1] / "mutation" / "run.py"
)
assert _spec and _spec.loader
run = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(run)


def test_the_sample_depends_on_the_names_and_the_seed_only() -> None:
    names = [f"rnmpc_verify.theory.x_f__mutmut_{i}" for i in range(500)]
    a = run.sample_names(names, 40, seed=2026)
    assert a == run.sample_names(list(reversed(names)), 40, seed=2026)  # not on the listing order
    assert len(set(a)) == 40 and set(a) <= set(names) and a == sorted(a)
    assert a != run.sample_names(names, 40, seed=2027)
    assert run.sample_names(names[:10], 40, seed=0) == sorted(names[:10])  # n above the count: all


def test_wilson_interval() -> None:
    # the textbook case: 95 of 100 gives about [0.8882, 0.9785]
    lo, hi = run.wilson(95, 100)
    assert math.isclose(lo, 0.888248, abs_tol=1e-5) and math.isclose(hi, 0.978457, abs_tol=1e-5)
    lo, hi = run.wilson(100, 100)
    assert math.isclose(hi, 1.0) and math.isclose(lo, 0.963005, abs_tol=1e-5)  # all killed: not certain
    assert run.wilson(0, 0) == (0.0, 1.0)  # nothing scored: nothing known
    for k in range(0, 31):
        lo, hi = run.wilson(k, 30)
        assert 0.0 <= lo <= k / 30 <= hi <= 1.0
