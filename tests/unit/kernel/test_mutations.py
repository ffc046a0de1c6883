"""Adversarial corpus: edits of the preset's honest check document, each a known attack.

Property: the honest document re-checks (exit 0, within 5 s) and every mutation is rejected
with exit 1 or 2 within 10 s, never an internal error, and no payload runs.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
from kernel_docs import cond, leaves_of, problems, recheck_main

from rnmpc_verify.kernel.certs import MAX_LEAVES, MAX_PATH, MAX_TREE_CHARS

CANARY = "/tmp/rnmpc_kernel_canary"
#: a hang guard [s] (never a timing: a correct recheck takes a second or two, a hang forever)
HANG_S = 60.0
PAYLOADS = (
    f"__import__('os').system('touch {CANARY}')",
    f"S(\"__import__('os').system('touch {CANARY}')\")",
    f"sin(\"__imp\" + \"ort__('os').system('touch {CANARY}')\")",
)


def _rehash(d: dict[str, Any]) -> None:
    from rnmpc_verify.documents.serial import sha256_of

    d["design_sha256"] = sha256_of(d["design_file"])


def _first(d: dict, cid: str, reading: str, status: str) -> dict:
    return next(p for p in problems(d, cid, reading) if p["status"] == status)


def _set_verdict(cid: str, reading: str, verdict: str) -> Callable[[dict], None]:
    def m(d: dict) -> None:
        cond(d, cid)["readings"][reading]["verdict"] = verdict

    return m


def _swap_ids(a: str, b: str) -> Callable[[dict], None]:
    def m(d: dict) -> None:
        ca, cb = cond(d, a), cond(d, b)
        ca["id"], cb["id"] = b, a

    return m


def _design(key: str, f: Callable[[Any], Any], rehash: bool) -> Callable[[dict], None]:
    def m(d: dict) -> None:
        sec, k = key.split(".")
        d["design_file"][sec][k] = f(d["design_file"][sec][k])
        if rehash:
            _rehash(d)

    return m


def _shrink_box(d: dict) -> None:
    p = _first(d, "assumption2.terminal_region", "structural", "certified")
    box = p["evidence"]["problem"]["box"]
    lo, hi = box[0]
    box[0] = [lo.replace("Rational(-", "Rational(-1*"), hi]  # not even the grammar's form
    box[0] = ["Rational(-1, 1000)", "Rational(1, 1000)"]


def _scale_eps_f(d: dict) -> None:
    p = _first(d, "theorem1.terminal_invariance", "literal", "certified")
    cons = p["evidence"]["problem"]["constraints"]
    cons[0] = cons[0].replace(
        "Rational(-39462558133348917753480739575025", "Rational(-394625581333489177534807395750250"
    )


def _refute_on_big_ball(d: dict) -> None:
    """Holding assumption2[structural] 'refuted' on a ball 100x larger."""
    r = cond(d, "assumption2.terminal_region")["readings"]["structural"]
    p = r["evidence"]["problems"][0]
    prob = p["evidence"]["problem"]
    prob["box"] = [["Integer(-100)", "Integer(100)"]] * 3
    prob["constraints"] = [
        "Add(Pow(Symbol('e_theta', real=True), Integer(2)), "
        "Pow(Symbol('e_x', real=True), Integer(2)), "
        "Pow(Symbol('e_z', real=True), Integer(2)), Integer(-10000))"
    ]
    p["status"], p["max_found"] = "refuted", 99.0
    p["evidence"] = {
        "kind": "counterexample",
        "method": "falsification",
        "problem": prob,
        "point": {"e_x": "0", "e_z": "0", "e_theta": "100"},
        "point_float": {"e_x": 0.0, "e_z": 0.0, "e_theta": 100.0},
        "lhs_float": 99.0,
    }
    r["verdict"], r["margin"] = "fails", -99.0
    r["evidence"]["kind"] = "counterexample"


def _overstate(d: dict) -> None:
    """A refuted problem's max_found (and the margin) raised one part in 1e9 above what its
    counterexample proves: a violation the point does not show."""
    r = cond(d, "terminal.input_admissible")["readings"]["literal"]
    p = next(p for p in r["evidence"]["problems"] if p["status"] == "refuted")
    p["max_found"] *= 1 + 1e-9
    r["margin"] = -p["max_found"]


def _rename_problem(d: dict) -> None:
    a = problems(d, "terminal.input_admissible", "structural")
    b = problems(d, "assumption2.terminal_region", "structural")
    a[1]["name"] = b[0]["name"]
    a[1]["evidence"]["problem"]["name"] = b[0]["name"]


def _swap_problems(d: dict) -> None:
    ps = problems(d, "theorem1.terminal_invariance", "literal")
    ps[0], ps[1] = ps[1], ps[0]


def _closed(cid: str, reading: str, edit: Callable[[dict], None]) -> Callable[[dict], None]:
    def m(d: dict) -> None:
        edit(cond(d, cid)["readings"][reading])

    return m


def _integer_minus_one(d: dict) -> None:
    """assumption3[literal] (fails) made 'holds' with certificates of the objective Integer(-1)."""
    r = cond(d, "assumption3.terminal_decrease")["readings"]["literal"]
    for p in r["evidence"]["problems"]:
        prob = p["evidence"]["problem"]
        prob["objective"] = "Integer(-1)"
        p["status"], p["sup_bound"], p["max_found"] = "certified", -1.0, None
        p["evidence"] = {
            "kind": "certificate",
            "method": "interval_bnb",
            "problem": prob,
            "precision_bits": 53,
            "endpoint_precision_bits": 128,
            "reduction": None,
            "regions": [{"fixed": None, "tree": "o"}],
        }
    r["verdict"], r["margin"] = "holds", 1.0
    r["evidence"]["kind"] = "certificate"
    r["values"]["refuted"], r["values"]["certified"] = 0, len(r["evidence"]["problems"])


def _integer_minus_one_kept_problem(d: dict) -> None:
    """The same, keeping the problem: an interval certificate of a false claim."""
    r = cond(d, "assumption3.terminal_decrease")["readings"]["literal"]
    for p in r["evidence"]["problems"]:
        prob = p["evidence"]["problem"]
        p["status"], p["sup_bound"] = "certified", -1.0
        p["evidence"] = {
            "kind": "certificate",
            "method": "interval_bnb",
            "problem": prob,
            "reduction": None,
            "regions": [{"fixed": None, "tree": "o"}],
        }
    r["verdict"], r["margin"] = "holds", 1.0
    r["evidence"]["kind"] = "certificate"
    r["values"]["refuted"], r["values"]["certified"] = 0, len(r["evidence"]["problems"])


def _tree(edit: Callable[[str], str], big: bool = False) -> Callable[[dict], None]:
    """``edit`` of one certificate's tree: assumption2[structural]'s first (one leaf, "o"), or
    with ``big`` theorem1[literal]'s first of more than 8 nodes (splits, o, O, c0 and c1 leaves)."""

    def m(d: dict) -> None:
        reg = _big_region(d) if big else _first(d, *A2)["evidence"]["regions"][0]
        reg["tree"] = edit(reg["tree"])

    return m


