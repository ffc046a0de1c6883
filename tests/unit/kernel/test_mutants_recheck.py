"""``recheck`` (``kernel.recheck``) line by line on a check document of the paper preset: the honest
document's every line is verified with the reason the kernel proved, and each edit a writer
could make (a verdict, a value, a name, a bound, a point, the design, the order) rejects the
line it touches, with the reason, or is refused as malformed (exit 2). Written to kill
mutmut's mutants of recheck.py (``.ci/mutation kernel``).

The document checks two for-all conditions (a certificate, counterexamples, a problem left open)
and the closed forms they rest on (``run_checklist(conditions=...)``), and is re-checked in that
scope. It is computed once per process (a module-level cache, not a fixture: mutmut forks each
mutant from a process that already ran these tests, so the check is paid once; re-checking a
copy takes a twentieth of a second).
"""

from __future__ import annotations

import copy
import json
import math
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import pytest
import sympy as sp

from rnmpc_verify.errors import CertificateError
from rnmpc_verify.kernel import recheck
from rnmpc_verify.kernel.certs import Work
from rnmpc_verify.kernel.claims import Claim
from rnmpc_verify.kernel.expr import LimitError
from rnmpc_verify.kernel.recheck import (
    REJECTED,
    UNVERIFIED,
    VERIFIED,
    Line,
    RecheckReport,
    Rejected,
    recheck_check_document,
    recheck_path,
    verify_evidence,
)

_HONEST: dict[str, Any] = {}

TI, A2, R3, L1, P1 = (
    "terminal.input_admissible",
    "assumption2.terminal_region",
    "remark3.tightened_sets",
    "lemma1.prediction_error",
    "property1.lipschitz",
)
SCOPE = frozenset({TI, A2, R3, L1, P1})
L2 = "lemma2.cost_bounds"


def honest() -> dict[str, Any]:
    if not _HONEST:
        from rnmpc_verify.certify.checklist import run_checklist
        from rnmpc_verify.design import load_preset

        doc = run_checklist(load_preset(), fixes=False, conditions=[A2, TI]).to_json()
        _HONEST["doc"] = json.loads(json.dumps(doc, allow_nan=False))
    return copy.deepcopy(_HONEST["doc"])


def cond(d: dict, cid: str) -> dict:
    return next(c for c in d["conditions"] if c["id"] == cid)


def reading(d: dict, cid: str, r: str) -> dict:
    return cond(d, cid)["readings"][r]


def entries(d: dict, cid: str, r: str) -> list[dict]:
    ev = reading(d, cid, r)["evidence"]
    return ev["engines"]["problems"] if ev["kind"] == "closed_form" else ev["problems"]


def first(d: dict, cid: str, r: str, status: str) -> dict:
    return next(p for p in entries(d, cid, r) if p["status"] == status)


def rehash(d: dict) -> None:
    from rnmpc_verify.documents.serial import sha256_of

    d["design_sha256"] = sha256_of(d["design_file"])


def run(d: Any) -> RecheckReport:
    return recheck_check_document(d, scope=SCOPE)


def line(rep: RecheckReport, cid: str, r: str = "-") -> Line:
    hits = [x for x in rep.lines if x.condition == cid and x.reading == r]
    assert len(hits) == 1, rep.render()
    return hits[0]


def rejected(rep: RecheckReport) -> list[Line]:
    return [x for x in rep.lines if x.status == REJECTED]


def only_rejected(rep: RecheckReport, cid: str, r: str) -> str:
    """The message of the one rejected line, which is (cid, r)."""
    bad = rejected(rep)
    assert [(x.condition, x.reading) for x in bad] == [(cid, r)], rep.render()
    assert rep.exit_code == 1
    return bad[0].message


# --------------------------------------------------------------------------- the honest document


def test_the_honest_document_rechecks_line_by_line() -> None:
    rep = run(honest())
    assert rep.exit_code == 0 and rep.notes == ()
    assert len(rep.lines) == 10 and all(x.status == VERIFIED for x in rep.lines)
    assert line(rep, R3, "literal") == Line(
        R3, "literal", VERIFIED, "closed form", "fails: a margin term: exact value < 0"
    )
    assert line(rep, R3, "structural") == Line(
        R3, "structural", VERIFIED, "closed form", "holds: every exact term > 0 (8 terms)"
    )
    assert line(rep, TI, "literal") == Line(
        TI,
        "literal",
        VERIFIED,
        "3 for-all problem(s)",
        "fails: certified 2, refuted 1 (every certificate and counterexample re-checked)",
    )
    assert line(rep, A2, "structural").message == (
        "holds: certified 4 (every certificate and counterexample re-checked)"
    )
    # a closed form whose engines left a problem open: settled by its exact margin
    assert line(rep, "property1.lipschitz", "literal").message == (
        "holds: every exact term > 0 (1 terms); engines: inconclusive 1 (every certificate and "
        "counterexample re-checked)"
    )
    assert line(rep, A2, "literal").message == (
        "fails: certified 2, refuted 2 (every certificate and counterexample re-checked)"
    )
    text = rep.render()
    assert text.endswith("10 of 10 claims bound and verified, 0 rejected\n")
    assert f"verified   {R3}[literal]: rebuilt closed form; fails: a margin term: exact value < 0\n" in text
    # the whole registry is not this document's: out of scope it is rejected
    full = recheck_check_document(honest())
    assert full.exit_code == 1 and full.lines[-1].condition == "conditions"


def test_render_and_exit_code() -> None:
    a = Line("c", "r", VERIFIED, "closed form", "ok")
    b = Line("d", "r", REJECTED, "closed form", "no")
    u = Line("e", "r", UNVERIFIED, "closed form", "?")
    assert RecheckReport((a,)).exit_code == 0
    assert RecheckReport((a, b)).exit_code == 1
    assert RecheckReport((a, u)).exit_code == 1
    assert RecheckReport(()).exit_code == 1  # nothing bound is nothing verified
    assert RecheckReport((a, b, u), ("a note",)).render() == (
        "verified   c[r]: rebuilt closed form; ok\n"
        "rejected   d[r]: rebuilt closed form; no\n"
        "unverified e[r]: rebuilt closed form; ?\n"
        "a note\n"
        "1 of 3 claims bound and verified, 1 rejected\n"
    )


# --------------------------------------------------------------------------- malformed documents


