"""Known-answer tests of every certificate engine, evidence re-checks and tampering."""

from __future__ import annotations

import copy
import json
from fractions import Fraction

import pytest
import sympy as sp
from certify_cases import CASES, terminal_decrease

from rnmpc_verify.certify import decide
from rnmpc_verify.certify.evidence import FAILED, VERIFIED, recheck_document, recheck_tree
from rnmpc_verify.certify.falsify import falsify
from rnmpc_verify.certify.interval import interval_decide, recheck_certificate
from rnmpc_verify.certify.problem import CERTIFIED, REFUTED, UNDECIDED
from rnmpc_verify.certify.sos import exact_psd, recheck_sos, sos_decide
from rnmpc_verify.cli import main
from rnmpc_verify.errors import CertificateError
from rnmpc_verify.kernel.certs import check_interval
from rnmpc_verify.kernel.claims import Claim

TRUE = [k for k, c in CASES.items() if c.holds and k != "curve_zero"]
FALSE = [k for k, c in CASES.items() if not c.holds]


def exact_violation(problem, point: dict[str, str]) -> sp.Expr:
    """Independent exact re-evaluation (sympy, 50 digits) of a counterexample."""
    env = {v: sp.Rational(point[str(v)]) for v in problem.variables}
    for (lo, hi), v in zip(problem.box, problem.variables, strict=True):
        assert sp.sympify(lo) <= env[v] <= sp.sympify(hi)
    for g in problem.constraints:
        assert sp.N(sp.nsimplify(g).xreplace(env), 50) <= 0
    val = sp.N(sp.sympify(problem.objective).xreplace(env), 50)
    assert val > 0
    return val


@pytest.mark.parametrize("key", TRUE)
def test_interval_certifies_true_statements(key):
    case = CASES[key]
    d = interval_decide(case.problem, budget_s=5.0)
    assert d.status == CERTIFIED, (key, d.notes)
    assert d.sup_bound is not None and d.sup_bound <= 0
    ok, msg = recheck_certificate(d.evidence, case.problem)
    assert ok, msg
    assert recheck_document(json.loads(json.dumps(d.evidence))).status == VERIFIED


@pytest.mark.parametrize("key", FALSE)
def test_engines_refute_false_statements_with_exact_violation(key):
    case = CASES[key]
    for d in (falsify(case.problem, budget_s=2.0), interval_decide(case.problem, budget_s=5.0)):
        assert d.status == REFUTED, (key, d.method)
        val = exact_violation(case.problem, d.evidence["point"])
        assert abs(float(val) - d.evidence["lhs_float"]) <= 1e-9 * (1 + abs(float(val)))
        assert recheck_document(json.loads(json.dumps(d.evidence))).status == VERIFIED


def test_zero_on_a_curve_is_inconclusive_not_wrong():
    d = interval_decide(CASES["curve_zero"].problem, budget_s=0.5)
    assert d.status == UNDECIDED
    assert 0 < d.undecided_fraction < 0.2


@pytest.mark.parametrize("key", TRUE)
def test_falsification_never_refutes_a_true_statement(key):
    assert falsify(CASES[key].problem, budget_s=1.0).status == UNDECIDED


@pytest.mark.parametrize("key", ["disc_tight", "disc_constraint_true", "cos_bound"])
def test_sos_certificate_is_exact_and_rechecks(key):
    case = CASES[key]
    d = sos_decide(case.problem, budget_s=20.0)
    assert d.status == CERTIFIED, d.notes
    doc = json.loads(json.dumps(d.evidence))
    assert recheck_sos(doc, case.problem)[0]
    # a perturbed Gram entry breaks the identity: the re-check is exact, not numerical
    bad = copy.deepcopy(doc)
    g = bad["sigma0"]["gram"]
    g[0][0] = str(Fraction(g[0][0]) + Fraction(1, 10**12))
    assert recheck_document(bad).status == FAILED


@pytest.mark.parametrize("key", FALSE)
def test_sos_never_certifies_false_statement(key):
    assert sos_decide(CASES[key].problem, budget_s=5.0).status != CERTIFIED


def test_exact_psd():
    F = Fraction
    assert exact_psd([[F(1), F(1)], [F(1), F(1)]])
    assert not exact_psd([[F(1), F(1)], [F(1), F(1) - F(1, 10**15)]])
    assert not exact_psd([[F(0), F(1)], [F(1), F(5)]])


