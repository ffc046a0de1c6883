"""Benchmark of the certificate engines (a script that prints figures; never a timed test).

1. Every for-all condition of the preset, both readings, through ``certify.decide``: verdict
   counts and total wall time (target: within 20 s on a 2-core machine).
2. Interval evaluation throughput, in boxes per second, of the terminal-decrease expression
   (Assumption 3 / Eq. 20): python-flint arb (the engine's backend) against mpmath's interval
   arithmetic (mpmath.iv), compiled from the same sympy expression, measured in the same run.

Usage: python benchmarks/bench_certify.py [--budget SECONDS] [--boxes N]
"""

from __future__ import annotations

import argparse
import json
import random
import time
from collections import Counter
from fractions import Fraction

from _measure import load_average
from flint import arb


def bench_conditions(budget: float) -> float:
    from rnmpc_verify.certify import decide
    from rnmpc_verify.certify.checklist import forall_problems
    from rnmpc_verify.design import load_preset

    design = load_preset()
    t0, c0 = time.perf_counter(), time.process_time()
    counts: Counter[tuple[str, str]] = Counter()
    slow = []
    docs = []
    for reading in ("literal", "structural"):
        for cid, problem in forall_problems(design, reading):
            d = decide(problem, budget_s=budget)
            counts[(reading, d.status)] += 1
            slow.append((d.elapsed_s, problem.name, d.status, d.undecided_fraction))
            docs.append(d.evidence)
    total, total_cpu = time.perf_counter() - t0, time.process_time() - c0
    from rnmpc_verify.certify.evidence import recheck_tree

    t1, c1 = time.perf_counter(), time.process_time()
    results = recheck_tree(json.loads(json.dumps(docs)))
    t_re, c_re = time.perf_counter() - t1, time.process_time() - c1
    size = len(json.dumps(docs))
    print(f"[conditions] budget {budget:g} s per condition; total {total_cpu:.2f} s CPU, {total:.2f} s wall "
          f"(target 20 s); {load_average()}")
    for (reading, status), n in sorted(counts.items()):
        print(f"  {reading:<10} {status:<12} {n}")
    print(f"  re-check of the {sum(r.status == 'verified' for r in results)} certificates and "
          f"counterexamples from JSON ({size / 1e3:.0f} kB): {c_re:.2f} s CPU, {t_re:.2f} s wall, "
          f"{sum(not r.ok for r in results)} failed")
    print("  slowest:")
    for el, name, status, und in sorted(slow, reverse=True)[:6]:
        print(f"    {el:6.2f} s  {status:<12} undecided {und:.2e}  {name}")
    return total


def bench_throughput(n_boxes: int) -> None:
    import sympy as sp

    from rnmpc_verify.certify._expr import compile_interval
    from rnmpc_verify.certify.checklist import forall_problems
    from rnmpc_verify.design import load_preset

    problem = next(p for cid, p in forall_problems(load_preset(), "structural")
                   if cid == "assumption3.terminal_decrease")
    vs, obj = problem.variables, problem.objective
    lo = [float(sp.N(a)) for a, _ in problem.box]
    hi = [float(sp.N(b)) for _, b in problem.box]
    rng = random.Random(0)
    boxes = []
    for _ in range(n_boxes):
        box = []
        for a, b in zip(lo, hi):
            u, w = sorted((rng.uniform(a, b), rng.uniform(a, b)))
            box.append((Fraction(u), Fraction(w)))
        boxes.append(box)
    f_arb = compile_interval([obj], vs, "arb")
    f_iv = compile_interval([obj], vs, "mpmath_iv")
    import mpmath

    arb_in = [[arb(float(a)).union(arb(float(b))) for a, b in box] for box in boxes]
    iv_in = [[mpmath.iv.mpf([float(a), float(b)]) for a, b in box] for box in boxes]
    t = time.process_time()
    ra = [f_arb(*x)[0] for x in arb_in]
    t_arb = time.process_time() - t
    t = time.process_time()
    ri = [f_iv(*x)[0] for x in iv_in]
    t_iv = time.process_time() - t
    from rnmpc_verify.certify._expr import EP

    f_ep = compile_interval([obj], vs, "endpoint")
    ep_in = [[EP(a.lower(), a.upper()) for a in x] for x in arb_in]
    t = time.process_time()
    for x in ep_in:
        f_ep(*x)
    t_ep = time.process_time() - t
    # the two enclosures must overlap (both contain the true range)
    agree = sum(1 for a, i in zip(ra, ri) if float(a.lower()) <= float(i.b) and float(i.a) <= float(a.upper()))
    print(f"[throughput] {problem.name}: {len(boxes)} random boxes, {sp.count_ops(obj)} operations "
          f"(boxes per CPU second; {load_average()})")
    print(f"  arb (python-flint) : {len(boxes) / t_arb:10.0f} boxes/s")
    print(f"  mpmath.iv          : {len(boxes) / t_iv:10.0f} boxes/s")
    print(f"  ratio arb / mpmath : {t_iv / t_arb:10.1f} x   (enclosures overlap on {agree}/{len(boxes)})")
    print(f"  endpoint fallback  : {len(boxes) / t_ep:10.0f} boxes/s (arb endpoints, used on unsettled cells)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--budget", type=float, default=0.4, help="seconds per for-all condition")
    ap.add_argument("--boxes", type=int, default=20000, help="boxes for the throughput figure")
    args = ap.parse_args()
    bench_conditions(args.budget)
    bench_throughput(args.boxes)


if __name__ == "__main__":
    main()
