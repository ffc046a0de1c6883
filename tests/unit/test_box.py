"""``check --box KEY=LO:HI``: a condition proved for every value of the key in the box, by its
route, and ``recheck`` deriving every box claim again from the re-checked probes.

The paper preset's ``eq33.horizon`` is a closed form in w_bar (route ``closed_form``): in the
literal reading N <= R_sonar / (sqrt(u_bar^2 + w_bar^2) dt) holds exactly for w_bar <= sqrt(176)
= 13.27 m/s, in the structural reading for w_bar <= 2.36 m/s. The path-following conditions use
their monotone declarations (route ``monotone``); their checks take minutes, so the tests that
run them are slow, and the derivation itself is tested on given verdicts.
"""

from __future__ import annotations

import copy
import io
import json
import math
from dataclasses import dataclass
from pathlib import Path

import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from rnmpc_verify import load_preset
from rnmpc_verify.box import Box, BoxError, box_check, check_box_spec, parse_box
from rnmpc_verify.certify.checklist import run_checklist
from rnmpc_verify.cli import main
from rnmpc_verify.documents.box import BoxDocument, box_document
from rnmpc_verify.errors import CertificateError
from rnmpc_verify.kernel.box import MONOTONE, NONE, Route, derive, recheck_box_document, route_of
from rnmpc_verify.kernel.recheck import recheck_path
from rnmpc_verify.theory import registry
from rnmpc_verify.theory.monotone import Monotone, Rate, certify_rates

W = "limits.heave_max"
EQ33 = "eq33.horizon"
R3 = "remark3.tightened_sets"
P1 = "property1.lipschitz"
REPAIRED = Path(__file__).parents[2] / "rnmpc_verify" / "presets" / "tase2024_repaired.toml"


@pytest.fixture(scope="module")
def paper():  # noqa: ANN201
    return load_preset("tase2024")


@pytest.fixture(scope="module")
def wide(paper) -> dict:  # noqa: ANN001
    """[1, 20]: eq33 holds low and fails high in both readings; remark3 and its premises ride along."""
    b = box_check(paper, Box(W, 1.0, 20.0), conditions=[EQ33, R3], bisections=3)
    return {"result": b, "doc": box_document(b)}


@pytest.fixture(scope="module")
def small(paper) -> dict:  # noqa: ANN001
    """[1, 2], one probe: eq33 and property1 hold over the box, remark3 (literal) fails at 2."""
    b = box_check(paper, Box(W, 1.0, 2.0), conditions=[EQ33, R3])
    return {"result": b, "doc": box_document(b)}


def _entry(b, cid: str, reading: str) -> dict:  # noqa: ANN001
    return next(e for e in b.entries if e["condition"] == cid and e["reading"] == reading)


# --------------------------------------------------------------------------- the box itself


def test_parse_box_refuses_bad_boxes_in_one_line() -> None:
    assert parse_box("limits.heave_max=1.5:2") == Box(W, 1.5, 2.0)
    for text in (
        "limits.heave_max",
        "limits.heave_max=1",
        "=1:2",
        "limits.heave_max=2:1",
        "limits.heave_max=nan:2",
        "limits.heave_max=1:inf",
        "limits.heave_max=a:2",
        "mpc.dt=0.5:1",
    ):
        with pytest.raises(BoxError):
            parse_box(text)


def test_a_box_outside_the_keys_range_is_refused(paper) -> None:  # noqa: ANN001
    with pytest.raises(BoxError, match="valid range"):
        check_box_spec(paper, W, -1.0, 2.0)
    with pytest.raises(BoxError):
        check_box_spec(paper, "mission.waypoints", 1.0, 2.0)


def test_the_closed_form_route_brackets_the_exact_ends(wide: dict) -> None:
    b = wide["result"]
    for reading, end in (("literal", math.sqrt(176)), ("structural", 2.36)):
        e = _entry(b, EQ33, reading)
        assert e["route"] == "closed_form" and e["verdict"] == "fails"
        (held,) = e["claim_holds_on"]
        assert held[0] == 1.0 and held[1] < end
        assert e["fails_on"][-1][1] == 20.0 and all(a > end for a, _ in e["fails_on"])
        assert e["refuted_at"] > end
        # nothing is claimed across the end: it lies in the undecided stretch
        assert not any(a <= end <= c for a, c in [*e["claim_holds_on"], *e["fails_on"]])


