"""The path-following entries of the registry, the theorem-3 flag, and repair's plumbing."""

from __future__ import annotations

import io
import json
import tomllib

import pytest

from rnmpc_verify import load_preset
from rnmpc_verify.cli import main
from rnmpc_verify.design import design_from_dict
from rnmpc_verify.certify.aggregate import decide_alone
from rnmpc_verify.pathfollow import conditions as cond
from rnmpc_verify.pathfollow.repair import repair, to_toml, write_repair
from rnmpc_verify.settings import FAILS, HOLDS
from rnmpc_verify.theory import registry
from rnmpc_verify.theory.condition import ReadingContext
from rnmpc_verify.theory.impossibility import held_heave_drift

PF_IDS = ("pathfollow.terminal_ingredients", "pathfollow.recursive_feasibility",
          "pathfollow.iss", "pathfollow.leg_switch", "pathfollow.progress",
          "pathfollow.terrain_clearance", "pathfollow.sensing")


def test_registry_lists_each_formulation_separately() -> None:
    assert registry.ids("path_following") == PF_IDS
    assert not set(PF_IDS) & set(registry.ids())
    for c in registry.conditions("path_following"):
        assert set(c.depends_on) <= set(PF_IDS) and c.fix_parameters == ()
        assert c.readings == (("literal", "structural") if c.id.endswith("ingredients")
                              else ("structural",))


def test_an_empty_tightened_corridor_fails_the_leg_switch_in_closed_form() -> None:
    """corridor 3 m < r_2 = 2 gamma = 5.75 m: leg l+1's OCP has no plan at all; no synthesis claim."""
    d = load_preset().replace("formulation.kind", "path_following").replace("formulation.corridor", 3.0)
    res = decide_alone(d, "pathfollow.leg_switch", "structural")
    assert res.verdict == FAILS and res.evidence["kind"] == "closed_form"
    assert res.values["empty_corridor_steps"][0] == 2
    # the kernel settles the closed form exactly: e_bar - r_2 = 3 - 2 (w_bar dt + u_bar q_bar dt^2/2) < 0
    from rnmpc_verify.kernel.margins import settle
    terms = cond.LEG_SWITCH.exact_margins(ReadingContext(d, "structural"))
    assert settle(terms)[0] == FAILS
    ti = decide_alone(d, "pathfollow.terminal_ingredients", "structural")
    assert ti.verdict != HOLDS and "no robustly invariant ellipsoid" in ti.values["blocking"]
    assert decide_alone(d, "pathfollow.recursive_feasibility", "structural").verdict != HOLDS


def test_theorem3_flag_cites_the_obligation() -> None:
    flag = held_heave_drift(load_preset())
    assert flag is not None and "0.09963 m/s" in flag["reason"]
    assert flag["obligation"].startswith("proofs/test_proof_impossibility.py::")
    assert held_heave_drift(load_preset().replace("limits.pitch_max_deg", 54.0)) is None
    assert held_heave_drift(load_preset().replace("limits.heave_max", 0.0)) is None
    ctx = ReadingContext(load_preset(), "literal")
    assert registry.get("theorem3.iss_region").no_design_can(ctx) == flag


def test_toml_round_trip() -> None:
    raw = load_preset().raw
    raw["formulation"] = {"kind": "path_following", "terminal_set": [[1.5, -0.25], [-0.25, 80.0]]}
    d = design_from_dict(tomllib.loads(to_toml(raw)))
    assert d.raw == raw and d.formulation.terminal_set == ((1.5, -0.25), (-0.25, 80.0))
    # a subtable: [world.unknown] under [world] (it raised "cannot write dict to TOML")
    raw["world"]["unknown"] = {"max_slope_deg": 5.0, "max_height": 10.0}
    text = to_toml(raw)
    assert "\n[world.unknown]\nmax_slope_deg = 5.0\nmax_height = 10.0" in text
    d = design_from_dict(tomllib.loads(text))
    assert d.raw == raw and d.world.unknown is not None and d.world.unknown.max_height == 10.0


def test_no_repair_names_the_blocking_condition(tmp_path) -> None:
    """q_bar = 0.5 deg/s: no terminal set at any corridor or speed; nothing is called repaired."""
    d = load_preset().replace("limits.pitch_rate_max_deg", 0.5)
    res = repair(d)
    assert not res.ok and res.design is None
    assert "pathfollow.terminal_ingredients" in res.blocking
    assert res.changes[0]["key"] == "formulation.kind"
    files = write_repair(res, tmp_path)
    assert [f.name for f in files] == ["changes.json"]
    doc = json.loads((tmp_path / "changes.json").read_text())
    assert doc["repaired"] is False and doc["blocking"] == res.blocking and len(doc["tried"]) == 12


def test_cli_repair(tmp_path) -> None:
    bad = tmp_path / "bad.toml"
    raw = load_preset().raw
    raw["limits"]["pitch_rate_max_deg"] = 0.5
    bad.write_text(to_toml(raw))
    out, err = io.StringIO(), io.StringIO()
    assert main(["repair", str(bad), "-o", str(tmp_path / "o")], out=out, err=err) == 1
    assert "not repaired: no repair found; blocking: pathfollow.terminal_ingredients" in out.getvalue()
    assert not (tmp_path / "o" / "repaired.toml").exists()
    typo = to_toml(raw).replace("[formulation]", "") + '\n[formulation]\nkind = "pathfollowing"\n'
    (tmp_path / "typo.toml").write_text(typo)
    assert main(["repair", str(tmp_path / "typo.toml"), "-o", str(tmp_path / "p")], out=out, err=err) == 2
    assert "did you mean 'path_following'" in err.getvalue()


@pytest.mark.slow
def test_repair_of_the_preset_writes_the_committed_repaired_preset(tmp_path) -> None:
    """Issue 22: on a fresh install (the lock applied) repair chose a 35 m corridor, because the 30 m
    candidate's decrease certificate sat at t ~ 0 and failed to round. The preset's repair must write
    rnmpc_verify/presets/tase2024_repaired.toml byte for byte, or the committed file is not its output."""
    from pathlib import Path

    import rnmpc_verify

    res = repair(load_preset())
    assert res.ok, res.blocking
    write_repair(res, tmp_path)
    committed = Path(rnmpc_verify.__file__).parent / "presets" / "tase2024_repaired.toml"
    assert (tmp_path / "repaired.toml").read_bytes() == committed.read_bytes()
