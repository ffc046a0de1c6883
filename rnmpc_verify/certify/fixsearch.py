"""What would make a failing condition hold: the smallest change of one design key.

Each condition declares the keys a fix may vary (``Condition.fix_parameters``), the exact
reason when none can help (``no_fix_reason``) and its margin on a design (``fix_judge``). Every
design the search tries is a real, validated Design (``Design.replace``), so the search stops at
the design rules and says where; an evaluation that leaves the float range stops it too. Each
value offered is then re-checked: the conditions that held on the design are evaluated again on
the variant (:data:`settings.FIX_CHECK_BUDGET_S` per for-all condition; a refutation is exact
whatever the budget), and the fix lists those it breaks (``breaks``) and those the short budget
could not settle again (``unsettled``). Each fix says whether it lies inside the parameter's
practical range (:mod:`..practical`: ``practical_range``, ``practical``), and
:meth:`FixSearch.most_useful` picks the summary's one "most useful change".

A fix is data: ``{"parameter", "from", "value", ..., "edit": {"param", "action": "set",
"value"} | {"param", "action": "scale", "factor"}}``; renderers put it into words.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import sympy as sp

from ..design import Design
from ..errors import DesignError
from ..practical import in_range, practical_ranges
from ..settings import FAILS, HOLDS, INCONCLUSIVE
from ..theory.condition import Condition, ReadingContext

__all__ = ["FixSearch", "WEIGHTS", "exact_root", "variant_design"]

WEIGHTS = ("mpc.Q", "mpc.R", "mpc.P")
REL_TOL = 1e-9  # bisection stops at this relative bracket width
GRID_STEPS = 30  # multipliers 2^k, k = 1..GRID_STEPS, on each side
HORIZON_EXTRA = 200  # horizons 1..N + HORIZON_EXTRA are tried
_NUMERIC = (OverflowError, ZeroDivisionError, ValueError, FloatingPointError)

Recheck = Callable[[Design, set], dict]


class FixSearch:
    """The fix search of one checklist run: variants and their contexts are built once and
    shared by every condition's search; ``per`` holds the run's results (what held)."""

    def __init__(
        self,
        design: Design,
        per: dict[str, dict[str, Any]],
        recheck: Recheck,
        recheck_verdicts: Recheck | None = None,
    ) -> None:
        """``recheck(variant, pairs)`` evaluates the (condition id, reading) ``pairs`` on a
        variant, margins included (what a fix breaks, and by how much); ``recheck_verdicts``,
        where given, is the same evaluation read for its verdicts alone (which failing pairs
        a change makes hold), so it may stop a for-all condition at its first refutation."""
        self.design = design
        self.ranges = practical_ranges(design.raw)
        self.held = {(cid, r) for cid, rs in per.items() for r, res in rs.items() if res.verdict == HOLDS}
        self._recheck = recheck
        self._recheck_verdicts = recheck if recheck_verdicts is None else recheck_verdicts
        self._variants: dict[tuple[str, float], Design | str] = {}
        self._contexts: dict[tuple[str, float, str], ReadingContext] = {}
        self._checked: dict[tuple[str, float], dict[str, Any]] = {}

    # ---- variants
    def variant(self, param: str, value: float) -> Design | str:
        """The validated design with ``param`` set (weights: scaled by ``value``), or why not."""
        key = (param, value)
        if key not in self._variants:
            try:
                self._variants[key] = variant_design(self.design, param, value)
            except DesignError as exc:
                self._variants[key] = str(exc)
        return self._variants[key]

    def judge(
        self,
        cond: Condition,
        reading: str,
        param: str,
        value: float,
    ) -> tuple[bool, float | None] | str:
        """(holds, margin) on the variant, or a string saying why it could not be evaluated."""
        d = self.variant(param, value)
        if isinstance(d, str):
            return f"not a valid design: {d}"
        key = (param, value, reading)
        if key not in self._contexts:
            self._contexts[key] = ReadingContext(d, reading)
        try:
            got = cond.fix_judge(self._contexts[key])
        except _NUMERIC as exc:
            return f"not representable in floats ({type(exc).__name__}: {exc})"
        return got if got is not None else "no margin"

    # ---- the search
    def fixes(self, cond: Condition, ctx: ReadingContext) -> list[dict[str, Any]]:
        reason = cond.no_fix_reason(ctx)
        if reason is not None:
            return [{"parameter": p, "value": None, "reason": reason} for p in cond.fix_parameters]
        if not cond.fix_parameters or cond.fix_judge(ctx) is None:
            return [
                {
                    "parameter": None,
                    "value": None,
                    "reason": "a statement over a set: a single-parameter fix needs the "
                    "certificate engines (not computed)",
                }
            ]
        tag = cond.no_design_can(ctx)
        out = []
        for p in cond.fix_parameters:
            f = self._search(cond, ctx, p)
            if f.get("value") is not None and tag is not None:
                f = self._against_tag(cond, ctx, f, tag)
            if f.get("value") is not None:
                if p != "mpc.horizon":
                    self._exact(cond, ctx, p, f)
                f.update(self.check(p, f["value"]))
                bounds = self.ranges.get(p)
                if bounds is not None:
                    f["practical_range"] = list(bounds)
                    f["practical"] = in_range(float(f["value"]), bounds)
            out.append(f)
        return out

    # ---- the summary's one line
    def most_useful(self, per: dict[str, dict[str, Any]]) -> dict[str, Any] | None:
        """The most useful change: among the fixes found inside their practical range, the one
        that makes the most failing (condition, reading) pairs hold when they are evaluated
        again on its variant (net of those it breaks), the smallest change first on a tie; or,
        when no fix lies inside its practical range, the advice to use ``repair``. None when
        nothing fails."""
        failing = {(cid, r) for cid, rs in per.items() for r, res in rs.items() if res.verdict != HOLDS}
        if not failing:
            return None
        cands: dict[tuple[str, float], dict[str, Any]] = {}
        outside = 0
        for rs in per.values():
            for res in rs.values():
                for f in res.fix or ():
                    if f.get("value") is None:
                        continue
                    if f.get("practical") is False:
                        outside += 1
                        continue
                    cands.setdefault((f["parameter"], f["value"]), f)
        best: tuple[tuple[int, float], dict[str, Any]] | None = None
        for (param, value), f in sorted(cands.items(), key=lambda kv: (kv[0][0], float(kv[0][1]))):
            d = self.variant(param, value)
            if isinstance(d, str):
                continue
            got = self._recheck_verdicts(d, failing)  # only which pairs now hold is read
            now = sorted((cid, r) for cid, rs in got.items() for r, res in rs.items() if res.verdict == HOLDS)
            broken = f.get("breaks") or []
            v0 = f.get("from")
            size = abs(math.log(abs(float(value) / v0))) if v0 and float(value) else math.inf
            score = (len(now) - len(broken), -size)
            entry = {
                "parameter": param,
                "from": v0,
                "value": value,
                "edit": f.get("edit"),
                "practical_range": f.get("practical_range"),
                "makes_hold": [{"id": cid, "reading": r} for cid, r in now],
                "failing": len(failing),
                "breaks": broken,
            }
            if best is None or score > best[0]:
                best = (score, entry)
        if best is not None and best[0][0] > 0:  # more pairs hold than before
            return best[1]
        return {
            "parameter": None,
            "value": None,
            "advice": "repair",
            "failing": len(failing),
            "reason": (
                f"no single-parameter change inside the practical ranges makes more (condition, "
                f"reading) pairs hold than it breaks ({outside} changes found outside them); use "
                "'rnmpc-verify repair', which searches "
                "the path-following formulation for the nearest design whose conditions hold"
            ),
        }

    def _against_tag(
        self, cond: Condition, ctx: ReadingContext, f: dict[str, Any], tag: dict[str, Any]
    ) -> dict[str, Any]:
        """A fix of a condition flagged "no design can" is offered only where its variant leaves
        the flag's premises; inside them the fix would contradict the flag (the inequality holds
        there, the result still cannot), so it becomes the reason no change helps."""
        param, value = f["parameter"], f["value"]
        d = self.variant(param, value)
        if isinstance(d, str):
            return f
        key = (param, value, ctx.reading)
        if key not in self._contexts:
            self._contexts[key] = ReadingContext(d, ctx.reading)
        still = cond.no_design_can(self._contexts[key])
        if still is None:
            return f
        premises = str(still.get("premises") or "its premises")
        what = "gets its conclusion" if still.get("scope") == "conclusion" else "can satisfy it"
        return {
            "parameter": param,
            "from": f.get("from"),
            "value": None,
            "inequality_holds_at": value,
            "reason": f"no design with {premises} {what}: {param} = {value:.4g} makes the "
            f"inequality hold but keeps {premises}",
        }

    def _search(self, cond: Condition, ctx: ReadingContext, param: str) -> dict[str, Any]:
        """The change of ``param`` nearest (in log ratio) the current value that makes it hold.

        Integers (the horizon): every N' in 1..N + 200, nearest first (exact). Continuous keys:
        multipliers 2^k on both sides, nearest first; a side stops at the first design that is
        invalid or not representable (reported in ``stopped``) or when its margin stops changing;
        the first holding grid point is bracketed with the failing neighbour and bisected to a
        relative width of 1e-9; both ends are validated designs, evaluated.
        """
        v0 = _current(ctx, param)
        if v0 is None:
            return {
                "parameter": param,
                "value": None,
                "reason": "the design leaves it unset and no admissible value exists",
            }
        entry: dict[str, Any] = {"parameter": param, "from": v0}
        r = ctx.reading

        def ok(v: float) -> bool:
            got = self.judge(cond, r, param, v)
            return not isinstance(got, str) and got[0]

        if param == "mpc.horizon":
            n0 = int(v0)
            for k in range(1, n0 + HORIZON_EXTRA + 1):
                for n in (n0 - k, n0 + k):
                    if n >= 1 and ok(n):
                        return {
                            **entry,
                            "value": n,
                            "method": "exhaustive over integers",
                            "change": n - n0,
                            "edit": _edit(param, n),
                        }
            return {**entry, "value": None, "reason": f"no horizon in 1..{n0 + HORIZON_EXTRA} makes it hold"}
        base = v0 if v0 != 0 else 1e-6
        m0 = cond.fix_judge(ctx)[1]  # type: ignore[index]  # the caller ruled None out
        probe = [self.judge(cond, r, param, base * f) for f in (0.5, 2.0, 1 / 16, 16)]
        if m0 is not None and all(not isinstance(p, str) and p[1] == m0 for p in probe):
            return {
                **entry,
                "value": None,
                "reason": "no value of this parameter can: the condition does not depend on it",
            }
        best: tuple[float, float, float] | None = None  # (|log ratio|, hold, fail)
        stopped: list[str] = []
        for sign in (1, -1):
            side = "large" if sign > 0 else "small"
            prev, trail = v0, []
            for k in range(1, GRID_STEPS + 1):
                v = base * 2.0 ** (sign * k)
                got = self.judge(cond, r, param, v)
                if isinstance(got, str):
                    stopped.append(f"{side} values: stopped at {v:.6g}, {got}")
                    break
                good, m = got
                if m is not None:
                    trail.append(m)
                if (
                    not good
                    and len(trail) >= 4
                    and all(abs(t - trail[-1]) <= 1e-12 * max(abs(trail[-1]), 1e-300) for t in trail[-4:])
                ):
                    stopped.append(f"{side} values: margin tends to {trail[-1]:.6g}")
                    break
                if good:
                    hold, fail = self._bisect(cond, r, param, prev, v, ok)
                    score = abs(math.log(abs(hold / v0))) if v0 != 0 else abs(hold)
                    if best is None or score < best[0]:
                        best = (score, hold, fail)
                    break
                prev = v
        if best is None:
            why = f" ({'; '.join(stopped)})" if stopped else ""
            return {
                **entry,
                "value": None,
                "stopped": stopped,
                "reason": "no value of this parameter can: none in [v/2^30, v*2^30] makes it "
                f"hold (searched on a geometric grid){why}",
            }
        _, hold, fail = best
        settled = self._settled_hold(cond, r, param, hold, fail)
        if settled is None:
            return {
                **entry,
                "value": None,
                "stopped": stopped,
                "reason": f"the floats hold at {hold:.6g}, but the exact terms prove no value "
                "near it holds (a tie the floats misjudge)",
            }
        hold = settled
        got = self.judge(cond, r, param, hold)
        out = {
            **entry,
            "value": hold,
            "failing_neighbour": fail,
            "relative_change": (hold - v0) / v0 if v0 else None,
            "margin_at_value": None if isinstance(got, str) else got[1],
            "method": "bisection on a geometric bracket; both ends validated and evaluated",
            "edit": _edit(param, hold),
        }
        if stopped:
            out["stopped"] = stopped
        if param in WEIGHTS:
            out["meaning"] = f"scale {param} by {hold:.12g}"
        return out

    def _settled_hold(self, cond: Condition, r: str, param: str, hold: float, fail: float) -> float | None:
        """The holding end as the exact margin terms settle it (the verdict the fix's variant will
        get): the floats' end, or moved away from the failing one by 1, 3, 7, ... times the
        bracket where the floats misjudge a near-tie; None when no verdict is proved."""
        if cond.forall:  # its fix_judge is a closed-form bound; the engines decide the variant
            return hold
        step = hold - fail
        for k in range(40):
            v = hold + step * (2.0**k - 1)
            d = self.variant(param, v)
            if isinstance(d, str):
                return None
            key = (param, v, r)
            if key not in self._contexts:
                self._contexts[key] = ReadingContext(d, r)
            try:
                if self._contexts[key].result(cond).verdict == HOLDS:
                    return v
            except _NUMERIC:
                return None
        return None

    def _bisect(
        self, cond: Condition, r: str, param: str, lo: float, hi: float, ok: Callable[[float], bool]
    ) -> tuple[float, float]:
        """(holding end, failing end) of a bracket narrowed to REL_TOL (lo fails, hi holds).

        The next point is the Illinois (regula falsi) estimate from the margins at the ends
        where they are finite and of the right signs, else the midpoint; a step that does not
        halve the bracket is followed by a midpoint step. Only the verdict moves an end.
        """

        def margin(v: float) -> float | None:
            got = self.judge(cond, r, param, v)
            m = None if isinstance(got, str) else got[1]
            return m if m is not None and math.isfinite(m) else None

        m_lo, m_hi = margin(lo), margin(hi)
        width, last = abs(hi - lo), 0
        for _ in range(200):
            if abs(hi - lo) <= REL_TOL * max(abs(hi), abs(lo)):
                break
            mid = 0.5 * (lo + hi)
            if m_lo is not None and m_hi is not None and m_lo < 0 <= m_hi and width > 0:
                guess = lo + (hi - lo) * (-m_lo) / (m_hi - m_lo)
                if min(lo, hi) < guess < max(lo, hi):
                    mid = guess
            moved_hi = ok(mid)
            m_mid = margin(mid)
            if moved_hi:
                hi, m_hi = mid, m_mid
                if last == 1 and m_lo is not None:
                    m_lo *= 0.5  # Illinois: the stale end's weight halves
                last = 1
            else:
                lo, m_lo = mid, m_mid
                if last == -1 and m_hi is not None:
                    m_hi *= 0.5
                last = -1
            if abs(hi - lo) > 0.5 * width:
                m_lo = m_hi = None  # no halving: the next step is a midpoint
            width = abs(hi - lo)
        return hi, lo

    def _exact(self, cond: Condition, ctx: ReadingContext, param: str, f: dict[str, Any]) -> None:
        got = cond.boundary(ctx, param)
        if got is None:
            return
        root = exact_root(got[0], got[1], f["value"], max(abs(f["value"]), abs(f["from"] or 0)))
        if root is not None:
            f["exact_boundary"], f["exact_value"] = sp.sstr(root), float(root)
            f["method"] += "; boundary solved exactly (sympy), bisection agrees"

    # ---- what an offered fix costs
    def check(self, param: str, value: float) -> dict[str, Any]:
        """The conditions that held on the design, evaluated again on the variant."""
        key = (param, value)
        if key not in self._checked:
            d = self.variant(param, value)
            if isinstance(d, str):
                self._checked[key] = {"breaks": None, "unsettled": None, "check": d}
            else:
                per = self._recheck(d, self.held)
                worse = [(cid, r, res) for cid, rs in per.items() for r, res in rs.items()]
                self._checked[key] = {
                    "breaks": [
                        {"id": cid, "reading": r, "margin": res.margin}
                        for cid, r, res in worse
                        if res.verdict == FAILS
                    ],
                    "unsettled": [
                        {
                            "id": cid,
                            "reading": r,
                            **({"error": res.values["error"]} if "error" in res.values else {}),
                        }
                        for cid, r, res in worse
                        if res.verdict == INCONCLUSIVE
                    ],
                    "check": f"{len(self.held)} (condition, reading) pairs that held were "
                    "evaluated again on the variant",
                }
        return dict(self._checked[key])


def _current(ctx: ReadingContext, param: str) -> float | None:
    if param in WEIGHTS:
        return 1.0
    if param == "terminal.epsilon":
        return ctx.terminal.epsilon
    section, key = param.split(".")
    return float(getattr(getattr(ctx.design, section), key))


def variant_design(design: Design, param: str, value: float) -> Design:
    """``design`` with ``param`` set to ``value`` (weights: scaled by it), validated."""
    if param in WEIGHTS:
        raw = design.raw["mpc"][param.split(".")[1]]
        scaled = [[value * x for x in row] if isinstance(row, list) else value * row for row in raw]
        return design.replace(param, scaled)
    if param == "mpc.horizon":
        return design.replace(param, int(value))
    return design.replace(param, float(value))


def _edit(param: str, value: float) -> dict[str, Any]:
    if param in WEIGHTS:
        return {"param": param, "action": "scale", "factor": value}
    return {"param": param, "action": "set", "value": value}


def exact_root(exprs: list[sp.Expr], sym: sp.Symbol, approx: float, scale: float) -> sp.Expr | None:
    """The real root of one of ``exprs`` (in ``sym``) nearest ``approx``, accepted only when
    within 1e-6 * ``scale`` of it (the bisection and the exact solve must agree)."""
    best: sp.Expr | None = None
    for e in exprs:
        if sym not in e.free_symbols:
            continue
        free = sp.Dummy("v", real=True)  # the symbol's own assumptions (positive) would hide 0
        try:
            roots = sp.solve(sp.Eq(e.subs(sym, free), 0), free)
        except (NotImplementedError, TypeError):
            continue
        for rt in roots:
            rv = complex(sp.N(rt))
            if abs(rv.imag) > 1e-12:
                continue
            if best is None or abs(rv.real - approx) < abs(float(sp.N(best)) - approx):
                best = rt
    if best is None or abs(float(sp.N(best)) - approx) > 1e-6 * max(scale, 1e-300):
        return None
    return sp.nsimplify(best) if best.is_Rational else best
