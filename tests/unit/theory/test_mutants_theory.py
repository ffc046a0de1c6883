"""Kill tests for the theory modules' sampled mutants (``tests/mutation/run.py theory --sample``):
each says what the mutated line gets wrong."""

from __future__ import annotations

import math

import pytest
import sympy as sp

from rnmpc_verify import load_preset
from rnmpc_verify.report.tables import no_design_label
from rnmpc_verify.theory import registry
from rnmpc_verify.theory.condition import ReadingContext


def _contexts() -> dict[str, ReadingContext]:
    # fresh per test, not a fixture: a context memoises what it computed, and a mutation run
    # (tests/mutation/survivors.py) computes fixtures once, on the real code
    d = load_preset()
    return {r: ReadingContext(d, r) for r in ("literal", "structural")}


def test_an_impossibility_is_labelled_with_its_premises() -> None:
    contexts = _contexts()
    # "no design can satisfy it" would claim more than the proof: it assumes eps > 0, k1 != 0
    # and u_under >= 0, and the label must say so (a renamed key drops them from the report)
    c = registry.get("terminal.input_admissible")
    for ctx in contexts.values():
        ndc = c.no_design_can(ctx)
        assert ndc["premises"] == "eps > 0, k1 != 0 and u_under >= 0"
        assert no_design_label({"no_design_can": ndc}) == (
            "no design with eps > 0, k1 != 0 and u_under >= 0 can satisfy it"
        )


def test_property1_floats_agree_with_the_exact_margin() -> None:
    contexts = _contexts()
    # L_f's margin is L_f(reading) - L_f(structural): 0.950 literal, 0 structural, both >= 0, so
    # both hold with no round-off note; a verdict rule other than margin >= 0 is overturned by
    # the exact settlement and leaves an "exact_verdict" note behind
    c = registry.get("property1.lipschitz")
    lit = c._closed(contexts["literal"], "holds", {}, {})
    st = c._closed(contexts["structural"], "holds", {}, {})
    assert (lit.verdict, st.verdict) == ("holds", "holds")
    assert 0 < lit.margin < 1 and st.margin == 0.0
    assert "exact_verdict" not in lit.values and "exact_verdict" not in st.values


def test_theorem3_says_when_its_region_is_vacuous() -> None:
    contexts = _contexts()
    # literal: rho_D = 2.17e4 m is above the workspace bound mu = 1.21e4 m, so the ISS region says
    # nothing about this workspace, and the summary must say it
    c = registry.get("theorem3.iss_region")
    lit = contexts["literal"].result(c)
    assert lit.values["vacuous"] is True
    assert c.summary(lit).endswith("; D is larger than the workspace bound mu (vacuous)")
    st = contexts["structural"].result(c)
    assert st.values["vacuous"] is False and "vacuous" not in c.summary(st)


def test_lemma1_exact_margins_are_the_radii_minus_the_worst_drift() -> None:
    # the terms the verdict is settled by must be the same gaps the condition reports: step i's
    # reading radius (literal: gamma (L^i - 1) / (L - 1), a geometric sum) minus the exact worst
    # drift, as tightening_radii computes both in exact rationals
    from rnmpc_verify.theory.lemma1 import CONDITION, tightening_radii

    for reading, ctx in _contexts().items():
        d = ctx.design
        mine, sup = tightening_radii(d, reading), tightening_radii(d, "structural")
        terms = CONDITION.exact_margins(ctx)
        n = d.mpc.horizon
        assert len(terms) == 2 * n
        for i in range(1, n + 1):
            want = float(mine.exact_position[i] - sup.exact_position[i])
            got = float(terms[2 * (i - 1)])
            assert math.isclose(got, want, rel_tol=1e-12, abs_tol=1e-12), (reading, i, got, want)


