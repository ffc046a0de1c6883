"""Claim binding (``kernel.claims``): a for-all problem's JSON and kernel trees are exactly its
statement, a shared statement keeps each problem's own name, gradients are those of the
objective, and the rebuilt conditions are the registry's for the reading and scope asked (and
the memo of rebuilt designs is bounded and keyed by everything the rebuild depends on).
Written to kill mutmut's mutants of claims.py (``.ci/mutation kernel``): the claims are what
every proof in a document is checked against, so a claim rebuilt wrong binds proofs of
another statement.
"""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any

import pytest
import sympy as sp

from rnmpc_verify.kernel import claims
from rnmpc_verify.kernel.claims import (
    CLAIM_TEXT,
    Claim,
    exact_margin,
    problem_json,
    rebuild,
    rebuild_cached,
    tree_of,
)
from rnmpc_verify.kernel.expr import GrammarError

x, y, z = sp.symbols("x y z", real=True)


def problem(name: str = "p", f: Any = x * y - 2, cons: tuple = (x - 1,), description: str = "d") -> Any:
    return SimpleNamespace(
        name=name,
        description=description,
        variables=(x, y),
        box=((0, 1), (-1, sp.Rational(1, 2))),
        objective=f,
        constraints=cons,
    )


@pytest.fixture(autouse=True)
def _fresh_memo() -> None:
    """Rebuilt designs are remembered; a mutant must rebuild them itself (mutmut forks each mutant
    from a process that rebuilt them with the real code)."""
    claims._REBUILT.clear()


def test_problem_json_is_the_statement_exactly() -> None:
    assert CLAIM_TEXT == "objective <= 0 for every point of the box where every constraint is <= 0"
    j = problem_json(problem())
    assert j == {
        "name": "p",
        "description": "d",
        "claim": CLAIM_TEXT,
        "variables": ["Symbol('x', real=True)", "Symbol('y', real=True)"],
        "box": [["Integer(0)", "Integer(1)"], ["Integer(-1)", "Rational(1, 2)"]],
        "objective": "Add(Mul(Symbol('x', real=True), Symbol('y', real=True)), Integer(-2))",
        "constraints": ["Add(Symbol('x', real=True), Integer(-1))"],
        "readable": {
            "variables": ["x", "y"],
            "box": [["0", "1"], ["-1", "1/2"]],
            "objective": "x*y - 2",
            "constraints": ["x - 1"],
        },
    }


def test_a_claim_is_its_statement_as_trees() -> None:
    c = Claim.of(problem())
    assert c.name == "p" and c.problem.name == "p"
    assert c.names == ("x", "y")
    assert c.box == ((tree_of(0), tree_of(1)), (tree_of(-1), tree_of(sp.Rational(1, 2))))
    assert c.objective == tree_of(x * y - 2)
    assert c.constraints == (tree_of(x - 1),)
    assert c.json == problem_json(problem())


def test_a_shared_statement_keeps_each_problems_name() -> None:
    """The readings state many problems twice: the second is the first's trees under its own name."""
    memo: dict = {}
    a = Claim.of(problem("a", description="first"), memo)
    b = Claim.of(problem("b", description="second"), memo)
    assert len(memo) == 1
    assert (b.name, b.json["name"], b.json["description"]) == ("b", "b", "second")
    assert (a.name, a.json["name"], a.json["description"]) == ("a", "a", "first")
    assert b.problem.description == "second"
    assert (b.names, b.box, b.objective, b.constraints) == (a.names, a.box, a.objective, a.constraints)
    assert {k: v for k, v in b.json.items() if k not in ("name", "description")} == {
        k: v for k, v in a.json.items() if k not in ("name", "description")
    }
    # another statement is not shared
    c = Claim.of(problem("c", f=x + y), memo)
    assert len(memo) == 2 and c.objective == tree_of(x + y)
    # no memo: each claim is built alone
    assert Claim.of(problem("d")).json == dict(a.json, name="d", description="d")
    assert Claim.of(problem("d"), None).objective == a.objective


def test_stated_reads_a_documents_own_statement() -> None:
    j = problem_json(problem())
    c = Claim.stated(j, problem())
    assert c.json is j
    assert c.names == ("x", "y")
    assert c.objective == tree_of(x * y - 2) and c.constraints == (tree_of(x - 1),)
    assert c.box[1] == (tree_of(-1), tree_of(sp.Rational(1, 2)))
    bad = dict(j, objective="x")
    with pytest.raises(GrammarError, match=r"^problem\.objective: "):
        Claim.stated(bad, problem())
    with pytest.raises(GrammarError, match=r"^problem\.box: "):
        Claim.stated(dict(j, box=[["x", "Integer(1)"], j["box"][1]]), problem())
    with pytest.raises(GrammarError, match=r"^problem\.box: unknown name 'y'"):
        Claim.stated(dict(j, box=[["Integer(0)", "y"], j["box"][1]]), problem())
    with pytest.raises(Exception, match=r"^problem\.constraints: "):
        Claim.stated(dict(j, constraints=["x"]), problem())


