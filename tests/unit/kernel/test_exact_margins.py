"""Closed forms settled exactly: each condition's margin terms at designs within +-1e-12
(relative) of their boundary get the true sign or stay unsettled, and a tampered value or a
verdict the exact terms contradict is rejected."""

from __future__ import annotations

import copy
from dataclasses import dataclass, replace
from typing import Any

import mpmath
import pytest
import sympy as sp
from kernel_docs import cond

from rnmpc_verify.design import load_preset
from rnmpc_verify.kernel import recheck_check_document
from rnmpc_verify.kernel.margins import Term, settle, term_sign
from rnmpc_verify.theory import registry
from rnmpc_verify.theory.common import ReadingResult
from rnmpc_verify.theory.condition import Condition, ReadingContext

mpmath.mp.dps = 60
TINY = mpmath.mpf("1e-12")


def _settle(design: Any, cid: str, reading: str) -> str | None:
    c = registry.get(cid)
    return settle(c.exact_margins(ReadingContext(design, reading)))[0]


def _dec(x: mpmath.mpf) -> float:
    """A decimal file value with 17 significant digits (its exact value is what is checked)."""
    return float(mpmath.nstr(x, 17))


def _truth(x: float, exact: mpmath.mpf) -> int:
    """The sign of (decimal x - exact), in 60 digits (x's decimal is the file's exact value)."""
    d = mpmath.mpf(repr(x)) - exact
    return (d > 0) - (d < 0)


def _agree(got: str | None, sign: int, strict: bool) -> bool:
    if got is None:  # unsettled is allowed, never a wrong answer
        return True
    holds = sign > 0 or (sign == 0 and not strict)
    return got == ("holds" if holds else "fails")


@pytest.mark.parametrize("side", [-1, 1])
def test_lemma2_eigen_order_at_an_irrational_tie(side: int) -> None:
    """lambda_min(P) against lambda_max(Q) of a full Q, whose top eigenvalue 0.055 + sqrt(1.25e-4)
    is irrational: P one part in 1e12 above or below it."""
    lam = mpmath.mpf("0.055") + mpmath.sqrt(mpmath.mpf("0.000125"))
    p = _dec(lam * (1 + side * TINY))
    d = load_preset().replace("mpc.Q", [[0.06, 0.01, 0.0], [0.01, 0.05, 0.0], [0.0, 0.0, 0.04]])
    d = d.replace("mpc.P", [p, p, p])
    for reading in ("literal", "structural"):
        got = _settle(d, "lemma2.cost_bounds", reading)
        assert got is not None  # 1e-12 is far above the enclosures' width
        assert _agree(got, _truth(p, lam), strict=True), (reading, got)


def test_lemma2_equal_eigenvalues_is_exactly_zero_and_fails() -> None:
    """lambda(P) = lambda_max(Q) exactly: the strict inequality fails, proved by the exact 0."""
    d = load_preset().replace("mpc.P", [0.06, 0.06, 0.06])
    assert _settle(d, "lemma2.cost_bounds", "structural") == "fails"


@pytest.mark.parametrize("side", [-1, 1])
@pytest.mark.parametrize("reading", ["literal", "structural"])
def test_eq33_at_the_sonar_range_boundary(side: int, reading: str) -> None:
    """(33) with R_sonar within 1e-12 of N sqrt(u_bar^2 + w_bar^2) dt (literal) or of the
    structural reach (N u_bar dt + R + d_min + r_{N-1} - l_B)."""
    base = load_preset()
    n, dt, u, w = base.mpc.horizon, mpmath.mpf(1), mpmath.mpf(20), mpmath.mpf(2)
    if reading == "literal":
        edge = n * mpmath.sqrt(u**2 + w**2) * dt
    else:  # r_{N-1} = (N-1) w_bar dt (the structural radius of the preset), view = l_B + R_sonar
        edge = n * u * dt + mpmath.mpf("8.76") + 7 + (n - 1) * w * dt - mpmath.mpf("5.2")
    r = _dec(edge * (1 + side * TINY))
    got = _settle(base.replace("sonar.range", r), "eq33.horizon", reading)
    assert got is not None and _agree(got, _truth(r, edge), strict=False)


