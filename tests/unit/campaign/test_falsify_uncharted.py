"""The falsifier restricted to the uncharted class: heave and explicit bumps of [world.unknown]
searched together, every candidate world inside the class (or 1.5 times outside it, as asked)."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest

from rnmpc_verify.campaign.falsify import bumps_from_unit, falsify, piecewise_scenario, search_space
from rnmpc_verify.campaign.rows import run_row
from rnmpc_verify.campaign.scenario import UNCHARTED_MARGIN, Scenario, build, path_depth, uncharted_class
from rnmpc_verify.errors import RnmpcError, SimulationError
from rnmpc_verify.sim import make_world
from rnmpc_verify.sim.uncharted import bump_field, draw_bumps

SLOPE, HEIGHT = 10.0, 15.0


def test_a_seeded_draw_is_the_field_of_its_drawn_bumps():
    """draw_bumps draws (top, width, centre) per bump and builds bump_field of them: the same bits."""
    x = np.arange(0.0, 3000.5, 5.0)
    for seed in range(20):
        got = draw_bumps(x, SLOPE, HEIGHT, seed, span=(300.0, 2500.0))
        rng = np.random.default_rng(seed)
        bumps = []
        for _ in range(4):
            top, width = float(rng.uniform(0.5, 1.0)) * HEIGHT, float(rng.uniform(0.0, 200.0))
            bumps.append((float(rng.uniform(300.0, 2500.0)), width, top))
        assert bump_field(x, SLOPE, HEIGHT, bumps).b.tobytes() == got.b.tobytes()


@pytest.mark.parametrize(
    "bump",
    [(100.0, 0.0, HEIGHT * (1 + 1e-12)), (100.0, -1.0, 5.0), (math.nan, 10.0, 5.0), (1.0, math.inf, 1.0)],
)
def test_a_bump_outside_the_class_is_refused(bump):
    with pytest.raises(ValueError, match="a bump needs"):
        bump_field(np.arange(0.0, 500.0, 5.0), SLOPE, HEIGHT, [bump])


def test_the_unit_cube_maps_onto_the_class(unknown_design):
    xs, _ = path_depth(unknown_design)
    lo, hi = float(xs[0]) + UNCHARTED_MARGIN, float(xs[-1])
    (c0, w0, h0), (c1, w1, h1) = bumps_from_unit(unknown_design, [-1, -1, -1, 1, 1, 1])
    assert (c0, w0, h0) == (lo, 0.0, 0.0) and (c1, w1, h1) == (hi, 200.0, HEIGHT)
    # coordinates past the cube are clipped onto it; "outside" reaches 1.5 H
    assert bumps_from_unit(unknown_design, [9, 9, 9])[0] == (hi, 200.0, HEIGHT)
    assert bumps_from_unit(unknown_design, [0, 0, 1], outside=True)[0][2] == 1.5 * HEIGHT


def test_every_candidate_world_lies_in_the_class_and_the_worst_is_kept(unknown_design, raised_field):
    """A search with a scoring stand-in (minus the tallest bump): every world it asks for is the
    chart raised by a field with |b'| <= tan(alpha) and 0 <= b <= H, and the result's best bumps
    and heave are those of the best candidate."""
    tan = math.tan(math.radians(SLOPE))
    seen: list[Scenario] = []

    def fake(scns):
        rows = []
        for s in scns:
            seen.append(s)
            x, b, _ = raised_field(unknown_design, s)
            assert np.all(np.abs(np.diff(b) / np.diff(x)) <= tan) and b.min() >= 0.0 and b.max() <= HEIGHT
            assert np.all(np.abs(s.heave_values) <= unknown_design.limits.heave_max)
            rows.append({"rob_clearance": -float(b.max()), "row": len(seen) - 1})
        return rows

    for method in ("random", "cma"):
        seen.clear()
        res = falsify(
            unknown_design,
            spec="clearance",
            segments=3,
            budget=9,
            seed=1,
            method=method,
            map_rows=fake,
            uncharted="inside",
            bumps=2,
        )
        assert len(seen) == 9 and res.uncharted == "inside" and len(res.best_bumps) == 2
        best = min(range(9), key=lambda i: res.history[i])
        assert res.best_robustness == res.history[best] == min(res.history)
        assert res.best_bumps == tuple(zip(*(iter(seen[best].bumps),) * 3, strict=True))
        assert res.best_values == seen[best].heave_values
        assert res.bump_class == uncharted_class(unknown_design)
        d = res.to_dict()
        assert d["uncharted"] == "inside" and len(d["best_bumps"]) == 2
        assert "bumps of [world.unknown]" in d["search_space"]["world"]


def test_outside_candidates_leave_the_class(unknown_design, raised_field):
    got = []

    def fake(scns):
        for s in scns:
            got.append(raised_field(unknown_design, s)[1].max())
        return [{"rob_clearance": 1.0, "row": 0} for _ in scns]

    falsify(
        unknown_design, segments=1, budget=6, method="random", map_rows=fake, uncharted="outside", bumps=3
    )
    assert max(got) > HEIGHT  # 1.5 H is searched


def test_an_explicit_bump_row_round_trips_and_reruns(unknown_design, raised_field):
    scn = piecewise_scenario(
        unknown_design,
        (0.3, -0.3),
        60.0,
        "dva",
        0,
        0,
        bumps=((1500.0, 50.0, 12.0),),
        bump_class=uncharted_class(unknown_design),
    )
    back = Scenario.from_row(json.loads(json.dumps(scn.to_row())))
    assert back == scn and back.bumps == (1500.0, 50.0, 12.0)
    x, b, _ = raised_field(unknown_design, back)
    assert math.isclose(b.max(), 12.0) and b[np.searchsorted(x, 1500.0)] == pytest.approx(12.0)
    row = run_row("t", 0, unknown_design.raw, scn.to_row())
    assert not row["error"], row["error"]
    assert run_row("t", 0, unknown_design.raw, back.to_row())["traj_sha256"] == row["traj_sha256"]


@pytest.mark.parametrize(
    "bumps", [(1500.0, 50.0), (1500.0, 50.0, HEIGHT + 1.0), (1500.0, -5.0, 1.0), (math.nan, 1.0, 1.0)]
)
def test_a_forged_bump_row_is_refused_naming_the_column(unknown_design, bumps):
    scn = piecewise_scenario(
        unknown_design,
        (0.1,),
        60.0,
        "dva",
        0,
        0,
        bumps=((1500.0, 50.0, 12.0),),
        bump_class=uncharted_class(unknown_design),
    )
    forged = dataclasses.replace(scn, bumps=bumps)
    with pytest.raises(SimulationError, match="scn_bumps"):
        build(unknown_design, Scenario.from_row(forged.to_row()))


def test_bad_arguments_are_refused(unknown_design, short_design):
    with pytest.raises(RnmpcError, match="uncharted must be"):
        falsify(unknown_design, budget=1, uncharted="around")
    with pytest.raises(RnmpcError, match="bumps must be"):
        falsify(unknown_design, budget=1, uncharted="inside", bumps=0)
    with pytest.raises(RnmpcError, match="two worlds"):
        falsify(unknown_design, budget=1, uncharted="inside", world_mounts=1)
    with pytest.raises(SimulationError, match=r"no \[world.unknown\]"):
        falsify(short_design, budget=1, uncharted="inside")
    assert "the design's chart raised by 2" in dict(search_space(unknown_design, 2, 0, "inside", 2))["world"]


def test_the_cli_refuses_bumps_with_mounts_before_any_run(
    short_toml, tmp_path, refused_before_any_run, uncharted_campaign_args
):
    for extra, want in (
        (["--falsify-mounts", "2"], "--uncharted varies bumps of the class, not seamounts"),
        (["--falsify-bumps", "0"], "--falsify-bumps must be in 1..8"),
    ):
        out = tmp_path / f"c{extra[1]}"
        refused_before_any_run(uncharted_campaign_args(short_toml, out, 1, *extra), out, want)


@pytest.mark.parametrize(
    "bad", [["a", "b", "c"], [900.0, None, 5.0], [[900.0, 100.0, 5.0]], "abc", [True, 1, 2], 5.0]
)
def test_a_damaged_bumps_column_is_a_refusal_naming_it(unknown_design, bad):
    """Rows come from Parquet files (simulate --from, --resume): a column of the wrong type is a
    SimulationError naming it (exit 2), not a TypeError (exit 3)."""
    scn = piecewise_scenario(
        unknown_design, (0.1,), 60.0, "dva", 0, 0, bumps=((1500.0, 50.0, 12.0),), bump_class=(SLOPE, HEIGHT)
    )
    with pytest.raises(SimulationError, match="scn_bumps must be a list of numbers"):
        Scenario.from_row({**scn.to_row(), "scn_bumps": bad})
    with pytest.raises(SimulationError, match="scn_heave_values must be a list of numbers"):
        Scenario.from_row({**scn.to_row(), "scn_heave_values": None})


def test_a_row_consolidated_before_the_column_existed_reads_as_the_default(unknown_design):
    """--resume rewrites an older campaign's rows with today's schema, so a column added since is
    null there: it reads as the field's default (a seeded draw), as an absent column does."""
    from rnmpc_verify.campaign.scenario import draw_uncharted

    scn = draw_uncharted(unknown_design, 0, 3, "rnmpc")
    row = {**scn.to_row(), "scn_bumps": None, "scn_heave_law": None}
    assert Scenario.from_row(row) == scn


