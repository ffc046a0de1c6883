"""``campaign --uncharted``: i.i.d. bump fields of the design's [world.unknown] class on its own chart
(at the class's limit, or 1.5 times outside it), under the random family's heave."""

from __future__ import annotations

import hashlib
import io
import json
import math

import numpy as np
import pytest

from rnmpc_verify import load_preset
from rnmpc_verify.campaign.rows import run_row
from rnmpc_verify.campaign.runner import campaign_metadata, plan_campaign
from rnmpc_verify.campaign.scenario import (
    Scenario,
    build,
    draw_scenario,
    draw_uncharted,
    path_depth,
    uncharted_class,
)
from rnmpc_verify.campaign.store import CampaignMeta
from rnmpc_verify.cli import main
from rnmpc_verify.design import load_design
from rnmpc_verify.errors import RnmpcError, SimulationError

REPAIRED = "rnmpc_verify/presets/tase2024_repaired.toml"
SLOPE, HEIGHT = 10.0, 15.0


def test_the_random_family_draws_what_it_drew_before_the_uncharted_family():
    # the heave and start draws moved into a helper shared with --uncharted: the random family's
    # rows (preset and repaired, seed 7, rows 0-5) are those the code before it wrote, column for column
    rows = []
    for d in (load_preset(), load_design(REPAIRED)):
        for i in range(6):
            r = draw_scenario(d, 7, i, "rnmpc").to_row()
            rows.append({k: v for k, v in r.items() if not k.startswith("scn_bump")})
    digest = hashlib.sha256(json.dumps(rows, sort_keys=True).encode()).hexdigest()
    assert digest == "13ee27170eca4bf5f8354bcc66f906b052df49e0107d6b64d835c675a097fe3d"


def test_inside_draws_stay_inside_the_class_and_reach_its_limit(unknown_design, raised_field):
    tan = math.tan(math.radians(SLOPE))
    xs, _ = path_depth(unknown_design)
    wb = unknown_design.limits.heave_max
    peaks = []
    for i in range(8):
        scn = draw_uncharted(unknown_design, 5, i, "rnmpc")
        assert scn == draw_uncharted(unknown_design, 5, i, "rnmpc")  # a function of (seed, index)
        assert scn.world_kind == "uncharted" and scn.source == "random"
        x, b, world = raised_field(unknown_design, scn)
        assert b.min() >= 0.0 and b.max() <= HEIGHT  # 0 <= b <= H on the simulator's seabed
        assert np.max(np.abs(np.diff(b) / np.diff(x))) <= tan  # |b'| <= tan(alpha), rounding included
        # no bump under the start: centres from x_start + 300 m, half plateaus up to 100 m, flanks H / tan
        assert b[x < xs[0] + 200.0 - HEIGHT / tan].max(initial=0.0) == 0.0
        peaks.append(b.max())
        _, _, dist = build(unknown_design, scn)
        t = np.linspace(0.0, 300.0, 3001)
        assert np.max(np.abs(dist(t))) <= wb + 1e-12  # admissible heave (Assumption 1)
    assert max(peaks) >= 0.9 * HEIGHT  # plateaus up to H: the class's limit, not a mild subset
    assert draw_uncharted(unknown_design, 5, 0, "rnmpc") != draw_uncharted(unknown_design, 6, 0, "rnmpc")


def test_outside_draws_are_steeper_and_higher_than_the_class(unknown_design, raised_field):
    assert uncharted_class(unknown_design, outside=True) == (1.5 * SLOPE, 1.5 * HEIGHT)
    slope, height = uncharted_class(unknown_design)
    assert slope < SLOPE and slope == pytest.approx(SLOPE, rel=1e-8) and height == HEIGHT
    steep = []
    for i in range(4):
        x, b, _ = raised_field(unknown_design, draw_uncharted(unknown_design, 5, i, "rnmpc", outside=True))
        steep.append(np.max(np.abs(np.diff(b) / np.diff(x))))
        assert b.max() <= 1.5 * HEIGHT
    assert max(steep) > math.tan(math.radians(SLOPE))  # some flank leaves the class


