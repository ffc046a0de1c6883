"""The design document: the design file's model (``[vehicle]``, ``[limits]``, ...) with a
``schema_version``; the TOML file may omit it (it defaults to the current version)."""

from __future__ import annotations

from typing import Literal

from ..design import DesignFileModel
from .serial import sha256_of

__all__ = ["SCHEMA_VERSION", "DesignDocument", "MODEL", "design_sha256"]

SCHEMA_VERSION = "1"


class DesignDocument(DesignFileModel):
    """A design file, as ``rnmpc_verify.design.load_design`` validates it."""

    schema_version: Literal["1"] = "1"


MODEL = DesignDocument


def design_sha256(raw: dict) -> str:
    """sha256 of the canonical JSON of a design file's dictionary (file units)."""
    return sha256_of(raw)
