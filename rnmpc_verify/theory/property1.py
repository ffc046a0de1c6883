"""Property 1, Eq. (7): the nominal map f is Lipschitz in the state, uniformly in the input.

Let f denote :func:`rnmpc_verify.model.nominal_map` (Eq. 5), A = df/dx its Jacobian, L_f
``lipschitz``, u_bar ``U_MAX``, Delta t ``DT``.

==========================  =========================================  ==========================
paper                        meaning                                    code
==========================  =========================================  ==========================
L_f = 1 + u_bar dt (7)       the paper's constant (proof: triangle       :func:`literal_lipschitz_expr`
                             inequality, ||dJ/dtheta|| <= u_bar)
sup ||A||_2                  the tight constant of the same map          :func:`tight_lipschitz_expr`
==========================  =========================================  ==========================

Literal reading: L_f = 1 + dt * sup_u ||dJ/dtheta||, exactly the paper's proof, derived from the
model (the position increment is the only state-dependent part, through theta).
Structural reading: the tight constant sup_{x,u} ||A(x,u)||_2, from the eigenvalues of A^T A.
Sampled reading: the same tight constant; the vehicle's step-i error splits as (flow - f)(x_i)
+ (f(x_i) - f(x_hat_i)), and the second part is this map's (:mod:`.lemma1`'s sampled radius).
Both are valid Lipschitz constants of f on R^3 (the Jacobian bound is global, so the mean value
theorem needs no convexity of X); the for-all claim itself goes through the certificate chain.
"""

from __future__ import annotations

from functools import cache

import sympy as sp

from .. import model
from ..design import Design
from ..lambdified import lambdify
from .common import DT, U_MAX, U_MIN, check_reading, exact_subs, pythagoras

__all__ = [
    "literal_lipschitz_expr",
    "tight_lipschitz_expr",
    "lipschitz",
    "lipschitz_exact",
    "lipschitz_objective",
]

_u = model.U_SYM[0]


@cache
def _dj_dtheta_norm() -> sp.Expr:
    """||dJ/dtheta|| = |u| (derived: the actuated part depends on the state only through theta)."""
    # elementwise (Matrix.diff would import sympy's array expressions: a fixed cost of a re-check)
    dj = model.actuated().applyfunc(lambda e: e.diff(model.X_SYM[2]))
    return sp.sqrt(pythagoras(sum(e**2 for e in dj)))


@cache
def literal_lipschitz_expr() -> sp.Expr:
    """L_f = 1 + dt * sup_{u in [u_under, u_bar]} ||dJ/dtheta||, Eq. (7)."""
    norm = _dj_dtheta_norm()
    # |u| on [u_under, u_bar] with u_under >= 0 is largest at u_bar.
    return 1 + DT * sp.Max(norm.subs(_u, U_MAX), norm.subs(_u, U_MIN))


@cache
def _jacobian_gram_eigs() -> tuple[sp.Expr, ...]:
    a = model.nominal_map().jacobian(sp.Matrix(model.X_SYM))
    gram = (a.T * a).applyfunc(pythagoras)
    # the roots of the characteristic polynomial, whose entries are reduced by the exact
    # sin^2 = 1 - cos^2 rewrite instead of simplify (why: the same eigenvalues, in the same
    # order, as gram.eigenvals(), in 1/30 of its time, a one-time cost of every fresh re-check)
    roots = sp.roots(gram.charpoly(sp.Dummy("lambda"), simplify=pythagoras))
    return tuple(roots if sum(roots.values()) == gram.rows else gram.eigenvals())


@cache
def tight_lipschitz_expr() -> sp.Expr:
    """sup ||A||_2 over |u| <= u_bar: sqrt of the largest eigenvalue of A^T A at u = u_bar.

    The eigenvalues depend on the state not at all and on u only through u^2, increasing in it
    (1 + a^2/2 + a sqrt(a^2 + 4)/2 with a = u dt), so the supremum sits at the largest |u|.
    """
    eigs = _jacobian_gram_eigs()
    if any(e.free_symbols & set(model.X_SYM) for e in eigs):
        raise RuntimeError("A^T A eigenvalues depend on the state; the sup needs a search")
    # The branches never cross for a = u dt >= 0 (1 + a^2/2 - a sqrt(a^2+4)/2 <= 1 <=
    # 1 + a^2/2 + a sqrt(a^2+4)/2), so the largest is the one largest at one sample point.
    top = max(eigs, key=lambda e: float(e.subs({_u: 1, DT: 1})))
    return sp.sqrt(top).subs(_u, U_MAX)


