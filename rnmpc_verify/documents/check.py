"""The check document (``rnmpc-verify check --format json``), a versioned pydantic model.

Besides the conditions it carries what a re-check needs to rebuild every claim: the design file
itself (file units, as validated), the sha256 of its canonical JSON, the schema version and the
toolkit version that wrote it.
"""

from __future__ import annotations

from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field

from .serial import design_binding

__all__ = [
    "SCHEMA_VERSION",
    "ReadingDoc",
    "RestsOn",
    "ConditionDoc",
    "CheckDocument",
    "MODEL",
    "document_header",
]

#: 2: a reading's verdict may be "not established"; its own claim's verdict and the premises it
#: rests on are fields of their own; a margin is a pair (margin: certified, margin_found)
#: 3: a margin carries its unit, the quantity it is measured on and the bound a relative figure
#: divides by (margin_unit, margin_quantity, margin_relative_to)
#: 4: an interval certificate's region is one tree in preorder (``tree``), not a list of leaf
#: paths (``leaves``)
SCHEMA_VERSION = "4"


class _Doc(BaseModel):
    model_config = ConfigDict(extra="forbid")


class RestsOn(_Doc):
    """A premise (a condition of ``depends_on``) that does not hold in the reading."""

    condition: str = Field(max_length=200)
    verdict: Literal["fails", "inconclusive", "not established", "not checked"]


class ReadingDoc(_Doc):
    """One condition in one reading: ``verdict`` with its dependencies applied (``not
    established``: the own claim holds, a premise in ``rests_on`` does not), ``claim`` the own
    claim's verdict."""

    verdict: Literal["holds", "fails", "inconclusive", "not established"]
    claim: Literal["holds", "fails", "inconclusive"]
    rests_on: list[RestsOn] = Field(max_length=64)
    values: dict[str, Any]
    margin: float | str | None
    #: the best room found (sampling, optimisation: an upper bound on the true room); the
    #: margin is the certified lower bound
    margin_found: float | str | None
    #: the margin's unit (m, rad, deg/s, s, steps, 1: dimensionless, state-norm, mixed), the
    #: quantity it is measured on, and the path ("evidence.rhs", "values.n_max") of the bound in
    #: the same unit that a relative figure divides by; all three are the condition's own
    #: declaration, rebuilt by recheck
    margin_unit: str | None = Field(max_length=40)
    margin_quantity: str | None = Field(max_length=400)
    margin_relative_to: str | None = Field(max_length=80)
    evidence: dict[str, Any]
    fix: list[Any]
    derivation: dict[str, str]
    summary: str


class ConditionDoc(_Doc):
    id: str = Field(max_length=200)
    title: str
    equation: str
    statement: str
    depends_on: list[str]
    readings: dict[str, ReadingDoc]
    no_design_can: dict[str, Any] | None = None


class CheckDocument(_Doc):
    """Every condition of the paper for one design, with the design it was computed for."""

    schema_version: Literal["4"]
    toolkit_version: str = Field(pattern=r"^[0-9]{1,4}(\.[0-9]{1,4}){0,3}([a-z]+[0-9]{0,4})?$")
    design_sha256: str = Field(pattern=r"^[0-9a-f]{64}$")
    design_file: dict[str, Any]
    design: dict[str, Any]
    readings: list[str]
    terminal_parameters: dict[str, Any]
    conditions: list[ConditionDoc]
    fix_status: Literal["advice"] = Field(
        "advice",
        description="each reading's `fix` is the writer's advice: recheck rebuilds no fix, and "
        "prints 'fixes: not verified'",
    )
    most_useful_change: dict[str, Any] | None = Field(
        None,
        description="the smallest practical single-parameter change that makes the most failing "
        "(condition, reading) pairs hold, or the advice to use repair; advisory, not re-checked",
    )


MODEL = CheckDocument


def document_header(design: Any) -> dict[str, Any]:
    """The fields that bind a check document to its design and to the toolkit that wrote it."""
    return {"schema_version": SCHEMA_VERSION, **design_binding(design.raw), "fix_status": "advice"}
