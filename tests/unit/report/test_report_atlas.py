"""``report --atlas DIR``: the atlas is re-checked before the long work, and the report embeds its
section, figure and files (``atlas/``), which re-check where they are copied."""

from __future__ import annotations

import io
import json
import shutil
from pathlib import Path

import pytest

from rnmpc_verify import load_preset
from rnmpc_verify.atlas import atlas
from rnmpc_verify.box import Box
from rnmpc_verify.cli import main
from rnmpc_verify.documents.report import ReportDocument
from rnmpc_verify.kernel.recheck import recheck_path
from rnmpc_verify.report.atlas import write_atlas

W, U = "limits.heave_max", "limits.surge_max"


@pytest.fixture(scope="module")
def atlas_dir(tmp_path_factory) -> Path:  # noqa: ANN001
    a = atlas(load_preset(), Box(W, 1.0, 3.0), U, 15.0, 20.0, rows=2, conditions=["eq33.horizon"], bisections=2)
    out = tmp_path_factory.mktemp("a") / "atlas"
    write_atlas(a, out)
    return out


def _report(args: list[str], cached_gather) -> tuple[int, str, str]:  # noqa: ANN001
    out, err = io.StringIO(), io.StringIO()
    return main(["report", "--no-sim", *args], out, err), out.getvalue(), err.getvalue()


def test_the_report_embeds_the_rechecked_atlas(atlas_dir: Path, tmp_path: Path, cached_gather) -> None:  # noqa: ANN001
    code, out, err = _report(["-o", str(tmp_path / "r"), "--atlas", str(atlas_dir)], cached_gather)
    assert code == 0, err
    r = tmp_path / "r"
    doc = json.loads((r / "report.json").read_text())
    ReportDocument.model_validate(doc)
    index = json.loads((atlas_dir / "atlas.json").read_text())
    assert doc["atlas"]["rows"] == index["rows"] and doc["atlas"]["x_key"] == W
    assert sorted(p.name for p in (r / "atlas").iterdir()) == ["atlas.json", "row-00.json", "row-01.json"]
    assert (r / "figures" / "atlas.png").stat().st_size > 0
    md, page = (r / "report.md").read_text(), (r / "report.html").read_text()
    assert "## Design-space atlas" in md and "recheck atlas/atlas.json" in md
    assert 'id="atlas"' in page and "data:image/png;base64," in page.split('id="atlas"', 1)[1]
    # one table line per cell, each naming what the document says
    section = md.split("## Design-space atlas", 1)[1]
    lines = [ln for ln in section.splitlines() if ln.startswith(("| 15 |", "| 20 |"))]
    assert len(lines) == sum(len(row["cells"]) for row in index["rows"])
    assert any(ln.endswith("| refuted | eq33.horizon [structural] |") for ln in lines)
    # each condition's margin beside its certified range of w_bar, from the file's own row (u_bar = 20)
    tol = {(t["condition"], t["reading"]): t for t in doc["atlas"]["tolerances"]}
    assert tol[("eq33.horizon", "structural")]["range"].startswith("[1 (the box's end), 2.")
    assert "its claim refuted on [2." in tol[("eq33.horizon", "structural")]["range"]
    assert tol[("eq33.horizon", "literal")]["range"] == "[1 (the box's end), 3 (the box's end)] m/s"
    assert tol[("eq33.horizon", "literal")]["margin"] == "0.9702 steps"
    assert "| eq33.horizon | structural | holds | 0.072 steps | [1 (the box's end), 2." in md
    rep = recheck_path(r / "atlas" / "atlas.json")
    assert rep.exit_code == 0 and len(rep.lines) == 2


def _forged(atlas_dir: Path, tmp_path: Path) -> Path:
    f = tmp_path / "forged"
    shutil.copytree(atlas_dir, f)
    doc = json.loads((f / "atlas.json").read_text())
    cell = next(c for c in doc["rows"][1]["cells"] if c["verdict"] == "undecided")
    cell["verdict"] = "holds"
    (f / "atlas.json").write_text(json.dumps(doc))
    return f


def _fifo_row(atlas_dir: Path, tmp_path: Path) -> Path:
    import os

    f = tmp_path / "fifo"
    shutil.copytree(atlas_dir, f)
    (f / "row-01.json").unlink()
    os.mkfifo(f / "row-01.json")
    return f


def _bad_name(atlas_dir: Path, tmp_path: Path) -> Path:
    f = tmp_path / "name"
    shutil.copytree(atlas_dir, f)
    doc = json.loads((f / "atlas.json").read_text())
    doc["rows"][0]["box_file"] = "../../etc/passwd"
    (f / "atlas.json").write_text(json.dumps(doc))
    return f


@pytest.mark.parametrize(
    "make, words",
    [
        (lambda a, t: t / "missing", "cannot read"),
        (_fifo_row, "not a regular file"),  # refused without blocking
        (_bad_name, "its rows do not name their box documents row-NN.json"),
        (lambda a, t: _forged(a, t), "not verified: atlas row limits.surge_max = 20.0: not the cells"),
    ],
)
def test_a_bad_atlas_is_refused_before_the_long_work(
    atlas_dir: Path, tmp_path: Path, cached_gather, make, words: str  # noqa: ANN001
) -> None:
    code, _, err = _report(["-o", str(tmp_path / "r"), "--atlas", str(make(atlas_dir, tmp_path))], cached_gather)
    assert code == 2 and words in err and err.count("\n") == 1, err
    assert not cached_gather  # refused before the checklist
    assert not (tmp_path / "r").exists()


def test_an_atlas_of_another_design_is_refused(atlas_dir: Path, tmp_path: Path, cached_gather) -> None:  # noqa: ANN001
    other = tmp_path / "other.toml"
    text = (Path(__file__).parents[3] / "rnmpc_verify" / "presets" / "tase2024.toml").read_text()
    other.write_text(text.replace("heave_max = 2.0", "heave_max = 1.5"))
    code, _, err = _report([str(other), "-o", str(tmp_path / "r"), "--atlas", str(atlas_dir)], cached_gather)
    assert code == 2 and "the atlas is of another design than this report's" in err, err


REPORTS = Path(__file__).parents[3] / "reports"


@pytest.mark.parametrize(
    "name", ["tase2024", pytest.param("tase2024_repaired", marks=pytest.mark.slow)]  # the repaired: ~10 min
)
def test_the_committed_atlases_recheck_and_are_the_reports(name: str) -> None:
    """Every cell of the reference reports' atlases re-checks, and report.json shows those cells."""
    rep = recheck_path(REPORTS / name / "atlas" / "atlas.json")
    assert rep.exit_code == 0 and rep.lines and all(x.status == "verified" for x in rep.lines)
    index = json.loads((REPORTS / name / "atlas" / "atlas.json").read_text())
    doc = json.loads((REPORTS / name / "report.json").read_text())
    assert doc["atlas"]["rows"] == index["rows"]
    assert doc["atlas"]["y_key"] == {"tase2024": "limits.surge_max", "tase2024_repaired": "formulation.cruise_speed"}[name]
    assert "## Design-space atlas" in (REPORTS / name / "report.md").read_text()
