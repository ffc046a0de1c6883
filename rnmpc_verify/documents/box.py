"""The box document (``rnmpc-verify check FILE --box KEY=LO:HI --format json``), a versioned
pydantic model.

It carries the design file, the box, a check document of the design at each probe (the key
changed, nothing else) and, per condition and reading, what the box proves: its route, its
verdict over the box, the sub-boxes where its own claim holds and fails and where its verdict
(premises applied) holds, and the first refuted value. ``recheck`` re-checks every probe's check
document, binds it to the design with that one key changed, and derives every entry again
(:mod:`rnmpc_verify.kernel.box`): nothing an entry states is read from the document.
"""

from __future__ import annotations

from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field

__all__ = ["SCHEMA_VERSION", "KIND", "BoxDocument", "MODEL", "box_document"]

SCHEMA_VERSION = "1"
KIND = "rnmpc-verify box"


class _Doc(BaseModel):
    # strict: a number written as a string is refused, not converted (the kernel reads the JSON)
    model_config = ConfigDict(extra="forbid", strict=True)


class ProbeDoc(_Doc):
    value: float
    check: dict[str, Any]


Pieces = list[list[float]]


class EntryDoc(_Doc):
    condition: str = Field(max_length=200)
    reading: str = Field(max_length=40)
    route: Literal["point", "monotone", "closed_form", "none"]
    route_notes: list[str] = Field(max_length=64)
    fixed: str = Field(max_length=2000)
    verdict: Literal["holds", "fails", "not established", "inconclusive"]
    claim: Literal["holds", "fails", "inconclusive"]
    claim_holds_on: Pieces = Field(max_length=256)
    holds_on: Pieces = Field(max_length=256)
    fails_on: Pieces = Field(max_length=256)
    refuted_at: float | None


class BoxDocument(_Doc):
    """What every condition is proved to do for every value of one key in a box, with the evidence."""

    kind: Literal["rnmpc-verify box"]
    schema_version: Literal["1"]
    toolkit_version: str = Field(pattern=r"^[0-9]{1,4}(\.[0-9]{1,4}){0,3}([a-z]+[0-9]{0,4})?$")
    design_sha256: str = Field(pattern=r"^[0-9a-f]{64}$")
    design_file: dict[str, Any]
    key: str = Field(max_length=200, pattern=r"^[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z_][A-Za-z0-9_]*){1,3}$")
    lo: float
    hi: float
    readings: list[str] = Field(min_length=1, max_length=8)
    #: the conditions checked, in the registry's order, closed under depends_on
    scope: list[str] = Field(min_length=1, max_length=64)
    probes: list[ProbeDoc] = Field(min_length=1, max_length=64)
    conditions: list[EntryDoc] = Field(min_length=1, max_length=256)


MODEL = BoxDocument


def box_document(b: Any) -> dict[str, Any]:
    """The JSON form of a :class:`rnmpc_verify.box.BoxResult`."""
    from .serial import design_binding, to_jsonable

    raw = b.design.raw
    return to_jsonable(
        {
            "kind": KIND,
            "schema_version": SCHEMA_VERSION,
            **design_binding(raw),
            "key": b.box.key,
            "lo": b.box.lo,
            "hi": b.box.hi,
            "readings": list(b.readings),
            "scope": list(b.scope),
            "probes": [{"value": v, "check": cl.to_json()} for v, cl in b.probes],
            "conditions": list(b.entries),
        }
    )