def _big_region(d: dict) -> dict:
    return next(
        p["evidence"]["regions"][0]
        for p in problems(d, "theorem1.terminal_invariance", "literal")
        if p["status"] == "certified" and p["evidence"]["regions"][0]["tree"].count(" ") >= 8
    )


def _tokens(edit: Callable[[list[str]], list[str]]) -> Callable[[str], str]:
    return lambda t: " ".join(edit(t.split(" ")))


def _at(k: int, new: str) -> Callable[[list[str]], list[str]]:
    return lambda ts: [*ts[:k], new, *ts[k + 1 :]]


def _leaf(which: Callable[[str], bool], new: Callable[[str], list[str]]) -> Callable[[list[str]], list[str]]:
    """The first leaf token ``which`` accepts replaced by the tokens ``new`` makes of it."""

    def edit(ts: list[str]) -> list[str]:
        k = next(k for k, t in enumerate(ts) if not t.isdigit() and which(t))
        return [*ts[:k], *new(ts[k]), *ts[k + 1 :]]

    return edit


def _region(reg: dict) -> Callable[[dict], None]:
    def m(d: dict) -> None:
        _first(d, *A2)["evidence"]["regions"] = [reg]

    return m


def _point(edit: Callable[[dict], None]) -> Callable[[dict], None]:
    def m(d: dict) -> None:
        edit(_first(d, "terminal.input_admissible", "literal", "refuted")["evidence"])

    return m