def lipschitz_exact(design: Design, reading: str) -> sp.Expr:
    """L_f for the design as an exact sympy number (dt, u_bar taken as exact decimals)."""
    check_reading(reading)
    expr = literal_lipschitz_expr() if reading == "literal" else tight_lipschitz_expr()
    env = {
        DT: sp.Rational(repr(design.mpc.dt)),
        U_MAX: sp.Rational(repr(design.limits.surge_max)),
        U_MIN: sp.Rational(repr(design.limits.surge_min)),
    }
    return sp.nsimplify(exact_subs(expr, env)) if reading == "literal" else exact_subs(expr, env)


@cache
def _lipschitz_fn(reading: str):  # noqa: ANN202 - a lambdified float function
    expr = literal_lipschitz_expr() if reading == "literal" else tight_lipschitz_expr()
    return lambdify((DT, U_MAX, U_MIN), expr, modules="math")


def lipschitz(design: Design, reading: str) -> float:
    """L_f of Eq. (7) (literal) or the tight Jacobian bound (structural), as a float."""
    check_reading(reading)
    return float(_lipschitz_fn(reading)(design.mpc.dt, design.limits.surge_max, design.limits.surge_min))


def lipschitz_objective(constant: sp.Expr) -> tuple[tuple[sp.Symbol, ...], sp.Expr]:
    """Variables (dx, dz, theta1, theta2, u) and ||f(x1,u) - f(x2,u)||^2 - L^2 ||x1 - x2||^2.

    x1 = (x + dx, z + dz, theta1), x2 = (x, z, theta2); x and z cancel (f is affine in them).
    """
    dx, dz, t1, t2 = sp.symbols("dx dz theta1 theta2", real=True)
    f = model.nominal_map()
    xs, zs, th = model.X_SYM
    f1 = f.subs({xs: xs + dx, zs: zs + dz, th: t1}, simultaneous=True)
    f2 = f.subs({th: t2})
    diff = sp.expand(f1 - f2)
    lhs = sum(e**2 for e in diff)
    rhs = constant**2 * (dx**2 + dz**2 + (t1 - t2) ** 2)
    return (dx, dz, t1, t2, _u), sp.expand(lhs - rhs)


def jacobian_objective(constant: sp.Expr) -> tuple[tuple[sp.Symbol, ...], sp.Expr, tuple[sp.Expr, sp.Expr]]:
    """Variables (theta, u, v1, v2, v3), ||A(theta,u) v||^2 - L^2 ||v||^2 and the constraints
    ||v||^2 = 1 (as two inequalities): the mean-value form of (7). The unit sphere, not the
    ball, keeps the homogeneous form away from its trivial zero at v = 0.

    sup ||A|| <= L on the box hull of X x U implies (7) on X (every segment between two states
    of X lies in the hull); a violation at a point implies violating pairs nearby (A is the
    derivative), so the two claims stand or fall together on the hull.
    """
    v = sp.Matrix(sp.symbols("v1 v2 v3", real=True))
    a = model.nominal_map().jacobian(sp.Matrix(model.X_SYM))
    av = a * v
    obj = sp.expand(sum(e**2 for e in av) - constant**2 * sum(e**2 for e in v))
    sq = sp.expand(sum(e**2 for e in v))
    return (model.X_SYM[2], _u, *v), obj, (sq - 1, 1 - sq)


def tight_is_sup_jacobian_norm(design: Design) -> dict[str, object]:
    """Closed-form evidence that the structural constant is sup ||A||_2 (the tight constant)."""
    eigs = _jacobian_gram_eigs()
    return {
        "kind": "closed_form",
        "argument": "eigenvalues of A^T A are exact (sympy), state-free, increasing in u^2; "
        "sup ||A||_2 is their largest root at u = u_bar",
        "eigenvalues_A^T_A": [sp.sstr(e) for e in eigs],
        # the same float as the structural L_f (an exact-decimal evaluation differed from
        # it by round-off, and the structural reading, which *is* this sup, read as failing)
        "value": lipschitz(design, "structural"),
    }


