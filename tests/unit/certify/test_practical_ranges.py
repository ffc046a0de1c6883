"""Fixes worth making: each fix parameter has a practical range (defaults in
rnmpc_verify.practical, overridable in the design file's [practical] section); a fix outside it
is marked, and the summary's one "most useful change" is the practical fix that makes the most
failing pairs hold, or the advice to use repair."""

from __future__ import annotations

import io
import json

import pytest

from rnmpc_verify import load_preset
from rnmpc_verify.certify.fixsearch import FixSearch
from rnmpc_verify.cli import main
from rnmpc_verify.errors import DesignError
from rnmpc_verify.practical import DEFAULT_RANGES, practical_ranges
from rnmpc_verify.report.console import render_check
from rnmpc_verify.report.tables import fix_practical, most_useful_text
from rnmpc_verify.settings import FAILS, HOLDS
from rnmpc_verify.theory import registry
from rnmpc_verify.theory.common import ReadingResult
from rnmpc_verify.theory.condition import FIX_PARAMETERS, ReadingContext

PRESET = load_preset()
REMARK3 = registry.get("remark3.tightened_sets")


def _with_practical(**ranges):
    raw = PRESET.raw
    raw["practical"] = ranges
    from rnmpc_verify import design_from_dict

    return design_from_dict(raw, source="test")


def test_every_fix_parameter_has_a_default_range() -> None:
    assert set(FIX_PARAMETERS) <= set(DEFAULT_RANGES)
    assert practical_ranges(PRESET.raw) == DEFAULT_RANGES


def test_the_file_overrides_a_range() -> None:
    d = _with_practical(heave_max=[1e-6, 5.0])
    assert practical_ranges(d.raw)["limits.heave_max"] == (1e-6, 5.0)
    assert practical_ranges(d.raw)["mpc.dt"] == DEFAULT_RANGES["mpc.dt"]
    # the canonical design (and so every document's design) is the same without a [practical]
    assert "practical" not in PRESET.raw and d.to_dict() == {**PRESET.to_dict(), "source": "test"}


@pytest.mark.parametrize(
    "section, words",
    [
        ({"heave": [0.1, 1.0]}, "[practical].heave is not a practical range"),
        ({"dt": [1.0, 0.1]}, "[practical].dt must be finite with low <= high"),
        ({"dt": [0.1]}, "[practical].dt must be [low, high]"),
    ],
)
def test_a_bad_range_names_the_key(section, words) -> None:
    with pytest.raises(DesignError) as got:
        _with_practical(**section)
    assert words in str(got.value)


def test_a_bad_range_in_a_file_is_exit_2(tmp_path) -> None:
    from importlib import resources

    text = resources.files("rnmpc_verify.presets").joinpath("tase2024.toml").read_text("utf-8")
    f = tmp_path / "d.toml"
    f.write_text(text + "\n[practical]\nhorizon = [10, 3]\n")
    err = io.StringIO()
    assert main(["design", "show", str(f)], out=io.StringIO(), err=err) == 2
    assert "[practical].horizon" in err.getvalue() and err.getvalue().count("\n") == 1


def _fixes(design):
    return FixSearch(design, {}, lambda variant, only: {}).fixes(REMARK3, ReadingContext(design, "literal"))


def test_a_fix_outside_its_range_is_marked_and_an_override_admits_it() -> None:
    heave = next(f for f in _fixes(PRESET) if f["parameter"] == "limits.heave_max")
    assert heave["value"] < 0.1 and heave["practical"] is False
    assert fix_practical(heave) == "outside the practical range [0.1, 5]"
    wide = _with_practical(heave_max=[1e-6, 5.0])
    heave = next(f for f in _fixes(wide) if f["parameter"] == "limits.heave_max")
    assert heave["practical"] is True and fix_practical(heave) == ""


def _failing(fixes):
    return ReadingResult(FAILS, {}, -1.0, {"kind": "closed_form"}, fix=tuple(fixes))


def _fix(param, value, practical, breaks=()):
    return {
        "parameter": param,
        "from": 1.0,
        "value": value,
        "edit": {"param": param, "action": "set", "value": value},
        "practical": practical,
        "practical_range": [0.05, 10.0],
        "breaks": list(breaks),
    }


def test_most_useful_is_the_practical_fix_that_makes_most_hold() -> None:
    per = {
        "a": {"literal": _failing([_fix("mpc.dt", 0.5, True), _fix("mpc.dt", 1e-4, False)])},
        "b": {"literal": _failing([_fix("mpc.dt", 0.8, True)])},
    }

    def recheck(variant, only):  # dt = 0.5 fixes both, 0.8 only b; 1e-4 would fix all (impractical)
        dt = variant.mpc.dt
        return {
            cid: {"literal": ReadingResult(HOLDS if (dt <= 0.5 or cid == "b") else FAILS, {}, 0.0, {})}
            for cid, _ in only
        }

    mu = FixSearch(PRESET, per, recheck).most_useful(per)
    assert mu["parameter"] == "mpc.dt" and mu["value"] == 0.5
    assert {h["id"] for h in mu["makes_hold"]} == {"a", "b"} and mu["failing"] == 2
    line = most_useful_text(mu)
    assert line.startswith("Most useful change: set mpc.dt to 0.5 (now 1)") and "2 of the 2" in line


def test_without_a_practical_fix_the_advice_is_repair() -> None:
    per = {"a": {"literal": _failing([_fix("mpc.dt", 1e-4, False)])}}
    mu = FixSearch(PRESET, per, lambda v, only: {}).most_useful(per)
    assert mu["parameter"] is None and mu["advice"] == "repair"
    assert "rnmpc-verify repair" in most_useful_text(mu)
    doc = {
        "design": {"name": "x", "source": "y"},
        "readings": ["literal"],
        "conditions": [],
        "most_useful_change": mu,
    }
    assert "Most useful change: none inside the practical ranges" in " ".join(render_check(doc, 100).split())


def test_nothing_failing_has_no_line() -> None:
    per = {"a": {"literal": ReadingResult(HOLDS, {}, 1.0, {})}}
    assert FixSearch(PRESET, per, lambda v, only: {}).most_useful(per) is None
    assert most_useful_text(None) == ""


def test_the_check_document_carries_it() -> None:
    from rnmpc_verify.documents.check import CheckDocument

    assert "most_useful_change" in CheckDocument.model_fields
    assert json.dumps(CheckDocument.model_json_schema()).count("most_useful_change") >= 1