def test_interval_certificate_tampering_is_caught():
    case = CASES["disc_constraint_true"]
    doc = json.loads(json.dumps(interval_decide(case.problem, budget_s=5.0).evidence))
    nodes = doc["regions"][0]["tree"].split(" ")
    assert "c0" in nodes and "o" in nodes
    dropped = copy.deepcopy(doc)
    dropped["regions"][0]["tree"] = " ".join(nodes[:-1])  # its last leaf: the tree ends early
    assert recheck_document(dropped).status == FAILED
    relabelled = copy.deepcopy(doc)
    i = nodes.index("c0")
    relabelled["regions"][0]["tree"] = " ".join([*nodes[:i], "o", *nodes[i + 1 :]])
    assert recheck_document(relabelled).status == FAILED
    # the same leaves do not prove a stronger (false) claim
    stronger = copy.deepcopy(doc)
    stronger["problem"]["objective"] = sp.srepr(sp.sympify(case.problem.objective) + sp.Rational(1, 5))
    assert recheck_document(stronger).status == FAILED


def test_homogeneous_reduction_rechecks_and_rejects_a_false_degree():
    p = terminal_decrease()
    d = interval_decide(p, budget_s=10.0)
    assert d.status == CERTIFIED and d.evidence["reduction"]["degree"] == 2
    doc = json.loads(json.dumps(d.evidence))
    assert recheck_document(doc).status == VERIFIED
    # a face's tree that halves the coordinate the face fixes (both halves the honest tree)
    reg = next(r for r in doc["regions"] if r["fixed"] is not None)
    split = copy.deepcopy(doc)
    r = split["regions"][doc["regions"].index(reg)]
    r["tree"] = f"{reg['fixed'][0]} {reg['tree']} {reg['tree']}"
    v = check_interval(split, Claim.of(p), "doc")
    assert not v.ok and v.message.endswith(
        "the tree is not a certificate of the box: node '' splits a fixed coordinate"
    )
    doc["reduction"]["degree"] = 1
    assert recheck_document(doc).status == FAILED


def test_counterexample_moved_point_fails():
    d = falsify(CASES["disc_false"].problem, budget_s=1.0)
    doc = json.loads(json.dumps(d.evidence))
    doc["point"] = {"x": "0", "y": "0"}
    assert recheck_document(doc).status == FAILED


def test_mutation_terminal_gain_flips_the_verdict():
    """Across the boundary of Eq. (21) in k1 (cos(pi/4) k1 + ... changes sign) the verdict flips."""
    good = decide(terminal_decrease(k1=-1.0), budget_s=4.0)
    bad = decide(terminal_decrease(k1=-0.05), budget_s=4.0)
    assert good.status == CERTIFIED
    assert bad.status == REFUTED
    exact_violation(terminal_decrease(k1=-0.05), bad.evidence["point"])
    worse_weights = decide(terminal_decrease(q=(0.3, 0.06, 0.06)), budget_s=4.0)
    assert worse_weights.status == REFUTED


def test_decide_respects_budget_and_reports_undecided_share():
    """The budget is counted work (certify/work.py), never a time: the interval search stops at the
    cells its share buys (no SOS here: the problem is not polynomial, so it gets the 0.9 s after
    falsification's 0.1 s)."""
    from rnmpc_verify.certify.work import boxes

    d = decide(CASES["curve_zero"].problem, budget_s=1.0)
    assert d.status == UNDECIDED
    assert 0 < d.evidence["interval"]["boxes_processed"] <= boxes(0.9)
    assert 0 < d.undecided_fraction < 1
    assert d.evidence["kind"] == "sampled"


def test_recheck_tree_and_cli(tmp_path, capsys):
    docs = [decide(CASES[k].problem, budget_s=2.0).evidence for k in ("disc_constraint_true", "disc_false")]
    check_like = {
        "design": {},
        "conditions": [
            {"id": "a", "readings": {"literal": {"evidence": docs[0]}, "structural": {"evidence": docs[1]}}}
        ],
    }
    good = tmp_path / "good.json"
    good.write_text(json.dumps(check_like))
    results = recheck_tree(check_like)
    assert [r.status for r in results] == [VERIFIED, VERIFIED]
    import io

    # an evidence document alone states its own claim: the CLI binds claims, so it refuses it
    err = io.StringIO()
    assert main(["recheck", str(good)], out=io.StringIO(), err=err) == 2
    assert "not a check document" in err.getvalue()
    bad_doc = copy.deepcopy(check_like)
    bad_doc["conditions"][0]["readings"]["structural"]["evidence"]["point"] = {"x": "0", "y": "0"}
    assert [r.status for r in recheck_tree(bad_doc)] == [VERIFIED, FAILED]
    junk = tmp_path / "junk.json"
    junk.write_text("{not json")
    err = io.StringIO()
    assert main(["recheck", str(junk)], out=io.StringIO(), err=err) == 2
    assert "not JSON" in err.getvalue()
    empty = tmp_path / "empty.json"
    empty.write_text("{}")
    assert main(["recheck", str(empty)], out=io.StringIO(), err=io.StringIO()) == 2


