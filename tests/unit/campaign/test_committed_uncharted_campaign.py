"""The committed `campaign --uncharted` evidence (issue 19, item 4): the repaired preset with a
[world.unknown] class of 5 deg / 10 m bumps (`reports/campaigns/uncharted5.toml`), 200 i.i.d. rows at the
class's limit and 100 just outside it (1.5 alpha, 1.5 H), seed 0, under the random family's heave."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from rnmpc_verify.campaign.cli import row_violations
from rnmpc_verify.campaign.rows import run_row
from rnmpc_verify.campaign.runner import design_digest
from rnmpc_verify.campaign.scenario import Scenario, build
from rnmpc_verify.campaign.store import load_meta, load_rows
from rnmpc_verify.design import load_design
from rnmpc_verify.sim import make_world

ROOT = Path(__file__).resolve().parents[3]
CAMPAIGNS = ROOT / "reports" / "campaigns"
DESIGN = CAMPAIGNS / "uncharted5.toml"
PRESET = ROOT / "rnmpc_verify" / "presets" / "tase2024_repaired.toml"
RUNS = {"inside": ("uncharted", 200, 5.0, 10.0), "outside": ("uncharted_outside", 100, 7.5, 15.0)}


def test_the_design_is_the_repaired_preset_with_a_class() -> None:
    d, base = load_design(DESIGN).raw, load_design(PRESET).raw
    assert d["world"]["unknown"] == {"max_slope_deg": 5.0, "max_height": 10.0}
    d["world"].pop("unknown")
    assert {k: v for k, v in d.items() if k != "name"} == {k: v for k, v in base.items() if k != "name"}


@pytest.mark.parametrize("side", sorted(RUNS))
def test_every_row_is_a_bump_field_of_its_family_and_breaks_nothing(side: str) -> None:
    family, n, slope, height = RUNS[side]
    path = CAMPAIGNS / f"uncharted5_{side}"
    meta, rows = load_meta(path), load_rows(path)
    assert meta["family"] == family and meta["scenarios"] == n and meta["seed"] == 0
    assert meta["design_sha256"] == design_digest(load_design(DESIGN).raw)
    assert len(rows) == n and not any(r["error"] for r in rows)
    for r in rows:
        assert r["scn_world_kind"] == "uncharted" and r["source"] == "random"
        assert math.isclose(r["scn_bump_slope_deg"], slope, rel_tol=1e-8) and r["scn_bump_height"] == height
        assert row_violations(r) == ([], [])
        assert r["min_clearance"] > 40.0  # d_min = 7 m: the least is 51.3 m inside, 48.0 m outside


@pytest.mark.parametrize("side", sorted(RUNS))
def test_the_rows_worlds_are_inside_or_outside_the_class(side: str) -> None:
    design = load_design(DESIGN)
    chart = make_world(design)
    tan = math.tan(math.radians(5.0))
    steepest = []
    for r in load_rows(CAMPAIGNS / f"uncharted5_{side}")[:12]:
        _, world, _ = build(design, Scenario.from_row(r))
        b = np.asarray(chart.seabed_z) - np.asarray(world.seabed_z)
        steepest.append(float(np.max(np.abs(np.diff(b) / np.diff(chart.seabed_x)))))
        assert b.min() >= 0.0 and b.max() <= RUNS[side][3]
    if side == "inside":
        assert max(steepest) <= tan
    else:
        assert max(steepest) > tan


@pytest.mark.slow
def test_a_committed_row_is_reproduced() -> None:
    path = CAMPAIGNS / "uncharted5_inside"
    meta, row = load_meta(path), load_rows(path)[0]
    again = run_row(meta["campaign_id"], int(row["row"]), meta["design_raw"], Scenario.from_row(row).to_row())
    assert again["traj_sha256"] == row["traj_sha256"]
