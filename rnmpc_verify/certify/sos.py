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

import time
from collections.abc import Sequence
from fractions import Fraction
from typing import Any

import numpy as np
import sympy as sp

from ..errors import CertificateError
from ..kernel.sos_check import (  # noqa: F401 - MAX_* re-exported
    MAX_DEGREE,
    MAX_VARS,
    PolyForm,
    exact_psd,
    gram_poly,
    monomials,
    pdict,
    poly_acc,
    poly_mul,
    polynomial_form,
)
from ..kernel.sos_check import recheck_sos as _kernel_recheck
from ._expr import frac_str, problem_to_json
from .problem import CERTIFIED, UNDECIDED, Decision, ForallProblem
from .work import Wall, sdp_entries

__all__ = ["sos_applicable", "sos_decide", "recheck_sos", "polynomial_form", "exact_psd"]

METHOD = "sos"


#: functions polynomial_form never turns into polynomials (expansion keeps them).
_NOT_POLY = (sp.Abs, sp.Max, sp.Min, sp.tan, sp.exp, sp.log, sp.atan)


def _surely_not_polynomial(e: sp.Expr) -> bool:
    """A function polynomial_form refuses after its trig expansion, or a sin/cos of an argument
    that holds one (nested trig stays trig): decided on the tree, before the expansion, which
    is exponential in the nesting and did not finish on nested Max/Min plans."""
    # constants such as atan(1/17) are fine: polynomial_form makes them parameters
    if any(f.free_symbols for f in e.atoms(*_NOT_POLY)):
        return True
    return any(
        g.free_symbols for f in e.atoms(sp.sin, sp.cos) for a in f.args for g in a.atoms(sp.sin, sp.cos)
    )


def sos_applicable(problem: ForallProblem) -> bool:
    if any(_surely_not_polynomial(sp.sympify(e)) for e in (problem.objective, *problem.constraints)):
        return False
    try:
        return polynomial_form(problem) is not None
    except CertificateError:
        return False


# --------------------------------------------------------------------------- exact algebra (the kernel's)

_monomials, _pdict, _gram_poly, _mul, _acc = monomials, pdict, gram_poly, poly_mul, poly_acc


def _add(a: tuple[int, ...], b: tuple[int, ...]) -> tuple[int, ...]:
    return tuple(x + y for x, y in zip(a, b, strict=False))


def _round_mat(M: np.ndarray, den: int = 10**9) -> list[list[Fraction]]:
    n = M.shape[0]
    S = (M + M.T) / 2
    return [[Fraction(float(S[i, j])).limit_denominator(den) for j in range(n)] for i in range(n)]


def _project(
    basis: Sequence[tuple[int, ...]], G: list[list[Fraction]], target: dict[tuple[int, ...], Fraction]
) -> list[list[Fraction]] | None:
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


def _fact_polys(form: PolyForm, half: int) -> list[dict[tuple[int, ...], Fraction]]:
    """The facts a certificate of half degree ``half`` multiplies (the kernel's order): h_0 = 1
    (sigma_0), then every h_k whose degree fits 2 * half."""
    one: dict[tuple[int, ...], Fraction] = {(0,) * len(form.variables): Fraction(1)}
    return [one, *(_pdict(h) for h, _ in form.nonneg if 2 * half >= h.total_degree())]


