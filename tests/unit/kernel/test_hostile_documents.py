"""Hostile documents and API inputs (issues 22, 24 and 25), one test per reproduction: each is
refused (exit 2), rejected (exit 1) or shown unverified; none is verified, none is an internal
error (exit 3), none hangs (a generous hang guard, never a timing assertion)."""

from __future__ import annotations

import contextlib
import copy
import json
import os
import signal
import socket
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
import sympy as sp
from kernel_docs import cond, leaves_of, problems, recheck_main

from rnmpc_verify.errors import CertificateError

X = "Symbol('x', real=True)"


@contextlib.contextmanager
def hang_guard(seconds: float = 60.0, cpu: bool = False) -> Iterator[None]:
    """Fail (never wait forever) when the body runs past ``seconds``: a guard against a hang,
    far above what the body needs, never a timing assertion. ``cpu``: count the process's CPU
    time, not wall time (an in-process re-check that cannot block: a loaded machine, or a run at
    nice 19, stretches its wall time but not its CPU time; a loop is caught either way)."""

    def expired(*_: Any) -> None:
        raise AssertionError(f"still running after {seconds} s{' of CPU' if cpu else ''}: a hang")

    sig, timer = (signal.SIGPROF, signal.ITIMER_PROF) if cpu else (signal.SIGALRM, signal.ITIMER_REAL)
    old = signal.signal(sig, expired)
    signal.setitimer(timer, seconds)
    try:
        yield
    finally:
        signal.setitimer(timer, 0)
        signal.signal(sig, old)


def _standalone(variables: list[str], box: list[list[str]], objective: str) -> dict[str, Any]:
    problem = {"name": "p", "description": "d", "claim": "c", "variables": variables, "box": box}
    problem |= {"objective": objective, "constraints": []}
    regions = [{"fixed": None, "tree": "o"}]
    return {"kind": "certificate", "method": "interval_bnb", "problem": problem, "regions": regions}


# --------------------------------------------------------------------------- issue 25: binding


def test_a_variable_listed_twice_is_refused() -> None:
    """x in [-10, 10] and again in [0, 1] with claim x - 1 <= 0: the second box stood for the
    first in the cell, and the false claim was verified through the API."""
    from rnmpc_verify.certify.evidence import recheck_document

    box = [["Integer(-10)", "Integer(10)"], ["Integer(0)", "Integer(1)"]]
    with pytest.raises(CertificateError, match="listed twice"):
        recheck_document(_standalone([X, X], box, f"Add({X}, Integer(-1))"))
    once = _standalone([X], box[1:], f"Add({X}, Integer(-1))")  # the same proof, x once: fine
    assert recheck_document(once).status == "verified"


def test_a_duplicate_json_key_is_refused(honest: dict, tmp_path: Path) -> None:
    """ "verdict": "holds", "verdict": "fails": the last key won, a viewer keeping the first
    showed "holds"."""
    raw = json.dumps(honest)
    assert raw.count('"verdict": "fails"') >= 1
    raw = raw.replace('"verdict": "fails"', '"verdict": "holds", "verdict": "fails"', 1)
    rc, out, err = recheck_main(None, tmp_path, raw=raw)
    assert rc == 2 and "appears twice" in err, out + err


def test_an_unknown_key_inside_evidence_is_refused(doc: dict, tmp_path: Path) -> None:
    entry = problems(doc, "assumption3.terminal_decrease", "literal")[0]
    entry["evidence"]["verified_by"] = "the reviewer"
    rc, _, err = recheck_main(doc, tmp_path)
    assert rc == 2 and "unknown key 'verified_by'" in err, err
    doc2 = copy.deepcopy(doc)
    del entry["evidence"]["verified_by"]
    problems(doc2, "assumption3.terminal_decrease", "literal")[0]["checked"] = True
    rc, _, err = recheck_main(doc2, tmp_path)
    assert rc == 2 and "unknown key 'checked'" in err, err