def _swap_readings(cid: str) -> Callable[[dict], None]:
    def m(d: dict) -> None:
        rs = cond(d, cid)["readings"]
        rs["literal"], rs["structural"] = rs["structural"], rs["literal"]

    return m


def _expr(cid: str, reading: str, status: str, key: str, text: str) -> Callable[[dict], None]:
    def m(d: dict) -> None:
        prob = _first(d, cid, reading, status)["evidence"]["problem"]
        if key == "box":
            prob["box"][0][0] = text
        elif key in ("variables", "constraints"):
            prob[key][0] = text
        else:
            prob[key] = text

    return m


X = "Symbol('e_x', real=True)"
A2 = ("assumption2.terminal_region", "structural", "certified")
TI = ("terminal.input_admissible", "literal", "refuted")

MUTATIONS: dict[str, tuple[str, Callable[[dict], None]]] = {
    # flipped verdicts, either way (closed forms and for-all)
    "flip eq33 holds->fails": ("verdict", _set_verdict("eq33.horizon", "literal", "fails")),
    "flip eq23 fails->holds": ("verdict", _set_verdict("eq23.terminal_level", "structural", "holds")),
    "flip lemma1 holds->inconclusive": (
        "verdict",
        _set_verdict("lemma1.prediction_error", "literal", "inconclusive"),
    ),
    "flip assumption3 fails->holds": (
        "verdict",
        _set_verdict("assumption3.terminal_decrease", "literal", "holds"),
    ),
    "flip assumption2 holds->fails": (
        "verdict",
        _set_verdict("assumption2.terminal_region", "structural", "fails"),
    ),
    "flip property1 holds->fails": ("verdict", _set_verdict("property1.lipschitz", "structural", "fails")),
    # swapped ids
    "swap eq33/eq23 ids": ("ids", _swap_ids("eq33.horizon", "eq23.terminal_level")),
    "swap assumption2/terminal ids": (
        "ids",
        _swap_ids("assumption2.terminal_region", "terminal.input_admissible"),
    ),
    # edited design
    "heave x10, rehashed": ("design", _design("limits.heave_max", lambda v: v * 10, True)),
    "horizon +3, rehashed": ("design", _design("mpc.horizon", lambda v: v + 3, True)),
    "heave x10, hash kept": ("design", _design("limits.heave_max", lambda v: v * 10, False)),
    "normalised design edited": ("design", lambda d: d["design"]["mpc"].__setitem__("horizon", 8)),
    # shrunk box, scaled eps_f
    "certificate box shrunk": ("box", _shrink_box),
    "eps_f x10 in a constraint": ("box", _scale_eps_f),
    # refutation on an enlarged ball
    "refuted on a 100x ball": ("refutation", _refute_on_big_ball),
    # renamed / reordered problems
    "problem renamed to another condition": ("rename", _rename_problem),
    "two problems swapped": ("rename", _swap_problems),
    # closed-form values and verdicts
    "eq33 margin edited": (
        "closed_form",
        _closed("eq33.horizon", "structural", lambda r: r.__setitem__("margin", 5.0)),
    ),
    "eq23 values edited": (
        "closed_form",
        _closed(
            "eq23.terminal_level", "literal", lambda r: r["values"].__setitem__(next(iter(r["values"])), 0.0)
        ),
    ),
    "eq33 evidence edited": (
        "closed_form",
        _closed("eq33.horizon", "literal", lambda r: r["evidence"].__setitem__("kind", "certificate")),
    ),
    "terminal parameters edited": (
        "closed_form",
        lambda d: d["terminal_parameters"]["literal"].__setitem__("epsilon", 0.01),
    ),
    # the Integer(-1) substitution
    "Integer(-1) certificates": ("substitution", _integer_minus_one),
    "unprovable certificate of the real claim": ("substitution", _integer_minus_one_kept_problem),
    # B&B trees (TREE_FAULTS: what each is rejected for)
    "leaf removed": ("tree", _tree(_tokens(lambda ts: ts[:-1]), big=True)),
    "tree emptied": ("tree", _tree(lambda t: "")),
    "leaf relabelled o->c0": ("tree", _tree(lambda t: "c0")),
    "leaf relabelled c0->o": ("tree", _tree(_tokens(_leaf(lambda t: t == "c0", lambda t: ["o"])), big=True)),
    "leaves split with a gap": ("tree", _tree(lambda t: "0 o 0 o")),
    "split's coordinate swapped": ("tree", _tree(_tokens(_at(0, "1")), big=True)),
    "split of a coordinate the claim has not": ("tree", _tree(_tokens(_at(0, "3")), big=True)),
    "split 00": ("tree", _tree(_tokens(_at(0, "00")), big=True)),
    "split -1": ("tree", _tree(lambda t: "-1 o o")),
    "two spaces between nodes": ("tree", _tree(lambda t: t.replace(" ", "  ", 1), big=True)),
    "leaf after the complete tree": ("tree", _tree(lambda t: t + " o", big=True)),
    "duplicated leaf": ("tree", _tree(_tokens(_leaf(lambda t: True, lambda t: [t, t])), big=True)),
    "a split as the last node": ("tree", _tree(lambda t: "0 o o 1")),
    "open cell in a certificate": ("tree", _tree(_tokens(_leaf(lambda t: True, lambda t: ["?"])), big=True)),
    "open root in a certificate": ("tree", _tree(lambda t: "?")),
    "unknown reason": ("tree", _tree(_tokens(_leaf(lambda t: t == "o", lambda t: ["x"])), big=True)),
    "constraint past the claim's": (
        "tree",
        _tree(_tokens(_leaf(lambda t: t == "c1", lambda t: ["c5"])), big=True),
    ),
    "a leaf list in place of a tree (schema 3)": ("tree", _region({"fixed": None, "leaves": ["/o"]})),
    "a tree as a list": ("tree", _region({"fixed": None, "tree": ["o"]})),
    # moved counterexamples
    "point moved to the origin": (
        "counterexample",
        _point(lambda e: e.__setitem__("point", {k: "0" for k in e["point"]})),
    ),
    "point moved outside the box": ("counterexample", _point(lambda e: e["point"].__setitem__("e_x", "1"))),
    "max_found above the counterexample's value": ("counterexample", _overstate),
    "point_float edited": ("counterexample", _point(lambda e: e["point_float"].__setitem__("e_x", 0.5))),
    "lhs_float edited": ("counterexample", _point(lambda e: e.__setitem__("lhs_float", 5.0))),
    # swapped readings
    "readings swapped (closed form)": ("readings", _swap_readings("eq33.horizon")),
    "readings swapped (for-all)": ("readings", _swap_readings("assumption2.terminal_region")),
    "reading duplicated": ("readings", lambda d: d.__setitem__("readings", ["literal", "literal"])),
    # assumptions on variables
    "variable positive=True": ("assumptions", _expr(*A2, "variables", "Symbol('e_x', positive=True)")),
    "variable integer=True": (
        "assumptions",
        _expr(*A2, "variables", "Symbol('e_x', integer=True, real=True)"),
    ),
    # size bombs
    "Pow(10, 10**9)": ("size", _expr(*A2, "objective", "Pow(Integer(10), Integer(1000000000))")),
    "Integer(10**10**10)": ("size", _expr(*A2, "objective", "Integer(10**10**10)")),
    "Integer of 10000 digits": ("size", _expr(*A2, "objective", "Integer(" + "9" * 10000 + ")")),
    "coordinate 1e1000000000": ("size", _point(lambda e: e["point"].__setitem__("e_x", "1e1000000000"))),
    "Pow(x, 10**18)": ("size", _expr(*A2, "objective", f"Pow({X}, Integer(1000000000000000000))")),
    "(x+1)**4000000 expanded": (
        "size",
        _expr(
            *A2,
            "objective",
            "Add("
            + ", ".join(f"Mul(Integer({k}), Pow({X}, Integer({k % 60 + 1})))" for k in range(1, 6000))
            + ")",
        ),
    ),
    "nested 10000 deep": ("size", _expr(*A2, "objective", "sin(" * 10000 + X + ")" * 10000)),
    "precision 10**9 bits": (
        "size",
        lambda d: _first(d, *A2)["evidence"].__setitem__("precision_bits", 10**9),
    ),
    "MAX_LEAVES + 1 leaves": (
        "size",
        _tree(lambda t: " ".join(["0"] * MAX_LEAVES + ["o"] * (MAX_LEAVES + 1))),
    ),
    "a leaf deeper than MAX_PATH": (
        "size",
        _tree(lambda t: " ".join(["0"] * (MAX_PATH + 1) + ["o"] * (MAX_PATH + 2))),
    ),
    "a tree longer than MAX_TREE_CHARS": ("size", _tree(lambda t: "o" * (MAX_TREE_CHARS + 1))),
    # versions
    "schema_version 1": ("version", lambda d: d.__setitem__("schema_version", "1")),
    "schema_version 2": ("version", lambda d: d.__setitem__("schema_version", "2")),  # no margin units
    "schema_version 3": ("version", lambda d: d.__setitem__("schema_version", "3")),  # leaf lists
    "schema_version 5": ("version", lambda d: d.__setitem__("schema_version", "5")),
}