def test_eq23_upper_margin_is_alpha_eps_squared_minus_eps_f() -> None:
    # with the design's eps and an eps_f 100 times the choice, eps_f lies above alpha eps^2: the
    # (23) upper term must be that (negative) difference, the one the exact settlement reads
    from rnmpc_verify.theory.eq23 import CONDITION as EQ23
    from rnmpc_verify.theory.exact_terms import feasibility

    base = load_preset()
    tp = ReadingContext(base, "literal").terminal
    eps, eps_f = float(tp.epsilon), 100.0 * float(tp.epsilon_f)
    d = base.replace("terminal.epsilon", eps).replace("terminal.epsilon_f", eps_f)
    for reading in ("literal", "structural"):
        ctx = ReadingContext(d, reading)
        (upper,) = [m for m in EQ23.exact_margins(ctx) if m.label == "(23) upper"]
        alpha = float(feasibility(d, reading).alpha)
        want = alpha * eps**2 - eps_f
        assert want < 0 and math.isclose(float(upper.value), want, rel_tol=1e-9)
        assert ctx.result(EQ23).verdict == "fails"


def test_eq33_evidence_compares_the_horizon_with_its_bound() -> None:
    from rnmpc_verify.theory.eq33 import CONDITION as EQ33

    ev = _contexts()["literal"].result(EQ33).evidence
    assert ev["lhs"] == load_preset().mpc.horizon == 5 and math.isclose(ev["rhs"], 5.970223141259935)


def test_remark3_has_a_step_to_tighten_from_a_horizon_of_two() -> None:
    # (9d) tightens steps i = 1..N-1: N = 2 has one (its position and pitch terms), N = 1 none
    from rnmpc_verify.theory.remark3 import CONDITION as R3

    base = load_preset()
    two = R3.exact_margins(ReadingContext(base.replace("mpc.horizon", 2), "literal"))
    one = R3.exact_margins(ReadingContext(base.replace("mpc.horizon", 1), "literal"))
    assert len(two) == 2 and all(m.label != "no step i = 1..N-1 to tighten" for m in two)
    assert [m.label for m in one] == ["no step i = 1..N-1 to tighten"]


def test_lemma1_sampled_reading_reports_its_term() -> None:
    from rnmpc_verify.theory.lemma1 import CONDITION as L1

    d = load_preset()
    v = ReadingContext(d, "sampled").result(L1).values
    assert math.isclose(v["sampled_term"], v["gamma_sampled"] - d.gamma, rel_tol=1e-12)


def test_property1_objective_is_the_squared_norm_gap() -> None:
    # ||A v||^2 - L^2 ||v||^2 at a point, from the Jacobian itself
    import sympy as sp

    from rnmpc_verify import model
    from rnmpc_verify.theory.property1 import jacobian_objective

    L = sp.Rational(3, 2)
    vs, obj, _ = jacobian_objective(L)
    a = model.nominal_map().jacobian(sp.Matrix(model.X_SYM))
    point = dict(
        zip(vs, (sp.Rational(1, 5), sp.Rational(7), sp.Rational(1, 2), sp.Rational(-1, 3), 2), strict=True)
    )
    v = sp.Matrix(vs[2:]).subs(point)
    av = (a * sp.Matrix(vs[2:])).subs(point)
    rest = {s: 1 for s in obj.free_symbols - set(vs)}  # the design symbols (dt): any value
    want = (av.dot(av) - L**2 * v.dot(v)).subs(rest)
    assert sp.simplify(obj.subs(point).subs(rest) - want) == 0


def test_theorem3_says_whether_its_region_lies_inside_phi() -> None:
    # w_bar = 0: rho_D = 0 <= eps, the ISS region lies inside Phi; the preset's lies far outside
    c = registry.get("theorem3.iss_region")
    calm = load_preset().replace("limits.heave_max", 0.0)
    for reading in ("literal", "structural"):
        v = ReadingContext(calm, reading).result(c).values
        assert v["radius"] == 0.0 < v["epsilon"] and v["inside_Phi"] is True
        assert _contexts()[reading].result(c).values["inside_Phi"] is False


def test_eq21_stationary_points_of_small_trigonometric_forms() -> None:
    # d/dtheta c^i s^j = -i c^(i-1) s^(j+1) + j c^(i+1) s^(j-1), found as real roots in t = tan(theta/2)
    from rnmpc_verify.theory.eq21 import _stationary

    def one(*_: float) -> float:
        return 1.0

    # cos: -sin = 0 at theta = 0; its t-polynomial -2t - 2t^3 has a zero constant coefficient,
    # which only the high end may be trimmed of
    assert [round(x, 12) for x in _stationary([((1, 0), one)], ())] == [0.0]
    # cos + sin: cos - sin = 0 at pi/4 (and -3 pi/4 outside the band), never at -pi/4
    got = _stationary([((1, 0), one), ((0, 1), one)], ())
    assert any(math.isclose(x, math.pi / 4) for x in got)
    assert not any(math.isclose(x, -math.pi / 4) for x in got)


