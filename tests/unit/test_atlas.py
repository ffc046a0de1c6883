"""``rnmpc-verify atlas``: rows of parameter boxes, each cell's verdict derived from its box by the
kernel, and ``recheck`` of the atlas deriving every cell again from its re-checked boxes.

The paper preset's ``eq33.horizon`` holds exactly for w_bar <= sqrt(u_bar^2 ... ) (structural:
w_bar <= 2.36 m/s at u_bar = 20): so with that condition alone the atlas has certified cells,
refuted cells and an undecided cell about the exact end, in a second of checking.
"""

from __future__ import annotations

import io
import json
import math
import os
import shutil
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rnmpc_verify import load_preset
from rnmpc_verify.atlas import AtlasError, atlas, parse_axis, row_values
from rnmpc_verify.box import Box
from rnmpc_verify.certify.checklist import run_checklist
from rnmpc_verify.cli import main
from rnmpc_verify.documents.atlas import AtlasDocument
from rnmpc_verify.documents.serial import sha256_of
from rnmpc_verify.kernel.atlas import HOLDS, REFUTED, UNDECIDED, cells
from rnmpc_verify.kernel.recheck import recheck_path
from rnmpc_verify.report.atlas import render_atlas, write_atlas
from rnmpc_verify.testing.strategies import designs

W, U = "limits.heave_max", "limits.surge_max"
EQ33, R3 = "eq33.horizon", "remark3.tightened_sets"


@pytest.fixture(scope="module")
def paper():  # noqa: ANN201
    return load_preset("tase2024")


@pytest.fixture(scope="module")
def eq33(paper, tmp_path_factory) -> dict:  # noqa: ANN001
    """w_bar in [1, 3] at u_bar = 15, 20 (the file's): eq33 alone, two bisections."""
    a = atlas(paper, Box(W, 1.0, 3.0), U, 15.0, 20.0, rows=2, conditions=[EQ33], bisections=2)
    out = tmp_path_factory.mktemp("atlas") / "eq33"
    doc, files = write_atlas(a, out)
    return {"atlas": a, "doc": doc, "dir": out, "files": files}


def _copy(src: Path, dst: Path) -> Path:
    shutil.copytree(src, dst)
    return dst


def _rewrite(folder: Path, doc: dict) -> Path:
    p = folder / "atlas.json"
    p.write_text(json.dumps(doc), encoding="utf-8")
    return p


def _rejected(report) -> list:  # noqa: ANN001
    return [x for x in report.lines if x.status == "rejected"]


# --------------------------------------------------------------------------- cells, from entries


def _e(holds=(), fails=(), cid="c", reading="literal") -> dict:  # noqa: ANN001
    return {
        "condition": cid,
        "reading": reading,
        "holds_on": [list(x) for x in holds],
        "fails_on": [list(x) for x in fails],
        "claim_holds_on": [list(x) for x in holds],
    }


def test_a_monotone_row_holds_low_is_undecided_between_and_refuted_high() -> None:
    got = cells([_e(holds=[(1.0, 2.0)], fails=[(2.5, 3.0)])], 1.0, 3.0, [2.0, 2.5, 3.0])
    assert [(c["lo"], c["hi"], c["verdict"]) for c in got] == [
        (1.0, 2.0, HOLDS),
        (2.0, 2.5, UNDECIDED),
        (2.5, 3.0, REFUTED),
    ]
    assert got[1]["conditions"] == ["c[literal]"] and got[2]["conditions"] == ["c[literal]"]


def test_a_refuted_value_alone_is_a_cell_of_its_own() -> None:
    # a condition with no route: claimed at its probes only
    got = cells([_e(holds=[(1.0, 1.0)], fails=[(2.0, 2.0)])], 1.0, 3.0, [1.0, 2.0, 3.0])
    assert [(c["lo"], c["hi"], c["verdict"]) for c in got] == [
        (1.0, 1.0, HOLDS),
        (1.0, 3.0, UNDECIDED),  # one cell: the same verdict on both sides of the refuted value
        (2.0, 2.0, REFUTED),
    ]


