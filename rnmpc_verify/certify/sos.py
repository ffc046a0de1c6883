"""SOS / S-procedure certificates (cvxpy + Clarabel), rounded to rationals and re-checked exactly.

Claim: ``f(v) <= 0`` on ``S = {v in box : g_j(v) <= 0}``. Symbols:

===========================  ==============================================  ===================
meaning                      maths                                           code
===========================  ==============================================  ===================
trig substitution            c = cos(theta), s = sin(theta), c^2 + s^2 = 1   :func:`polynomial_form`
irrational constant          k in [r_lo, r_hi] (rational, arb-proved)        ``_k<i>``
valid facts on S             h_k(y) >= 0: -g_j, box products                 ``form.nonneg``
                             (v - lo)(hi - v), c >= c_min, s in [s_lo, s_hi],
                             theta s >= 0 (|theta| <= pi/2)
Putinar certificate          -f = sigma_0 + sum_k sigma_k h_k + lam (c^2+s^2-1)  :func:`sos_decide`
SOS multiplier               sigma = m^T G m, G PSD                            Gram matrices
===========================  ==============================================  ===================

The SDP is solved in floating point; then every multiplier Gram matrix is rounded to rationals
(shifted by a small multiple of I until it is exactly PSD), the equality multiplier is rounded,
sigma_0 is *defined* as the exact remainder, and its Gram matrix is the rounded numerical one
projected exactly onto the affine space of Gram matrices of that remainder (Peyrl & Parrilo,
2008). Only if that projected matrix is PSD in exact rational arithmetic (an LDL^T with
fractions) is the claim certified. Every valid fact h_k is re-derived from the problem by the
re-checker, never read from the document. Rational bounds on cos/sin are proven with arb.
"""

from __future__ import annotations

import itertools
import time
from dataclasses import dataclass
from fractions import Fraction
from typing import Any, Sequence

import numpy as np
import sympy as sp
from flint import arb, fmpq

from ..errors import CertificateError
from ._expr import arb_const, frac_str, parse_frac, problem_to_json
from .problem import CERTIFIED, UNDECIDED, Decision, ForallProblem

__all__ = ["sos_applicable", "sos_decide", "recheck_sos", "polynomial_form", "exact_psd"]

METHOD = "sos"
MAX_VARS = 7
MAX_DEGREE = 4
#: Gram-matrix entries an SDP may have per second of budget (measured: 1372 entries in ~2 s).
SIZE_PER_SECOND = 700


@dataclass(frozen=True)
class PolyForm:
    variables: tuple[sp.Symbol, ...]        # polynomial variables y
    objective: sp.Poly                      # f(y), rational coefficients
    nonneg: tuple[tuple[sp.Poly, str], ...]  # (h_k, why it holds on S)
    equalities: tuple[sp.Poly, ...]          # e(y) = 0 on S


def _rat(e: sp.Expr) -> sp.Expr:
    return sp.sympify(e).xreplace({f: sp.Rational(f) for f in sp.sympify(e).atoms(sp.Float)})


def _rational_below(x: arb) -> sp.Rational:
    """A rational certainly < x (arb-proved)."""
    r = Fraction(float(x.lower())) - Fraction(1, 10 ** 12)
    r = r.limit_denominator(10 ** 9) - Fraction(1, 10 ** 9)
    if not (arb(r.numerator) / r.denominator < x):
        raise CertificateError("could not bound a trig value by a rational")
    return sp.Rational(r.numerator, r.denominator)


def _rational_above(x: arb) -> sp.Rational:
    return -_rational_below(-x)


