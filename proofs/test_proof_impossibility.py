"""No design can: Assumption 3 on Phi, kappa(Phi) in U, and a compact invariant set under held heave.

Each obligation is over all parameters (sympy symbols), not one design; designs appear only as
counterexamples to the unqualified claims (:mod:`rnmpc_verify.theory.impossibility`).

1. (17) fails on every Phi: Delta(0, eps, 0) = Q_zz eps^2 > 0 for every Q, R, P, gain, dt, leg.
2. kappa(Phi) in U fails whenever u_under >= 0 and k1 != 0; with k1 = 0 (which (19) excludes)
   and u_under = 0 it holds (a counterexample design to the claim as worded in the issue).
3. Held heave w = +w_bar > 0: the position drifts at a rate delta > 0 along a fixed direction,
   for the continuous model (2) and the Euler model (4), whenever theta_bar < theta* =
   (pi - atan2(w_bar, u_under) + atan2(w_bar, u_bar)) / 2; the preset's pi/4 is inside (theta* =
   pi/4 + atan(1/10)/2 = 47.86 deg). The issue's chain is right for theta_bar < pi/4 but at
   theta_bar = pi/4 its coefficient is 0, so it proves no growth there: its step "coefficient >= 0,
   so x grows linearly" is wrong at the preset's value; the tilted direction closes it. Above
   theta* (theta_bar > theta*: no direction c has c . x_dot > 0 for every admissible input)
   explicit cycles of a counterexample design keep the state bounded under the held heave;
   theta_bar = theta* itself is not covered.
"""

from __future__ import annotations

import itertools

import sympy as sp

from rnmpc_verify import load_preset, model
from rnmpc_verify.theory import eq20, lemma2, impossibility as imp

W, UMIN, UMAX, THB = imp.WBAR, imp.UMIN, imp.UMAX, imp.THBAR


# --------------------------------------------------------------------------- Assumption 3

def test_assumption3_fails_on_every_phi() -> None:
    """Generic 3x3 Q, P and 2x2 R (all symbols), any k1, k2, dt, theta_l: Delta(0, eps, 0) =
    Q_zz eps^2, and Q_zz > 0 for every positive definite Q (a principal minor)."""
    q = sp.Matrix(3, 3, sp.symbols("q0:9", real=True))
    r = sp.Matrix(2, 2, sp.symbols("r0:4", real=True))
    p = sp.Matrix(3, 3, sp.symbols("p0:9", real=True))
    assert sp.expand(imp.assumption3_witness(q, r, p) - q[1, 1] * imp.EPS**2) == 0
    # the point (0, eps, 0) is in Phi for every eps > 0
    assert sp.simplify(sp.sqrt(0 + imp.EPS**2 + 0) - imp.EPS) == 0


def test_assumption3_printed_form_agrees() -> None:
    """The printed (20) at e = (0, eps, 0) is q2 eps^2 too (literal reading)."""
    qd, rd = sp.symbols("q1 q2 q3", positive=True), sp.symbols("r1 r2", positive=True)
    ex, ez, eth = lemma2.E_SYM
    printed = eq20.printed_expr(qd, rd).subs({ex: 0, ez: imp.EPS, eth: 0})
    assert sp.expand(printed - qd[1] * imp.EPS**2) == 0 and printed.is_positive


# --------------------------------------------------------------------------- kappa(Phi) in U

def test_input_admissibility_fails_for_every_nonzero_gain() -> None:
    """u at e_x = -eps and +eps: one of them is -|k1| eps < 0 <= u_under whenever k1 != 0."""
    u_minus, u_plus, k1 = imp.surge_range_on_phi()
    kneg = sp.Symbol("k", negative=True)
    kpos = sp.Symbol("k", positive=True)
    assert u_plus.subs(k1, kneg).is_negative      # (19): k1 < 0 -> u(eps, 0, 0) < 0
    assert u_minus.subs(k1, kpos).is_negative     # k1 > 0 -> u(-eps, 0, 0) < 0
    assert (u_plus.subs(k1, kneg) - UMIN).is_negative


def test_input_admissibility_holds_with_k1_zero() -> None:
    """Counterexample design to the unqualified claim: k1 = 0, u_under = 0 and |k2| eps <= q_bar
    give kappa(Phi) in U (u = 0, |q| <= |k2| eps), certified by the checklist's own problems."""
    from rnmpc_verify.certify import CERTIFIED, decide
    from rnmpc_verify.certify.checklist import forall_problems

    d = load_preset().replace("terminal.k1", 0.0)
    probs = [p for cid, p in forall_problems(d, "structural") if cid == "terminal.input_admissible"]
    assert len(probs) == 3
    assert all(decide(p, budget_s=5.0).status == CERTIFIED for p in probs)
    u_minus, u_plus, k1 = imp.surge_range_on_phi()
    assert u_minus.subs(k1, 0) == 0 and u_plus.subs(k1, 0) == 0