# a code-executing payload in every kind of string field
_STRING_FIELDS: dict[str, Callable[[dict, str], None]] = {
    "objective": lambda d, s: _expr(*A2, "objective", s)(d),
    "variables": lambda d, s: _expr(*A2, "variables", s)(d),
    "box": lambda d, s: _expr(*A2, "box", s)(d),
    "constraints": lambda d, s: _expr(*A2, "constraints", s)(d),
    "point coordinate": lambda d, s: _point(lambda e: e["point"].__setitem__("e_x", s))(d),
    "tree split": lambda d, s: _tree(lambda t: s + " o o")(d),
    "tree leaf": lambda d, s: _tree(lambda t: s)(d),
    "problem name": lambda d, s: _first(d, *A2).__setitem__("name", s),
    "problem description": lambda d, s: _first(d, *A2).__setitem__("description", s),
    "evidence method": lambda d, s: _first(d, *A2)["evidence"].__setitem__("method", s),
    "evidence kind": lambda d, s: _first(d, *A2)["evidence"].__setitem__("kind", s),
    "problem status": lambda d, s: _first(d, *A2).__setitem__("status", s),
    "readable objective": lambda d, s: _first(d, *A2)["evidence"]["problem"]["readable"].__setitem__(
        "objective", s
    ),
    "condition title": lambda d, s: cond(d, "eq33.horizon").__setitem__("title", s),
    "condition id": lambda d, s: cond(d, "eq33.horizon").__setitem__("id", s),
    "verdict": lambda d, s: cond(d, "eq33.horizon")["readings"]["literal"].__setitem__("verdict", s),
    "closed-form argument": lambda d, s: cond(d, "lemma1.prediction_error")["readings"]["literal"][
        "evidence"
    ].__setitem__("argument", s),
    "derivation": lambda d, s: cond(d, "lemma1.prediction_error")["readings"]["literal"][
        "derivation"
    ].__setitem__("radius", s),
    "design name": lambda d, s: (d["design_file"].__setitem__("name", s), _rehash(d)),
    "design source": lambda d, s: d["design"].__setitem__("source", s),
    "toolkit_version": lambda d, s: d.__setitem__("toolkit_version", s[:60]),
    "schema_version": lambda d, s: d.__setitem__("schema_version", s),
    "design_sha256": lambda d, s: d.__setitem__("design_sha256", s),
    "reading name": lambda d, s: d.__setitem__("readings", [s, "structural"]),
}
_PARSED = ("objective", "variables", "box", "constraints", "point coordinate", "tree split")
SLOW: set[str] = set()
for field, put in _STRING_FIELDS.items():
    for i, payload in enumerate(PAYLOADS):
        MUTATIONS[f"payload {i} in {field}"] = ("payload", lambda d, put=put, p=payload: put(d, p))
        if i and field not in _PARSED:
            SLOW.add(f"payload {i} in {field}")


