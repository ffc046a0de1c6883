"""Fuzzing the trusted kernel: mutated honest check documents, and random expression trees.

Property (documents): whatever a mutation does to an honest check document, ``recheck`` answers
with exit 0, 1 or 2 (never an internal error) and returns (a generous hang guard, never a
timing assertion). The default run draws a few documents (the ``ci`` size); the ``nightly``
test draws 10 000. Each test prints its counts of exit codes.

Property (expressions): every tree of the grammar, hostile sizes included, is parsed, enclosed,
evaluated exactly, expanded and re-checked as a one-leaf certificate with only the kernel's own
errors (exit 2) or a verdict (exit 0 or 1), and returns.
"""

from __future__ import annotations

import collections
import copy
import json
from fractions import Fraction
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from test_hostile_documents import hang_guard

from rnmpc_verify.errors import CertificateError

HOSTILE_ATOMS = [
    "²³",
    "①",
    "٣",
    "-inf",
    "nan",
    "",
    "x" * 5000,
    10**400,
    -(10**400),
    1e308,
    -1e-320,
    True,
    None,
    "Pow(Symbol('x', real=True), Mul(Integer(1000000), Integer(1000000)))",
    "Integer(" + "9" * 700 + ")",
    "²³ o o",
    "0 c① o",
    "٣ o o",
    "o",
    "?",
    "0 o",
    "0 o o o",
    "0  o o",
    "13 o o",
    "0 ? o",
]
#: nodes a "token" mutation puts in a string of space-separated nodes (a region's tree)
TOKENS = [
    "0",
    "1",
    "2",
    "3",
    "00",
    "-1",
    "13",
    "999",
    "o",
    "O",
    "m",
    "c0",
    "c1",
    "C0",
    "c9",
    "?",
    "",
    "x",
    "²",
    "٣",
    "c①",
]
JSON = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats(allow_nan=False) | st.text(max_size=20),
    lambda kids: st.lists(kids, max_size=4) | st.dictionaries(st.text(max_size=8), kids, max_size=4),
    max_leaves=12,
)
VALUES = st.sampled_from(HOSTILE_ATOMS) | JSON


def _paths(obj: Any, here: tuple = ()) -> list[tuple]:
    out = [here]
    if isinstance(obj, dict):
        for k, v in obj.items():
            out += _paths(v, here + (k,))
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            out += _paths(v, here + (i,))
    return out


_PATHS: dict[int, list[tuple]] = {}


@st.composite
def mutated(draw: st.DrawFn, honest: dict) -> tuple[dict, str]:
    """``honest`` with one to three mutations at random places: a value replaced, a key or an
    element removed, an element repeated, a number nudged, or one node of a string of nodes
    (a region's tree) removed, repeated or replaced."""
    doc = copy.deepcopy(honest)
    paths = _PATHS.setdefault(id(honest), _paths(honest))
    done = []
    for _ in range(draw(st.integers(1, 3))):
        path = paths[draw(st.integers(0, len(paths) - 1))]
        parent: Any = doc
        try:
            for k in path[:-1]:
                parent = parent[k]
            if path:
                parent[path[-1]]
        except (KeyError, IndexError, TypeError):
            continue  # an earlier mutation removed it
        if path and not isinstance(parent, (dict, list)):
            continue  # an earlier mutation put a string (indexable, not assignable) on the path
        op = draw(st.sampled_from(["replace", "remove", "repeat", "nudge", "token"]))
        if not path:
            op = "replace"
        key = path[-1] if path else None
        if op == "replace":
            value = draw(VALUES)
            if path:
                parent[key] = value
            else:
                doc = value
        elif op == "remove":
            del parent[key]
        elif op == "repeat" and isinstance(parent, list):
            parent.insert(key, copy.deepcopy(parent[key]))
        elif op == "nudge" and isinstance(parent[key], (int, float)) and not isinstance(parent[key], bool):
            if isinstance(parent[key], int) and abs(parent[key]) > 2**1000:  # past the floats (10**400)
                parent[key] += draw(st.sampled_from([1, -1, parent[key]]))
            else:
                parent[key] = parent[key] * (1 + draw(st.sampled_from([1e-15, -1e-9, 1.0]))) + 1e-300
        elif op == "token" and isinstance(parent[key], str):
            nodes = parent[key].split(" ")
            k = draw(st.integers(0, len(nodes) - 1))
            how = draw(st.sampled_from(["drop", "repeat", "replace"]))
            if how == "drop":
                del nodes[k]
            elif how == "repeat":
                nodes.insert(k, nodes[k])
            else:
                nodes[k] = draw(st.sampled_from(TOKENS))
            parent[key] = " ".join(nodes)
        done.append(f"{op} {'.'.join(map(str, path))[:80]}")
    return doc, "; ".join(done)