@pytest.mark.parametrize(
    "edit, error, message",
    [
        (lambda d: [], CertificateError, r"^a check document is a JSON object$"),
        (
            lambda d: {k: v for k, v in d.items() if k != "conditions"},
            CertificateError,
            r"^not a check document",
        ),
        (
            lambda d: {k: v for k, v in d.items() if k != "schema_version"},
            CertificateError,
            r"^not a check document",
        ),
        (lambda d: {**d, "schema_version": "1"}, CertificateError, r"^schema_version '1': this rnmpc-verify"),
        (
            lambda d: {**d, "design": {**d["design"], "source": "a'b"}},
            CertificateError,
            r"^design\.source: a preset name",
        ),
        (
            lambda d: {**d, "design": {**d["design"], "source": "x" * 513}},
            CertificateError,
            r"^design\.source: ",
        ),
        (lambda d: {**d, "design": {**d["design"], "source": 3}}, CertificateError, r"^design\.source"),
        (
            lambda d: {**d, "readings": []},
            CertificateError,
            r"^readings: a non-empty list of distinct readings",
        ),
        (lambda d: {**d, "readings": ["literal", "literal"]}, CertificateError, r"^readings: "),
        (lambda d: {**d, "readings": ["literal", "novel"]}, CertificateError, r"^readings: "),
        (
            lambda d: {**d, "design_file": {**d["design_file"], "mpc": {"horizon": "x"}}},
            CertificateError,
            r"^design_file: ",
        ),
    ],
)
def test_a_malformed_document_is_refused_in_one_line(edit: Any, error: type, message: str) -> None:
    with pytest.raises(error, match=message):
        run(edit(honest()))


def test_nesting_and_expression_limits_before_any_rebuilding() -> None:
    d = honest()
    deep: Any = 0
    for _ in range(300):
        deep = [deep]
    reading(d, R3, "literal")["evidence"]["deep"] = deep
    with pytest.raises(LimitError, match=r"^the document is nested deeper than"):
        run(d)
    d = honest()
    p = first(d, A2, "structural", "certified")["evidence"]["problem"]
    p["variables"] = p["variables"] * 22  # 66 > 64
    with pytest.raises(LimitError, match=r"\.problem\.variables: a list of at most 64 expressions$"):
        run(d)
    d = honest()
    first(d, A2, "structural", "certified")["evidence"]["problem"]["box"] = [
        ["Integer(0)", "Integer(1)"]
    ] * 65
    with pytest.raises(LimitError, match=r"\.problem\.box: a list of at most 64 intervals$"):
        run(d)
    d = honest()
    first(d, A2, "structural", "certified")["evidence"]["problem"]["box"][0] = ["Integer(0)"]
    with pytest.raises(CertificateError, match=r"\.problem\.box\[0\]: an interval is \[lo, hi\]$"):
        run(d)
    d = honest()
    first(d, A2, "structural", "certified")["evidence"]["problem"] = "x"
    with pytest.raises(CertificateError, match=r"\.problem: a problem is an object$"):
        run(d)
    d = honest()
    first(d, A2, "structural", "certified")["evidence"]["problem"]["box"][0][1] = "x"
    with pytest.raises(
        CertificateError,
        match=r"conditions\[3\]\.readings\.structural\.evidence\.problems\[0\]\.evidence\.problem\.box\[0\]: "
        r"unknown name 'x'",
    ):
        run(d)
    d = honest()
    first(d, TI, "literal", "refuted")["evidence"]["point"]["e_x"] = "0.5"
    with pytest.raises(LimitError, match=r"evidence\.point\.e_x: '0\.5' is not a bounded rational"):
        run(d)
    d = honest()
    reading(d, P1, "literal")["evidence"]["engines"]["extra"] = 1
    with pytest.raises(
        CertificateError, match=r"^conditions\[0\]\.readings\.literal\.evidence\.engines: unknown keys$"
    ):
        run(d)


def test_the_stated_enclosure_work_is_bounded_before_any_leaf(monkeypatch: pytest.MonkeyPatch) -> None:
    from rnmpc_verify.kernel import certs

    d = honest()
    run(copy.deepcopy(d))
    monkeypatch.setattr(certs, "MAX_WORK", 10)
    with pytest.raises(
        LimitError,
        match=r"^the interval certificates state \d+ units of enclosure work .* over the limit of 10$",
    ):
        run(d)


def test_an_sos_block_is_bounded_in_the_prescan() -> None:
    d = honest()
    e = first(d, A2, "structural", "certified")
    e["evidence"] = {
        "kind": "certificate",
        "method": "sos",
        "problem": e["evidence"]["problem"],
        "sigma0": {"basis": [[0, 0, 0]] * 100},
        "multipliers": [{"basis": [[0, 0, 0]] * 100}],
    }
    with pytest.raises(LimitError, match=r"Gram matrices of sizes \[100, 100\] \(sum of size\^3 2000000\)"):
        run(d)


# --------------------------------------------------------------------------- the design


def test_the_design_hash_binds_the_file() -> None:
    d = honest()
    d["design_file"]["limits"]["heave_max"] *= 10
    rep = run(d)
    assert rep.lines == (
        Line("design", "-", REJECTED, "the design's sha256", "design_sha256 is not the hash of design_file"),
    )


def test_a_rehashed_edit_of_the_preset_is_not_the_preset() -> None:
    d = honest()
    d["design_file"]["limits"]["heave_max"] *= 10
    rehash(d)
    rep = run(d)
    assert rep.exit_code == 1
    src = [x for x in rep.lines if x.rebuilt == "design.source"]
    assert src == [
        Line(
            "design",
            "-",
            REJECTED,
            "design.source",
            "design.source says preset 'tase2024', but design_file is not that preset",
        )
    ]
    assert rep.notes == ()


def test_a_label_source_is_noted_not_verified() -> None:
    d = honest()
    d["design"]["source"] = "my/design.toml"
    rep = run(d)
    assert rejected(rep) == [] and rep.exit_code == 0
    assert rep.notes == (
        "design.source 'my/design.toml': the writer's label, not verified "
        "(the design itself is bound by design_sha256)",
    )
    d = honest()
    d["design"]["source"] = "preset:nosuch"
    rep = run(d)
    assert rep.notes[0].startswith("design.source 'preset:nosuch': the writer's label")
    d = honest()
    d["design"]["source"] = "tase2024"  # a preset name without its prefix is a label
    assert run(d).notes[0].startswith("design.source 'tase2024': the writer's label")


def test_the_normalised_design_must_be_the_rebuilt_one() -> None:
    d = honest()
    d["design"]["mpc"]["horizon"] = 8
    rep = run(d)
    assert line(rep, "design") == Line(
        "design", "-", REJECTED, "the design's normalised form", "design differs from the rebuilt claim"
    )


def test_another_toolkit_version_is_noted() -> None:
    from rnmpc_verify import __version__

    d = honest()
    d["toolkit_version"] = "0.0.1"
    rep = run(d)
    assert rep.exit_code == 0
    assert rep.notes == (
        f"written by version 0.0.1, re-checked by {__version__}: accepted only where its claims rebuild "
        "identically",
    )


# --------------------------------------------------------------------------- conditions and readings