def test_a_cell_holds_only_where_every_entry_holds() -> None:
    es = [_e(holds=[(1.0, 3.0)], cid="a"), _e(holds=[(1.0, 2.0)], cid="b")]
    got = cells(es, 1.0, 3.0, [3.0])
    assert [(c["lo"], c["hi"], c["verdict"], c["conditions"]) for c in got] == [
        (1.0, 2.0, HOLDS, []),
        (2.0, 3.0, UNDECIDED, ["b[literal]"]),
    ]


def test_neighbouring_pieces_alike_are_one_cell() -> None:
    es = [_e(holds=[(1.0, 2.0)], cid="a"), _e(holds=[(1.0, 1.5)], fails=[(2.5, 3.0)], cid="b")]
    got = cells(es, 1.0, 3.0, [1.2, 2.0, 2.5, 3.0])
    assert [(c["lo"], c["hi"], c["verdict"], c["conditions"]) for c in got] == [
        (1.0, 1.5, HOLDS, []),  # cut at 1.2 (a probe) and at 1.5, merged where alike
        (1.5, 2.0, UNDECIDED, ["b[literal]"]),
        (2.0, 2.5, UNDECIDED, ["a[literal]", "b[literal]"]),
        (2.5, 3.0, REFUTED, ["b[literal]"]),
    ]


def test_a_value_where_two_intervals_meet_or_an_end_held_alone_is_its_own_cell() -> None:
    es = [_e(holds=[(1.0, 2.0)], cid="a"), _e(holds=[(2.0, 3.0)], cid="a", reading="structural")]
    got = cells(es, 1.0, 3.0, [3.0])
    assert [(c["lo"], c["hi"], c["verdict"]) for c in got] == [
        (1.0, 2.0, UNDECIDED),
        (2.0, 2.0, HOLDS),  # both readings hold at 2.0 and only there
        (2.0, 3.0, UNDECIDED),
    ]
    got = cells([_e(holds=[(3.0, 3.0)])], 1.0, 3.0, [])
    assert [(c["lo"], c["hi"], c["verdict"]) for c in got] == [(1.0, 3.0, UNDECIDED), (3.0, 3.0, HOLDS)]
    got = cells([_e(holds=[(1.0, 1.0)])], 1.0, 3.0, [])
    assert [(c["lo"], c["hi"], c["verdict"]) for c in got] == [(1.0, 1.0, HOLDS), (1.0, 3.0, UNDECIDED)]


def test_a_one_value_box_is_one_cell() -> None:
    assert cells([_e(fails=[(2.0, 2.0)])], 2.0, 2.0, [2.0]) == [
        {"lo": 2.0, "hi": 2.0, "verdict": REFUTED, "conditions": ["c[literal]"]}
    ]


_grid = st.integers(0, 16).map(lambda k: 1.0 + k / 8)


@st.composite
def _entries(draw) -> tuple[list[dict], list[float]]:  # noqa: ANN001
    out = []
    for i in range(draw(st.integers(1, 4))):
        ivs = []
        for _ in range(2):
            a, b = sorted((draw(_grid), draw(_grid)))
            ivs.append((a, b))
        out.append(_e(holds=[ivs[0]], fails=[ivs[1]] if draw(st.booleans()) else [], cid=f"c{i}"))
    return out, sorted(set(draw(st.lists(_grid, max_size=4))) | {3.0})


@given(_entries())
def test_property_cells_cover_the_row_and_each_verdict_is_its_pieces(got: tuple) -> None:
    es, probes = got
    cs = cells(es, 1.0, 3.0, probes)
    pieces = [c for c in cs if c["lo"] < c["hi"]]
    assert pieces[0]["lo"] == 1.0 and pieces[-1]["hi"] == 3.0
    assert all(a["hi"] == b["lo"] for a, b in zip(pieces, pieces[1:], strict=False))
    for c in cs:
        mids = {c["lo"], c["hi"], (c["lo"] + c["hi"]) / 2}
        for x in mids:
            holds_all = all(any(a <= x <= b for a, b in e["holds_on"]) for e in es)
            failed = [e for e in es if any(a <= x <= b for a, b in e["fails_on"])]
            if c["verdict"] == HOLDS:
                assert holds_all
            if c["verdict"] == REFUTED:
                assert failed