def test_a_condition_with_no_route_is_claimed_only_at_its_probes(wide: dict) -> None:
    b = wide["result"]
    e = _entry(b, R3, "structural")
    assert e["route"] == NONE and e["verdict"] != "holds"
    assert all(a == c for a, c in e["claim_holds_on"])  # points: the values checked
    probed = {v for v, _ in b.probes}
    assert {a for a, _ in e["claim_holds_on"]} <= probed


def test_the_monotone_route_proves_a_box_from_its_upper_end(paper) -> None:  # noqa: ANN001
    # (7) is a statement about the nominal map: one check at the upper end proves [0, 30]
    b = box_check(paper, Box(W, 0.0, 30.0), conditions=[P1])
    assert [v for v, _ in b.probes] == [30.0]
    for e in b.entries:
        assert e["route"] == MONOTONE and e["verdict"] == "holds" and e["holds_on"] == [[0.0, 30.0]]
    assert recheck_box_document(box_document(b)).exit_code == 0
    for v in (0.0, 11.3, 29.9):  # values inside, checked on their own
        cl = run_checklist(paper.replace(W, v), ("structural",), fixes=False, conditions=[P1])
        assert cl.condition(P1).readings["structural"].verdict == "holds"


def test_a_one_value_box_is_that_values_check(paper) -> None:  # noqa: ANN001
    b = box_check(paper, Box(W, 2.0, 2.0), conditions=[R3])
    cl = run_checklist(paper, fixes=False, conditions=[R3])
    for e in b.entries:
        assert e["route"] == "point"
        res = cl.condition(e["condition"]).readings[e["reading"]]
        assert e["verdict"] == res.verdict


def test_the_document_validates_and_rechecks(wide: dict, tmp_path: Path) -> None:
    BoxDocument.model_validate(wide["doc"])
    f = tmp_path / "box.json"
    f.write_text(json.dumps(wide["doc"]))
    rep = recheck_path(f)
    assert rep.exit_code == 0, rep.render()
    assert sum(x.condition.startswith("box probe") for x in rep.lines) == len(wide["result"].probes)


# --------------------------------------------------------------------------- property tests


def _grid(lo: float, hi: float, t: float) -> float:
    """The value at t in [lo, hi] that a design file may hold (0 or at least 2^-256)."""
    from rnmpc_verify.design import MIN_MAGNITUDE

    v = lo + (hi - lo) * t
    return max(v, MIN_MAGNITUDE) if 0 < v < MIN_MAGNITUDE else v


@settings(max_examples=10)
@given(  # boxes about the two exact ends (2.36 and 13.27 m/s), so that many straddle one
    lo=st.integers(0, 112).map(lambda k: k / 8),
    width=st.integers(0, 112).map(lambda k: k / 8),
    ts=st.lists(st.floats(0, 1), min_size=1, max_size=2),
)
def test_property_a_box_that_holds_holds_at_every_sampled_value(
    paper,  # noqa: ANN001
    lo: float,
    width: float,
    ts: list[float],
) -> None:
    """Property: every value drawn in a sub-box where a claim holds (fails) is checked, on its own,
    to hold (fail); a box that holds as a whole holds at every value drawn in it."""
    hi = lo + width
    b = box_check(paper, Box(W, lo, hi), conditions=[EQ33], bisections=2)
    for e in b.entries:
        whole = e["verdict"] == "holds"
        assert whole == (e["holds_on"] == [[lo, hi]])
        for pieces, want in ((e["claim_holds_on"], "holds"), (e["fails_on"], "fails")):
            for a, c in pieces:
                for t in ts:
                    v = _grid(a, c, t)
                    cl = run_checklist(
                        paper.replace(W, v), (e["reading"],), fixes=False, conditions=[e["condition"]]
                    )
                    got = cl.condition(e["condition"]).readings[e["reading"]].claim_verdict
                    assert got == want, (v, e)


