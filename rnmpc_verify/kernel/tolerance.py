"""``recheck`` of a tolerance document (:mod:`rnmpc_verify.documents.tolerance`).

Nothing the document states is trusted:

1. The design file is validated and must hash to ``design_sha256``; the targets must be
   conditions of its formulation, and each key's value the file's.
2. Every decided value's check document must be of the design with that one key changed, and
   nothing else (its design file is rebuilt here and compared), and is re-checked claim by claim
   (:func:`.recheck.recheck_check_document`, scoped to the targets and every condition they rest
   on, a set computed here from the registry).
3. The outcome of each value is re-derived from the re-checked verdicts: ``holds`` needs every
   target to hold in every reading; ``refuted`` a verified ``fails`` of the named condition (a
   target or a premise of one); ``invalid`` that the varied design file is refused by the
   validator here; ``gap`` only a re-checked document (it claims nothing).
4. The ends are ordered: lower outside < lower inside <= the file's value <= upper inside <
   upper outside.

The probes between the ends are the search's trail and are not re-checked; the values between two
probes are not claimed (the report says so).
"""

from __future__ import annotations

from typing import Any

from ..errors import CertificateError, DesignError
from .recheck import REJECTED, VERIFIED, Line, RecheckReport, bound_design, recheck_check_document

__all__ = ["recheck_tolerance_document", "is_tolerance_document"]


def is_tolerance_document(doc: Any) -> bool:
    from ..documents.tolerance import KIND

    return isinstance(doc, dict) and doc.get("kind") == KIND


class _Bad(Exception):
    pass


def _validate(doc: Any) -> Any:
    from ..documents.files import MAX_JSON_DEPTH, json_depth
    from ..documents.tolerance import ToleranceDocument
    from .expr import LimitError
    from .recheck import validated

    if json_depth(doc) > MAX_JSON_DEPTH:
        raise LimitError(f"the document is nested deeper than {MAX_JSON_DEPTH}")
    return validated(ToleranceDocument, doc)


def _verdicts(check: dict[str, Any]) -> dict[tuple[str, str], tuple[str, str]]:
    return {
        (c["id"], r): (rd["verdict"], rd["claim"])
        for c in check["conditions"]
        for r, rd in c["readings"].items()
    }


def _value(
    design: Any, key: str | None, vdoc: Any, targets: list[str], readings: list[str], scope: frozenset[str]
) -> tuple[str, list[Line]]:
    """The re-derived outcome of one decided value, and the lines of its check document."""
    from ..documents.serial import sha256_of

    try:
        variant = design if key is None else design.replace(key, vdoc.value)
    except DesignError:
        if vdoc.outcome != "invalid" or vdoc.check is not None:
            raise _Bad(
                f"{key} = {vdoc.value!r} is not a valid design, the document says {vdoc.outcome}"
            ) from None
        return "invalid", []
    if vdoc.check is None:
        raise _Bad(f"{vdoc.outcome} at {key} = {vdoc.value!r} with no check document (the design is valid)")
    check = vdoc.check
    if check.get("design_file") != variant.raw or check.get("design_sha256") != sha256_of(variant.raw):
        raise _Bad(f"the check document at {key} = {vdoc.value!r} is not of the design with that one change")
    if check.get("readings") != readings:
        raise _Bad(f"the check document at {key} = {vdoc.value!r} is not in the document's readings")
    sub = recheck_check_document(check, scope=scope)
    if sub.exit_code != 0 and vdoc.outcome != "gap":
        bad = next(x for x in sub.lines if x.status != VERIFIED)
        raise _Bad(f"at {key} = {vdoc.value!r}: {bad.condition}[{bad.reading}] {bad.status}: {bad.message}")
    if any(x.status == REJECTED for x in sub.lines):
        bad = next(x for x in sub.lines if x.status == REJECTED)
        raise _Bad(f"at {key} = {vdoc.value!r}: {bad.condition}[{bad.reading}] rejected: {bad.message}")
    from ..theory import registry

    got = _verdicts(check)
    # a condition is judged in the readings it has (not every one has every reading)
    pairs = [(c, r) for c in targets for r in readings if r in registry.get(c).readings]
    if all(got.get(k, ("", ""))[0] == "holds" for k in pairs):
        outcome = "holds"
    elif vdoc.condition in scope and any(
        got.get((vdoc.condition, r), ("", ""))[1] == "fails" for r in readings
    ):
        outcome = "refuted"
    else:
        outcome = "gap"
    if outcome != vdoc.outcome:
        raise _Bad(
            f"at {key} = {vdoc.value!r} the re-checked verdicts give {outcome}, "
            f"the document says {vdoc.outcome}"
        )
    return outcome, list(sub.lines)


