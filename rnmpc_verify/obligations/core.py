"""Proof obligations: one step of one proof of the paper, checked exactly for one design.

An obligation is a function ``(ctx) -> Outcome`` registered with :func:`obligation`. It reads
every constant from :class:`Exact` (the design's file values as exact rationals; angles as
exact multiples of pi, evaluated in outward-rounded arb arithmetic where a transcendental is
involved) and decides one step from its premises: a sympy identity reduced to 0, a rational
inequality, or an arb inequality that is certainly true or certainly false. Floating-point
evaluation (``sp.N``, numpy) never decides a step.

Statuses: ``held`` (the step follows from its premises for this design), ``fails`` (with the
exact reason or an exact counterexample, and the premise that is missing), ``not_applicable``
(the step's situation does not arise for this design, with the reason), ``not_established``
(a step of the path-following chain whose own claim is undecided, or proved over a step it
rests on that is not held: :mod:`.pathfollow`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import sympy as sp
from flint import arb, fmpq
from flint import ctx as _flint_ctx

from ..design import Design

__all__ = [
    "HELD",
    "FAILS",
    "NOT_APPLICABLE",
    "NOT_ESTABLISHED",
    "STATUSES",
    "Outcome",
    "ObligationResult",
    "Obligation",
    "REGISTRY",
    "obligation",
    "Exact",
    "held",
    "fails",
    "not_applicable",
    "to_arb",
    "arb_sign",
    "ARB_PREC",
]

HELD, FAILS, NOT_APPLICABLE, NOT_ESTABLISHED = "held", "fails", "not_applicable", "not_established"
STATUSES = (HELD, FAILS, NOT_APPLICABLE, NOT_ESTABLISHED)
#: bits of arb precision; a sign that stays undecided at this precision is not a proof
ARB_PREC = 256


@dataclass(frozen=True)
class Outcome:
    """What an obligation function returns: a status, why, and what is missing."""

    status: str
    reason: str
    missing_premise: str | None = None
    counterexample: tuple[tuple[str, Any], ...] = ()  # (name, exact sympy value) pairs


def held(reason: str) -> Outcome:
    return Outcome(HELD, reason)


def fails(reason: str, missing: str, counterexample: dict[str, Any] | None = None) -> Outcome:
    cx = tuple((k, v) for k, v in (counterexample or {}).items())
    return Outcome(FAILS, reason, missing, cx)


def not_applicable(reason: str) -> Outcome:
    return Outcome(NOT_APPLICABLE, reason)


@dataclass(frozen=True)
class Obligation:
    """A registered step: ``id`` (stable), the ``theorem`` it belongs to, the ``equation``, a
    one-line ``title`` (the docstring of its function) and whether the step is claimed for every
    design (``for_all``: tests draw designs for it)."""

    id: str
    theorem: str
    equation: str
    title: str
    for_all: bool
    check: Callable[[Exact], Outcome] = field(repr=False, compare=False)


@dataclass(frozen=True)
class ObligationResult:
    """An obligation's outcome for one design. A step of the path-following chain also carries
    its ``evidence`` ((label, text) pairs: the certified claims, the closed form, the margin) and
    the steps it ``rests_on`` ((id, status) pairs)."""

    id: str
    theorem: str
    equation: str
    title: str
    status: str
    reason: str
    missing_premise: str | None
    counterexample: tuple[tuple[str, Any], ...]
    evidence: tuple[tuple[str, str], ...] = ()
    rests_on: tuple[tuple[str, str], ...] = ()

    def exhibit(self) -> dict[str, Any]:
        """The counterexample's exact values by name (empty when the step holds)."""
        return dict(self.counterexample)


REGISTRY: dict[str, Obligation] = {}


def obligation(
    oid: str, theorem: str, equation: str, *, for_all: bool = False
) -> Callable[[Callable[[Exact], Outcome]], Callable[[Exact], Outcome]]:
    """Register ``fn`` as obligation ``oid``; its docstring's first line is the title."""

    def deco(fn: Callable[[Exact], Outcome]) -> Callable[[Exact], Outcome]:
        if oid in REGISTRY:
            raise ValueError(f"obligation {oid!r} registered twice")
        doc = (fn.__doc__ or oid).strip().split("\n\n")[0]
        title = " ".join(doc.split())
        REGISTRY[oid] = Obligation(oid, theorem, equation, title, for_all, fn)
        return fn

    return deco


# --------------------------------------------------------------------------- exact numbers


def _rat(v: Any) -> sp.Rational:
    """A file value as the exact decimal it was written as (0.06 -> 3/50)."""
    return sp.Rational(repr(float(v)))


def to_arb(v: Any) -> arb:
    """An exact sympy number (rational, or built from pi, sqrt, sin, cos, atan of those) as an
    outward-rounded arb enclosure."""
    v = sp.sympify(v)
    if v.is_Rational:
        return arb(fmpq(int(v.p), int(v.q)))
    if v is sp.pi:
        return arb.pi()
    if v.is_Add:
        out = arb(0)
        for a in v.args:
            out += to_arb(a)
        return out
    if v.is_Mul:
        out = arb(1)
        for a in v.args:
            out *= to_arb(a)
        return out
    if v.is_Pow and v.exp.is_Integer:
        return to_arb(v.base) ** int(v.exp)
    if v.is_Pow and v.exp == sp.Rational(1, 2):
        return to_arb(v.base).sqrt()
    if v.is_Pow and v.exp.is_Rational:
        return to_arb(v.base) ** to_arb(v.exp)
    fns: dict[Any, Callable[[Any], Any]] = {sp.sin: arb.sin, sp.cos: arb.cos, sp.atan: arb.atan, sp.Abs: abs}
    for f, g in fns.items():
        if isinstance(v, f):
            return g(to_arb(v.args[0]))
    raise ValueError(f"to_arb: cannot enclose {v!r}")


