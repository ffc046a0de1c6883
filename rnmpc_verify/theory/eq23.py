"""Eq. (23): the terminal level eps_f, (lambda_P - c) eps^2 <= eps_f <= lambda_P eps^2, and the
choice of eps, eps_f that (23), (34) and Assumption 2 leave.

Let eps denote the radius of Phi = {||x - x_l|| <= eps} (Assumption 2), eps_f the level of
X_subterminal = {V <= eps_f} (23), beta = lambda_max(P) - c the proof's bound V(x_{k+1}) <=
beta eps^2 (Theorem 1), alpha the level of Phi in (34) (:mod:`.theorem2`).

=====================================  ===============================  ==========================
paper                                   meaning                          code
=====================================  ===============================  ==========================
(lambda_P - c) eps^2 <= eps_f           lower end of (23)                ``beta_coef * eps**2``
eps_f <= lambda_P eps^2                 upper end of (23)                ``upper_coef * eps**2``
gamma <= (lambda_P eps^2 - eps_f)/...   (34), gives eps >= ...           ``theorem2``
Phi in X, kappa(Phi) in U (Assn. 2)     give eps <= ...                  :func:`epsilon_bounds`
=====================================  ===============================  ==========================

Literal reading: lambda_P = lambda_max(P) at both ends, as printed.
Structural reading: the upper end is lambda_min(P) eps^2, the largest level with {V <= eps_f}
inside the ball Phi (Assumption 2 asks X_terminal in Phi); the (34) terms as in :mod:`.theorem2`.

The upper bounds on eps come from the hypotheses on Phi that the proofs use: the pitch of every
state of Phi within theta_bar (Phi in X; every leg's theta_l), and the local law kappa of (19)
within the magnitude bounds of U (|u| <= u_bar, |q| <= q_bar). The sign bound u >= u_under is not
used to choose eps (no ball around x_l satisfies it when k1 != 0 and u_under >= 0; the paper's
x - x_l <= 0 of (22) is meant to handle it): :mod:`..certify.checklist` reports it under
``terminal.input_admissible``. The obstacle part of Phi in X depends on obstacles the design does
not know beforehand and is not used.
"""

from __future__ import annotations

import contextlib
import math
from dataclasses import dataclass
from functools import cache, lru_cache
from typing import Any

import sympy as sp

from ..design import Design
from ..settings import FAILS, HOLDS
from .common import ReadingResult, check_reading
from .condition import per_context
from .exact import radicand_too_large
from .lemma2 import cost_constants
from .theorem2 import feasibility_terms

__all__ = [
    "EpsilonBound",
    "TerminalParameters",
    "epsilon_bounds",
    "terminal_parameters",
    "level_coefficients",
    "evaluate",
    "symbolic",
]


FALLBACK_SHRINK = 0.999


@dataclass(frozen=True)
class EpsilonBound:
    """eps >= value (side 'lower') or eps <= value (side 'upper'), from ``source``."""

    side: str
    value: float
    source: str

    def ok(self, eps: float) -> bool:
        return eps >= self.value if self.side == "lower" else eps <= self.value

    def to_json(self) -> dict[str, object]:
        return {"side": self.side, "value": self.value, "source": self.source}


@dataclass(frozen=True)
class TerminalParameters:
    """eps, eps_f of (22)-(23) for a design and reading.

    Choice rule when the design leaves them unset: eps = midpoint of the admissible interval
    [lower, upper] of :func:`epsilon_bounds` (an eps set by the design is kept); eps_f = its
    lowest admissible value beta eps^2 = (lambda_max(P) - c) eps^2, which maximises the margin
    of (34). When only eps_f is set, eps is the midpoint of the interval (23) and (34) allow for
    that eps_f. When no admissible choice exists, ``admissible`` is False, ``reason`` names the
    two bounds that collide, and eps, eps_f hold a fallback (``FALLBACK_SHRINK`` = 0.999 of the
    largest eps the upper bounds allow, strictly inside so that the set statements built on it
    are not knife-edge; eps_f = beta eps^2) so that a controller can still be built; the theorems
    do not cover it. None only when even the upper bounds leave no eps > 0.
    """

    epsilon: float | None
    epsilon_f: float | None
    admissible: bool
    reason: str
    bounds: tuple[EpsilonBound, ...] = ()
    interval: tuple[float, float] | None = None