@settings(max_examples=10)
@given(lo=st.integers(0, 112).map(lambda k: k / 8), width=st.integers(1, 112).map(lambda k: k / 8))
def test_property_a_refutations_value_checked_on_its_own_fails(paper, lo: float, width: float) -> None:  # noqa: ANN001
    """Property: the parameter value of a refutation, checked on its own, fails."""
    b = box_check(paper, Box(W, lo, lo + width), conditions=[EQ33], bisections=2)
    for e in b.entries:
        if e["refuted_at"] is None:
            assert e["verdict"] != "fails"
            continue
        assert lo <= e["refuted_at"] <= lo + width
        cl = run_checklist(paper.replace(W, e["refuted_at"]), (e["reading"],), fixes=False, conditions=[EQ33])
        assert cl.condition(e["condition"]).readings[e["reading"]].claim_verdict == "fails"


# --------------------------------------------------------------------------- the derivation


@dataclass(frozen=True)
class _Spec:
    id: str
    depends_on: tuple[str, ...] = ()


def _derive(routes: dict, verdicts: dict, specs=()) -> dict:  # noqa: ANN001
    specs = specs or [_Spec(k[0]) for k in routes]
    return {(e["condition"], e["reading"]): e for e in derive(specs, routes, W, 1.0, 3.0, verdicts)}


MONO = Route(MONOTONE, ("test",))


def test_monotone_holds_at_the_upper_end_covers_the_box() -> None:
    got = _derive({("a", "s"): MONO}, {3.0: {("a", "s"): "holds"}})
    e = got["a", "s"]
    assert e["verdict"] == "holds" and e["holds_on"] == [[1.0, 3.0]]


def test_monotone_splits_at_the_probes() -> None:
    v = {1.0: {("a", "s"): "holds"}, 2.0: {("a", "s"): "inconclusive"}, 2.5: {("a", "s"): "fails"}}
    v[3.0] = {("a", "s"): "inconclusive"}
    e = _derive({("a", "s"): MONO}, v)["a", "s"]
    assert e["verdict"] == "fails" and e["refuted_at"] == 2.5
    assert e["claim_holds_on"] == [[1.0, 1.0]] and e["fails_on"] == [[2.5, 3.0]]


def test_monotone_contradicted_by_its_verdicts_claims_nothing() -> None:
    # holds above a refutation: the declaration cannot be right, so no sub-box comes from it
    v = {1.0: {("a", "s"): "fails"}, 3.0: {("a", "s"): "holds"}}
    e = _derive({("a", "s"): MONO}, v)["a", "s"]
    assert e["claim_holds_on"] == [] and e["fails_on"] == [[1.0, 1.0]]
    assert "not used" in e["route_notes"][-1]


def test_a_premise_narrows_where_its_dependent_holds() -> None:
    specs = [_Spec("p"), _Spec("a", ("p",))]
    v = {2.0: {("p", "s"): "holds", ("a", "s"): "holds"}, 3.0: {("p", "s"): "fails", ("a", "s"): "holds"}}
    got = _derive({("p", "s"): MONO, ("a", "s"): MONO}, v, specs)
    assert got["a", "s"]["claim"] == "holds" and got["a", "s"]["verdict"] == "not established"
    assert got["a", "s"]["holds_on"] == [[1.0, 2.0]]
    assert got["p", "s"]["fails_on"] == [[3.0, 3.0]]


def test_rates_that_fall_are_not_certified(paper) -> None:  # noqa: ANN001
    w = sp.Symbol("w_bar", positive=True)
    from rnmpc_verify.theory.common import W_MAX

    falling = Monotone(W, "test", lambda d, s: (Rate("falls", 3 - s),))
    ok, lines = certify_rates(falling, paper, sp.Rational(1), sp.Rational(2))
    assert not ok and "not proved" in lines[0]
    rising = Monotone(W, "test", lambda d, s: (Rate("rises", s**2),))
    assert certify_rates(rising, paper, sp.Rational(1), sp.Rational(2))[0]
    assert not certify_rates(rising, paper, sp.Rational(-1), sp.Rational(2))[0]
    assert W_MAX.name == w.name


