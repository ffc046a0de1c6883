"""The checklist: for-all problems, the JSON contract, exit codes, and "what would make it hold".

The flip tests use each fix answer itself: the reported value holds, and stepping 1e-6 relative
past the boundary (on the failing side) makes the verdict fail.
"""

from __future__ import annotations

import json
import math

import pytest
import sympy as sp

from rnmpc_verify import load_preset
from rnmpc_verify.certify import checklist as cl
from rnmpc_verify.certify.fixsearch import FixSearch, variant_design
from rnmpc_verify.certify.problem import ForallProblem
from rnmpc_verify.errors import DesignError
from rnmpc_verify.settings import FAILS, FLIP_STEP_REL, HOLDS, VERDICTS
from rnmpc_verify.theory import assumption2, eq20, eq23, registry
from rnmpc_verify.theory.condition import FIX_PARAMETERS, ReadingContext

PRESET = load_preset()


def _fixes(design, cid: str, reading: str) -> list[dict]:
    """The fix search alone (no re-check of what a fix breaks)."""
    search = FixSearch(design, {}, lambda variant, only: {})
    return search.fixes(registry.get(cid), ReadingContext(design, reading))


def _variant(design, param: str, value: float):
    try:
        return variant_design(design, param, value)
    except DesignError:
        return None


@pytest.fixture(scope="module")
def checked() -> cl.Checklist:
    # the real decide chain, with a small budget to keep the suite short
    return cl.run_checklist(PRESET, budget_s=0.05)


# ------------------------------------------------------------------ for-all problems

@pytest.mark.parametrize("reading", ["literal", "structural"])
def test_forall_problems_are_exact_and_cover_every_forall_condition(reading: str) -> None:
    probs = cl.forall_problems(PRESET, reading)
    ids = {cid for cid, _ in probs}
    assert ids == set(cl.FORALL_IDS)
    for cid, p in probs:
        assert isinstance(p, ForallProblem) and p.name.startswith(cid)
        for lo, hi in p.box:
            assert not (sp.sympify(lo).has(sp.Float) or sp.sympify(hi).has(sp.Float)), p.name
            assert float(lo) <= float(hi)
        assert p.objective.free_symbols <= set(p.variables)
    lip = [p for cid, p in probs if cid == "property1.lipschitz"][0]
    assert lip.box[0] == (-sp.pi / 4, sp.pi / 4)  # exact pitch bound


def test_property1_mean_value_form_matches_the_jacobian_norm() -> None:
    """On the unit sphere, max ||A v||^2 - L^2 = (10 + sqrt(101))^2 - 21^2 < 0 (preset)."""
    import numpy as np

    p = [p for cid, p in cl.forall_problems(PRESET, "literal")
         if cid == "property1.lipschitz"][0]
    f = sp.lambdify(p.variables, p.objective, "numpy")
    rng = np.random.default_rng(1)
    v = rng.normal(size=(20000, 3))
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    th = rng.uniform(-np.pi / 4, np.pi / 4, 20000)
    vals = f(th, 20.0 * np.ones_like(th), v[:, 0], v[:, 1], v[:, 2])
    top = (10 + math.sqrt(101)) ** 2 - 441
    assert vals.max() <= top + 1e-9 and vals.max() > top - 1.0


def test_property1_closed_form_margin(checked: cl.Checklist) -> None:
    res = checked.condition("property1.lipschitz").readings
    assert res["literal"].verdict == HOLDS
    assert res["literal"].margin == pytest.approx(21 - (10 + math.sqrt(101)), rel=1e-12)
    assert res["structural"].margin == pytest.approx(0.0, abs=1e-12)  # tight by construction


def test_assumption3_fails_on_the_ball_by_hand() -> None:
    """Independent of any engine: Delta(0, eps/2, 0) = q2 eps^2/4 > 0 at a point of Phi."""
    eps = eq23.terminal_parameters(PRESET, "literal").epsilon
    p = [p for cid, p in cl.forall_problems(PRESET, "literal")
         if cid == "assumption3.terminal_decrease"][0]
    ex, ez, eth = p.variables
    val = p.objective.subs({ex: 0, ez: sp.Rational(eps) / 2, eth: 0})
    assert sp.simplify(val - sp.Rational(6, 100) * sp.Rational(eps) ** 2 / 4) == 0
    assert all(g.subs({ex: 0, ez: sp.Rational(eps) / 2, eth: 0}) <= 0 for g in p.constraints)


# ------------------------------------------------------------------ contract

