"""Kill tests for the obligations' sampled mutants (``tests/mutation/run.py obligations --sample``):
each says what the mutated line gets wrong."""

from __future__ import annotations

import pytest
import sympy as sp

from rnmpc_verify.obligations.core import HELD, ObligationResult, arb_sign, to_arb
from rnmpc_verify.obligations.pathfollow import CHAIN_THEOREM
from rnmpc_verify.obligations.run import LONG_DIGITS, ProofRun, _shorten, _step, render_proof_run
from rnmpc_verify.theory.common import ReadingResult


def test_an_enclosure_around_zero_proves_no_sign() -> None:
    # pi minus its 400-digit decimal is about 1e-400: at 256 bits its ball contains 0, and a sign
    # read from it would be a guess (an undecided enclosure called "0" would prove equalities)
    near = sp.pi - sp.Rational(str(sp.N(sp.pi, 400)))
    assert near != 0 and not near.is_Rational
    assert arb_sign(near) is None
    assert (arb_sign(sp.Integer(0)), arb_sign(sp.pi - 3), arb_sign(3 - sp.pi)) == (0, 1, -1)


def test_to_arb_names_what_it_cannot_enclose() -> None:
    with pytest.raises(ValueError, match=r"^to_arb: cannot enclose x$"):
        to_arb(sp.Symbol("x"))


def test_a_long_number_keeps_twelve_digits_at_each_end_and_its_length() -> None:
    digits = "".join(str(i % 10) for i in range(LONG_DIGITS + 30))
    assert _shorten(f"x = {digits};") == f"x = {digits[:12]}...{digits[-12:]} ({len(digits)} digits);"
    assert _shorten("x = 123;") == "x = 123;"


def _result(status: str, theorem: str, premise: str | None = None) -> ObligationResult:
    return ObligationResult("s.id", theorem, "(1)", "a step", status, "why", premise, ())


def test_a_step_lists_its_missing_premise() -> None:
    assert _step(_result("fails", "Theorem 1", "k1 < 0"))["missing_premise"] == "k1 < 0"


def test_the_chain_rendering_names_the_formulation_and_counts_steps_of_the_chain() -> None:
    run = ProofRun("d", (_result(HELD, CHAIN_THEOREM),), "path_following", ())
    text = render_proof_run(run)
    lines = text.splitlines()
    assert (
        lines[0]
        == "proofs for design d (formulation path_following: its guarantee is the path following chain)"
    )
    assert lines[-1] == "1 of 1 steps of the chain hold" and text.endswith("hold\n") and "XX" not in text


def test_the_paper_rendering_counts_steps() -> None:
    text = render_proof_run(ProofRun("d", (_result(HELD, "Theorem 1"),)))
    assert text.splitlines()[0] == "proofs for design d" and text.splitlines()[-1] == "1 of 1 steps hold"


def test_the_first_condition_of_21_is_the_printed_decrease_coefficient() -> None:
    # (21) first: the e_x^2 coefficient of (20) plus q2 (its e_z^2 one), at cos(theta) = c
    from rnmpc_verify import load_preset
    from rnmpc_verify.obligations.core import Exact
    from rnmpc_verify.obligations.theorem1 import _first
    from rnmpc_verify.theory import eq20

    ex = Exact(load_preset())
    co = eq20.coefficients(
        eq20.printed_expr((ex.Q[0, 0], ex.Q[1, 1], ex.Q[2, 2]), (ex.R[0, 0], ex.R[1, 1]), ex.dt)
    )
    c = sp.Rational(1, 2)
    want = (co["xx"] + co["zz"]).subs({eq20.K1: ex.k1, eq20.K2: ex.k2}).subs(sp.cos(eq20.THETA), c)
    assert sp.simplify(_first(ex, c) - want) == 0


def test_membership_of_22_needs_4_ez_squared_at_most_ex_squared() -> None:
    from rnmpc_verify import load_preset
    from rnmpc_verify.obligations.core import Exact
    from rnmpc_verify.obligations.theorem1 import _in_22

    ex = Exact(load_preset())
    one = sp.Integer(1)
    assert _in_22(ex, (-one, -one / 2, sp.Integer(0)), sp.Integer(0))  # 4 ez^2 = ex^2: on the edge
    assert not _in_22(ex, (-one, -one, sp.Integer(0)), sp.Integer(0))  # 4 ez^2 = 4 > 1 = ex^2


def test_the_chain_evidence_lists_the_closed_form_and_the_exact_settlement() -> None:
    from rnmpc_verify.obligations.pathfollow import _evidence
    from rnmpc_verify.theory.common import ReadingResult

    res = ReadingResult(
        "holds",
        {"exact_verdict": "holds: exactly 1/3 >= 0"},
        None,
        {"kind": "closed_form", "inequality": "a <= b", "lhs": 1.0, "rhs": 2.0},
    )
    ev = dict(_evidence(res))
    assert ev["closed form"].startswith("a <= b: 1") and ev["exact"] == "holds: exactly 1/3 >= 0"