@pytest.mark.parametrize("side", [-1, 1])
def test_remark3_keep_out_at_the_sonar_view(side: int) -> None:
    """Remark 3 (structural): R + d_min + r_{N-1} = l_B + R_sonar to within 1e-12."""
    base = load_preset()
    n = base.mpc.horizon
    edge = mpmath.mpf("8.76") + 7 + (n - 1) * 2 - mpmath.mpf("5.2")  # r_i = i gamma, gamma = 2
    r = _dec(edge * (1 + side * TINY))
    got = _settle(base.replace("sonar.range", r), "remark3.tightened_sets", "structural")
    assert got is not None and _agree(got, _truth(r, edge), strict=False)


@pytest.mark.parametrize("side", [-1, 1])
def test_eq21_second_condition_at_its_root(side: int) -> None:
    """(21)'s second condition 1/2 k2^2 dt^2 + q3 + r2 k2^2 + dt k2 <= 0 (literal) with q3 within
    1e-12 of its largest admissible value -(1/2 + r2) k2^2 - k2 (dt = 1, k2 = -1)."""
    base = load_preset()
    edge = 1 - (mpmath.mpf(1) / 2 + mpmath.mpf("1e-4"))
    q3 = _dec(edge * (1 + side * TINY))
    d = base.replace("mpc.Q", [0.06, 0.06, q3])
    got = _settle(d, "eq21.terminal_gains", "literal")
    assert got is not None and _agree(got, -_truth(q3, edge), strict=False)


def test_eq21_first_condition_is_an_infimum_over_the_pitch() -> None:
    """The first condition's worst pitch is |theta| = theta_T; the term is the infimum over the
    whole interval, so a design failing at theta_T only is refuted (the float argmax is not
    trusted)."""
    c = registry.get("eq21.terminal_gains")
    terms = c.exact_margins(ReadingContext(load_preset(), "literal"))
    first = Term.of(terms[0])
    assert first.over is not None and term_sign(first) == 1
    shifted = Term(first.value - first.value.subs(first.over[0], first.over[2]), over=first.over)
    assert term_sign(shifted) is None  # infimum exactly 0 at the end point: not proved either way
    below = Term(shifted.value - sp.Rational(1, 10**12), over=first.over)
    assert term_sign(below) == -1


@pytest.mark.parametrize("reading", ["literal", "structural"])
def test_theorem2_theorem3_eq23_settle_at_a_design_eps(reading: str) -> None:
    """With eps, eps_f set by the design: (34), (35) and (23) settle, and their verdicts agree
    with the theory's where its float margin is clear of rounding."""
    base = load_preset().replace("terminal.epsilon", 0.05).replace("terminal.epsilon_f", 0.01)
    ctx = ReadingContext(base, reading)
    for cid in ("eq23.terminal_level", "theorem2.recursive_feasibility", "theorem3.iss_region"):
        c = registry.get(cid)
        res = ctx.result(c)
        got = settle(c.exact_margins(ctx))[0]
        assert got is not None
        if res.margin is not None and abs(res.margin) > 1e-6:
            assert got == res.verdict, (cid, got, res.verdict)


@pytest.mark.parametrize("side", [-1, 1])
def test_theorem3_arrival_radius_at_rho_d(side: int) -> None:
    """R_d within 1e-12 (relative) of rho_D: the sign follows R_d^2 - rho_D^2 in 60 digits."""
    base = load_preset()
    c = registry.get("theorem3.iss_region")
    (term,) = c.exact_margins(ReadingContext(base, "structural"))
    rd0 = mpmath.mpf(repr(base.mission.arrival_radius))
    rho = mpmath.sqrt(rd0**2 - mpmath.mpf(str(sp.N(term.value, 70))))
    rd = _dec(rho * (1 + side * TINY))
    got = _settle(base.replace("mission.arrival_radius", rd), "theorem3.iss_region", "structural")
    assert got is not None and _agree(got, _truth(rd, rho), strict=False)


CLOSED = ["remark3.tightened_sets", "lemma2.cost_bounds", "eq21.terminal_gains",
          "eq23.terminal_level", "theorem2.recursive_feasibility", "theorem3.iss_region"]


