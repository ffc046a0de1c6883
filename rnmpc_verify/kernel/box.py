"""What a parameter box proves (:mod:`rnmpc_verify.box`), derived here from checked verdicts, and
``recheck`` of a box document (:mod:`rnmpc_verify.documents.box`).

:func:`derive` is the one derivation of every box claim: ``check --box`` calls it on the checks it
ran, and ``recheck`` on the re-checked checks of the document, so a document's claims are the
kernel's or rejected. For each condition and reading, from its route (:func:`route_of`, chosen
from the registry, never from a document) and its own claim's verdict at each probe:

=============  ==============================================================================
route          what the box claims
=============  ==============================================================================
``point``      the box is one value: the check there is the claim (lo = hi)
``monotone``   the condition declares it can only be lost as the key grows (its
               :class:`..theory.monotone.Monotone`, rates re-certified on the box in arb here):
               holds on [lo, h] for h the largest probe where it holds; fails on [f, hi] for f
               the least probe where it is refuted (the contrapositive); undecided between
``closed_form`` its closed form as exact margins in the key's symbol (``Condition.boundary``):
               holds on each stretch between probes where every margin's infimum is proved > 0
               (:func:`.margins.term_sign`, bisection in arb); fails at a refuted probe
``none``       nothing but the probes: fails at a refuted probe, undecided elsewhere
=============  ==============================================================================

A verdict over the box then follows the dependency rule (:mod:`..theory.dependencies`): a
condition holds where its own claim holds *and* every premise holds in the same reading; it holds
over the box when that is all of [lo, hi]; it fails when its own claim is refuted at a value of
the box; otherwise it is not established (its own claim holds on the whole box) or inconclusive.

The re-check of a document: its design file validates and hashes to ``design_sha256``; the key is
one a box supports and the file's; lo <= hi are finite and both ends valid designs (the key's
valid range is an interval); every probe lies in the box, the upper end is one, and each probe's
check document is of the design with that one key changed and re-checks with no rejected claim
(a claim the kernel leaves unverified counts as undecided there); then every entry is derived
again here and compared.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import sympy as sp

from ..errors import CertificateError, DesignError, RnmpcError
from .recheck import REJECTED, VERIFIED, Line, RecheckReport, bound_design

__all__ = [
    "KEYS",
    "Box",
    "BoxError",
    "parse_box",
    "parse_range",
    "check_box_spec",
    "Route",
    "route_of",
    "derive",
    "exact",
    "recheck_box_document",
    "is_box_document",
    "POINT",
    "MONOTONE",
    "CLOSED_FORM",
    "NONE",
]

POINT, MONOTONE, CLOSED_FORM, NONE = "point", "monotone", "closed_form", "none"
HOLDS, FAILS, UNDECIDED, NOT_ESTABLISHED = "holds", "fails", "inconclusive", "not established"


#: the keys a box may span (the declarations of :mod:`..theory.monotone` are for these)
KEYS = ("limits.heave_max",)


class BoxError(RnmpcError):
    """A box the check cannot use (exit 2, one line)."""


@dataclass(frozen=True)
class Box:
    key: str
    lo: float
    hi: float


def parse_range(
    flag: str, text: str, error: type[RnmpcError], example: str, keys: Sequence[str] | None = None
) -> tuple[str, float, float]:
    """``KEY=LO:HI`` of option ``flag`` (numbers checked, not yet against a design; with ``keys``,
    the key one of them), or ``error`` in one line."""
    key, eq, rest = text.partition("=")
    lo_s, colon, hi_s = rest.partition(":")
    if not eq or not colon or not key:
        raise error(f"{flag} {text!r}: write KEY=LO:HI, e.g. {example}")
    if keys is not None and key not in keys:
        raise error(f"{flag} {key}: a box may span {', '.join(keys)} (no other key has a route yet)")
    try:
        lo, hi = float(lo_s), float(hi_s)
    except ValueError:
        raise error(f"{flag} {text!r}: LO and HI must be numbers") from None
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise error(f"{flag} {key}: LO and HI must be finite, got {lo_s}:{hi_s}")
    if not lo <= hi:
        raise error(f"{flag} {key}: LO = {lo!r} > HI = {hi!r}")
    return key, lo, hi


def parse_box(text: str) -> Box:
    """``KEY=LO:HI`` as a :class:`Box` (numbers checked, not yet against a design)."""
    return Box(*parse_range("--box", text, BoxError, "limits.heave_max=1.5:2.0", KEYS))


def check_box_spec(design: Any, key: str, lo: float, hi: float) -> None:
    """The box against the design: a number key of the file, both ends valid designs. The valid
    values of [limits].heave_max are 0 and [2^-256, 1e30] (``design.MIN_MAGNITUDE``,
    ``MAX_MAGNITUDE``): with both ends valid, every value a design file may hold in the box is
    valid (the routes' arguments are about the real values of the box, those included)."""
    if key not in KEYS:
        raise BoxError(f"--box {key}: a box may span {', '.join(KEYS)}")
    node: Any = design.raw
    for part in key.split("."):
        node = node.get(part) if isinstance(node, dict) else None
    if isinstance(node, bool) or not isinstance(node, (int, float)):
        raise BoxError(f"--box {key}: the design file has no number at {key}")
    if not (isinstance(lo, float) and isinstance(hi, float) and math.isfinite(lo) and math.isfinite(hi)):
        raise BoxError(f"--box {key}: the ends must be finite numbers")
    if not lo <= hi:
        raise BoxError(f"--box {key}: LO = {lo!r} > HI = {hi!r}")
    for end in (lo, hi):
        try:
            design.replace(key, end)
        except DesignError as exc:
            raise BoxError(f"--box {key}: {end!r} is outside the key's valid range ({exc})") from None


def exact(v: float) -> sp.Rational:
    """A box end or probe value as the decimal the design file holds, exactly."""
    return sp.Rational(repr(float(v)))


@dataclass(frozen=True)
class Route:
    """How the box proves one condition in one reading, and the lines that say why."""

    kind: str
    notes: tuple[str, ...]
    margins: tuple[sp.Expr, ...] = ()
    fixed: str = ""


def route_of(cond: Any, design: Any, reading: str, key: str, lo: float, hi: float) -> Route:
    """The route of ``cond`` in ``reading`` over ``key`` in [lo, hi] on ``design`` (module table)."""
    from ..theory.condition import ReadingContext
    from ..theory.monotone import certify_rates, key_symbol

    if lo == hi:
        return Route(POINT, ("the box is one value: its check decides",))
    mono = cond.monotone_in(key)
    if mono is not None:
        why = mono.applies(design)
        if why is None:
            ok, lines = certify_rates(mono, design, exact(lo), exact(hi))
            if ok:
                return Route(MONOTONE, (mono.argument, *lines), fixed=mono.fixed)
            return Route(NONE, ("its rates are not proved monotone on the box", *lines))
        return Route(NONE, (f"its monotonicity in {key} does not cover this design: {why}",))
    if not cond.forall:
        try:
            got = cond.boundary(ReadingContext(design, reading), key)
        except (ArithmeticError, ValueError, TypeError):
            got = None
        if got is not None:
            exprs, sym = got
            if sym == key_symbol(key) and all(not (e.free_symbols - {sym}) for e in exprs):
                return Route(CLOSED_FORM, tuple(f"margin {sp.sstr(e)} >= 0" for e in exprs), tuple(exprs))
    return Route(NONE, (f"no route over a box of {key}: the condition declares none",))


def _positive(m: sp.Expr, key: str, a: float, b: float) -> bool:
    """m > 0 at every value of [a, b], proved (an infimum by bisection in arb)."""
    from ..theory.monotone import key_symbol
    from .margins import Term, term_sign

    sym = key_symbol(key)
    t = (
        Term(m, over=(sym, exact(a), exact(b)))
        if sym in m.free_symbols and a < b
        else Term(m.subs(sym, exact(a)))
    )
    s = term_sign(t)
    return s is not None and s > 0


Interval = tuple[float, float]


def _intersect(xs: Sequence[Interval], ys: Sequence[Interval]) -> list[Interval]:
    out = []
    for a, b in xs:
        for c, d in ys:
            lo, hi = max(a, c), min(b, d)
            if lo <= hi:
                out.append((lo, hi))
    return sorted(set(out))


def _merge(xs: Iterable[Interval]) -> list[Interval]:
    out: list[Interval] = []
    for a, b in sorted(xs):
        if out and a <= out[-1][1]:
            out[-1] = (out[-1][0], max(out[-1][1], b))
        else:
            out.append((a, b))
    return out


def _own(route: Route, key: str, lo: float, hi: float, at: Sequence[tuple[float, str]]) -> dict[str, Any]:
    """The own claim's holds intervals and refuted values on [lo, hi] from its verdicts ``at`` the
    probes (value, verdict), sorted by value."""
    refuted = [v for v, x in at if x == FAILS]
    held = [v for v, x in at if x == HOLDS]
    holds: list[Interval] = []
    fails: list[Interval] = [(v, v) for v in refuted]
    note = ""
    if route.kind == POINT:
        holds = [(lo, hi)] if held else []
    elif route.kind == MONOTONE:
        h, f = (max(held) if held else None), (min(refuted) if refuted else None)
        if h is not None and f is not None and not h < f:
            # the declaration is contradicted by exact verdicts: claim nothing from it
            note = f"holds at {h!r} above a refutation at {f!r}: the monotone argument is not used"
        else:
            holds = [(lo, h)] if h is not None else []
            fails = [(f, hi)] if f is not None else []
    elif route.kind == NONE:
        holds = [(v, v) for v in held]  # only the values checked
    elif route.kind == CLOSED_FORM:
        # a stretch between probes holds where every margin is proved > 0 on it and no probe in
        # it is refuted, and fails where one margin is proved < 0 on all of it
        grid = sorted({lo, hi, *(v for v, _ in at)})
        for a, b in zip(grid, grid[1:], strict=False):
            if not any(a <= v <= b for v in refuted) and all(_positive(m, key, a, b) for m in route.margins):
                holds.append((a, b))
            elif any(_positive(-m, key, a, b) for m in route.margins):
                fails.append((a, b))
    return {"holds": _merge(holds), "fails": _merge(fails), "refuted": refuted[:1], "note": note}


def derive(
    specs: Sequence[Any],
    routes: Mapping[tuple[str, str], Route],
    key: str,
    lo: float,
    hi: float,
    verdicts: Mapping[float, Mapping[tuple[str, str], str]],
) -> list[dict[str, Any]]:
    """Every (condition, reading) entry of the box (module docstring): ``verdicts[value][(id,
    reading)]`` is the own claim's checked verdict at each probe (a missing one is undecided)."""
    values = sorted(verdicts)
    own = {
        k: _own(r, key, lo, hi, [(v, verdicts[v].get(k, UNDECIDED)) for v in values])
        for k, r in routes.items()
    }
    deps = {s.id: tuple(s.depends_on) for s in specs}
    est: dict[tuple[str, str], list[Interval]] = {}

    def held(k: tuple[str, str], busy: frozenset = frozenset()) -> list[Interval]:
        if k not in own:
            return []
        if k not in est:
            if k in busy:
                raise ValueError(f"{k[0]}: its dependencies form a cycle")
            got = own[k]["holds"]
            for d in deps.get(k[0], ()):
                got = _intersect(got, held((d, k[1]), busy | {k}))
            est[k] = _merge(got)
        return est[k]

    out = []
    for k, r in routes.items():
        o, h = own[k], held(k)
        whole = [(lo, hi)]
        if h == whole:
            verdict = HOLDS
        elif o["fails"]:
            verdict = FAILS
        elif o["holds"] == whole:
            verdict = NOT_ESTABLISHED
        else:
            verdict = UNDECIDED
        claim = HOLDS if o["holds"] == whole else FAILS if o["fails"] else UNDECIDED
        out.append(
            {
                "condition": k[0],
                "reading": k[1],
                "route": r.kind,
                "route_notes": list(r.notes) + ([o["note"]] if o["note"] else []),
                "fixed": r.fixed,
                "verdict": verdict,
                "claim": claim,
                "claim_holds_on": [list(x) for x in o["holds"]],
                "holds_on": [list(x) for x in h],
                "fails_on": [list(x) for x in o["fails"]],
                "refuted_at": o["refuted"][0] if o["refuted"] else None,
            }
        )
    return out


def entries_for(
    design: Any,
    key: str,
    lo: float,
    hi: float,
    readings: Sequence[str],
    verdicts: Mapping[float, Any],
    scope: Sequence[str],
) -> list[dict[str, Any]]:
    """:func:`derive` over the conditions of ``scope`` (closed under depends_on) in ``readings``."""
    from ..theory import registry

    specs = registry.conditions(design.formulation.kind)
    routes = {
        (c.id, r): route_of(c, design, r, key, lo, hi)
        for c in specs
        if c.id in scope
        for r in readings
        if r in c.readings
    }
    return derive(specs, routes, key, lo, hi, verdicts)


# --------------------------------------------------------------------------- the re-check


def is_box_document(doc: Any) -> bool:
    from ..documents.box import KIND

    return isinstance(doc, dict) and doc.get("kind") == KIND


def _validate(doc: Any) -> Any:
    from ..documents.box import BoxDocument
    from ..documents.files import MAX_JSON_DEPTH, json_depth
    from .expr import LimitError
    from .recheck import validated

    if json_depth(doc) > MAX_JSON_DEPTH:
        raise LimitError(f"the document is nested deeper than {MAX_JSON_DEPTH}")
    return validated(BoxDocument, doc)


def _reject(where: str, what: str, why: str) -> Line:
    return Line(where, "-", REJECTED, what, why)


def recheck_box_document(doc: Any) -> RecheckReport:
    """Re-check a box document (a parsed JSON object); see the module docstring."""
    from ..documents.serial import sha256_of, to_jsonable
    from ..settings import READINGS
    from .recheck import recheck_check_document

    model = _validate(doc)
    design = bound_design(doc, model.design_sha256, "<box document>")
    if isinstance(design, RecheckReport):
        return design
    readings = model.readings
    if len(set(readings)) != len(readings) or not set(readings) <= set(READINGS):
        raise CertificateError(f"readings: distinct readings of {READINGS}")
    from ..theory import dependencies, registry

    specs = registry.conditions(design.formulation.kind)
    known = tuple(c.id for c in specs)
    scope = tuple(model.scope)
    if not set(scope) <= set(known) or dependencies.closure(specs, scope) != scope:
        raise CertificateError(
            f"scope: conditions of the {design.formulation.kind} formulation, in its order, "
            "closed under depends_on"
        )
    key, lo, hi = model.key, model.lo, model.hi
    try:
        check_box_spec(design, key, lo, hi)
    except BoxError as exc:
        raise CertificateError(f"box: {exc}") from None
    lines: list[Line] = []
    verdicts: dict[float, dict[tuple[str, str], str]] = {}
    values = [p.value for p in model.probes]
    if len(set(values)) != len(values) or hi not in values:
        lines.append(_reject("box probes", "the probes", "distinct values, the box's upper end among them"))
    inner = 0
    for p in model.probes:
        where = f"box probe {key} = {p.value!r}"
        if not (lo <= p.value <= hi) or not math.isfinite(p.value):
            lines.append(_reject(where, "the probe", "outside the box"))
            continue
        try:
            variant = design.replace(key, p.value)
        except DesignError as exc:
            lines.append(_reject(where, "the probe", f"not a valid design: {exc}"))
            continue
        check = p.check
        if check.get("design_file") != variant.raw or check.get("design_sha256") != sha256_of(variant.raw):
            lines.append(_reject(where, "its check document", "not of the design with that one change"))
            continue
        if check.get("readings") != readings:
            lines.append(_reject(where, "its check document", "not in the document's readings"))
            continue
        sub = recheck_check_document(check, scope=None if scope == known else frozenset(scope))
        bad = next((x for x in sub.lines if x.status == REJECTED), None)
        if bad is not None:
            lines.append(
                _reject(where, "its check document", f"{bad.condition}[{bad.reading}]: {bad.message}")
            )
            continue
        inner += len(sub.lines)
        ok = {(x.condition, x.reading) for x in sub.lines if x.status == VERIFIED}
        verdicts[p.value] = {
            (c["id"], r): rd["claim"] if (c["id"], r) in ok else UNDECIDED
            for c in check["conditions"]
            for r, rd in c["readings"].items()
        }
        lines.append(Line(where, "-", VERIFIED, f"{len(sub.lines)} claims of its check", "re-checked"))
    if any(x.status == REJECTED for x in lines):
        return RecheckReport(tuple(lines))
    mine = to_jsonable(entries_for(design, key, lo, hi, readings, verdicts, scope))
    theirs = [e.model_dump() for e in model.conditions]
    by = {(e["condition"], e["reading"]): e for e in theirs}
    if sorted(by) != sorted((e["condition"], e["reading"]) for e in mine) or len(by) != len(theirs):
        lines.append(
            _reject("box conditions", "the entries", "not one per condition and reading of the registry")
        )
        return RecheckReport(tuple(lines))
    for e in mine:
        k = (e["condition"], e["reading"])
        if by[k] != e:
            diff = next(f for f in e if by[k].get(f) != e[f])
            lines.append(
                Line(
                    k[0], k[1], REJECTED, f"its box claim ({e['route']})", f"{diff} differs from the kernel's"
                )
            )
        else:
            got = f"{e['verdict']}: holds on {e['holds_on']}, its claim fails on {e['fails_on']}"
            lines.append(Line(k[0], k[1], VERIFIED, f"its box claim ({e['route']})", got))
    notes = (f"{inner} claims of the embedded check documents re-checked",)
    return RecheckReport(tuple(lines), notes)
