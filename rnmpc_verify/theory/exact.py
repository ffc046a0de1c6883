"""Exact values of a design for the for-all problems: decimals as rationals, angles as multiples
of pi, the legs' pitches theta_l of Eq. (1), and the terminal frame shared by the statements on
Phi = {||x - x_l|| <= eps} (Assumption 2, (17), Theorem 1, (14) with (19))."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import sympy as sp

from ..design import Design

if TYPE_CHECKING:
    from .condition import ReadingContext

__all__ = [
    "exact_deg",
    "exact_decimal",
    "radicand_too_large",
    "SQRT_FACTOR_BITS",
    "legs_exact",
    "matrix_exact",
    "TerminalFrame",
    "terminal_frame",
]

#: the most bits of a rational's numerator or denominator whose square root sympy is let form:
#: its sqrt (and every product that holds one) factors both to pull out square factors, and on
#: a 39 000-bit radicand (a random design's (34) root in the literal reading) a check ran for
#: eight minutes
SQRT_FACTOR_BITS = 512


def exact_deg(deg: float) -> sp.Expr:
    """A file angle in degrees as an exact radian value (45.0 -> pi/4)."""
    return sp.Rational(repr(float(deg))) * sp.pi / 180


def exact_decimal(v: float) -> sp.Rational:
    """A decimal file value as the exact rational it denotes (0.06 -> 3/50)."""
    return sp.Rational(repr(float(v)))


def radicand_too_large(x: sp.Expr) -> bool:
    """Whether ``x`` is a rational past :data:`SQRT_FACTOR_BITS`: its root is then kept unformed,
    the power x^(1/2) built under ``sp.evaluate(False)`` (the same number; the re-check kernel
    encloses it in arb, nothing is factored)."""
    return bool(x.is_Rational) and max(x.p.bit_length(), x.q.bit_length()) > SQRT_FACTOR_BITS


def legs_exact(design: Design) -> tuple[sp.Expr, ...]:
    """theta_l of Eq. (1) for each leg, exactly, deduplicated in order."""
    raw = design.raw["mission"]
    pts = [raw["start"][:2], *raw["waypoints"]]
    out: list[sp.Expr] = []
    for (x0, z0), (x1, z1) in zip(pts, pts[1:], strict=False):
        th = -sp.atan((exact_decimal(z1) - exact_decimal(z0)) / (exact_decimal(x1) - exact_decimal(x0)))
        if th not in out:
            out.append(th)
    return tuple(out)


def matrix_exact(m: tuple[tuple[float, ...], ...]) -> sp.Matrix:
    return sp.Matrix([[exact_decimal(v) for v in row] for row in m])


@dataclass(frozen=True)
class TerminalFrame:
    """The error variables e = x - x_l, the box and ball of Phi, gains and dt, the legs."""

    variables: tuple[sp.Symbol, ...]
    eps: sp.Rational
    eps_f: sp.Rational
    box: tuple[tuple[sp.Expr, sp.Expr], ...]
    ball: sp.Expr
    gains: dict[sp.Symbol, sp.Expr]
    legs: tuple[sp.Expr, ...]
    extremes: tuple[sp.Expr, ...]  # the largest and smallest leg pitch (statements monotone in it)


def terminal_frame(ctx: ReadingContext) -> TerminalFrame | None:
    """The frame for ``ctx``'s eps, eps_f (:func:`.eq23.terminal_parameters`); None without eps.

    eps and eps_f are the exact binary values of the floats the checklist reports.
    """
    from .. import model
    from .eq20 import E_SYM, K1, K2

    tp = ctx.terminal
    if tp.epsilon is None:
        return None
    eps = sp.Rational(tp.epsilon)
    ex, ez, eth = E_SYM
    legs = legs_exact(ctx.design)
    t = ctx.design.terminal
    return TerminalFrame(
        variables=(ex, ez, eth),
        eps=eps,
        eps_f=sp.Rational(tp.epsilon_f),
        box=((-eps, eps),) * 3,
        ball=ex**2 + ez**2 + eth**2 - eps**2,
        gains={
            K1: exact_decimal(t.k1),
            K2: exact_decimal(t.k2),
            model.DT_SYM: exact_decimal(ctx.design.mpc.dt),
        },
        legs=legs,
        extremes=tuple(dict.fromkeys((max(legs, key=float), min(legs, key=float)))),
    )