def test_workers_whose_floating_point_differs_are_refused():
    """A worker of an external scheduler that imported numpy first runs uncapped loops: its rows
    would not re-run here to the same digest, so the campaign refuses it before any run."""
    from rnmpc_verify._numerics import fingerprint
    from rnmpc_verify.campaign.runner import check_workers

    class Client:
        def __init__(self, answer):
            self.answer = answer

        def run(self, fn):
            if isinstance(self.answer, Exception):
                raise self.answer
            return {"tcp://w1": fn(), "tcp://w2": self.answer}

    check_workers(Client(fingerprint()))  # the same code paths: accepted
    with pytest.raises(RnmpcError, match="dask worker tcp://w2: numpy's loops and OpenBLAS's kernels"):
        check_workers(Client((["X86_V4", "AVX512_ICL"], ("SkylakeX",))))
    with pytest.raises(RnmpcError, match="could not be read"):
        check_workers(Client(ModuleNotFoundError("rnmpc_verify")))


def test_flags_that_would_be_ignored_are_refused(short_toml, tmp_path, refused_before_any_run):
    for extra, want in (
        (["--falsify-bumps", "2"], "--falsify-bumps varies bumps of [world.unknown]: it needs --uncharted"),
        (["--adversarial-heave", "--falsify-method", "random"], "runs CMA-ES searches only"),
    ):
        out = tmp_path / f"f{len(extra)}"
        refused_before_any_run(
            ["campaign", str(short_toml), "--scenarios", "1", "-o", str(out), *extra], out, want
        )


