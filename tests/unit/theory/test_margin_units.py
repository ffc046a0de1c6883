"""Every condition's margin carries its unit and the quantity it is measured on, declared in the
condition's own module; a relative figure divides only by a bound in the same unit."""

from __future__ import annotations

import math
from dataclasses import dataclass

import pytest

from rnmpc_verify import load_preset
from rnmpc_verify.settings import FAILS
from rnmpc_verify.theory import registry
from rnmpc_verify.theory.common import ReadingResult
from rnmpc_verify.theory.condition import Condition, ForallCondition, ReadingContext
from rnmpc_verify.theory.units import UNITS, MarginUnit, lookup, unit_label

PRESET = load_preset()
EVERY = registry.conditions("paper") + registry.conditions("path_following")
CLOSED = [c for c in registry.conditions("paper") if not c.forall]
FORALL = [c for c in registry.conditions("paper") if c.forall]
# a second design, where other branches of the closed forms decide (eq33 fails, eps chosen)
VARIANT = PRESET.replace("mpc.dt", 0.5).replace("mpc.horizon", 9)


def missing_unit(conds) -> list[str]:
    """The ids of the conditions whose margin has no declared unit or quantity."""
    return [
        c.id
        for c in conds
        if not isinstance(c.margin_unit, MarginUnit)
        or c.margin_unit.unit not in UNITS
        or not c.margin_unit.quantity.strip()
    ]


@pytest.mark.parametrize("cond", EVERY, ids=[c.id for c in EVERY])
def test_every_registered_condition_declares_its_margins_unit(cond: Condition) -> None:
    assert missing_unit([cond]) == []
    rel = cond.margin_unit.relative_to
    if rel is not None:
        assert all(p.split(".", 1)[0] in ("values", "evidence") and "." in p for p in rel), rel


def test_a_condition_without_a_unit_is_caught_and_refused() -> None:
    @dataclass(frozen=True)
    class _Bare(Condition):
        def evaluate(self, ctx: ReadingContext) -> ReadingResult:
            return ReadingResult("holds", {}, 1.0, {"kind": "closed_form"})

    bare = _Bare("dummy.no_unit", "no unit", "(0)", "1 >= 0")
    assert missing_unit([*EVERY, bare]) == ["dummy.no_unit"]
    with pytest.raises(ValueError, match="declares no margin_unit"):
        registry.register(bare)
    assert "dummy.no_unit" not in registry.ids()
    with pytest.raises(ValueError, match="unknown margin unit"):
        MarginUnit("furlongs", "a distance")


@pytest.mark.parametrize("design", [PRESET, VARIANT], ids=["preset", "dt0.5_N9"])
@pytest.mark.parametrize("cond", CLOSED, ids=[c.id for c in CLOSED])
@pytest.mark.parametrize("reading", ["literal", "structural"])
def test_a_closed_forms_result_carries_its_unit_and_its_bound_is_in_that_unit(
    cond: Condition, reading: str, design
) -> None:
    """The margin is +-(bound - other) where the condition names a relative bound: the bound is
    in the margin's unit (eq33.horizon's structural sides are metres, its margin steps: its
    bound is n_max, not the rhs)."""
    ctx = ReadingContext(design, reading)
    res = ctx.result(cond)
    u = cond.unit(ctx, res)
    assert (res.margin_unit, res.margin_quantity) == (u.unit, u.quantity)
    assert res.margin_relative_to == (u.relative_to[0] if u.relative_to else None)
    if res.margin is None or u.relative_to is None:
        return
    bound, other = (lookup(res, p) for p in u.relative_to)
    if not all(isinstance(x, (int, float)) and math.isfinite(x) for x in (bound, other, res.margin)):
        return
    assert math.isclose(abs(res.margin), abs(bound - other), rel_tol=1e-9, abs_tol=1e-12), (
        res.margin,
        bound,
        other,
    )


@pytest.mark.parametrize("cond", FORALL, ids=[c.id for c in FORALL])
def test_a_forall_conditions_decided_result_carries_its_unit(cond: ForallCondition) -> None:
    ctx = ReadingContext(PRESET, "structural")
    ev = {"kind": "counterexample", "problems": []}
    res = cond.decided(ctx, FAILS, -0.5, ev, {"problems": 1, "refuted": 1, "certified": 0})
    assert res.margin_unit == cond.unit(ctx, res).unit and res.margin_quantity


def test_eq33s_structural_margin_is_relative_to_n_max_in_steps() -> None:
    """The issue's figure: 0.072 steps is 1.42 % of n_max = 5.072 steps (not "0.0575% of the
    bound", a ratio of steps to the 125.2 m of the inequality's sides)."""
    from rnmpc_verify.report.sections import margin_bound, margin_text

    ctx = ReadingContext(PRESET, "structural")
    res = ctx.result(registry.get("eq33.horizon"))
    doc = {"margin": res.margin, "values": res.values, "evidence": res.evidence,
           "margin_relative_to": res.margin_relative_to}
    bound, name = margin_bound(doc)
    absolute, relative, _ = margin_text(res.margin, bound, res.margin_unit, name)
    assert absolute == "+0.072 steps"
    assert relative == "+1.42% of n_max = 5.072 steps"


def test_unit_labels() -> None:
    assert unit_label("m") == "m" and unit_label("steps") == "steps"
    assert unit_label("1") == "(dimensionless)"
    assert unit_label(None) == "" and unit_label("") == ""


def test_recheck_rebuilds_the_unit_and_rejects_a_forged_one() -> None:
    """The unit is part of the claim the kernel rebuilds: a document that prints eq33.horizon's
    margin in metres (its margin is in steps) is rejected, the honest one verified."""
    import copy

    from rnmpc_verify.certify.checklist import run_checklist
    from rnmpc_verify.kernel.recheck import recheck_check_document

    doc = run_checklist(PRESET, readings=("structural",), budget_s=0.05, fixes=False).to_json()
    honest = recheck_check_document(copy.deepcopy(doc))
    (line,) = [x for x in honest.lines if x.condition == "eq33.horizon"]
    assert line.status == "verified", honest.render()
    (c,) = [c for c in doc["conditions"] if c["id"] == "eq33.horizon"]
    assert c["readings"]["structural"]["margin_unit"] == "steps"
    c["readings"]["structural"]["margin_unit"] = "m"
    forged = recheck_check_document(doc)
    (line,) = [x for x in forged.lines if x.condition == "eq33.horizon"]
    assert line.status == "rejected" and "margin_unit" in line.message, forged.render()