def test_gradients_are_the_objectives_in_the_variables_it_has() -> None:
    c = Claim.of(
        SimpleNamespace(
            name="p",
            description="d",
            variables=(x, y, z),
            box=((0, 1),) * 3,
            objective=x**2 * z + 3 * z,
            constraints=(),
        )
    )
    g = c.gradients()
    assert g == [(0, tree_of(2 * x * z)), (2, tree_of(x**2 + 3))]
    assert c.gradients() is g  # computed once
    c = Claim.of(problem(f=sp.Abs(x) + y))
    assert c.gradients() is None  # d|x|/dx is outside the grammar: no monotone argument
    assert c.gradients() is None
    c = Claim.of(problem(f=y * sp.Abs(x)))
    assert c.gradients() is None
    c = Claim.of(problem(f=sp.Integer(-1)))
    assert c.gradients() == []


# --------------------------------------------------------------------------- rebuilding


def _design() -> Any:
    from rnmpc_verify.design import load_preset

    return load_preset()


def test_rebuild_lists_the_registrys_conditions_of_the_reading() -> None:
    from rnmpc_verify.theory import registry

    d = _design()
    scope = frozenset({"eq33.horizon", "property1.lipschitz", "lemma2.cost_bounds"})
    got = rebuild(d, "literal", None, scope)
    assert [c.id for c in got] == [c.id for c in registry.conditions(d.formulation.kind) if c.id in scope]
    p1, l2, e33 = got
    assert p1.claims and p1.closed is None and all(isinstance(c, Claim) for c in p1.claims)
    assert e33.closed is not None and e33.claims == ()
    assert e33.spec == {
        "title": e33.cond.title,
        "equation": "(33)",
        "statement": e33.cond.statement,
        "depends_on": [],
    }
    assert l2.spec["depends_on"] == [] and isinstance(l2.spec["depends_on"], list)
    assert got[0].ctx.reading == "literal" or str(got[0].ctx.reading).endswith("literal")
    # the sampled reading has no lemma2
    assert [c.id for c in rebuild(d, "sampled", None, scope)] == ["property1.lipschitz"]
    # no scope: every condition of the reading
    everything = [c.id for c in rebuild(d, "structural", {}, frozenset({"lemma1.prediction_error"}))]
    assert everything == ["lemma1.prediction_error"]
    lemma1 = rebuild(d, "structural", {}, frozenset({"lemma1.prediction_error"}))[0]
    assert lemma1.spec["depends_on"] == ["property1.lipschitz"]


def test_rebuild_without_a_scope_is_the_whole_registry() -> None:
    from rnmpc_verify.theory import registry

    d = _design()
    got = rebuild_cached(d, "sha-all", "literal", {}, None)
    assert [c.id for c in got] == [c.id for c in registry.conditions(d.formulation.kind)]


def test_rebuild_shares_statements_through_its_memo() -> None:
    d = _design()
    memo: dict = {}
    (a,) = rebuild(d, "literal", memo, frozenset({"property1.lipschitz"}))
    assert len(memo) == len(a.claims) >= 1
    (b,) = rebuild(d, "structural", memo, frozenset({"property1.lipschitz"}))
    assert b.claims[0].name != a.claims[0].name


def test_rebuilt_designs_are_remembered_by_hash_reading_and_scope() -> None:
    d = _design()
    s1, s2 = frozenset({"eq33.horizon"}), frozenset({"lemma2.cost_bounds"})
    a = rebuild_cached(d, "sha-1", "literal", None, s1)
    assert rebuild_cached(d, "sha-1", "literal", None, s1) is a
    assert [c.id for c in a] == ["eq33.horizon"]
    b = rebuild_cached(d, "sha-1", "literal", None, s2)
    assert [c.id for c in b] == ["lemma2.cost_bounds"] and b is not a
    c = rebuild_cached(d, "sha-1", "structural", None, s1)
    assert c is not a and str(c[0].ctx.reading).endswith("structural")
    e = rebuild_cached(d, "sha-2", "literal", None, s1)
    assert e is not a
    assert len(claims._REBUILT) == 4


def test_the_memo_of_rebuilt_designs_keeps_the_last_four() -> None:
    d = _design()
    s = frozenset({"eq33.horizon"})
    first = rebuild_cached(d, "sha-0", "literal", None, s)
    for k in range(1, 4):
        rebuild_cached(d, f"sha-{k}", "literal", None, s)
    assert rebuild_cached(d, "sha-0", "literal", None, s) is first  # used again: the newest now
    rebuild_cached(d, "sha-4", "literal", None, s)  # evicts sha-1, the oldest
    assert len(claims._REBUILT) == 4
    assert [k[0] for k in claims._REBUILT] == ["sha-2", "sha-3", "sha-0", "sha-4"]
    assert rebuild_cached(d, "sha-0", "literal", None, s) is first


def test_exact_margin_of_a_rebuilt_condition() -> None:
    d = _design()
    (e33,) = rebuild(d, "literal", None, frozenset({"eq33.horizon"}))
    terms = exact_margin(e33)
    assert terms == e33.cond.exact_margins(e33.ctx) and terms
    assert exact_margin(None) is None