def level_coefficients(design: Design, reading: str) -> tuple[float, float]:
    """(beta, upper): (23) reads beta eps^2 <= eps_f <= upper eps^2."""
    cc = cost_constants(design, reading)
    upper = cc.lam_p_max if reading == "literal" else cc.lam_p_min
    return max(cc.lam_p_max - cc.c, 0.0), upper


@cache
def symbolic() -> tuple[sp.Expr, sp.Expr]:
    eps, eps_f, lam, c = sp.symbols("epsilon epsilon_f lambda_P c", positive=True)
    return ((lam - c) * eps**2 - eps_f, eps_f - lam * eps**2)


def epsilon_bounds(design: Design, reading: str) -> tuple[EpsilonBound, ...]:
    """Every bound on eps alone (with eps_f at its best value) that the theorems impose."""
    check_reading(reading)
    t = design.terminal
    lim = design.limits
    ft = feasibility_terms(design, reading)
    beta, upper = level_coefficients(design, reading)
    out = [
        EpsilonBound(
            "lower",
            ft.epsilon_lower_bound(),
            "(34) with eps_f = (lambda_P - c) eps^2, the lowest value (23) allows",
        )
    ]
    if beta > upper:
        out.append(
            EpsilonBound(
                "upper", 0.0, f"(23) empty: lower coefficient {beta:.6g} > upper coefficient {upper:.6g}"
            )
        )
    # kappa of (19): u = k1 e_x, q = k2 e_theta; sup over ||e|| <= eps is |k| eps.
    if t.k2 != 0:
        out.append(
            EpsilonBound(
                "upper", lim.pitch_rate_max / abs(t.k2), "kappa(Phi) in U: |q| = |k2 e_theta| <= q_bar"
            )
        )
    if t.k1 != 0:
        out.append(
            EpsilonBound("upper", lim.surge_max / abs(t.k1), "kappa(Phi) in U: |u| = |k1 e_x| <= u_bar")
        )
    worst_leg = max(abs(v) for v in design.mission.reference_pitches())
    out.append(
        EpsilonBound(
            "upper", lim.pitch_max - worst_leg, "Phi in X: |theta_l + e_theta| <= theta_bar on every leg"
        )
    )
    return tuple(out)


def _interval(bounds: tuple[EpsilonBound, ...]) -> tuple[float, float, EpsilonBound, EpsilonBound]:
    lo = max((b for b in bounds if b.side == "lower"), key=lambda b: b.value)
    hi = min((b for b in bounds if b.side == "upper"), key=lambda b: b.value)
    return lo.value, hi.value, lo, hi


def _collision(lo: EpsilonBound, hi: EpsilonBound) -> str:
    return f"no eps: {lo.source} needs eps >= {lo.value:.6g}, but {hi.source} needs eps <= {hi.value:.6g}"


@lru_cache(maxsize=256)
def _beta_balls(
    qf: tuple[tuple[float, ...], ...], pf: tuple[tuple[float, ...], ...], prec: int
) -> tuple[Any, Any] | None:
    """Two arb balls at ``prec`` bits, every value of the first at or below and every value of the
    second at or above (23)'s exact lower coefficient max(lambda_max(P) - c, 0), c = lambda_min(Q)
    (:class:`.exact_terms.ExactCost`): max(v, 0) = (|v| + v) / 2 at the lower and the upper end v
    of lambda_max(P) - lambda_min(Q), from the exact weights' eigenvalue balls (isolated once per
    weights); None where those are not certified."""
    from flint import ctx

    from ..kernel.margins import symmetric_eigen_balls
    from .exact import matrix_exact

    def rows(m: tuple[tuple[float, ...], ...]) -> tuple[tuple[Any, ...], ...]:
        return tuple(tuple(row) for row in matrix_exact(m).tolist())

    bq, bp = symmetric_eigen_balls(rows(qf), prec), symmetric_eigen_balls(rows(pf), prec)
    if bq is None or bp is None:
        return None
    old = ctx.prec
    try:
        ctx.prec = prec
        d = bp[-1] - bq[0]
        lo, hi = d.lower(), d.upper()
        return (abs(lo) + lo) / 2, (abs(hi) + hi) / 2
    finally:
        ctx.prec = old