def test_an_unknown_key_beside_a_certificates_tree_is_refused(doc: dict, tmp_path: Path) -> None:
    """Schema 3's leaf list (or any note) kept beside a region's tree is refused, not ignored."""
    entry = next(
        e for e in problems(doc, "assumption3.terminal_decrease", "structural") + problems(
            doc, "theorem1.terminal_invariance", "structural")
        if e["evidence"].get("method") == "interval_bnb" and e["evidence"].get("regions")
    )
    entry["evidence"]["regions"][0]["leaves"] = ["/o"]
    rc, _, err = recheck_main(doc, tmp_path)
    assert rc == 2 and ".regions[0]: unknown key 'leaves'" in err and len(err.strip().splitlines()) == 1, err


def test_design_source_is_checked_or_shown_as_a_label(doc: dict, tmp_path: Path) -> None:
    """`preset:tase2024 with mpc.dt=0.01` on the unmodified preset was re-checked silently."""
    from rnmpc_verify.kernel.recheck import REJECTED, _check_source

    doc["design"]["source"] = "preset:tase2024 with mpc.dt=0.01"
    rc, out, _ = recheck_main(doc, tmp_path)
    assert (
        rc == 0
        and "design.source 'preset:tase2024 with mpc.dt=0.01': the writer's label, not verified" in out
    )
    line, note = _check_source("preset:tase2024", "0" * 64)  # a preset's name on another design
    assert line is not None and line.status == REJECTED and note is None
    assert _check_source("preset:tase2024", doc["design_sha256"]) == (None, None)


def _downgrade(doc: dict, keep_point: bool, readings: tuple[str, ...]) -> tuple[dict, int]:
    """Every for-all "fails" of ``readings`` rewritten as "inconclusive", consistent in every
    field the kernel rebuilds (as ``conclude`` writes them): each refuted problem says
    inconclusive, its evidence "sampled" (its point kept, or dropped)."""
    from rnmpc_verify.design import design_from_dict
    from rnmpc_verify.kernel.claims import rebuild

    d = copy.deepcopy(doc)
    design = design_from_dict(d["design_file"], source=d["design"]["source"])
    n = 0
    for r in readings:
        rebuilt = {c.id: c for c in rebuild(design, r)}
        for c in d["conditions"]:
            rd = c["readings"].get(r)
            if rd is None or rd["verdict"] != "fails" or rd["evidence"]["kind"] != "counterexample":
                continue
            ev = rd["evidence"]
            for p in ev["problems"]:
                if p["status"] == "refuted":
                    p["status"] = "inconclusive"
                    if keep_point:
                        p["evidence"]["kind"] = "sampled"
                    else:
                        p["evidence"] = {"kind": "sampled", "method": "falsification", "samples": 1}
                        p["evidence"] |= {"feasible_samples": 1, "local_starts": 0, "max_found": None}
                        p["evidence"]["exact_checks"] = 0
            ev["kind"] = "sampled"
            counts = {"problems": len(ev["problems"]), "refuted": 0}
            counts["certified"] = sum(p["status"] == "certified" for p in ev["problems"])
            rc = rebuilt[c["id"]]
            res = rc.cond.conclude(rc.ctx, "inconclusive", None, ev, counts)
            new = {"verdict": res.verdict, "values": res.values, "margin": res.margin}
            new |= {"evidence": res.evidence, "derivation": res.latex(), "summary": rc.cond.summary(res)}
            rd.update(json.loads(json.dumps(new, default=float)))
            n += 1
    return d, n


def test_a_fails_downgraded_to_inconclusive_is_not_verified(honest: dict) -> None:
    """All 7 for-all "fails" of the preset rewritten as "inconclusive", each still carrying its
    exact counterexample, re-checked as 26 of 26 verified. Now each is rejected: its own point
    refutes the claim; and where one reading keeps the counterexample of a statement the
    other leaves open, the open one is rejected too."""
    from rnmpc_verify.kernel import REJECTED, recheck_check_document

    forged, n = _downgrade(honest, keep_point=True, readings=("literal", "structural"))
    assert n == 7
    rep = recheck_check_document(forged)
    bad = [x for x in rep.lines if x.status == REJECTED]
    assert rep.exit_code == 1 and len(bad) == 7, rep.render()
    assert all("counterexample" in x.message and "the claim fails" in x.message for x in bad)
    half, n = _downgrade(honest, keep_point=False, readings=("literal",))
    rep = recheck_check_document(half)
    bad = {x.condition for x in rep.lines if x.status == REJECTED}
    assert rep.exit_code == 1 and {"theorem1.terminal_invariance", "terminal.input_admissible"} <= bad