# --------------------------------------------------------------------------- the atlas itself


def test_rows_are_evenly_spaced_with_the_files_value(paper) -> None:  # noqa: ANN001
    assert row_values(paper, U, 10.0, 20.0, 3) == (10.0, 15.0, 20.0)
    assert row_values(paper, U, 10.0, 18.0, 2) == (10.0, 18.0)  # 20 is outside
    assert row_values(paper, U, 16.0, 22.0, 2) == (16.0, 20.0, 22.0)
    assert row_values(paper, U, 0.1, 0.7, 4) == (0.1, 0.3, 0.5, 0.7)  # decimals, as a file holds them


def test_the_eq33_atlas_certifies_refutes_and_leaves_the_exact_end_undecided(eq33: dict) -> None:
    a = eq33["atlas"]
    assert [r.value for r in a.rows] == [15.0, 20.0]
    # the file's own row is checked at the file's own w_bar (the star's value), the other is not
    assert 2.0 in [v for v, _ in a.rows[1].box.probes] and 2.0 not in [v for v, _ in a.rows[0].box.probes]
    row = a.rows[1].cells
    held = [c for c in row if c["verdict"] == HOLDS]
    bad = [c for c in row if c["verdict"] == REFUTED]
    # structural: w_bar <= 2.36 exactly (u_bar = 20)
    assert held and max(c["hi"] for c in held) <= math.sqrt(2.36**2) and held[0]["lo"] == 1.0
    assert bad and min(c["lo"] for c in bad) > 2.36 and bad[-1]["hi"] == 3.0
    assert all(c["conditions"] == ["eq33.horizon[structural]"] for c in bad)
    # the slower design holds further out
    slow = a.rows[0].cells
    assert max(c["hi"] for c in slow if c["verdict"] == HOLDS) > max(c["hi"] for c in held)


def test_a_holds_cell_holds_at_every_sampled_value_and_a_refuted_one_fails(eq33: dict, paper) -> None:  # noqa: ANN001
    for r in eq33["atlas"].rows:
        d = paper.replace(U, r.value)
        for c in r.cells:
            if c["verdict"] == UNDECIDED:
                continue
            for x in (c["lo"], (c["lo"] + c["hi"]) / 2, c["hi"]):
                cl = run_checklist(d.replace(W, x), fixes=False, conditions=[EQ33])
                verdicts = {res.claim_verdict for cond in cl.conditions for res in cond.readings.values()}
                if c["verdict"] == HOLDS:
                    assert verdicts == {"holds"}, (r.value, x)
                else:
                    assert "fails" in verdicts, (r.value, x)


def test_the_atlas_document_validates_and_rechecks(eq33: dict) -> None:
    AtlasDocument.model_validate(eq33["doc"])
    rep = recheck_path(eq33["dir"] / "atlas.json")
    assert rep.exit_code == 0 and len(rep.lines) == 2
    assert all(x.status == "verified" for x in rep.lines)
    out = io.StringIO()
    assert main(["recheck", str(eq33["dir"] / "atlas.json")], out) == 0
    assert "2 of 2 claims bound and verified" in out.getvalue()
    assert {f.name for f in eq33["files"]} == {"atlas.json", "row-00.json", "row-01.json", "atlas.png", "atlas.md"}
    assert all(f.is_file() and f.stat().st_size > 0 for f in eq33["files"])


def test_the_text_names_every_cell(eq33: dict) -> None:
    text = render_atlas(eq33["doc"])
    n = sum(len(r["cells"]) for r in eq33["doc"]["rows"])
    assert text.count("  limits.heave_max") == n
    assert "conditions mapped: eq33.horizon; readings: literal, structural" in text
    assert "refuted: eq33.horizon [structural]" in text and "holds (every condition mapped certified)" in text