def test_path_following_routes_need_the_files_ingredients_and_corridor() -> None:
    from rnmpc_verify.design import load_design

    d = load_design(str(REPAIRED))
    for c in registry.conditions("path_following"):
        r = route_of(c, d, "structural", W, 1.0, 2.0)
        assert r.kind == MONOTONE, (c.id, r.notes)
    raw = copy.deepcopy(d.raw)
    del raw["formulation"]["corridor"]
    from rnmpc_verify.design import design_from_dict

    bare = design_from_dict(raw, source="test")
    rf = registry.get("pathfollow.recursive_feasibility")
    r = route_of(rf, bare, "structural", W, 1.0, 2.0)
    assert r.kind == NONE and "corridor" in r.notes[0]
    # v_max's rate w / sqrt(u^2 + w^2) is not proved > 0 at w = 0: the terrain has no route there
    terrain = registry.get("pathfollow.terrain_clearance")
    assert route_of(terrain, d, "structural", W, 0.0, 2.0).kind == NONE


# --------------------------------------------------------------------------- hostile documents


def _forge(doc: dict, edit) -> int:  # noqa: ANN001
    bad = copy.deepcopy(doc)
    edit(bad)
    return recheck_box_document(bad).exit_code


def _doc_entry(d: dict, cid: str, reading: str) -> dict:
    return next(e for e in d["conditions"] if e["condition"] == cid and e["reading"] == reading)


def test_a_widened_or_relabelled_claim_is_rejected(small: dict) -> None:
    assert [v for v, _ in small["result"].probes] == [2.0]
    assert recheck_box_document(small["doc"]).exit_code == 0

    def widen(d: dict) -> None:  # no route: only its probe is claimed
        _doc_entry(d, R3, "structural")["claim_holds_on"] = [[1.0, 2.0]]

    def relabel(d: dict) -> None:  # refuted at 2
        e = _doc_entry(d, R3, "literal")
        e["verdict"], e["claim"], e["holds_on"], e["fails_on"] = "holds", "holds", [[1.0, 2.0]], []

    def route(d: dict) -> None:  # a condition with no route claimed monotone
        _doc_entry(d, R3, "structural")["route"] = "monotone"

    def drop(d: dict) -> None:
        d["conditions"].pop()

    for edit in (widen, relabel, route, drop):
        assert _forge(small["doc"], edit) == 1, edit.__name__


def test_probes_that_do_not_bind_are_rejected(small: dict) -> None:
    def no_upper_end(d: dict) -> None:
        d["hi"] = 2.5  # the box claimed past its one probe

    def moved(d: dict) -> None:  # a check presented as another value's
        d["probes"][0]["value"] = 1.5
        d["hi"] = 1.5

    def outside(d: dict) -> None:
        d["hi"] = 1.9

    def nested(d: dict) -> None:  # the refuted claim inside the probe rewritten as holding
        for c in d["probes"][0]["check"]["conditions"]:
            if c["id"] == R3:
                for rd in c["readings"].values():
                    rd["verdict"] = rd["claim"] = "holds"

    def design(d: dict) -> None:
        d["design_file"]["limits"]["surge_max"] = 19.0

    for edit in (no_upper_end, moved, outside, nested, design):
        assert _forge(small["doc"], edit) == 1, edit.__name__


