"""A fix table never contradicts a "no design can" flag: where a fix would make the inequality
hold but leave the flag's premises in place, it is no fix (the reason says so); outside the
premises the same search offers its fix as before. The flag names its premises."""

from __future__ import annotations

import pytest

from rnmpc_verify import load_preset
from rnmpc_verify.certify.fixsearch import FixSearch
from rnmpc_verify.report.tables import no_design_label
from rnmpc_verify.theory import registry
from rnmpc_verify.theory.condition import ReadingContext

PRESET = load_preset()
ISS = registry.get("theorem3.iss_region")


def _fixes(design, reading):
    search = FixSearch(design, {}, lambda variant, only: {})
    return search.fixes(ISS, ReadingContext(design, reading))


@pytest.mark.parametrize("reading", ["literal", "structural"])
def test_no_heave_fix_is_offered_inside_the_drift_premises(reading: str) -> None:
    ctx = ReadingContext(PRESET, reading)
    tag = ISS.no_design_can(ctx)
    assert tag is not None and tag["scope"] == "conclusion"
    assert tag["premises"] == "w_bar > 0 and theta_bar < theta*(w_bar, u_under, u_bar)"
    fixes = _fixes(PRESET, reading)
    assert fixes and all(f["value"] is None for f in fixes)
    heave = next(f for f in fixes if f["parameter"] == "limits.heave_max")
    # the old table offered this value as "breaks nothing"
    assert heave["inequality_holds_at"] > 0
    assert heave["reason"].startswith("no design with w_bar > 0 and theta_bar < theta*")


def test_outside_the_premises_the_fix_is_offered() -> None:
    """theta_bar above theta*: the drift argument does not apply and a fix stands."""
    d = PRESET.replace("limits.pitch_max_deg", 60.0)
    assert ISS.no_design_can(ReadingContext(d, "structural")) is None
    fixes = _fixes(d, "structural")
    assert any(f.get("value") is not None for f in fixes)


def test_the_label_carries_the_premises_and_what_cannot_hold() -> None:
    ctx = ReadingContext(PRESET, "literal")
    doc = {"no_design_can": ISS.no_design_can(ctx)}
    assert no_design_label(doc) == (
        "no design with w_bar > 0 and theta_bar < theta*(w_bar, u_under, u_bar) gets its conclusion"
    )
    a3 = registry.get("assumption3.terminal_decrease").no_design_can(ctx)
    assert no_design_label({"no_design_can": a3}) == "no design with eps > 0 can satisfy it"
    assert no_design_label({"no_design_can": None}) == ""