@settings(max_examples=8)
@given(
    design=designs(vary=("limits.surge_max", "mpc.dt", "mpc.horizon")),
    lo=st.integers(0, 40).map(lambda k: k / 8),
    width=st.integers(0, 40).map(lambda k: k / 8),
    # a point of the cell on a grid of 1/64 of it: a valid heave (a float t such as 3.6e-121 drew
    # w_bar = 7e-121, below the design file's 2^-256, a refused design, not a cell's value)
    t=st.integers(0, 64).map(lambda k: k / 64),
)
def test_property_on_random_designs_a_cell_that_holds_holds_and_a_refuted_one_fails(
    design, lo: float, width: float, t: float  # noqa: ANN001
) -> None:
    """Property, on random designs and boxes: every value drawn in a cell that holds is checked, on
    its own, to hold; every value drawn in a refuted cell to fail the condition the cell names."""
    conds = [EQ33, "property1.lipschitz"]
    a = atlas(design, Box(W, lo, lo + width), U, *(2 * [design.raw["limits"]["surge_max"]]), rows=1,
              conditions=conds, bisections=2)
    for c in a.rows[0].cells:
        if c["verdict"] == UNDECIDED:
            continue
        v = c["lo"] + (c["hi"] - c["lo"]) * t
        cl = run_checklist(design.replace(W, v), fixes=False, conditions=conds)
        got = {f"{cond.id}[{r}]": res.claim_verdict for cond in cl.conditions for r, res in cond.readings.items()}
        if c["verdict"] == HOLDS:
            assert set(got.values()) == {"holds"}, (v, c, got)
        else:
            assert all(got[n] == "fails" for n in c["conditions"]), (v, c, got)
    # a refutation's parameter value, checked on its own, fails; a box that holds holds where drawn
    box = a.rows[0].box
    for e in box.entries:
        if e["refuted_at"] is not None:
            cl = run_checklist(design.replace(W, e["refuted_at"]), (e["reading"],), fixes=False, conditions=conds)
            assert cl.condition(e["condition"]).readings[e["reading"]].claim_verdict == "fails", e
        if e["verdict"] == "holds":
            v = lo + width * t
            cl = run_checklist(design.replace(W, v), (e["reading"],), fixes=False, conditions=conds)
            assert cl.condition(e["condition"]).readings[e["reading"]].verdict == "holds", (v, e)


# --------------------------------------------------------------------------- forged atlases


def test_a_flipped_cell_is_rejected(eq33: dict, tmp_path: Path) -> None:
    f = _copy(eq33["dir"], tmp_path / "a")
    doc = json.loads((f / "atlas.json").read_text())
    cell = next(c for c in doc["rows"][1]["cells"] if c["verdict"] == UNDECIDED)
    cell["verdict"] = HOLDS
    bad = _rejected(recheck_path(_rewrite(f, doc)))
    assert [x.message for x in bad] == ["not the cells its re-checked box gives"]
    assert bad[0].condition == "atlas row limits.surge_max = 20.0"


def test_a_row_moved_to_another_value_is_rejected(eq33: dict, tmp_path: Path) -> None:
    f = _copy(eq33["dir"], tmp_path / "a")
    doc = json.loads((f / "atlas.json").read_text())
    doc["rows"][0]["value"] = 16.0
    bad = _rejected(recheck_path(_rewrite(f, doc)))
    assert [x.message for x in bad] == ["not of the design with that one change"]


def test_swapped_missing_and_edited_row_files_are_rejected(eq33: dict, tmp_path: Path) -> None:
    f = _copy(eq33["dir"], tmp_path / "a")
    a, b = (f / "row-00.json").read_bytes(), (f / "row-01.json").read_bytes()
    (f / "row-00.json").write_bytes(b)
    (f / "row-01.json").write_bytes(a)
    bad = _rejected(recheck_path(f / "atlas.json"))
    assert [x.message for x in bad] == ["not the one the atlas names"] * 2
    (f / "row-00.json").unlink()
    bad = _rejected(recheck_path(f / "atlas.json"))
    assert "cannot read" in bad[0].message and "row-00.json" in bad[0].message
    # a row whose box claims more, re-hashed so that the atlas names it: its box re-check rejects it
    g = _copy(eq33["dir"], tmp_path / "b")
    box = json.loads((g / "row-01.json").read_text())
    e = next(e for e in box["conditions"] if e["verdict"] != "holds")
    e["verdict"], e["holds_on"] = "holds", [[box["lo"], box["hi"]]]
    (g / "row-01.json").write_text(json.dumps(box))
    doc = json.loads((g / "atlas.json").read_text())
    doc["rows"][1]["box_sha256"] = sha256_of(box)
    bad = _rejected(recheck_path(_rewrite(g, doc)))
    assert len(bad) == 1 and bad[0].message.startswith("eq33.horizon[structural]: ")