def test_the_conditions_are_the_registrys_in_its_order() -> None:
    d = honest()
    d["conditions"][0], d["conditions"][1] = d["conditions"][1], d["conditions"][0]
    rep = run(d)
    assert rep.lines[-1] == Line(
        "conditions",
        "-",
        REJECTED,
        "5 conditions",
        "the document's conditions are not the registry's (order)",
    )
    d = honest()
    d["conditions"].pop(3)
    assert run(d).lines[-1].message == f"the document's conditions are not the registry's ({A2})"
    d = honest()
    extra = copy.deepcopy(d["conditions"][0])
    extra["id"] = "zz.extra"
    d["conditions"].append(extra)
    assert run(d).lines[-1].message == "the document's conditions are not the registry's (zz.extra)"


def test_a_conditions_readings_are_the_registrys() -> None:
    d = honest()
    del cond(d, R3)["readings"]["structural"]
    rep = run(d)
    assert rejected(rep)[0] == Line(
        R3, "-", REJECTED, "readings", "the condition's readings are not the registry's"
    )
    assert [x for x in rep.lines if x.condition == R3] == rejected(rep)[:1]
    # what rests on it is not verified
    assert line(rep, A2, "structural").status == REJECTED and rep.exit_code == 1


def test_one_reading_only() -> None:
    d = honest()
    d["readings"] = ["literal"]
    for c in d["conditions"]:
        c["readings"].pop("structural", None)
        c["no_design_can"] = c.get("no_design_can")
    d["terminal_parameters"].pop("structural")
    rep = run(d)
    assert all(x.reading == "literal" for x in rep.lines)
    assert len(rep.lines) == 5


@pytest.mark.parametrize("key", ["title", "equation", "statement", "depends_on"])
def test_the_spec_is_the_rebuilt_one(key: str) -> None:
    d = honest()
    cond(d, R3)[key] = ["x"] if key == "depends_on" else "edited"
    rep = run(d)
    bad = rejected(rep)
    assert [(x.condition, x.reading) for x in bad][:2] == [(R3, "literal"), (R3, "structural")]
    assert bad[0].message == f"{key} differs from the rebuilt claim"
    assert bad[0].rebuilt == "closed form"


def test_terminal_parameters_are_rebuilt() -> None:
    d = honest()
    d["terminal_parameters"]["literal"]["epsilon"] = 0.01
    rep = run(d)
    assert line(rep, "terminal_parameters", "literal") == Line(
        "terminal_parameters",
        "literal",
        REJECTED,
        "eps, eps_f (23)",
        "terminal_parameters differs from the rebuilt claim",
    )
    assert [x.condition for x in rejected(rep)] == ["terminal_parameters"]


def test_no_design_can_is_rebuilt() -> None:
    d = honest()
    cond(d, R3)["no_design_can"] = copy.deepcopy(cond(d, TI)["no_design_can"])
    rep = run(d)
    assert rejected(rep) == [
        Line(R3, "-", REJECTED, "no_design_can", "no_design_can differs from the rebuilt claim")
    ]
    d = honest()
    cond(d, TI)["no_design_can"] = None  # a claim no design can meet, said so by the rebuild
    assert rejected(run(d)) == [
        Line(TI, "-", REJECTED, "no_design_can", "no_design_can differs from the rebuilt claim")
    ]


# --------------------------------------------------------------------------- closed forms


@pytest.mark.parametrize(
    "key, value",
    [
        ("claim", "fails"),
        ("values", {}),
        ("margin", 5.0),
        ("margin_found", 5.0),
        ("margin_unit", "m"),
        ("margin_quantity", "q"),
        ("margin_relative_to", "values.N"),
        ("evidence", {"kind": "closed_form"}),
        ("derivation", {"x": "1"}),
        ("summary", "s"),
    ],
)
def test_a_closed_forms_result_is_the_rebuilt_one(key: str, value: Any) -> None:
    d = honest()
    reading(d, R3, "structural")[key] = value
    msg = only_rejected(run(d), R3, "structural")
    assert msg == f"{key} differs from the rebuilt claim"


def test_a_flipped_closed_form_verdict_is_rejected_by_its_dependencies_rule() -> None:
    d = honest()
    reading(d, R3, "structural")["verdict"] = "fails"
    msg = only_rejected(run(d), R3, "structural")
    assert (
        msg
        == "verdict (its dependencies applied) differs from the rebuilt claim: the rebuilt verdict is holds"
    )
    d = honest()
    reading(d, A2, "literal")["rests_on"] = []
    msg = only_rejected(run(d), A2, "literal")
    assert msg == "rests_on differs from the rebuilt claim: the rebuilt verdict is fails"
    d = honest()
    reading(d, A2, "literal")["verdict"] = "holds"
    assert only_rejected(run(d), A2, "literal") == (
        "verdict (its dependencies applied) differs from the rebuilt claim: the rebuilt verdict is fails"
    )


def test_a_premise_that_does_not_recheck_leaves_its_dependents_unverified() -> None:
    """remark3[structural] rejected: assumption2[structural], which rests on it, is not settled."""
    d = honest()
    reading(d, R3, "structural")["margin"] = 5.0
    rep = run(d)
    assert line(rep, R3, "structural").status == REJECTED
    x = line(rep, A2, "structural")
    assert x.status == UNVERIFIED and x.message == (
        "holds: certified 4 (every certificate and counterexample re-checked); its verdict is not "
        f"settled: it rests on {R3}, not re-checked"
    )
    assert line(rep, A2, "literal").status == VERIFIED  # rests on remark3[literal], which re-checks
    assert rep.exit_code == 1


# --------------------------------------------------------------------------- for-all claims


def test_problems_are_the_rebuilt_ones_in_number_name_and_status() -> None:
    d = honest()
    entries(d, TI, "literal").pop()
    assert only_rejected(run(d), TI, "literal") == "the evidence lists 2 problems; the claim has 3"
    d = honest()
    reading(d, TI, "literal")["evidence"]["problems"] = None
    assert only_rejected(run(d), TI, "literal") == "the evidence lists no problems; the claim has 3"
    d = honest()
    ps = entries(d, TI, "literal")
    ps[0], ps[1] = ps[1], ps[0]
    msg = only_rejected(run(d), TI, "literal")
    assert msg == (
        "problem 0 is named 'terminal.input_admissible[literal]: u <= u_bar'; "
        "the rebuilt claim is 'terminal.input_admissible[literal]: u >= u_under'"
    )
    d = honest()
    entries(d, TI, "literal")[1]["description"] = "other"
    assert only_rejected(run(d), TI, "literal").startswith("problem 1 is named ")
    d = honest()
    entries(d, TI, "literal")[1]["status"] = "refuted"
    assert only_rejected(run(d), TI, "literal") == (
        "problem 'terminal.input_admissible[literal]: u <= u_bar' says 'refuted'; "
        "its evidence proves certified"
    )


