"""What a campaign's rows say, per controller and specification, with the distribution it holds for.

Let N denote the number of i.i.d. scenario rows of a controller (``source == "random"``), k the
number that violate a specification (robustness < 0, or no answer: an error row counts as a
violation), and 1 - beta the confidence.

* Clopper-Pearson (exact, one-sided): the upper bound p_u on P(violation) with
  P(Binomial(N, p_u) <= k) = beta, i.e. p_u = Beta^{-1}(1 - beta; k + 1, N - k) (p_u = 1 for k = N);
  for k = 0 it is 1 - beta^(1/N) (Clopper & Pearson, Biometrika 26, 1934).
* Scenario approach: the controller is fixed before the scenarios are drawn, so it is a solution
  with a single support constraint (d = 1 in the scenario approach's count). Campi & Garatti's
  bound (SIAM J. Optim. 19(3), 2008, Thm. 1, for k = 0; its sampling-and-discarding form, J. Optim.
  Theory Appl. 148, 2011, for k > 0) then reads: P^N{P(violation) > eps} <= C(k + d - 1, k)
  sum_{i=0}^{k + d - 1} C(N, i) eps^i (1 - eps)^(N - i) = sum_{i=0}^{k} C(N, i) eps^i (1 - eps)^(N - i),
  so with confidence 1 - beta, P(violation) <= eps where that tail equals beta. It is the same
  number as the one-sided Clopper-Pearson bound (computed here independently, by bisection); the
  statement is printed in the scenario approach's words, and for k = 0 with the sufficient sample
  size N >= ln(1/beta) / eps.

A specification a run does not exercise (robustness +inf: Lemma 1 for a controller with no plans)
is left out of that specification's N and said so.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

__all__ = [
    "clopper_pearson_upper",
    "scenario_epsilon",
    "SpecStatistics",
    "campaign_statistics",
    "DEFAULT_CONFIDENCE",
]

DEFAULT_CONFIDENCE = 0.95


def clopper_pearson_upper(k: int, n: int, confidence: float = DEFAULT_CONFIDENCE) -> float:
    """Exact one-sided upper confidence bound on a binomial proportion (k successes in n)."""
    from scipy.stats import beta as beta_dist

    if not (isinstance(n, int) and n >= 1 and isinstance(k, int) and 0 <= k <= n):
        raise ValueError(f"need integers 0 <= k <= n, n >= 1; got k={k!r}, n={n!r}")
    if not (0.0 < confidence < 1.0):
        raise ValueError(f"confidence must be in (0, 1); got {confidence!r}")
    if k == n:
        return 1.0
    return float(beta_dist.ppf(confidence, k + 1, n - k))


def scenario_epsilon(k: int, n: int, beta: float) -> float:
    """eps with sum_{i<=k} C(n,i) eps^i (1-eps)^(n-i) = beta (see the module doc),
    solved by bisection on the binomial cdf, independently of :func:`clopper_pearson_upper`."""
    from scipy.stats import binom

    if k >= n:
        return 1.0
    lo, hi = 0.0, 1.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if binom.cdf(k, n, mid) > beta:
            lo = mid
        else:
            hi = mid
    return hi


@dataclass(frozen=True)
class SpecStatistics:
    controller: str
    spec: str
    n: int  # i.i.d. rows that exercise the specification
    violations: int  # robustness < 0 or no answer
    no_answer: int  # error rows among the violations
    not_exercised: int  # rows with robustness +inf (left out of n)
    worst_robustness: float
    worst_row: int | None
    confidence: float
    cp_upper: float  # Clopper-Pearson one-sided upper bound on P(violation)
    scenario_eps: float
    statement: str
    distribution: str


def campaign_statistics(
    rows: Sequence[dict[str, Any]],
    specs: Sequence[str],
    distribution: str,
    confidence: float = DEFAULT_CONFIDENCE,
) -> tuple[SpecStatistics, ...]:
    """Per controller and specification, over the i.i.d. rows (falsifier rows are excluded)."""
    beta = 1.0 - confidence
    iid = [r for r in rows if r.get("source") == "random"]
    out = []
    for ctrl in sorted({r["controller"] for r in iid}):
        mine = [r for r in iid if r["controller"] == ctrl]
        for s in specs:
            vals = [(float(r[f"rob_{s}"]), int(r["row"])) for r in mine]
            used = [(v, k) for v, k in vals if not (math.isinf(v) and v > 0)]
            n = len(used)
            bad = sum(1 for v, _ in used if not (v >= 0))  # NaN (no answer) counts as a violation
            nan = sum(1 for v, _ in used if math.isnan(v))
            finite = [(v, k) for v, k in used if not math.isnan(v)]
            worst = min(finite) if finite else (math.nan, None)
            if n:
                cp = clopper_pearson_upper(bad, n, confidence)
                eps = scenario_epsilon(bad, n, beta)
                text = (
                    f"N = {n} i.i.d. scenarios, k = {bad} violation(s): with confidence "
                    f"{1 - beta:.3g}, P(violation) <= {eps:.4g} (scenario approach, a fixed controller)"
                )
                if bad == 0:
                    text += f"; N >= ln(1/beta)/eps holds for eps = {math.log(1 / beta) / n:.4g}"
            else:
                cp = eps = math.nan
                text = "not exercised by any run (no claim)"
            out.append(
                SpecStatistics(
                    ctrl,
                    s,
                    n,
                    bad,
                    nan,
                    len(vals) - n,
                    worst[0],
                    worst[1],
                    confidence,
                    cp,
                    eps,
                    text,
                    distribution,
                )
            )
    return tuple(out)
