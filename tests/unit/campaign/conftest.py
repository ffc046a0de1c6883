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