def test_a_problem_entry_is_an_object() -> None:
    d = honest()
    entries(d, TI, "literal")[1] = "certified"
    with pytest.raises(CertificateError):
        run(d)


def test_sup_bound_is_at_least_the_proved_bound() -> None:
    d = honest()
    e = first(d, TI, "literal", "certified")
    e["sup_bound"] = e["sup_bound"] - 1.0
    msg = only_rejected(run(d), TI, "literal")
    assert msg.startswith("problem 'terminal.input_admissible[literal]: u <= u_bar': sup_bound -20.91")
    assert "is not a number >= the proved bound -19.91" in msg
    for bad in ("x", None, True, float("nan")):
        d = honest()
        first(d, TI, "literal", "certified")["sup_bound"] = bad
        assert "is not a number >= the proved bound" in only_rejected(run(d), TI, "literal")


def test_a_larger_sup_bound_is_honest_but_changes_the_margin() -> None:
    d = honest()
    e = first(d, A2, "structural", "certified")
    e["sup_bound"] = e["sup_bound"] / 2  # larger (less negative): still proved, but the margin is min
    msg = only_rejected(run(d), A2, "structural")
    assert msg == "margin differs from the rebuilt claim"


def test_a_counterexamples_reported_value_is_its_own() -> None:
    d = honest()
    e = first(d, TI, "literal", "refuted")
    e["max_found"] *= 1 + 1e-9
    reading(d, TI, "literal")["margin"] = -e["max_found"]
    assert only_rejected(run(d), TI, "literal") == (
        "problem 'terminal.input_admissible[literal]: u >= u_under': max_found "
        f"{str(e['max_found'])[:40]} is not the counterexample's value"
    )
    # a few ulps below the exact value: the engine's float of it
    d = honest()
    e = first(d, TI, "literal", "refuted")
    e["max_found"] = e["max_found"] * (1 - 1e-13)
    reading(d, TI, "literal")["margin"] = -e["max_found"]
    reading(d, TI, "literal")["values"] = reading(d, TI, "literal")["values"]
    rep = run(d)
    assert all("max_found" not in x.message for x in rep.lines)
    for bad in ("0.1", None, True):
        d = honest()
        first(d, TI, "literal", "refuted")["max_found"] = bad
        assert "max_found" in only_rejected(run(d), TI, "literal")


def test_lhs_float_is_the_counterexamples_value() -> None:
    d = honest()
    e = first(d, TI, "literal", "refuted")["evidence"]
    honest_lhs = e["lhs_float"]
    e["lhs_float"] = 5.0
    assert only_rejected(run(d), TI, "literal") == (
        "problem 'terminal.input_admissible[literal]: u >= u_under': "
        "lhs_float is not the counterexample's value"
    )
    for ok in (honest_lhs * (1 + 1e-13), honest_lhs * (1 - 1e-13)):
        d = honest()
        first(d, TI, "literal", "refuted")["evidence"]["lhs_float"] = ok
        assert run(d).exit_code == 0
    for bad in (float("inf"), "0.08", None, honest_lhs * (1 + 1e-11), honest_lhs * (1 - 1e-11)):
        d = honest()
        first(d, TI, "literal", "refuted")["evidence"]["lhs_float"] = bad
        assert "lhs_float" in only_rejected(run(d), TI, "literal")


def test_the_evidence_kind_is_what_the_problems_prove() -> None:
    d = honest()
    reading(d, TI, "literal")["evidence"]["kind"] = "certificate"
    assert only_rejected(run(d), TI, "literal") == "evidence kind 'certificate'; the problems prove fails"
    d = honest()
    reading(d, A2, "structural")["evidence"]["kind"] = "sampled"
    assert only_rejected(run(d), A2, "structural") == "evidence kind 'sampled'; the problems prove holds"


def test_an_embedded_problem_is_the_rebuilt_claim() -> None:
    d = honest()
    e = first(d, A2, "structural", "certified")
    e["evidence"]["problem"]["box"][0] = ["Rational(-1, 1000)", "Rational(1, 1000)"]
    msg = only_rejected(run(d), A2, "structural")
    assert msg == f"problem {e['name']!r}: the embedded problem is not the rebuilt claim"
    # name and description of the embedded problem are the entry's, not compared there
    d = honest()
    first(d, A2, "structural", "certified")["evidence"]["problem"]["name"] = "other"
    assert run(d).exit_code == 0


def test_an_unprovable_certificate_is_rejected() -> None:
    d = honest()
    first(d, A2, "structural", "certified")["evidence"]["regions"] = [{"fixed": None, "tree": "c0"}]
    msg = only_rejected(run(d), A2, "structural")
    assert msg.endswith(".evidence.regions[0]: leaf '' (c0) does not re-check")
    assert msg.startswith(
        "problem 'assumption2.terminal_region[structural, theta_l=atan(1/17)]: Phi in X, +theta <= pi/4': "
        "conditions[3]"
    )


def test_an_unknown_method_or_kind_is_malformed() -> None:
    d = honest()
    first(d, A2, "structural", "certified")["evidence"]["method"] = "magic"
    with pytest.raises(CertificateError, match=r"no evidence of kind 'certificate' and method 'magic'$"):
        run(d)
    d = honest()
    first(d, A2, "structural", "certified")["evidence"]["kind"] = "proof"
    with pytest.raises(CertificateError):
        run(d)


def test_a_certified_problem_needs_a_bound_and_a_refuted_one_a_value() -> None:
    d = honest()
    e = first(d, TI, "literal", "refuted")
    e["status"] = "certified"
    msg = only_rejected(run(d), TI, "literal")
    assert msg.endswith("says 'certified'; its evidence proves refuted")


def test_a_sampled_point_that_refutes_its_problem() -> None:
    """A counterexample relabelled 'sampled' (left inconclusive) whose point refutes the claim."""
    d = honest()
    e = first(d, TI, "literal", "refuted")
    e["status"] = "inconclusive"
    e["evidence"]["kind"] = "sampled"
    msg = only_rejected(run(d), TI, "literal")
    assert msg == (
        "problem 'terminal.input_admissible[literal]: u >= u_under' is left inconclusive, but its own "
        "evidence's point is a counterexample: the claim fails"
    )


def test_a_problem_left_open_whose_twin_is_refuted() -> None:
    """The structural reading states the same u >= u_under problem: leaving it open there while the
    literal reading refutes it is a claim that fails, not an open one."""
    d = honest()
    lit = first(d, TI, "literal", "refuted")
    st = first(d, TI, "structural", "refuted")
    if st["evidence"]["problem"] != lit["evidence"]["problem"] and {
        k: v for k, v in st["evidence"]["problem"].items() if k not in ("name", "description")
    } != {k: v for k, v in lit["evidence"]["problem"].items() if k not in ("name", "description")}:
        # the readings state different statements: make the literal one's twin of the structural
        pytest.skip("no twin statement in this preset")
    st["status"] = "inconclusive"
    st["evidence"] = {"kind": "sampled", "method": "falsification"}
    rep = run(d)
    assert line(rep, TI, "structural").status == REJECTED


