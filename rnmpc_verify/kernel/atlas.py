"""What an atlas row shows (:mod:`rnmpc_verify.atlas`), derived here from a box's entries, and
``recheck`` of an atlas document (:mod:`rnmpc_verify.documents.atlas`).

A row of the atlas is the box of the x key (:mod:`.box`) on the design with the y key set to the
row's value, in the atlas's readings over its conditions. :func:`cells` cuts the box at every end
of every entry's intervals and at every probe, and gives each piece the box verdict of the designs
in it:

=============  ===================================================================================
``holds``      every condition, premises applied, holds at every value of the closed piece
``refuted``    one condition's own claim is refuted at every value of the piece (a piece lies
               inside a refuted interval or is a refuted value); the conditions are named
``undecided``  neither; the conditions not proved on the piece are named
=============  ===================================================================================

Neighbouring pieces with the same verdict naming the same conditions are one cell. A value where
the box is cut becomes a cell of its own where its verdict differs from that of every cell that
contains it (a refuted probe, a condition held at one value, the value where two intervals meet).
Nothing is claimed between two rows: a row is the design at that y value exactly.

The re-check of a document: its design file validates and hashes to ``design_sha256``; the y key is
a real number of the file; the rows' values are distinct, sorted and in [y_lo, y_hi]; each row's
box document (a file beside the atlas's, named by the row and bound by its sha256) is of the design
with the y key changed and nothing else, spans the document's x box in its readings over its
conditions, and re-checks with no rejected line (:func:`.box.recheck_box_document`, which derives
every entry again); then each row's cells are derived here from those entries and compared.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from itertools import pairwise
from pathlib import Path
from typing import Any

from ..errors import CertificateError, DesignError, RnmpcError
from .recheck import REJECTED, VERIFIED, Line, RecheckReport, bound_design

__all__ = [
    "AtlasError",
    "HOLDS",
    "REFUTED",
    "UNDECIDED",
    "cells",
    "check_y_spec",
    "is_atlas_document",
    "recheck_atlas_document",
]

HOLDS, REFUTED, UNDECIDED = "holds", "refuted", "undecided"


class AtlasError(RnmpcError):
    """An atlas the command cannot draw (exit 2, one line)."""


def check_y_spec(design: Any, key: str, x_key: str, lo: float, hi: float) -> None:
    """The y axis against the design: a real number of the file other than the x key, finite
    ends lo <= hi, both of them valid designs."""
    if key == x_key:
        raise AtlasError(f"--y {key}: the y key must differ from the x key")
    node: Any = design.raw
    for part in key.split("."):
        node = node.get(part) if isinstance(node, dict) else None
    if isinstance(node, bool) or not isinstance(node, float):
        what = "an integer" if isinstance(node, int) and not isinstance(node, bool) else "no real number"
        raise AtlasError(f"--y {key}: the design file has {what} at {key} (a row is a real value)")
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise AtlasError(f"--y {key}: LO and HI must be finite")
    if not lo <= hi:
        raise AtlasError(f"--y {key}: LO = {lo!r} > HI = {hi!r}")
    for end in (lo, hi):
        try:
            design.replace(key, end)
        except DesignError as exc:
            raise AtlasError(f"--y {key}: {end!r} is not a valid design ({exc})") from None


Interval = tuple[float, float]


def _covers(xs: Sequence[Sequence[float]], a: float, b: float) -> bool:
    """[a, b] lies in one of the intervals xs (a point: it is a member of one)."""
    return any(c <= a and b <= d for c, d in xs)


def _name(e: Mapping[str, Any]) -> str:
    return f"{e['condition']}[{e['reading']}]"


def _verdict(entries: Sequence[Mapping[str, Any]], a: float, b: float) -> dict[str, Any]:
    bad = [e for e in entries if _covers(e["fails_on"], a, b)]
    if bad:
        return {"verdict": REFUTED, "conditions": [_name(e) for e in bad]}
    short = [e for e in entries if not _covers(e["holds_on"], a, b)]
    if not short:
        return {"verdict": HOLDS, "conditions": []}
    return {"verdict": UNDECIDED, "conditions": [_name(e) for e in short]}


def cells(
    entries: Sequence[Mapping[str, Any]], lo: float, hi: float, probes: Sequence[float]
) -> list[dict[str, Any]]:
    """The cells of one row (module docstring): ``{"lo", "hi", "verdict", "conditions"}``, sorted
    by (lo, hi), the pieces covering [lo, hi] and the values that differ from their pieces."""
    ends = {lo, hi, *(v for v in probes if lo <= v <= hi)}
    for e in entries:
        for field in ("holds_on", "fails_on", "claim_holds_on"):
            for c, d in e[field]:
                ends.update(v for v in (c, d) if lo <= v <= hi)
    grid = sorted(ends)
    out: list[dict[str, Any]] = []
    pieces: list[tuple[float, float, dict[str, Any]]] = []
    for a, b in pairwise(grid):
        v = _verdict(entries, a, b)
        if pieces and pieces[-1][2] == v:  # the same verdict, naming the same conditions: one cell
            pieces[-1] = (pieces[-1][0], b, v)
        else:
            pieces.append((a, b, v))
    for a, b, v in pieces:
        out.append({"lo": a, "hi": b, **v})
    for p in grid:  # a one-value box is its one value
        v = _verdict(entries, p, p)
        around = [w for a, b, w in pieces if a <= p <= b]
        if all(w != v for w in around):
            out.append({"lo": p, "hi": p, **v})
    return sorted(out, key=lambda c: (c["lo"], c["hi"]))


# --------------------------------------------------------------------------- the re-check


def is_atlas_document(doc: Any) -> bool:
    from ..documents.atlas import KIND

    return isinstance(doc, dict) and doc.get("kind") == KIND


def _validate(doc: Any) -> Any:
    from ..documents.atlas import AtlasDocument
    from ..documents.files import MAX_JSON_DEPTH, json_depth
    from .expr import LimitError
    from .recheck import validated

    if json_depth(doc) > MAX_JSON_DEPTH:
        raise LimitError(f"the document is nested deeper than {MAX_JSON_DEPTH}")
    return validated(AtlasDocument, doc)


def _reject(where: str, what: str, why: str) -> Line:
    return Line(where, "-", REJECTED, what, why)


def recheck_atlas_document(doc: Any, folder: str | Path) -> RecheckReport:
    """Re-check an atlas document (a parsed JSON object) whose row files lie in ``folder``; see
    the module docstring."""
    from ..documents.files import load_json
    from ..documents.serial import sha256_of, to_jsonable
    from .box import BoxError, check_box_spec, recheck_box_document
    from .recheck import MAX_FILE_BYTES

    model = _validate(doc)
    design = bound_design(doc, model.design_sha256, "<atlas document>")
    if isinstance(design, RecheckReport):
        return design
    try:
        check_y_spec(design, model.y_key, model.x_key, model.y_lo, model.y_hi)
        check_box_spec(design, model.x_key, model.x_lo, model.x_hi)
    except (AtlasError, BoxError) as exc:
        raise CertificateError(f"axes: {exc}") from None
    from ..settings import READINGS
    from ..theory import dependencies, registry

    specs = registry.conditions(design.formulation.kind)
    scope, readings = list(model.scope), list(model.readings)
    if not set(scope) <= {c.id for c in specs} or list(dependencies.closure(specs, scope)) != scope:
        raise CertificateError(
            f"scope: conditions of the {design.formulation.kind} formulation, in its order, "
            "closed under depends_on"
        )
    if len(set(readings)) != len(readings) or not set(readings) <= set(READINGS):
        raise CertificateError(f"readings: distinct readings of {READINGS}")
    values = [r.value for r in model.rows]
    if values != sorted(set(values)) or not all(model.y_lo <= v <= model.y_hi for v in values):
        raise CertificateError("rows: distinct values in increasing order, each in [y_lo, y_hi]")
    if len({r.box_file for r in model.rows}) != len(model.rows):
        raise CertificateError("rows: each row's box in a file of its own")
    lines: list[Line] = []
    inner = 0
    for r in model.rows:
        where = f"atlas row {model.y_key} = {r.value!r}"
        try:
            variant = design.replace(model.y_key, r.value)
        except DesignError as exc:
            lines.append(_reject(where, "the row", f"not a valid design: {exc}"))
            continue
        try:
            box = load_json(Path(folder) / r.box_file, CertificateError, MAX_FILE_BYTES)
        except CertificateError as exc:
            lines.append(_reject(where, "its box document", str(exc)))
            continue
        if not isinstance(box, dict) or sha256_of(box) != r.box_sha256:
            lines.append(_reject(where, f"its box document {r.box_file}", "not the one the atlas names"))
            continue
        if box.get("design_file") != variant.raw or box.get("design_sha256") != sha256_of(variant.raw):
            lines.append(_reject(where, "its box document", "not of the design with that one change"))
            continue
        if (box.get("key"), box.get("lo"), box.get("hi")) != (model.x_key, model.x_lo, model.x_hi):
            lines.append(_reject(where, "its box document", "not a box of the atlas's x axis"))
            continue
        if box.get("readings") != readings or box.get("scope") != scope:
            lines.append(_reject(where, "its box document", "not of the atlas's readings and conditions"))
            continue
        try:
            sub = recheck_box_document(box)
        except RnmpcError as exc:
            lines.append(_reject(where, "its box document", str(exc)))
            continue
        bad = next((x for x in sub.lines if x.status == REJECTED), None)
        if bad is not None:
            lines.append(_reject(where, "its box document", f"{bad.condition}[{bad.reading}]: {bad.message}"))
            continue
        inner += len(sub.lines)
        probes = [p["value"] for p in box["probes"]]
        mine = to_jsonable(cells(box["conditions"], model.x_lo, model.x_hi, probes))
        theirs = [c.model_dump() for c in r.cells]
        if mine != theirs:
            lines.append(_reject(where, "its cells", "not the cells its re-checked box gives"))
            continue
        counts = {v: sum(c["verdict"] == v for c in mine) for v in (HOLDS, REFUTED, UNDECIDED)}
        got = ", ".join(f"{n} {v}" for v, n in counts.items() if n)
        n = f"{len(mine)} cell" + ("" if len(mine) == 1 else "s")
        lines.append(Line(where, "-", VERIFIED, n, f"{got}; its box re-checked"))
    notes = (
        f"{inner} lines of the embedded box documents re-checked",
        "a row is the design at its y value exactly: nothing is claimed between rows",
    )
    return RecheckReport(tuple(lines), notes)