def test_a_mutation_under_a_string_an_earlier_one_put_there_is_skipped() -> None:
    """Regression: an earlier mutation replaced a value by a string, and a later one indexed into
    it (a string is indexable) and then assigned: TypeError inside the strategy, a flaky failure
    of the default run. Every draw over a document of strings must give a document."""

    @settings(max_examples=1000, database=None, deadline=None, derandomize=True)
    @given(mutated({"a": ["xyz"]}))
    def run(drawn: tuple[Any, str]) -> None:
        assert isinstance(drawn[1], str)

    run()


def test_a_nudge_of_an_integer_past_the_floats_is_exact() -> None:
    """Regression: a mutation that nudges an integer past the float range (10**400, put there by
    an earlier mutation) raised OverflowError inside the strategy, which stopped the nightly fuzz
    with a strategy error instead of a document."""

    @settings(max_examples=60, database=None, deadline=None)
    @given(mutated({"a": 10**400, "b": [10**400]}))
    def run(drawn: tuple[Any, str]) -> None:
        assert isinstance(drawn[1], str)

    run()


def _exit_code(doc: Any) -> int:
    from rnmpc_verify.kernel import recheck_check_document

    try:
        return recheck_check_document(json.loads(json.dumps(doc))).exit_code
    except CertificateError:
        return 2


def _fuzz(honest: dict, data: st.DataObject, counts: collections.Counter) -> None:
    doc, what = data.draw(mutated(honest), label="mutation")
    with hang_guard(120, cpu=True):
        rc = _exit_code(doc)
    counts[rc] += 1
    assert rc in (0, 1, 2), what


def _with_regions(obj: Any) -> dict | None:
    """The first evidence object in ``obj`` that holds interval-certificate regions."""
    if isinstance(obj, dict):
        if "regions" in obj:
            return obj
        obj = list(obj.values())
    if isinstance(obj, list):
        for v in obj:
            found = _with_regions(v)
            if found is not None:
                return found
    return None


@pytest.mark.parametrize("value", [10**400 + 1, 7, 1.5, True])
def test_regression_regions_that_are_not_a_list(doc: dict, value: Any) -> None:
    """Regression (found by the fuzz: a nudge of regions, 10**400 + 1): a certificate whose
    regions is a number made the up-front work count iterate it (TypeError, exit 3); it is a
    malformed document (exit 2) or a rejection (exit 1)."""
    ev = _with_regions(doc)
    assert ev is not None
    ev["regions"] = value
    assert _exit_code(doc) in (1, 2)


_SLOW = [HealthCheck.too_slow, HealthCheck.data_too_large, HealthCheck.function_scoped_fixture]


def _run_fuzz(honest: dict, n: int) -> collections.Counter:
    counts: collections.Counter = collections.Counter()

    @settings(max_examples=n, deadline=None, suppress_health_check=_SLOW)
    @given(data=st.data())
    def run(data: st.DataObject) -> None:
        _fuzz(honest, data, counts)

    run()
    return counts


def test_recheck_of_a_mutated_document_is_exit_0_1_or_2(honest: dict) -> None:
    """Property: see the module docstring (the ci size: 15 documents)."""
    counts = _run_fuzz(honest, 15)
    print(f"recheck fuzz (ci): {sum(counts.values())} documents, exit codes {dict(sorted(counts.items()))}")
    assert sum(counts.values()) >= 10 and set(counts) <= {0, 1, 2}


@pytest.mark.slow
@pytest.mark.nightly
def test_recheck_fuzz_nightly(honest: dict) -> None:
    """Property: see the module docstring (10 000 documents)."""
    counts = _run_fuzz(honest, 10_000)
    print(
        f"recheck fuzz (nightly): {sum(counts.values())} documents, exit codes {dict(sorted(counts.items()))}"
    )
    assert sum(counts.values()) >= 10_000 and set(counts) <= {0, 1, 2}


# --------------------------------------------------------------------------- bisection trees


def _big_certificate(honest: dict) -> dict:
    """The first interval certificate of the honest document with a tree of more than 8 nodes."""
    from kernel_docs import problems

    return next(
        p["evidence"]
        for c in honest["conditions"]
        for r, rd in c["readings"].items()
        if rd["evidence"]["kind"] != "closed_form" or "engines" in rd["evidence"]
        for p in problems(honest, c["id"], r)
        if p["evidence"].get("method") == "interval_bnb"
        and p["status"] == "certified"
        and p["evidence"]["regions"][0]["tree"].count(" ") >= 8
    )