def test_json_follows_the_contract(checked: cl.Checklist) -> None:
    doc = checked.to_json()
    json.dumps(doc, allow_nan=False)
    assert set(doc) >= {"design", "conditions"}
    assert [c["id"] for c in doc["conditions"]] == [s.id for s in cl.SPECS]
    assert len(doc["conditions"]) == 13
    for c in doc["conditions"]:
        assert set(c) >= {"id", "title", "equation", "depends_on", "readings"}
        assert set(c["depends_on"]) <= {s.id for s in cl.SPECS}
        assert set(c["readings"]) == {"literal", "structural"}
        for res in c["readings"].values():
            assert res["verdict"] in VERDICTS
            assert res["margin"] is None or isinstance(res["margin"], (int, float, str))
            assert res["evidence"]["kind"] in ("closed_form", "certificate", "counterexample",
                                               "sampled")
            if res["verdict"] == FAILS:
                assert res["fix"], c["id"]


def test_forall_evidence_embeds_the_decisions(checked: cl.Checklist) -> None:
    res = checked.condition("assumption3.terminal_decrease").readings["literal"]
    assert res.verdict == FAILS and res.evidence["kind"] == "counterexample"
    probs = res.evidence["problems"]
    assert len(probs) == res.values["problems"] > 0
    assert all(isinstance(p["evidence"], dict) and "kind" in p["evidence"] for p in probs)
    assert any(p["evidence"]["kind"] == "counterexample" for p in probs)


def test_preset_verdicts(checked: cl.Checklist) -> None:
    v = {c.id: {r: res.verdict for r, res in c.readings.items()} for c in checked.conditions}
    assert v["remark3.tightened_sets"] == {"literal": FAILS, "structural": HOLDS}
    assert v["eq21.terminal_gains"] == {"literal": HOLDS, "structural": HOLDS}
    assert v["eq33.horizon"] == {"literal": HOLDS, "structural": HOLDS}
    for cid in ("eq23.terminal_level", "theorem2.recursive_feasibility", "theorem3.iss_region",
                "assumption3.terminal_decrease", "terminal.input_admissible"):
        assert set(v[cid].values()) == {FAILS}, cid
    assert checked.exit_code == 1


def test_exit_code_zero_only_when_everything_holds(checked: cl.Checklist) -> None:
    from dataclasses import replace

    from rnmpc_verify.theory.common import ReadingResult

    ok = ReadingResult(HOLDS, {}, 1.0, {"kind": "closed_form"})
    allgood = replace(checked, conditions=tuple(
        cl.Condition(c.spec, {r: ok for r in c.readings}) for c in checked.conditions))
    assert allgood.exit_code == 0
    one_inconclusive = replace(allgood, conditions=allgood.conditions[:-1] + (
        cl.Condition(allgood.conditions[-1].spec,
                     {"literal": ReadingResult("inconclusive", {}, None, {"kind": "sampled"})}),))
    assert one_inconclusive.exit_code == 1


def test_single_reading() -> None:
    ck = cl.run_checklist(PRESET, readings=("structural",), budget_s=0.02, fixes=False)
    assert all(set(c.readings) == {"structural"} for c in ck.conditions)
    with pytest.raises(ValueError):
        cl.run_checklist(PRESET, readings=("both",))


# ------------------------------------------------------------------ what would make it hold

FAILING = [
    # (condition, reading, design changes that make it fail)
    ("remark3.tightened_sets", "literal", ()),
    ("remark3.tightened_sets", "structural", (("sonar.range", 15.0),)),
    ("eq21.terminal_gains", "literal", (("terminal.k1", -0.1),)),
    ("eq21.terminal_gains", "structural", (("terminal.k2", -0.05),)),
    ("eq33.horizon", "literal", (("mpc.horizon", 6),)),
    ("eq33.horizon", "structural", (("mpc.horizon", 6),)),
    ("lemma2.cost_bounds", "literal", (("mpc.P", [0.05, 0.05, 0.05]),)),
    ("lemma2.cost_bounds", "structural", (("mpc.P", [0.05, 0.05, 0.05]),)),
    ("eq23.terminal_level", "literal", ()),
    ("eq23.terminal_level", "structural", ()),
    ("theorem2.recursive_feasibility", "literal", ()),
    ("theorem2.recursive_feasibility", "structural", ()),
    # theta_bar = 60 deg > theta*: outside the premises of theorem3's "no design can" flag (held
    # heave drift), where a fix stands; inside them no fix is offered (test_fix_respects_no_design_can)
    ("theorem3.iss_region", "literal", (("limits.pitch_max_deg", 60.0),)),
    ("theorem3.iss_region", "structural", (("limits.pitch_max_deg", 60.0),)),
]
# lemma1.prediction_error has no boundary to flip: its bound is the exact worst case
# (structural) or above it (literal) for every design (test_theory_properties).