def polynomial_form(problem: ForallProblem) -> PolyForm | None:
    """The problem as polynomials over y, with the facts that hold on S; None when not polynomial."""
    vs = list(problem.variables)
    # cos(theta_l + e) -> cos(theta_l) cos(e) - sin(theta_l) sin(e): trig of single variables only
    exprs = [sp.expand(_rat(e), trig=True) for e in (problem.objective, *problem.constraints)]
    subs: dict[sp.Expr, sp.Symbol] = {}
    facts: list[tuple[sp.Expr, str]] = []
    eqs: list[sp.Expr] = []
    trig_of: dict[sp.Symbol, tuple[sp.Symbol, sp.Symbol]] = {}
    for v in vs:
        if any(e.has(sp.sin(v)) or e.has(sp.cos(v)) for e in exprs):
            c, s = sp.Symbol(f"cos_{v}", real=True), sp.Symbol(f"sin_{v}", real=True)
            subs[sp.cos(v)] = c
            subs[sp.sin(v)] = s
            trig_of[v] = (c, s)
    exprs = [sp.expand(e.xreplace(subs)) for e in exprs]
    keep = [v for v in vs if any(e.has(v) for e in exprs)]
    # irrational constants (pi/4, sqrt(101), atan(1/4), ...) become bounded parameters: a
    # certificate for every value in a rational enclosure covers the actual value
    consts = _constant_atoms(exprs)
    kappas = [sp.Symbol(f"_k{i}", real=True) for i in range(len(consts))]
    if consts:
        exprs = [e.xreplace(dict(zip(consts, kappas))) for e in exprs]
    for e in exprs:
        if e.has(sp.Abs, sp.sin, sp.cos, sp.tan, sp.exp, sp.log, sp.Max, sp.Min):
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
    for j, p in enumerate(polys[1:]):
        facts.append((-p.as_expr(), f"constraint {j}"))
    for v in keep:
        lo, hi = (sp.sympify(b) for b in problem.box[vs.index(v)])
        lo_r = lo if lo.is_Rational else _rational_below(arb_const(lo))
        hi_r = hi if hi.is_Rational else _rational_above(arb_const(hi))
        facts.append(((v - lo_r) * (hi_r - v), f"box of {v}"))
    for k, value in zip(kappas, consts):
        enc = arb_const(value)
        facts.append(((k - _rational_below(enc)) * (_rational_above(enc) - k), f"{k} encloses {value}"))
    for v, (c, s) in trig_of.items():
        lo, hi = (sp.sympify(b) for b in problem.box[vs.index(v)])
        eqs.append(c ** 2 + s ** 2 - 1)
        if bool(lo >= -sp.pi / 2) and bool(hi <= sp.pi / 2):
            cmin = _rational_below(arb_const(sp.cos(lo)).min(arb_const(sp.cos(hi))))
            facts.append((c - max(cmin, sp.Integer(0)), f"cos {v} >= min(cos lo, cos hi)"))
            s_lo = _rational_below(arb_const(sp.sin(lo)))
            s_hi = _rational_above(arb_const(sp.sin(hi)))
            facts.append(((s - s_lo) * (s_hi - s), f"sin {v} between sin lo and sin hi"))
            if v in keep:
                facts.append((v * s, f"{v} and sin {v} have the same sign"))
        else:
            facts.append((1 - c, f"cos {v} <= 1"))
    nonneg = tuple((sp.Poly(sp.expand(h), *y, domain="QQ"), why) for h, why in facts)
    return PolyForm(y, polys[0], nonneg, tuple(sp.Poly(sp.expand(e), *y, domain="QQ") for e in eqs))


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


def sos_applicable(problem: ForallProblem) -> bool:
    try:
        return polynomial_form(problem) is not None
    except CertificateError:
        return False


# --------------------------------------------------------------------------- monomials and exact algebra

def _monomials(n: int, deg: int) -> list[tuple[int, ...]]:
    out = []
    for d in range(deg + 1):
        for c in itertools.combinations_with_replacement(range(n), d):
            e = [0] * n
            for i in c:
                e[i] += 1
            out.append(tuple(e))
    return out


def _add(a: tuple[int, ...], b: tuple[int, ...]) -> tuple[int, ...]:
    return tuple(x + y for x, y in zip(a, b))


def _pdict(p: sp.Poly) -> dict[tuple[int, ...], Fraction]:
    return {m: Fraction(int(c.p), int(c.q)) for m, c in p.terms()}


def _gram_poly(basis: Sequence[tuple[int, ...]], G: Sequence[Sequence[Fraction]]) -> dict[tuple[int, ...], Fraction]:
    out: dict[tuple[int, ...], Fraction] = {}
    for i, a in enumerate(basis):
        for j, b in enumerate(basis):
            if G[i][j]:
                m = _add(a, b)
                out[m] = out.get(m, Fraction(0)) + G[i][j]
    return out


def _mul(p: dict, q: dict) -> dict:
    out: dict = {}
    for a, x in p.items():
        for b, y in q.items():
            m = _add(a, b)
            out[m] = out.get(m, Fraction(0)) + x * y
    return {m: c for m, c in out.items() if c}


def _acc(out: dict, p: dict, sign: int = 1) -> None:
    for m, c in p.items():
        out[m] = out.get(m, Fraction(0)) + sign * c