def _one_tree(tree: str) -> bool:
    """Whether ``tree`` is exactly one complete tree of splits (0..2, no leading zero) and known
    reasons (the tests' own decoder, not the kernel's)."""
    from kernel_docs import leaves_of

    try:
        leaves = leaves_of(tree)
    except ValueError:
        return False
    ok = {"o", "O", "m", *(f"{c}{j}" for c in "cC" for j in range(5))}
    splits = [t for t in tree.split(" ") if t.isascii() and t.isdigit()]
    return all(leaf.rpartition("/")[2] in ok for leaf in leaves) and set(splits) <= {"0", "1", "2"}


@settings(max_examples=40, deadline=None, suppress_health_check=_SLOW)
@given(data=st.data())
def test_a_tree_edited_node_by_node_is_verified_only_when_it_is_one_tree(
    honest: dict, data: st.DataObject
) -> None:
    """Property: an honest certificate's tree with one to four nodes removed, repeated or
    replaced (TOKENS) is refused (CertificateError) or rejected whenever it is not one complete
    tree of known nodes; when it is, either (the kernel re-checks each leaf)."""
    from rnmpc_verify.certify.evidence import recheck_document

    ev = copy.deepcopy(_big_certificate(honest))
    nodes = ev["regions"][0]["tree"].split(" ")
    for _ in range(data.draw(st.integers(1, 4), label="edits")):
        k = data.draw(st.integers(0, max(len(nodes) - 1, 0)), label="node")
        how = data.draw(st.sampled_from(["drop", "repeat", "replace"]), label="how")
        if how == "drop" and nodes:
            del nodes[k]
        elif how == "repeat" and nodes:
            nodes.insert(k, nodes[k])
        else:
            nodes[k : k + 1] = [data.draw(st.sampled_from(TOKENS), label="new")]
    tree = ev["regions"][0]["tree"] = " ".join(nodes)
    with hang_guard(60, cpu=True):
        try:
            verified = recheck_document(ev).status == "verified"
        except CertificateError:
            verified = False
    assert not verified or _one_tree(tree), tree


# --------------------------------------------------------------------------- expression trees

NAMES = ("x", "y")
LEAF = (
    st.sampled_from([f"Symbol('{n}', real=True)" for n in NAMES] + ["pi", "E"])
    | st.integers(-(2**70), 2**70).map(lambda n: f"Integer({n})")
    | st.sampled_from([2**2047 - 1, 10**300, -(10**600)]).map(lambda n: f"Integer({n})")
    | st.tuples(st.integers(-1000, 1000), st.integers(1, 2**80)).map(lambda t: f"Rational({t[0]}, {t[1]})")
    | st.floats(-1e300, 1e300, allow_nan=False).map(lambda f: f"Float('{f!r}', precision=53)")
)


def _node(kids: st.SearchStrategy[str]) -> st.SearchStrategy[str]:
    nary = st.tuples(st.sampled_from(["Add", "Mul", "Max", "Min"]), st.lists(kids, min_size=2, max_size=6))
    unary = st.tuples(
        st.sampled_from(["sin", "cos", "tan", "atan", "exp", "log", "Abs"]), kids.map(lambda k: [k])
    )
    exponent = LEAF | st.integers(-70, 70).map(lambda n: f"Integer({n})") | kids
    power = st.tuples(st.just("Pow"), st.tuples(kids, exponent).map(list))
    many = st.tuples(st.just("Mul"), st.lists(kids, min_size=50, max_size=400))
    return (nary | unary | power | many).map(lambda t: f"{t[0]}({', '.join(t[1])})")


TREES = st.recursive(LEAF, _node, max_leaves=60)


def _one_leaf_certificate(text: str) -> dict:
    variables = [f"Symbol('{n}', real=True)" for n in NAMES]
    box = [["Integer(-1)", "Rational(1, 2)"], ["Integer(0)", "Integer(2)"]]
    problem = {"name": "p", "description": "d", "claim": "c", "variables": variables, "box": box}
    problem |= {"objective": text, "constraints": []}
    regions = [{"fixed": None, "tree": "o"}]
    return {"kind": "certificate", "method": "interval_bnb", "problem": problem, "regions": regions}


def _tree_exit(text: str) -> int:
    from flint import arb, ctx

    from rnmpc_verify.certify.evidence import recheck_document
    from rnmpc_verify.kernel.arith import NotPolynomial, Undefined, enclose, exact_value, polynomial, sign_at
    from rnmpc_verify.kernel.expr import parse, to_sympy

    try:
        t = parse(text)
    except CertificateError:
        return 2
    point = [Fraction(-1, 3), Fraction(2**2000 + 1, 2**1999)]
    # a tree undefined at the point (0^-1: a division by zero) is the kernel's refusal, Undefined
    try:
        exact_value(t, dict(zip(NAMES, point, strict=True)))
    except Undefined:
        pass
    try:
        sign_at(t, list(NAMES), point)
    except Undefined:
        pass
    old = ctx.prec
    try:
        for prec in (53, 1024):
            ctx.prec = prec
            for mode, env in (
                ("ball", {"x": arb(0, 1), "y": arb(1, 1)}),
                ("ep", {"x": (arb(-1), arb(1)), "y": (arb(0), arb(2))}),
            ):
                try:
                    enclose(t, env, mode)
                except Undefined:
                    pass
    finally:
        ctx.prec = old
    try:
        polynomial(t, list(NAMES))
    except (NotPolynomial, CertificateError):
        pass
    try:
        to_sympy(t)  # a tree sympy cannot build (Max over (-1)**pi) is the kernel's refusal
    except CertificateError:
        pass
    try:
        return 0 if recheck_document(_one_leaf_certificate(text)).status == "verified" else 1
    except CertificateError:
        return 2


