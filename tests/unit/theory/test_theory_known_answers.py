"""Known-answer tests of the theory modules (cases and their hand derivations: known_answers.py)."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest
import sympy as sp

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from known_answers import CASES, design_of  # noqa: E402

from rnmpc_verify import model  # noqa: E402
from rnmpc_verify.settings import FAILS, HOLDS  # noqa: E402
from rnmpc_verify.theory import (eq21, eq23, eq33, lemma1, lemma2, property1, remark3,  # noqa: E402
                                 theorem2, theorem3)

PRESET = design_of(CASES["preset"])


@pytest.mark.parametrize("name", ["preset", "unit"])
def test_lipschitz_and_radii(name: str) -> None:
    case = CASES[name]
    d = design_of(case)
    ex = case.expected
    assert property1.lipschitz(d, "literal") == pytest.approx(ex["L_f"], rel=1e-15)
    assert property1.lipschitz(d, "structural") == pytest.approx(ex["L_f_tight"], rel=1e-14)
    assert d.gamma == ex["gamma"]
    lit = lemma1.tightening_radii(d, "literal")
    st = lemma1.tightening_radii(d, "structural")
    assert lit.position == pytest.approx(ex["radii_literal"], rel=1e-14)
    assert lit.pitch == lit.position  # literal: a 3-D ball tightens pitch by the same radius
    assert st.position == pytest.approx(ex["radii_structural"], rel=1e-14)
    assert st.pitch == tuple(0.0 for _ in st.pitch)
    assert lemma1.tightening_radii(d, "literal").position[0] == 0.0


def test_tight_lipschitz_is_exact_golden_ratio() -> None:
    d = design_of(CASES["unit"])
    val = property1.lipschitz_exact(d, "structural")
    assert sp.simplify(val - (1 + sp.sqrt(5)) / 2) == 0
    assert property1.lipschitz_exact(PRESET, "literal") == 21


def test_disturbance_structure_is_derived() -> None:
    st = lemma1.disturbance_structure()
    assert st.entered == (0, 1) and st.reached == (0, 1) and st.unreached == (2,)
    assert st.a_rr == sp.eye(2) and st.g_norm == model.DT_SYM and st.exact


def test_structural_radius_is_the_exact_worst_case() -> None:
    """Simulate the plant against the prediction with the same inputs: random |w| <= w_bar never
    exceed i*gamma, and w = w_bar at constant pitch attains it."""
    d = PRESET
    rng = np.random.default_rng(0)
    n, dt, wbar = d.mpc.horizon, d.mpc.dt, d.limits.heave_max
    radii = lemma1.tightening_radii(d, "structural").position
    for trial in range(200):
        x = np.array([0.0, 1300.0, rng.uniform(-0.7, 0.7)])
        xh = x.copy()
        us = np.column_stack([rng.uniform(0, 20, n), rng.uniform(-0.087, 0.087, n)])
        ws = wbar * (np.ones(n) if trial == 0 else rng.uniform(-1, 1, n))
        if trial == 0:
            us[:, 1] = 0.0
        for i in range(n):
            x = x + dt * model.continuous_numpy(x, us[i], ws[i])
            xh = model.nominal_numpy(xh, us[i], dt)
            err = np.linalg.norm(x - xh)
            assert err <= radii[i + 1] + 1e-9
            assert abs(x[2] - xh[2]) <= 1e-12
            if trial == 0:
                assert err == pytest.approx(radii[i + 1], rel=1e-12)


def test_lemma1_condition_holds_tightly() -> None:
    for r in ("literal", "structural"):
        res = lemma1.evaluate(PRESET, r)
        assert res.verdict == HOLDS and res.margin == 0.0  # tight at i = 1


def test_lemma2_constants() -> None:
    ex = CASES["preset"].expected
    for r in ("literal", "structural"):
        cc = lemma2.cost_constants(PRESET, r)
        assert cc.c == pytest.approx(0.06) and cc.mu == pytest.approx(ex["mu"], rel=1e-14)
        assert cc.L_c == pytest.approx(ex["L_c"], rel=1e-14)
        assert cc.L_v(0.1) == pytest.approx(0.1, rel=1e-14)  # 2 * 0.1 * 0.5


def test_eq21_at_worst_pitch() -> None:
    ex = CASES["preset"].expected
    res = eq21.evaluate(PRESET, "literal")
    assert res.values["first_at_worst_pitch"] == pytest.approx(ex["eq21_first"], abs=1e-14)
    assert res.values["second"] == pytest.approx(ex["eq21_second"], abs=1e-14)
    assert abs(res.values["theta_worst"]) == pytest.approx(math.pi / 4)
    assert res.verdict == HOLDS
    st = eq21.evaluate(PRESET, "structural")  # cone of (22): q2/4 instead of q2
    assert st.values["first_at_worst_pitch"] == pytest.approx(ex["eq21_first"] - 0.045,
                                                              abs=1e-14)
    bad = PRESET.replace("terminal.k1", 0.5)
    assert eq21.evaluate(bad, "literal").verdict == FAILS
    assert eq21.evaluate(bad, "literal").values["theta_worst"] == 0.0  # k1 > 0: cos = 1 worst


def test_eq33_horizon() -> None:
    ex = CASES["preset"].expected
    assert eq33.evaluate(PRESET, "literal").values["n_max"] == pytest.approx(
        ex["eq33_nmax_literal"], rel=1e-14)
    assert eq33.evaluate(PRESET, "structural").values["n_max"] == pytest.approx(
        ex["eq33_nmax_structural"], rel=1e-14)
    unit = design_of(CASES["unit"])
    assert eq33.evaluate(unit, "literal").values["n_max"] == pytest.approx(
        CASES["unit"].expected["eq33_nmax_literal"], rel=1e-14)
    assert eq33.evaluate(PRESET.replace("mpc.horizon", 6), "literal").verdict == FAILS


def test_remark3_literal_sets_empty_in_pitch() -> None:
    lit = remark3.evaluate(PRESET, "literal")
    assert lit.verdict == FAILS and lit.values["pitch_empty_from_step"] == 1
    assert lit.values["pitch_bound_tightened"][0] == pytest.approx(math.pi / 4 - 2)
    assert remark3.evaluate(PRESET, "structural").verdict == HOLDS


def test_terminal_interval_preset_is_empty() -> None:
    ex = CASES["preset"].expected
    for r, lo in (("literal", ex["eps_lower_literal"]), ("structural", ex["eps_lower_structural"])):
        tp = eq23.terminal_parameters(PRESET, r)
        assert not tp.admissible
        assert tp.interval[0] == pytest.approx(lo, rel=1e-13)
        assert tp.interval[1] == pytest.approx(ex["eps_upper"], rel=1e-14)
        assert "(34)" in tp.reason and "|q|" in tp.reason  # the two bounds that collide
        assert tp.epsilon == pytest.approx(0.999 * ex["eps_upper"], rel=1e-14)  # fallback
        assert eq23.evaluate(PRESET, r).verdict == FAILS


def test_terminal_interval_small_disturbance() -> None:
    case = CASES["small_disturbance"]
    d = design_of(case)
    tp = eq23.terminal_parameters(d, "structural")
    assert tp.admissible
    assert tp.interval[0] == pytest.approx(case.expected["eps_lower_structural"], rel=1e-12)
    assert tp.epsilon == pytest.approx(case.expected["eps_structural"], rel=1e-12)
    assert tp.epsilon_f == pytest.approx(0.44 * tp.epsilon**2, rel=1e-12)
    res = theorem2.evaluate(d, "structural", tp.epsilon, tp.epsilon_f)
    assert res.verdict == HOLDS
    assert res.margin == pytest.approx(case.extra["theorem2_margin_structural"](tp.epsilon),
                                       rel=1e-10)
    assert not eq23.terminal_parameters(d, "literal").admissible
    assert eq23.terminal_parameters(d, "literal").interval[0] == pytest.approx(
        case.expected["eps_lower_literal"], rel=1e-12)


def test_design_epsilon_is_kept_and_checked() -> None:
    d = PRESET.replace("terminal.epsilon", 0.05)
    tp = eq23.terminal_parameters(d, "structural")
    assert tp.epsilon == 0.05 and tp.epsilon_f == pytest.approx(0.44 * 0.0025)
    assert not tp.admissible and "(34)" in tp.reason


def test_theorem3_iss_radius() -> None:
    ex = CASES["preset"].expected
    eps = eq23.terminal_parameters(PRESET, "structural").epsilon
    res = theorem3.evaluate(PRESET, "structural", eps)
    assert res.values["radius_sq"] == pytest.approx(ex["iss_radius_sq_structural"], rel=1e-12)
    assert res.verdict == FAILS  # ~440 m > R_d = 5 m
    lit = theorem3.evaluate(PRESET, "literal", eps)
    assert lit.values["vacuous"] is True  # larger than any error the workspace allows


def test_every_derivation_renders_latex() -> None:
    for r in ("literal", "structural"):
        for res in (lemma1.evaluate(PRESET, r), eq21.evaluate(PRESET, r),
                    eq33.evaluate(PRESET, r), eq23.evaluate(PRESET, r),
                    theorem3.evaluate(PRESET, r, 0.05)):
            tex = res.latex()
            assert tex and all(isinstance(v, str) and v for v in tex.values())
    assert "L_{f}" in lemma1.tightening_radii(PRESET, "literal").latex()["radius"]
