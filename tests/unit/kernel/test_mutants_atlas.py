"""The re-check of atlas documents, line by line: each rejection's whole line, the notes, the limits
and the axes' messages, exactly (the mutation group ``atlas`` of ``tests/mutation/groups.toml``)."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from rnmpc_verify import load_preset
from rnmpc_verify.atlas import atlas
from rnmpc_verify.box import Box
from rnmpc_verify.design import Design
from rnmpc_verify.documents.serial import sha256_of
from rnmpc_verify.errors import CertificateError, DesignError
from rnmpc_verify.kernel.atlas import is_atlas_document, recheck_atlas_document
from rnmpc_verify.kernel.expr import LimitError
from rnmpc_verify.kernel.recheck import REJECTED, VERIFIED, Line, recheck_path
from rnmpc_verify.report.atlas import write_atlas
from rnmpc_verify.settings import READINGS

W, U = "limits.heave_max", "limits.surge_max"
ROW15 = "atlas row limits.surge_max = 15.0"
ROW20 = "atlas row limits.surge_max = 20.0"


@pytest.fixture(scope="module")
def small(tmp_path_factory) -> Path:  # noqa: ANN001
    a = atlas(load_preset(), Box(W, 1.0, 3.0), U, 15.0, 20.0, rows=2, conditions=["eq33.horizon"], bisections=1)
    out = tmp_path_factory.mktemp("m") / "a"
    write_atlas(a, out)
    return out


@pytest.fixture(scope="module")
def whole(tmp_path_factory) -> Path:
    """Every condition of the formulation, in every reading, at one value: the largest scope and
    reading set an atlas may have."""
    a = atlas(load_preset(), Box(W, 2.0, 2.0), U, 20.0, 20.0, rows=1, readings=READINGS)
    out = tmp_path_factory.mktemp("w") / "a"
    write_atlas(a, out)
    return out


def _copy(src: Path, tmp: Path) -> tuple[Path, dict]:
    f = tmp / "c"
    shutil.copytree(src, f)
    return f, json.loads((f / "atlas.json").read_text())


def _lines(folder: Path, doc: dict) -> list[Line]:
    return list(recheck_atlas_document(doc, folder).lines)


def test_is_atlas_document() -> None:
    assert is_atlas_document({"kind": "rnmpc-verify atlas"})
    for doc in ({"kind": "rnmpc-verify box"}, {}, [], "rnmpc-verify atlas", None, {"kind": ["rnmpc-verify atlas"]}):
        assert not is_atlas_document(doc)


def test_a_check_document_is_not_read_as_an_atlas(tmp_path: Path) -> None:
    p = tmp_path / "x.json"
    p.write_text(json.dumps({"kind": "rnmpc-verify box"}))
    with pytest.raises(CertificateError) as err:
        recheck_path(p)
    assert "atlas" not in str(err.value)


def test_the_largest_scope_and_every_reading_recheck(whole: Path) -> None:
    rep = recheck_path(whole / "atlas.json")
    assert [x.status for x in rep.lines] == [VERIFIED] and rep.lines[0].rebuilt == "1 cell"
    doc = json.loads((whole / "atlas.json").read_text())
    assert doc["readings"] == list(READINGS) and len(doc["scope"]) == 13


def test_the_verified_lines_and_notes_are_exact(small: Path) -> None:
    doc = json.loads((small / "atlas.json").read_text())
    rep = recheck_atlas_document(doc, small)
    n = []
    for r in doc["rows"]:
        box = json.loads((small / r["box_file"]).read_text())
        from rnmpc_verify.kernel.box import recheck_box_document

        n.append(len(recheck_box_document(box).lines))
    assert rep.notes == (
        f"{sum(n)} lines of the embedded box documents re-checked",
        "a row is the design at its y value exactly: nothing is claimed between rows",
    )
    for line, r in zip(rep.lines, doc["rows"], strict=True):
        counts = {v: sum(c["verdict"] == v for c in r["cells"]) for v in ("holds", "refuted", "undecided")}
        got = ", ".join(f"{k} {v}" for v, k in counts.items() if k)
        assert line == Line(
            f"atlas row limits.surge_max = {r['value']!r}", "-", VERIFIED, f"{len(r['cells'])} cell" + ("" if len(r["cells"]) == 1 else "s"),
            f"{got}; its box re-checked",
        )


def test_a_row_that_is_not_a_valid_design_is_one_rejected_line(small: Path, monkeypatch) -> None:  # noqa: ANN001
    # the valid values of every key are an interval, so the axes' ends being valid designs cover
    # the rows; the check stays for a key whose range is not, and is reached here by a patch
    doc = json.loads((small / "atlas.json").read_text())
    real, seen = Design.replace, []

    def replace(self, key, value):  # noqa: ANN001, ANN202
        seen.append((key, value))
        if (key, value) == (U, 15.0) and seen.count((U, 15.0)) == 2:  # the row's, not the axis end's
            raise DesignError("limits.surge_max = 15.0: refused")
        return real(self, key, value)

    monkeypatch.setattr(Design, "replace", replace)
    lines = _lines(small, doc)
    assert lines[0] == Line(ROW15, "-", REJECTED, "the row", "not a valid design: limits.surge_max = 15.0: refused")
    assert lines[1].status == VERIFIED and len(lines) == 2  # the next row is still checked


def test_a_missing_row_file_is_one_rejected_line_and_the_next_row_is_checked(small: Path, tmp_path: Path) -> None:
    f, doc = _copy(small, tmp_path)
    (f / "row-00.json").unlink()
    lines = _lines(f, doc)
    assert lines[0] == Line(
        ROW15, "-", REJECTED, "its box document",
        f"cannot read document {str(f / 'row-00.json')!r}: No such file or directory",
    )
    assert lines[1].status == VERIFIED and len(lines) == 2


def test_a_row_file_over_the_limit_is_refused(small: Path, tmp_path: Path, monkeypatch) -> None:  # noqa: ANN001
    import rnmpc_verify.kernel.recheck as rk

    f, doc = _copy(small, tmp_path)
    size = (f / "row-00.json").stat().st_size
    monkeypatch.setattr(rk, "MAX_FILE_BYTES", size - 1)
    lines = _lines(f, doc)
    assert lines[0].status == REJECTED and "over the limit of" in lines[0].message
    monkeypatch.setattr(rk, "MAX_FILE_BYTES", max(size, (f / "row-01.json").stat().st_size))
    assert [x.status for x in _lines(f, doc)] == [VERIFIED, VERIFIED]


def test_a_row_file_of_another_hash_is_one_rejected_line(small: Path, tmp_path: Path) -> None:
    f, doc = _copy(small, tmp_path)
    doc["rows"][0]["box_sha256"] = "0" * 64
    lines = _lines(f, doc)
    assert lines[0] == Line(ROW15, "-", REJECTED, "its box document row-00.json", "not the one the atlas names")
    assert lines[1].status == VERIFIED and len(lines) == 2


@pytest.mark.parametrize("field", ["design_file", "design_sha256"])
def test_a_row_box_of_another_design_is_rejected_by_either_binding(small: Path, tmp_path: Path, field: str) -> None:
    f, doc = _copy(small, tmp_path)
    box = json.loads((f / "row-00.json").read_text())
    if field == "design_file":
        box["design_file"]["limits"]["surge_min"] = 1.0  # the hash left as it was
    else:
        box["design_sha256"] = "1" * 64
    (f / "row-00.json").write_text(json.dumps(box))
    doc["rows"][0]["box_sha256"] = sha256_of(box)
    lines = _lines(f, doc)
    assert lines[0] == Line(ROW15, "-", REJECTED, "its box document", "not of the design with that one change")
    assert lines[1].status == VERIFIED


def test_a_row_box_that_raises_is_one_rejected_line(small: Path, tmp_path: Path) -> None:
    f, doc = _copy(small, tmp_path)
    box = json.loads((f / "row-00.json").read_text())
    box["scope"] = ["no.such"]
    (f / "row-00.json").write_text(json.dumps(box))
    doc["rows"][0]["box_sha256"] = sha256_of(box)
    doc["scope"] = ["eq33.horizon"]
    lines = _lines(f, doc)
    assert lines[0] == Line(ROW15, "-", REJECTED, "its box document", "not of the atlas's readings and conditions")
    assert lines[1].status == VERIFIED and len(lines) == 2
    # a box whose own re-check raises: named on its row, the next row checked
    box["scope"], box["extra"] = ["eq33.horizon"], 1
    (f / "row-00.json").write_text(json.dumps(box))
    doc["rows"][0]["box_sha256"] = sha256_of(box)
    lines = _lines(f, doc)
    got = lines[0]
    assert (got.condition, got.reading, got.status, got.rebuilt) == (ROW15, "-", REJECTED, "its box document")
    assert got.message == "extra: Extra inputs are not permitted"
    assert lines[1].status == VERIFIED and len(lines) == 2


def test_a_row_box_of_another_x_box_is_one_rejected_line(small: Path, tmp_path: Path) -> None:
    f, doc = _copy(small, tmp_path)
    box = json.loads((f / "row-00.json").read_text())
    box["hi"] = 2.5
    (f / "row-00.json").write_text(json.dumps(box))
    doc["rows"][0]["box_sha256"] = sha256_of(box)
    lines = _lines(f, doc)
    assert lines[0] == Line(ROW15, "-", REJECTED, "its box document", "not a box of the atlas's x axis")
    assert lines[1].status == VERIFIED and len(lines) == 2


def test_a_row_box_with_a_rejected_line_is_named_by_it(small: Path, tmp_path: Path) -> None:
    f, doc = _copy(small, tmp_path)
    box = json.loads((f / "row-00.json").read_text())
    e = box["conditions"][0]
    e["fails_on"] = [[box["lo"], box["hi"]]]  # a claim the kernel does not derive
    (f / "row-00.json").write_text(json.dumps(box))
    doc["rows"][0]["box_sha256"] = sha256_of(box)
    lines = _lines(f, doc)
    want = f"{e['condition']}[{e['reading']}]: fails_on differs from the kernel's"
    assert lines[0] == Line(ROW15, "-", REJECTED, "its box document", want)
    assert lines[1].status == VERIFIED and len(lines) == 2


def test_the_axes_messages_are_exact(small: Path) -> None:
    doc = json.loads((small / "atlas.json").read_text())
    with pytest.raises(CertificateError) as err:
        recheck_atlas_document({**doc, "y_key": W}, small)
    assert str(err.value) == "axes: --y limits.heave_max: the y key must differ from the x key"
    for bad, words in (
        ({"scope": ["remark3.tightened_sets"]}, "scope: conditions of the paper formulation, in its order, closed under depends_on"),
        ({"readings": ["literal", "literal"]}, "readings: distinct readings of"),
        ({"rows": doc["rows"][::-1]}, "rows: distinct values in increasing order, each in [y_lo, y_hi]"),
        ({"y_hi": float("inf")}, "axes: --y limits.surge_max: LO and HI must be finite"),
        ({"y_lo": float("-inf")}, "axes: --y limits.surge_max: LO and HI must be finite"),
        ({"y_lo": 20.5, "y_hi": 20.0}, "axes: --y limits.surge_max: LO = 20.5 > HI = 20.0"),
        ({"rows": [doc["rows"][0], {**doc["rows"][1], "box_file": "row-00.json"}]}, "rows: each row's box in a file of its own"),
    ):
        with pytest.raises(CertificateError) as err:
            recheck_atlas_document({**doc, **bad}, small)
        assert str(err.value).startswith(words), str(err.value)


def test_the_nesting_limit_is_exact(small: Path) -> None:
    doc = json.loads((small / "atlas.json").read_text())
    from rnmpc_verify.documents.files import json_depth

    def nest(k: int) -> object:
        x: object = 0
        for _ in range(k):
            x = [x]
        return x

    base = json_depth({**doc, "extra": 0})
    at = {**doc, "extra": nest(64 - 1)}
    assert json_depth(at) == 64 > base
    with pytest.raises(CertificateError) as err:  # within the limit: refused by the model
        recheck_atlas_document(at, small)
    assert "nested deeper" not in str(err.value) and "extra" in str(err.value)
    with pytest.raises(LimitError) as err:
        recheck_atlas_document({**doc, "extra": nest(64)}, small)
    assert str(err.value) == "the document is nested deeper than 64"


def test_a_flipped_cell_is_one_rejected_line_and_the_next_row_is_checked(small: Path, tmp_path: Path) -> None:
    f, doc = _copy(small, tmp_path)
    doc["rows"][0]["cells"][0]["conditions"] = ["made.up[literal]"]
    lines = _lines(f, doc)
    assert lines[0] == Line(ROW15, "-", REJECTED, "its cells", "not the cells its re-checked box gives")
    assert lines[1].status == VERIFIED and len(lines) == 2
