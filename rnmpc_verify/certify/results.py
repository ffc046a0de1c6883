"""The checklist's results: one :class:`Condition` per registered condition (its spec and one
:class:`~..theory.common.ReadingResult` per reading) and the :class:`Checklist` of a design, with the
JSON form of the check document (``rnmpc-verify check --format json``)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from ..design import Design
from ..settings import HOLDS
from ..theory.condition import Condition as ConditionSpec

__all__ = ["Condition", "Checklist"]


@dataclass(frozen=True)
class Condition:
    """One condition's results: its spec, one :class:`ReadingResult` per reading (its verdict with
    the dependencies applied, its own claim's beside it), and the flag (``no_design_can``) when no
    design of the paper's formulation satisfies it."""

    spec: ConditionSpec
    readings: dict[str, Any]
    no_design_can: dict[str, Any] | None = None

    @property
    def id(self) -> str:
        return self.spec.id

    def to_json(self) -> dict[str, Any]:
        return {
            "id": self.spec.id,
            "title": self.spec.title,
            "equation": self.spec.equation,
            "statement": self.spec.statement,
            "depends_on": list(self.spec.depends_on),
            "readings": {
                r: {
                    "verdict": res.verdict,
                    "claim": res.claim_verdict,
                    "rests_on": list(res.rests_on),
                    "values": res.values,
                    "margin": res.margin,
                    "margin_found": res.margin_found,
                    "margin_unit": res.margin_unit,
                    "margin_quantity": res.margin_quantity,
                    "margin_relative_to": res.margin_relative_to,
                    "evidence": res.evidence,
                    "fix": list(res.fix),
                    "derivation": res.latex(),
                    "summary": self.spec.summary(res.own()),
                }
                for r, res in self.readings.items()
            },
            "no_design_can": self.no_design_can,
        }


@dataclass(frozen=True)
class Checklist:
    """Every condition of the paper for one design, in the requested readings."""

    design: Design
    readings: tuple[str, ...]
    conditions: tuple[Condition, ...]
    terminal: dict[str, Any] = field(default_factory=dict)
    # the summary's "most useful change" (FixSearch.most_useful); None: not searched or all hold
    most_useful_change: dict[str, Any] | None = None

    def condition(self, cid: str) -> Condition:
        for c in self.conditions:
            if c.id == cid:
                return c
        raise KeyError(cid)

    @property
    def exit_code(self) -> int:
        """0 when every condition holds in every reading checked, else 1."""
        ok = all(res.verdict == HOLDS for c in self.conditions for res in c.readings.values())
        return 0 if ok else 1

    def to_json(self) -> dict[str, Any]:
        from ..documents.check import document_header
        from ..documents.serial import to_jsonable

        return to_jsonable(
            {
                **document_header(self.design),
                "design": self.design.to_dict(),
                "readings": list(self.readings),
                "terminal_parameters": self.terminal,
                "conditions": [c.to_json() for c in self.conditions],
                "most_useful_change": self.most_useful_change,
            }
        )