def _design(changes: tuple) -> object:
    d = PRESET
    for k, v in changes:
        d = d.replace(k, v)
    return d


@pytest.mark.parametrize("cid,reading,changes", FAILING)
def test_fix_flips_the_verdict(cid: str, reading: str, changes: tuple) -> None:
    d = _design(changes)
    assert cl.closed_form(d, cid, reading).verdict == FAILS
    fixes = _fixes(d, cid, reading)
    assert {f["parameter"] for f in fixes} == set(FIX_PARAMETERS)
    found = [f for f in fixes if f.get("value") is not None and f["parameter"] != "mpc.horizon"]
    assert found, f"no continuous fix found for {cid}"
    for f in found:
        b, fail = f["value"], f["failing_neighbour"]
        side = 1.0 if b > fail else -1.0  # holds on this side of the boundary
        inside = _variant(d, f["parameter"], b * (1 + side * FLIP_STEP_REL * math.copysign(1, b)))
        outside = _variant(d, f["parameter"], b * (1 - side * FLIP_STEP_REL * math.copysign(1, b)))
        assert inside is not None and outside is not None
        assert cl.closed_form(inside, cid, reading).verdict == HOLDS, f
        assert cl.closed_form(outside, cid, reading).verdict == FAILS, f


def test_horizon_fix_is_exact() -> None:
    d = PRESET.replace("mpc.horizon", 6)
    fix = {f["parameter"]: f for f in _fixes(d, "eq33.horizon", "literal")}
    assert fix["mpc.horizon"]["value"] == 5  # floor(120/sqrt(404)) = 5
    # and the closed form for dt: 120/(6 sqrt(404)) (bisection agrees to 1e-9)
    assert fix["mpc.dt"]["value"] == pytest.approx(120 / (6 * math.sqrt(404)), rel=1e-9)
    assert sp.simplify(sp.sympify(fix["mpc.dt"]["exact_boundary"]) - 10 / sp.sqrt(101)) == 0
    # 120/(6*20) = 1 exactly: no room for any heave > 0. The floats' bisection "holds" at a tiny
    # heave; the exact terms refute it there, so no value is offered
    heave = fix["limits.heave_max"]
    assert heave["value"] is None and "exact terms prove no value" in heave["reason"], heave


def test_gain_fix_is_the_exact_root() -> None:
    """(21) first condition with k1 free, at cos(pi/4), dt = 1: (1/2 + r1) k1^2 + k1/sqrt(2) +
    q1 + q2 = 0; the fix is its root nearest the failing k1 = -0.1."""
    d = PRESET.replace("terminal.k1", -0.1)
    fix = {f["parameter"]: f for f in _fixes(d, "eq21.terminal_gains", "literal")}
    a, b, c = 0.5 + 1e-4, math.sqrt(2) / 2, 0.12
    root = (-b + math.sqrt(b * b - 4 * a * c)) / (2 * a)
    assert fix["terminal.k1"]["exact_value"] == pytest.approx(root, rel=1e-14)
    assert fix["terminal.k1"]["value"] == pytest.approx(root, rel=1e-8)


def test_no_value_can_answers() -> None:
    fixes = _fixes(PRESET, "remark3.tightened_sets", "literal")
    by = {f["parameter"]: f for f in fixes}
    assert by["terminal.k1"]["value"] is None
    assert "does not depend" in by["terminal.k1"]["reason"]
    res = _fixes(PRESET, "assumption3.terminal_decrease", "literal")
    assert all(f["value"] is None and "Q[1][1] > 0" in f["reason"] for f in res)
    zz = eq20.decrease_zz("structural")
    assert sp.simplify(zz - sp.Symbol("q22", real=True)) == 0


def test_input_admissible_fix_uses_exact_ball_sup() -> None:
    eps = eq23.terminal_parameters(PRESET, "literal").epsilon
    m = assumption2.ball_margins(ReadingContext(PRESET, "literal"), "terminal.input_admissible")
    assert m["|q| <= q_bar"] == pytest.approx(5 * math.pi / 180 - eps, abs=1e-15)
    assert m["u >= u_under"] == pytest.approx(-eps)  # u = k1 e_x < 0 somewhere on any ball
    assert eq20.kappa()[0] == eq20.K1 * eq20.E_SYM[0]