def test_a_paper_step_asked_of_a_path_following_design_decides_no_chain() -> None:
    # only= names no chain step: the chain is not decided (minutes of certificates), its results
    # are empty and the paper step is listed, not claimed
    from rnmpc_verify.design import load_design
    from rnmpc_verify.obligations.run import run_proofs

    run = run_proofs(load_design("rnmpc_verify/presets/tase2024_repaired.toml"), only=("lemma2.eigen_order",))
    assert run.results == () and [r.id for r in run.not_claimed] == ["lemma2.eigen_order"]


# --------------------------------------------------------------------------- the seed-2027 sample


def test_a_chain_step_that_does_not_hold_says_why() -> None:
    """A chain step that fails is printed with "why:" and its reason (a rendering that called it
    "proof" would present a failed step's reason as its proof)."""
    run = ProofRun("d", (_result("fails", CHAIN_THEOREM),), "path_following", ())
    assert "\n      why: why\n" in render_proof_run(run)
    run = ProofRun("d", (_result(HELD, CHAIN_THEOREM),), "path_following", ())
    assert "\n      proof: why\n" in render_proof_run(run)


def test_the_steps_not_claimed_are_headed_by_their_theorem() -> None:
    run = ProofRun("d", (_result(HELD, CHAIN_THEOREM),), "path_following", (_result("fails", "Theorem 2"),))
    lines = render_proof_run(run).splitlines()
    assert "(not claimed) Theorem 2: not proved" in lines


def test_a_step_lists_its_counterexample_by_name() -> None:
    r = ObligationResult(
        "s.id", "Theorem 1", "(1)", "a step", "fails", "why", None, (("k1", sp.Rational(-1, 2)),)
    )
    assert _step(r)["counterexample"] == {"k1": "-1/2"}


def test_positive_semidefinite_needs_every_principal_minor() -> None:
    """diag(1, -1) and [[1, 2], [2, 1]] are not PSD (a minor -1, the determinant -3): a test that
    read no minor would call every matrix PSD, and Lemma 1's and Lemma 2's steps would hold on
    any weights."""
    from rnmpc_verify.obligations.lemmas import _psd_exact

    assert _psd_exact(sp.eye(3)) and _psd_exact(sp.Matrix([[1, 1], [1, 1]]))
    assert not _psd_exact(sp.Matrix([[1, 0], [0, -1]]))
    assert not _psd_exact(sp.Matrix([[1, 2], [2, 1]]))


def test_membership_of_22_bounds_the_pitch_by_theta_t_squared() -> None:
    """theta^2 <= theta_T^2 in (22): a pitch between theta_T and sqrt(2 theta_T) is outside (a
    test against 2 theta_T would admit it while theta_T < 2)."""
    from rnmpc_verify import load_preset
    from rnmpc_verify.obligations.core import Exact
    from rnmpc_verify.obligations.theorem1 import _in_22

    ex = Exact(load_preset())
    zero = (sp.Integer(0), sp.Integer(0), sp.Integer(0))
    tt = ex.theta_t
    assert 0 < tt < 2
    assert _in_22(ex, zero, tt)
    assert not _in_22(ex, zero, sp.sqrt((tt**2 + 2 * tt) / 2))


def test_an_exact_zero_enclosure_is_the_sign_zero() -> None:
    """A number that is no sympy rational but whose enclosure is exactly 0 (an unevaluated 0 pi)
    has the sign 0, proved; an enclosure that only contains 0 proves none (a sign test that mixed
    them up would call a proved 0 undecided, and a step resting on that equality unproved)."""
    zero = sp.Mul(sp.Integer(0), sp.pi, evaluate=False)
    assert not zero.is_Rational
    assert arb_sign(zero) == 0


# --------------------------------------------------------------------------- the seed-2027 findings


def test_the_lipschitz_steps_give_the_reasons_the_committed_report_prints() -> None:
    """Lemma 2's (15) and (16) steps are held by Lagrange's identity and |eig| <= lambda_max, and
    say so in the words the committed paper-preset report prints (reports/tase2024/report.json,
    proofs.steps; written out here, since a mutation run's copy has no reports/): a proof text
    that drifted from it would leave the committed evidence describing another proof."""
    from rnmpc_verify import load_preset
    from rnmpc_verify.obligations.core import Exact
    from rnmpc_verify.obligations.lemmas import l2_stage, l2_terminal

    ex = Exact(load_preset())
    for fn, name, lam in ((l2_stage, "L", "3/50"), (l2_terminal, "V", "1/2")):
        got = fn(ex)
        assert got.status == HELD
        assert got.reason == (
            f"{name}(e1) - {name}(e2) = (e1+e2)^T M (e1-e2), |.| <= lambda_max = {lam} times "
            "||e1+e2|| ||e1-e2|| (Lagrange's identity, |eig| <= lambda_max)"
        )


