"""The conditions registry: contract order, exact and deterministic problems, the flags that no
design can satisfy a condition (each re-derived here by hand), and a dummy condition that shows
up in ``check`` (text and JSON), the report and ``recheck`` with no other edit."""

from __future__ import annotations

import dataclasses
import io
import json
from dataclasses import dataclass
from pathlib import Path

import pytest
import sympy as sp

from rnmpc_verify import load_preset
from rnmpc_verify.certify import checklist as cl
from rnmpc_verify.certify.problem import ForallProblem
from rnmpc_verify.cli import main
from rnmpc_verify.settings import (
    EULER_READINGS,
    EVIDENCE_KINDS,
    FAILS,
    HOLDS,
    READINGS,
    EvidenceKind,
    Verdict,
)
from rnmpc_verify.theory import registry
from rnmpc_verify.theory.condition import ForallCondition, ReadingContext
from rnmpc_verify.theory.units import MarginUnit

PRESET = load_preset()
CONTRACT = ("property1.lipschitz", "lemma1.prediction_error", "remark3.tightened_sets",
            "lemma2.cost_bounds", "eq21.terminal_gains", "assumption3.terminal_decrease",
            "theorem1.terminal_invariance", "assumption2.terminal_region",
            "terminal.input_admissible", "eq23.terminal_level", "eq33.horizon",
            "theorem2.recursive_feasibility", "theorem3.iss_region")


def test_registry_lists_the_contract_ids_in_order() -> None:
    assert registry.ids() == CONTRACT
    for c in registry.conditions():
        assert set(c.depends_on) <= set(CONTRACT), c.id
        assert set(c.readings) <= set(READINGS)
    with pytest.raises(KeyError):
        registry.get("no.such")


def test_enums_are_strings_with_the_json_values() -> None:
    assert json.dumps([Verdict.HOLDS, EvidenceKind.CLOSED_FORM]) == '["holds", "closed_form"]'
    assert tuple(EVIDENCE_KINDS) == ("closed_form", "certificate", "counterexample", "sampled")
    assert READINGS == ("literal", "structural", "sampled")
    assert EULER_READINGS == ("literal", "structural")


def test_the_sampled_reading_is_declared_by_the_prediction_error_conditions() -> None:
    """Property 1, Lemma 1 and Remark 3 read the vehicle's prediction error; the rest the Euler model's."""
    sampled = {c.id for c in registry.conditions() if "sampled" in c.readings}
    assert sampled == {"property1.lipschitz", "lemma1.prediction_error", "remark3.tightened_sets"}
    res = ReadingContext(PRESET, "sampled").result(registry.get("lemma1.prediction_error"))
    gam_s = PRESET.gamma + PRESET.limits.surge_max * PRESET.limits.pitch_rate_max * PRESET.mpc.dt**2 / 2
    assert res.verdict == HOLDS and res.values["bound_position"][1] == pytest.approx(gam_s, rel=1e-12)
    assert res.values["bound_position"][1] >= gam_s  # rounded up
    assert res.values["bound_pitch"] == [0.0] * (PRESET.mpc.horizon + 1)


@pytest.mark.parametrize("reading", READINGS)
def test_problems_are_deterministic_from_the_design(reading: str) -> None:
    """Two contexts of the same design give identical problems (no solver or cache state)."""
    for c in registry.conditions():
        if c.forall and reading in c.readings:
            a = c.problems(ReadingContext(PRESET, reading))
            b = c.problems(ReadingContext(load_preset(), reading))
            assert a == b and a, c.id
            assert all(p.name.startswith(c.id) for p in a)


def test_context_computes_each_quantity_once() -> None:
    ctx = ReadingContext(PRESET, "literal")
    assert ctx.terminal is ctx.terminal and ctx.radii is ctx.radii and ctx.cost is ctx.cost
    cond = registry.get("theorem2.recursive_feasibility")
    assert ctx.result(cond) is ctx.result(cond)


# ------------------------------------------------------------------ no design can

def _violated_at(problem: ForallProblem, point: dict) -> bool:
    inside = all(sp.simplify(g.subs(point)) <= 0 for g in problem.constraints)
    return inside and bool(sp.simplify(problem.objective.subs(point)) > 0)


@pytest.mark.parametrize("reading", EULER_READINGS)
def test_assumption3_flag_is_a_point_of_phi_where_17_fails(reading: str) -> None:
    """Flagged: at e = (0, eps/2, 0), Delta = Q[1][1] eps^2/4 > 0 on every leg (by hand)."""
    ctx = ReadingContext(PRESET, reading)
    cond = registry.get("assumption3.terminal_decrease")
    assert cond.no_design_can(ctx) is not None
    eps = sp.Rational(ctx.terminal.epsilon)
    for p in cond.problems(ctx):
        ex, ez, eth = p.variables
        pt = {ex: 0, ez: eps / 2, eth: 0}
        assert sp.simplify(p.objective.subs(pt) - sp.Rational(6, 100) * eps**2 / 4) == 0
        assert _violated_at(p, pt)


