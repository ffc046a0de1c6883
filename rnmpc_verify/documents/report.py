"""The report document (``report.json``), a versioned pydantic model.

``report.json`` holds what the report shows, so that the HTML and Markdown can be rebuilt from it
alone: the checklist document unchanged under ``checklist`` (what ``rnmpc-verify recheck``
re-verifies), the closed-loop comparison under ``comparison``, the derivations as presentation
MathML under ``formulas`` (condition id -> reading -> name -> MathML), and the metadata under
``report``. Readers validate with :meth:`ReportDocument.model_validate`; a document of another
``schema_version`` is refused by name.
"""

from __future__ import annotations

from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field

__all__ = ["ReportDocument", "ReportMeta", "FigureRef", "RecheckSummary", "REPORT_SCHEMA_VERSION"]

REPORT_SCHEMA_VERSION: Literal["rnmpc-verify-report/2"] = "rnmpc-verify-report/2"


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class FigureRef(_Strict):
    path: str = Field(description="relative to the report directory")
    caption: str = ""


class RecheckSummary(_Strict):
    """The kernel's bound re-check of the check document when the report was written, in claims
    (condition, reading): verified, failed (rejected), skipped (unverified); failures names each
    rejection."""

    verified: int = 0
    failed: int = 0
    skipped: int = 0
    failures: list[str] = Field(default_factory=list)


class ReportMeta(_Strict):
    tool: Literal["rnmpc-verify"] = "rnmpc-verify"
    version: str
    generated: str = Field(description="ISO 8601 time the report was written (UTC)")
    design: str
    source: str | None = None
    options: dict[str, Any] = Field(default_factory=dict)
    timings_s: dict[str, float] = Field(default_factory=dict)
    recheck: RecheckSummary = Field(default_factory=RecheckSummary)
    figures: list[FigureRef] = Field(default_factory=list)


class ReportDocument(_Strict):
    """``report.json``: see the module docstring."""

    schema_version: Literal["rnmpc-verify-report/2"] = REPORT_SCHEMA_VERSION
    report: ReportMeta
    checklist: dict[str, Any] = Field(description="the check document (check --format json)")
    comparison: dict[str, Any] | None = Field(
        default=None, description="RNMPC vs DVA: world, seeds and one run per seed; null: not run"
    )
    formulas: dict[str, dict[str, dict[str, str]]] = Field(
        default_factory=dict, description="condition id -> reading -> name -> presentation MathML"
    )
    proofs: dict[str, Any] | None = Field(
        default=None,
        description="the proof run of `rnmpc-verify prove` (obligations.ProofRun.to_dict); null: not run",
    )
    campaign: dict[str, Any] | None = Field(
        default=None, description="the campaign section (campaign.report); null: no --campaign"
    )
    repaired: dict[str, Any] | None = Field(
        default=None,
        description="paper formulation vs repaired design (report.repaired); null: no --repaired",
    )
    atlas: dict[str, Any] | None = Field(
        default=None,
        description="the atlas's axes and rows with their cells, re-checked (atlas/atlas.json beside "
        "it, with its rows' box documents); null: no --atlas",
    )
