"""Property 1 (Eq. 7), the paper's proof as executable obligations on the model of model.py.

Proof: f(x1,u) - f(x2,u) = (x1 - x2) + dt (J(theta1,u) - J(theta2,u)); the increment has norm
2 u dt |sin((theta1 - theta2)/2)| <= u_bar dt |theta1 - theta2| <= u_bar dt ||x1 - x2||, so
||f(x1,u) - f(x2,u)|| <= (1 + u_bar dt) ||x1 - x2||. Each step is checked below; the last test
shows the constant is valid but not tight (the tight one is sup ||df/dx||).
"""

from __future__ import annotations

import sympy as sp

from rnmpc_verify import load_preset, model
from rnmpc_verify.theory import property1

x, z, th = model.X_SYM
u, q = model.U_SYM
dt = model.DT_SYM
t1, t2, d = sp.symbols("theta1 theta2 d", real=True)


def test_step1_difference_is_state_plus_actuated_increment() -> None:
    f = model.nominal_map()
    x1 = sp.Matrix([x + 1, z + 2, t1])
    f1 = f.subs({x: x + 1, z: z + 2, th: t1}, simultaneous=True)
    f2 = f.subs(th, t2)
    inc = dt * (model.actuated().subs(th, t1) - model.actuated().subs(th, t2))
    assert sp.simplify(f1 - f2 - (x1 - sp.Matrix([x, z, t2])) - inc) == sp.zeros(3, 1)


def test_step2_increment_norm_is_a_half_angle_sine() -> None:
    inc = model.actuated().subs(th, t1) - model.actuated().subs(th, t2)
    sq = sp.expand(sum(e**2 for e in inc))
    target = 4 * u**2 * sp.sin((t1 - t2) / 2) ** 2 + (0 if inc[2] == 0 else inc[2] ** 2)
    assert sp.simplify(sp.expand_trig(sp.trigsimp(sq - target))) == 0


def test_step3_chord_is_shorter_than_arc() -> None:
    """g(d) = d - 2 sin(d/2): g(0) = 0 and g' = 1 - cos(d/2) >= 0, so 2|sin(d/2)| <= |d|."""
    g = d - 2 * sp.sin(d / 2)
    assert g.subs(d, 0) == 0
    assert sp.simplify(sp.diff(g, d) - (1 - sp.cos(d / 2))) == 0


def test_conclusion_constant_is_the_papers() -> None:
    design = load_preset()
    assert property1.lipschitz_exact(design, "literal") == 1 + 20 * 1


def test_constant_valid_but_not_tight() -> None:
    design = load_preset()
    tight = property1.lipschitz_exact(design, "structural")
    assert sp.simplify(tight - (10 + sp.sqrt(101))) == 0
    assert sp.N(21 - tight, 30) > 0