# --------------------------------------------------------------------------- the condition

from dataclasses import dataclass  # noqa: E402

from ..settings import FAILS, HOLDS, INCONCLUSIVE, READINGS  # noqa: E402
from .common import ReadingResult  # noqa: E402
from .condition import ForallCondition, ReadingContext, num, settled  # noqa: E402
from .monotone import Monotone, Rate  # noqa: E402
from .units import MarginUnit  # noqa: E402


def exact_env(design: Design) -> dict[sp.Symbol, sp.Expr]:
    """The file decimals (7)-(8) depend on, as the exact rationals they denote."""
    from .common import DT, U_MAX, U_MIN, W_MAX

    q = lambda v: sp.Rational(repr(float(v)))  # noqa: E731 - a file decimal, exactly
    return {
        DT: q(design.mpc.dt),
        W_MAX: q(design.limits.heave_max),
        U_MAX: q(design.limits.surge_max),
        U_MIN: q(design.limits.surge_min),
    }


def exact_lipschitz(design: Design, reading: str) -> sp.Expr:
    """L_f of (7) in ``reading`` at the design's exact values (structural: sup ||df/dx||)."""
    e = literal_lipschitz_expr() if reading == "literal" else tight_lipschitz_expr()
    return exact_subs(e, exact_env(design))


