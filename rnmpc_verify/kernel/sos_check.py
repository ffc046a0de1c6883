"""Putinar/SOS certificates: the polynomial form of a claim and the exact re-check.

Claim: f <= 0 on S = {v in box : g_j(v) <= 0}. :func:`polynomial_form` restates it over
polynomial variables y (cos/sin of a variable become fresh symbols c, s with c^2 + s^2 = 1;
irrational constants become bounded parameters k in an arb-proved rational enclosure) with the
facts h_k(y) >= 0 that hold on S. A certificate is -f = sigma_0 + sum_k sigma_k h_k + sum_e lam_e e
with every sigma = m^T G m and G PSD; :func:`recheck_sos` checks the identity and every G in
exact rationals. The facts are derived here, from the rebuilt claim, never read from a
document; the engine (``certify.sos``) imports this module, so both sides use one definition.
Fresh symbols are ``sympy.Dummy`` objects, which no problem variable can equal.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

import sympy as sp
from flint import arb, ctx, fmpq

from ..errors import CertificateError
from .arith import poly_mul
from .expr import LimitError, basic, distinct_names, parse_rational, tree_of

__all__ = [
    "PolyForm",
    "polynomial_form",
    "exact_psd",
    "monomials",
    "pdict",
    "gram_poly",
    "poly_mul",
    "poly_acc",
    "recheck_sos",
    "MAX_VARS",
    "MAX_DEGREE",
    "MAX_BASIS",
    "MAX_GRAM_WORK",
    "gram_work",
    "MAX_GRAM_ENTRY_BITS",
    "GRAM_UNIT_BITS",
]

MAX_VARS = 7
MAX_DEGREE = 4
#: monomials in one Gram basis of a document.
MAX_BASIS = 400
#: the exact PSD check's cost: the sum over a certificate's Gram matrices of size^3 (the honest
#: certificates of the presets are a few 36 x 36 blocks at most).
MAX_GRAM_WORK = 2 * 64**3
#: bits (numerator and denominator) of one Gram entry (the repaired preset's facially reduced
#: certificates, rounded exactly, reach about 1 340).
MAX_GRAM_ENTRY_BITS = 4096
#: entries up to this many bits cost one unit of MAX_GRAM_WORK per size^3; longer ones pay in
#: proportion (the exact LDL^T's arithmetic grows with the entries' length).
GRAM_UNIT_BITS = 1024


@dataclass(frozen=True)
class PolyForm:
    variables: tuple[sp.Symbol, ...]  # polynomial variables y
    objective: sp.Poly  # f(y), rational coefficients
    nonneg: tuple[tuple[sp.Poly, str], ...]  # (h_k, why it holds on S)
    equalities: tuple[sp.Poly, ...]  # e(y) = 0 on S


def _rat(e: sp.Expr) -> sp.Expr:
    e = basic(e)
    return e.xreplace({f: sp.Rational(f) for f in e.atoms(sp.Float)})


def _rational_below(x: arb) -> sp.Rational:
    """A rational certainly < x (arb-proved)."""
    r = Fraction(float(x.lower())) - Fraction(1, 10**12)
    r = r.limit_denominator(10**9) - Fraction(1, 10**9)
    if not (arb(fmpq(r.numerator, r.denominator)) < x):
        raise CertificateError("could not bound a trig value by a rational")
    return sp.Rational(r.numerator, r.denominator)


def _rational_above(x: arb) -> sp.Rational:
    return -_rational_below(-x)


def _arb_const(e: sp.Expr) -> arb:
    from .arith import const_enclosure

    return const_enclosure(tree_of(e))


def _constant_atoms(exprs: Sequence[sp.Expr]) -> list[sp.Expr]:
    """The maximal irrational numeric subexpressions, in a deterministic order."""
    found: dict[str, sp.Expr] = {}

    def walk(e: sp.Expr) -> None:
        if e.is_number:
            if not e.is_Rational:
                found[sp.srepr(e)] = e
            return
        for a in e.args:
            walk(a)

    for e in exprs:
        walk(e)
    return [found[k] for k in sorted(found)]


#: the structural bounds an expression must meet before it is expanded (:func:`_expansion`).
_MAX_DEGREE_BOUND, _MAX_TERMS_BOUND = 4 * MAX_DEGREE, 20_000


def _expansion(e: sp.Expr) -> tuple[int, int] | None:
    """(degree, terms) bounds of ``e`` expanded (trig of k v counted as degree |k| in cos v,
    sin v), read off its structure before sympy expands anything; None when it is not
    polynomial in that sense or passes the bounds (then no expansion is tried)."""
    if e.is_number:
        return 0, 1
    if e.is_Symbol:
        return 1, 1
    if isinstance(e, (sp.sin, sp.cos)):
        k = 0
        for part in sp.Add.make_args(e.args[0]):
            if part.is_number:
                continue
            c, rest = part.as_coeff_Mul()
            if not (rest.is_Symbol and c.is_Integer):
                return None
            k += abs(int(c))
        return (k, 2**k) if k <= _MAX_DEGREE_BOUND else None
    if e.is_Pow:
        n = e.exp
        if not (n.is_Integer and 0 <= n <= _MAX_DEGREE_BOUND):
            return None
        b = _expansion(e.base)
        return None if b is None else _capped(b[0] * int(n), b[1] ** int(n))
    if e.is_Add or e.is_Mul:
        kids = [_expansion(a) for a in e.args]
        if any(k is None for k in kids):
            return None
        ds, ts = [k[0] for k in kids], [k[1] for k in kids]  # type: ignore[index]
        if e.is_Add:
            return _capped(max(ds), sum(ts))
        terms = 1
        for t in ts:
            terms = min(terms * t, _MAX_TERMS_BOUND + 1)
        return _capped(sum(ds), terms)
    return None


def _capped(deg: int, terms: int) -> tuple[int, int] | None:
    return (deg, terms) if deg <= _MAX_DEGREE_BOUND and terms <= _MAX_TERMS_BOUND else None


def polynomial_form(problem: Any) -> PolyForm | None:
    """The claim as polynomials over y, with the facts that hold on S; None when not polynomial
    or when its structure bounds the expansion past the limits (checked before expanding).

    ``problem`` has ``variables``, ``box``, ``objective``, ``constraints`` (sympy)."""
    vs = list(problem.variables)
    if len(set(vs)) != len(vs) or any(
        _expansion(_rat(e)) is None for e in (problem.objective, *problem.constraints)
    ):
        return None
    # cos(theta_l + e) -> cos(theta_l) cos(e) - sin(theta_l) sin(e): trig of single variables only
    exprs = [sp.expand(_rat(e), trig=True) for e in (problem.objective, *problem.constraints)]
    subs: dict[sp.Expr, sp.Symbol] = {}
    trig_of: dict[sp.Symbol, tuple[sp.Symbol, sp.Symbol]] = {}
    for v in vs:
        if any(e.has(sp.sin(v)) or e.has(sp.cos(v)) for e in exprs):
            c, s = sp.Dummy(f"cos_{v}", real=True), sp.Dummy(f"sin_{v}", real=True)
            subs[sp.cos(v)] = c
            subs[sp.sin(v)] = s
            trig_of[v] = (c, s)
    exprs = [sp.expand(e.xreplace(subs)) for e in exprs]
    keep = [v for v in vs if any(e.has(v) for e in exprs)]
    consts = _constant_atoms(exprs)
    kappas = [sp.Dummy(f"k{i}", real=True) for i in range(len(consts))]
    if consts:
        exprs = [e.xreplace(dict(zip(consts, kappas, strict=False))) for e in exprs]
    for e in exprs:
        if e.has(sp.Abs, sp.sin, sp.cos, sp.tan, sp.exp, sp.log, sp.Max, sp.Min, sp.atan):
            return None
    y = tuple(keep) + tuple(x for v in vs if v in trig_of for x in trig_of[v]) + tuple(kappas)
    if not y or len(y) > MAX_VARS:
        return None
    try:
        polys = [sp.Poly(e, *y, domain="QQ") for e in exprs]
    except (sp.PolynomialError, sp.CoercionFailed, sp.GeneratorsError):
        return None
    if any(p.total_degree() > MAX_DEGREE for p in polys):
        return None
    facts: list[tuple[sp.Expr, str]] = [(-p.as_expr(), f"constraint {j}") for j, p in enumerate(polys[1:])]
    for v in keep:
        lo, hi = (basic(b) for b in problem.box[vs.index(v)])
        lo_r = lo if lo.is_Rational else _rational_below(_arb_const(lo))
        hi_r = hi if hi.is_Rational else _rational_above(_arb_const(hi))
        facts.append(((v - lo_r) * (hi_r - v), f"box of {v}"))
    for k, value in zip(kappas, consts, strict=False):
        enc = _arb_const(value)
        facts.append(((k - _rational_below(enc)) * (_rational_above(enc) - k), f"k encloses {value}"))
    eqs = []
    for v, (c, s) in trig_of.items():
        lo, hi = (basic(b) for b in problem.box[vs.index(v)])
        eqs.append(c**2 + s**2 - 1)
        if bool(lo >= -sp.pi / 2) and bool(hi <= sp.pi / 2):
            cmin = _rational_below(_arb_const(sp.cos(lo)).min(_arb_const(sp.cos(hi))))
            facts.append((c - max(cmin, sp.Integer(0)), f"cos {v} >= min(cos lo, cos hi)"))
            s_lo = _rational_below(_arb_const(sp.sin(lo)))
            s_hi = _rational_above(_arb_const(sp.sin(hi)))
            facts.append(((s - s_lo) * (s_hi - s), f"sin {v} between sin lo and sin hi"))
            if v in keep:
                facts.append((v * s, f"{v} and sin {v} have the same sign"))
        else:
            facts.append((1 - c, f"cos {v} <= 1"))
    nonneg = tuple((sp.Poly(sp.expand(h), *y, domain="QQ"), why) for h, why in facts)
    return PolyForm(y, polys[0], nonneg, tuple(sp.Poly(sp.expand(e), *y, domain="QQ") for e in eqs))


# --------------------------------------------------------------------------- exact algebra


def monomials(n: int, deg: int) -> list[tuple[int, ...]]:
    out = []
    for d in range(deg + 1):
        for c in itertools.combinations_with_replacement(range(n), d):
            e = [0] * n
            for i in c:
                e[i] += 1
            out.append(tuple(e))
    return out


def _add(a: tuple[int, ...], b: tuple[int, ...]) -> tuple[int, ...]:
    return tuple(x + y for x, y in zip(a, b, strict=False))


def pdict(p: sp.Poly) -> dict[tuple[int, ...], Fraction]:
    return {m: Fraction(int(c.p), int(c.q)) for m, c in p.terms()}


def gram_poly(basis: Sequence[tuple[int, ...]], G: Sequence[Sequence[Fraction]]) -> dict:
    out: dict[tuple[int, ...], Fraction] = {}
    for i, a in enumerate(basis):
        for j, b in enumerate(basis):
            if G[i][j]:
                m = _add(a, b)
                out[m] = out.get(m, Fraction(0)) + G[i][j]
    return out


def poly_acc(out: dict, p: dict, sign: int = 1) -> None:
    for m, c in p.items():
        out[m] = out.get(m, Fraction(0)) + sign * c


def _ldl_ok(A: list[list[Any]], zero_pivots: bool) -> bool:
    """LDL^T of a symmetric A in place: True when every pivot is (certainly) > 0, or, with
    ``zero_pivots`` (exact entries), 0 with the rest of its row 0; either proves A PSD."""
    n = len(A)
    for k in range(n):
        d = A[k][k]
        if not d > 0:
            if zero_pivots and d == 0 and all(A[k][j] == 0 for j in range(k + 1, n)):
                continue
            return False
        for i in range(k + 1, n):
            if A[i][k] == 0:  # exactly 0 (a ball only when it is the exact point 0)
                continue
            r = A[i][k] / d
            for j in range(k, n):
                A[i][j] -= r * A[k][j]
    return True


def exact_psd(G: Sequence[Sequence[Fraction]]) -> bool:
    """Exact positive semidefiniteness of a symmetric rational matrix: LDL^T in arb balls at
    256 bits (every pivot certainly > 0 proves it PD), else exactly."""
    n = len(G)
    A = [[fmpq(Fraction(x).numerator, Fraction(x).denominator) for x in row] for row in G]
    if any(A[i][j] != A[j][i] for i in range(n) for j in range(i + 1, n)):
        return False
    old = ctx.prec
    ctx.prec = 256
    try:
        if n and _ldl_ok([[arb(x) for x in row] for row in A], False):
            return True
    finally:
        ctx.prec = old
    return _ldl_ok(A, True)


# --------------------------------------------------------------------------- re-check


def _read_basis(raw: Any, n: int, field: str) -> list[tuple[int, ...]]:
    if not isinstance(raw, list) or len(raw) > MAX_BASIS:
        raise LimitError(f"{field}: a basis is a list of at most {MAX_BASIS} monomials")
    out = []
    for m in raw:
        if not (
            isinstance(m, list)
            and len(m) == n
            and all(type(x) is int and 0 <= x <= 2 * MAX_DEGREE for x in m)
        ):
            raise LimitError(f"{field}: a monomial is {n} exponents in [0, {2 * MAX_DEGREE}]")
        out.append(tuple(m))
    return out


def _read_gram(
    block: Any, n: int, field: str, degree: int
) -> tuple[list[tuple[int, ...]], list[list[Fraction]]]:
    """A Gram block whose basis is distinct monomials of degree <= ``degree`` (so its size is
    bounded by the number of such monomials), its entries rationals of at most
    MAX_GRAM_ENTRY_BITS bits."""
    if not isinstance(block, dict):
        raise CertificateError(f"{field}: a Gram block is an object")
    basis = _read_basis(block.get("basis"), n, f"{field}.basis")
    if len(set(basis)) != len(basis) or any(sum(m) > degree for m in basis):
        raise LimitError(f"{field}.basis: distinct monomials of degree at most {degree}")
    rows = block.get("gram")
    if not (
        isinstance(rows, list)
        and len(rows) == len(basis)
        and all(isinstance(r, list) and len(r) == len(basis) for r in rows)
    ):
        raise CertificateError(f"{field}.gram: the Gram matrix does not match its basis")
    G = [[parse_rational(x, f"{field}.gram") for x in r] for r in rows]
    big = max((_bits(x) for r in G for x in r), default=0)
    if big > MAX_GRAM_ENTRY_BITS:
        raise LimitError(f"{field}.gram: an entry of {big} bits is over the limit of {MAX_GRAM_ENTRY_BITS}")
    return basis, G


def _units(G: list[list[Fraction]]) -> int:
    """A Gram matrix's cost per size^3: one unit per GRAM_UNIT_BITS of its longest entry."""
    big = max((_bits(x) for r in G for x in r), default=0)
    return max(1, -(-big // GRAM_UNIT_BITS))


def _bits(q: Fraction) -> int:
    return q.numerator.bit_length() + q.denominator.bit_length()


def gram_work(doc: dict[str, Any], where: str) -> int:
    """The exact PSD check's cost an SOS certificate states (sum of size^3 of its Gram
    matrices, read off the lengths of its bases), refused past MAX_GRAM_WORK before anything is
    read (the same bound :func:`recheck_sos` applies to what it reads)."""
    mults = doc.get("multipliers")
    blocks = [doc.get("sigma0"), *(mults if isinstance(mults, list) else [])]
    sizes = [len(b["basis"]) for b in blocks if isinstance(b, dict) and isinstance(b.get("basis"), list)]
    work = sum(n**3 for n in sizes)
    if work > MAX_GRAM_WORK:
        raise LimitError(
            f"{where}: Gram matrices of sizes {sorted(sizes)[-3:]} (sum of size^3 {work}) "
            f"are over the limit of {MAX_GRAM_WORK}"
        )
    return work


def recheck_sos(doc: dict[str, Any], problem: Any, where: str) -> tuple[bool, str]:
    """Exact re-check: -f == sigma0 + sum sigma_k h_k + sum lam_e e, every Gram matrix PSD."""
    distinct_names(problem.variables, f"{where}.problem.variables")
    form = polynomial_form(problem)
    if form is None:
        return False, "the claim is not polynomial after the cos/sin substitution"
    n = len(form.variables)
    half = doc.get("half_degree")
    if type(half) is not int or not 1 <= half <= MAX_DEGREE:
        raise LimitError(f"{where}.half_degree: an integer in [1, {MAX_DEGREE}]")
    mults, eqm = doc.get("multipliers"), doc.get("equality_multipliers", [])
    if not isinstance(mults, list) or not isinstance(eqm, list):
        raise CertificateError(f"{where}: multipliers must be lists")
    facts = [h for h, _ in form.nonneg if (2 * half - h.total_degree()) // 2 >= 0]
    if len(mults) != len(facts):
        return False, f"expected {len(facts)} multipliers, found {len(mults)}"
    if len(eqm) != len(form.equalities):
        return False, "one multiplier per equality is required"
    total: dict = {}
    blocks = [(*_read_gram(doc.get("sigma0"), n, f"{where}.sigma0", half), "sigma0", None)]
    for k, (block, h) in enumerate(zip(mults, facts, strict=False)):
        room = (2 * half - h.total_degree()) // 2
        blocks.append((*_read_gram(block, n, f"{where}.multipliers[{k}]", room), f"multiplier {k}'s", h))
    work = sum(len(b) ** 3 * _units(G) for b, G, _, _ in blocks)
    if work > MAX_GRAM_WORK:  # the cost of the exact LDL^T, refused before it starts
        raise LimitError(
            f"{where}: Gram matrices of sizes {sorted(len(b) for b, _, _, _ in blocks)[-3:]} "
            f"(sum of size^3 {work}) are over the limit of {MAX_GRAM_WORK}"
        )
    for b, G, _, h in blocks:
        sigma = gram_poly(b, G)
        poly_acc(total, sigma if h is None else poly_mul(sigma, pdict(h)))
    for k, (block, e) in enumerate(zip(eqm, form.equalities, strict=False)):
        f = f"{where}.equality_multipliers[{k}]"
        if not isinstance(block, dict):
            raise CertificateError(f"{f}: an object")
        ms = _read_basis(block.get("monomials"), n, f"{f}.monomials")
        cs = block.get("coeffs")
        if not isinstance(cs, list) or len(cs) != len(ms):
            raise CertificateError(f"{f}.coeffs: one coefficient per monomial")
        lam = {m: parse_rational(c, f"{f}.coeffs") for m, c in zip(ms, cs, strict=False)}
        poly_acc(total, poly_mul({m: c for m, c in lam.items() if c}, pdict(e)))
    poly_acc(total, {m: -c for m, c in pdict(form.objective).items()}, -1)
    bad = {m: c for m, c in total.items() if c}
    if bad:
        return False, f"the identity fails: {len(bad)} coefficients differ"
    for _, G, what, _ in blocks:  # the identity first: it is the cheaper check
        if not exact_psd(G):
            return False, f"{what} Gram matrix is not PSD"
    return True, (
        f"-objective = SOS + sum of SOS x {len(mults)} valid facts + equality terms, "
        "identity and PSD checked exactly"
    )