@pytest.mark.parametrize("changes", [(), (("terminal.k1", 2.0),), (("limits.surge_min", 1.0),)])
def test_input_flag_is_a_point_of_phi_where_u_is_below_u_under(changes: tuple) -> None:
    d = PRESET
    for k, v in changes:
        d = d.replace(k, v)
    ctx = ReadingContext(d, "structural")
    cond = registry.get("terminal.input_admissible")
    assert cond.no_design_can(ctx) is not None
    eps = sp.Rational(ctx.terminal.epsilon)
    sign = 1 if d.terminal.k1 > 0 else -1
    p = [p for p in cond.problems(ctx) if "u >= u_under" in p.name][0]
    ex, ez, eth = p.variables
    assert _violated_at(p, {ex: -sign * eps, ez: 0, eth: 0})


def test_flags_appear_once_per_condition_and_never_on_a_holding_one() -> None:
    ck = cl.run_checklist(PRESET, budget_s=0.05, fixes=False)
    doc = ck.to_json()
    flagged = {c["id"] for c in doc["conditions"] if c["no_design_can"]}
    # theorem3: held heave drifts the position (theta_bar < theta*, proofs/test_proof_impossibility.py)
    assert flagged == {"assumption3.terminal_decrease", "terminal.input_admissible",
                       "theorem3.iss_region"}
    for c in doc["conditions"]:
        if c["no_design_can"]:
            assert all(r["verdict"] != HOLDS for r in c["readings"].values())
            assert c["no_design_can"]["reason"]
        for r in c["readings"].values():
            assert isinstance(r["summary"], str) and r["summary"], c["id"]


# ------------------------------------------------------------------ fixes as data

def test_each_offered_fix_says_what_it_changes_and_what_it_breaks() -> None:
    ck = cl.run_checklist(PRESET, readings=("structural",), budget_s=0.05)
    res = ck.condition("theorem2.recursive_feasibility").readings["structural"]
    eps = {f["parameter"]: f for f in res.fix}["terminal.epsilon"]
    assert eps["value"] == pytest.approx(100 / 3, rel=1e-6)  # (34): eps >= 33.33
    assert eps["edit"] == {"param": "terminal.epsilon", "action": "set", "value": eps["value"]}
    for f in res.fix:
        if f.get("value") is not None:
            assert isinstance(f["breaks"], list) and isinstance(f["unsettled"], list), f
    lem = ck.condition("lemma2.cost_bounds").readings["structural"]
    assert lem.verdict == HOLDS and not lem.fix


def test_a_fix_that_breaks_a_holding_condition_says_so() -> None:
    """eps = 33.34 satisfies (34) but puts pitches of 33 rad into Phi: Phi in X (which held)
    is refuted on the variant, by a sampled point re-checked exactly (no timing involved)."""
    from rnmpc_verify.certify.fixsearch import FixSearch

    held = cl.run_checklist(PRESET, readings=("structural",), budget_s=0.05, fixes=False)
    per = {c.id: dict(c.readings) for c in held.conditions}
    region = per["assumption2.terminal_region"]["structural"]
    per["assumption2.terminal_region"]["structural"] = dataclasses.replace(region, verdict=HOLDS)

    def recheck(variant, only):
        return cl.verdicts(variant, ("structural",), 0.05, {}, lambda m: None, only)[0]

    got = FixSearch(PRESET, per, recheck).check("terminal.epsilon", 33.34)
    assert [(b["id"], b["reading"]) for b in got["breaks"]] == [
        ("assumption2.terminal_region", "structural")]
    assert got["breaks"][0]["margin"] < 0


def test_a_weight_fix_is_a_scale() -> None:
    d = PRESET.replace("mpc.P", [0.05, 0.05, 0.05])
    ck = cl.run_checklist(d, readings=("literal",), budget_s=0.05)
    res = ck.condition("lemma2.cost_bounds").readings["literal"]
    assert res.verdict == FAILS
    p = {f["parameter"]: f for f in res.fix}["mpc.P"]
    assert p["edit"] == {"param": "mpc.P", "action": "scale", "factor": p["value"]}
    assert p["value"] > 1.2  # lambda(P) must pass lambda_max(Q) = 0.06


# ------------------------------------------------------------------ a dummy condition