# --------------------------------------------------------------------------- held heave

def test_velocity_along_a_direction_is_body_form() -> None:
    """From the model (2): c . x_dot = u sin(alpha - theta) + w_bar cos(alpha - theta), and the same
    times dt per Euler step (4)."""
    u, th = model.U_SYM[0], model.X_SYM[2]
    body = u * sp.sin(imp.ALPHA - th) + W * sp.cos(imp.ALPHA - th)
    assert sp.simplify(sp.expand_trig(imp.velocity_along() - body)) == 0
    assert sp.simplify(sp.expand_trig(imp.euler_increment_along() - model.DT_SYM * body)) == 0


def test_phase_form() -> None:
    """u sin psi + w_bar cos psi = sqrt(u^2 + w_bar^2) sin(psi + atan2(w_bar, u)) for u >= 0, and
    atan2(w_bar, u) decreases in u (derivative -w_bar/(u^2 + w_bar^2) < 0), in (0, pi/2]."""
    u = sp.Symbol("u", nonnegative=True)
    lhs = u * sp.sin(imp.PSI) + W * sp.cos(imp.PSI)
    rhs = sp.sqrt(u**2 + W**2) * sp.expand_trig(sp.sin(imp.PSI + sp.atan(W / u)))
    assert sp.simplify(lhs - rhs) == 0
    assert sp.simplify(sp.diff(sp.atan(W / u), u) + W / (u**2 + W**2)) == 0
    assert imp.phase(sp.Integer(0)) == sp.pi / 2


def test_drift_below_threshold_continuous_and_euler() -> None:
    """With alpha = alpha*, psi = alpha* - theta and |theta| <= theta_bar, u in [u_under, u_bar]:
    psi + beta(u) >= alpha* - theta_bar + beta(u_bar) = theta* - theta_bar and
    psi + beta(u) <= alpha* + theta_bar + beta(u_under) = pi - (theta* - theta_bar).
    So theta_bar < theta* puts psi + beta(u) in a compact subset of (0, pi) and c . x_dot >= delta > 0
    (sin > 0 there); integrating (2), or summing (4), c . (p(T) - p(0)) >= delta T."""
    a, ts = imp.drift_direction(), imp.drift_threshold()
    bu, bl = imp.phase(UMAX), imp.phase(UMIN)
    assert sp.simplify((a - THB + bu) - (ts - THB)) == 0
    assert sp.simplify((a + THB + bl) - (sp.pi - (ts - THB))) == 0


def test_preset_is_inside_the_drift_region() -> None:
    """Preset: u_under = 0, u_bar = 20, w_bar = 2, theta_bar = pi/4 < theta* = pi/4 + atan(1/10)/2;
    the drift rate is delta = 2 sin(atan(1/10)/2) ~ 0.0996 m/s: a set of diameter D is left
    within D/delta seconds whatever the inputs (the Euler model: within D/(delta dt) steps)."""
    d = load_preset()
    vals = {W: sp.Rational(repr(d.limits.heave_max))}
    ts = imp.drift_threshold(sp.Integer(0), sp.Rational(repr(d.limits.surge_max))).subs(vals)
    assert sp.simplify(ts - (sp.pi / 4 + sp.atan(sp.Rational(1, 10)) / 2)) == 0
    assert (ts - sp.pi / 4).is_positive
    rate = imp.drift_rate(sp.pi / 4, sp.Integer(0), sp.Integer(20), sp.Integer(2)).subs(vals)
    assert sp.simplify(rate - 2 * sp.sin(sp.atan(sp.Rational(1, 10)) / 2)) == 0
    assert 0.0996 < float(rate) < 0.0997
    # the minimum over the grid of (theta, u) never falls below the end-point value
    alpha = imp.drift_direction(sp.Integer(0), sp.Integer(20)).subs(vals)
    v = imp.velocity_along(alpha).subs(vals)
    for k, u in itertools.product(range(-9, 10), (0, 5, 20)):
        th = sp.pi / 4 * sp.Rational(k, 9)
        assert float(v.subs({model.X_SYM[2]: th, model.U_SYM[0]: u})) >= float(rate) - 1e-15


def test_issue_chain_step_is_vacuous_at_pi_over_4() -> None:
    """The issue's chain: nose-up u cos(theta) >= cot(theta_bar) u sin(theta), nose-down
    x_dot >= -w_bar sin(theta_bar), hence x(T) - x(0) >= w_bar T cos(2 theta_bar)/sin(theta_bar) - C.
    Right for theta_bar < pi/4 (positive coefficient), but at theta_bar = pi/4 (the preset) the
    coefficient is exactly 0: 'coefficient >= 0, so x grows at least linearly' does not follow."""
    chain = imp.issue_chain_rate()
    assert sp.simplify(chain - W * sp.cos(2 * THB) / sp.sin(THB)) == 0
    assert chain.subs(THB, sp.pi / 4) == 0
    assert chain.subs(THB, sp.pi / 6).is_positive
    # the tilted direction does give growth at pi/4 (previous test) and up to theta*


