"""The tolerance document (``rnmpc-verify tolerance --format json``), a versioned pydantic model.

It carries the design file and, for the file's value and for both values of each end of each
key, a check document of the varied design, scoped to the targets and the conditions they rest
on; ``recheck`` re-verifies each of them and binds each to the design with that one key changed.
The probe list (the search's trail) is what the search saw, for a reader; it is not re-checked.
"""

from __future__ import annotations

from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field

__all__ = ["SCHEMA_VERSION", "KIND", "ToleranceDocument", "MODEL", "tolerance_document"]

SCHEMA_VERSION = "1"
KIND = "rnmpc-verify tolerance"


class _Doc(BaseModel):
    # strict: a number written as a string is refused, not converted (the kernel reads the JSON)
    model_config = ConfigDict(extra="forbid", strict=True)


class ProbeDoc(_Doc):
    value: float | int
    outcome: Literal["holds", "refuted", "gap", "invalid"]
    condition: str | None = Field(max_length=200)
    reason: str = Field(max_length=4000)


class ValueDoc(_Doc):
    """One decided value of an end: its check document (None: the design is not valid there)."""

    value: float | int
    outcome: Literal["holds", "refuted", "gap", "invalid"]
    condition: str | None = Field(max_length=200)
    reason: str = Field(max_length=4000)
    check: dict[str, Any] | None


class EndDoc(_Doc):
    side: Literal["lower", "upper"]
    kind: Literal["refuted", "gap", "invalid", "searched"]
    inside: ValueDoc
    outside: ValueDoc | None


class ParameterDoc(_Doc):
    key: str = Field(max_length=200, pattern=r"^[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z_][A-Za-z0-9_]*){1,3}$")
    value: float | int
    ends: list[EndDoc] = Field(max_length=2)
    probes: list[ProbeDoc] = Field(max_length=256)


class ToleranceDocument(_Doc):
    """How far each key may move with every target condition holding, with the evidence."""

    kind: Literal["rnmpc-verify tolerance"]
    schema_version: Literal["1"]
    toolkit_version: str = Field(pattern=r"^[0-9]{1,4}(\.[0-9]{1,4}){0,3}([a-z]+[0-9]{0,4})?$")
    design_sha256: str = Field(pattern=r"^[0-9a-f]{64}$")
    design_file: dict[str, Any]
    targets: list[str] = Field(min_length=1, max_length=64)
    readings: list[str] = Field(min_length=1, max_length=8)
    base: ValueDoc
    parameters: list[ParameterDoc] = Field(min_length=1, max_length=16)


MODEL = ToleranceDocument


def _value(p: Any) -> dict[str, Any]:
    return {**p.to_json(), "check": None if p.checklist is None else p.checklist.to_json()}


def tolerance_document(t: Any) -> dict[str, Any]:
    """The JSON form of a :class:`rnmpc_verify.tolerance.Tolerance`."""
    from .serial import design_binding, to_jsonable

    raw = t.design.raw
    return to_jsonable(
        {
            "kind": KIND,
            "schema_version": SCHEMA_VERSION,
            **design_binding(raw),
            "targets": list(t.targets),
            "readings": list(t.readings),
            "base": _value(t.base),
            "parameters": [
                {
                    "key": p.key,
                    "value": p.value,
                    "ends": [
                        {
                            "side": e.side,
                            "kind": e.kind,
                            "inside": _value(e.inside),
                            "outside": None if e.outside is None else _value(e.outside),
                        }
                        for e in p.ends
                    ],
                    "probes": [q.to_json() for q in p.probes],
                }
                for p in t.parameters
            ],
        }
    )
