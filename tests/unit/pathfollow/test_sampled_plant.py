"""The path-following bounds hold for the vehicle: the continuous plant (2) with held inputs and
any |w(t)| <= w_bar between samples, integrated independently (scipy's solve_ivp on the model's
inertial-frame rates), against the Euler prediction (5) with the same inputs."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from rnmpc_verify import model
from rnmpc_verify.design import load_design
from rnmpc_verify.pathfollow import conditions as cond
from rnmpc_verify.pathfollow import dynamics

REPAIRED = Path(__file__).resolve().parents[3] / "rnmpc_verify" / "presets" / "tase2024_repaired.toml"
D = load_design(str(REPAIRED))
DT, N = D.mpc.dt, D.mpc.horizon
U_BAR, Q_BAR, W_BAR = D.limits.surge_max, D.limits.pitch_rate_max, D.limits.heave_max
THETA_L = math.radians(11.0)  # a climbing leg; the bounds do not depend on it
NORMAL = np.array([math.sin(THETA_L), math.cos(THETA_L)])  # x-z-down frame of dynamics.frame
SETTINGS = settings(max_examples=20, deadline=None, derandomize=True, database=None)


def _flow_step(x, u, heave, t0, pieces=8):  # noqa: ANN001, ANN202
    """One dt of (2) with u = (surge, q) held; ``heave(t, x)`` is held on each of ``pieces``
    sub-intervals (so a bang-bang or state-feedback w has its jumps at span ends only)."""
    h = DT / pieces
    for j in range(pieces):
        a = t0 + j * h
        w = float(np.clip(heave(a, x), -W_BAR, W_BAR))
        sol = solve_ivp(lambda t, y: model.continuous_numpy(y, u, w), (a, a + h), x,
                        rtol=1e-11, atol=1e-11, method="DOP853")
        x = sol.y[:, -1]
    return x


def _cross_track_errors(x0, inputs, heave):  # noqa: ANN001, ANN202
    """|e_vehicle - e_predicted| at steps 0..n (e = n . (p - p_l), p_l at the origin)."""
    x, xh, out = np.array(x0, float), np.array(x0, float), [0.0]
    for k, u in enumerate(inputs):
        x = _flow_step(x, np.asarray(u, float), heave, k * DT)
        xh = model.nominal_numpy(xh, u, DT)
        out.append(abs(float(NORMAL @ (x[:2] - xh[:2]))))
    return out


def _heave(kind: str, period: float, phase: float, signs: list[int], inputs) -> object:  # noqa: ANN001
    """Admissible heave profiles: held, bang-bang, sinusoid, random piecewise-constant,
    state feedback on the pitch rate and on the cross-track error."""
    def by_kind(t: float, x: np.ndarray) -> float:
        k = min(int(t // DT), len(inputs) - 1)
        if kind == "held":
            return -W_BAR
        if kind == "bang":
            return W_BAR * (1 if math.floor((t + phase) / period) % 2 == 0 else -1)
        if kind == "sine":
            return W_BAR * math.sin(2 * math.pi * t / period + phase)
        if kind == "random":
            return W_BAR * signs[int(t / (DT / 8)) % len(signs)]
        if kind == "feedback_q":
            return -W_BAR * math.copysign(1.0, inputs[k][1])
        return W_BAR * math.copysign(1.0, float(NORMAL @ x[:2]))  # w = w_bar sign(e)

    return by_kind


@st.composite
def cases(draw):  # noqa: ANN001, ANN201
    inputs = [
        (draw(st.floats(0.0, U_BAR)), draw(st.sampled_from([Q_BAR, -Q_BAR, 0.0])) if draw(st.booleans())
         else draw(st.floats(-Q_BAR, Q_BAR)))
        for _ in range(N)
    ]
    psi0 = draw(st.floats(-0.6, 0.6))
    kind = draw(st.sampled_from(["held", "bang", "sine", "random", "feedback_q", "feedback_e"]))
    period = draw(st.floats(2.0, 40.0))
    phase = draw(st.floats(0.0, 10.0))
    signs = draw(st.lists(st.sampled_from([-1, 1]), min_size=8, max_size=8 * N))
    e0 = draw(st.floats(-20.0, 20.0))
    x0 = (e0 * NORMAL[0], e0 * NORMAL[1], THETA_L + psi0)
    return x0, inputs, _heave(kind, period, phase, signs, inputs)


@SETTINGS
@given(cases())
def test_the_tightening_bounds_the_sampled_plant(case) -> None:  # noqa: ANN001
    """Property: for held inputs in U, |q| <= q_bar, and admissible heave (held, bang-bang at 2-40 s,
    sinusoids, random piecewise-constant, w = -w_bar sign(q_k), w = w_bar sign(e)), the vehicle's
    cross-track error against the Euler prediction stays within r_i = i gamma at every step."""
    x0, inputs, heave = case
    errs = _cross_track_errors(x0, inputs, heave)
    radii = cond.tightening(D, "structural")
    assert all(e <= r + 1e-7 for e, r in zip(errs, radii, strict=True)), (errs, radii)


def test_the_euler_only_tightening_is_exceeded_by_the_vehicle() -> None:
    """Without the sampled term (r_i = i w_bar dt, the Euler model's tightening) the vehicle
    leaves the tube: u = u_bar, q = q_bar, w = -w_bar from psi = 0 add ~u_bar q_bar dt^2/2 per step."""
    inputs = [(U_BAR, Q_BAR)] * N
    errs = _cross_track_errors((0.0, 0.0, THETA_L), inputs, lambda t, x: -W_BAR)
    euler_only = [i * W_BAR * DT for i in range(N + 1)]
    over = [e - r for e, r in zip(errs, euler_only, strict=True)]
    assert over[1] > 0.8 * U_BAR * Q_BAR * DT**2 / 2, over
    assert all(e <= r + 1e-9 for e, r in zip(errs, cond.tightening(D, "structural"), strict=True))


def test_the_sampled_term_is_derived_from_the_model() -> None:
    """The exact one-step defect is the flow minus the Euler step (checked against quadrature),
    e'' = -u q cos psi, d e_dot / d w = cos psi, and gamma = w_bar dt + u_bar q_bar dt^2 / 2."""
    u, q = model.U_SYM
    st_ = dynamics.sampled_structure()
    assert st_.e_free and st_.psi_exact
    assert sp.simplify(st_.second_derivative + u * q * sp.cos(dynamics.PSI)) == 0
    defect = sp.lambdify((u, q, dynamics.PSI, model.DT_SYM), dynamics.sampled_defect())
    for uu, qq, p0 in ((20.0, 0.08, 0.3), (5.0, -0.05, -0.7)):
        x = np.array([0.0, 0.0, THETA_L + p0])
        flow = solve_ivp(lambda t, y: model.continuous_numpy(y, (uu, qq), 0.0), (0, DT), x, rtol=1e-12,
                         atol=1e-12).y[:, -1]
        euler = model.nominal_numpy(x, (uu, qq), DT)
        assert float(NORMAL @ (flow[:2] - euler[:2])) == pytest.approx(defect(uu, qq, p0, DT), abs=1e-9)
    g = dynamics.gamma(D)
    assert g == pytest.approx(W_BAR * DT + U_BAR * Q_BAR * DT**2 / 2, rel=1e-12)
    assert g >= W_BAR * DT + U_BAR * Q_BAR * DT**2 / 2  # rounded up, never down
    assert dynamics.sampled_term(D) == pytest.approx(U_BAR * Q_BAR * DT**2 / 2, rel=1e-9)


def test_gamma_enters_every_claim() -> None:
    """The invariance box, the tightening and the ISS sigma use the vehicle's gamma."""
    t = cond.terminal(D)
    inv = t.of("invariance")[0]
    assert float(inv.box[2][1]) == pytest.approx(dynamics.gamma(D), rel=1e-12)
    assert cond.tightening(D, "structural")[1] == pytest.approx(dynamics.gamma(D), rel=1e-15)
    exact = cond._exact_tightening(D, "structural")
    assert exact[1] == dynamics.gamma_exact(D)