@pytest.mark.parametrize(
    "edit",
    [
        lambda ev: ev.update(lhs="1" + "0" * 100),
        lambda ev: ev.update(inequality="the vehicle hits the seafloor <= 0"),
        lambda ev: ev.update(rhs="-1"),
        lambda ev: ev["constraints_at_point"][0].update(value="-1000"),
        lambda ev: ev["constraints_at_point"][0].update(constraint="nothing <= 0"),
    ],
)
def test_what_a_counterexample_shows_is_its_own(doc: dict, tmp_path: Path, edit: Any) -> None:
    """The inequality, lhs, rhs and constraint values a reader sees beside a counterexample
    were never compared with the point: each edit now rejects the claim."""
    entry = problems(doc, "terminal.input_admissible", "literal")[0]
    assert entry["status"] == "refuted" and entry["evidence"]["constraints_at_point"]
    edit(entry["evidence"])
    rc, out, _ = recheck_main(doc, tmp_path)
    assert rc == 1 and "terminal.input_admissible[literal]" in out.split("rejected", 1)[-1], out


def test_public_recheck_file_binds_claims(doc: dict, tmp_path: Path) -> None:
    """rv.recheck_file verified the proofs of a document with forged verdicts ("58 verified");
    now it is the bound re-check, and the proof-only walk says so in its name."""
    import rnmpc_verify as rv
    from rnmpc_verify.certify.evidence import check_proofs_file

    cond(doc, "eq33.horizon")["readings"]["literal"]["verdict"] = "fails"
    f = tmp_path / "forged.json"
    f.write_text(json.dumps(doc))
    rep = rv.recheck_file(f)
    assert isinstance(rep, rv.RecheckReport) and rep.exit_code == 1
    assert any(x.condition == "eq33.horizon" and x.status == "rejected" for x in rep.lines)
    assert "bound" not in (check_proofs_file.__doc__ or "").split(".")[0]
    assert "Proof-only" in (check_proofs_file.__doc__ or "")


# --------------------------------------------------------------------------- issue 25: cost


def test_an_exponent_is_bounded_whatever_its_tree() -> None:
    """Pow(b, Mul(Integer(a), Integer(c))) passed the literal-exponent limit; to_sympy and
    exact_value then computed the power."""
    from rnmpc_verify.kernel.expr import LimitError, parse

    with hang_guard():
        for text in (
            f"Pow({X}, Mul(Integer({10**300}), Integer({10**300})))",
            f"Pow(Integer(3), Mul(Integer({10**5}), Integer({10**5})))",
            f"Pow({X}, Add(Integer(60), Integer(5)))",
        ):
            with pytest.raises(LimitError, match="exponent"):
                parse(text)
        assert parse(f"Pow({X}, Mul(Integer(2), Integer(3)))")[0] == "Pow"  # 6: within the limit


def test_a_large_product_is_enclosed_not_computed_exactly() -> None:
    from rnmpc_verify.kernel.arith import exact_value, sign_at
    from rnmpc_verify.kernel.expr import LimitError, parse

    with hang_guard():
        with pytest.raises(LimitError, match="bits"):
            parse("Mul(" + ", ".join([f"Pow(Integer({2**2000 + 1}), Integer(64))"] * 20) + ")")
        t = parse("Mul(" + ", ".join([X] * 5000) + ")")
        big = {"x": __import__("fractions").Fraction(2**2047 + 1)}
        assert exact_value(t, big) is None  # its size is bounded first: arb encloses it instead
        assert sign_at(t, ["x"], [big["x"]])[0] == 1