# --------------------------------------------------------------------------- verify_evidence alone


x = sp.Symbol("x", real=True)


def _claim(f: Any, cons: tuple = ()) -> Claim:
    return Claim.of(
        SimpleNamespace(
            name="p", description="d", variables=(x,), box=((0, 1),), objective=f, constraints=cons
        )
    )


def test_verify_evidence_statuses() -> None:
    c = _claim(x - 2)
    cert = {
        "kind": "certificate",
        "method": "interval_bnb",
        "problem": c.json,
        "regions": [{"tree": "o"}],
    }
    status, v = verify_evidence(cert, c, "w")
    assert status == "certified" and v is not None and v.sup_bound == -1.0
    c = _claim(x - sp.Rational(1, 2))
    ce = {"kind": "counterexample", "problem": c.json, "point": {"x": "1"}}
    status, v = verify_evidence(ce, c, "w")
    assert status == "refuted" and v is not None and v.lhs is not None
    assert verify_evidence({"kind": "sampled"}, c, "w") == ("inconclusive", None)
    # a sampled point that is no counterexample (or one of another statement) proves nothing, and a
    # sampler's evidence has no point: refused as malformed
    other = _claim(x - sp.Rational(1, 4))
    for ev in (
        {"kind": "sampled", "problem": c.json, "point": {"x": "0"}},
        {"kind": "sampled", "problem": other.json, "point": {"x": "1"}},
    ):
        with pytest.raises(CertificateError, match=r"^w: unknown key 'point'"):
            verify_evidence(ev, c, "w")
    with pytest.raises(
        Rejected, match=r"^problem 'p' is left inconclusive, but its own evidence's point is a counterexample"
    ):
        verify_evidence({"kind": "sampled", "problem": c.json, "point": {"x": "1"}}, c, "w")
    with pytest.raises(CertificateError):  # unknown keys of a sampled point's evidence
        verify_evidence({"kind": "sampled", "problem": c.json, "point": {"x": "0"}, "extra": 1}, c, "w")


def test_verify_evidence_refusals() -> None:
    c = _claim(x - 2)
    for ev in ({"kind": "proof"}, [], None, {"kind": None}):
        with pytest.raises(
            CertificateError, match=r"^w: evidence kind must be certificate, counterexample or sampled$"
        ):
            verify_evidence(ev, c, "w")
    with pytest.raises(CertificateError, match=r"^w: a certificate carries its problem$"):
        verify_evidence({"kind": "certificate", "method": "interval_bnb"}, c, "w")
    with pytest.raises(CertificateError, match=r"^w: a counterexample carries its problem$"):
        verify_evidence({"kind": "counterexample", "point": {"x": "1"}}, c, "w")
    j = dict(c.json, objective="Add(Symbol('x', real=True), Integer(-3))")
    with pytest.raises(Rejected, match=r"^problem 'p': the embedded problem is not the rebuilt claim$"):
        verify_evidence(
            {"kind": "certificate", "method": "interval_bnb", "problem": j, "regions": []}, c, "w"
        )
    with pytest.raises(Rejected, match=r"^problem 'p': no regions$"):
        verify_evidence(
            {"kind": "certificate", "method": "interval_bnb", "problem": c.json, "regions": []}, c, "w"
        )
    with pytest.raises(CertificateError, match=r"^w\.method: no checker for 'None'$"):
        verify_evidence({"kind": "certificate", "problem": c.json}, c, "w")
    ce = {"kind": "counterexample", "problem": c.json, "point": {"x": "1"}}
    with pytest.raises(Rejected, match=r"^problem 'p': the objective is not certainly > 0 at the point$"):
        verify_evidence(ce, c, "w")


def test_verify_evidence_pays_from_the_given_work_and_stops_at_the_need() -> None:
    c = _claim(x - 2)
    cert = {
        "kind": "certificate",
        "method": "interval_bnb",
        "problem": c.json,
        "regions": [{"tree": "o"}],
    }
    w = Work(10**6)
    verify_evidence(cert, c, "w", need=-0.5, work=w)
    spent_need = 10**6 - w.left
    w = Work(10**6)
    verify_evidence(cert, c, "w", work=w)
    assert 0 < spent_need < 10**6 - w.left


def test_verify_evidence_sos() -> None:
    c = Claim.of(
        SimpleNamespace(
            name="p", description="d", variables=(x,), box=((-1, 1),), objective=x - 2, constraints=()
        )
    )
    ev = {
        "kind": "certificate",
        "method": "sos",
        "problem": c.json,
        "half_degree": 1,
        "sigma0": {"basis": [[0], [1]], "gram": [["1", "-1/2"], ["-1/2", "1"]]},
        "multipliers": [{"basis": [[0]], "gram": [["1"]]}],
    }
    status, v = verify_evidence(ev, c, "w")
    assert status == "certified" and v.ok and v.sup_bound == 0.0
    ev["sigma0"]["gram"][0][0] = "2"
    with pytest.raises(Rejected, match=r"^problem 'p': the identity fails"):
        verify_evidence(ev, c, "w")


# --------------------------------------------------------------------------- files


def test_recheck_path_reads_one_regular_file(tmp_path: Path) -> None:
    f = tmp_path / "doc.json"
    f.write_text(json.dumps(honest()))
    # read and re-checked against the whole registry: this document holds five conditions of it
    for p in (f, str(f)):
        rep = recheck_path(p)
        assert rep.exit_code == 1 and rep.lines[-1].message.startswith(
            "the document's conditions are not the registry's"
        )
    assert recheck.MAX_FILE_BYTES == 32 * 2**20
    f.write_text('{"a": 1, "a": 2}')
    with pytest.raises(CertificateError):
        recheck_path(f)


def test_recheck_path_reads_a_tolerance_document_as_one(tmp_path: Path) -> None:
    """A tolerance document goes to the tolerance re-check (which names its own missing field),
    not to the check document's."""
    from rnmpc_verify.documents.tolerance import KIND

    f = tmp_path / "tol.json"
    f.write_text(json.dumps({"kind": KIND}))
    with pytest.raises(CertificateError, match=r"^schema_version: Field required$"):
        recheck_path(f)