def _level_sign(design: Design, f: float, eps: float) -> int | None:
    """The sign of f - beta eps^2 (beta the exact lower coefficient of (23)) where the weights'
    eigenvalue balls prove it: +1 above, -1 below; None for a tie or a near one."""
    from flint import arb, ctx, fmpq

    for prec in (64, 256):
        balls = _beta_balls(design.mpc.Q, design.mpc.P, prec)
        if balls is None:
            return None
        old = ctx.prec
        try:
            ctx.prec = prec
            x, e2 = arb(fmpq(*f.as_integer_ratio())), arb(fmpq(*eps.as_integer_ratio())) ** 2
            if x - balls[1] * e2 > 0:
                return 1
            if x - balls[0] * e2 < 0:
                return -1
        finally:
            ctx.prec = old
    return None


def _lowest_level(design: Design, reading: str, eps: float, beta: float) -> float:
    """eps_f = (lambda_max(P) - c) eps^2 of (23), as the float at or above the exact value.

    The float product beta * eps * eps can round below the exact beta eps^2 (eps = 1/64 - 1 ulp),
    and (23)'s lower end then fails exactly although the floats say it holds: the float is
    raised ulp by ulp until the kernel proves eps_f - beta eps^2 >= 0 (a few steps at most). Each
    step's sign comes from the weights' eigenvalue balls where they prove it (:func:`_level_sign`),
    else from the kernel on the exact terms.
    """
    from ..kernel.margins import Term, term_sign
    from .exact_terms import cost

    f = beta * eps * eps
    if not (math.isfinite(f) and f > 0):
        return f
    exact = None
    for _ in range(8):
        s = _level_sign(design, f, eps)
        if s is None:
            if exact is None:
                exact = cost(design, reading).beta * sp.Rational(eps) ** 2
            s = term_sign(Term(sp.Rational(f) - exact))
        if s is not None and s >= 0:
            return f
        f = math.nextafter(f, math.inf)
    return f