def _full_bases(form: PolyForm, half: int) -> list[list[tuple[int, ...]]]:
    n = len(form.variables)
    degs = [0, *(h.total_degree() for h, _ in form.nonneg if 2 * half >= h.total_degree())]
    return [_monomials(n, (2 * half - d) // 2) for d in degs]


def facial_reduction(form: PolyForm, half: int) -> list[list[tuple[int, ...]]]:
    """The Gram bases (sigma_0's, then each fact's) after exact facial reduction.

    A coefficient of the identity -f = sum_k m_k^T G_k m_k h_k + ... that -f lacks, and that only
    diagonal entries G_k[m, m] reach, each with a positive coefficient of h_k and no equality
    multiplier beside them, forces every such entry to 0 (the G_k are PSD); a PSD matrix with a
    zero diagonal entry has that row and column zero, so m leaves basis k. Repeated to a fixed
    point (the diagonal-consistency step of Permenter & Parrilo's partial facial reduction), in
    exact arithmetic: which monomials go does not depend on a solver's digits. Without it every
    feasible Gram matrix of a homogeneous claim is singular (the constant monomial of sigma_0
    must vanish), so the SDP's optimum sits at t = 0 and rounding fails or succeeds by luck.
    """
    target = {m: -c for m, c in _pdict(form.objective).items() if c}
    facts = _fact_polys(form, half)
    bases = _full_bases(form, half)
    n = len(form.variables)
    free: set[tuple[int, ...]] = set()  # monomials an equality multiplier reaches
    for e in form.equalities:
        for a in _monomials(n, 2 * half - e.total_degree()):
            free |= {_add(a, me) for me in _pdict(e)}
    while True:
        # monomial -> [(block, basis monomial) of a diagonal cell] or None once an off-diagonal
        # cell or a non-positive coefficient reaches it
        reach: dict[tuple[int, ...], list[tuple[int, tuple[int, ...]]] | None] = {}
        for k, (basis, h) in enumerate(zip(bases, facts, strict=True)):
            for i, a in enumerate(basis):
                for j in range(i, len(basis)):
                    ab = _add(a, basis[j])
                    for mh, ch in h.items():
                        m = _add(ab, mh)
                        cells = reach.get(m, [])
                        if i != j or ch < 0:
                            reach[m] = None
                        elif cells is not None:
                            reach[m] = [*cells, (k, a)]
        gone: set[tuple[int, tuple[int, ...]]] = set()
        for m, cells in reach.items():
            if cells is not None and m not in free and m not in target:
                gone |= set(cells)
        if not gone:
            return bases
        bases = [[a for a in basis if (k, a) not in gone] for k, basis in enumerate(bases)]


def _solve(form: PolyForm, half: int, bases: list[list[tuple[int, ...]]]) -> dict[str, Any] | None:
    import cvxpy as cp

    n = len(form.variables)
    target = {m: -c for m, c in _pdict(form.objective).items()}  # -f
    facts = _fact_polys(form, half)
    # (basis, variable or None for an empty basis, poly h or None for sigma_0)
    blocks: list[tuple[list[tuple[int, ...]], Any, dict[tuple[int, ...], Fraction] | None]] = []
    for k, (basis, fact) in enumerate(zip(bases, facts, strict=True)):
        G = cp.Variable((len(basis), len(basis)), PSD=True) if basis else None
        blocks.append((basis, G, None if k == 0 else fact))
    basis0, G0 = bases[0], blocks[0][1]
    if G0 is None:
        return None
    eq_terms = []
    for e in form.equalities:
        ms = _monomials(n, 2 * half - e.total_degree())
        eq_terms.append((ms, cp.Variable(len(ms)), _pdict(e)))
    coeff: dict[tuple[int, ...], Any] = {}

    def add(m: tuple[int, ...], expr: Any) -> None:
        coeff[m] = coeff[m] + expr if m in coeff else expr

    for basis, G, h in blocks:
        if G is None:
            continue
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
    if prob.status not in ("optimal", "optimal_inaccurate"):
        return None
    if t.value is None:  # an optimal status always carries a value; no value, no certificate
        return None
    return {
        "blocks": [(b, np.zeros((0, 0)) if G is None else np.array(G.value), h) for b, G, h in blocks],
        "eqs": [(ms, np.array(lam.value), e) for ms, lam, e in eq_terms],
        "t": float(t.value),
        "target": target,
    }


def _exact_certificate(form: PolyForm, sol: dict[str, Any]) -> dict[str, Any] | None:
    remainder = dict(sol["target"])
    mults = []
    for basis, G, h in sol["blocks"][1:]:
        # shift by (a bit more than) the numerical negative part so one exact check suffices
        Gs = (G + G.T) / 2
        lam = float(np.linalg.eigvalsh(Gs).min()) if len(Gs) else 0.0
        # (no shift first: a tight certificate has no slack for sigma_0 to absorb one)
        excess = max(0.0, -lam) + 1e-9 * (1.0 + float(np.max(np.abs(Gs), initial=0.0)))
        step = Fraction(excess).limit_denominator(10**12)
        for shift in (Fraction(0), step, 100 * step, 10**4 * step):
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
        lr = {m: Fraction(float(x)).limit_denominator(10**9) for m, x in zip(ms, lam, strict=False)}
        _acc(remainder, _mul({m: c for m, c in lr.items() if c}, e), -1)
        eqm.append({"monomials": [list(m) for m in ms], "coeffs": [frac_str(lr[m]) for m in ms]})
    remainder = {m: c for m, c in remainder.items() if c}
    basis0, G0, _ = sol["blocks"][0]
    H = _project(basis0, _round_mat(G0), remainder)
    if H is None or not exact_psd(H):
        return None
    return {
        "sigma0": {"basis": [list(m) for m in basis0], "gram": [[frac_str(x) for x in r] for r in H]},
        "multipliers": mults,
        "equality_multipliers": eqm,
    }


def sos_decide(problem: ForallProblem, budget_s: float = 5.0) -> Decision:
    """Certified when an exactly re-checked Putinar certificate is found, else inconclusive."""
    t0 = time.perf_counter()
    wall = Wall(budget_s)
    try:
        form = polynomial_form(problem) if sos_applicable(problem) else None
    except CertificateError as exc:
        form, why = None, str(exc)
    else:
        why = "objective or constraints are not polynomial after the cos/sin substitution"
    if form is None:
        return _undecided(why, t0)
    degs = [
        form.objective.total_degree(),
        *[h.total_degree() for h, _ in form.nonneg],
        *[e.total_degree() for e in form.equalities],
    ]
    half = max(1, (max(degs) + 1) // 2)
    bases = facial_reduction(form, half)
    size = sum(len(b) ** 2 for b in bases)
    # an SDP cannot be interrupted: skip it when its size (Gram entries) will not fit the budget
    if size > sdp_entries(budget_s):
        return _undecided(f"SDP with {size} Gram entries does not fit a {budget_s:.2g} s budget", t0)
    tries = []
    # each solve costs its size in work (certify/work.py), so how many are tried does not depend on load
    for attempt in range(3):
        if (attempt + 1) * size > sdp_entries(budget_s):
            break
        if wall.over():
            tries.append(f"stopped by the wall-clock cap (certify/work.py) before SDP {attempt + 1}")
            break
        sol = _solve(form, half, bases)
        if sol is None:
            tries.append("SDP infeasible or failed")
            break
        if wall.over():
            # a solve that ran past the cap is not used: the answer must not depend on the machine
            tries.append(f"stopped by the wall-clock cap (certify/work.py) during SDP {attempt + 1}")
            break
        cert = _exact_certificate(form, sol)
        if cert is not None:
            evidence = {
                "kind": "certificate",
                "method": METHOD,
                "problem": problem_to_json(problem),
                "polynomial_variables": [str(v) for v in form.variables],
                "half_degree": half,
                "facts": [[str(h.as_expr()), w] for h, w in form.nonneg],
                **cert,
            }
            return Decision(
                status=CERTIFIED,
                method=METHOD,
                evidence=evidence,
                sup_bound=0.0,
                undecided_fraction=0.0,
                elapsed_s=time.perf_counter() - t0,
                notes=(f"Putinar certificate of degree {2 * half}, re-checked exactly",),
            )
        tries.append(f"rounding failed (t = {sol['t']:.2e})")
        # what the exact reduction left: monomials whose diagonal the solver drives to 0 cannot
        # carry an exact PSD Gram matrix (numerical facial reduction, a second try)
        basis0, G0, _ = sol["blocks"][0]
        small = {m for m, d in zip(basis0, np.diag(G0), strict=False) if d < 1e-6}
        if not small or small == set(basis0):
            break
        bases = [[m for m in basis0 if m not in small], *bases[1:]]
    return _undecided("; ".join(tries) or "time budget spent", t0)


def _undecided(reason: str, t0: float) -> Decision:
    return Decision(
        status=UNDECIDED,
        method=METHOD,
        evidence={"kind": "sampled", "method": METHOD, "reason": reason},
        undecided_fraction=1.0,
        elapsed_s=time.perf_counter() - t0,
        notes=(f"sos: {reason}",),
    )


# --------------------------------------------------------------------------- re-check


def recheck_sos(doc: dict[str, Any], problem: ForallProblem) -> tuple[bool, str]:
    """Exact re-check by the kernel: -f == sigma0 + sum sigma_k h_k + sum lam_e e, Grams PSD."""
    return _kernel_recheck(doc, problem, "certificate")
