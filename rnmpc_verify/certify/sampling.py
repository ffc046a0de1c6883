"""Random and corner sampling of a ForallProblem: refutes (exactly re-checked) or stays undecided.

Sampling can never certify a for-all statement; its evidence kind is ``sampled`` unless it finds
a violation, which is then re-evaluated in exact rational arithmetic before it is reported.
"""

from __future__ import annotations

import itertools
import time

import numpy as np
import sympy as sp

from .problem import REFUTED, UNDECIDED, Decision, ForallProblem

__all__ = ["sample_decide", "exact_value"]


def exact_value(expr: sp.Expr, variables: tuple[sp.Symbol, ...], point: list[sp.Rational]) -> sp.Expr:
    """Evaluate ``expr`` at a rational point exactly (trig values stay symbolic)."""
    return expr.subs(dict(zip(variables, point)))


def _sign_exact(value: sp.Expr) -> int:
    # 60 significant digits is far beyond what a double-precision violation needs to settle.
    v = sp.N(value, 60)
    return 1 if v > 0 else (-1 if v < 0 else 0)


def sample_decide(problem: ForallProblem, budget_s: float = 5.0, n_random: int = 20000,
                  seed: int = 0) -> Decision:
    t0 = time.perf_counter()
    vs = problem.variables
    lo = np.array([float(a) for a, _ in problem.box])
    hi = np.array([float(b) for _, b in problem.box])
    f = sp.lambdify(vs, problem.objective, "numpy")
    gs = [sp.lambdify(vs, g, "numpy") for g in problem.constraints]
    rng = np.random.default_rng(seed)
    corners = np.array(list(itertools.product(*zip(lo, hi)))) if len(vs) <= 12 else np.empty((0, len(vs)))
    pts = np.vstack([corners, lo + (hi - lo) * rng.random((n_random, len(vs)))])
    cols = [pts[:, i] for i in range(len(vs))]
    feas = np.ones(len(pts), dtype=bool)
    for g in gs:
        feas &= np.broadcast_to(np.asarray(g(*cols), dtype=float), feas.shape) <= 0
    vals = np.broadcast_to(np.asarray(f(*cols), dtype=float), feas.shape)
    vals = np.where(feas, vals, -np.inf)
    n_feas = int(feas.sum())
    best = int(np.argmax(vals)) if n_feas else None
    max_found = float(vals[best]) if best is not None else None
    if best is not None and max_found > 0:
        point = [sp.Rational(float(c)) for c in pts[best]]
        obj = exact_value(problem.objective, vs, point)
        in_set = all(_sign_exact(exact_value(g, vs, point)) <= 0 for g in problem.constraints)
        if in_set and _sign_exact(obj) > 0:
            return Decision(
                status=REFUTED, method="sampling",
                evidence={"kind": "counterexample", "method": "sampling",
                          "point": {str(v): str(p) for v, p in zip(vs, point)},
                          "inequality": f"{problem.objective} <= 0",
                          "lhs": float(sp.N(obj, 30)), "rhs": 0.0},
                max_found=max_found, undecided_fraction=0.0,
                elapsed_s=time.perf_counter() - t0)
    return Decision(
        status=UNDECIDED, method="sampling",
        evidence={"kind": "sampled", "method": "sampling", "samples": int(len(pts)),
                  "feasible_samples": n_feas, "max_found": max_found},
        max_found=max_found, undecided_fraction=1.0, elapsed_s=time.perf_counter() - t0,
        notes=("sampling cannot certify a for-all statement",))