def test_malformed_box_documents_are_refused_before_work(small: dict, tmp_path: Path) -> None:
    for edit in (
        lambda d: d.update(lo=30.0),  # lo > hi
        lambda d: d.update(key="mpc.dt"),
        lambda d: d.update(hi=-1.0, lo=-2.0),
        lambda d: d.update(scope=[R3]),  # not closed under depends_on
        lambda d: d.update(extra=1),
        lambda d: d["conditions"][0].update(verdict="holds everywhere"),
        # numbers as strings: the kernel reads the JSON, so they are refused, not converted
        lambda d: d["probes"][0].update(value=str(d["probes"][0]["value"])),
        lambda d: d.update(lo=str(d["lo"])),
        lambda d: d["conditions"][0].update(holds_on=[[str(a), b] for a, b in d["conditions"][0]["holds_on"]]),
        lambda d: d["conditions"][0].update(refuted_at=True),
    ):
        bad = copy.deepcopy(small["doc"])
        edit(bad)
        with pytest.raises(CertificateError):
            recheck_box_document(bad)
    deep: object = 0
    for _ in range(900):
        deep = [deep]
    bad = copy.deepcopy(small["doc"])
    bad["conditions"][0]["route_notes"] = deep
    with pytest.raises(CertificateError):
        recheck_box_document(bad)
    f = tmp_path / "b.json"
    f.write_text(json.dumps({**small["doc"], "extra": 1}))
    rc, _, err = _cli("recheck", str(f))
    assert rc == 2 and len(err.strip().splitlines()) == 1


# --------------------------------------------------------------------------- the CLI


def _cli(*args: str) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    rc = main(list(args), out=out, err=err)
    return rc, out.getvalue(), err.getvalue()


def test_cli_bad_boxes_are_one_line_exit_2() -> None:
    for box in (
        "limits.heave_max",
        "limits.heave_max=2:1",
        "limits.heave_max=nan:2",
        "limits.heave_max=1:inf",
        "limits.nothing=1:2",
        "limits.heave_max=-1:2",
        "mission.waypoints=1:2",
    ):
        rc, _, err = _cli("check", "tase2024", "--box", box)
        assert rc == 2 and len(err.strip().splitlines()) == 1 and "Traceback" not in err, (box, err)
    rc, _, err = _cli("check", "tase2024", "--box", "limits.heave_max=1:2", "--box", "limits.heave_max=2:3")
    assert rc == 2 and len(err.strip().splitlines()) == 1


def test_the_text_names_each_verdict_and_the_refuting_value(small: dict) -> None:
    from rnmpc_verify.report.box import render_box

    text = render_box(small["doc"])
    assert "eq33.horizon[structural]: holds over the box (route closed_form)" in text
    assert "property1.lipschitz[literal]: holds over the box (route monotone)" in text
    assert "remark3.tightened_sets[literal]: fails over the box (route none)" in text
    assert "refuted at limits.heave_max = 2: X_i is empty" in text
    # the argued step of the monotone route is named beside the verdict that uses it, and counted
    head = "property1.lipschitz[literal]: holds over the box (route monotone)\n"
    after = text.split(head, 1)[1].splitlines()[0]
    assert after.startswith("  rests on the condition's declared monotone argument") and "not machine-checked" in after
    assert "(2 of them through a declared monotone argument)" in text


@pytest.mark.slow
def test_cli_prints_what_the_api_returns(paper) -> None:  # noqa: ANN001
    rc, out, _ = _cli("check", "tase2024", "--box", "limits.heave_max=1:2", "--format", "json")
    doc = json.loads(out)
    b = box_check(paper, Box(W, 1.0, 2.0))
    assert rc == b.exit_code == 1
    assert doc["conditions"] == json.loads(json.dumps(box_document(b)))["conditions"]
    assert _entry(b, EQ33, "structural")["verdict"] == "holds"
    rc, text, _ = _cli("check", "tase2024", "--box", "limits.heave_max=1:2")
    assert "eq33.horizon[structural]: holds over the box (route closed_form)" in text


@pytest.mark.slow
def test_repaired_iss_holds_over_a_box_and_at_a_value_inside() -> None:
    # route monotone: one check at the upper end; a value inside, checked on its own, holds too
    from rnmpc_verify.design import load_design

    d = load_design(str(REPAIRED))
    iss = "pathfollow.iss"
    b = box_check(d, Box(W, 1.0, 2.0), conditions=[iss])
    assert [v for v, _ in b.probes] == [2.0]
    assert all(e["verdict"] == "holds" and e["route"] == MONOTONE for e in b.entries), b.entries
    assert recheck_box_document(box_document(b)).exit_code == 0
    cl = run_checklist(d.replace(W, 1.37), ("structural",), fixes=False, conditions=[iss])
    assert cl.condition(iss).readings["structural"].verdict == "holds"