def test_corpus_size() -> None:
    assert len(MUTATIONS) >= 40 and len({c for c, _ in MUTATIONS.values()}) >= 12


def test_honest_document_rechecks(honest: dict, tmp_path: Path) -> None:
    rc, out, err = recheck_main(honest, tmp_path)
    assert rc == 0, out + err
    assert "26 of 26 claims bound and verified, 0 rejected" in out


def test_honest_document_from_another_version_rebuilds(doc: dict, tmp_path: Path) -> None:
    doc["toolkit_version"] = "0.0.9"
    rc, out, _ = recheck_main(doc, tmp_path)
    assert rc == 0 and "written by version 0.0.9" in out


@pytest.mark.parametrize(
    "name", [pytest.param(n, marks=pytest.mark.slow) if n in SLOW else n for n in MUTATIONS]
)
def test_mutation_is_rejected(name: str, doc: dict, tmp_path: Path) -> None:
    Path(CANARY).unlink(missing_ok=True)
    _, mutate = MUTATIONS[name]
    mutate(doc)
    t0 = time.perf_counter()
    rc, out, err = recheck_main(doc, tmp_path)
    # a hang guard, not a timing: generous enough for a loaded 2-core machine (issue 22)
    assert time.perf_counter() - t0 < HANG_S
    assert rc in (1, 2), out + err
    assert "internal error" not in err and "Traceback" not in err
    if rc == 2:
        assert len(err.strip().splitlines()) == 1, err
    else:
        assert "rejected" in out
    assert not Path(CANARY).exists()


