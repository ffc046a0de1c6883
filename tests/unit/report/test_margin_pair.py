"""Margins that mean what they say: a certified bound and the room found are printed as the pair
[certified, found], a bound alone as ">= certified", an exact room as itself."""

from __future__ import annotations

from rnmpc_verify.report.tables import margin_pair
from rnmpc_verify.theory.condition import found_room


def test_a_certified_bound_and_the_room_found_print_as_a_pair() -> None:
    res = {"verdict": "holds", "claim": "holds", "margin": 0.005, "margin_found": 1.326}
    assert margin_pair(res) == "[0.005, 1.326]"


def test_a_bound_with_nothing_searched_prints_as_a_lower_bound() -> None:
    assert margin_pair({"verdict": "holds", "margin": 4.1e-06, "margin_found": None}) == ">= 4.1e-06"
    # the own claim's verdict decides: a proved claim over a failing premise keeps its ">="
    ne = {"verdict": "not established", "claim": "holds", "margin": 0.5, "margin_found": None}
    assert margin_pair(ne) == ">= 0.5"


def test_an_exact_margin_and_a_violation_print_as_themselves() -> None:
    assert margin_pair({"verdict": "holds", "margin": 0.66, "margin_found": 0.66}) == "0.66"
    assert margin_pair({"verdict": "fails", "margin": -2.0, "margin_found": None}) == "-2"
    assert margin_pair({"verdict": "inconclusive", "margin": None, "margin_found": None}) == "-"


def test_the_room_found_is_minus_the_largest_value_seen() -> None:
    ev = {"problems": [{"name": "a", "max_found": -0.3}, {"name": "b", "max_found": -0.25}]}
    assert found_room(ev) == 0.25
    assert found_room(ev, {"a"}) == 0.3
    assert found_room({"problems": [{"name": "a", "max_found": None}]}) is None


def test_a_margin_in_other_units_than_its_bound_gets_no_relative_figure() -> None:
    """eq33.horizon's structural margin is 0.072 steps; the sides it compared are metres
    (123.76 vs 125.2): "+0.0575% of the bound" was a ratio of steps to metres. The bound is the
    one the condition names, never one guessed from the sides."""
    from rnmpc_verify.report.sections import margin_bound

    doc = {"margin": 0.072, "evidence": {"lhs": 123.76, "rhs": 125.2}, "values": {"n_max": 5.072}}
    assert margin_bound(doc) == (None, "")  # no bound named: no relative figure
    assert margin_bound({**doc, "margin_relative_to": "values.n_max"}) == (5.072, "n_max")
    assert margin_bound({**doc, "margin_relative_to": "evidence.rhs"}) == (125.2, "")
