"""Fixtures of the campaign tests: a short mission (one 500 m leg) so that a run takes about a second."""

from pathlib import Path

import pytest

from rnmpc_verify import load_preset

PRESET = Path(__file__).resolve().parents[3] / "rnmpc_verify" / "presets" / "tase2024.toml"
SHORT_WAYPOINTS = [[500.0, 1300.0]]


@pytest.fixture(scope="session")
def short_design():
    return load_preset().replace("mission.waypoints", SHORT_WAYPOINTS)


@pytest.fixture(scope="session")
def short_toml(tmp_path_factory) -> Path:
    """The preset with the short mission, as a design file for the CLI."""
    text = PRESET.read_text("utf-8").splitlines()
    out = [
        f"waypoints = {SHORT_WAYPOINTS}"
        if ln.startswith("waypoints =")
        else 'name = "short"'
        if ln == 'name = "tase2024"'
        else ln
        for ln in text
    ]
    path = tmp_path_factory.mktemp("design") / "short.toml"
    path.write_text("\n".join(out) + "\n", "utf-8")
    return path


@pytest.fixture
def refused_before_any_run():
    """check(ARGS, OUT_DIR, WANT): ``rnmpc-verify ARGS`` exits 2 with one line that says WANT, and
    writes nothing at OUT_DIR."""
    import io

    from rnmpc_verify.cli import main

    def check(args: list[str], out_dir: Path, want: str) -> None:
        err = io.StringIO()
        rc = main(args, out=io.StringIO(), err=err)
        assert rc == 2 and want in err.getvalue() and len(err.getvalue().strip().splitlines()) == 1
        assert not out_dir.exists()

    return check


@pytest.fixture(scope="module")
def unknown_design(short_design, request):
    """The short design with the uncharted class ``[world.unknown]`` of the test module's own
    ``SLOPE`` [deg] and ``HEIGHT`` [m] (the module's tests assert against those numbers)."""
    m = request.module
    return short_design.replace("world.unknown", {"max_slope_deg": m.SLOPE, "max_height": m.HEIGHT})


@pytest.fixture(scope="session")
def raised_field():
    """field(DESIGN, SCENARIO) -> (x, b, world): the field b = chart depth - world depth by which
    the scenario's world raises the chart, on the chart's own grid."""
    import numpy as np

    from rnmpc_verify.campaign.scenario import build
    from rnmpc_verify.sim import make_world

    def field(design, scn):
        chart = make_world(design)
        _, world, _ = build(design, scn)
        assert np.array_equal(world.seabed_x, chart.seabed_x)
        return np.asarray(chart.seabed_x), np.asarray(chart.seabed_z) - np.asarray(world.seabed_z), world

    return field


@pytest.fixture(scope="session")
def uncharted_campaign_args():
    """args(TOML, OUT, SCENARIOS, *EXTRA): ``campaign TOML --uncharted inside --scenarios N -o OUT``."""

    def args(toml: Path, out: Path, scenarios: int, *extra: str) -> list[str]:
        return ["campaign", str(toml), "--uncharted", "inside", "--scenarios", str(scenarios), "-o", str(out), *extra]

    return args