def test_polynomial_degree_is_bounded_before_expansion() -> None:
    """x**(10**9) reached sos_check.polynomial_form, which expanded it before checking."""
    from rnmpc_verify.certify.problem import ForallProblem
    from rnmpc_verify.kernel.arith import NotPolynomial, polynomial
    from rnmpc_verify.kernel.expr import parse
    from rnmpc_verify.kernel.sos_check import polynomial_form

    x = sp.Symbol("x", real=True)
    box = ((sp.Integer(-1), sp.Integer(1)),)
    with hang_guard():
        for obj in (x ** (10**9), sp.sin(10**9 * x), (x + 1) ** 100 * (x - 1) ** 100):
            p = ForallProblem(name="p", description="d", variables=(x,), box=box, objective=obj)
            assert polynomial_form(p) is None
        with pytest.raises(NotPolynomial):
            polynomial(parse("Mul(" + ", ".join([f"Add({X}, Integer(1))"] * 200) + ")"), ["x"])
    ok = ForallProblem(name="p", description="d", variables=(x,), box=box, objective=x**2 - 1)
    assert polynomial_form(ok) is not None


def test_float_conversions_are_outward_and_overflow_safe() -> None:
    """certify.decide raised OverflowError on an objective above 1.8e308 (arith.float_up)."""
    import math
    import sys

    from flint import arb

    from rnmpc_verify.certify import ForallProblem, decide
    from rnmpc_verify.certify.evidence import recheck_document
    from rnmpc_verify.kernel.arith import float_down, float_up

    big = arb(10) ** 400
    assert float_up(big) == math.inf and float_down(big) == sys.float_info.max
    assert float_up(-big) == -sys.float_info.max and float_down(-big) == -math.inf
    tiny = arb(10) ** -400
    assert 0 < float_up(tiny) and float_down(tiny) == 0 and float_up(-tiny) == 0
    x = sp.Symbol("x", real=True)
    box = ((sp.Integer(0), sp.Integer(1)),)
    p = ForallProblem(
        name="big", description="d", variables=(x,), box=box, objective=x * sp.Integer(10) ** 400 + 1
    )
    d = decide(p, budget_s=0.5)
    assert d.status == "refuted" and d.max_found == sys.float_info.max
    assert recheck_document(json.loads(json.dumps(d.evidence))).status == "verified"


# --------------------------------------------------------------------------- issue 22: files


def _leaf_entries(doc: dict) -> list[dict]:
    """The problem entries whose interval certificate has more than 4 leaves in one region."""
    out = []
    for c in doc["conditions"]:
        for r, rd in c["readings"].items():
            if rd["evidence"]["kind"] == "closed_form" and "engines" not in rd["evidence"]:
                continue
            for p in problems(doc, c["id"], r):
                ev = p["evidence"]
                if ev.get("method") == "interval_bnb" and p["status"] == "certified":
                    if len(ev["regions"]) == 1 and len(leaves_of(ev["regions"][0]["tree"])) > 4:
                        out.append(p)
    assert out, "the preset has interval certificates with leaves"
    return out


def _leaf_entry(doc: dict) -> dict:
    return _leaf_entries(doc)[0]["evidence"]


def test_unicode_digits_in_a_leaf_are_refused_or_rejected(doc: dict, tmp_path: Path) -> None:
    """int() reads '²³', '①' and '٣' as digits: a split node or a leaf's reason holding them
    gave ValueError (or, '٣' read as 3, split another coordinate than the one written)."""
    for digits in ("²³", "①", "٣", "1٣"):
        d = copy.deepcopy(doc)
        reg = _leaf_entry(d)["regions"][0]
        tokens = reg["tree"].split(" ")
        assert tokens[0].isdigit()  # a root split: its coordinate written in other digits
        reg["tree"] = " ".join([digits, *tokens[1:]])
        rc, _, err = recheck_main(d, tmp_path)
        assert rc == 2 and f"bad node {digits!r} (node 1)" in err, (digits, err)
    doc2 = copy.deepcopy(doc)
    reg = _leaf_entry(doc2)["regions"][0]
    tokens = reg["tree"].split(" ")
    k = next(k for k, t in enumerate(tokens) if not t.isdigit())
    tokens[k] = "c①"
    reg["tree"] = " ".join(tokens)
    rc, out, _ = recheck_main(doc2, tmp_path)
    assert rc == 1 and "has an unknown reason 'c①'" in out, out