def _rational_angle(c: sp.Rational, s: sp.Rational) -> sp.Expr:
    assert c**2 + s**2 == 1
    return sp.atan2(s, c)


def test_bounded_cycle_above_threshold_continuous() -> None:
    """Counterexample design: the preset with pitch_max_deg = 54 > theta* = 47.86 deg. Pitch
    phi = atan(4/3) (53.13 deg, cos 3/5, sin 4/5), w = +w_bar held, q_bar symbolic: hold +phi
    for 32/(23 q_bar) s at u = u_bar, ramp down at q_bar with u = 0, hold -phi for 17/2 times as
    long with u = 0, ramp up: the net displacement is exactly zero, so the orbit is periodic."""
    d = load_preset().replace("limits.pitch_max_deg", 54.0)
    assert d.limits.pitch_max > float(imp.drift_threshold(0, 20).subs(W, 2))
    phi = _rational_angle(sp.Rational(3, 5), sp.Rational(4, 5))
    assert float(phi) <= d.limits.pitch_max
    qb = sp.Symbol("q_bar", positive=True)
    t_hi = 32 / (23 * qb)
    t_lo = t_hi * sp.Rational(17, 2)
    net = imp.continuous_cycle(phi, qb, sp.Integer(20), sp.Integer(2), t_hi, t_lo)
    assert net == sp.zeros(2, 1)


def test_bounded_cycle_above_threshold_euler() -> None:
    """Counterexample design for the Euler model: pitch_max_deg = 54, pitch_rate_max_deg = 25,
    dt = 1. Pitches with rational cos/sin (53.13, 36.87, 16.26, 0 deg and negatives) step by at
    most 20.61 deg; n_hi steps at +phi with surge a, ramps with u = 0, n_lo steps at -phi with
    surge b, a and b solved exactly: net displacement zero, every input inside U."""
    d = load_preset().replace("limits.pitch_max_deg", 54.0).replace("limits.pitch_rate_max_deg", 25.0)
    ang = {k: _rational_angle(*cs) for k, cs in {
        "p4": (sp.Rational(3, 5), sp.Rational(4, 5)), "p3": (sp.Rational(4, 5), sp.Rational(3, 5)),
        "p2": (sp.Rational(24, 25), sp.Rational(7, 25))}.items()}
    down = [ang["p3"], ang["p2"], sp.Integer(0), -ang["p2"], -ang["p3"]]
    a, b = sp.symbols("a b", real=True)
    n_hi, n_lo = 6, 42  # solves to a = 953/60, b = 1/60
    pitches = [ang["p4"]] * n_hi + down + [-ang["p4"]] * n_lo + down[::-1]
    surges = [a] * n_hi + [0] * 5 + [b] * n_lo + [0] * 5
    net = imp.euler_cycle(pitches, surges, sp.Integer(2), sp.Integer(1))
    sol = sp.solve([net[0], net[1]], [a, b], dict=True)[0]
    assert all(0 <= sol[s] <= d.limits.surge_max for s in (a, b))
    assert net[2] == 0
    qbar = d.limits.pitch_rate_max
    assert all(abs(float(p1 - p0)) <= qbar for p0, p1 in zip(pitches, pitches[1:] + pitches[:1]))
    assert all(abs(float(p)) <= d.limits.pitch_max for p in pitches)
    assert net.subs(sol) == sp.zeros(3, 1)


def test_euler_plant_drifts_for_random_inputs() -> None:
    """The toolkit's numeric Euler plant (model.euler_step lambdified), preset, w = +w_bar held,
    300 steps of random inputs in U with |theta| <= pi/4: c . p rises by >= delta dt every step."""
    import numpy as np

    d = load_preset()
    alpha = float(imp.drift_direction(sp.Integer(0), sp.Integer(20)).subs(W, 2))
    rate = float(imp.drift_rate(sp.pi / 4, sp.Integer(0), sp.Integer(20), sp.Integer(2)).subs(W, 2))
    f = sp.lambdify((*model.X_SYM, *model.U_SYM, model.W_SYM, model.DT_SYM), list(model.euler_step()))
    rng = np.random.default_rng(0)
    x = np.array([0.0, 1300.0, 0.0])
    c = np.array([np.sin(alpha), np.cos(alpha)])
    for _ in range(300):
        u = rng.uniform(0.0, d.limits.surge_max)
        lo = max(-d.limits.pitch_rate_max, (-d.limits.pitch_max - x[2]) / d.mpc.dt)
        hi = min(d.limits.pitch_rate_max, (d.limits.pitch_max - x[2]) / d.mpc.dt)
        nxt = np.array(f(*x, u, rng.uniform(lo, hi), d.limits.heave_max, d.mpc.dt))
        assert c @ (nxt[:2] - x[:2]) >= rate * d.mpc.dt - 1e-12
        x = nxt