def _pd_by_balls(A: list[list[fmpq]]) -> bool:
    """True when LDL^T in arb balls (256 bits) of the exact matrix has every pivot certainly > 0.

    The balls enclose the exact pivots, so this proves positive definiteness; False proves nothing
    (the caller then runs the exact LDL^T). Cheap where exact rationals grow huge.
    """
    from flint import ctx

    old = ctx.prec
    ctx.prec = 256
    try:
        n = len(A)
        B = [[arb(x) for x in row] for row in A]
        for k in range(n):
            d = B[k][k]
            if not d > 0:
                return False
            row_k = B[k]
            for i in range(k + 1, n):
                r = B[i][k] / d
                row_i = B[i]
                for j in range(k, n):
                    row_i[j] -= r * row_k[j]
        return True
    finally:
        ctx.prec = old


def exact_psd(G: Sequence[Sequence[Fraction]]) -> bool:
    """Exact positive semidefiniteness of a symmetric rational matrix.

    A numerically clearly indefinite matrix is rejected at once (rejecting proves nothing either
    way, it only declines to certify); a definite one is proved by ball LDL^T; anything else by
    LDL^T in exact flint rationals.
    """
    n = len(G)
    A = [[fmpq(int(Fraction(x).numerator), int(Fraction(x).denominator)) for x in row] for row in G]
    for i in range(n):
        for j in range(i + 1, n):
            if A[i][j] != A[j][i]:
                return False
    if n:
        M = np.array([[float(Fraction(x)) for x in row] for row in G])
        scale = 1.0 + float(np.max(np.abs(M)))
        if float(np.linalg.eigvalsh(M).min()) < -1e-7 * scale:
            return False
        if _pd_by_balls(A):
            return True
    for k in range(n):
        d = A[k][k]
        if d < 0:
            return False
        if d == 0:
            if any(A[k][j] != 0 for j in range(k + 1, n)):
                return False
            continue
        row_k = A[k]
        for i in range(k + 1, n):
            a_ik = A[i][k]
            if a_ik != 0:
                r = a_ik / d
                row_i = A[i]
                for j in range(k, n):
                    row_i[j] -= r * row_k[j]
    return True


def _round_mat(M: np.ndarray, den: int = 10 ** 9) -> list[list[Fraction]]:
    n = M.shape[0]
    S = (M + M.T) / 2
    return [[Fraction(float(S[i, j])).limit_denominator(den) for j in range(n)] for i in range(n)]


def _project(basis: Sequence[tuple[int, ...]], G: list[list[Fraction]],
             target: dict[tuple[int, ...], Fraction]) -> list[list[Fraction]] | None:
    """Exact orthogonal projection of G onto {G : m^T G m = target} (None if a term is unreachable)."""
    classes: dict[tuple[int, ...], list[tuple[int, int]]] = {}
    for i, a in enumerate(basis):
        for j, b in enumerate(basis):
            classes.setdefault(_add(a, b), []).append((i, j))
    if any(m not in classes for m, c in target.items() if c):
        return None
    H = [row[:] for row in G]
    for m, cells in classes.items():
        cur = sum((H[i][j] for i, j in cells), Fraction(0))
        delta = (target.get(m, Fraction(0)) - cur) / len(cells)
        if delta:
            for i, j in cells:
                H[i][j] += delta
    return H


# --------------------------------------------------------------------------- the SDP

def _solve(form: PolyForm, half: int, drop: set[tuple[int, ...]], deadline: float) -> dict[str, Any] | None:
    import cvxpy as cp

    n = len(form.variables)
    target = {m: -c for m, c in _pdict(form.objective).items()}  # -f
    basis0 = [m for m in _monomials(n, half) if m not in drop]
    blocks = []  # (basis, variable, poly h or None)
    G0 = cp.Variable((len(basis0), len(basis0)), PSD=True)
    blocks.append((basis0, G0, None))
    for h, _ in form.nonneg:
        dh = h.total_degree()
        k = (2 * half - dh) // 2
        if k < 0:
            continue
        b = _monomials(n, k)
        blocks.append((b, cp.Variable((len(b), len(b)), PSD=True), _pdict(h)))
    eq_terms = []
    for e in form.equalities:
        ms = _monomials(n, 2 * half - e.total_degree())
        eq_terms.append((ms, cp.Variable(len(ms)), _pdict(e)))
    coeff: dict[tuple[int, ...], Any] = {}

    def add(m: tuple[int, ...], expr: Any) -> None:
        coeff[m] = coeff[m] + expr if m in coeff else expr

    for basis, G, h in blocks:
        for i, a in enumerate(basis):
            for j, b in enumerate(basis):
                ab = _add(a, b)
                if h is None:
                    add(ab, G[i, j])
                else:
                    for mh, ch in h.items():
                        add(_add(ab, mh), float(ch) * G[i, j])
    for ms, lam, e in eq_terms:
        for i, a in enumerate(ms):
            for me, ce in e.items():
                add(_add(a, me), float(ce) * lam[i])
    cons = []
    for m in set(coeff) | set(target):
        rhs = float(target.get(m, 0))
        if m in coeff:
            cons.append(coeff[m] == rhs)
        elif rhs != 0:
            return None
    t = cp.Variable()
    cons += [G0 >> t * np.eye(len(basis0)), t <= 1]
    prob = cp.Problem(cp.Maximize(t), cons)
    try:
        import warnings

        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # an inaccurate solve is fine: the exact check decides
            prob.solve(solver=cp.CLARABEL)
    except (cp.SolverError, ValueError):
        return None
    if prob.status not in ("optimal", "optimal_inaccurate") or time.perf_counter() > deadline:
        return None
    return {"blocks": [(b, np.array(G.value), h) for b, G, h in blocks],
            "eqs": [(ms, np.array(lam.value), e) for ms, lam, e in eq_terms], "t": float(t.value),
            "target": target}


