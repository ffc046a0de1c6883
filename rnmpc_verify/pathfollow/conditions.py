"""The conditions of the path-following formulation: the analogues of Theorems 1-3.

Let T be the terminal set of :mod:`.synthesis`, D = [-gamma, gamma] x {0} with gamma = w_bar dt
+ u_bar q_bar dt^2 / 2 the vehicle's one-step error on xi = (e, psi) (the heave step plus the
sampled plant's held-input term, :func:`.dynamics.gamma`), e_bar the cross-track corridor of the
OCP (|e| <= e_bar), N the horizon, r_i the tightening of |e| at prediction step i.

=====================================  ==========================================  ===========
id                                      statement                                    evidence
=====================================  ==========================================  ===========
pathfollow.terminal_ingredients         the certified claims of :mod:`.certificates`  certificates
pathfollow.recursive_feasibility        per leg: u_r in U, f(T) in T ~ D, |K xi| <=   certificates
                                        q_bar and |theta_l + psi| <= theta_bar on T,   + closed form
                                        T in X_{N-1}: e_ext <= e_bar - r_{N-1}
pathfollow.iss                          |e_k| <= e_bar for k >= 1, and Delta J <=       closed form
                                        -L + sigma: J decreases outside               + certificates
                                        D_pf = {q_e e^2 + q_psi psi^2 <= sigma}
pathfollow.leg_switch                   every consecutive pair: the plan from T_l in   certificates
                                        the window [s_sw, s_sw + W] is feasible for    + closed form
                                        leg l+1 (:mod:`.legswitch`); the window ends
                                        before the arrival disc; the loop checks
                                        xi in T_l (:mod:`.switchrule`)
=====================================  ==========================================  ===========

Readings: ``structural`` uses the tightening this formulation's error map gives (r_i = i gamma:
the heave enters e additively and psi is exact, :func:`.dynamics.prediction_error_growth`, and
the vehicle's held-input flow adds at most u_bar q_bar dt^2 / 2 per step without breaking either
fact, :func:`.dynamics.sampled_structure`; so every claim here is about the continuous plant (2)
with zero-order-hold inputs, not only about the Euler model (4));
``literal`` uses Remark 3's radii gamma (L_f^i - 1)/(L_f - 1) with L_f = 1 + u_bar dt.
Recursive feasibility follows [26]'s shifted candidate: the shifted plan from the measured state
differs from the old prediction by the same d in e at every step (the e-map does not depend on
e), so it meets X_i when the old plan met X_{i+1} = X_i shrunk by gamma, and its last state lies
in T ~ D plus d, inside T, where the terminal law keeps it admissible and maps it into T ~ D.

Each condition is a for-all condition of the registry: :func:`problems` states its claims from
the design alone (the file's terminal ingredients, else the SDP's; the switching plans by seeded
sampling), the checklist decides them, and the function of the condition's name concludes from
the decided problems (``engines``: the aggregate evidence, one entry per problem). ``recheck``
rebuilds the same problems from the document's design, verifies each certificate, and concludes
again, so no path-following number is read from a document.

The sonar's obstacle keep-outs are not part of these conditions (they change with every
detection, as for the paper's Theorem 2). What keeps d_min is the cross-track bound together with
the chart: :mod:`.terrain` (``pathfollow.terrain_clearance``) checks that every position the legs
let the vehicle take, and every prediction, is far enough from the solid of ``[world]``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import sympy as sp

from ..certify.problem import CERTIFIED, REFUTED, ForallProblem, bound_only
from ..design import Design
from ..errors import SolverError
from ..settings import FAILS, HOLDS, INCONCLUSIVE
from ..theory.common import ReadingResult, check_reading
from ..theory.condition import ReadingContext, found_room, num
from ..theory.exact import exact_decimal, exact_deg, legs_exact
from ..theory.monotone import Monotone, Rate
from ..theory.units import MarginUnit
from .certificates import PSI, forall_problems, rational, sector_fact
from .condition import STRUCTURAL, SWITCH_BUDGET_S, SWITCH_TIGHTEN_WORK, PathFollowingCondition
from .dynamics import gamma, gamma_exact
from .synthesis import TerminalIngredients, partial_ingredients, stage_weights, synthesize

__all__ = [
    "Terminal",
    "terminal",
    "tightening",
    "corridor",
    "recursive_feasibility",
    "iss",
    "leg_switch",
    "terminal_ingredients",
    "TERMINAL_INGREDIENTS",
    "RECURSIVE_FEASIBILITY",
    "ISS",
    "LEG_SWITCH",
]


@dataclass(frozen=True)
class Terminal:
    """The terminal ingredients and their labelled problems (``blocking``: why a synthesis step
    found nothing; the claims it leaves out are not stated)."""

    ingredients: TerminalIngredients | None
    problems: tuple[tuple[str, ForallProblem], ...]
    blocking: str | None

    def of(self, *labels: str) -> list[ForallProblem]:
        return [p for lb, p in self.problems if lb in labels]


_CACHE: dict[str, Terminal] = {}
_SWITCH: dict[str, tuple[list[dict[str, Any]], list[ForallProblem]]] = {}
_SEEN: dict[Any, Any] = {}  # evaluate's decisions, by statement (identical ones decided once)


def _sector_problem(psi_s: sp.Rational) -> ForallProblem:
    fact = sector_fact(psi_s)
    return ForallProblem(
        name="pathfollow.sector_fact",
        variables=(PSI,),
        # a box of width 1e-9 from psi_s (a point box is not provably ordered in arb); the
        # claim on it includes psi = psi_s
        box=((psi_s, psi_s + sp.Rational(1, 10**9)),),
        objective=fact.sigma_s * PSI - sp.sin(PSI),
        constraints=(),
        description="sigma_s psi_s <= sin(psi_s): with sin(psi)/psi decreasing on (0, pi), "
        "(sin psi - sigma_s psi)(psi - sin psi) >= 0 on |psi| <= psi_s (the sector constraint)",
    )


def terminal(design: Design) -> Terminal:
    """The design's terminal ingredients (the file's, the rest synthesized) and their claims."""
    key = repr(design.raw_toml)
    if key in _CACHE:
        return _CACHE[key]
    ti: TerminalIngredients | None
    try:
        ti, blocking = synthesize(design), None
    except SolverError as exc:
        ti, blocking = partial_ingredients(design), str(exc)
    probs: list[tuple[str, ForallProblem]] = []
    if ti is not None:
        raw = design.raw["limits"]
        probs = [
            (lb, p)
            for lb, p in forall_problems(
                design,
                ti,
                legs_exact(design),
                exact_deg(raw["pitch_max_deg"]),
                exact_deg(raw["pitch_rate_max_deg"]),
            )
            if blocking is None or not lb.startswith("decrease")  # no terminal cost to certify
        ]
        if blocking is None:
            probs.append(("sector_fact", _sector_problem(rational(ti.sector))))
    res = Terminal(ti, tuple(probs), blocking)
    _CACHE[key] = res
    return res


_RF = ("invariance", "pitch_rate", "pitch", "sector")
_TI = (*_RF, "decrease_sector", "decrease", "sector_fact")
_ISS = (*_RF, "decrease_sector", "decrease", "sector_fact")


def _status(engines: dict[str, Any], t: Terminal, label: str) -> str:
    """The decided status of the labelled claims (all certified, any refuted, else undecided)."""
    names = {p.name for p in t.of(label)}
    got = [e["status"] for e in engines.get("problems", []) if e.get("name") in names]
    if not got:
        return INCONCLUSIVE
    if REFUTED in got:
        return REFUTED
    return CERTIFIED if all(x == CERTIFIED for x in got) else INCONCLUSIVE


def _entries(engines: dict[str, Any], t: Terminal, labels: tuple[str, ...]) -> list[dict[str, Any]]:
    lab = {p.name: lb for lb, p in t.problems if lb in labels}
    return [
        {
            "claim": lab[e["name"]],
            "status": e["status"],
            "sup_bound": e.get("sup_bound"),
            "max_found": e.get("max_found"),
        }
        for e in engines.get("problems", [])
        if e.get("name") in lab
    ]


def _decrease_certified(engines: dict[str, Any], t: Terminal) -> bool:
    """decrease_sector certified, T within the sector, the sector fact proven, decrease not refuted."""
    return (
        all(_status(engines, t, lb) == CERTIFIED for lb in ("decrease_sector", "sector", "sector_fact"))
        and _status(engines, t, "decrease") != REFUTED
    )


def _refuted(engines: dict[str, Any], t: Terminal, labels: tuple[str, ...]) -> bool:
    return any(_status(engines, t, lb) == REFUTED for lb in labels)


def tightening(design: Design, reading: str) -> tuple[float, ...]:
    """r_i, i = 0..N: the |e| tightening at prediction step i (see the module's readings)."""
    check_reading(reading)
    g = gamma(design)
    n = design.mpc.horizon
    if reading == "structural":
        return tuple(i * g for i in range(n + 1))
    lf = 1 + design.limits.surge_max * design.mpc.dt
    return tuple(g * (lf**i - 1) / (lf - 1) for i in range(n + 1))


def corridor(design: Design, ti: TerminalIngredients | None) -> float:
    """e_bar: the design's, or the smallest that holds T in X_{N-1} in the structural reading."""
    c = design.formulation.corridor
    if c is not None or ti is None:
        return float("nan") if c is None else c
    return ti.extents[0] + tightening(design, "structural")[-2]


def _ingredient_values(ti: TerminalIngredients) -> dict[str, Any]:
    e_ext, p_ext = ti.extents
    return {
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
    }


def terminal_ingredients(
    design: Design, reading: str, engines: dict[str, Any], margin: float | None = None
) -> ReadingResult:
    """pathfollow.terminal_ingredients: every claim on the nonlinear map certified (the nonlinear
    ``decrease`` itself is only searched for counterexamples: decrease_sector, sector and the
    sector fact imply it)."""
    check_reading(reading)
    t = terminal(design)
    labels = ("invariance", "pitch_rate", "sector", "pitch", "decrease_sector", "sector_fact")
    ok = all(_status(engines, t, lb) == CERTIFIED for lb in labels) and _decrease_certified(engines, t)
    refuted = _refuted(engines, t, ("invariance", "pitch_rate", "sector", "pitch", "decrease"))
    verdict = FAILS if refuted else HOLDS if ok and t.blocking is None else INCONCLUSIVE
    q_bar = design.limits.pitch_rate_max
    rate = [e for e in _entries(engines, t, ("pitch_rate",)) if e["status"] == CERTIFIED]
    q_max = None
    if rate and rate[0]["sup_bound"] is not None:
        q_max = math.sqrt(max(0.0, q_bar**2 + _num(rate[0]["sup_bound"])))
    values: dict[str, Any] = {
        "blocking": t.blocking,
        "claims": _entries(engines, t, _TI),
        "pitch_rate_max_deg_s": math.degrees(q_bar),
        "margin_units": "deg/s of pitch rate left on T (certified)",
    }
    if t.ingredients is not None:
        values.update(_ingredient_values(t.ingredients))
        values["pitch_rate_certified_max_deg_s"] = None if q_max is None else math.degrees(q_max)
    margin = math.degrees(q_bar - q_max) if verdict == HOLDS and q_max is not None else None
    if verdict == FAILS:  # a real counterexample on the nonlinear map
        margin = None
    # the pair's other end: the largest pitch rate the engines met on T (an upper bound on the room)
    seen = [e["max_found"] for e in _entries(engines, t, ("pitch_rate",)) if e["max_found"] is not None]
    found = None
    if margin is not None and seen:
        found = math.degrees(q_bar - math.sqrt(max(0.0, q_bar**2 + _num(max(seen)))))
    return ReadingResult(verdict, values, margin, engines, margin_found=found)


def _room(design: Design, t: Terminal, reading: str) -> tuple[float, float, tuple[float, ...]]:
    r = tightening(design, reading)
    e_bar = corridor(design, t.ingredients)
    e_ext = t.ingredients.extents[0] if t.ingredients is not None else float("nan")
    return e_bar - r[design.mpc.horizon - 1] - e_ext, e_bar, r


def recursive_feasibility(
    design: Design, reading: str, engines: dict[str, Any], margin: float | None = None
) -> ReadingResult:
    """pathfollow.recursive_feasibility, per leg (the pitch claims cover the extreme legs)."""
    t = terminal(design)
    room, e_bar, r = _room(design, t, reading)
    n = design.mpc.horizon
    u_r = t.ingredients.cruise_speed if t.ingredients is not None else float("nan")
    u_ok = bool(design.limits.surge_min <= u_r <= design.limits.surge_max)
    values = {
        "legs_deg": [math.degrees(x) for x in design.mission.reference_pitches()],
        "corridor": e_bar,
        "tightening": list(r),
        "cross_track_extent": e_bar - r[n - 1] - room,
        "room_in_X_N_minus_1": room,
        "cruise_speed_in_U": u_ok,
        "claims": _entries(engines, t, _RF),
        "blocking": t.blocking,
        "margin_units": "m of corridor left around T",
    }
    certified = t.ingredients is not None and all(_status(engines, t, lb) == CERTIFIED for lb in _RF)
    closed = {"inequality": "e_ext + r_{N-1} <= e_bar", "lhs": e_bar - room, "rhs": e_bar, "engines": engines}
    if _refuted(engines, t, _RF):
        return ReadingResult(FAILS, values, None, engines)
    if t.ingredients is not None and (not u_ok or room < 0):
        return ReadingResult(FAILS, values, room, {"kind": "closed_form", **closed})
    if certified:
        return ReadingResult(HOLDS, values, room, {"kind": "closed_form", **closed})
    return ReadingResult(INCONCLUSIVE, values, None, engines)


def iss(design: Design, reading: str, engines: dict[str, Any], margin: float | None = None) -> ReadingResult:
    """pathfollow.iss: |e_k| <= e_bar for k >= 1 under recursive feasibility, and the ISS-Lyapunov
    decrease Delta J <= -L + sigma (sigma -> 0 with gamma) with
    sigma = (N-1) q_e (2 e_bar gamma + gamma^2) + 2 gamma max_T |(P_V xi)_e| + (P_V)_ee gamma^2,
    gamma the vehicle's one-step error (:func:`.dynamics.gamma`, sampled plant included)."""
    t = terminal(design)
    rf = recursive_feasibility(design, reading, engines, margin)
    values: dict[str, Any] = {
        "recursive_feasibility": rf.verdict,
        "decrease_certified": _decrease_certified(engines, t),
        "blocking": t.blocking,
        "margin_units": "m of corridor left around T (the bound |e| <= e_bar rests on it)",
    }
    if t.ingredients is None:
        return ReadingResult(INCONCLUSIVE, values, None, engines)
    ti = t.ingredients
    q_e, _, _ = stage_weights(design)
    g = gamma(design)
    n = design.mpc.horizon
    e_bar = corridor(design, ti)
    pv = np.array(ti.terminal_cost)
    qt = np.linalg.inv(np.array(ti.terminal_set))
    support = float(math.sqrt(pv[0] @ qt @ pv[0]))  # max over T of |(P_V xi)_e|
    sigma = (n - 1) * q_e * (2 * e_bar * g + g * g) + 2 * g * support + pv[0, 0] * g * g
    e_d = math.sqrt(sigma / q_e)
    values.update(
        {
            "cross_track_bound": e_bar,
            "sigma": float(sigma),
            "decrease_region_cross_track": e_d,
            "decrease_region_inside_corridor": bool(e_d <= e_bar),
        }
    )
    if rf.verdict == HOLDS and values["decrease_certified"]:
        closed = {"inequality": "|e_k| <= e_bar (k >= 1); Delta J <= -L + sigma", "lhs": e_d, "rhs": e_bar}
        return ReadingResult(HOLDS, values, rf.margin, {"kind": "closed_form", **closed, "engines": engines})
    if rf.verdict == FAILS:
        return ReadingResult(FAILS, values, rf.margin, rf.evidence)
    if _status(engines, t, "decrease") == REFUTED:
        return ReadingResult(FAILS, values, None, engines)
    return ReadingResult(INCONCLUSIVE, values, None, engines)


def _switch(design: Design, reading: str) -> tuple[list[dict[str, Any]], list[ForallProblem]]:
    """(per pair: its plan or why there is none, the problems): the terminal set's invariance
    (the plan ends in it) and every pair's switch claims (:mod:`.legswitch`)."""
    from .legswitch import plan_switch, switch_problems

    key = repr(design.raw_toml) + reading
    if key in _SWITCH:
        return _SWITCH[key]
    t = terminal(design)
    radii = tightening(design, reading)
    e_bar = corridor(design, t.ingredients)
    n = design.mpc.horizon
    pairs: list[dict[str, Any]] = []
    probs: list[ForallProblem] = []
    th = design.mission.reference_pitches()
    empty = [k for k in range(1, n) if not (e_bar - radii[k] > 0)]
    if t.ingredients is not None and not empty and t.of("invariance"):
        probs += t.of("invariance")
        raw = design.raw["limits"]
        for j in range(len(th) - 1):
            info: dict[str, Any] = {"pair": [j, j + 1], "delta_deg": math.degrees(th[j + 1] - th[j])}
            if th[j + 1] == th[j]:
                pairs.append({**info, "reason": "collinear legs: T is the same set", "claims": []})
                continue
            plan = plan_switch(design, t.ingredients, j, e_bar, radii)
            if plan is None:
                pairs.append(
                    {
                        **info,
                        "reason": "no switching point where the saturated law's plan passes every "
                        "sampled state",
                        "claims": [],
                    }
                )
                continue
            r_d, g_w = design.mission.arrival_radius, design.limits.heave_max * design.mpc.dt
            if not _window_before_arrival(design, plan.s_sw):
                pairs.append(
                    {
                        **info,
                        **plan.to_json(),
                        "reason": f"the arrival radius R_d = {r_d:g} m reaches the switching window: "
                        f"s_sw + W + w_bar dt = {plan.s_sw + _window(design) + g_w:g} m is not "
                        f"below -R_d, so the loop's waypoint index may switch legs inside the window, "
                        "from a state the switching rule has not checked",
                        "claims": [],
                    }
                )
                continue
            ps = switch_problems(
                design,
                t.ingredients,
                plan,
                e_bar,
                radii,
                exact_deg(raw["pitch_max_deg"]),
                exact_deg(raw["pitch_rate_max_deg"]),
            )
            pairs.append({**info, **plan.to_json(), "claims": [p.name for p in ps]})
            probs += ps
    _SWITCH[key] = (pairs, probs)
    return pairs, probs


def _window(design: Design) -> float:
    """W = (u_bar + w_bar) dt: the most s advances in a control interval."""
    return (design.limits.surge_max + design.limits.heave_max) * design.mpc.dt


def _window_before_arrival(design: Design, s_sw: float) -> bool:
    """s_sw + W + w_bar dt < -R_d, exactly (the file's decimals; R_d the larger of its decimal and
    its float): a sample in the window [s_sw, s_sw + W] was preceded by an interval whose plant
    states all had s <= s_sw + W + w_bar dt (s_dot = u cos psi + w sin psi >= -w_bar for u >= 0 and
    |psi| < 90 deg, which |theta| <= theta_bar and theta_bar + |theta_l| < 90 deg give), so farther
    than R_d from the waypoint: the loop's waypoint index has not moved on, and only the switching
    rule decides inside the window."""
    from fractions import Fraction

    th = design.mission.reference_pitches()
    if not (design.limits.pitch_max + max(abs(x) for x in th) < math.pi / 2):
        return False

    lim, dt = design.limits, Fraction(repr(float(design.mpc.dt)))
    u, w = (Fraction(repr(float(v))) for v in (lim.surge_max, lim.heave_max))
    r_d = design.mission.arrival_radius
    r = max(Fraction(repr(float(r_d))), Fraction(float(r_d)))
    return Fraction(repr(float(s_sw))) + (u + w) * dt + w * dt < -r


def _num(x: Any) -> float:
    """A sup bound as a float (the document spells -inf as a string)."""
    return -math.inf if x == "-inf" else float(x)


def leg_switch(
    design: Design, reading: str, engines: dict[str, Any], margin: float | None = None
) -> ReadingResult:
    """pathfollow.leg_switch: for every consecutive pair, every state of T_l in the window
    [s_sw, s_sw + W] has a feasible plan of leg l+1's OCP (:mod:`.legswitch`), and the window ends
    before the loop's arrival disc. The switching rule (:mod:`.switchrule`) checks T_l and the
    window in the loop, so no switch rests on an assumed state: from any other state it switches
    only onto a checked plan of leg l+1, and past the window it says the switch is unproved.

    A refuted claim refutes the candidate plan only, not the switch (another plan may exist):
    the verdict is then inconclusive. It fails outright, in closed form, when a tightened
    corridor e_bar - r_k (k < N) is empty: leg l+1's OCP then has no plan at all.
    """
    check_reading(reading)
    t = terminal(design)
    radii = tightening(design, reading)
    n = design.mpc.horizon
    e_bar = corridor(design, t.ingredients)
    empty = [k for k in range(1, n) if not (e_bar - radii[k] > 0)]
    values: dict[str, Any] = {
        "corridor": e_bar,
        "tightening": list(radii),
        "blocking": t.blocking,
        "margin_units": "smallest certified room, normalised (1 - g/bound)",
        "switch_rule": "in [s_sw, s_sw + W]: from xi in T_l (checked in the loop, arb) by these claims, "
        "else onto a checked plan of leg l+1, else stay on leg l; past the window: leg_switch_unproved",
        "window_width": _window(design),
    }
    if empty:
        values["empty_corridor_steps"] = empty
        k = empty[0]
        closed = {"inequality": f"e_bar - r_{k} > 0", "lhs": e_bar - radii[k], "rhs": 0.0, "engines": engines}
        return ReadingResult(FAILS, values, e_bar - radii[k], {"kind": "closed_form", **closed})
    pairs, _ = _switch(design, reading)
    status = {e["name"]: e["status"] for e in engines.get("problems", [])}
    inv = t.of("invariance")
    if not inv or status.get(inv[0].name) != CERTIFIED:
        values["reason"] = "the terminal set's invariance is not certified"
    out = []
    for p in pairs:
        st = [status.get(c, INCONCLUSIVE) for c in p["claims"]]
        ok = p.get("reason", "").startswith("collinear") or (bool(st) and all(x == CERTIFIED for x in st))
        verdict = CERTIFIED if ok else REFUTED if REFUTED in st else INCONCLUSIVE
        out.append({**{k: v for k, v in p.items() if k != "claims"}, "status": verdict, "claims": len(st)})
    values["pairs"] = out
    if "reason" not in values and all(p["status"] == CERTIFIED for p in out):
        # the smallest normalised room over the switch claims (their certified sup bounds)
        names = {c for p in pairs for c in p["claims"]}
        sups = [_num(e.get("sup_bound")) for e in engines.get("problems", []) if e["name"] in names]
        room = -max(sups) if sups and math.isfinite(max(sups)) else None
        found = found_room(engines, names) if room is not None else None
        return ReadingResult(HOLDS, values, room, engines, margin_found=found)
    return ReadingResult(INCONCLUSIVE, values, None, engines)


def _exact_tightening(design: Design, reading: str) -> list[sp.Expr]:
    g = gamma_exact(design)
    n = design.mpc.horizon
    if reading == "structural":
        return [i * g for i in range(n + 1)]
    lf = 1 + rational(design.limits.surge_max) * rational(design.mpc.dt)
    return [g * (lf**i - 1) / (lf - 1) for i in range(n + 1)]


def _corridor_terms(design: Design, reading: str) -> tuple[Any, list[sp.Expr], Any]:
    """(e_ext = sqrt((P_T^-1)_ee) exactly or None without T, the exact tightening, e_bar exactly
    or None): what the exact margins of the corridor are built from (e_bar the design's, else
    e_ext + r_{N-1})."""
    ti = terminal(design).ingredients
    r = _exact_tightening(design, reading)
    c_raw = design.formulation.corridor
    if ti is None:
        return None, r, None if c_raw is None else rational(c_raw)
    (a, b), (_, c) = ((rational(v) for v in row) for row in ti.terminal_set)
    e_ext = sp.sqrt(c / (a * c - b**2))
    e_bar = e_ext + r[design.mpc.horizon - 1] if c_raw is None else rational(c_raw)
    return e_ext, r, e_bar


def _corridor_margins(design: Design, reading: str) -> list[Any] | None:
    """Recursive feasibility's and ISS's closed form as exact terms, for the kernel to settle in
    arb: e_bar - r_{N-1} - e_ext >= 0 and u_min <= u_r <= u_bar (e_ext = sqrt((P_T^-1)_ee) of
    the rational P_T the certificates use); None where no T exists."""
    from ..theory.exact_terms import Margin

    ti = terminal(design).ingredients
    e_ext, r, e_bar = _corridor_terms(design, reading)
    if ti is None:
        return None
    n = design.mpc.horizon
    u_r = rational(ti.cruise_speed)
    return [
        Margin(e_bar - r[n - 1] - e_ext, label="e_bar - r_{N-1} - e_ext"),
        Margin(u_r - rational(design.limits.surge_min), label="u_r - u_min"),
        Margin(rational(design.limits.surge_max) - u_r, label="u_bar - u_r"),
    ]


def _switch_margins(design: Design, reading: str) -> list[Any] | None:
    """The leg switch's closed form (it fails on an empty tightened corridor) as exact terms:
    e_bar - r_k > 0 for 1 <= k < N; None where e_bar is not known (no T and no file value)."""
    from ..theory.exact_terms import Margin

    _, r, e_bar = _corridor_terms(design, reading)
    if e_bar is None:
        return None
    return [Margin(e_bar - r[k], strict=True, label=f"e_bar - r_{k}") for k in range(1, design.mpc.horizon)]


def file_ingredients(design: Design) -> str | None:
    """Why the terminal ingredients move with w_bar (an SDP synthesises one of them from gamma),
    or None: the file gives K, P_T and P_V."""
    fm = design.formulation
    missing = [
        k
        for k, v in (
            ("gain", fm.gain),
            ("terminal_set", fm.terminal_set),
            ("terminal_cost", fm.terminal_cost),
        )
        if v is None
    ]
    if missing:
        return f"[formulation] has no {', '.join(missing)}: the SDP that synthesises it reads w_bar"
    return None


def file_corridor(design: Design) -> str | None:
    """:func:`file_ingredients`, and the corridor e_bar the file's (else e_ext + r_{N-1})."""
    why = file_ingredients(design)
    if why is None and design.formulation.corridor is None:
        why = "[formulation] has no corridor: e_bar = e_ext + r_{N-1} moves with w_bar"
    return why


def gamma_rate(design: Design, w: sp.Symbol) -> Rate:
    """gamma = w_bar dt + u_bar q_bar dt^2 / 2 (:func:`.dynamics.step_error_expr`) with every value
    but w_bar the file's, exactly."""
    from .. import model
    from ..theory.common import Q_MAX, U_MAX, W_MAX
    from ..theory.exact import exact_decimal
    from .dynamics import step_error_expr

    raw = design.raw["limits"]
    env = {
        U_MAX: exact_decimal(raw["surge_max"]),
        Q_MAX: exact_deg(raw["pitch_rate_max_deg"]),
        model.DT_SYM: exact_decimal(design.raw["mpc"]["dt"]),
    }
    return Rate("gamma", step_error_expr().subs(env).subs(W_MAX, w))


def window_rate(design: Design, w: sp.Symbol) -> Rate:
    """W = (u_bar + w_bar) dt, the switching window."""
    from ..theory.exact import exact_decimal

    u, dt = exact_decimal(design.limits.surge_max), exact_decimal(design.mpc.dt)
    return Rate("W = (u_bar + w_bar) dt", (u + w) * dt)


#: what the terminal claims' argument over a box of w_bar is (every path-following condition
#: that rests on T repeats it)
_T_ARGUMENT = (
    "K, P_T and P_V are the file's (no SDP reads w_bar), so of the claims on T only the robust "
    "invariance reads w_bar: xi in T, |d| <= gamma => xi+ in T, a for-all over d in [-gamma, gamma] "
    "whose objective is free of w_bar; a larger gamma only adds values of d, so the claim at the "
    "larger gamma implies it at the smaller (the claims' gamma is the rate rounded up at 1e-12, a "
    "monotone rounding); the rate, pitch, sector, decrease and sector-fact claims do not read w_bar"
)

_T_MONOTONE = Monotone(
    "limits.heave_max",
    _T_ARGUMENT,
    lambda design, w: (gamma_rate(design, w),),
    applies=file_ingredients,
)

_RF_MONOTONE = Monotone(
    "limits.heave_max",
    _T_ARGUMENT + "; the closed form u_min <= u_r <= u_bar is free of w_bar, and "
    "e_bar - r_{N-1} - e_ext >= 0 has e_bar and e_ext the file's and r_{N-1} = (N-1) gamma "
    "(structural), which a larger gamma only lowers",
    lambda design, w: (gamma_rate(design, w),),
    applies=file_corridor,
)

_ISS_MONOTONE = Monotone(
    "limits.heave_max",
    "its verdict is proved from recursive feasibility's closed form and claims (whose argument "
    "this repeats: " + _T_ARGUMENT + "; e_bar - (N-1) gamma - e_ext only falls as gamma grows) "
    "and the decrease claims on T (free of w_bar); where they hold at the larger w_bar they hold "
    "at the smaller, and the bound |e_k| <= e_bar, Delta J <= -L + sigma(gamma) follows there "
    "with that value's own sigma",
    lambda design, w: (gamma_rate(design, w),),
    applies=file_corridor,
)

_SWITCH_MONOTONE = Monotone(
    "limits.heave_max",
    "with the switching points s_sw and the plans' modes held at those chosen at the box's upper "
    "end, every claim of a plan at a smaller w_bar is implied by the one at the larger: the states "
    "are xi in T_l (free of w_bar) at s = s_sw + sigma W, sigma in [0, 1], so a smaller window W "
    "only drops states; the plan's trajectory is free of w_bar; the corridor rows |e'_k| <= "
    "e_bar - r_k get room as r_k = k gamma falls; the entry xi'_m + (+-gamma, 0) in T at the larger "
    "gamma puts the segment between them in T (T is convex), so any smaller gamma; the rate and "
    "pitch rows are free of w_bar; the window before the arrival disc, s_sw + W + w_bar dt < -R_d, "
    "only gains room; the empty-corridor closed form e_bar - r_k > 0 only gains room; the "
    "invariance claim is terminal_ingredients': " + _T_ARGUMENT,
    lambda design, w: (
        gamma_rate(design, w),
        window_rate(design, w),
        Rate("W + w_bar dt", window_rate(design, w).expr + w * exact_decimal(design.mpc.dt)),
    ),
    applies=file_corridor,
    fixed="the switching points s_sw and plan modes of every pair, as chosen at the box's upper end",
)


@dataclass(frozen=True)
class TerminalIngredientsCondition(PathFollowingCondition):
    """pathfollow.terminal_ingredients: the certified claims of :mod:`.certificates`."""

    def problems(self, ctx: ReadingContext) -> list[ForallProblem]:
        check_reading(ctx.reading)
        return terminal(ctx.design).of(*_TI)

    def judge(
        self, design: Design, reading: str, engines: dict[str, Any], margin: float | None
    ) -> ReadingResult:
        return terminal_ingredients(design, reading, engines, margin)


@dataclass(frozen=True)
class RecursiveFeasibilityCondition(PathFollowingCondition):
    """pathfollow.recursive_feasibility: the claims on T and the corridor's closed form."""

    def problems(self, ctx: ReadingContext) -> list[ForallProblem]:
        check_reading(ctx.reading)
        return terminal(ctx.design).of(*_RF)

    def judge(
        self, design: Design, reading: str, engines: dict[str, Any], margin: float | None
    ) -> ReadingResult:
        return recursive_feasibility(design, reading, engines, margin)

    def exact_margins(self, ctx: ReadingContext) -> list[Any] | None:
        return _corridor_margins(ctx.design, ctx.reading)


@dataclass(frozen=True)
class IssCondition(PathFollowingCondition):
    """pathfollow.iss: the cross-track bound and the ISS-Lyapunov decrease."""

    def problems(self, ctx: ReadingContext) -> list[ForallProblem]:
        check_reading(ctx.reading)
        return terminal(ctx.design).of(*_ISS)

    def judge(
        self, design: Design, reading: str, engines: dict[str, Any], margin: float | None
    ) -> ReadingResult:
        return iss(design, reading, engines, margin)

    def summary(self, result: ReadingResult) -> str:
        """The base summary and what the decrease says about e: L >= q_e e^2, so J decreases
        wherever |e| > sqrt(sigma / q_e). Where that radius is past e_bar the decrease proves no
        approach to the path inside the corridor, and the headline says so (a reader of "holds"
        would take ISS for convergence); the cross-track bound is feasibility's either way."""
        text = super().summary(result)
        v: dict[str, Any] = result.values
        e_d, e_bar = v.get("decrease_region_cross_track"), v.get("cross_track_bound")
        if result.verdict != HOLDS or not isinstance(e_d, float) or not isinstance(e_bar, float):
            return text
        if e_d > e_bar:
            return (
                f"{text}; the decrease Delta J <= -L + sigma proves J falls only where |e| > {num(e_d)} m, "
                f"outside e_bar = {num(e_bar)} m: no approach to the path inside the corridor is proved"
            )
        return f"{text}; J falls wherever |e| > {num(e_d)} m (inside e_bar = {num(e_bar)} m)"

    def exact_margins(self, ctx: ReadingContext) -> list[Any] | None:
        return _corridor_margins(ctx.design, ctx.reading)


@dataclass(frozen=True)
class LegSwitchCondition(PathFollowingCondition):
    """pathfollow.leg_switch: every pair's switch claims (:mod:`.legswitch`)."""

    def problems(self, ctx: ReadingContext) -> list[ForallProblem]:
        check_reading(ctx.reading)
        return _switch(ctx.design, ctx.reading)[1]

    def judge(
        self, design: Design, reading: str, engines: dict[str, Any], margin: float | None
    ) -> ReadingResult:
        return leg_switch(design, reading, engines, margin)

    def exact_margins(self, ctx: ReadingContext) -> list[Any] | None:
        return _switch_margins(ctx.design, ctx.reading)

    def unit(self, ctx: ReadingContext, result: ReadingResult) -> MarginUnit | None:
        # an empty tightened corridor fails in closed form, by e_bar - r_k in metres
        if result.evidence.get("kind") == "closed_form":
            return MarginUnit("m", "e_bar - r_k: the tightened corridor at the first empty step k")
        return self.margin_unit

    def summary(self, result: ReadingResult) -> str:
        """The base summary; where the certified room is below PAIR_AGREES of the room found
        (the pair does not agree within 10 %), the room is said to be a bound only, with why
        the tightening (certify.interval.raise_room) stopped short."""
        text = super().summary(result)
        m, f = result.margin, result.margin_found
        if result.verdict != HOLDS or m is None or not bound_only(m, f):
            return text
        t = result.evidence.get("tightening")
        t = t if isinstance(t, dict) else {}
        why = {
            "work": f"its tightening spent its {t.get('work')} cells",
            "leaves": "a tightened certificate reached its leaf limit",
            "recheck": "the tightened certificates reached the re-check work they may add",
            "depth": "a cell reached the bisection depth unsettled",
            "wall": "the tightening hit the wall-clock guard",
            "untightenable": "a claim was not proved by interval search",
        }.get(str(t.get("stopped")), "no tightening ran")
        return f"{text}: the room is >= {num(m)} (found {num(f)}; not within 10 %: {why})"


TERMINAL_INGREDIENTS = TerminalIngredientsCondition(
    "pathfollow.terminal_ingredients",
    "Terminal set, law and cost on the nonlinear error map",
    "path following (analogue of (17), (19), Theorem 1)",
    "T = {xi^T P_T xi <= 1} robustly invariant under |w| <= w_bar, |K xi| <= q_bar, "
    "|theta_l + psi| <= theta_bar on every leg, V(xi+) - V(xi) + L <= 0 on T",
    tighten=("pathfollow.pitch_rate",),
    monotone=(_T_MONOTONE,),
    margin_unit=MarginUnit(
        "deg/s",
        "pitch rate left on T: q_bar - the certified max |K xi| over T",
        ("values.pitch_rate_max_deg_s", "values.pitch_rate_certified_max_deg_s"),
    ),
)

RECURSIVE_FEASIBILITY = RecursiveFeasibilityCondition(
    "pathfollow.recursive_feasibility",
    "Recursive feasibility on every leg",
    "path following (analogue of Theorem 2, (34))",
    "u_r in U, f(T) in T ~ D, T inside the tightened X_{N-1}: e_ext + r_{N-1} <= e_bar",
    depends_on=(TERMINAL_INGREDIENTS.id,),
    readings=STRUCTURAL,
    monotone=(_RF_MONOTONE,),
    margin_unit=MarginUnit(
        "m",
        "cross-track corridor left around T: e_bar - e_ext - r_{N-1}",
        ("evidence.rhs", "evidence.lhs"),
    ),
)

ISS = IssCondition(
    "pathfollow.iss",
    "ISS of (e, psi) with a cross-track bound",
    "path following (analogue of Theorem 3, (35))",
    "|e_k| <= e_bar for k >= 1 and Delta J <= -L + sigma(gamma)",
    depends_on=(RECURSIVE_FEASIBILITY.id,),
    readings=STRUCTURAL,
    monotone=(_ISS_MONOTONE,),
    margin_unit=MarginUnit(
        "m",
        "cross-track corridor left around T (the bound |e| <= e_bar rests on it): e_bar - e_ext - r_{N-1}",
    ),
)

LEG_SWITCH = LegSwitchCondition(
    "pathfollow.leg_switch",
    "Leg switch for every consecutive pair",
    "path following (switch of legs, Eq. (1))",
    "from every state of T_l in the switching window [s_sw, s_sw + W] of leg l, leg l+1's OCP "
    "has a feasible plan, and the window ends before the loop's arrival disc; the switching "
    "rule checks xi in T_l in the loop, and from any other state switches only onto a checked "
    "plan of leg l+1 (past the window: reported leg_switch_unproved, outside this guarantee)",
    depends_on=(RECURSIVE_FEASIBILITY.id,),
    readings=STRUCTURAL,
    problem_budget_s=SWITCH_BUDGET_S,
    monotone=(_SWITCH_MONOTONE,),
    margin_unit=MarginUnit(
        "1", "least certified room over the switch claims, each normalised by its bound (1 - g/bound)"
    ),
    # the least certified room over the switch claims, raised within SWITCH_TIGHTEN_WORK cells
    tighten=("pathfollow.leg_switch[",),
    tighten_work=SWITCH_TIGHTEN_WORK,
)
