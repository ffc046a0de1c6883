"""Lemma 1 (Eq. 8), the proof as executable obligations, and where the structure sharpens it.

Proof: e_{i+1} = f(x_i, u_i) - f(x_hat_i, u_i) + K(x_i, w_i) dt, so ||e_{i+1}|| <= L_f ||e_i|| +
gamma with ||K dt|| = |w| dt <= gamma; with e_0 = 0 the recursion sums to gamma (L_f^i - 1) /
(L_f - 1).
"""

from __future__ import annotations

import sympy as sp

from rnmpc_verify import model
from rnmpc_verify.theory.lemma1 import disturbance_structure, radius_expr

i, j = sp.symbols("i j", integer=True, nonnegative=True)
lf, gam = sp.symbols("L_f gamma", positive=True)


def test_disturbance_term_has_norm_w_dt() -> None:
    k = model.underactuated() * model.DT_SYM
    assert sp.simplify(sp.trigsimp(sum(e**2 for e in k)) - (model.W_SYM * model.DT_SYM) ** 2) == 0


def test_plant_is_nominal_plus_disturbance() -> None:
    diff = model.euler_step() - model.nominal_map() - model.underactuated() * model.DT_SYM
    assert sp.simplify(diff) == sp.zeros(3, 1)


def test_recursion_sums_to_the_printed_radius() -> None:
    """e_i = gamma sum_{j<i} L_f^j solves e_{i+1} = L_f e_i + gamma, e_0 = 0, and equals (8)."""
    expr = radius_expr()
    syms = {s.name: s for s in expr.free_symbols}
    printed = expr.subs({syms["Delta_t"]: 1, syms["w_bar"]: gam, syms["L_f"]: lf})
    e = [sp.Integer(0)]
    for n in range(6):
        e.append(lf * e[-1] + gam)
        assert sp.simplify(e[n] - printed.subs(syms["i"], n)) == 0


def test_pitch_error_never_moves_with_the_same_inputs() -> None:
    """The structural sharpening: theta's row of the plant does not contain w or x, z."""
    st = disturbance_structure()
    assert 2 in st.unreached
    row = model.euler_step()[2]
    assert model.W_SYM not in row.free_symbols
    assert not ({model.X_SYM[0], model.X_SYM[1]} & row.free_symbols)