def test_feasibility_margins_name_their_terms() -> None:
    # the labels are what check and recheck print for each exact term of (34)
    from rnmpc_verify.theory.exact_terms import feasibility

    ft = feasibility(load_preset(), "literal")
    labels = [m.label for m in ft.margins(sp.Rational(1, 10), sp.Rational(1, 1000))]
    assert "L_v g_{N-1} > 0" in labels


# --------------------------------------------------------------------------- the seed-2027 sample


def test_eq33_ratio_over_an_underflowed_product_is_signed_infinity() -> None:
    """a / 0 (a product of positive values that underflowed) is +inf or -inf by a's sign, 0 for
    a = 0: a ratio without its sign would raise instead of giving the float margin."""
    from rnmpc_verify.theory.eq33 import _ratio

    assert _ratio(2.0, 0.0) == math.inf and _ratio(-1.0, 0.0) == -math.inf and _ratio(0.0, 0.0) == 0.0
    assert _ratio(1.0, 4.0) == 0.25


def test_theorem2_summary_says_which_side_gamma_is_on() -> None:
    """A holding Theorem 2 reads gamma <= the bound, a failing one gamma > it (a summary that
    always said ">" would print a proved recursive feasibility as broken)."""
    from rnmpc_verify.settings import FAILS, HOLDS
    from rnmpc_verify.theory.common import ReadingResult

    c = registry.get("theorem2.recursive_feasibility")
    v = {"gamma": 0.1, "rhs": 0.5, "epsilon": 0.2, "epsilon_lower_bound": 0.05}
    assert " <= (alpha - eps_f)" in c.summary(ReadingResult(HOLDS, v, 0.4, {}))
    assert " > (alpha - eps_f)" in c.summary(ReadingResult(FAILS, {**v, "gamma": 0.9}, -0.4, {}))


def test_remark3_summary_names_the_sonar_view_the_keep_out_reaches_past() -> None:
    """A failing Remark 3 whose pitch bound admits the legs names the keep-out radius and the
    sonar view it reaches past, also where no tightened pitch bound was computed."""
    from rnmpc_verify.settings import FAILS
    from rnmpc_verify.theory.common import ReadingResult
    from rnmpc_verify.theory.condition import num

    c = registry.get("remark3.tightened_sets")
    for v in (
        {"keep_out_radius": [5.0], "sonar_view": 3.0, "pitch_bound_tightened": [1.0], "worst_leg_pitch": 0.1},
        {"keep_out_radius": [5.0], "sonar_view": 3.0},
    ):
        assert c.summary(ReadingResult(FAILS, v, -2.0, {})) == (
            f"the keep-out radius {num(5.0)} m reaches past the sonar view {num(3.0)} m"
        )


def test_eq23_pitch_rate_bound_on_eps_is_q_bar_over_k2() -> None:
    """kappa(Phi) in U for the pitch rate: |k2 e_theta| <= q_bar on |e_theta| <= eps bounds eps by
    q_bar / |k2| (a product would admit a level that breaks the input limit whenever |k2| > 1)."""
    from rnmpc_verify.theory.eq23 import epsilon_bounds

    d = load_preset().replace("terminal.k2", -2.5)  # the preset's |k2| is 1: product and ratio agree
    assert abs(d.terminal.k2) == 2.5
    for r in ("literal", "structural"):
        (b,) = [x for x in epsilon_bounds(d, r) if x.source == "kappa(Phi) in U: |q| = |k2 e_theta| <= q_bar"]
        assert b.side == "upper"
        assert math.isclose(b.value, d.limits.pitch_rate_max / abs(d.terminal.k2), rel_tol=1e-15)


def test_an_undecided_summary_counts_no_certificate_as_zero() -> None:
    from rnmpc_verify.theory.common import ReadingResult
    from rnmpc_verify.theory.condition import ForallCondition

    c = ForallCondition("x.y", "t", "()", "s")
    assert c.summary(ReadingResult("inconclusive", {"problems": 2}, None, {})) == (
        "undecided: 0 of 2 statements certified, none refuted, within the budget"
    )