def test_a_lipschitz_step_on_a_non_symmetric_weight_names_symmetry_as_missing() -> None:
    """V(e1) - V(e2) = (e1 + e2)^T M (e1 - e2) holds only for a symmetric M: for a non-symmetric
    one the step fails, and the premise it names must be the one a reader can check, "M
    symmetric" (the missing premise is printed and compared by name)."""
    from rnmpc_verify import load_preset
    from rnmpc_verify.obligations.core import FAILS, Exact
    from rnmpc_verify.obligations.lemmas import _lipschitz

    got = _lipschitz(Exact(load_preset()), sp.Matrix([[1, 1, 0], [0, 1, 0], [0, 0, 1]]), "V")
    assert (got.status, got.missing_premise) == (FAILS, "M symmetric")
    assert got.reason == "V(e1) - V(e2) != (e1 + e2)^T M (e1 - e2)"


def _decided(margin: float | None = None, unit: str | None = None) -> ReadingResult:
    return ReadingResult("holds", {}, margin, {}, margin_unit=unit)


def test_the_chain_evidence_counts_the_claims_by_status_and_method() -> None:
    """A step's "claims" line says how many of its problems were certified, by which method, and
    how many were refuted: 2 of 3 certified (both by sos), 1 refuted. A count that read another
    key than "method", or another status than "certified", or dropped the refuted count, would
    misstate what the step rests on."""
    from rnmpc_verify.obligations.pathfollow import _evidence

    probs = [
        {"status": "certified", "method": "sos"},
        {"status": "certified", "method": "sos"},
        {"status": "refuted", "method": "sampling"},
    ]
    ev = _evidence(ReadingResult("fails", {}, None, {"problems": probs}))
    assert ev == (("claims", "2 of 3 certified, 1 refuted (sos 2)"),)
    ev = _evidence(ReadingResult("holds", {}, None, {"engines": {"problems": probs[:2]}}))
    assert ev == (("claims", "2 of 2 certified (sos 2)"),)


def test_a_margin_without_a_unit_is_printed_bare() -> None:
    """A margin whose unit is not stated is printed as the number alone: no "None", no trailing
    blank (a unit printed where none is known would claim a dimension)."""
    from rnmpc_verify.obligations.pathfollow import _evidence

    for unit in (None, ""):
        assert dict(_evidence(_decided(0.5, unit))) == {"margin": ">= 0.5"}, unit
    assert dict(_evidence(_decided(0.5, "m"))) == {"margin": ">= 0.5 m"}


def test_a_checklist_without_the_chain_condition_is_not_reused() -> None:
    """chain_results reuses a given checklist only where it decided every chain step in the
    structural reading: one that lacks a step (or has it only in another reading) is not "having"
    it, else the chain would be read from a checklist that cannot answer for it."""
    from rnmpc_verify.certify.results import Checklist, Condition
    from rnmpc_verify.design import load_design
    from rnmpc_verify.obligations.pathfollow import _has
    from rnmpc_verify.pathfollow.registered import CHAIN

    d = load_design("rnmpc_verify/presets/tase2024_repaired.toml")
    first = CHAIN[0]
    assert not _has(Checklist(d, ("structural",), ()), first.id)
    assert not _has(Checklist(d, ("literal",), (Condition(first, {"literal": _decided()}),)), first.id)
    assert _has(Checklist(d, ("structural",), (Condition(first, {"structural": _decided()}),)), first.id)


def test_a_chain_step_asked_for_alone_is_the_only_step_run_lists() -> None:
    """only= names the steps asked for: with a checklist that decided the chain, prove --only
    pathfollow.iss lists that step and no other (the steps not asked for are not shown, let alone
    in its place)."""
    from rnmpc_verify.certify.results import Checklist, Condition
    from rnmpc_verify.design import load_design
    from rnmpc_verify.obligations.run import run_proofs
    from rnmpc_verify.pathfollow.registered import CHAIN

    d = load_design("rnmpc_verify/presets/tase2024_repaired.toml")
    checklist = Checklist(d, ("structural",), tuple(Condition(c, {"structural": _decided()}) for c in CHAIN))
    run = run_proofs(d, only=("pathfollow.iss",), checklist=checklist)
    assert [r.id for r in run.results] == ["pathfollow.iss"] and run.not_claimed == ()