@pytest.mark.parametrize(
    ("version", "shown"), [("3", "'3'"), ("5", "'5'"), ("4 ", "'4 '"), ("3" * 40, "'" + "3" * 19)]
)
def test_an_older_schema_is_refused_with_what_to_do(version: object, shown: str) -> None:
    """A check document of another schema (3 wrote leaf paths, not trees) is refused in one
    line that names the version found, the one read and the command that writes it."""
    from rnmpc_verify.kernel.recheck import _validate

    with pytest.raises(CertificateError) as exc:
        _validate({"schema_version": version, "conditions": []})
    assert str(exc.value) == (
        f"schema_version {shown}: this rnmpc-verify re-checks check documents of schema 4; "
        "run `rnmpc-verify check --format json` again to write one"
    )


@pytest.mark.parametrize("version", [4, None, ["4"]])
def test_a_schema_version_that_is_no_string_is_the_models_to_refuse(version: object) -> None:
    """Only a string version is named as another schema; 4 (a number) is not "schema 4"."""
    from rnmpc_verify.kernel.recheck import _validate

    with pytest.raises(CertificateError, match=r"^schema_version: Input should be '4'$"):
        _validate({"schema_version": version, "conditions": []})


def test_values_near_an_enclosure() -> None:
    from flint import arb

    lo, hi = arb(1), arb(2)
    assert recheck._near(1.5, lo, hi)
    assert recheck._near(2.0 * (1 + 1e-13), lo, hi)
    assert not recheck._near(2.0 * (1 + 1e-13), lo, hi, above=False)
    assert recheck._near(1.0 * (1 - 1e-13), lo, hi, above=False)
    assert not recheck._near(1.0 * (1 - 1e-11), lo, hi)
    assert not recheck._near(2.0 * (1 + 1e-11), lo, hi)
    for bad in (math.inf, -math.inf, math.nan, True, "1.5", None, 10**400):
        assert not recheck._near(bad, lo, hi)
    assert recheck._number(3) == 3.0 and recheck._number(10**400) is None and recheck._number(False) is None
    assert recheck.VALUE_REL_TOL == 1e-12


def test_a_reading_with_no_condition_in_scope_gets_its_own_context() -> None:
    """lemma2 has no sampled reading: the sampled reading's terminal parameters are checked in a
    context of their own."""
    from rnmpc_verify.certify.checklist import run_checklist
    from rnmpc_verify.design import load_preset

    if "lemma2" not in _HONEST:
        doc = run_checklist(load_preset(), readings=("literal", "sampled"), fixes=False, conditions=[L2])
        _HONEST["lemma2"] = json.loads(json.dumps(doc.to_json(), allow_nan=False))
    d = copy.deepcopy(_HONEST["lemma2"])
    rep = recheck_check_document(d, scope=frozenset({L2}))
    assert rep.exit_code == 0 and [(x.condition, x.reading) for x in rep.lines] == [(L2, "literal")]
    d["terminal_parameters"]["sampled"]["epsilon"] = 0.5
    rep = recheck_check_document(d, scope=frozenset({L2}))
    assert rejected(rep) == [
        Line(
            "terminal_parameters",
            "sampled",
            REJECTED,
            "eps, eps_f (23)",
            "terminal_parameters differs from the rebuilt claim",
        )
    ]


def test_fixes_are_noted_as_advice() -> None:
    d = honest()
    reading(d, TI, "literal")["fix"] = [{"advice": "a"}, {"advice": "b"}]
    reading(d, R3, "literal")["fix"] = [{"advice": "c"}]
    rep = run(d)
    assert rep.exit_code == 0
    assert rep.notes == (
        "fixes: not verified (3 offered as advice; recheck rebuilds no fix: read them as suggestions)",
    )


def test_a_replaced_line_keeps_what_was_rebuilt_and_the_rest_is_still_checked() -> None:
    """A line made unverified or rejected by the dependency rule still says what was rebuilt, and
    the rule goes on to the claims after it."""
    d = honest()
    reading(d, R3, "structural")["margin"] = 5.0  # remark3[structural] rejected: assumption2 unsettled
    reading(d, TI, "literal")["verdict"] = "holds"  # a later claim's verdict flipped
    rep = run(d)
    assert line(rep, A2, "structural").status == UNVERIFIED
    assert line(rep, A2, "structural").rebuilt == "4 for-all problem(s)"
    x = line(rep, TI, "literal")
    assert x == Line(
        TI,
        "literal",
        REJECTED,
        "3 for-all problem(s)",
        "verdict (its dependencies applied) differs from the rebuilt claim: the rebuilt verdict is fails",
    )


def test_what_a_verdict_rests_on_is_said_premise_by_premise() -> None:
    """The line of a claim whose verdict differs from its own claim names each premise and its
    verdict (no document of the paper preset has one: none of its holding claims rests on a
    premise that fails)."""
    rests = [{"condition": "a.one", "verdict": "fails"}, {"condition": "b.two", "verdict": "inconclusive"}]
    assert recheck._rests(rests) == "rests on a.one (fails), b.two (inconclusive)"
    assert recheck._rests([]) == "rests on "


# --------------------------------------------------------------------------- embedded problems' texts


def _cert_problem(d: dict) -> dict:
    return first(d, A2, "structural", "certified")["evidence"]["problem"]


def test_an_embedded_problem_of_64_variables_or_intervals_is_read() -> None:
    """64 is within the limit (the statement then differs from the rebuilt claim: rejected, exit 1);
    65 is over it (exit 2)."""
    for key, item in (("variables", lambda p: p["variables"][0]), ("box", lambda p: p["box"][0])):
        d = honest()
        p = _cert_problem(d)
        p[key] = [item(p)] * 64
        assert only_rejected(run(d), A2, "structural").endswith(
            "the embedded problem is not the rebuilt claim"
        )
        d = honest()
        p = _cert_problem(d)
        p[key] = [item(p)] * 65
        with pytest.raises(LimitError, match=rf"\.problem\.{key}: a list of at most 64 "):
            run(d)


@pytest.mark.parametrize(
    "edit, field",
    [
        (lambda p: p["variables"].__setitem__(0, "x"), r"problem\.variables\[0\]"),
        (lambda p: p["constraints"].__setitem__(0, "x"), r"problem\.constraints\[0\]"),
        (lambda p: p.__setitem__("objective", "x"), r"problem\.objective"),
        (lambda p: p["box"][0].__setitem__(0, "x"), r"problem\.box\[0\]"),
        (lambda p: p["box"][0].__setitem__(1, "x"), r"problem\.box\[0\]"),
    ],
)
def test_a_malformed_embedded_expression_names_its_field(edit: Any, field: str) -> None:
    d = honest()
    edit(_cert_problem(d))
    with pytest.raises(
        CertificateError,
        match=rf"^conditions\[3\]\.readings\.structural\.evidence\.problems\[0\]\.evidence\.{field}: "
        r"unknown name 'x'$",
    ):
        run(d)