@dataclass(frozen=True)
class _Property1(ForallCondition):
    """(7) over X x X x U, in its mean-value form on the box hull of X x U; when the engines
    leave it open, the exact sup ||df/dx|| (:func:`tight_is_sup_jacobian_norm`) settles it."""

    def exact_margins(self, ctx: ReadingContext) -> list[sp.Expr]:
        """(7): L_f of the reading minus sup ||df/dx|| (the structural constant is that sup)."""
        return [exact_lipschitz(ctx.design, ctx.reading) - exact_lipschitz(ctx.design, "structural")]

    def problems(self, ctx: ReadingContext) -> list:
        from ..certify.problem import ForallProblem
        from .exact import exact_decimal, exact_deg

        raw = ctx.design.raw
        th_bar = exact_deg(raw["limits"]["pitch_max_deg"])
        lim = ctx.design.limits
        try:
            lf = lipschitz_exact(ctx.design, ctx.reading)
            vs, obj, unit = jacobian_objective(lf)
        except ValueError:  # sympy's radical evaluation failed (:func:`.common.exact_subs`)
            return []
        one = sp.Integer(1)
        return [
            ForallProblem(
                name=f"{self.id}[{ctx.reading}]",
                variables=vs,
                box=(
                    (-th_bar, th_bar),
                    (exact_decimal(lim.surge_min), exact_decimal(lim.surge_max)),
                    (-one, one),
                    (-one, one),
                    (-one, one),
                ),
                objective=obj.subs(model.DT_SYM, exact_decimal(ctx.design.mpc.dt)),
                constraints=unit,
                description=f"||A(theta,u) v||^2 <= L_f^2 ||v||^2 for ||v|| = 1 (df/dx = A), which "
                f"gives ||f(x1,u) - f(x2,u)|| <= L_f ||x1 - x2||, with L_f = {lf}",
            )
        ]

    def values(self, ctx: ReadingContext) -> dict:
        return {
            "L_f": ctx.lipschitz,
            "L_f_literal": lipschitz(ctx.design, "literal"),
            "L_f_tight": lipschitz(ctx.design, "structural"),
        }

    def conclude(
        self, ctx: ReadingContext, verdict: str, margin: float | None, evidence: dict, counts: dict
    ) -> ReadingResult:
        if verdict == INCONCLUSIVE:
            return self._closed(ctx, verdict, evidence, counts)
        return ReadingResult(verdict, {**self.values(ctx), **counts}, margin, evidence)

    def fails_on_refutation(self) -> bool:
        return True  # :meth:`conclude` keeps a refutation's verdict (it reads only open ones)

    def settles(self, ctx: ReadingContext) -> ReadingResult | None:
        """(7) proved from the exact sup ||df/dx|| alone: the engines can then only certify it
        too (a refutation is a point re-checked exactly), so the verdict is holds whatever
        they would return."""
        res = self._closed(ctx, INCONCLUSIVE, {"note": "not run: the closed form settles it"}, {})
        return res if res.verdict == HOLDS else None

    def _closed(self, ctx: ReadingContext, verdict: str, evidence: dict, counts: dict) -> ReadingResult:
        """The verdict of sup ||df/dx|| <= L_f from the exact constants (the engines' decision,
        open, kept under ``evidence["engines"]``)."""
        ev = tight_is_sup_jacobian_norm(ctx.design)
        # exact (why: both constants are the same sympy number in the structural reading,
        # and a float difference of two roundings of it can come out -1e-15: "fails")
        try:
            diff = lipschitz_exact(ctx.design, ctx.reading) - lipschitz_exact(ctx.design, "structural")
        except ValueError as exc:  # sympy's radical evaluation failed: nothing is claimed
            note = f"the exact L_f could not be built (sympy: {type(exc).__name__})"
            return ReadingResult(
                verdict, {**self.values(ctx), **counts, "exact_verdict": note}, None, evidence
            )
        margin = 0.0 if diff == 0 else float(sp.N(diff, 30))
        evidence = {
            **ev,
            "inequality": "sup ||df/dx|| <= L_f",
            "lhs": ev["value"],
            "rhs": ctx.lipschitz,
            "engines": evidence,
        }
        verdict = HOLDS if margin >= 0 else FAILS
        res = ReadingResult(verdict, {**self.values(ctx), **counts}, margin, evidence)
        return settled(self, ctx, res)  # a float of a 1e-400 difference is a signed 0

    def unit(self, ctx: ReadingContext, result: ReadingResult) -> MarginUnit | None:
        # the engines' room is on the squared form ||A v||^2 - L_f^2 of the problem, not on L_f
        if result.evidence.get("kind") == "closed_form":
            return self.margin_unit
        return MarginUnit("1", "-max over X x U and unit v of ||A(theta,u) v||^2 - L_f^2 (squared constants)")

    def summary(self, result: ReadingResult) -> str:
        v = result.values
        if result.evidence.get("kind") == "closed_form":
            rel = "covers" if result.verdict == HOLDS else "is below"
            return f"L_f = {num(v.get('L_f'))} {rel} the exact sup ||df/dx|| = {num(v.get('L_f_tight'))}"
        return super().summary(result)


def _w_rates(design: Design, w: sp.Symbol) -> tuple[Rate, ...]:
    """-L_f of each reading: (7) can only be lost as L_f falls (it is free of w_bar: dt, u_bar)."""
    return tuple(Rate(f"-L_f [{r}]", -lipschitz_exact(design, r)) for r in ("literal", "structural"))


#: over a box of w_bar (:mod:`.monotone`): (7) is a statement about the nominal map f(x, u)
MONOTONE = Monotone(
    "limits.heave_max",
    "(7) bounds the Lipschitz constant of the nominal map f(x, u) (Eq. 4 without w) over X x U by "
    "L_f: neither the map, X, U nor L_f (a function of dt and u_bar, its rates) reads w_bar, so the "
    "statement is the same at every value",
    _w_rates,
)

CONDITION = _Property1(
    "property1.lipschitz",
    "Lipschitz constant of the nominal map",
    "(7)",
    "||f(x1,u) - f(x2,u)|| <= L_f ||x1 - x2|| for all x1, x2 in X, u in U",
    engine_budget_s=0.1,
    readings=READINGS,
    monotone=(MONOTONE,),
    margin_unit=MarginUnit(
        "1",
        "L_f of the reading minus the exact sup ||df/dx|| (Lipschitz constants of the state map, "
        "state norm to state norm)",
        ("evidence.rhs", "evidence.lhs"),
    ),
)
__all__ += ["CONDITION", "jacobian_objective", "tight_is_sup_jacobian_norm"]