@per_context
def terminal_parameters(design: Design, reading: str) -> TerminalParameters:
    """The design's eps / eps_f if set, else a choice from the admissible range (see the class)."""
    check_reading(reading)
    t = design.terminal
    bounds = epsilon_bounds(design, reading)
    beta, upper = level_coefficients(design, reading)
    ft = feasibility_terms(design, reading)
    lo, hi, blo, bhi = _interval(bounds)

    if t.epsilon is not None:
        eps = t.epsilon
        eps_f = t.epsilon_f if t.epsilon_f is not None else _lowest_level(design, reading, eps, beta)
        bad = [b.source for b in bounds[1:] if not b.ok(eps)]
        if not (beta * eps * eps <= eps_f <= upper * eps * eps):
            bad.append(f"(23): eps_f = {eps_f:.6g} outside [{beta * eps * eps:.6g}, {upper * eps * eps:.6g}]")
        if ft.margin(eps, eps_f) < 0:
            bad.append(f"(34): margin {ft.margin(eps, eps_f):.6g} < 0")
        return TerminalParameters(
            eps,
            eps_f,
            not bad,
            "design values" + ("; violates " + "; ".join(bad) if bad else ""),
            bounds,
            (lo, hi),
        )

    if t.epsilon_f is not None:
        ef = t.epsilon_f
        k = ft.lower_root_coefficient()  # gamma L_v/eps g, exact product (0 when gamma = 0)
        # (34): alpha eps^2 - k eps - eps_f >= 0;  (23): eps in [sqrt(ef/upper), sqrt(ef/beta)]
        # hypot: k^2 alone may overflow where the root does not
        r34 = (k + math.hypot(k, 2 * math.sqrt(ft.alpha_coef * ef))) / (2 * ft.alpha_coef)
        lows = [
            EpsilonBound("lower", r34, "(34) with the design's eps_f"),
            EpsilonBound("lower", math.sqrt(ef / upper), "(23): eps_f <= lambda_P eps^2"),
        ]
        highs = [b for b in bounds if b.side == "upper"]
        if beta > 0:
            highs.append(EpsilonBound("upper", math.sqrt(ef / beta), "(23): (lambda_P - c) eps^2 <= eps_f"))
        allb = tuple(lows + highs)
        lo, hi, blo, bhi = _interval(allb)
        if lo <= hi and hi > 0:
            return TerminalParameters(
                0.5 * (lo + hi),
                ef,
                True,
                "eps chosen: midpoint of the admissible interval for the design's eps_f",
                allb,
                (lo, hi),
            )
        return TerminalParameters(
            FALLBACK_SHRINK * hi if hi > 0 else None, ef, False, _collision(blo, bhi), allb, (lo, hi)
        )

    if lo <= hi and hi > 0 and math.isfinite(lo):
        eps = 0.5 * (max(lo, 0.0) + hi)
        return TerminalParameters(
            eps,
            _lowest_level(design, reading, eps, beta),
            True,
            "chosen: eps = midpoint of the admissible interval, eps_f = (lambda_max(P) - c) eps^2",
            bounds,
            (lo, hi),
        )
    fallback = FALLBACK_SHRINK * hi if hi > 0 and math.isfinite(hi) else None
    return TerminalParameters(
        fallback,
        _lowest_level(design, reading, fallback, beta) if fallback is not None else None,
        False,
        _collision(blo, bhi),
        bounds,
        (lo, hi),
    )


def evaluate(design: Design, reading: str) -> ReadingResult:
    """eq23.terminal_level: the eps / eps_f interval of (23) is non-empty and compatible with (34)
    and Assumption 2 (margin: upper - lower end of the admissible eps interval, or the worst
    violated bound's gap for a design that sets eps)."""
    tp = terminal_parameters(design, reading)
    beta, upper = level_coefficients(design, reading)
    lo, hi = tp.interval if tp.interval else (float("nan"), float("nan"))
    if design.terminal.epsilon is not None:
        eps = design.terminal.epsilon
        # terminal_parameters sets eps_f whenever the design sets eps (to beta eps^2 if unset)
        eps_f = tp.epsilon_f if tp.epsilon_f is not None else beta * eps * eps
        gaps = [(eps - b.value) if b.side == "lower" else (b.value - eps) for b in tp.bounds]
        gaps += [eps_f - beta * eps * eps, upper * eps * eps - eps_f]
        margin = min(gaps)
    else:
        margin = hi - lo
    values = {
        "epsilon": tp.epsilon,
        "epsilon_f": tp.epsilon_f,
        "interval": [lo, hi],
        "lower_coef": beta,
        "upper_coef": upper,
        "bounds": [b.to_json() for b in tp.bounds],
        "reason": tp.reason,
    }
    verdict = HOLDS if tp.admissible and margin >= 0 else FAILS
    return ReadingResult(
        verdict,
        values,
        margin,
        {"kind": "closed_form", "argument": tp.reason},
        {"(23) lower": symbolic()[0], "(23) upper": symbolic()[1]},
    )


# --------------------------------------------------------------------------- the condition

from .condition import Condition, ReadingContext, num  # noqa: E402
from .units import MarginUnit  # noqa: E402


def _interval_terms(out: list[Any], highs: list[Any], lows: list[Any]) -> list[Any]:
    """``out`` and a non-empty eps interval: every upper bound > 0 and >= every lower bound."""
    from .exact_terms import Margin

    out += [Margin(h, strict=True, label="upper bound > 0") for h in highs]
    return out + [Margin(h - lo, label="upper bound >= lower bound") for h in highs for lo in lows]