def test_long_values_are_shown_to_their_stated_lengths() -> None:
    d = honest()
    d["design"]["source"] = "a" * 100
    assert run(d).notes[0].startswith(f"design.source {'a' * 80!r}: the writer's label")
    d = honest()
    first(d, TI, "literal", "certified")["sup_bound"] = "9" * 50
    msg = only_rejected(run(d), TI, "literal")
    assert f"sup_bound {'9' * 40} is not a number" in msg
    d = honest()
    first(d, TI, "literal", "refuted")["max_found"] = "9" * 50
    assert f"max_found {'9' * 40} is not the counterexample's value" in only_rejected(run(d), TI, "literal")
    d = honest()
    reading(d, TI, "literal")["evidence"]["kind"] = "k" * 30
    assert only_rejected(run(d), TI, "literal") == f"evidence kind {'k' * 20!r}; the problems prove fails"


def test_a_problem_entry_that_is_no_object_is_named() -> None:
    d = honest()
    entries(d, TI, "literal")[1] = "certified"
    with pytest.raises(CertificateError, match=r"evidence\.problems\[1\]: a problem entry is an object$"):
        run(d)


def test_max_found_may_not_exceed_the_counterexamples_value() -> None:
    """max_found is the proved value rounded down: a few ulps above the enclosure's top is not it
    (lhs_float, rounded to nearest, may be)."""
    d = honest()
    e = first(d, TI, "literal", "refuted")
    e["max_found"] = e["max_found"] * (1 + 1e-13)
    reading(d, TI, "literal")["margin"] = -e["max_found"]
    assert "max_found" in only_rejected(run(d), TI, "literal")


def test_a_long_label_source_is_shown_to_80_characters() -> None:
    line, note = recheck._check_source("a" * 100, "")
    assert line is None
    assert note == (
        f"design.source {'a' * 80!r}: the writer's label, not verified "
        "(the design itself is bound by design_sha256)"
    )


def test_a_document_nested_exactly_to_the_limit_is_read_on() -> None:
    """Nesting at MAX_JSON_DEPTH (64) is allowed: the next refusal is the missing conditions,
    with its whole text; one level deeper is the limit."""
    from rnmpc_verify.documents.files import MAX_JSON_DEPTH

    def nested(depth: int) -> dict:
        doc: dict = {}
        for _ in range(depth - 1):
            doc = {"a": doc}
        return doc

    with pytest.raises(CertificateError) as info:
        recheck._validate(nested(MAX_JSON_DEPTH))
    assert str(info.value) == (
        "not a check document (rnmpc-verify check --format json); an "
        "evidence document alone states its own claim, nothing binds it"
    )
    with pytest.raises(LimitError, match="nested deeper than 64"):
        recheck._validate(nested(MAX_JSON_DEPTH + 1))


def test_a_validation_error_names_its_field_by_its_dotted_path() -> None:
    from pydantic import BaseModel

    class Inner(BaseModel):
        x: int

    class Outer(BaseModel):
        inner: Inner

    with pytest.raises(CertificateError, match=r"^inner\.x: Input should be a valid integer"):
        recheck.validated(Outer, {"inner": {"x": "no"}})


def test_a_value_at_the_enclosures_low_end_is_near() -> None:
    """The low end itself is within (an enclosure of a point: no slack at 0)."""
    from flint import arb

    assert recheck._near(0.0, arb(0), arb(0))


# --------------------------------------------------------------------------- what the lines and notes say


def test_a_forged_holds_beside_no_design_can_is_rejected_on_both() -> None:
    """terminal.input_admissible says no design can meet it (every reading's flag); a document
    that calls one reading "holds" contradicts that, and both claims are rejected: the verdict,
    and the no_design_can that only a condition holding nowhere may carry (a kernel that ignored
    the held reading would verify "no design can" beside a "holds")."""
    d = honest()
    assert cond(d, TI)["no_design_can"] is not None
    reading(d, TI, "literal")["verdict"] = "holds"
    rep = run(d)
    assert [(x.condition, x.reading, x.message) for x in rejected(rep)] == [
        (
            TI,
            "literal",
            "verdict (its dependencies applied) differs from the rebuilt claim: the rebuilt verdict is fails",
        ),
        (TI, "-", "no_design_can differs from the rebuilt claim"),
    ]


def test_notes_are_kept_on_every_early_answer() -> None:
    """A document of another version keeps its note when its hash is wrong or its conditions are
    not the registry's (a kernel that dropped it would hide that the claims were written by other
    code)."""
    from rnmpc_verify import __version__

    note = (
        f"written by version 0.0.1, re-checked by {__version__}: accepted only where its claims rebuild "
        "identically"
    )
    d = honest()
    d["toolkit_version"] = "0.0.1"
    d["design_file"]["limits"]["heave_max"] *= 10
    rep = run(d)
    assert rep.notes == (note,) and rep.lines[0].message == "design_sha256 is not the hash of design_file"
    assert rep.render().endswith(f"{note}\n0 of 1 claims bound and verified, 1 rejected\n")
    d = honest()
    d["toolkit_version"] = "0.0.1"
    d["design"]["source"] = "my/design.toml"
    rep = recheck_check_document(d)  # the whole registry: the conditions are not this document's
    assert rep.lines[-1].condition == "conditions"
    assert rep.notes == (
        note,
        "design.source 'my/design.toml': the writer's label, not verified "
        "(the design itself is bound by design_sha256)",
    )
    assert rep.render().count("\n") == len(rep.lines) + 3


def test_a_bad_source_is_refused_with_the_characters_it_may_hold() -> None:
    d = honest()
    d["design"]["source"] = "a'b"
    with pytest.raises(CertificateError) as info:
        run(d)
    assert str(info.value) == (
        "design.source: a preset name or a file path of at most 512 letters, digits, spaces and "
        ". / \\ : _ - + = , [ ] characters"
    )


def test_long_names_and_statuses_are_shown_to_their_stated_lengths() -> None:
    d = honest()
    entries(d, TI, "literal")[0]["name"] = "n" * 100
    assert only_rejected(run(d), TI, "literal") == (
        f"problem 0 is named {'n' * 80!r}; "
        "the rebuilt claim is 'terminal.input_admissible[literal]: u >= u_under'"
    )
    d = honest()
    entries(d, TI, "literal")[0]["status"] = "s" * 30
    assert only_rejected(run(d), TI, "literal") == (
        f"problem 'terminal.input_admissible[literal]: u >= u_under' says {'s' * 20!r}; "
        "its evidence proves refuted"
    )