def _run_trees(n: int) -> collections.Counter:
    counts: collections.Counter = collections.Counter()

    @settings(max_examples=n, deadline=None, suppress_health_check=_SLOW)
    @given(text=TREES)
    def run(text: str) -> None:
        with hang_guard(60, cpu=True):
            rc = _tree_exit(text)
        counts[rc] += 1
        assert rc in (0, 1, 2)

    run()
    return counts


def test_every_expression_tree_terminates_with_exit_0_1_or_2() -> None:
    """Property: see the module docstring (the kernel's own errors only, and it returns)."""
    counts = _run_trees(60)
    print(f"expression trees (ci): {sum(counts.values())} trees, exit codes {dict(sorted(counts.items()))}")
    assert sum(counts.values()) >= 30


@pytest.mark.slow
@pytest.mark.nightly
def test_expression_trees_nightly() -> None:
    counts = _run_trees(5_000)
    print(
        f"expression trees (nightly): {sum(counts.values())} trees, exit codes {dict(sorted(counts.items()))}"
    )
    assert sum(counts.values()) >= 5_000


def test_atan_of_tan_of_a_huge_integer_is_a_grammar_error_not_an_attribute_error() -> None:
    """Found by the fuzz (dev profile, CI of 3c2e104): atan(tan(n)) for an integer of 600 digits
    makes sympy compare n - k*pi with pi/2, whose TypeError sympy's cache wrapper turns into an
    AttributeError (exit 3); it is the kernel's refusal, and ``recheck`` says so in one line."""
    from rnmpc_verify.certify.evidence import recheck_document
    from rnmpc_verify.kernel.expr import GrammarError, LimitError, parse, to_sympy

    text = f"atan(tan(Integer({16158503035655503650357438 * 10**590 + 5327})))"
    # refused at tan now, before sympy sees it (a periodic function of a constant beyond 2^64)
    with pytest.raises((GrammarError, LimitError)):
        to_sympy(parse(text))
    with pytest.raises(CertificateError):
        recheck_document(_one_leaf_certificate(text))


def test_a_periodic_function_of_a_huge_constant_is_refused_before_sympy() -> None:
    """Found by the nightly expression-tree fuzz: log(tan(exp(10^300))) made sympy reduce the
    argument modulo pi with 10^300 digits of pi (a hang over 60 s of CPU under pytest, a
    RecursionError in mpmath elsewhere). A constant argument of sin, cos or tan beyond 2^64 is the
    kernel's refusal; moderate and symbolic arguments are built as before."""
    from rnmpc_verify.certify.evidence import recheck_document
    from rnmpc_verify.kernel.expr import LimitError, parse, to_sympy

    huge = "Integer(1" + "0" * 300 + ")"
    for text in (f"log(tan(exp({huge})))", f"sin({huge})", "cos(Integer(100000000000000000000))"):
        with hang_guard(20, cpu=True), pytest.raises(LimitError, match="beyond 2"):
            to_sympy(parse(text))
    with hang_guard(20, cpu=True), pytest.raises(CertificateError):
        recheck_document(_one_leaf_certificate(f"log(tan(exp({huge})))"))
    assert str(to_sympy(parse("sin(exp(Integer(40)))"))) == "sin(exp(40))"
    assert (
        str(to_sympy(parse("tan(Add(Symbol('x', real=True), exp(Integer(1000))))"))) == "tan(x + exp(1000))"
    )


def test_a_tree_sympy_cannot_build_is_a_grammar_error_not_a_value_error() -> None:
    """Found by the fuzz (dev profile): Max over (-1)**pi made ``to_sympy`` raise sympy's own
    ValueError ("not comparable"); it is the kernel's refusal, and ``recheck`` says so in one line."""
    from rnmpc_verify.certify.evidence import recheck_document
    from rnmpc_verify.kernel.expr import GrammarError, parse, to_sympy

    text = "Max(Symbol('x', real=True), Pow(Integer(-1), pi))"
    with pytest.raises(GrammarError, match="Max: sympy cannot build it"):
        to_sympy(parse(text))
    with pytest.raises(CertificateError):
        recheck_document(_one_leaf_certificate(text))
