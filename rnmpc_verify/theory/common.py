"""Shared pieces of the theory modules: parameter symbols, design -> numbers, condition results.

Every theory module derives its constants from :mod:`rnmpc_verify.model` with the symbols below
and evaluates them for a design at the boundary (``sympy.lambdify`` once, cached).

=================  =====================================  ==========================
paper               meaning                                 code
=================  =====================================  ==========================
u_bar, u_under      surge bounds (14)                        ``U_MAX``, ``U_MIN``
q_bar               pitch-rate bound (14)                    ``Q_MAX``
theta_bar           pitch bound of X (13)                    ``TH_MAX``
w_bar               heave bound, Assumption 1                ``W_MAX``
Delta t             sample time                              ``model.DT_SYM``
gamma = w_bar dt    radius of W (4)                          :func:`gamma_expr`
=================  =====================================  ==========================
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from fractions import Fraction
from functools import cache
from typing import Any

import flint
import sympy as sp

from ..design import Design
from ..lambdified import lambdify
from ..settings import FAILS, HOLDS, INCONCLUSIVE, READINGS

__all__ = [
    "U_MAX",
    "U_MIN",
    "Q_MAX",
    "TH_MAX",
    "W_MAX",
    "DT",
    "gamma_expr",
    "check_reading",
    "numbers",
    "Reading",
    "ReadingResult",
    "mu_workspace",
    "verdict_of",
    "as_rational",
    "pythagoras",
    "is_zero",
    "exact_q",
    "to_float",
    "sqrt_float",
    "sign_q",
    "exact_subs",
]

U_MAX = sp.Symbol("u_bar", positive=True)
U_MIN = sp.Symbol("u_under", nonnegative=True)
Q_MAX = sp.Symbol("q_bar", positive=True)
TH_MAX = sp.Symbol("theta_bar", positive=True)
W_MAX = sp.Symbol("w_bar", positive=True)
from ..model import DT_SYM as DT  # noqa: E402  (one dt symbol for model and theory)

Reading = str


def pythagoras(expr: sp.Expr) -> sp.Expr:
    """Expand and replace sin(theta)^2 by 1 - cos(theta)^2 (cheaper than trigsimp, and enough
    for the norms of the model's columns, which are quadratic in sin and cos of the pitch)."""
    from .. import model

    th = model.X_SYM[2]
    return sp.expand(sp.expand(expr).subs(sp.sin(th) ** 2, 1 - sp.cos(th) ** 2))


def exact_subs(expr: sp.Expr, env: Any) -> sp.Expr:
    """``expr.subs(env)`` for exact values; where sympy's evaluation of a radical fails (1.14's
    factor cache raises ValueError on the 2000-bit radicand of sqrt(u^2 + 4) at u = 1e-300),
    the same substitution unevaluated: an equal number, which the kernel encloses alike."""
    try:
        return expr.subs(env)
    except ValueError:
        with sp.evaluate(False):
            return expr.subs(env)


def is_zero(expr: sp.Expr) -> bool:
    """expr == 0 identically. Exact and complete, without sp.simplify, for a polynomial with
    rational coefficients in the symbols and sin, cos of the pitch: after :func:`pythagoras`
    it reads p0(c) + s p1(c), zero for every pitch only when p0 = p1 = 0 (s = +-sqrt(1 - c^2)).
    Anything else is left to sp.simplify (why: its first call imports sympy.physics.units, a
    fixed cost of every fresh re-check)."""
    from .. import model

    th = model.X_SYM[2]
    r = pythagoras(expr)
    gens = (sp.sin(th), sp.cos(th), *sorted(r.free_symbols, key=str))
    try:
        p = sp.Poly(r, *gens)
    except sp.PolynomialError:
        p = None
    if p is not None and p.domain in (sp.ZZ, sp.QQ) and p.degree(gens[0]) <= 1:
        return p.is_zero
    return sp.simplify(expr) == 0


@cache
def gamma_expr() -> sp.Expr:
    """gamma = w_bar * dt: sup ||K(x, w) dt|| over |w| <= w_bar, derived from the model (Eq. 4)."""
    from .. import model

    k = model.underactuated() * DT
    norm = sp.sqrt(pythagoras(sum(e**2 for e in k)))
    # ||K dt|| = |w| dt; its sup over |w| <= w_bar is w_bar dt.
    return norm.subs(model.W_SYM, W_MAX)


def check_reading(reading: str) -> str:
    if reading not in READINGS:
        raise ValueError(f"unknown reading {reading!r}; readings are {', '.join(READINGS)}")
    return reading


def numbers(design: Design) -> dict[sp.Symbol, float]:
    """The design's values for the shared parameter symbols."""
    lim = design.limits
    return {
        U_MAX: lim.surge_max,
        U_MIN: lim.surge_min,
        Q_MAX: lim.pitch_rate_max,
        TH_MAX: lim.pitch_max,
        W_MAX: lim.heave_max,
        DT: design.mpc.dt,
    }


def mu_workspace(design: Design) -> float:
    """mu of Lemma 2: sup ||x - x_l|| over the workspace box x [-theta_bar, theta_bar], all targets.

    The paper leaves mu unknown ("finite ocean"); the design's workspace makes it finite.
    """
    (x0, x1), (z0, z1) = design.mission.workspace
    th = design.limits.pitch_max
    best = 0.0
    for (xl, zl), thl in zip(design.mission.waypoints, design.mission.reference_pitches(), strict=False):
        dx = max(abs(xl - x0), abs(x1 - xl))
        dz = max(abs(zl - z0), abs(z1 - zl))
        best = max(best, math.sqrt(dx * dx + dz * dz + (th + abs(thl)) ** 2))
    return best


def as_rational(v: float) -> sp.Rational:
    """The exact binary value of a float (a box bound that re-checks exactly)."""
    return sp.Rational(v)


def exact_q(v: Any) -> flint.fmpq:
    """The exact value of a float (its binary value), int, Fraction or sympy Rational as an fmpq:
    exact arithmetic with unbounded exponents for the powers L_f^i and the radii of (8)."""
    if isinstance(v, flint.fmpq):
        return v
    if isinstance(v, sp.Rational):
        return flint.fmpq(int(v.p), int(v.q))
    f = Fraction(v)
    return flint.fmpq(f.numerator, f.denominator)


def sign_q(q: flint.fmpq) -> int:
    return (q > 0) - (q < 0)


def to_float(q: flint.fmpq) -> float:
    """The float nearest to ``q`` with its sign kept: beyond the float range -> +-inf, a non-zero
    value below the smallest subnormal -> +-5e-324 (so a verdict read from the float's sign is
    the exact one)."""
    v = float(flint.arb(q).mid())  # +-inf beyond the range; arb has unbounded exponents
    if v == 0.0 and q != 0:
        return 5e-324 if q > 0 else -5e-324
    return v


def sqrt_float(q: flint.fmpq) -> float:
    """sqrt(q) for q >= 0 as a float (log domain where q itself is beyond the float range)."""
    v = to_float(q)
    if math.isfinite(v) and v > 1e-300:
        return math.sqrt(v)
    p, d = int(q.p), int(q.q)
    if p == 0:
        return 0.0
    try:
        return math.exp(0.5 * (math.log(p) - math.log(d)))
    except OverflowError:
        return math.inf


def verdict_of(margin: float | None) -> str:
    """holds when margin >= 0, fails when < 0, inconclusive when unknown or NaN."""
    if margin is None or math.isnan(margin):
        return INCONCLUSIVE
    return HOLDS if margin >= 0 else FAILS


@dataclass(frozen=True)
class ReadingResult:
    """One condition in one reading: verdict, the numbers compared, margin, evidence, derivation.

    ``margin`` is positive when the condition holds with room, in ``margin_unit`` measured on
    ``margin_quantity`` (the condition's :class:`.units.MarginUnit`, stamped by
    :meth:`.condition.Condition.with_unit`; ``margin_relative_to`` the path of the bound, in the
    same unit, a relative figure divides by): the certified lower bound on the room. Beside it
    ``margin_found`` is the best room found (the sampled or optimised extreme: an upper bound
    on the true room; equal to ``margin`` for an exact closed form; None where nothing was
    searched). ``derivation`` holds sympy expressions by name for the report's LaTeX; ``fix``
    the "what would make it hold" answers (filled by the checklist).

    Once the checklist has applied the dependency rule (:func:`.dependencies.settle`),
    ``verdict`` is the condition's verdict, ``claim`` its own claim's verdict and ``rests_on``
    the conditions of ``depends_on`` that do not hold in this reading (condition, verdict);
    before, ``claim`` is None and ``verdict`` is the own claim's.
    """

    verdict: str
    values: dict[str, Any]
    margin: float | None
    evidence: dict[str, Any]
    derivation: dict[str, Any] = field(default_factory=dict)
    fix: tuple[dict[str, Any], ...] = ()
    margin_found: float | None = None
    claim: str | None = None
    rests_on: tuple[dict[str, str], ...] = ()
    margin_unit: str | None = None
    margin_quantity: str | None = None
    margin_relative_to: str | None = None

    @property
    def claim_verdict(self) -> str:
        """The verdict of the condition's own claim (dependencies aside)."""
        return self.verdict if self.claim is None else self.claim

    def own(self) -> ReadingResult:
        """This result as its own claim alone (what its conclusion and summary were made from)."""
        from dataclasses import replace

        return replace(self, verdict=self.claim_verdict, claim=None, rests_on=())

    def latex(self) -> dict[str, str]:
        """Each derived expression as LaTeX (for the report renderer)."""
        return {k: sp.latex(v) if isinstance(v, sp.Basic) else str(v) for k, v in self.derivation.items()}


def lambdified(args: tuple[sp.Symbol, ...], expr: sp.Expr) -> Callable[..., float]:
    fn = lambdify(args, expr, modules="math")
    return lambda *a: float(fn(*a))