def test_a_closed_forms_summary_shows_its_inequality_and_both_sides() -> None:
    from rnmpc_verify.theory.common import ReadingResult
    from rnmpc_verify.theory.condition import Condition, num

    res = ReadingResult(
        "holds", {}, 1.0, {"kind": "closed_form", "inequality": "a <= b", "lhs": 1.0, "rhs": 2.0}
    )
    assert (
        Condition("x.y", "t", "()", "s").summary(res)
        == f"a <= b: {num(1.0)} vs {num(2.0)} (margin {num(1.0)})"
    )


def test_an_impossibility_names_the_proof_that_backs_it() -> None:
    c = registry.get("terminal.input_admissible")
    for ctx in _contexts().values():
        assert c.no_design_can(ctx)["obligation"].startswith("proofs/test_proof_impossibility.py::")


def test_lambdified_evaluates_at_its_arguments() -> None:
    from rnmpc_verify.theory.common import lambdified

    x, y = sp.symbols("x y")
    assert lambdified((x, y), x**2 - y)(3.0, 1.0) == 8.0


def test_property1_exact_margin_is_the_readings_own_constant_minus_the_sup() -> None:
    """The literal L_f = 21 exceeds sup ||df/dx|| (about 20.05): its exact margin is positive; the
    structural constant is that sup, margin 0 (a margin taken from the structural constant in
    every reading would prove the literal reading with no room)."""
    contexts = _contexts()
    c = registry.get("property1.lipschitz")
    lit, st = c.exact_margins(contexts["literal"])[0], c.exact_margins(contexts["structural"])[0]
    assert sp.simplify(st) == 0
    assert 0.9 < float(sp.N(lit, 30)) < 1.0


# --------------------------------------------------------------------------- the seed-2027 findings


