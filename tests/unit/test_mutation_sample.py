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


def test_the_memos_a_mutmut_fork_inherits_are_emptied() -> None:
    # mutmut forks each mutant's run from a process that ran the real code: a memo filled there
    # would answer for the mutant (eq20's printed form, mutated, survived so); the plugin empties them
    import importlib

    from rnmpc_verify.testing import caches
    from rnmpc_verify.theory import eq20

    for mod, names in caches.MEMOS.items():
        m = importlib.import_module(mod)
        for n in names:
            assert isinstance(getattr(m, n), dict), (mod, n)  # a renamed memo would be missed
    eq20.decrease_zz("literal")
    assert eq20.decrease_zz.cache_info().currsize > 0
    from rnmpc_verify.kernel import arith

    arith._PROGRAMS[-1] = ((), None)  # type: ignore[assignment]
    assert caches.clear_caches() > 0
    assert eq20.decrease_zz.cache_info().currsize == 0 and -1 not in arith._PROGRAMS


def test_the_plugin_clears_only_in_a_mutmut_run(monkeypatch) -> None:
    from rnmpc_verify.testing import caches
    from rnmpc_verify.theory import eq20

    eq20.decrease_zz("literal")
    monkeypatch.delenv("MUTANT_UNDER_TEST", raising=False)
    caches.pytest_sessionstart(None)
    assert eq20.decrease_zz.cache_info().currsize > 0  # an ordinary run keeps its memos
    monkeypatch.setenv("MUTANT_UNDER_TEST", "rnmpc_verify.theory.eq20.x_printed_expr__mutmut_34")
    caches.pytest_sessionstart(None)
    assert eq20.decrease_zz.cache_info().currsize == 0


def test_only_checks_the_matching_mutants_and_refuses_a_glob_that_matches_none(tmp_path, monkeypatch) -> None:
    """--only GLOB: the matching mutants alone are run and scored, as a selection (no interval);
    a glob that matches none is refused (mutmut given no name runs every mutant)."""
    import json

    import pytest

    names = ["rnmpc_verify.kernel.certs.x__complete__mutmut_1", "rnmpc_verify.kernel.certs.x_other__mutmut_1"]
    calls: list[list[str]] = []
    monkeypatch.setattr(run, "_copy_tree", lambda dest: None)
    monkeypatch.setattr(run, "_narrow", lambda *a: None)
    monkeypatch.setattr(run, "_statuses", lambda *a: dict.fromkeys(names, "killed"))
    monkeypatch.setattr(run, "_mutmut", lambda dest, env, exe, args, log, minutes: calls.append(args))
    spec = {"mutate": ["m.py"], "tests": ["t.py"]}
    res = run.run_group("g", spec, tmp_path, 1, None, only=["*x__complete__*"])
    assert calls[-1][-1:] == [names[0]] and len(calls[-1]) == 3
    assert json.loads((tmp_path / "g" / "sample.json").read_text())["mutants"] == [names[0]]
    assert res["total"] == 1 and res["sampled"] is False and res["interval"] is None
    assert res["selected"] == ["*x__complete__*"]
    with pytest.raises(SystemExit, match="no mutant matches"):
        run.run_group("g", spec, tmp_path, 1, None, only=["*x__compelte__*"])
