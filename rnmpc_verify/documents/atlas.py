"""The atlas document (``rnmpc-verify atlas FILE --x KEY=LO:HI --y KEY=LO:HI -o DIR``: the file
``DIR/atlas.json``), a versioned pydantic model.

It carries the design file, the two axes and, per row (the design with the y key set to the row's
value), the name and sha256 of the row's box document (``DIR/row-NN.json``, a box document of the x
key: :mod:`.box`) and the row's cells. ``recheck DIR/atlas.json`` re-checks every row's box
document, binds it to the design with that one key changed, and derives every cell again
(:mod:`rnmpc_verify.kernel.atlas`): nothing a cell states is read from the document.
"""

from __future__ import annotations

from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field

__all__ = ["SCHEMA_VERSION", "KIND", "INDEX", "AtlasDocument", "MODEL", "atlas_document", "row_file"]

SCHEMA_VERSION = "1"
KIND = "rnmpc-verify atlas"
INDEX = "atlas.json"
_KEY = r"^[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z_][A-Za-z0-9_]*){1,3}$"


class _Doc(BaseModel):
    # strict: a number written as a string is refused, not converted (the kernel reads the JSON)
    model_config = ConfigDict(extra="forbid", strict=True)


class CellDoc(_Doc):
    lo: float
    hi: float
    verdict: Literal["holds", "refuted", "undecided"]
    conditions: list[str] = Field(max_length=256)


class RowDoc(_Doc):
    value: float
    box_file: str = Field(pattern=r"^row-[0-9]{2}\.json$")
    box_sha256: str = Field(pattern=r"^[0-9a-f]{64}$")
    cells: list[CellDoc] = Field(min_length=1, max_length=1024)


class AtlasDocument(_Doc):
    """A 2-D slice of the design space: rows of boxes of the x key, each cell's verdict derived."""

    kind: Literal["rnmpc-verify atlas"]
    schema_version: Literal["1"]
    toolkit_version: str = Field(pattern=r"^[0-9]{1,4}(\.[0-9]{1,4}){0,3}([a-z]+[0-9]{0,4})?$")
    design_sha256: str = Field(pattern=r"^[0-9a-f]{64}$")
    design_file: dict[str, Any]
    x_key: str = Field(max_length=200, pattern=_KEY)
    x_lo: float
    x_hi: float
    y_key: str = Field(max_length=200, pattern=_KEY)
    y_lo: float
    y_hi: float
    readings: list[str] = Field(min_length=1, max_length=8)
    #: the conditions mapped, in the registry's order, closed under depends_on (every row's box's)
    scope: list[str] = Field(min_length=1, max_length=64)
    rows: list[RowDoc] = Field(min_length=1, max_length=16)


MODEL = AtlasDocument


def row_file(i: int) -> str:
    return f"row-{i:02d}.json"


def atlas_document(a: Any, box_docs: list[dict[str, Any]]) -> dict[str, Any]:
    """The JSON form of a :class:`rnmpc_verify.atlas.Atlas` whose rows' box documents are
    ``box_docs`` (written beside it as :func:`row_file`)."""
    from .serial import design_binding, sha256_of, to_jsonable

    return to_jsonable(
        {
            "kind": KIND,
            "schema_version": SCHEMA_VERSION,
            **design_binding(a.design.raw),
            "x_key": a.x.key,
            "x_lo": a.x.lo,
            "x_hi": a.x.hi,
            "y_key": a.y_key,
            "y_lo": a.y_lo,
            "y_hi": a.y_hi,
            "readings": list(a.rows[0].box.readings),
            "scope": list(a.rows[0].box.scope),
            "rows": [
                {
                    "value": r.value,
                    "box_file": row_file(i),
                    "box_sha256": sha256_of(b),
                    "cells": list(r.cells),
                }
                for i, (r, b) in enumerate(zip(a.rows, box_docs, strict=True))
            ],
        }
    )