def arb_sign(v: Any) -> int | None:
    """-1, 0, +1 for an exact number, decided exactly when rational, else by an arb enclosure at
    ARB_PREC bits; None when the enclosure contains 0 (undecided: never counted as a proof)."""
    v = sp.sympify(v)
    if v.is_Rational:
        return int(sp.sign(v))
    old = _flint_ctx.prec
    _flint_ctx.prec = ARB_PREC
    try:
        a = to_arb(v)
        if a > 0:
            return 1
        if a < 0:
            return -1
        return 0 if (a == 0) else None
    finally:
        _flint_ctx.prec = old


class Exact:
    """The design's constants, exact: rationals of the file's decimals, angles as rational
    multiples of pi (degrees in the file), weights as rational matrices. ``epsilon`` is the
    design's [terminal].epsilon, else the toolkit's choice of Eq. (23) in the literal reading
    (the paper's), as the exact binary value of its float; ``epsilon_f`` is the design's
    [terminal].epsilon_f, else the lowest value (23) allows, (lambda_max(P) - c) eps^2, exactly
    (the float the controller uses is that value rounded)."""

    def __init__(self, design: Design) -> None:
        self.design = design
        raw = design.raw
        self.raw = raw
        lim, mpc, ter = raw["limits"], raw["mpc"], raw["terminal"]
        self.dt = _rat(mpc["dt"])
        self.N = int(mpc["horizon"])
        self.u_max = _rat(lim["surge_max"])
        self.u_min = _rat(lim["surge_min"])
        self.w_max = _rat(lim["heave_max"])
        self.q_max = _rat(lim["pitch_rate_max_deg"]) * sp.pi / 180
        self.theta_bar = _rat(lim["pitch_max_deg"]) * sp.pi / 180
        self.theta_t = _rat(ter["pitch_max_deg"]) * sp.pi / 180
        self.k1 = _rat(ter["k1"])
        self.k2 = _rat(ter["k2"])
        q, r, p = design.mpc.weights()
        self.Q, self.R, self.P = (
            sp.Matrix(m.shape[0], m.shape[1], lambda i, j, m=m: _rat(m[i, j])) for m in (q, r, p)
        )
        self.gamma = self.w_max * self.dt
        self.L_f = 1 + self.u_max * self.dt
        mis = raw["mission"]
        self.start = (_rat(mis["start"][0]), _rat(mis["start"][1]), _rat(mis["start"][2]) * sp.pi / 180)
        self.waypoints = tuple((_rat(a), _rat(b)) for a, b in mis["waypoints"])
        self.workspace = tuple((_rat(a), _rat(b)) for a, b in mis["workspace"])

    def leg_pitches(self) -> tuple[sp.Expr, ...]:
        """theta_l = -atan((z_l - z_{l-1}) / (x_l - x_{l-1})) of Eq. (1), exact."""
        pts = [self.start[:2], *self.waypoints]
        return tuple(-sp.atan((b[1] - a[1]) / (b[0] - a[0])) for a, b in zip(pts, pts[1:], strict=False))

    @cached_property
    def terminal(self) -> Any:
        from ..theory.eq23 import terminal_parameters

        return terminal_parameters(self.design, "literal")

    @cached_property
    def epsilon(self) -> sp.Rational | None:
        t = self.raw["terminal"]
        if t.get("epsilon") is not None:
            return _rat(t["epsilon"])
        e = self.terminal.epsilon
        return None if e is None else sp.Rational(e)

    @cached_property
    def epsilon_f(self) -> sp.Expr | None:
        t = self.raw["terminal"]
        if t.get("epsilon_f") is not None:
            return _rat(t["epsilon_f"])
        eps = self.epsilon
        if eps is None:
            return None
        return max(self.lam_max(self.P) - self.lam_min(self.Q), 0) * eps**2

    @staticmethod
    def eigenvalues(m: sp.Matrix) -> list[Any]:
        """The real eigenvalues of a symmetric rational matrix, exact (CRootOf or rationals)."""
        lam = sp.Symbol("lambda")
        poly = sp.Poly(m.charpoly(lam).as_expr(), lam)
        return list(poly.real_roots())

    def lam_min(self, m: sp.Matrix) -> Any:
        return min(self.eigenvalues(m))

    def lam_max(self, m: sp.Matrix) -> Any:
        return max(self.eigenvalues(m))

    def subs(self) -> dict[sp.Symbol, sp.Expr]:
        """The design's gains and dt for the symbols of :mod:`rnmpc_verify.theory.eq20`."""
        from ..model import DT_SYM
        from ..theory.eq20 import K1, K2

        return {K1: self.k1, K2: self.k2, DT_SYM: self.dt}