def recheck_tolerance_document(doc: Any) -> RecheckReport:
    """Re-check a tolerance document (a parsed JSON object); see the module docstring."""
    from ..settings import READINGS
    from ..theory import dependencies, registry
    from ..tolerance import ToleranceError, param_value

    model = _validate(doc)
    design = bound_design(doc, model.design_sha256, "<tolerance document>")
    if isinstance(design, RecheckReport):
        return design
    kind = design.formulation.kind
    known = registry.ids(kind)
    targets, readings = model.targets, model.readings
    if len(set(targets)) != len(targets) or not set(targets) <= set(known):
        raise CertificateError(f"targets: distinct conditions of the {kind} formulation")
    if len(set(readings)) != len(readings) or not set(readings) <= set(READINGS):
        raise CertificateError(f"readings: distinct readings of {READINGS}")
    if any(not set(registry.get(c).readings) & set(readings) for c in targets):
        raise CertificateError("targets: a target has none of the document's readings")
    scope = frozenset(dependencies.closure(registry.conditions(kind), targets))
    lines: list[Line] = []
    inner = 0

    def one(where: str, key: str | None, vdoc: Any) -> str | None:
        nonlocal inner
        try:
            outcome, sub = _value(design, key, vdoc, targets, readings, scope)
        except _Bad as exc:
            lines.append(Line(where, "-", REJECTED, "the value's check document", str(exc)))
            return None
        inner += len(sub)
        lines.append(
            Line(where, "-", VERIFIED, f"{len(sub)} claims of its check", f"{outcome} at {vdoc.value!r}")
        )
        return outcome

    base = one("tolerance base", None, model.base)
    for p in model.parameters:
        try:
            v0 = param_value(design, p.key)
        except ToleranceError as exc:
            raise CertificateError(f"parameters: {exc}") from None
        if v0 != p.value or type(v0) is not type(p.value):
            lines.append(
                Line(
                    f"tolerance {p.key}",
                    "-",
                    REJECTED,
                    "the file's value",
                    f"the file has {v0!r}, the document {p.value!r}",
                )
            )
            continue
        sides = [e.side for e in p.ends]
        if (base == "holds") != (sides == ["lower", "upper"]) or (base != "holds" and sides):
            lines.append(
                Line(
                    f"tolerance {p.key}",
                    "-",
                    REJECTED,
                    "the ends",
                    "two ends (lower, upper) exactly when the file's value holds",
                )
            )
            continue
        for e in p.ends:
            where = f"tolerance {p.key} {e.side}"
            got_in = one(f"{where} inside", p.key, e.inside)
            if got_in is not None and got_in != "holds":
                lines.append(Line(where, "-", REJECTED, "the inside value", f"{got_in} at the inside value"))
            if (e.outside is None) != (e.kind == "searched"):
                lines.append(
                    Line(
                        where,
                        "-",
                        REJECTED,
                        "the end",
                        "an outside value exactly when the end is not 'searched'",
                    )
                )
                continue
            a, b = (e.inside.value, None if e.outside is None else e.outside.value)
            up = e.side == "upper"
            ordered = (v0 <= a if up else a <= v0) and (b is None or (a < b if up else b < a))
            if not ordered:
                lines.append(
                    Line(
                        where,
                        "-",
                        REJECTED,
                        "the order",
                        f"the values {a!r}, {b!r} are not ordered about {v0!r}",
                    )
                )
            if e.outside is not None:
                got_out = one(f"{where} outside", p.key, e.outside)
                if got_out is not None and got_out != e.kind:
                    lines.append(
                        Line(where, "-", REJECTED, "the outside value", f"{got_out}, the end says {e.kind}")
                    )
    notes = (
        f"{inner} claims of the embedded check documents re-checked",
        "only the decided values are claimed: the values between them are not proved",
    )
    return RecheckReport(tuple(lines), notes)