def _eps_f_terms(out: list[Any], highs: list[Any], k: Any, alpha: Any, roots: list[Any]) -> list[Any]:
    """The interval terms of a design's eps_f: (34)'s lower bounds on eps with the design's eps_f,
    and the upper bounds with sqrt(eps_f / beta). Under ``sp.evaluate(False)`` (the caller's, for a
    radicand past the bound) the roots stay unformed: no product factors them."""
    lows = [(k + sp.sqrt(roots[0])) / (2 * alpha), sp.sqrt(roots[1])]
    return _interval_terms(out, highs + [sp.sqrt(r) for r in roots[2:]], lows)


@dataclass(frozen=True)
class _Eq23(Condition):
    def evaluate(self, ctx: ReadingContext) -> ReadingResult:
        return evaluate(ctx.design, ctx.reading)

    def exact_margins(self, ctx: ReadingContext) -> list[Any]:
        """The verdict's inequalities, exactly: every bound on eps and (23), (34) at a design's
        eps; else a non-empty eps interval (every upper bound >= every lower bound, and > 0)."""
        from .exact_terms import Margin, chosen, epsilon_bounds, feasibility

        d, r = ctx.design, ctx.reading
        ft = feasibility(d, r)
        lows, highs, out = epsilon_bounds(d, r)
        room = Margin(ft.alpha - ft.beta, strict=True, label="(34) bounds eps: alpha > beta")
        if d.terminal.epsilon is not None:
            eps, eps_f = chosen(ctx) or (sp.Rational(d.terminal.epsilon), sp.Integer(0))
            out += [room, *(Margin(h - eps, label="eps <= upper bound") for h in highs)]
            out += [Margin(eps - lo, label="eps >= (34) bound") for lo in lows] if ft.alpha != ft.beta else []
            out += [
                Margin(eps_f - ft.beta * eps**2, label="(23) lower"),
                Margin(ft.alpha * eps**2 - eps_f, label="(23) upper"),
                *ft.margins(eps, eps_f),
            ]
            return out
        if d.terminal.epsilon_f is not None:
            ef = sp.Rational(d.terminal.epsilon_f)
            k = ft.gamma * ft.lv_coef * ft.g
            roots = [k**2 + 4 * ft.alpha * ef, ef / ft.alpha] + ([ef / ft.beta] if ft.beta != 0 else [])
            # past the bound: the same numbers, no root formed (see radicand_too_large)
            unformed = any(radicand_too_large(r) for r in roots)
            with sp.evaluate(False) if unformed else contextlib.nullcontext():
                return _eps_f_terms(out, highs, k, ft.alpha, roots)
        out.append(room)
        if ft.alpha == ft.beta:
            return out
        return _interval_terms(out, highs, lows)

    def unit(self, ctx: ReadingContext, result: ReadingResult) -> MarginUnit | None:
        if ctx.design.terminal.epsilon is None:
            return self.margin_unit
        # a design's eps: the least gap to eps's bounds (state norm) and of eps_f to (23) (cost)
        return MarginUnit(
            "mixed",
            "least gap of the design's eps to its bounds (state norm) and of eps_f to "
            "(lambda_P - c) eps^2 and lambda_P eps^2 of (23) (cost)",
        )

    def summary(self, result: ReadingResult) -> str:
        v = result.values
        lo, hi = v["interval"]
        if result.verdict == HOLDS:
            return f"eps = {num(v['epsilon'])} in the admissible [{num(lo)}, {num(hi)}]"
        return str(v.get("reason") or f"eps interval [{num(lo)}, {num(hi)}] is empty")


CONDITION = _Eq23(
    "eq23.terminal_level",
    "Admissible eps, eps_f",
    "(23), (34)",
    "(lambda_P - c) eps^2 <= eps_f <= lambda_P eps^2 with (34) and Assumption 2",
    depends_on=("lemma2.cost_bounds",),
    margin_unit=MarginUnit(
        "state-norm",
        "width hi - lo of the admissible interval of eps, the radius of Phi = {||x - x_l|| <= eps}",
    ),
)
__all__ += ["CONDITION"]