def test_deep_nesting_is_refused(honest: dict, tmp_path: Path) -> None:
    """Evidence nested 900 deep gave RecursionError; a fix nested 900 deep re-checked."""
    deep = "[" * 900 + "]" * 900
    raw = json.dumps(honest).replace('"fix": []', f'"fix": [{deep}]', 1)
    assert deep in raw
    rc, _, err = recheck_main(None, tmp_path, raw=raw)
    assert rc == 2 and "nested deeper" in err, err
    raw = json.dumps(honest).replace('"notes": [', f'"notes": [{deep}, ', 1)
    rc, _, err = recheck_main(None, tmp_path, raw=raw)
    assert rc == 2 and "nested deeper" in err, err


def _recheck_file(path: Path) -> tuple[int, str]:
    import io

    from rnmpc_verify.cli import main

    err = io.StringIO()
    rc = main(["recheck", str(path)], out=io.StringIO(), err=err)
    return rc, err.getvalue()


def test_special_files_are_refused_before_reading(tmp_path: Path) -> None:
    """A symlink to /dev/zero gave MemoryError, a FIFO never returned."""
    with hang_guard():
        zero = tmp_path / "zero.json"
        zero.symlink_to("/dev/zero")
        fifo = tmp_path / "fifo.json"
        os.mkfifo(fifo)
        sock_path = tmp_path / "s.json"
        sock = socket.socket(socket.AF_UNIX)
        sock.bind(str(sock_path))
        try:
            for f in (zero, fifo, sock_path, tmp_path):
                rc, err = _recheck_file(f)
                assert rc == 2 and err.count("\n") == 1, (f, err)
                assert "not a regular file" in err or "is a directory" in err or "cannot read" in err, err
        finally:
            sock.close()