def test_candidates_without_an_answer_are_counted(unknown_design):
    res = falsify(
        unknown_design,
        segments=1,
        budget=4,
        method="random",
        uncharted="inside",
        bumps=1,
        map_rows=lambda scns: [{"rob_clearance": float("nan"), "row": 0} for _ in scns],
    )
    assert res.unanswered == 4 and res.to_dict()["unanswered"] == 4
    text = dict(search_space(unknown_design, 2, 0, "outside", 1))["world"]
    assert "outside the class: 1.5 times its height, flanks at 1.5 times its slope, at most 89 deg" in text


@pytest.mark.parametrize("slope", [1e-4, 1e-3, 5.0, 60.0])
def test_a_shallow_class_stays_inside_after_the_charts_rounding(unknown_design, slope):
    """The world's seabed is the chart's depths (about 1.2 km) minus the field: at 1e-3 deg their
    rounding alone is more than 1e-9 of the slope, so the class's margin covers it."""
    d = unknown_design.replace("world.unknown", {"max_slope_deg": slope, "max_height": HEIGHT})
    cls, chart = uncharted_class(d), make_world(d)
    tan = math.tan(math.radians(slope))
    g = np.random.default_rng(1)
    for _ in range(10):
        scn = piecewise_scenario(
            d, (0.1,), 60.0, "dva", 0, 0, bumps=bumps_from_unit(d, g.uniform(-1, 1, 6)), bump_class=cls
        )
        _, world, _ = build(d, scn)
        b = np.asarray(chart.seabed_z) - np.asarray(world.seabed_z)
        assert float(np.max(np.abs(np.diff(b) / np.diff(chart.seabed_x)))) <= tan