def _exact_certificate(form: PolyForm, sol: dict[str, Any]) -> dict[str, Any] | None:
    remainder = dict(sol["target"])
    mults = []
    for basis, G, h in sol["blocks"][1:]:
        # shift by (a bit more than) the numerical negative part so one exact check suffices
        Gs = (G + G.T) / 2
        lam = float(np.linalg.eigvalsh(Gs).min()) if len(Gs) else 0.0
        # (no shift first: a tight certificate has no slack for sigma_0 to absorb one)
        step = Fraction(max(0.0, -lam) + 1e-9 * (1.0 + float(np.max(np.abs(Gs), initial=0.0)))).limit_denominator(10 ** 12)
        for shift in (Fraction(0), step, 100 * step, 10 ** 4 * step):
            Gr = _round_mat(G)
            for i in range(len(Gr)):
                Gr[i][i] += shift
            if exact_psd(Gr):
                break
        else:
            return None
        _acc(remainder, _mul(_gram_poly(basis, Gr), h), -1)
        mults.append({"basis": [list(m) for m in basis], "gram": [[frac_str(x) for x in r] for r in Gr]})
    eqm = []
    for ms, lam, e in sol["eqs"]:
        lr = {m: Fraction(float(x)).limit_denominator(10 ** 9) for m, x in zip(ms, lam)}
        _acc(remainder, _mul({m: c for m, c in lr.items() if c}, e), -1)
        eqm.append({"monomials": [list(m) for m in ms], "coeffs": [frac_str(lr[m]) for m in ms]})
    remainder = {m: c for m, c in remainder.items() if c}
    basis0, G0, _ = sol["blocks"][0]
    H = _project(basis0, _round_mat(G0), remainder)
    if H is None or not exact_psd(H):
        return None
    return {"sigma0": {"basis": [list(m) for m in basis0], "gram": [[frac_str(x) for x in r] for r in H]},
            "multipliers": mults, "equality_multipliers": eqm}


