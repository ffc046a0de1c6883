"""One kinematics model, Eqs. (2)-(6): frame conventions and numpy/CasADi/sympy agreement."""

from __future__ import annotations

import math

import numpy as np
import sympy as sp
from hypothesis import given
from hypothesis import strategies as st

from rnmpc_verify import model
from rnmpc_verify.settings import MODEL_AGREEMENT_TOL

finite = st.floats(-1e3, 1e3)
angles = st.floats(-1.5, 1.5)


def test_split_form_sums_to_eq2() -> None:
    x, z, th = model.X_SYM
    u, q = model.U_SYM
    w = model.W_SYM
    expected = sp.Matrix([u * sp.cos(th) + w * sp.sin(th), -u * sp.sin(th) + w * sp.cos(th), q])
    assert sp.simplify(model.continuous() - expected) == sp.zeros(3, 1)
    # ||K|| = |w|: the disturbance bound of W in Eq. (4) is exact.
    assert sp.simplify(model.underactuated().norm() - sp.Abs(w)) == 0


def test_frame_conventions() -> None:
    # Nose-up pitch with forward surge climbs: z (depth) decreases.
    xdot = model.continuous_numpy([0, 100, 0.3], [10, 0], 0.0)
    assert xdot[0] > 0 and xdot[1] < 0
    # Positive heave at level pitch moves the vehicle down (body Z axis points down).
    assert model.continuous_numpy([0, 100, 0.0], [0, 0], 1.0)[1] == 1.0
    # Eq. (1): a leg going deeper has a nose-down (negative) reference pitch.
    assert model.reference_pitch(0, 100, 100, 200) == -math.pi / 4
    # J(theta) of Eq. (25) maps the body X axis onto the direction of travel of Eq. (2).
    th = 0.4
    rot = np.array(model.body_to_inertial(sp.Float(th)), dtype=float)
    assert np.allclose(rot @ [1, 0], [math.cos(th), -math.sin(th)])
    assert np.allclose(rot @ [0, 1], [math.sin(th), math.cos(th)])


def test_euler_step_is_nominal_plus_disturbance() -> None:
    diff = model.euler_step() - model.nominal_map() - model.underactuated() * model.DT_SYM
    assert sp.simplify(diff) == sp.zeros(3, 1)


@given(finite, finite, angles, st.floats(0, 20), st.floats(-0.1, 0.1), st.floats(0.01, 5))
def test_numpy_casadi_sympy_agree(x, z, th, u, q, dt) -> None:
    """Property: the three evaluations of f(x, u) agree to MODEL_AGREEMENT_TOL."""
    xs, us = np.array([x, z, th]), np.array([u, q])
    f_np = model.nominal_numpy(xs, us, dt)
    f_ca = np.array(model.nominal_casadi(dt)(xs, us)).ravel()
    subs = dict(zip((*model.X_SYM, *model.U_SYM, model.DT_SYM), (x, z, th, u, q, dt)))
    f_sp = np.array([float(e.evalf(30, subs=subs)) for e in model.nominal_map()])
    assert np.max(np.abs(f_np - f_sp)) <= MODEL_AGREEMENT_TOL * max(1.0, np.max(np.abs(f_sp)))
    assert np.max(np.abs(f_ca - f_sp)) <= MODEL_AGREEMENT_TOL * max(1.0, np.max(np.abs(f_sp)))


def test_numpy_broadcasts_over_batches() -> None:
    xs = np.zeros((4, 3))
    us = np.tile([2.0, 0.1], (4, 1))
    out = model.nominal_numpy(xs, us, 0.5)
    assert out.shape == (4, 3) and np.allclose(out[:, 0], 1.0) and np.allclose(out[:, 2], 0.05)


def test_sympy_to_casadi_rejects_unknown() -> None:
    import casadi as ca
    import pytest

    a = sp.Symbol("a")
    with pytest.raises(TypeError, match="unsupported"):
        model.sympy_to_casadi(sp.gamma(a), {a: ca.SX.sym("a")})