def test_a_row_of_another_box_is_rejected(eq33: dict, paper, tmp_path: Path) -> None:  # noqa: ANN001
    f = _copy(eq33["dir"], tmp_path / "a")
    doc = json.loads((f / "atlas.json").read_text())
    doc["x_hi"] = 2.5
    bad = _rejected(recheck_path(_rewrite(f, doc)))
    assert [x.message for x in bad] == ["not a box of the atlas's x axis"] * 2


@pytest.mark.parametrize(
    "edit, words",
    [
        (lambda d: d["rows"].reverse(), "rows: distinct values in increasing order"),
        (lambda d: d.update(y_hi=17.0), "rows: distinct values in increasing order"),
        (lambda d: d["rows"][1].update(box_file="row-00.json"), "each row's box in a file of its own"),
        (lambda d: d["rows"][0].update(box_file="../row-00.json"), "box_file"),
        (lambda d: d["rows"][0].update(box_file="/etc/passwd"), "box_file"),
        (lambda d: d.update(y_key=W), "the y key must differ from the x key"),
        (lambda d: d.update(y_key="mpc.horizon"), "an integer at mpc.horizon"),
        (lambda d: d.update(x_key="mpc.dt"), "a box may span"),
        (lambda d: d.update(extra=1), "extra"),
        (lambda d: d["rows"][0]["cells"][0].update(verdict="maybe"), "verdict"),
        (lambda d: d.update(schema_version="2"), "schema_version"),
        (lambda d: d.update(scope=["eq33.horizon", "remark3.tightened_sets"]), "closed under depends_on"),
        (lambda d: d.update(scope=["nosuch.condition"]), "scope: conditions of the paper formulation"),
        (lambda d: d.update(readings=["literal", "literal"]), "readings: distinct readings"),
        (lambda d: d.update(readings=["euler"]), "readings: distinct readings"),
        (lambda d: d["rows"][0].update(value="15.0"), "value"),
        (lambda d: d["rows"][0]["cells"][0].update(lo=True), "lo"),
    ],
)
def test_malformed_atlases_are_refused_in_one_line(eq33: dict, tmp_path: Path, edit, words: str) -> None:  # noqa: ANN001
    f = _copy(eq33["dir"], tmp_path / "a")
    doc = json.loads((f / "atlas.json").read_text())
    edit(doc)
    err = io.StringIO()
    code = main(["recheck", str(_rewrite(f, doc))], io.StringIO(), err)
    assert code == 2 and words in err.getvalue() and err.getvalue().count("\n") == 1, err.getvalue()


def test_a_changed_design_is_not_bound(eq33: dict, tmp_path: Path) -> None:
    f = _copy(eq33["dir"], tmp_path / "a")
    doc = json.loads((f / "atlas.json").read_text())
    doc["design_file"]["limits"]["heave_max"] = 1.5
    rep = recheck_path(_rewrite(f, doc))
    assert rep.exit_code != 0


def test_a_row_file_that_is_a_fifo_is_refused_without_blocking(eq33: dict, tmp_path: Path) -> None:
    f = _copy(eq33["dir"], tmp_path / "a")
    (f / "row-01.json").unlink()
    os.mkfifo(f / "row-01.json")
    bad = _rejected(recheck_path(f / "atlas.json"))
    assert len(bad) == 1 and "not a regular file" in bad[0].message


# --------------------------------------------------------------------------- the command