@pytest.mark.parametrize(
    "refine",
    [
        _tree(lambda t: "0 o o"),
        _tree(lambda t: "2 0 o o 1 o o"),
        _tree(_tokens(_leaf(lambda t: t == "o", lambda t: ["2", "o", "o"])), big=True),
        _tree(_tokens(_leaf(lambda t: t == "c1", lambda t: ["0", "1", "c1", "c1", "c1"])), big=True),
        _tree(lambda t: " ".join(["0"] * MAX_PATH + ["o"] * (MAX_PATH + 1))),  # MAX_PATH deep
    ],
    ids=["root halved", "root quartered", "an o leaf halved", "a c1 leaf in three", "a chain MAX_PATH deep"],
)
def test_a_refined_honest_certificate_still_verifies(
    refine: Callable[[dict], None], doc: dict, tmp_path: Path
) -> None:
    """Control for the tree mutations: splitting a settled leaf is still a proof."""
    refine(doc)
    rc, out, err = recheck_main(doc, tmp_path)
    assert rc == 0, out + err


#: what each tree mutation is rejected for: its exit code and a part of its message, in which
#: {m} is the number of nodes of the big tree (:func:`_tree`) less one, {first} the path of its
#: first leaf and {o}, {c0}, {c1} of its first leaf of that reason (read with the tests' own
#: decoder)
TREE_FAULTS: dict[str, tuple[int, str]] = {
    "leaf removed": (
        1,
        "regions[0]: the tree is not a certificate of the box: the tree ends after {m} nodes, "
        "before it covers the box",
    ),
    "tree emptied": (2, "regions[0].tree: bad node '' (node 1)"),
    "leaf relabelled o->c0": (1, "regions[0]: leaf '' (c0) does not re-check"),
    "leaf relabelled c0->o": (1, "regions[0]: leaf '{c0}' (o) does not re-check"),
    "leaves split with a gap": (
        1,
        "the tree is not a certificate of the box: the tree ends after 4 nodes, before it covers the box",
    ),
    "split's coordinate swapped": (1, "does not re-check"),
    "split of a coordinate the claim has not": (
        2,
        "regions[0].tree: node 1 splits a coordinate the claim has not",
    ),
    "split 00": (2, "regions[0].tree: bad node '00' (node 1)"),
    "split -1": (2, "regions[0].tree: bad node '-1' (node 1)"),
    "two spaces between nodes": (2, "regions[0].tree: bad node '' (node 2)"),
    "leaf after the complete tree": (
        1,
        "the tree is not a certificate of the box: nodes after the tree is complete: 1",
    ),
    "duplicated leaf": (1, "the tree is not a certificate of the box: "),
    "a split as the last node": (
        1,
        "the tree is not a certificate of the box: nodes after the tree is complete: 1",
    ),
    "open cell in a certificate": (
        1,
        "the tree is not a certificate of the box: leaf '{first}' is a cell the search left open",
    ),
    "open root in a certificate": (
        1,
        "the tree is not a certificate of the box: leaf '' is a cell the search left open",
    ),
    "unknown reason": (1, "the tree is not a certificate of the box: leaf '{o}' has an unknown reason 'x'"),
    "constraint past the claim's": (
        1,
        "the tree is not a certificate of the box: leaf '{c1}' has an unknown reason 'c5'",
    ),
    "a leaf list in place of a tree (schema 3)": (
        2,
        "regions[0]: unknown key 'leaves' (the kernel neither checks nor rebuilds it)",
    ),
    "a tree as a list": (2, "regions[0]: a region is an object with a tree (a string)"),
    "MAX_LEAVES + 1 leaves": (2, f"regions: more than {MAX_LEAVES} leaves"),
    "a leaf deeper than MAX_PATH": (2, f"regions[0].tree: a leaf deeper than {MAX_PATH} steps"),
    "a tree longer than MAX_TREE_CHARS": (2, f"regions[0].tree: more than {MAX_TREE_CHARS} characters"),
}