def sos_decide(problem: ForallProblem, budget_s: float = 5.0) -> Decision:
    """Certified when an exactly re-checked Putinar certificate is found, else inconclusive."""
    t0 = time.perf_counter()
    deadline = t0 + budget_s
    try:
        form = polynomial_form(problem)
    except CertificateError as exc:
        form, why = None, str(exc)
    else:
        why = "objective or constraints are not polynomial after the cos/sin substitution"
    if form is None:
        return _undecided(why, t0)
    degs = [form.objective.total_degree(), *[h.total_degree() for h, _ in form.nonneg],
            *[e.total_degree() for e in form.equalities]]
    half = max(1, (max(degs) + 1) // 2)
    n = len(form.variables)
    size = len(_monomials(n, half)) ** 2 + sum(
        len(_monomials(n, (2 * half - h.total_degree()) // 2)) ** 2
        for h, _ in form.nonneg if 2 * half >= h.total_degree())
    # an SDP cannot be interrupted: skip it when its size (Gram entries) will not fit the budget
    if size > SIZE_PER_SECOND * budget_s:
        return _undecided(f"SDP with {size} Gram entries does not fit a {budget_s:.2g} s budget", t0)
    drop: set[tuple[int, ...]] = set()
    tries = []
    last = 0.0
    for attempt in range(3):
        left = deadline - time.perf_counter()
        if left <= 0 or left < 1.5 * last:
            break
        t_try = time.perf_counter()
        sol = _solve(form, half, drop, deadline)
        last = time.perf_counter() - t_try
        if sol is None:
            tries.append("SDP infeasible or failed")
            break
        cert = _exact_certificate(form, sol)
        if cert is not None:
            evidence = {"kind": "certificate", "method": METHOD, "problem": problem_to_json(problem),
                        "polynomial_variables": [str(v) for v in form.variables],
                        "half_degree": half,
                        "facts": [[str(h.as_expr()), w] for h, w in form.nonneg],
                        **cert}
            return Decision(status=CERTIFIED, method=METHOD, evidence=evidence, sup_bound=0.0,
                            undecided_fraction=0.0, elapsed_s=time.perf_counter() - t0,
                            notes=(f"Putinar certificate of degree {2 * half}, re-checked exactly",))
        tries.append(f"rounding failed (t = {sol['t']:.2e})")
        # facial reduction, lite: monomials whose diagonal vanishes cannot carry an exact PSD Gram
        basis0, G0, _ = sol["blocks"][0]
        small = {m for m, d in zip(basis0, np.diag(G0)) if d < 1e-6}
        if not small - drop:
            break
        drop |= small
    return _undecided("; ".join(tries) or "time budget spent", t0)


def _undecided(reason: str, t0: float) -> Decision:
    return Decision(status=UNDECIDED, method=METHOD,
                    evidence={"kind": "sampled", "method": METHOD, "reason": reason},
                    undecided_fraction=1.0, elapsed_s=time.perf_counter() - t0, notes=(f"sos: {reason}",))


# --------------------------------------------------------------------------- re-check

def _read_gram(block: dict[str, Any], n: int) -> tuple[list[tuple[int, ...]], list[list[Fraction]]]:
    basis = [tuple(int(x) for x in m) for m in block["basis"]]
    if any(len(m) != n or min(m, default=0) < 0 for m in basis):
        raise CertificateError("monomial exponent has the wrong length or is negative")
    G = [[parse_frac(x) for x in row] for row in block["gram"]]
    if len(G) != len(basis) or any(len(r) != len(basis) for r in G):
        raise CertificateError("Gram matrix does not match its basis")
    return basis, G


def recheck_sos(doc: dict[str, Any], problem: ForallProblem) -> tuple[bool, str]:
    """Exact re-check: -f == sigma0 + sum sigma_k h_k + sum lam_e e, every Gram matrix PSD."""
    form = polynomial_form(problem)
    if form is None:
        return False, "the problem is not polynomial after the cos/sin substitution"
    n = len(form.variables)
    try:
        mults = doc["multipliers"]
        if len(mults) > len(form.nonneg):
            return False, "more multipliers than valid facts"
        total: dict = {}
        b0, G0 = _read_gram(doc["sigma0"], n)
        if not exact_psd(G0):
            return False, "sigma0's Gram matrix is not PSD"
        _acc(total, _gram_poly(b0, G0))
        # multipliers pair with the facts of degree <= 2 * half_degree, in order
        half = int(doc["half_degree"])
        facts = [h for h, _ in form.nonneg if (2 * half - h.total_degree()) // 2 >= 0]
        if len(mults) != len(facts):
            return False, f"expected {len(facts)} multipliers, found {len(mults)}"
        for block, h in zip(mults, facts):
            b, G = _read_gram(block, n)
            if not exact_psd(G):
                return False, "a multiplier's Gram matrix is not PSD"
            _acc(total, _mul(_gram_poly(b, G), _pdict(h)))
        eqm = doc.get("equality_multipliers", [])
        if len(eqm) != len(form.equalities):
            return False, "one multiplier per equality is required"
        for block, e in zip(eqm, form.equalities):
            ms = [tuple(int(x) for x in m) for m in block["monomials"]]
            cs = [parse_frac(c) for c in block["coeffs"]]
            _acc(total, _mul({m: c for m, c in zip(ms, cs) if c}, _pdict(e)))
    except (KeyError, TypeError, ValueError) as exc:
        if isinstance(exc, CertificateError):
            raise
        raise CertificateError(f"sos certificate malformed: {exc!r}") from exc
    target = {m: -c for m, c in _pdict(form.objective).items()}
    diff = dict(total)
    _acc(diff, target, -1)
    bad = {m: c for m, c in diff.items() if c}
    if bad:
        m, c = next(iter(bad.items()))
        return False, f"the identity fails: {len(bad)} coefficients differ (e.g. monomial {m}: {c})"
    return True, (f"-objective = SOS + sum of SOS x {len(mults)} valid facts + equality terms, "
                  "identity and PSD checked exactly")