def test_problem_parsing_rejects_code():
    doc = json.loads(json.dumps(falsify(CASES["disc_false"].problem, budget_s=1.0).evidence))
    doc["problem"]["objective"] = "__import__('os').system('true')"
    with pytest.raises(CertificateError):
        recheck_document(doc)


def test_decide_reports_progress_by_stage():
    seen = []
    d = decide(
        CASES["curve_zero"].problem, budget_s=0.5, progress=lambda stage, frac: seen.append((stage, frac))
    )
    stages = [s for s, _ in seen]
    assert stages[0] == "falsification" and "interval branch and bound" in stages and stages[-1] == "done"
    assert all(0 <= f <= 1 for _, f in seen)
    assert d.evidence["undecided_fraction"] == d.undecided_fraction


def test_decide_rejects_a_non_positive_budget():
    with pytest.raises(ValueError):
        decide(CASES["disc_false"].problem, budget_s=0.0)
    with pytest.raises(ValueError):
        decide(CASES["disc_false"].problem, budget_s=float("nan"))


def test_falsifier_takes_huge_exact_constants_inside_min_and_max() -> None:
    """A leg-switch claim on legs with millimetre waypoints: sqrt of a 75-bit integer inside a
    Min/Max clip inside sin, which ``evalf`` leaves exact and numpy cannot take (a crash on a
    valid design before the fix). The counterexample found is still re-checked exactly."""
    from rnmpc_verify.certify.problem import ForallProblem

    x = sp.Symbol("x", real=True)
    c = sp.sqrt(sp.Integer(22492541181119558448605)) / 10**11  # ~1.4998
    clip = sp.sin(sp.Min(sp.Rational(1, 2), sp.Max(-sp.Rational(1, 2), c * x)))
    p = ForallProblem(
        name="clip",
        variables=(x,),
        box=((sp.Integer(-1), sp.Integer(1)),),
        objective=clip - sp.Rational(1, 4),
        constraints=(),
    )
    fz = falsify(p, budget_s=1.0)
    assert fz.status == REFUTED
    assert fz.evidence["kind"] == "counterexample"


def test_the_engines_cell_ends_are_box_points_at_the_current_precision() -> None:
    """IntervalEngine.enclose remembers cell ends per precision: each is box_point's ball at the
    precision in force (a 53-bit end is not reused at 256 bits), a degenerate side one point."""
    import random
    from fractions import Fraction

    import sympy as sp
    from flint import ctx

    from rnmpc_verify.certify._expr import box_point
    from rnmpc_verify.certify.interval import IntervalEngine
    from rnmpc_verify.certify.problem import ForallProblem

    a, b = sp.symbols("a b", real=True)
    prob = ForallProblem(
        name="ends",
        variables=(a, b),
        box=((-sp.pi, sp.Rational(1, 3)), (sp.Integer(0), sp.E)),
        objective=a * b - 5,
        constraints=(),
        description="cell ends",
    )
    eng = IntervalEngine(prob)
    rng = random.Random(3)
    old = ctx.prec
    try:
        for prec in (53, 256, 53):
            ctx.prec = prec
            for _ in range(30):
                k = rng.randint(0, 12)
                t0 = Fraction(rng.randint(0, 2**k), 2**k)
                t1 = min(Fraction(1), t0 + Fraction(1, 2**k))
                got = eng.enclose([(t0, t1), (t1, t1)])
                want0 = box_point(eng.lo[0], eng.hi[0], t0)
                if t1 != t0:
                    want0 = want0.union(box_point(eng.lo[0], eng.hi[0], t1))
                want1 = box_point(eng.lo[1], eng.hi[1], t1)
                for g, w in zip(got, (want0, want1), strict=True):
                    assert (g.mid().str(60), g.rad().str(10)) == (w.mid().str(60), w.rad().str(10))
    finally:
        ctx.prec = old
