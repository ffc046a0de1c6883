"""The committed falsifier restricted to the uncharted class (issue 19, item 5): heave and two bumps
of [world.unknown]'s class searched together on the repaired preset's chart, 40 runs each, seed 0.

- ``uncharted5_falsify_cma`` / ``_random``: the class of ``uncharted5.toml`` (5 deg, 10 m), CMA-ES
  and random search: the worst clearance found stays above d_min (robustness >= 0).
- ``uncharted_s5h120_falsify``: the same slope with bumps up to 120 m (``uncharted_s5h120.toml``),
  the first rung of a ladder of taller classes where the falsifier took the vehicle below d_min.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from rnmpc_verify.campaign.rows import run_row
from rnmpc_verify.campaign.runner import design_digest
from rnmpc_verify.campaign.scenario import Scenario, build, uncharted_class
from rnmpc_verify.campaign.store import load_meta, load_rows
from rnmpc_verify.design import load_design
from rnmpc_verify.sim import make_world

CAMPAIGNS = Path(__file__).resolve().parents[3] / "reports" / "campaigns"
RUNS = {
    "uncharted5_falsify_cma": ("uncharted5.toml", "cma", 10.0),
    "uncharted5_falsify_random": ("uncharted5.toml", "random", 10.0),
    "uncharted_s5h120_falsify": ("uncharted_s5h120.toml", "cma", 120.0),
}


def _load(name: str):
    toml, method, height = RUNS[name]
    design = load_design(CAMPAIGNS / toml)
    d = CAMPAIGNS / name
    fals = json.loads((d / "falsify.json").read_text("utf-8"))
    best = next(r for r in load_rows(d) if int(r["row"]) == int(fals["best_row"]))
    return design, load_meta(d), fals, best, method, height


@pytest.mark.parametrize("name", sorted(RUNS))
def test_the_search_is_of_the_designs_class_and_its_best_world_lies_in_it(name: str) -> None:
    design, meta, fals, best, method, height = _load(name)
    assert meta["design_sha256"] == design_digest(design.raw) and meta["family"] == "uncharted"
    assert fals["method"] == method and fals["uncharted"] == "inside" and fals["budget"] == 40
    assert len(fals["history"]) == 40 and fals["best_robustness"] == min(fals["history"])
    assert tuple(fals["bump_class"]) == uncharted_class(design) and design.world.unknown.max_height == height
    assert best["source"] == "falsify" and best["scn_world_kind"] == "uncharted"
    assert [v for b in fals["best_bumps"] for v in b] == best["scn_bumps"]
    wb = design.limits.heave_max
    assert all(abs(v) <= wb for v in best["scn_heave_values"])  # admissible heave
    # the world the row rebuilds is the chart raised by a field of the class
    chart = make_world(design)
    _, world, _ = build(design, Scenario.from_row(best))
    b = np.asarray(chart.seabed_z) - np.asarray(world.seabed_z)
    tan = math.tan(design.world.unknown.max_slope)
    assert b.min() >= 0.0 and b.max() <= height
    assert float(np.max(np.abs(np.diff(b) / np.diff(chart.seabed_x)))) <= tan
    # the robustness is the best row's least clearance minus d_min, and the re-run reproduced it
    assert math.isclose(fals["resimulated_robustness"], best["min_clearance"] - design.mpc.safe_distance)
    assert fals["reproduced"] is True


@pytest.mark.parametrize("name", ["uncharted5_falsify_cma", "uncharted5_falsify_random"])
def test_inside_the_class_the_falsifier_finds_nothing_below_d_min(name: str) -> None:
    fals = _load(name)[2]
    assert fals["best_robustness"] >= 0.0  # +51.5 m (CMA-ES), +47.7 m (random search)


def test_the_tall_class_takes_the_vehicle_below_d_min() -> None:
    design, _, fals, best, _, _ = _load("uncharted_s5h120_falsify")
    assert fals["best_robustness"] < 0.0 and best["min_clearance"] < design.mpc.safe_distance
    assert max(h for _, _, h in fals["best_bumps"]) > 100.0  # bumps of 107 and 109 m


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(RUNS))
def test_the_best_row_reproduces_its_trajectory(name: str) -> None:
    design, meta, _, best, _, _ = _load(name)
    again = run_row(meta["campaign_id"], int(best["row"]), design.raw, best, meta["reading"])
    assert again["traj_sha256"] == best["traj_sha256"]


LADDER = CAMPAIGNS / "uncharted_ladder"
#: the README's ladder: rung -> (slope [deg], height [m], least clearance - d_min found [m], to 0.1 m)
RUNGS = {
    "h20": (5.0, 20.0, 36.5),
    "h40": (5.0, 40.0, 16.5),
    "h60": (5.0, 60.0, 16.8),
    "h80": (5.0, 80.0, 2.5),
    "s15h60": (15.0, 60.0, 12.6),
    "s30h60": (30.0, 60.0, 12.2),
    "s45h60": (45.0, 60.0, 15.0),
    "s60h60": (60.0, 60.0, 15.6),
    "s75h60": (75.0, 60.0, 17.2),
}


@pytest.mark.parametrize("rung", sorted(RUNGS))
def test_each_ladder_rung_is_the_search_the_readme_reports(rung: str) -> None:
    """The ladder's rungs (their falsify.json and campaign.json): each searched its own design's
    class, and found the least clearance the README gives, all above d_min."""
    slope, height, rob = RUNGS[rung]
    design = load_design(LADDER / f"{rung}.toml")
    meta = json.loads((LADDER / f"{rung}.campaign.json").read_text("utf-8"))
    fals = json.loads((LADDER / f"{rung}.falsify.json").read_text("utf-8"))
    assert meta["design_sha256"] == design_digest(design.raw) and meta["family"] == "uncharted"
    assert (
        math.isclose(math.degrees(design.world.unknown.max_slope), slope)
        and design.world.unknown.max_height == height
    )
    assert tuple(fals["bump_class"]) == uncharted_class(design) and fals["uncharted"] == "inside"
    assert (
        fals["method"] == "cma" and fals["budget"] == 40 and fals["best_robustness"] == min(fals["history"])
    )
    assert round(fals["best_robustness"], 1) == rob > 0.0
    assert all(0.0 <= h <= height for _, _, h in fals["best_bumps"])