def test_rows_round_trip_and_older_rows_read_without_the_bump_columns(unknown_design, short_design):
    scn = draw_uncharted(unknown_design, 2, 3, "dva")
    assert Scenario.from_row(scn.to_row()) == scn
    old = {k: v for k, v in draw_scenario(short_design, 2, 3, "dva").to_row().items() if "bump" not in k}
    got = Scenario.from_row(old)
    assert (got.bump_seed, got.bump_slope_deg, got.bump_height, got.world_kind) == (0, 0.0, 0.0, "random")


def test_a_design_without_a_class_is_refused(short_design, tmp_path):
    with pytest.raises(SimulationError, match=r"no \[world.unknown\]"):
        draw_uncharted(short_design, 0, 0, "rnmpc")
    with pytest.raises(RnmpcError, match=r"--uncharted: the design has no \[world.unknown\]"):
        plan_campaign(
            short_design, tmp_path / "c", scenarios=2, seed=0, controllers=("dva",), family="uncharted"
        )
    assert not (tmp_path / "c").exists()


def test_the_cli_refuses_before_any_run(short_toml, tmp_path, refused_before_any_run, uncharted_campaign_args):
    for extra, want in (
        ([], "--uncharted: the design has no [world.unknown]"),
        (["--adversarial-heave"], "--uncharted and --adversarial-heave are two families"),
    ):
        out = tmp_path / f"c{len(extra)}"
        refused_before_any_run(uncharted_campaign_args(short_toml, out, 2, *extra), out, want)


def test_the_metadata_names_the_family_and_validates(unknown_design):
    for fam in ("uncharted", "uncharted_outside"):
        meta = campaign_metadata(unknown_design, 3, 0, ("dva",), "structural", fam)
        assert meta["family"] == fam and "trapezoidal bumps" in meta["distribution"]["world"]
        assert "heave_dynamics" in meta["distribution"]["heave"]  # the random family's heave
        CampaignMeta.model_validate(meta)


def test_a_row_runs_on_the_bumped_world(unknown_design):
    scn = draw_uncharted(unknown_design, 0, 1, "dva")
    row = run_row("t", 0, unknown_design.raw, scn.to_row())
    assert not row["error"], row["error"]
    assert row["scn_world_kind"] == "uncharted" and row["scn_bump_height"] == HEIGHT
    again = run_row("t", 0, unknown_design.raw, scn.to_row())
    assert again["traj_sha256"] == row["traj_sha256"]  # the world is rebuilt from the row alone


@pytest.mark.parametrize(
    "bad",
    [
        {"bump_height": -1.0},
        {"bump_height": 0.0},
        {"bump_height": math.inf},
        {"bump_height": math.nan},
        {"bump_slope_deg": math.nan},
        {"bump_slope_deg": 90.0},
        {"bump_slope_deg": 0.0},
        {"bump_seed": -5},
        {"bump_seed": 2**63},
    ],
)
def test_a_damaged_row_is_refused_naming_its_bump_columns(unknown_design, bad):
    # rows come from files (--resume, simulate --from): a forged bump field is a SimulationError
    # (exit 2, one line), never the generator's ValueError (exit 3)
    import dataclasses

    scn = dataclasses.replace(draw_uncharted(unknown_design, 0, 0, "rnmpc"), **bad)
    with pytest.raises(SimulationError, match="scn_bump_slope_deg"):
        build(unknown_design, Scenario.from_row(scn.to_row()))


def test_simulate_from_a_forged_committed_row_is_a_one_line_refusal(tmp_path):
    import shutil
    from pathlib import Path

    import pyarrow as pa
    import pyarrow.parquet as pq

    src = Path(__file__).resolve().parents[3] / "reports" / "campaigns" / "uncharted5_inside"
    d = tmp_path / "c"
    shutil.copytree(src, d)
    rows = pq.read_table(d / "rows.parquet").to_pylist()
    rows[0]["scn_bump_height"] = -1.0
    pq.write_table(pa.Table.from_pylist(rows), d / "rows.parquet")
    err = io.StringIO()
    rc = main(
        ["simulate", "--from", str(d), "--row", "0", "-o", str(tmp_path / "o")], out=io.StringIO(), err=err
    )
    assert rc == 2 and len(err.getvalue().strip().splitlines()) == 1 and "scn_bump_height" in err.getvalue()
    assert not (tmp_path / "o").exists()  # refused before anything is written
