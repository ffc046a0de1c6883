"""The checklist: every condition of the paper for a design, in each reading, with its verdict.

Closed-form conditions are computed by the theory modules; every for-all statement over a set is
stated as a :class:`ForallProblem` (:func:`forall_problems`) and decided only through
:func:`rnmpc_verify.certify.decide`, whose evidence is embedded verbatim.

Conditions (stable ids of DESIGN.md), in dependency order:

================================  ==========================  ==================================
id                                 equation                    decided by
================================  ==========================  ==================================
property1.lipschitz                (7)                         for-all over X x X x U
lemma1.prediction_error            (8)                         closed form (:mod:`theory.lemma1`)
remark3.tightened_sets             Remark 3, (9d), (13), (32)  closed form (:mod:`theory.remark3`)
lemma2.cost_bounds                 (15), (16)                  closed form (:mod:`theory.lemma2`)
eq21.terminal_gains                (21)                        closed form (:mod:`theory.eq21`)
assumption3.terminal_decrease      (17), (20)                  for-all over Phi
theorem1.terminal_invariance       Theorem 1, (22), (23)       for-all over Phi and (22)
assumption2.terminal_region        Assumption 2, [26]          for-all: Phi in X, Phi in X_{N-1}
terminal.input_admissible          (14), (19)                  for-all: kappa(Phi) in U
eq23.terminal_level                (23)                        closed form (:mod:`theory.eq23`)
eq33.horizon                       (33)                        closed form (:mod:`theory.eq33`)
theorem2.recursive_feasibility     (34)                        closed form (:mod:`theory.theorem2`)
theorem3.iss_region                (35)                        closed form (:mod:`theory.theorem3`)
================================  ==========================  ==================================
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any, Callable

import sympy as sp

from .. import model
from ..design import Design
from ..settings import FAILS, HOLDS, INCONCLUSIVE, READINGS
from . import decide
from .problem import CERTIFIED, REFUTED, Decision, ForallProblem

__all__ = ["forall_problems", "FORALL_IDS", "legs_exact", "exact_deg"]

FORALL_IDS = ("property1.lipschitz", "assumption3.terminal_decrease",
              "theorem1.terminal_invariance", "assumption2.terminal_region",
              "terminal.input_admissible")


def exact_deg(deg: float) -> sp.Expr:
    """A file angle in degrees as an exact radian value (45.0 -> pi/4)."""
    return sp.Rational(repr(float(deg))) * sp.pi / 180


def _q(v: float) -> sp.Rational:
    """A decimal file value as the exact rational it denotes (0.06 -> 3/50)."""
    return sp.Rational(repr(float(v)))


def legs_exact(design: Design) -> tuple[sp.Expr, ...]:
    """theta_l of Eq. (1) for each leg, exactly, deduplicated in order."""
    raw = design.raw["mission"]
    pts = [raw["start"][:2], *raw["waypoints"]]
    out: list[sp.Expr] = []
    for (x0, z0), (x1, z1) in zip(pts, pts[1:]):
        th = -sp.atan((_q(z1) - _q(z0)) / (_q(x1) - _q(x0)))
        if th not in out:
            out.append(th)
    return tuple(out)


def _matrix_exact(m: tuple[tuple[float, ...], ...]) -> sp.Matrix:
    return sp.Matrix([[_q(v) for v in row] for row in m])


def forall_problems(design: Design, reading: str) -> list[tuple[str, ForallProblem]]:
    """(condition id, problem) for every for-all condition of the reading (see module table).

    Variables of the terminal problems are the errors e = (e_x, e_z, e_theta) = x - x_l; one
    problem per distinct leg pitch theta_l where the statement depends on it. Box bounds are
    exact (decimal file values as rationals, angles as multiples of pi); eps and eps_f are those
    of :func:`theory.eq23.terminal_parameters` (the design's, the chosen, or the fallback).
    """
    from ..theory import eq20, property1, theorem1
    from ..theory.common import check_reading
    from ..theory.eq23 import terminal_parameters
    from ..theory.lemma1 import tightening_radii

    check_reading(reading)
    raw = design.raw
    dt = _q(design.mpc.dt)
    th_bar = exact_deg(raw["limits"]["pitch_max_deg"])
    th_t = exact_deg(raw["terminal"]["pitch_max_deg"])
    q_bar = exact_deg(raw["limits"]["pitch_rate_max_deg"])
    u_bar, u_min = _q(design.limits.surge_max), _q(design.limits.surge_min)
    k1, k2 = _q(design.terminal.k1), _q(design.terminal.k2)
    out: list[tuple[str, ForallProblem]] = []

    # Property 1 over X x X x U (the position part of X only enters through differences).
    # Property 1 in its mean-value form on the box hull of X x U (see property1).
    lf = property1.lipschitz_exact(design, reading)
    vs, obj, unit = property1.jacobian_objective(lf)
    one = sp.Integer(1)
    out.append(("property1.lipschitz", ForallProblem(
        name=f"property1.lipschitz[{reading}]", variables=vs,
        box=((-th_bar, th_bar), (u_min, u_bar), (-one, one), (-one, one), (-one, one)),
        objective=obj.subs(model.DT_SYM, dt), constraints=unit,
        description=f"||A(theta,u) v||^2 <= L_f^2 ||v||^2 for ||v|| = 1 (df/dx = A), which "
                    f"gives ||f(x1,u) - f(x2,u)|| <= L_f ||x1 - x2||, with L_f = {lf}")))

    tp = terminal_parameters(design, reading)
    if tp.epsilon is None:
        return out
    eps = sp.Rational(tp.epsilon)
    eps_f = sp.Rational(tp.epsilon_f)
    ex, ez, eth = eq20.E_SYM
    e_vars = (ex, ez, eth)
    box = ((-eps, eps),) * 3
    ball = ex**2 + ez**2 + eth**2 - eps**2
    gains = {eq20.K1: k1, eq20.K2: k2, model.DT_SYM: dt}

    qm, rm, pm = (_matrix_exact(m) for m in (design.mpc.Q, design.mpc.R, design.mpc.P))
    if reading == "literal":
        delta = eq20.printed_expr((qm[0, 0], qm[1, 1], qm[2, 2]), (rm[0, 0], rm[1, 1]))
    else:
        delta = eq20.decrease_expr(qm, rm, pm)
    delta = delta.subs(gains)
    tr = tightening_radii(design, reading)
    r_last = sp.Rational(tr.pitch[design.mpc.horizon - 1])

    claims = theorem1.claims(pm, eps_f, th_t, gains)
    legs = legs_exact(design)
    # Statements monotone (linear) or convex in theta_l are worst at an extreme leg; only the
    # others need every leg.
    extremes = tuple(dict.fromkeys((max(legs, key=float), min(legs, key=float))))
    for i, thl in enumerate(legs):
        at = {eq20.THETA: thl + eth}
        tag = f"[{reading}, theta_l={sp.sstr(thl)}]"
        out.append(("assumption3.terminal_decrease", ForallProblem(
            name=f"assumption3.terminal_decrease{tag}", variables=e_vars, box=box,
            objective=sp.expand(delta.subs(at)), constraints=(ball,),
            description="V(f(x,kappa)) - V(x) + L(x,kappa) <= 0 on Phi (Eq. 17)")))
        theta = thl + eth
        in22 = theorem1.set22(theta, th_t)
        for label, g in claims.items():
            if label.startswith("|theta+|") and thl not in extremes:
                continue  # (theta_l + (1 + k2 dt) e_theta)^2 is convex in theta_l
            out.append(("theorem1.terminal_invariance", ForallProblem(
                name=f"theorem1.terminal_invariance{tag}: {label}", variables=e_vars, box=box,
                objective=sp.expand(g.subs(at)), constraints=(ball, *in22),
                description=f"x in Phi and (22) => {label} at x+ = f(x, kappa(x)) (Theorem 1)")))
        for label, bound in (("Phi in X", th_bar), ("Phi in X_{N-1}", th_bar - r_last)):
            for sign in (1, -1):
                if thl != (extremes[0] if sign > 0 else extremes[-1]):
                    continue  # linear in theta_l: the extreme leg is the worst
                out.append(("assumption2.terminal_region", ForallProblem(
                    name=f"assumption2.terminal_region{tag}: {label}, "
                         f"{'+' if sign > 0 else '-'}theta <= {sp.sstr(bound)}",
                    variables=e_vars, box=box, objective=sign * theta - bound,
                    constraints=(ball,),
                    description=f"{label}: |theta_l + e_theta| <= {sp.sstr(bound)} on Phi")))
    law = eq20.kappa().subs(gains)
    for label, g in (("u >= u_under", u_min - law[0]), ("u <= u_bar", law[0] - u_bar),
                     ("|q| <= q_bar", law[1] ** 2 - q_bar**2)):
        out.append(("terminal.input_admissible", ForallProblem(
            name=f"terminal.input_admissible[{reading}]: {label}", variables=e_vars, box=box,
            objective=sp.expand(g), constraints=(ball,),
            description=f"kappa(Phi) in U: {label} for every x in Phi")))
    return out


# --------------------------------------------------------------------------- the checklist

@dataclass(frozen=True)
class ConditionSpec:
    id: str
    title: str
    equation: str
    depends_on: tuple[str, ...]
    statement: str


SPECS: tuple[ConditionSpec, ...] = (
    ConditionSpec("property1.lipschitz", "Lipschitz constant of the nominal map", "(7)", (),
                  "||f(x1,u) - f(x2,u)|| <= L_f ||x1 - x2|| for all x1, x2 in X, u in U"),
    ConditionSpec("lemma1.prediction_error", "Prediction-error bound", "(8)",
                  ("property1.lipschitz",),
                  "the step-i radius bounds the worst drift of the plant from the prediction"),
    ConditionSpec("remark3.tightened_sets", "Tightened sets non-empty, passable",
                  "Remark 3, (9d), (13), (32)", ("lemma1.prediction_error",),
                  "X_i = X ~ B_i, i = 1..N-1: pitch bound admits every leg's pitch; the keep-out "
                  "of an obstacle just seen by the sonar does not cover the vehicle"),
    ConditionSpec("lemma2.cost_bounds", "Cost lower bound and Lipschitz constants",
                  "(15), (16)", (), "c = lambda_min(Q) > 0, mu finite, lambda(Q) < lambda(P)"),
    ConditionSpec("eq21.terminal_gains", "Terminal gain conditions at the worst pitch", "(21)",
                  (), "both conditions of (21) <= 0 for |theta| <= pi/4, and k1, k2 < 0"),
    ConditionSpec("assumption3.terminal_decrease", "Terminal decrease on Phi", "(17), (20)",
                  ("eq21.terminal_gains",),
                  "V(f(x,kappa(x))) - V(x) + L(x,kappa(x)) <= 0 for all x in Phi"),
    ConditionSpec("theorem1.terminal_invariance", "kappa maps Phi and (22) into X_terminal",
                  "Theorem 1, (22), (23)", ("assumption3.terminal_decrease",
                                            "eq23.terminal_level"),
                  "x in Phi with (22) => f(x,kappa(x)) in {V <= eps_f} and satisfies (22)"),
    ConditionSpec("assumption2.terminal_region", "Phi inside X and X_{N-1}",
                  "Assumption 2, [26]", ("remark3.tightened_sets",),
                  "every state of Phi satisfies the pitch bound of X and of X_{N-1}"),
    ConditionSpec("terminal.input_admissible", "kappa(Phi) inside U", "(14), (19)", (),
                  "u_under <= k1 e_x <= u_bar and |k2 e_theta| <= q_bar for all x in Phi"),
    ConditionSpec("eq23.terminal_level", "Admissible eps, eps_f", "(23), (34)",
                  ("lemma2.cost_bounds",),
                  "(lambda_P - c) eps^2 <= eps_f <= lambda_P eps^2 with (34) and Assumption 2"),
    ConditionSpec("eq33.horizon", "Horizon within the sonar range", "(33)", (),
                  "N <= R_sonar / (sqrt(u_bar^2 + w_bar^2) dt)"),
    ConditionSpec("theorem2.recursive_feasibility", "Recursive feasibility", "(34)",
                  ("lemma1.prediction_error", "lemma2.cost_bounds", "eq23.terminal_level",
                   "assumption2.terminal_region", "terminal.input_admissible",
                   "theorem1.terminal_invariance"),
                  "gamma <= (lambda_P eps^2 - eps_f) / (L_v L_f^{N-1})"),
    ConditionSpec("theorem3.iss_region", "ISS region within the arrival radius", "(35)",
                  ("theorem2.recursive_feasibility", "assumption3.terminal_decrease",
                   "lemma2.cost_bounds"),
                  "radius of D = {||x - x_l||^2 <= (gamma/c)[L_c S + L_v L_f^{N-1}]} <= R_d"),
)
SPEC_BY_ID = {s.id: s for s in SPECS}
CLOSED_FORM_IDS = tuple(s.id for s in SPECS if s.id not in FORALL_IDS)
FIX_PARAMETERS = ("limits.heave_max", "mpc.dt", "mpc.horizon", "terminal.epsilon",
                  "terminal.k1", "terminal.k2", "mpc.Q", "mpc.R", "mpc.P")


def closed_form(design: Design, cid: str, reading: str) -> Any:
    """Evaluate one closed-form condition (a :class:`theory.common.ReadingResult`)."""
    from ..theory import eq21, eq23, eq33, lemma1, lemma2, remark3, theorem2, theorem3

    if cid == "lemma1.prediction_error":
        return lemma1.evaluate(design, reading)
    if cid == "remark3.tightened_sets":
        return remark3.evaluate(design, reading)
    if cid == "eq21.terminal_gains":
        return eq21.evaluate(design, reading)
    if cid == "eq23.terminal_level":
        return eq23.evaluate(design, reading)
    if cid == "eq33.horizon":
        return eq33.evaluate(design, reading)
    tp = eq23.terminal_parameters(design, reading)
    if cid == "lemma2.cost_bounds":
        return lemma2.evaluate(design, reading, tp.epsilon)
    if cid == "theorem2.recursive_feasibility":
        return theorem2.evaluate(design, reading, tp.epsilon, tp.epsilon_f)
    if cid == "theorem3.iss_region":
        return theorem3.evaluate(design, reading, tp.epsilon)
    raise KeyError(f"{cid} is not a closed-form condition")


@dataclass(frozen=True)
class Condition:
    """One result of the paper: its spec and one :class:`ReadingResult` per reading."""

    spec: ConditionSpec
    readings: dict[str, Any]

    @property
    def id(self) -> str:
        return self.spec.id

    def to_json(self) -> dict[str, Any]:
        return {"id": self.spec.id, "title": self.spec.title, "equation": self.spec.equation,
                "statement": self.spec.statement, "depends_on": list(self.spec.depends_on),
                "readings": {r: _reading_json(res) for r, res in self.readings.items()}}


@dataclass(frozen=True)
class Checklist:
    """Every condition of the paper for one design, in the requested readings."""

    design: Design
    readings: tuple[str, ...]
    conditions: tuple[Condition, ...]
    terminal: dict[str, Any] = field(default_factory=dict)

    def condition(self, cid: str) -> Condition:
        for c in self.conditions:
            if c.id == cid:
                return c
        raise KeyError(cid)

    @property
    def exit_code(self) -> int:
        """0 when every condition holds in every reading checked, else 1."""
        ok = all(res.verdict == HOLDS for c in self.conditions for res in c.readings.values())
        return 0 if ok else 1

    def to_json(self) -> dict[str, Any]:
        from ..documents.check import document_header

        return _clean({**document_header(self.design),
                       "design": self.design.to_dict(), "readings": list(self.readings),
                       "terminal_parameters": self.terminal,
                       "conditions": [c.to_json() for c in self.conditions]})


def _reading_json(res: Any) -> dict[str, Any]:
    return {"verdict": res.verdict, "values": res.values, "margin": res.margin,
            "evidence": res.evidence, "fix": list(res.fix),
            "derivation": res.latex()}


def _clean(obj: Any) -> Any:
    """JSON-ready: tuples to lists, numpy scalars to floats, non-finite floats to strings."""
    import math

    if isinstance(obj, dict):
        return {str(k): _clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean(v) for v in obj]
    if isinstance(obj, bool) or obj is None or isinstance(obj, (str, int)):
        return obj
    if isinstance(obj, float) or hasattr(obj, "__float__"):
        try:
            v = float(obj)
        except (TypeError, ValueError):
            return str(obj)
        return v if math.isfinite(v) else ("inf" if v > 0 else "-inf" if v < 0 else "nan")
    return str(obj)


def _aggregate(decisions: list[tuple[ForallProblem, Decision]]) -> tuple[str, float | None,
                                                                          dict[str, Any]]:
    if not decisions:
        return INCONCLUSIVE, None, {"kind": "sampled", "problems": [],
                                    "note": "no problem could be stated (no eps)"}
    refuted = [(p, d) for p, d in decisions if d.status == REFUTED]
    certified = [(p, d) for p, d in decisions if d.status == CERTIFIED]
    if refuted:
        verdict, kind = FAILS, "counterexample"
        found = [d.max_found for _, d in refuted if d.max_found is not None]
        margin = -max(found) if found else None
    elif len(certified) == len(decisions):
        verdict, kind = HOLDS, "certificate"
        sups = [d.sup_bound for _, d in certified if d.sup_bound is not None]
        margin = -max(sups) if len(sups) == len(certified) else None
    else:
        verdict, kind, margin = INCONCLUSIVE, "sampled", None
    evidence = {"kind": kind, "problems": [
        {"name": p.name, "description": p.description, "status": d.status, "method": d.method,
         "notes": list(d.notes),
         "max_found": d.max_found, "sup_bound": d.sup_bound, "elapsed_s": d.elapsed_s,
         "evidence": d.evidence} for p, d in decisions]}
    return verdict, margin, evidence


def run_checklist(design: Design, readings: tuple[str, ...] = READINGS,
                  budget_s: float | None = None, fixes: bool = True,
                  progress: Callable[[str], None] | None = None) -> Checklist:
    """Check every condition of the paper for ``design`` in each of ``readings``.

    ``budget_s`` is the time budget per for-all condition (split over its problems), default
    :data:`settings.DEFAULT_BUDGET_S`. ``fixes`` computes the "what would make it hold" answer
    for every failing condition. ``progress(message)`` is called before each stage of the long
    work (each for-all problem and each fix search), for a display.
    """
    def tell(message: str) -> None:
        if progress is not None:
            progress(message)

    from ..settings import DEFAULT_BUDGET_S
    from ..theory.common import ReadingResult, check_reading
    from ..theory.eq23 import terminal_parameters

    readings = tuple(readings)
    for r in readings:
        check_reading(r)
    if not readings:
        raise ValueError("run_checklist needs at least one reading")
    budget = DEFAULT_BUDGET_S if budget_s is None else budget_s
    if not (budget > 0):
        raise ValueError(f"budget_s must be > 0, got {budget_s!r}")
    per: dict[str, dict[str, Any]] = {s.id: {} for s in SPECS}
    terminal: dict[str, Any] = {}
    seen: dict[Any, Any] = {}  # identical statements in both readings are decided once
    for r in readings:
        tp = terminal_parameters(design, r)
        terminal[r] = {"epsilon": tp.epsilon, "epsilon_f": tp.epsilon_f,
                       "admissible": tp.admissible, "reason": tp.reason,
                       "interval": list(tp.interval) if tp.interval else None,
                       "bounds": [b.to_json() for b in tp.bounds]}
        for cid in CLOSED_FORM_IDS:
            res = closed_form(design, cid, r)
            if fixes and res.verdict != HOLDS:
                tell(f"[{r}] {cid}: what would make it hold")
                res = _with_fix(res, _fix_closed(design, cid, r))
            per[cid][r] = res
        grouped: dict[str, list[ForallProblem]] = {cid: [] for cid in FORALL_IDS}
        for cid, prob in forall_problems(design, r):
            grouped[cid].append(prob)
        for cid in FORALL_IDS:
            probs = grouped[cid]
            values = _forall_values(design, cid, r, tp)
            share = budget / max(len(probs), 1)
            if cid == "property1.lipschitz":
                # sup ||df/dx|| is derived exactly (property1), which settles (7) in closed form;
                # the engines get a short budget and decide only if they can do so soundly.
                share = min(share, PROPERTY1_ENGINE_BUDGET_S)
            decisions = []
            for i, p in enumerate(probs, 1):
                tell(f"[{r}] {cid}: problem {i}/{len(probs)} (budget {share:.2g} s)")
                decisions.append((p, _decide_once(p, share, seen)))
            verdict, margin, evidence = _aggregate(decisions)
            if cid == "property1.lipschitz" and verdict == INCONCLUSIVE:
                verdict, margin, evidence = _property1_closed(design, r, evidence)
            values["problems"] = len(probs)
            values["refuted"] = sum(d.status == REFUTED for _, d in decisions)
            values["certified"] = sum(d.status == CERTIFIED for _, d in decisions)
            res = ReadingResult(verdict, values, margin, evidence)
            if fixes and verdict == FAILS:
                tell(f"[{r}] {cid}: what would make it hold")
                res = _with_fix(res, _fix_forall(design, cid, r, decisions))
            per[cid][r] = res
    conds = tuple(Condition(s, per[s.id]) for s in SPECS)
    return Checklist(design, readings, conds, terminal)


PROPERTY1_ENGINE_BUDGET_S = 0.1


def _property1_closed(design: Design, reading: str,
                      engines: dict[str, Any]) -> tuple[str, float, dict[str, Any]]:
    """(7) by the exact sup of ||df/dx||: holds iff L_f of the reading >= it (margin L_f - sup)."""
    from ..theory import property1

    ev = property1.tight_is_sup_jacobian_norm(design)
    lf = property1.lipschitz(design, reading)
    margin = lf - float(ev["value"])
    ev = {**ev, "inequality": "sup ||df/dx|| <= L_f", "lhs": ev["value"], "rhs": lf,
          "engines": engines}
    return (HOLDS if margin >= 0 else FAILS), margin, ev


def _decide_once(problem: ForallProblem, budget_s: float, seen: dict[Any, Any]) -> Decision:
    """decide(problem), reusing the decision of a mathematically identical problem (same
    variables, box, objective and constraints; only the name differs between readings)."""
    key = (problem.variables, problem.box, problem.objective, problem.constraints)
    if key not in seen:
        seen[key] = decide(problem, budget_s=budget_s)
        seen[("name", key)] = problem.name
    elif seen[("name", key)] != problem.name:
        from dataclasses import replace

        first = seen[("name", key)]
        return replace(seen[key], notes=seen[key].notes + (f"decided as {first} (identical)",))
    return seen[key]


def _with_fix(res: Any, fix: list[dict[str, Any]]) -> Any:
    from dataclasses import replace

    return replace(res, fix=tuple(fix))


def _forall_values(design: Design, cid: str, reading: str, tp: Any) -> dict[str, Any]:
    from ..theory import property1

    v: dict[str, Any] = {"epsilon": tp.epsilon, "epsilon_f": tp.epsilon_f}
    if cid == "property1.lipschitz":
        return {"L_f": property1.lipschitz(design, reading),
                "L_f_literal": property1.lipschitz(design, "literal"),
                "L_f_tight": property1.lipschitz(design, "structural")}
    if cid in ("assumption2.terminal_region", "terminal.input_admissible"):
        v["epsilon_bounds"] = [b.to_json() for b in tp.bounds]
    return v


# --------------------------------------------------------------------------- what would make it hold

_REL_TOL = 1e-9


def _current(design: Design, param: str, reading: str) -> float | None:
    from ..theory.eq23 import terminal_parameters

    if param in ("mpc.Q", "mpc.R", "mpc.P"):
        return 1.0
    if param == "terminal.epsilon":
        return terminal_parameters(design, reading).epsilon
    section, key = param.split(".")
    return float(getattr(getattr(design, section), key))


def _fast_variant(design: Design, param: str, value: float) -> Design:
    """The design with one parameter changed, without re-validation (inside the search only;
    every reported value is re-validated through :func:`_variant`)."""
    from dataclasses import replace

    if param in ("mpc.Q", "mpc.R", "mpc.P"):
        key = param.split(".")[1]
        m = getattr(design.mpc, key)
        return replace(design, mpc=replace(design.mpc, **{key: tuple(tuple(value * x for x in row)
                                                                      for row in m)}))
    section, key = param.split(".")
    v = int(value) if param == "mpc.horizon" else float(value)
    return replace(design, **{section: replace(getattr(design, section), **{key: v})})


def _variant(design: Design, param: str, value: float) -> Design | None:
    """The design with one parameter changed (weights: scaled by ``value``), or None if invalid."""
    from ..errors import DesignError

    try:
        return _variant_or_raise(design, param, value)
    except DesignError:
        return None


def _variant_or_raise(design: Design, param: str, value: float) -> Design:
    if param in ("mpc.Q", "mpc.R", "mpc.P"):
        raw = design.raw["mpc"][param.split(".")[1]]
        scaled = [[value * x for x in row] if isinstance(row, list) else value * row
                  for row in raw]
        return design.replace(param, scaled)
    if param == "mpc.horizon":
        return design.replace(param, int(value))
    return design.replace(param, float(value))


def _search(design: Design, param: str, reading: str, judge: Any) -> dict[str, Any]:
    """The smallest single change of ``param`` that makes ``holds(design')`` true.

    Continuous parameters: multipliers 2^k on both sides (k = 1..30),
    nearest first; the first holding grid point is bracketed with the failing neighbour and
    bisected to a relative width of 1e-9; both ends of the final bracket are evaluated through a
    re-validated Design, so the reported value is certified to hold and the neighbour to fail.
    Integers (the horizon): every N' from 1 to N + 200, nearest first (exact). A side whose
    margin stops changing (four grid points equal to 1e-12) is abandoned and its limit reported.
    ``judge(design) -> (holds, margin)`` evaluates the condition.
    """
    def holds(d: Design) -> bool:
        return bool(judge(d)[0])

    def margin(d: Design) -> float | None:
        return judge(d)[1]

    v0 = _current(design, param, reading)
    if v0 is None:
        return {"parameter": param, "value": None,
                "reason": "the design leaves it unset and no admissible value exists"}
    entry: dict[str, Any] = {"parameter": param, "from": v0}

    def ok(v: float) -> bool:
        return bool(holds(_fast_variant(design, param, v)))

    def verified(v: float) -> tuple[Design | None, str]:
        from ..errors import DesignError

        try:
            return _variant_or_raise(design, param, v), ""
        except DesignError as exc:
            return None, str(exc)

    if param == "mpc.horizon":
        n0 = int(v0)
        for k in range(1, n0 + 201):
            for n in (n0 - k, n0 + k):
                if n >= 1 and ok(n):
                    d, why = verified(n)
                    if d is None or not holds(d):
                        return {**entry, "value": None, "reason": f"N = {n} would: {why}"}
                    return {**entry, "value": n, "method": "exhaustive over integers",
                            "change": n - n0}
        return {**entry, "value": None,
                "reason": f"no horizon in 1..{n0 + 200} makes it hold"}

    base = v0 if v0 != 0 else 1e-6
    m0 = margin(design)
    probe = [margin(_fast_variant(design, param, base * f)) for f in (0.5, 2.0, 1 / 16, 16)]
    if probe and m0 is not None and all(p == m0 for p in probe):
        return {**entry, "value": None,
                "reason": "no value of this parameter can: the condition does not depend on it"}
    best: tuple[float, float, float] | None = None  # (|log ratio|, hold, fail)
    saturated: list[str] = []
    for sign in (1, -1):
        prev = v0
        trail: list[float] = []
        for k in range(1, 31):
            v = base * 2.0 ** (sign * k)
            good, m = judge(_fast_variant(design, param, v))
            if m is not None:
                trail.append(m)
            # the margin stopped changing: the limit v -> 0 or infinity does not reach 0 either
            if not good and len(trail) >= 4 and all(
                    abs(t - trail[-1]) <= 1e-12 * max(abs(trail[-1]), 1e-300) for t in trail[-4:]):
                saturated.append(f"{'large' if sign > 0 else 'small'} values: margin tends to "
                                 f"{trail[-1]:.6g}")
                break
            if good:
                lo, hi = prev, v  # lo fails, hi holds
                for _ in range(200):
                    if abs(hi - lo) <= _REL_TOL * max(abs(hi), abs(lo)):
                        break
                    mid = 0.5 * (lo + hi)
                    if ok(mid):
                        hi = mid
                    else:
                        lo = mid
                import math
                score = abs(math.log(abs(hi / v0))) if v0 != 0 else abs(hi)
                if best is None or score < best[0]:
                    best = (score, hi, lo)
                break
            prev = v
    if best is None:
        why = f" ({'; '.join(saturated)})" if saturated else ""
        return {**entry, "value": None,
                "reason": "no value of this parameter can: none in [v/2^30, v*2^30] makes it "
                          f"hold (searched on a geometric grid){why}"}
    _, hold, fail = best
    d_hold, why = verified(hold)
    if d_hold is None:
        return {**entry, "value": None, "reason": f"the value {hold:.12g} that would make it hold "
                                                  f"is not a valid design: {why}"}
    d_fail, _ = verified(fail)
    if not holds(d_hold) or (d_fail is not None and holds(d_fail)):
        return {**entry, "value": None, "reason": "bisection bracket did not re-verify"}
    out = {**entry, "value": hold, "failing_neighbour": fail,
           "relative_change": (hold - v0) / v0 if v0 else None,
           "margin_at_value": margin(d_hold),
           "method": "bisection on a geometric bracket; both ends re-validated and re-evaluated"}
    if param in ("mpc.Q", "mpc.R", "mpc.P"):
        out["meaning"] = f"scale {param} by {hold:.12g}"
    return out


def _fix_closed(design: Design, cid: str, reading: str) -> list[dict[str, Any]]:
    def judge(d: Design) -> tuple[bool, float | None]:
        res = closed_form(d, cid, reading)
        return res.verdict == HOLDS, res.margin

    out = []
    for p in FIX_PARAMETERS:
        f = _search(design, p, reading, judge)
        if f.get("value") is not None and p != "mpc.horizon":
            exact = _exact_boundary(design, cid, reading, p, f["value"])
            if exact is not None:
                f["exact_boundary"], f["exact_value"] = sp.sstr(exact), float(exact)
                f["method"] += "; boundary solved exactly (sympy), bisection agrees"
        out.append(f)
    return out


def _exact_boundary(design: Design, cid: str, reading: str, param: str,
                    approx: float) -> sp.Expr | None:
    """The boundary value of ``param`` solved exactly from the condition's symbolic margin, for
    the closed forms that expose one (eq33, eq21); the root nearest the bisection's answer,
    accepted only when the two agree to 1e-6 of the parameter's scale (a float-rounding
    boundary, e.g. w_bar -> 0 in (33) with N = R_sonar/(u_bar dt), is reported exactly)."""
    from ..theory import eq21, eq33
    from ..theory.common import DT, W_MAX
    from ..theory.lemma2 import weight_symbols

    q = lambda v: sp.Rational(repr(float(v)))  # noqa: E731
    t = design.terminal
    values = {W_MAX: q(design.limits.heave_max), DT: q(design.mpc.dt)}
    if cid == "eq33.horizon":
        exprs = [eq33.margin_expr(design, reading)]
    elif cid == "eq21.terminal_gains":
        theta = closed_form(design, cid, reading).values["theta_worst"]
        exprs = list(eq21.margin_exprs(design, reading, theta))
        qs, rs, ps = weight_symbols()
        for sym, m in ((qs, design.mpc.Q), (rs, design.mpc.R), (ps, design.mpc.P)):
            for i in range(sym.rows):
                for j in range(sym.cols):
                    values[sym[i, j]] = q(m[i][j])
        values[eq21.K1], values[eq21.K2] = q(t.k1), q(t.k2)
    else:
        return None
    scale = sp.Symbol("s", positive=True)
    target: dict[str, Any] = {"limits.heave_max": W_MAX, "mpc.dt": DT}
    if cid == "eq21.terminal_gains":
        target.update({"terminal.k1": eq21.K1, "terminal.k2": eq21.K2})
    if param in target:
        sym = target[param]
        env = {k: v for k, v in values.items() if k != sym}
    elif param in ("mpc.Q", "mpc.R", "mpc.P") and cid == "eq21.terminal_gains":
        sym = scale
        mats = dict(zip(("mpc.Q", "mpc.R", "mpc.P"), weight_symbols()))
        env = {k: (v * scale if k in set(mats[param]) else v) for k, v in values.items()}
    else:
        return None
    best: sp.Expr | None = None
    for e in exprs:
        e = e.subs(env)
        if sym not in e.free_symbols:
            continue
        free = sp.Dummy("v", real=True)  # the symbol's own assumptions (positive) would hide 0
        try:
            roots = sp.solve(sp.Eq(e.subs(sym, free), 0), free)
        except (NotImplementedError, TypeError):
            continue
        for r in roots:
            rv = complex(sp.N(r))
            if abs(rv.imag) > 1e-12:
                continue
            if best is None or abs(rv.real - approx) < abs(float(sp.N(best)) - approx):
                best = r
    scale_ref = max(abs(approx), abs(_current(design, param, reading) or 0.0), 1e-300)
    if best is None or abs(float(sp.N(best)) - approx) > 1e-6 * scale_ref:
        return None
    return sp.nsimplify(best) if best.is_Rational else best


def _ball_margins(design: Design, cid: str, reading: str) -> dict[str, float]:
    """Exact margins of the linear for-all statements on the ball Phi (sup of a . e over
    ||e|| <= eps is ||a|| eps): used to answer "what would make it hold" for them."""
    from ..theory.eq23 import terminal_parameters
    from ..theory.lemma1 import tightening_radii

    tp = terminal_parameters(design, reading)
    eps = tp.epsilon if tp.epsilon is not None else float("nan")
    t, lim = design.terminal, design.limits
    if cid == "terminal.input_admissible":
        return {"u >= u_under": -abs(t.k1) * eps - lim.surge_min,
                "u <= u_bar": lim.surge_max - abs(t.k1) * eps,
                "|q| <= q_bar": lim.pitch_rate_max - abs(t.k2) * eps}
    worst = max(abs(v) for v in design.mission.reference_pitches())
    r = tightening_radii(design, reading).pitch[design.mpc.horizon - 1]
    return {"Phi in X": lim.pitch_max - worst - eps,
            "Phi in X_{N-1}": lim.pitch_max - r - worst - eps}


def _fix_forall(design: Design, cid: str, reading: str,
                decisions: list[tuple[ForallProblem, Decision]]) -> list[dict[str, Any]]:
    if cid in ("terminal.input_admissible", "assumption2.terminal_region"):
        def judge(d: Design) -> tuple[bool, float]:
            m = min(_ball_margins(d, cid, reading).values())
            return m >= 0, m

        return [_search(design, p, reading, judge) for p in FIX_PARAMETERS]
    if cid == "assumption3.terminal_decrease":
        zz = _decrease_zz(reading)
        q22 = sp.Symbol("q22", real=True)
        if zz.free_symbols <= {q22} and sp.simplify(zz - q22) == 0:
            reason = ("no value of this parameter can: the e_z^2 coefficient of (20) is "
                      "Q[1][1] > 0 whatever k1, k2, dt, P, R, eps (e_z enters the nominal error "
                      "update only additively), so Delta = Q[1][1] e^2 > 0 at x = x_l + (0, e, 0)"
                      " for every e != 0 in Phi")
            return [{"parameter": p, "value": None, "reason": reason} for p in FIX_PARAMETERS]
    return [{"parameter": None, "value": None,
             "reason": "a statement over a set: a single-parameter fix needs the certificate "
                       "engines (not computed)"}]


@lru_cache(maxsize=None)
def _decrease_zz(reading: str) -> sp.Expr:
    from ..theory import eq20
    from ..theory.lemma2 import weight_symbols

    q, r, p = weight_symbols()
    if reading == "literal":
        delta = eq20.printed_expr((q[0, 0], q[1, 1], q[2, 2]), (r[0, 0], r[1, 1]))
    else:
        delta = eq20.decrease_expr(q, r, p)
    return eq20.coefficients(delta)["zz"]