@dataclass(frozen=True)
class _Dummy(ForallCondition):
    """x^2 - 2 <= 0 on [-1, 1]: certified by the engines, re-checked by recheck."""

    def problems(self, ctx: ReadingContext) -> list[ForallProblem]:
        x = sp.Symbol("x", real=True)
        return [ForallProblem(name=f"{self.id}[{ctx.reading}]", variables=(x,),
                              box=((sp.Integer(-1), sp.Integer(1)),), objective=x**2 - 2,
                              description="x^2 <= 2 on [-1, 1]")]

    def summary(self, result) -> str:
        return f"dummy summary: {result.verdict}"


DUMMY = _Dummy("dummy.square_bound", "A dummy condition", "(0)", "x^2 <= 2 on [-1, 1]",
               depends_on=("property1.lipschitz",),
               margin_unit=MarginUnit("1", "-max of x^2 - 2 on [-1, 1]"))


def test_a_registered_condition_reaches_check_json_report_and_recheck(tmp_path: Path) -> None:
    with registry.registered(DUMMY):
        out = io.StringIO()
        rc = main(["check", "--format", "json", "--reading", "structural", "--budget", "0.05"],
                  out, io.StringIO())
        assert rc == 1
        doc = json.loads(out.getvalue())
        (c,) = [c for c in doc["conditions"] if c["id"] == DUMMY.id]
        assert doc["conditions"][-1] is c
        assert {r["verdict"] for r in c["readings"].values()} == {HOLDS}
        assert c["readings"]["structural"]["summary"] == "dummy summary: holds"
        evidence = tmp_path / "check.json"
        evidence.write_text(out.getvalue())

        text = io.StringIO()
        main(["check", "--reading", "structural", "--budget", "0.05"], text, io.StringIO())
        assert DUMMY.id in text.getvalue() and "dummy summary: holds" in text.getvalue()

        rec = io.StringIO()
        assert main(["recheck", str(evidence)], rec, io.StringIO()) == 0
        assert f"verified   {DUMMY.id}[structural]" in rec.getvalue()
        assert "holds: certified 1" in rec.getvalue()

        outdir = tmp_path / "report"
        assert main(["report", "--no-sim", "--budget", "0.05", "-o", str(outdir)],
                    io.StringIO(), io.StringIO()) in (0, 1)
        rep = json.loads((outdir / "report.json").read_text())
        assert DUMMY.id in [c["id"] for c in rep["checklist"]["conditions"]]
        assert DUMMY.id in (outdir / "report.html").read_text()
        assert DUMMY.id in (outdir / "report.md").read_text()
    assert DUMMY.id not in registry.ids()


# ------------------------------------------------------------------ where the search stops

@dataclass(frozen=True)
class _Needs(ForallCondition):
    """Holds once surge_min >= 100 (never valid: surge_min <= surge_max = 20); its margin
    overflows for heave_max above 1e3."""

    fix_parameters: tuple[str, ...] = ("limits.surge_min", "limits.heave_max")

    def fix_judge(self, ctx: ReadingContext):
        if ctx.design.limits.heave_max > 1e3:
            raise OverflowError("(34, 'Numerical result out of range')")
        lim = ctx.design.limits
        m = lim.surge_min - 100.0 - 1.0 / lim.heave_max
        return m >= 0, m


def test_the_search_stops_at_the_design_rules_and_the_float_range() -> None:
    from rnmpc_verify.certify.fixsearch import FixSearch

    cond = _Needs("dummy.needs", "needs", "(0)", "surge_min >= 100")
    fixes = FixSearch(PRESET, {}, lambda v, o: {}).fixes(cond, ReadingContext(PRESET, "literal"))
    by = {f["parameter"]: f for f in fixes}
    surge = by["limits.surge_min"]
    assert surge["value"] is None
    assert any("large values: stopped at" in s and "not a valid design" in s and "surge_min" in s
               for s in surge["stopped"]), surge
    heave = by["limits.heave_max"]
    assert heave["value"] is None
    assert any("large values: stopped at" in s and "not representable" in s
               for s in heave["stopped"]), heave


def test_per_context_memo_lives_in_its_context_only() -> None:
    """Inside a context, eps/eps_f of its own Design are computed once; another Design, or any
    call outside the context, computes afresh (no cache outlives the context)."""
    from rnmpc_verify.theory import eq23

    ctx = ReadingContext(PRESET, "literal")
    other = PRESET.replace("mpc.dt", 0.5)
    with ctx.active():
        a = eq23.terminal_parameters(PRESET, "literal")
        assert eq23.terminal_parameters(PRESET, "literal") is a
        assert eq23.terminal_parameters(other, "literal") != a
    assert eq23.terminal_parameters(PRESET, "literal") is not a
    assert eq23.terminal_parameters(PRESET, "literal") == a