def test_the_stated_work_is_bounded_at_the_limit_exactly(monkeypatch: pytest.MonkeyPatch) -> None:
    """The document's interval certificates state W units in all: each certificate's leaves x
    the operations of its problem's compiled expressions x its precision, summed over every
    certificate. W is within a limit of W and over a limit of W - 1 (a kernel that counted from
    1, refused at the limit, or counted the last certificate only would refuse an honest
    document or pass one over the limit)."""
    from rnmpc_verify.kernel import certs
    from rnmpc_verify.kernel.expr import parse
    from rnmpc_verify.kernel.shape import nominal_work

    d = honest()
    stated = [
        nominal_work(ev, sum(certs.work_size(parse(t)) for t in [p["objective"], *p["constraints"]]))
        for c in d["conditions"]
        for r, rd in c["readings"].items()
        if rd["evidence"].get("kind") != "closed_form" or "engines" in rd["evidence"]
        for e in entries(d, c["id"], r)
        if (ev := e["evidence"]).get("method") == "interval_bnb" and (p := ev["problem"])
    ]
    w = sum(stated)
    assert len(stated) > 1 and max(stated) < w
    monkeypatch.setattr(certs, "MAX_WORK", w)
    assert run(honest()).exit_code == 0
    monkeypatch.setattr(certs, "MAX_WORK", w - 1)
    with pytest.raises(LimitError, match=rf"^the interval certificates state {w} units .* limit of {w - 1}$"):
        run(honest())


def test_an_sos_block_over_the_limit_is_named_by_its_place() -> None:
    d = honest()
    e = first(d, A2, "structural", "certified")
    e["evidence"] = {
        "kind": "certificate",
        "method": "sos",
        "problem": e["evidence"]["problem"],
        "sigma0": {"basis": [[0, 0, 0]] * 100},
        "multipliers": [{"basis": [[0, 0, 0]] * 100}],
    }
    with pytest.raises(LimitError) as info:
        run(d)
    assert str(info.value).startswith(
        "conditions[3].readings.structural.evidence.problems[0].evidence: Gram matrices of sizes [100, 100]"
    )


def test_every_point_is_read_through_its_limits_before_any_claim_is_rebuilt() -> None:
    """A counterexample's point whose value is no bounded rational is refused (exit 2) even where
    the claim it belongs to is rejected before its evidence is read (its title edited): the
    prescan reads every point, not only those a claim's re-check reaches (a kernel that left it
    to the re-check would answer exit 1, having read less than the document). A long variable
    name is shown to 40 characters."""
    d = honest()
    cond(d, TI)["title"] = "edited"
    first(d, TI, "literal", "refuted")["evidence"]["point"]["e_x"] = "0.5"
    with pytest.raises(
        LimitError,
        match=r"^conditions\[4\]\.readings\.literal\.evidence\.problems\[0\]\.evidence\.point\.e_x: "
        r"'0\.5' is not",
    ):
        run(d)
    d = honest()
    first(d, TI, "literal", "refuted")["evidence"]["point"]["v" * 50] = "0.5"
    with pytest.raises(LimitError) as info:
        run(d)
    assert str(info.value).startswith(
        f"conditions[4].readings.literal.evidence.problems[0].evidence.point.{'v' * 40}: '0.5' is not"
    )


def test_a_missing_sup_bound_is_shown_beside_the_tightest_proved_bound() -> None:
    """A certified problem without a number for its sup_bound is rejected naming the bound its
    certificate proves, tightened as far as for a too-low number (no number is a bound: the
    check asks for the least bound it can prove)."""
    shown = []
    for bad in (None, "x", "low"):
        d = honest()
        e = first(d, TI, "literal", "certified")
        e["sup_bound"] = e["sup_bound"] - 1.0 if bad == "low" else bad
        shown.append(only_rejected(run(d), TI, "literal").rsplit(" ", 1)[1])
    assert shown[0] == shown[1] == shown[2], shown


def test_a_documents_certificates_share_one_work_budget(monkeypatch: pytest.MonkeyPatch) -> None:
    """The enclosure work every certificate of a document spends is paid from one budget: a
    budget each certificate would fit in alone, but the document's all together would not, is
    refused (a kernel that gave each problem its own budget would re-check a document of many
    certificates at many times the limit)."""
    from collections import Counter

    from rnmpc_verify.kernel import certs

    spent: Counter[str] = Counter()
    real = certs.Work.spend

    def counted(self: Work, units: int, where: str) -> None:
        spent[where.rsplit(".evidence.regions", 1)[0]] += units  # by problem
        real(self, units, where)

    monkeypatch.setattr(certs.Work, "spend", counted)
    assert run(honest()).exit_code == 0
    total, most = sum(spent.values()), max(spent.values())
    assert len(spent) > 1 and most < total
    monkeypatch.setattr(certs.Work, "spend", real)
    session = recheck._Session
    for limit in (total - 1, total):
        monkeypatch.setattr(recheck, "_Session", lambda: session(work=Work(limit)))  # noqa: B023
        if limit < total:
            with pytest.raises(
                LimitError, match=rf"the certificates need more than {limit} units of enclosure work"
            ):
                run(honest())
        else:
            assert run(honest()).exit_code == 0


# --------------------------------------------------------------------------- verify_evidence's places


def test_verify_evidence_names_the_place_of_each_refusal() -> None:
    """Every refusal of a malformed evidence names where it is (the caller's ``where``), and an
    unknown method by its name, shown to 40 characters."""
    c = _claim(x - sp.Rational(1, 2))
    cases = [
        ({"kind": "certificate", "method": "magic", "problem": c.json}, "w.method: no checker for 'magic'"),
        (
            {"kind": "certificate", "method": "m" * 50, "problem": c.json},
            f"w.method: no checker for {'m' * 40!r}",
        ),
        (
            {"kind": "certificate", "method": "interval_bnb", "problem": "bad"},
            "w.problem: a problem is an object",
        ),
        (
            {"kind": "counterexample", "point": {"x": "1"}, "problem": "bad"},
            "w.problem: a problem is an object",
        ),
        ({"kind": "sampled", "point": {"x": "1"}, "problem": "bad"}, "w.problem: a problem is an object"),
        (
            {"kind": "counterexample", "point": {"y": "1"}, "problem": c.json},
            "w.point: gives every variable ['x'] exactly",
        ),
        (
            {"kind": "sampled", "point": {"y": "1"}, "problem": c.json},
            "w.point: gives every variable ['x'] exactly",
        ),
    ]
    for ev, message in cases:
        with pytest.raises(CertificateError) as info:
            verify_evidence(ev, c, "w")
        assert str(info.value) == message


def test_verify_evidence_names_the_place_of_an_sos_refusal() -> None:
    c = _claim(x - sp.Rational(1, 2))
    ev = {"kind": "certificate", "method": "sos", "problem": c.json, "half_degree": 0}
    with pytest.raises(LimitError, match=r"^w\.half_degree: an integer in \[1, "):
        verify_evidence(ev, c, "w")