@pytest.mark.parametrize("cid", CLOSED)
def test_a_tampered_closed_form_is_rejected(honest: dict, cid: str) -> None:
    """A flipped verdict with its margin, or one edited value, names the condition."""
    for edit in ("verdict", "value"):
        doc = copy.deepcopy(honest)
        r = cond(doc, cid)["readings"]["literal"]
        if edit == "verdict":
            r["verdict"] = "holds" if r["verdict"] == "fails" else "fails"
            r["margin"] = -r["margin"] if isinstance(r["margin"], float) else 1.0
        else:
            k = next(k for k, v in r["values"].items() if isinstance(v, float))
            r["values"][k] *= 1 + 1e-12
        rep = recheck_check_document(doc)
        bad = [x for x in rep.lines if x.status == "rejected"]
        assert rep.exit_code == 1 and {x.condition for x in bad} == {cid}, (edit, rep.render())


@pytest.mark.parametrize("cid", CLOSED)
def test_a_verdict_the_exact_terms_contradict_is_rejected(honest: dict, cid: str, monkeypatch) -> None:
    """Were the theory's float verdict wrong (here: flipped for the document and the rebuild
    alike), the exact terms reject it: no verdict is verified by the float it came from."""
    cls = type(registry.get(cid))
    real = cls.evaluate

    def flipped(self: Any, ctx: Any) -> Any:
        res = real(self, ctx)
        return replace(res, verdict="holds" if res.verdict == "fails" else "fails")

    monkeypatch.setattr(cls, "evaluate", flipped)
    # the producer settles its verdicts exactly too (theory.condition.settled): bypassed here,
    # so that the kernel alone stands between the wrong verdict and "verified"
    from rnmpc_verify.theory import condition as condition_module

    monkeypatch.setattr(condition_module, "settled", lambda cond, ctx, res: res)
    from rnmpc_verify.kernel import claims

    claims._REBUILT.clear()
    doc = copy.deepcopy(honest)
    c = registry.get(cid)
    for reading, r in cond(doc, cid)["readings"].items():  # the document says what the rebuild says
        res = flipped(c, ReadingContext(load_preset(), reading))
        r["verdict"] = r["claim"] = res.verdict
        r["summary"] = c.summary(res)
    rep = recheck_check_document(doc)
    claims._REBUILT.clear()
    mine = [x for x in rep.lines if x.condition == cid and x.reading != "-"]
    assert mine and all(x.status == "rejected" and "exactly it" in x.message for x in mine), rep.render()


@dataclass(frozen=True)
class _FloatOnly(Condition):
    """A closed form that states a float margin and derives no exact terms."""

    def evaluate(self, ctx: ReadingContext) -> ReadingResult:
        return ReadingResult("holds", {"x": 0.5}, 0.5, {"kind": "closed_form", "argument": "a float"})


def test_a_closed_form_without_exact_terms_is_not_verified(tmp_path) -> None:
    """A float margin of 0.5, however clear of rounding, proves nothing: the producer settles
    the verdict from exact terms (there are none, so it says inconclusive and why), and a
    document that says "holds" anyway is unverified by the kernel, exit status 1."""
    import io
    import json as js

    from rnmpc_verify.cli import main

    from rnmpc_verify.theory.units import MarginUnit

    cond_ = _FloatOnly("dummy.float_only", "Float only", "(0)", "0.5 >= 0",
                       depends_on=("property1.lipschitz",), margin_unit=MarginUnit("1", "a float"))
    with registry.registered(cond_):
        out = io.StringIO()
        main(["check", "--format", "json", "--reading", "structural", "--budget", "0.05"], out, io.StringIO())
        doc = js.loads(out.getvalue())
        mine = doc["conditions"][-1]
        assert mine["id"] == cond_.id
        rd = mine["readings"]["structural"]
        assert rd["verdict"] == "inconclusive" and "exact_verdict" in rd["values"], rd
        rd["verdict"] = rd["claim"] = "holds"  # what the floats alone would have said
        f = tmp_path / "check.json"
        f.write_text(js.dumps(doc))
        rec = io.StringIO()
        assert main(["recheck", str(f)], rec, io.StringIO()) == 1
    line = next(x for x in rec.getvalue().splitlines() if cond_.id in x)
    assert line.startswith(("unverified", "rejected")), line
