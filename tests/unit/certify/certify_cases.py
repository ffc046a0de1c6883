"""Known-answer catalogue for the certificate engines (after cvxpy's solver_test_helpers).

Each case is a ForallProblem with its true answer and where the answer comes from, so every
engine is tested against the same statements.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from rnmpc_verify.certify.problem import ForallProblem
from rnmpc_verify.model import DT_SYM, U_SYM, X_SYM, nominal_map

x, y, th = sp.symbols("x y theta", real=True)
ex, ez, eth = sp.symbols("e_x e_z e_theta", real=True)


@dataclass(frozen=True)
class KnownAnswer:
    problem: ForallProblem
    holds: bool
    source: str


def terminal_decrease(k1: float = -1.0, k2: float = -1.0, dt: float = 1.0, q=(0.06, 0.06, 0.06),
                      r=(1e-4, 1e-4), p=(0.5, 0.5, 0.5), eps: sp.Expr = sp.Rational(1, 2),
                      theta_max: sp.Expr = sp.pi / 4, cone: bool = True) -> ForallProblem:
    """V(f(x, kappa(x))) - V(x) + L(x, kappa(x)) <= 0 (Eq. 17 with kappa of Eq. 19), built from the model.

    Variables e = x - x_l and the absolute pitch theta; set: |e_i| <= eps, |theta| <= theta_max and
    the terminal-region inequalities (22).
    """
    xs, zs, ths = X_SYM
    us, qs = U_SYM
    e = sp.Matrix([ex, ez, eth])
    K = sp.Matrix([[k1, 0, 0], [0, 0, k2]])
    u = K * e
    # the reference is at the origin of the error coordinates; theta enters f through cos/sin only
    fx = nominal_map().subs({xs: ex, zs: ez, ths: th, us: u[0], qs: u[1], DT_SYM: dt})
    fx = sp.Matrix([fx[0], fx[1], eth + u[1] * dt])
    Q, R, P = sp.diag(*q), sp.diag(*r), sp.diag(*p)
    V = lambda v: (v.T * P * v)[0]  # noqa: E731
    L = (e.T * Q * e)[0] + (u.T * R * u)[0]
    obj = sp.expand(V(fx) - V(e) + L)
    cons = [2 * sp.Abs(ez) - sp.Abs(ex), -th * ez, ex] if cone else []
    return ForallProblem(
        name="terminal_decrease", variables=(ex, ez, eth, th),
        box=((-eps, eps), (-eps, eps), (-eps, eps), (-theta_max, theta_max)),
        objective=obj, constraints=tuple(cons),
        description="Assumption 3 / Eq. (20) on the terminal region (22)")


CASES = {
    # x^2 + y^2 - 2 <= 0 on [-1, 1]^2: max is 0 at the corners (exact, tight)
    "disc_tight": KnownAnswer(ForallProblem("disc_tight", (x, y), ((-1, 1), (-1, 1)), x**2 + y**2 - 2),
                              True, "max of x^2 + y^2 on the square is 2 (corners)"),
    "disc_false": KnownAnswer(ForallProblem("disc_false", (x, y), ((-1, 1), (-1, 1)),
                                            x**2 + y**2 - sp.Rational(19, 10)), False,
                              "at (1, 1) the value is 1/10 > 0"),
    # sin(theta) - theta <= 0 on [0, 2] (sin t <= t for t >= 0)
    "sin_below_identity": KnownAnswer(ForallProblem("sin_le_id", (th,), ((0, 2),), sp.sin(th) - th),
                                      True, "sin t <= t for t >= 0, equality only at 0"),
    # -(x - exp(y))^2 <= 0: true, zero on a whole curve; expanded, no enclosure of a cell on the
    # curve is <= 0, f is not monotone there and it is not polynomial (no SOS): inconclusive
    "curve_zero": KnownAnswer(ForallProblem("curve_zero", (x, y), ((1, 2), (0, sp.Rational(1, 2))),
                                            2 * x * sp.exp(y) - x**2 - sp.exp(2 * y)), True,
                              "-(x - e^y)^2 <= 0, equality on x = e^y"),
    "cos_bound": KnownAnswer(ForallProblem("cos_bound", (th,), ((-sp.pi / 4, sp.pi / 4),),
                                           sp.sqrt(2) / 2 - sp.cos(th) - sp.Rational(1, 100)), True,
                             "cos t >= sqrt(2)/2 on |t| <= pi/4"),
    "cos_bound_false": KnownAnswer(ForallProblem("cos_bound_false", (th,), ((-sp.pi / 3, sp.pi / 3),),
                                                 sp.sqrt(2) / 2 - sp.cos(th)), False,
                                   "cos(pi/3) = 1/2 < sqrt(2)/2"),
    # constrained: x + y <= 1 on the unit disc intersected with the square is false (x=y=0.7)
    "disc_constraint_false": KnownAnswer(ForallProblem("disc_lin_false", (x, y), ((-1, 1), (-1, 1)), x + y - 1,
                                                       (x**2 + y**2 - 1,)), False,
                                         "x = y = 1/sqrt(2) gives sqrt(2) > 1"),
    "disc_constraint_true": KnownAnswer(ForallProblem("disc_lin_true", (x, y), ((-1, 1), (-1, 1)),
                                                      x + y - sp.Rational(3, 2), (x**2 + y**2 - 1,)), True,
                                        "max of x + y on the unit disc is sqrt(2) < 3/2"),
    "terminal_decrease_preset": KnownAnswer(terminal_decrease(), True,
                                            "Eq. (20)-(22) with the preset gains: coefficients < 0 at |theta| = pi/4"),
    "terminal_decrease_no_cone": KnownAnswer(terminal_decrease(cone=False), False,
                                             "without (22) the q2 e_z^2 term is positive at e_x = 0"),
}