@pytest.mark.parametrize(
    "argv, words",
    [
        (["--x", "mpc.dt=0.5:1", "--y", "limits.surge_max=10:20"], "--x mpc.dt: a box may span"),
        (["--x", "limits.heave_max=2:1", "--y", "limits.surge_max=10:20"], "--x limits.heave_max: LO"),
        (["--x", "limits.heave_max=1:2", "--y", "limits.heave_max=1:2"], "must differ from the x key"),
        (["--x", "limits.heave_max=1:2", "--y", "mpc.horizon=3:5"], "an integer at mpc.horizon"),
        (["--x", "limits.heave_max=1:2", "--y", "limits.surge_max=nan:20"], "finite"),
        (["--x", "limits.heave_max=1:2", "--y", "limits.surge_max=20"], "write KEY=LO:HI"),
        (["--x", "limits.heave_max=1:2", "--y", "limits.surge_max=-5:20"], "not a valid design"),
        (["--x", "limits.heave_max=1:2", "--y", "nosuch.key=1:2"], "no real number at nosuch.key"),
        (["--x", "limits.heave_max=1:2", "--y", "limits.surge_max=10:20", "--rows", "0"], "--rows"),
        (["--x", "limits.heave_max=1:2", "--y", "limits.surge_max=10:20", "--condition", "x.y"], "x.y"),
    ],
)
def test_bad_axes_are_one_line_exit_2_before_any_work(tmp_path: Path, argv: list, words: str) -> None:
    err = io.StringIO()
    out = tmp_path / "out"
    code = main(["atlas", *argv, "-o", str(out)], io.StringIO(), err)
    assert code == 2 and words in err.getvalue() and err.getvalue().count("\n") == 1, err.getvalue()
    assert not out.exists()


def test_a_directory_of_other_files_is_not_replaced(tmp_path: Path) -> None:
    (tmp_path / "keep.txt").write_text("mine")
    err = io.StringIO()
    argv = ["atlas", "--x", "limits.heave_max=1:2", "--y", "limits.surge_max=10:20", "-o", str(tmp_path)]
    assert main(argv, io.StringIO(), err) == 2 and "atlas.json" in err.getvalue()
    assert (tmp_path / "keep.txt").read_text() == "mine"


def test_parse_axis() -> None:
    assert parse_axis("--y", "formulation.cruise_speed=10:20") == ("formulation.cruise_speed", 10.0, 20.0)
    with pytest.raises(AtlasError, match="LO = 3.0 > HI = 2.0"):
        parse_axis("--y", "a.b=3:2")


def test_the_cli_writes_what_the_api_returns(eq33: dict, tmp_path: Path) -> None:
    out = io.StringIO()
    argv = ["atlas", "--x", "limits.heave_max=1:3", "--y", "limits.surge_max=15:20", "--rows", "2"]
    argv += ["--condition", EQ33, "--bisections", "2", "-o", str(tmp_path / "o")]
    assert main(argv, out, io.StringIO()) == 0
    got = json.loads((tmp_path / "o" / "atlas.json").read_text())
    assert got["rows"] == eq33["doc"]["rows"]
    assert "wrote " in out.getvalue() and out.getvalue().startswith(render_atlas(got))


def test_a_row_spends_at_most_its_probes(paper) -> None:  # noqa: ANN001
    from rnmpc_verify.box import BoxError, box_check

    one = box_check(paper, Box(W, 1.0, 20.0), conditions=[EQ33], max_probes=1)
    assert [v for v, _ in one.probes] == [20.0]  # the upper end only: the rest is not bisected
    assert len(box_check(paper, Box(W, 1.0, 20.0), conditions=[EQ33], max_probes=3).probes) == 3
    for bad in (0, 33):
        with pytest.raises(BoxError, match="probes: from 1 to 32"):
            box_check(paper, Box(W, 1.0, 2.0), conditions=[EQ33], max_probes=bad)
    with pytest.raises(AtlasError, match="--probes: from 1 to 32"):
        atlas(paper, Box(W, 1.0, 2.0), U, 15.0, 20.0, conditions=[EQ33], max_probes=0)
