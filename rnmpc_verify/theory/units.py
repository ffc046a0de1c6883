"""The unit of a condition's margin and the quantity it is measured on.

Every registered condition declares a :class:`MarginUnit` in its own module (its one home): the
checklist and the re-check stamp it on each result (:meth:`.condition.Condition.with_unit`), the
JSON carries it (``margin_unit``, ``margin_quantity``, ``margin_relative_to``) and the renderers
print it; nothing guesses a unit from the numbers.

A relative figure (margin / |bound|) is shown only where the condition names the bound it is
relative to, ``relative_to = (bound, other)``: two paths into the result (``"evidence.rhs"``,
``"values.n_max"``) such that margin = +-(bound - other), so the bound is in the margin's own
unit (a unit test checks that identity for every closed form).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

__all__ = ["MarginUnit", "UNITS", "unit_label", "lookup"]

#: unit -> how a human output writes it after a number ("" for dimensionless: the word is added)
UNITS: dict[str, str] = {
    "m": "m",
    "rad": "rad",
    "deg": "deg",
    "deg/s": "deg/s",
    "m/s": "m/s",
    "s": "s",
    "steps": "steps",
    # a pure number: a ratio, a Lipschitz constant, a cost or a weight (the costs of (10) are
    # dimensionless numbers of the design's weights)
    "1": "",
    # the paper's state norm ||(x, z, theta)||: metres and radians added in one Euclidean norm
    "state-norm": "state-norm units",
    # the least of several statements in different units (each statement's own is in its name)
    "mixed": "mixed units",
}


@dataclass(frozen=True)
class MarginUnit:
    """``unit`` (a key of :data:`UNITS`), ``quantity`` (what the margin measures, in words) and
    ``relative_to`` (bound, other): the margin is +-(bound - other) with both in ``unit``, so
    margin / |bound| is a relative figure; None: no relative figure."""

    unit: str
    quantity: str
    relative_to: tuple[str, str] | None = None

    def __post_init__(self) -> None:
        if self.unit not in UNITS:
            raise ValueError(f"unknown margin unit {self.unit!r}; units are {', '.join(UNITS)}")
        if not self.quantity.strip():
            raise ValueError("a margin unit names the quantity it is measured on")


def unit_label(unit: Any) -> str:
    """What follows a margin in a human output: "m", "steps", "(dimensionless)", ""."""
    if not isinstance(unit, str) or not unit:
        return ""
    label = UNITS.get(unit, unit)
    return label if label else "(dimensionless)"


def lookup(res: Any, path: str) -> Any:
    """The value at ``path`` ("evidence.rhs", "values.n_max") of a result (a ReadingResult or its
    JSON); None where it is absent."""
    head, _, key = path.partition(".")
    part = res.get(head) if isinstance(res, dict) else getattr(res, head, None)
    return part.get(key) if isinstance(part, dict) else None