def _empty_23() -> object:
    # lambda_max(P) - lambda_min(Q) = 9.94 > lambda_min(P) = 1: no eps_f meets (23) in the
    # structural reading, beta eps^2 <= eps_f <= lambda_min(P) eps^2 for no eps > 0
    return load_preset().replace("mpc.P", [[10.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])


def test_an_empty_23_bounds_eps_from_above_by_zero() -> None:
    """When (23)'s lower coefficient exceeds its upper one, (23) admits no eps > 0: its bound is
    eps <= 0, an upper bound, and it is the one the choice of eps collides with (a bound of
    another side would be left out of the interval, and eps chosen below an input limit instead,
    as if (23) could hold)."""
    from rnmpc_verify.theory.eq23 import epsilon_bounds, terminal_parameters

    d = _empty_23()
    (empty,) = [b for b in epsilon_bounds(d, "structural") if b.source.startswith("(23) empty")]
    assert (empty.side, empty.value) == ("upper", 0.0)
    tp = terminal_parameters(d, "structural")
    assert not tp.admissible and tp.interval is not None and tp.interval[1] == 0.0
    assert tp.reason.endswith("but (23) empty: lower coefficient 9.94 > upper coefficient 1 needs eps <= 0")


def test_theorem2_has_no_exact_margin_without_an_eps() -> None:
    """(34) is evaluated at the chosen eps, eps_f: where (23) leaves none there is nothing to
    evaluate it at, and its exact margin terms are None ("no exact margin is derived"), not an
    error."""
    c = registry.get("theorem2.recursive_feasibility")
    ctx = ReadingContext(_empty_23(), "structural")
    assert ctx.terminal.epsilon is None
    assert c.exact_margins(ctx) is None
    assert ctx.result(c).verdict == "inconclusive"


def test_mu_measures_the_depth_from_both_ends_of_the_workspace() -> None:
    """mu of Lemma 2 is sup ||x - x_l|| over the workspace: a target's depth offset is the larger
    of its distances to z_min and z_max. The preset's z_min is 0, where |z_l - z_min| and
    |z_l + z_min| agree; a workspace from z = 500 m tells them apart (the exact mu must be the
    float mu_workspace computes, and the leg's 800 m to z_min, not 1800 m)."""
    from rnmpc_verify.theory.common import mu_workspace
    from rnmpc_verify.theory.exact_terms import mu

    d = load_preset().replace("mission.workspace", [[0.0, 10000.0], [500.0, 2000.0]])
    assert d.mission.workspace[1] == (500.0, 2000.0)
    assert math.isclose(float(mu(d)), mu_workspace(d), rel_tol=1e-12)
    # the first target (1600, 1300): dx = 8400, dz = max(800, 700); the largest of the legs
    th = math.radians(float(d.raw["limits"]["pitch_max_deg"]))
    assert float(mu(d)) >= math.sqrt(8400**2 + 800**2 + th**2)
    assert float(mu(d)) < math.sqrt(8400**2 + 1800**2)


def test_exact_at_rounds_an_irrational_value_up_to_the_next_float() -> None:
    """The radii of (8) are upper bounds: a value that is no rational (sqrt(2 dt) at dt = 1) is
    taken as the next float above it, which lies above the true value; a rational one (at dt =
    2: 2) exactly."""
    from rnmpc_verify.theory.common import exact_q
    from rnmpc_verify.theory.lemma1 import DT, _exact_at

    expr = sp.sqrt(2 * DT)
    got = _exact_at(expr, {DT: 1.0})
    assert got == exact_q(math.nextafter(math.sqrt(2.0), math.inf))
    assert sp.Rational(int(got.p), int(got.q)) > sp.sqrt(2)
    assert _exact_at(expr, {DT: 2.0}) == exact_q(2)


def test_lemma2_fails_when_lambda_p_only_equals_lambda_q() -> None:
    """Lemma 2 asks lambda(Q) < lambda(P), strictly: P = Q leaves a margin of exactly 0 and the
    condition fails in both readings (a verdict of margin >= 0 would call the tie a hold)."""
    from rnmpc_verify.theory.lemma2 import evaluate

    base = load_preset()
    d = base.replace("mpc.P", [list(row) for row in base.mpc.Q])
    for reading in ("literal", "structural"):
        res = evaluate(d, reading, None)
        assert res.values["sub_margins"]["eigen_order"] == 0.0 and res.margin == 0.0
        assert res.verdict == "fails", reading


def test_lipschitz_objective_is_the_squared_gap_of_two_states() -> None:
    """||f(x1,u) - f(x2,u)||^2 - L^2 ||x1 - x2||^2 with x1 = (x + dx, z + dz, theta1), x2 = (x, z,
    theta2), checked against f itself at a point: the offsets dx, dz enter f(x1) (an objective
    built from f(x, z, theta1) would lose them, and read 0 for the states' position gap)."""
    from rnmpc_verify import model
    from rnmpc_verify.theory.property1 import lipschitz_objective

    L = sp.Integer(2)
    (dx, dz, t1, t2, u), obj = lipschitz_objective(L)
    f = model.nominal_map()
    xs, zs, th = model.X_SYM
    pt = {dx: 3, dz: 4, t1: sp.Rational(1, 2), t2: sp.Rational(-1, 3), u: 7}
    x1 = {xs: xs + 3, zs: zs + 4, th: sp.Rational(1, 2)}
    gap = f.subs(x1, simultaneous=True) - f.subs({th: sp.Rational(-1, 3)})
    want = gap.dot(gap) - L**2 * (3**2 + 4**2 + sp.Rational(5, 6) ** 2)
    assert sp.simplify(obj.subs(pt) - want.subs(pt)) == 0
    # equal pitches: f(x1) - f(x2) = (dx, dz, 0), so the objective is (1 - L^2)(dx^2 + dz^2)
    assert sp.simplify(obj.subs({**pt, t2: sp.Rational(1, 2)})) == -75


def test_property1_says_which_error_left_its_exact_constant_unbuilt(monkeypatch: pytest.MonkeyPatch) -> None:
    """Where sympy cannot build the exact L_f (a ValueError from its radical evaluation), nothing
    is claimed and the note names the error sympy raised, so that the reader can tell it apart
    from another failure."""
    from rnmpc_verify.theory import property1

    def refuse(*_: object) -> object:
        raise ValueError("radical evaluation failed")

    monkeypatch.setattr(property1, "lipschitz_exact", refuse)
    c = registry.get("property1.lipschitz")
    res = c._closed(_contexts()["literal"], "inconclusive", {}, {})
    assert res.margin is None and res.verdict == "inconclusive"
    assert res.values["exact_verdict"] == "the exact L_f could not be built (sympy: ValueError)"