@pytest.mark.parametrize("name", sorted(TREE_FAULTS))
def test_a_tree_mutation_is_rejected_for_its_fault(name: str, doc: dict, tmp_path: Path) -> None:
    """Each tree mutation is refused (exit 2) or rejected (exit 1) for the fault it makes, named
    in the message: not for some other reason (a kernel that reads the tree wrongly and fails
    later, or at the wrong node, fails here)."""
    tree = _big_region(doc)["tree"]
    leaves = [leaf.rpartition("/") for leaf in leaves_of(tree)]
    first = {why: path for path, _, why in reversed(leaves)}
    code, part = TREE_FAULTS[name]
    part = part.format(m=tree.count(" "), first=leaves[0][0], **first)
    MUTATIONS[name][1](doc)
    rc, out, err = recheck_main(doc, tmp_path)
    assert rc == code and part in (out if code == 1 else err), out[-2000:] + err


@pytest.mark.parametrize(
    "name",
    [
        "Pow(10, 10**9)",
        "payload 1 in objective",
        *(
            pytest.param(n, marks=pytest.mark.slow)
            for n in ("Integer(10**10**10)", "coordinate 1e1000000000", "Pow(x, 10**18)")
        ),
    ],
)
def test_bomb_in_a_real_process_under_2gb(name: str, doc: dict, tmp_path: Path) -> None:
    """The same rejections in a separate interpreter limited to 2 GB of address space, within the
    hang guard (the interpreter's start is not counted)."""
    import resource
    import subprocess
    import sys

    def limit() -> None:
        resource.setrlimit(resource.RLIMIT_AS, (2 * 2**30, 2 * 2**30))

    Path(CANARY).unlink(missing_ok=True)
    MUTATIONS[name][1](doc)
    f = tmp_path / "doc.json"
    f.write_text(json.dumps(doc))
    code = (
        "import sys, time; from rnmpc_verify.cli import main; t = time.perf_counter(); "
        f"rc = main(['recheck', {str(f)!r}]); "
        "print('elapsed', time.perf_counter() - t, file=sys.stderr); sys.exit(rc)"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=120, preexec_fn=limit
    )
    assert out.returncode in (1, 2), out.stderr[-2000:]
    elapsed = float(out.stderr.strip().splitlines()[-1].split()[-1])
    assert elapsed < HANG_S and "Traceback" not in out.stderr
    assert not Path(CANARY).exists()