def test_a_file_over_the_size_limit_is_refused(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from rnmpc_verify.kernel import recheck

    f = tmp_path / "big.json"
    f.write_text("[" + "0," * 600 + "0]")
    monkeypatch.setattr(recheck, "MAX_FILE_BYTES", 1000)
    rc, err = _recheck_file(f)
    assert rc == 2 and "over the limit of 1000" in err, err


def test_design_files_get_the_same_guard(tmp_path: Path) -> None:
    from rnmpc_verify.design import load_design
    from rnmpc_verify.errors import DesignError

    with hang_guard():
        fifo = tmp_path / "d.toml"
        os.mkfifo(fifo)
        with pytest.raises(DesignError, match="not a regular file"):
            load_design(fifo)
        zero = tmp_path / "z.toml"
        zero.symlink_to("/dev/zero")
        with pytest.raises(DesignError, match="not a regular file"):
            load_design(zero)


# --------------------------------------------------------------------------- issue 24


def test_a_fabricated_fix_is_shown_unverified(doc: dict, tmp_path: Path) -> None:
    """A fix "set X to V -- breaks nothing" re-checked under a "26 of 26 verified" banner."""
    rd = cond(doc, "eq33.horizon")["readings"]["literal"]
    rd["fix"] = [
        {"parameter": "mpc.dt", "value": 1e-9, "edit": {"param": "mpc.dt", "action": "set"}, "breaks": []}
    ]
    rc, out, _ = recheck_main(doc, tmp_path)
    assert "fixes: not verified" in out, out
    assert doc["fix_status"] == "advice"  # the document says its fixes are advice


def test_a_dense_gram_matrix_over_the_work_limit_is_refused_before_the_psd_check() -> None:
    """A dense 400 x 400 Gram matrix, not PSD at the last pivot, ran for minutes."""
    from rnmpc_verify.certify.problem import ForallProblem
    from rnmpc_verify.kernel.expr import LimitError
    from rnmpc_verify.kernel.sos_check import monomials, polynomial_form, recheck_sos

    xs = sp.symbols("x1:8", real=True)
    box = tuple((sp.Integer(-1), sp.Integer(1)) for _ in xs)
    p = ForallProblem(name="p", description="d", variables=xs, box=box, objective=-sum(v**2 for v in xs) - 1)

    def doc(basis: list) -> dict:
        n = len(basis)
        gram = [["1" if i != j or i < n - 1 else "-1" for j in range(n)] for i in range(n)]
        one = {"basis": [[0] * 7], "gram": [["0"]]}  # a 1 x 1 multiplier per fact of the box
        return {
            "half_degree": 3,
            "sigma0": {"basis": [list(m) for m in basis], "gram": gram},
            "multipliers": [one] * len(polynomial_form(p).nonneg),
        }

    with hang_guard():
        with pytest.raises(LimitError):  # 400 monomials: repeated (7 variables have 120 of degree <= 3)
            recheck_sos(doc((monomials(7, 3) * 4)[:400]), p, "ev")
        with pytest.raises(LimitError, match="Gram"):  # 120 distinct ones: over the work limit
            recheck_sos(doc(monomials(7, 3)), p, "ev")


def test_a_dense_gram_matrix_in_a_document_is_refused_before_the_psd_check(doc: dict, tmp_path: Path) -> None:
    """The issue's document: an SOS certificate in a check document whose sigma0 is a dense
    400 x 400 integer Gram matrix, positive on the diagonal but -1 at the last pivot (the exact
    LDL^T ran for minutes before it reached the pivot). Recheck refuses it by the Gram work it
    states, exit 2, before any claim is rebuilt (a generous hang guard, not a timing)."""
    e = _leaf_entries(doc)[0]
    nv = len(e["evidence"]["problem"]["variables"])
    n = 400
    gram = [[str(10**6) if i == j else str(7 + (i + j) % 5) for j in range(n)] for i in range(n)]
    gram[n - 1][n - 1] = "-1"
    e["method"] = "sos"
    e["evidence"] = {
        "kind": "certificate",
        "method": "sos",
        "problem": e["evidence"]["problem"],
        "half_degree": 4,
        "sigma0": {"basis": [[0] * nv] * n, "gram": gram},
        "multipliers": [],
    }
    with hang_guard(60):
        rc, out, err = recheck_main(doc, tmp_path)
    assert rc == 2 and "Gram matrices of sizes [400]" in err, (out[-300:], err)


def _split_along(d: str, reason: str, depth: int) -> list[str]:
    """A complete tree ``depth`` deep that halves coordinate ``d`` at every node, in preorder."""
    if depth == 0:
        return [reason]
    below = _split_along(d, reason, depth - 1)
    return [d, *below, *below]


def test_many_leaves_at_high_precision_are_refused_before_any_is_checked(doc: dict, tmp_path: Path) -> None:
    """146 652 leaves at 4 096 bits with sup_bound just below the proved bound ran for minutes:
    here every leaf of 8 honest certificates is bisected 8 more times along a coordinate it was
    split on (each leaf still proves its cell), at 4 096 bits, with sup_bound just below."""
    entries = _leaf_entries(doc)[:8]
    total = 0
    for p in entries:
        ev = p["evidence"]
        ev["precision_bits"] = ev["endpoint_precision_bits"] = 4096
        tokens = ev["regions"][0]["tree"].split(" ")
        d = tokens[0]  # the root's coordinate: every leaf was split on it
        assert d.isdigit()
        # each leaf a complete tree 8 deep along d, with the leaf's reason at its 256 leaves
        ev["regions"][0]["tree"] = " ".join(
            t if t.isdigit() else " ".join(_split_along(d, t, 8)) for t in tokens
        )
        total += len(leaves_of(ev["regions"][0]["tree"]))
        p["sup_bound"] = p["sup_bound"] - 1e-300 if p["sup_bound"] else -1e-300
    assert total > 100_000
    with hang_guard(120):
        rc, _, err = recheck_main(doc, tmp_path)
    assert rc == 2 and "units of enclosure work" in err, err


def test_the_cpu_hang_guard_counts_cpu_time_not_the_clock() -> None:
    """The fuzz's guard (cpu=True): a body that waits without computing (a starved process, here
    a sleep) is not a hang; a body that computes for ever is caught."""
    import time

    with hang_guard(0.2, cpu=True):
        time.sleep(0.5)
    with pytest.raises(AssertionError, match="s of CPU: a hang"), hang_guard(0.2, cpu=True):
        while True:
            pass
