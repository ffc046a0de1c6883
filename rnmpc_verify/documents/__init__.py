"""Typed, versioned documents: design, check, report, trajectory (one module each).

Each module ``documents.<kind>`` defines ``MODEL``, a pydantic model with a ``schema_version``
field (or a class ``<Kind>Document``). :func:`model_for` finds it by name, so a kind whose module
is not written yet is reported as such; :func:`schema_text` is what ``rnmpc-verify schema KIND``
prints and what ``rnmpc_verify/schemas/<kind>.schema.json`` holds.
"""

from __future__ import annotations

import importlib
import json
from typing import Any

from ..errors import RnmpcError

__all__ = ["KINDS", "DocumentError", "model_for", "schema_text", "schema_path"]

KINDS = ("design", "check", "report", "trajectory", "tolerance", "box", "atlas")


class DocumentError(RnmpcError, ValueError):
    """A document kind is unknown or its model is not available."""


def model_for(kind: str) -> Any:
    """The pydantic model of document ``kind``."""
    if kind not in KINDS:
        raise DocumentError(f"schema: unknown document kind {kind!r}; kinds are {', '.join(KINDS)}")
    name = f"{__name__}.{kind}"
    try:
        mod = importlib.import_module(name)
    except ModuleNotFoundError as exc:
        if exc.name != name:
            raise
        raise DocumentError(
            f"schema: the {kind} document model is not present yet (rnmpc_verify/documents/{kind}.py)"
        ) from None
    model = getattr(mod, "MODEL", None) or getattr(mod, f"{kind.capitalize()}Document", None)
    if model is None or not hasattr(model, "model_json_schema"):
        raise DocumentError(f"schema: rnmpc_verify/documents/{kind}.py defines no MODEL")
    return model


def schema_text(kind: str) -> str:
    """The JSON Schema of document ``kind``, as committed under ``rnmpc_verify/schemas``."""
    return json.dumps(model_for(kind).model_json_schema(), indent=2, sort_keys=True) + "\n"


def schema_path(kind: str) -> Any:
    from importlib import resources

    return resources.files("rnmpc_verify.schemas").joinpath(f"{kind}.schema.json")
