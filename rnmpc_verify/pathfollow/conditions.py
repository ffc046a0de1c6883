"""The conditions of the path-following formulation: the analogues of Theorems 1-3.

Let T be the terminal set of :mod:`.synthesis`, D = [-gamma, gamma] x {0} with gamma = dt w_bar
the heave step on xi = (e, psi), e_bar the cross-track corridor of the OCP (|e| <= e_bar), N the
horizon, r_i the tightening of |e| at prediction step i.

=====================================  ==========================================  ===========
id                                      statement                                    evidence
=====================================  ==========================================  ===========
pathfollow.terminal_ingredients         the certified claims of :mod:`.certificates`  certificates
pathfollow.recursive_feasibility        per leg: u_r in U, f(T) in T ~ D, |K xi| <=   certificates
                                        q_bar and |theta_l + psi| <= theta_bar on T,   + closed form
                                        T in X_{N-1}: e_ext <= e_bar - r_{N-1}
pathfollow.iss                          |e_k| <= e_bar for k >= 1, and Delta J <=       closed form
                                        -L + sigma: J decreases outside
                                        D_pf = {q_e e^2 + q_psi psi^2 <= sigma}
=====================================  ==========================================  ===========

Readings: ``structural`` uses the tightening this formulation's error map gives (r_i = i gamma:
the heave enters e additively and psi is exact, :func:`.dynamics.prediction_error_growth`);
``literal`` uses Remark 3's radii gamma (L_f^i - 1)/(L_f - 1) with L_f = 1 + u_bar dt.
Recursive feasibility follows [26]'s shifted candidate: the shifted plan from the measured state
differs from the old prediction by the same d in e at every step (the e-map does not depend on
e), so it meets X_i when the old plan met X_{i+1} = X_i shrunk by gamma, and its last state lies
in T ~ D plus d, inside T, where the terminal law keeps it admissible and maps it into T ~ D.
Obstacle keep-outs are not part of these conditions (they change with every sonar detection,
as for the paper's Theorem 2).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..certify import CERTIFIED, REFUTED, decide
from ..certify.checklist import exact_deg, legs_exact
from ..design import Design
from ..errors import SolverError
from ..settings import FAILS, HOLDS, INCONCLUSIVE
from ..theory.common import ReadingResult, check_reading
from .certificates import forall_problems, rational, sector_fact
from .synthesis import TerminalIngredients, partial_ingredients, stage_weights, synthesize

__all__ = [
    "Certified",
    "certify_terminal",
    "tightening",
    "recursive_feasibility",
    "iss",
    "leg_switch",
    "terminal_ingredients",
    "CONDITION_IDS",
]

CONDITION_IDS = (
    "pathfollow.terminal_ingredients",
    "pathfollow.recursive_feasibility",
    "pathfollow.iss",
    "pathfollow.leg_switch",
)
#: time budget per for-all claim [s] (the SOS certificates take under a second on an idle core;
#: decide gives the interval engine 60% first).
BUDGET_S = 5.0


@dataclass(frozen=True)
class Certified:
    """The ingredients and the decision on every claim (label -> (status, sup_bound, max_found,
    evidence))."""

    ingredients: TerminalIngredients
    claims: tuple[tuple[str, str, float | None, float | None, dict[str, Any]], ...]
    sector_fact_holds: bool
    blocking: str | None = None  # why a synthesis step found nothing (its claims stay undecided)

    def status(self, label: str) -> str:
        got = [c[1] for c in self.claims if c[0] == label]
        if not got:
            return INCONCLUSIVE
        if any(s == REFUTED for s in got):
            return REFUTED
        return CERTIFIED if all(s == CERTIFIED for s in got) else INCONCLUSIVE

    @property
    def decrease_certified(self) -> bool:
        """decrease_sector certified, T within the sector, and the sector fact proven."""
        return (
            self.status("decrease_sector") == CERTIFIED
            and self.status("sector") == CERTIFIED
            and self.sector_fact_holds
            and self.status("decrease") != REFUTED
        )


_CACHE: dict[str, Certified] = {}
_ID = ((1.0, 0.0), (0.0, 1.0))
_NONE = TerminalIngredients(0.0, (0.0, 0.0), _ID, _ID, 0.0, None, None, ())


def certify_terminal(design: Design, budget_s: float = BUDGET_S) -> Certified:
    """Synthesize (where the file leaves it) and certify every claim of :mod:`.certificates`."""
    key = repr(design.raw_toml)
    if key in _CACHE:
        return _CACHE[key]
    ti: TerminalIngredients | None
    blocking: str | None
    try:
        ti, blocking = synthesize(design), None
    except SolverError as exc:
        ti, blocking = partial_ingredients(design), str(exc)
        if ti is None:
            res = Certified(_NONE, (), False, blocking)
            _CACHE[key] = res
            return res
    raw = design.raw["limits"]
    probs = forall_problems(
        design, ti, legs_exact(design), exact_deg(raw["pitch_max_deg"]), exact_deg(raw["pitch_rate_max_deg"])
    )
    out = []
    for label, p in probs:
        if blocking is not None and label.startswith("decrease"):
            continue  # no terminal cost to certify
        d = decide(p, budget_s=budget_s)
        out.append((label, d.status, d.sup_bound, d.max_found, {"problem": p.name, **d.evidence}))
    fact = sector_fact(rational(ti.sector))
    res = Certified(ti, tuple(out), fact.holds, blocking)
    _CACHE[key] = res
    return res


def tightening(design: Design, reading: str) -> tuple[float, ...]:
    """r_i, i = 0..N: the |e| tightening at prediction step i (see the module's readings)."""
    check_reading(reading)
    g = design.limits.heave_max * design.mpc.dt
    n = design.mpc.horizon
    if reading == "structural":
        return tuple(i * g for i in range(n + 1))
    lf = 1 + design.limits.surge_max * design.mpc.dt
    return tuple(g * (lf**i - 1) / (lf - 1) for i in range(n + 1))


def corridor(design: Design, cert: Certified) -> float:
    """e_bar: the design's, or the smallest that holds T in X_{N-1} in the structural reading."""
    c = design.formulation.corridor
    return c if c is not None else cert.ingredients.extents[0] + tightening(design, "structural")[-2]


def _claims_json(cert: Certified, labels: tuple[str, ...]) -> list[dict[str, Any]]:
    return [
        {"claim": c[0], "status": c[1], "sup_bound": c[2], "max_found": c[3]}
        for c in cert.claims
        if c[0] in labels
    ]


def _refuted_evidence(cert: Certified, labels: tuple[str, ...]) -> dict[str, Any] | None:
    return next((c[4] for c in cert.claims if c[0] in labels and c[1] == REFUTED), None)


def terminal_ingredients(design: Design, reading: str) -> ReadingResult:
    """pathfollow.terminal_ingredients: every claim on the nonlinear map certified."""
    check_reading(reading)
    cert = certify_terminal(design)
    ti = cert.ingredients
    labels = ("invariance", "pitch_rate", "sector", "pitch", "decrease_sector")
    states = [cert.status(lb) for lb in labels]
    refuted = _refuted_evidence(cert, labels + ("decrease",))
    verdict = (
        FAILS
        if refuted is not None
        else HOLDS
        if all(s == CERTIFIED for s in states) and cert.decrease_certified and cert.blocking is None
        else INCONCLUSIVE
    )
    q_bar = design.limits.pitch_rate_max
    rate = next((c for c in cert.claims if c[0] == "pitch_rate"), None)
    q_max = (
        math.sqrt(max(0.0, q_bar**2 + rate[2]))
        if rate is not None and rate[1] == CERTIFIED and rate[2] is not None
        else None
    )
    values: dict[str, Any] = {
        "blocking": cert.blocking,
        "claims": _claims_json(cert, labels + ("decrease",)),
        "pitch_rate_max_deg_s": math.degrees(q_bar),
        "sector_fact_holds": cert.sector_fact_holds,
    }
    if cert.claims:
        e_ext, p_ext = ti.extents
        values.update(
            {
                "cruise_speed": ti.cruise_speed,
                "gain": list(ti.gain),
                "terminal_set": [list(r) for r in ti.terminal_set],
                "terminal_cost": [list(r) for r in ti.terminal_cost],
                "cross_track_extent": e_ext,
                "pitch_error_extent_deg": math.degrees(p_ext),
                "sector_deg": math.degrees(ti.sector),
                "synthesized": list(ti.synthesized),
                "sdp_lambda": ti.lam,
                "sdp_mu": ti.mu,
                "pitch_rate_certified_max_deg_s": None if q_max is None else math.degrees(q_max),
            }
        )
    values["margin_units"] = "deg/s of pitch rate left on T (certified)"
    if refuted is not None:  # exactly when verdict == FAILS
        evidence = refuted
    else:
        evidence = {
            "kind": "certificate" if verdict == HOLDS else "sampled",
            "method": "pathfollow",
            "certificates": [c[4] for c in cert.claims],
        }
    margin = math.degrees(q_bar - q_max) if verdict == HOLDS and q_max is not None else None
    return ReadingResult(verdict, values, margin, evidence)


def recursive_feasibility(design: Design, reading: str) -> ReadingResult:
    """pathfollow.recursive_feasibility, per leg (the pitch claims cover the extreme legs)."""
    cert = certify_terminal(design)
    ti = cert.ingredients
    r = tightening(design, reading)
    n = design.mpc.horizon
    e_bar = corridor(design, cert)
    e_ext = ti.extents[0]
    room = e_bar - r[n - 1] - e_ext  # T in X_{N-1}
    u_ok = design.limits.surge_min <= ti.cruise_speed <= design.limits.surge_max
    labels = ("invariance", "pitch_rate", "pitch", "sector")
    states = {lb: cert.status(lb) for lb in labels}
    legs = [math.degrees(t) for t in design.mission.reference_pitches()]
    values = {
        "legs_deg": legs,
        "corridor": e_bar,
        "tightening": list(r),
        "cross_track_extent": e_ext,
        "room_in_X_N_minus_1": room,
        "cruise_speed_in_U": u_ok,
        "claims": _claims_json(cert, labels),
        "margin_units": "m of corridor left around T",
    }
    if REFUTED in states.values() or not u_ok or (cert.claims and room < 0):
        verdict = FAILS
    elif cert.claims and all(s == CERTIFIED for s in states.values()):
        verdict = HOLDS
    else:
        verdict = INCONCLUSIVE
    values["blocking"] = cert.blocking
    refuted = _refuted_evidence(cert, labels)
    kind = "certificate" if verdict == HOLDS else ("closed_form" if verdict == FAILS else "sampled")
    evidence = (
        refuted
        if refuted is not None
        else {
            "kind": kind,
            "inequality": "e_ext + r_{N-1} <= e_bar",
            "lhs": e_ext + r[n - 1],
            "rhs": e_bar,
            "certificates": [c[4] for c in cert.claims if c[0] in labels],
        }
    )
    return ReadingResult(verdict, values, room if verdict != INCONCLUSIVE else None, evidence)


def iss(design: Design, reading: str) -> ReadingResult:
    """pathfollow.iss: |e_k| <= e_bar for k >= 1 under recursive feasibility, and the ISS-Lyapunov
    decrease Delta J <= -L + sigma (sigma -> 0 with gamma) with
    sigma = (N-1) q_e (2 e_bar gamma + gamma^2) + 2 gamma max_T |(P_V xi)_e| + (P_V)_ee gamma^2."""
    rf = recursive_feasibility(design, reading)
    cert = certify_terminal(design)
    ti = cert.ingredients
    q_e, _, _ = stage_weights(design)
    g = design.limits.heave_max * design.mpc.dt
    n = design.mpc.horizon
    e_bar = corridor(design, cert)
    pv = np.array(ti.terminal_cost)
    qt = np.linalg.inv(np.array(ti.terminal_set))
    support = float(math.sqrt(pv[0] @ qt @ pv[0]))  # max over T of |(P_V xi)_e|
    sigma = (n - 1) * q_e * (2 * e_bar * g + g * g) + 2 * g * support + pv[0, 0] * g * g
    e_d = math.sqrt(sigma / q_e)
    values = {
        "cross_track_bound": e_bar,
        "sigma": float(sigma),
        "decrease_region_cross_track": e_d,
        "decrease_region_inside_corridor": bool(e_d <= e_bar),
        "recursive_feasibility": rf.verdict,
        "decrease_certified": cert.decrease_certified,
        "margin_units": "m of corridor left around T (the bound |e| <= e_bar rests on it)",
    }
    ok = rf.verdict == HOLDS and cert.decrease_certified
    verdict = (
        HOLDS
        if ok
        else (FAILS if rf.verdict == FAILS or cert.status("decrease") == REFUTED else INCONCLUSIVE)
    )
    evidence = {
        "kind": "closed_form",
        "inequality": "|e_k| <= e_bar (k >= 1); Delta J <= -L + sigma",
        "lhs": e_d,
        "rhs": e_bar,
    }
    return ReadingResult(verdict, values, rf.margin if verdict == HOLDS else None, evidence)


#: time budget of the interval engine per leg-switch claim [s] (the claims take 1-10 s on an
#: idle core). They go to :func:`certify.interval.interval_decide` directly: no SOS form exists
#: for the plan's nested sin and Max/Min.
SWITCH_BUDGET_S = 30.0


def _switch_pair(
    design: Design, cert: Certified, j: int, e_bar: float, radii: tuple[float, ...]
) -> dict[str, Any]:
    from ..certify.interval import interval_decide
    from .legswitch import plan_switch, switch_problems

    th = design.mission.reference_pitches()
    out: dict[str, Any] = {"pair": [j, j + 1], "delta_deg": math.degrees(th[j + 1] - th[j])}
    if th[j + 1] == th[j]:
        return {**out, "status": CERTIFIED, "reason": "collinear legs: T is the same set"}
    ti = cert.ingredients
    plan = plan_switch(design, ti, j, e_bar, radii)
    if plan is None:
        return {
            **out,
            "status": INCONCLUSIVE,
            "switch_point": None,
            "reason": "no switching point where the saturated law's plan passes every sampled state",
        }
    raw = design.raw["limits"]
    claims = []
    for p in switch_problems(
        design, ti, plan, e_bar, radii, exact_deg(raw["pitch_max_deg"]), exact_deg(raw["pitch_rate_max_deg"])
    ):
        d = interval_decide(p, budget_s=SWITCH_BUDGET_S)
        claims.append({"claim": p.name, "status": d.status, "sup_bound": d.sup_bound, "evidence": d.evidence})
    status = (
        CERTIFIED
        if all(c["status"] == CERTIFIED for c in claims)
        else REFUTED
        if any(c["status"] == REFUTED for c in claims)
        else INCONCLUSIVE
    )
    return {**out, **plan.to_json(), "status": status, "claims": claims}


def leg_switch(design: Design, reading: str) -> ReadingResult:
    """pathfollow.leg_switch: for every consecutive pair, the switch at s >= s_sw meets only
    states from which leg l+1's OCP is feasible (:mod:`.legswitch`).

    A refuted claim refutes the candidate plan only, not the switch (another plan may exist):
    the verdict is then inconclusive. It fails outright, in closed form, when a tightened
    corridor e_bar - r_k (k < N) is empty: leg l+1's OCP then has no plan at all.
    """
    check_reading(reading)
    cert = certify_terminal(design)
    radii = tightening(design, reading)
    n = design.mpc.horizon
    e_bar = corridor(design, cert)
    empty = [k for k in range(1, n) if not (e_bar - radii[k] > 0)]
    values: dict[str, Any] = {
        "corridor": e_bar,
        "tightening": list(radii),
        "blocking": cert.blocking,
        "margin_units": "smallest certified room, normalised (1 - g/bound)",
    }
    if empty:
        values["empty_corridor_steps"] = empty
        k = empty[0]
        return ReadingResult(
            FAILS,
            values,
            e_bar - radii[k],
            {"kind": "closed_form", "inequality": f"e_bar - r_{k} > 0", "lhs": e_bar - radii[k], "rhs": 0.0},
        )
    if not cert.claims or cert.status("invariance") != CERTIFIED:
        values["reason"] = "the terminal set is not certified"
        return ReadingResult(INCONCLUSIVE, values, None, {"kind": "sampled", "method": "pathfollow"})
    pairs = [
        _switch_pair(design, cert, j, e_bar, radii)
        for j in range(len(design.mission.reference_pitches()) - 1)
    ]
    values["pairs"] = [
        {k: v for k, v in p.items() if k != "claims"}
        | {"claims": [{k: v for k, v in c.items() if k != "evidence"} for c in p.get("claims", [])]}
        for p in pairs
    ]
    ok = all(p["status"] == CERTIFIED for p in pairs)
    bounds = [c["sup_bound"] for p in pairs for c in p.get("claims", []) if c["sup_bound"] is not None]
    margin = -max(bounds) if ok and bounds else None
    evidence = {
        "kind": "certificate" if ok else "sampled",
        "method": "pathfollow.leg_switch",
        "certificates": [c["evidence"] for p in pairs for c in p.get("claims", [])],
    }
    return ReadingResult(HOLDS if ok else INCONCLUSIVE, values, margin, evidence)