def test_a_class_too_shallow_for_the_grid_is_refused(unknown_design):
    d = unknown_design.replace("world.unknown", {"max_slope_deg": 1e-11, "max_height": HEIGHT})
    with pytest.raises(SimulationError, match="too shallow to draw"):
        uncharted_class(d)


def test_the_monitor_objectives_read_their_slacks():
    """cross_track is 1 - max |e|/e_bar, cruise_pitch the sensing premise's slack [deg]; a
    robustness is its column; NaN (not measured) scores +inf for the search."""
    from rnmpc_verify.campaign.falsify import OBJECTIVES, _score, objective_value

    row = {"mon_max_cross_track_ratio": 0.25, "mon_cruise_pitch_slack_deg": -0.5, "rob_clearance": 3.0}
    assert {"cross_track", "cruise_pitch", "clearance"} <= set(OBJECTIVES)
    assert objective_value(row, "cross_track") == 0.75
    assert objective_value(row, "cruise_pitch") == -0.5 == _score(row, "cruise_pitch")
    assert objective_value(row, "clearance") == 3.0
    assert _score({"mon_cruise_pitch_slack_deg": float("nan")}, "cruise_pitch") == float("inf")


def test_the_cruise_pitch_objective_needs_an_uncharted_class(short_toml, tmp_path, refused_before_any_run):
    out = tmp_path / "c"
    refused_before_any_run(
        ["campaign", str(short_toml), "--scenarios", "1", "--falsify-spec", "cruise_pitch", "-o", str(out)],
        out,
        "measures the sensing premise only for a design with [world.unknown]",
    )


@pytest.mark.parametrize("spec", ["cross_track", "cruise_pitch"])
def test_a_monitor_objectives_best_run_is_resimulated(tmp_path, spec, uncharted_campaign_args):
    """The falsifier's best run under a monitor objective is re-simulated and its value read back
    (it read rob_<spec>, a column only a robustness has: a KeyError, exit 3)."""
    import io
    import json

    from rnmpc_verify.cli import main

    preset = (Path(__file__).resolve().parents[3] / "rnmpc_verify" / "presets" / "tase2024_repaired.toml")
    text = preset.read_text("utf-8").replace(
        "waypoints = [[212.808", "waypoints = [[212.808, 1300.0]]\n#", 1
    )
    toml = tmp_path / "d.toml"
    toml.write_text(text + "\n[world.unknown]\nmax_slope_deg = 5.0\nmax_height = 5.0\n", "utf-8")
    out = tmp_path / "c"
    err = io.StringIO()
    args = uncharted_campaign_args(toml, out, 1, "--falsify", "2", "--falsify-spec", spec,
                                   "--falsify-method", "random", "--workers", "1")
    assert main(args, out=io.StringIO(), err=err) in (0, 1), err.getvalue()[-400:]
    doc = json.loads((out / "falsify.json").read_text("utf-8"))
    assert doc["spec"] == spec and doc["reproduced"] is True
    assert math.isfinite(doc["resimulated_robustness"])
