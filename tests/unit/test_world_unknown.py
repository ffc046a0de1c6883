"""[world.unknown]: the uncharted bump field's validation (exit 2, one line naming the key)."""

from __future__ import annotations

import io
import math
import tomllib
from pathlib import Path

import pytest

from rnmpc_verify.cli import main
from rnmpc_verify.design import UnknownTerrain, load_design

ROOT = Path(__file__).resolve().parents[2]
REPAIRED = ROOT / "rnmpc_verify" / "presets" / "tase2024_repaired.toml"


def _file(tmp_path: Path, body: str) -> Path:
    p = tmp_path / "d.toml"
    p.write_text(REPAIRED.read_text(encoding="utf-8") + "\n[world.unknown]\n" + body, encoding="utf-8")
    return p


def test_the_section_loads_in_si_units(tmp_path: Path) -> None:
    d = load_design(_file(tmp_path, "max_slope_deg = 12.5\nmax_height = 30.0\n"))
    assert d.world.unknown == UnknownTerrain(math.radians(12.5), 30.0)
    assert d.to_dict()["world"]["unknown"] == {"max_slope": math.radians(12.5), "max_height": 30.0}


def test_without_the_section_the_world_is_the_chart() -> None:
    d = load_design(REPAIRED)
    assert d.world.unknown is None
    assert "unknown" not in d.to_dict()["world"]  # chart-only documents are unchanged
    assert "unknown" not in tomllib.loads(REPAIRED.read_text(encoding="utf-8"))["world"]


@pytest.mark.parametrize(
    ("body", "key"),
    [
        ("max_slope_deg = 90.0\nmax_height = 30.0\n", "[world.unknown].max_slope_deg"),
        ("max_slope_deg = 0.0\nmax_height = 30.0\n", "[world.unknown].max_slope_deg"),
        ("max_slope_deg = -5.0\nmax_height = 30.0\n", "[world.unknown].max_slope_deg"),
        ("max_slope_deg = 10.0\nmax_height = 0.0\n", "[world.unknown].max_height"),
        ("max_slope_deg = 10.0\nmax_height = nan\n", "[world.unknown].max_height"),
        ("max_slope_deg = 10.0\nmax_height = 1e31\n", "[world.unknown].max_height"),
        ("max_slope_deg = 10.0\nmax_height = 1e-300\n", "[world.unknown].max_height"),
        ("max_slope_deg = 10.0\n", "[world.unknown].max_height"),
        ('max_slope_deg = 10.0\nmax_height = "tall"\n', "[world.unknown].max_height"),
        ("max_slope_deg = 10.0\nmax_height = 3.0\nmax_heigth = 2.0\n", "[world.unknown].max_heigth"),
    ],
)
def test_a_bad_value_exits_2_with_one_line_naming_the_key(tmp_path: Path, body: str, key: str) -> None:
    out, err = io.StringIO(), io.StringIO()
    code = main(["design", "show", str(_file(tmp_path, body))], out=out, err=err)
    lines = err.getvalue().strip().splitlines()
    assert code == 2 and len(lines) == 1 and key in lines[0], err.getvalue()
