"""Hostile review of ``rnmpc-verify atlas`` / ``recheck DIR/atlas.json`` / ``report --atlas``.

Forged atlases (each edit re-hashed where it touches a row's box document so that the sha256 the
atlas names matches) must never re-check as verified, crash, or make ``report --atlas`` crash; the
command must write atlases that re-check. The first tests are the review's findings, fixed (strict
numbers in atlas and box documents, the rows' readings and conditions bound to the atlas's, row
values kept inside the y axis); the others pin attacks that were refused from the start.
"""

from __future__ import annotations

import io
import json
import os
import shutil
from collections.abc import Callable
from pathlib import Path

import pytest

from rnmpc_verify import load_preset
from rnmpc_verify.atlas import atlas, row_values
from rnmpc_verify.box import Box
from rnmpc_verify.certify.checklist import run_checklist
from rnmpc_verify.cli import main
from rnmpc_verify.documents.serial import sha256_of
from rnmpc_verify.errors import RnmpcError
from rnmpc_verify.kernel.atlas import HOLDS, REFUTED
from rnmpc_verify.report import build
from rnmpc_verify.report.atlas import write_atlas

W, U, EQ33 = "limits.heave_max", "limits.surge_max", "eq33.horizon"


@pytest.fixture(scope="module")
def paper():  # noqa: ANN201
    return load_preset("tase2024")


@pytest.fixture(scope="module")
def base(paper, tmp_path_factory) -> Path:  # noqa: ANN001
    """w_bar in [1, 3] at u_bar = 15, 20: eq33 alone, both readings, two bisections."""
    a = atlas(paper, Box(W, 1.0, 3.0), U, 15.0, 20.0, rows=2, conditions=[EQ33], bisections=2)
    out = tmp_path_factory.mktemp("hostile") / "base"
    write_atlas(a, out)
    return out


def _one_row(paper, tmp_path_factory, name: str, **kw) -> Path:  # noqa: ANN001
    """The box document of the u_bar = 20 row alone, checked with other options (``kw``)."""
    a = atlas(paper, Box(W, 1.0, 3.0), U, 20.0, 20.0, rows=1, bisections=2, **kw)
    out = tmp_path_factory.mktemp("hostile") / name
    write_atlas(a, out)
    return out


@pytest.fixture(scope="module")
def literal_row(paper, tmp_path_factory) -> Path:  # noqa: ANN001
    return _one_row(paper, tmp_path_factory, "literal", readings=("literal",), conditions=[EQ33])


@pytest.fixture(scope="module")
def wider_row(paper, tmp_path_factory) -> Path:  # noqa: ANN001
    return _one_row(paper, tmp_path_factory, "wider", conditions=[EQ33, "property1.lipschitz"])


def _copy(src: Path, dst: Path) -> Path:
    shutil.copytree(src, dst)
    return dst


def _load(d: Path, name: str = "atlas.json") -> dict:
    return json.loads((d / name).read_text())


def _save(d: Path, doc: object, name: str = "atlas.json") -> None:
    (d / name).write_text(json.dumps(doc))


def _rehash(d: Path) -> None:
    """Make the atlas name the sha256 of whatever JSON now lies in each row's file."""
    doc = _load(d)
    for r in doc["rows"]:
        p = d / r["box_file"]
        if p.is_file() and not p.is_symlink():
            try:
                r["box_sha256"] = sha256_of(json.loads(p.read_text()))
            except (ValueError, RecursionError):
                pass
    _save(d, doc)


def _recheck(d: Path) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    code = main(["recheck", str(d / "atlas.json")], out, err)
    return code, out.getvalue(), err.getvalue()


def _no_crash(code: int, err: str) -> None:
    assert code in (0, 1, 2) and "internal error" not in err and "Traceback" not in err, (
        f"exit {code}, a crash: {err.strip()[-300:]}"
    )


def _edit_box(d: Path, row: int, edit: Callable[[dict], None]) -> None:
    name = _load(d)["rows"][row]["box_file"]
    box = _load(d, name)
    edit(box)
    _save(d, box, name)
    _rehash(d)


# --------------------------------------------------------------------------- defects


@pytest.mark.parametrize(
    "edit",
    [
        pytest.param(lambda b: b["probes"][0].update(value=str(b["probes"][0]["value"])), id="probe-value"),
        pytest.param(
            lambda b: b["conditions"][0].update(
                holds_on=[[str(a), str(z)] for a, z in b["conditions"][0]["holds_on"]]
            ),
            id="entry-interval",
        ),
    ],
)
def test_a_numeric_string_in_a_row_box_is_refused_not_a_crash(
    base: Path, tmp_path: Path, edit  # noqa: ANN001
) -> None:
    """kernel/atlas.py derives the cells from the raw box JSON (``box["conditions"]``,
    ``p["value"]``) after the box re-check validated a lax pydantic copy of it: "3.0" passes the
    box re-check as 3.0, then ``cells`` compares float <= str (exit 3, internal TypeError)."""
    d = _copy(base, tmp_path / "a")
    _edit_box(d, 1, edit)
    code, _, err = _recheck(d)
    _no_crash(code, err)
    assert code != 0


@pytest.mark.parametrize(
    "edit",
    [
        pytest.param(lambda d: d["rows"][1]["cells"][0].update(lo="1.0"), id="cell-lo"),
        pytest.param(lambda d: d["rows"][1]["cells"][-1].update(hi="3"), id="cell-hi"),
        pytest.param(lambda d: d["rows"][1].update(value="20.0"), id="row-value"),
        pytest.param(lambda d: d.update(x_lo="1.0"), id="x_lo"),
    ],
)
def test_an_atlas_with_numbers_as_strings_is_not_verified(base: Path, tmp_path: Path, edit) -> None:  # noqa: ANN001
    """documents/atlas.py's float fields coerce "1.0" (pydantic lax mode) and the kernel compares
    the coerced copy: the malformed document re-checks as verified (exit 0)."""
    d = _copy(base, tmp_path / "a")
    doc = _load(d)
    edit(doc)
    _save(d, doc)
    code, out, err = _recheck(d)
    assert code == 2, f"exit {code}: a document with a number written as a string: {out[-200:]}{err}"


@pytest.mark.parametrize(
    "edit",
    [
        pytest.param(lambda d: d["rows"][1]["cells"][0].update(lo="1.0"), id="cell-lo"),
        pytest.param(lambda d: d["rows"][1].update(value="20.0"), id="row-value"),
        pytest.param(lambda d: d.update(x_lo="1.0"), id="x_lo"),
    ],
)
def test_report_atlas_does_not_crash_on_an_atlas_recheck_let_through(
    base: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, edit  # noqa: ANN001
) -> None:
    """load_atlas re-checks (verified) and returns the raw document; plot_atlas (report/atlas.py)
    then does arithmetic on the strings: exit 3 instead of a one-line refusal."""

    def stop(*a, **k):  # noqa: ANN002, ANN003, ANN202
        raise RnmpcError("STOP: the atlas stage passed")

    monkeypatch.setattr(build, "gather", stop)
    d = _copy(base, tmp_path / "a")
    doc = _load(d)
    edit(doc)
    _save(d, doc)
    err = io.StringIO()
    code = main(["report", "--no-sim", "-o", str(tmp_path / "r"), "--atlas", str(d)], io.StringIO(), err)
    _no_crash(code, err.getvalue())
    assert not (tmp_path / "r").exists()


def test_a_row_checked_in_fewer_readings_is_not_verified(
    base: Path, literal_row: Path, paper, tmp_path: Path  # noqa: ANN001
) -> None:
    """The atlas records no readings or scope and kernel/atlas.py never compares the rows' box
    ``readings``/``scope``: splice in a literal-only box of the u_bar = 20 row (a genuine box
    document) and the atlas re-checks, its [2, 3] cell "holds (every condition certified)" while
    eq33.horizon[structural] fails at w_bar = 2.75, as the atlas's own other reading said."""
    d = _copy(base, tmp_path / "a")
    shutil.copyfile(literal_row / "row-00.json", d / "row-01.json")
    doc = _load(d)
    doc["rows"][1]["cells"] = _load(literal_row)["rows"][0]["cells"]
    _save(d, doc)
    _rehash(d)
    code, out, _ = _recheck(d)
    cell = next(c for c in doc["rows"][1]["cells"] if c["lo"] <= 2.75 <= c["hi"])
    cl = run_checklist(paper.replace(U, 20.0).replace(W, 2.75), fixes=False, conditions=[EQ33])
    truth = {f"{c.id}[{r}]": x.claim_verdict for c in cl.conditions for r, x in c.readings.items()}
    assert code != 0, (
        f"verified a row of other readings: its cell {cell} while at w_bar = 2.75 the checklist "
        f"gives {truth}"
    )


def test_rows_of_different_condition_scopes_are_not_verified(
    base: Path, wider_row: Path, tmp_path: Path
) -> None:
    """One row's box of eq33 alone, the other's of eq33 and property1.lipschitz: their cells'
    "holds" mean different things, yet the atlas re-checks (kernel/atlas.py, no scope check)."""
    d = _copy(base, tmp_path / "a")
    shutil.copyfile(wider_row / "row-00.json", d / "row-01.json")
    doc = _load(d)
    doc["rows"][1]["cells"] = _load(wider_row)["rows"][0]["cells"]
    _save(d, doc)
    _rehash(d)
    assert _load(d, "row-00.json")["scope"] != _load(d, "row-01.json")["scope"]
    code, _, _ = _recheck(d)
    assert code != 0, "verified an atlas whose rows were checked over different sets of conditions"


@pytest.mark.parametrize(
    "key, lo, hi, rows",
    [
        (U, 15.0000000000001, 15.0000000000009, 3),  # 12-digit rounding falls below lo
        ("terminal.k1", -1e30, -1e-30, 2),  # lo + (hi - lo) cancels to 0.0 > hi
    ],
)
def test_row_values_stay_in_the_y_range(paper, key: str, lo: float, hi: float, rows: int) -> None:  # noqa: ANN001
    """atlas.py row_values: the rounded (or cancelled) values are not kept to [lo, hi]."""
    got = row_values(paper, key, lo, hi, rows)
    assert all(lo <= v <= hi for v in got), f"row values {got} outside [{lo!r}, {hi!r}]"


def test_an_atlas_the_command_writes_rechecks(tmp_path: Path) -> None:
    """End to end: the command writes an atlas (exit 0) that its own recheck refuses (exit 2:
    "rows: distinct values in increasing order, each in [y_lo, y_hi]")."""
    out = tmp_path / "a"
    argv = ["atlas", "--x", f"{W}=2:2", "--y", f"{U}=15.0000000000001:15.0000000000009", "--rows", "3",
            "--condition", EQ33, "--bisections", "0", "-o", str(out)]
    assert main(argv, io.StringIO(), io.StringIO()) == 0
    code, _, err = _recheck(out)
    assert code == 0, f"the command's own atlas does not re-check: exit {code}: {err.strip()}"


# --------------------------------------------------------------------------- refused already


def _cells(d: dict) -> list:
    return d["rows"][1]["cells"]


@pytest.mark.parametrize(
    "edit",
    [
        pytest.param(lambda d: d["rows"][1].update(
            cells=[{**_cells(d)[0], "hi": _cells(d)[1]["hi"]}, *_cells(d)[2:]]), id="merged"),
        pytest.param(lambda d: d["rows"][1].update(cells=_cells(d)[::-1]), id="reordered"),
        pytest.param(lambda d: d["rows"][1].update(
            cells=[*_cells(d), {**_cells(d)[-1], "lo": 3.0}]), id="extra-point"),
        pytest.param(lambda d: _cells(d)[-1].update(hi=1e308), id="widened"),
        pytest.param(lambda d: _cells(d)[-1].update(conditions=["eq33.horizon[literal]"]), id="renamed"),
        pytest.param(lambda d: _cells(d)[-1].update(verdict=HOLDS, conditions=[]), id="refuted-to-holds"),
        pytest.param(lambda d: _cells(d)[0].update(verdict=REFUTED, conditions=["eq33.horizon[structural]"]),
                     id="holds-to-refuted"),
    ],
)
def test_forged_cells_are_rejected(base: Path, tmp_path: Path, edit) -> None:  # noqa: ANN001
    d = _copy(base, tmp_path / "a")
    doc = _load(d)
    edit(doc)
    _save(d, doc)
    code, out, err = _recheck(d)
    _no_crash(code, err)
    assert code == 1 and "not the cells its re-checked box gives" in out, out + err


@pytest.mark.parametrize(
    "prep",
    [
        pytest.param(lambda d: shutil.copyfile(d / "atlas.json", d / "row-00.json"), id="atlas-as-row"),
        pytest.param(lambda d: _save(d, _load(d, "row-00.json")["probes"][0]["check"], "row-00.json"),
                     id="check-doc-as-row"),
        pytest.param(lambda d: shutil.copyfile(d / "row-01.json", d / "row-00.json"),
                     id="other-row-rehashed"),
        pytest.param(lambda d: (d / "row-00.json").write_text("[" * 5000 + "]" * 5000), id="deep"),
        pytest.param(lambda d: ((d / "row-00.json").unlink(), os.symlink("row-00.json", d / "row-00.json")),
                     id="symlink-loop"),
        pytest.param(lambda d: ((d / "row-00.json").unlink(), os.symlink("/tmp", d / "row-00.json")),
                     id="symlink-dir"),
        pytest.param(lambda d: (d / "row-00.json").write_text(
            (d / "row-00.json").read_text().replace('"lo": 1.0', '"lo": NaN', 1)), id="nan"),
    ],
)
def test_bad_row_files_are_one_rejected_row(base: Path, tmp_path: Path, prep) -> None:  # noqa: ANN001
    d = _copy(base, tmp_path / "a")
    prep(d)
    _rehash(d)
    code, out, err = _recheck(d)
    _no_crash(code, err)
    assert code == 1 and out.count("rejected   atlas row") == 1, out + err


def test_a_tampered_entry_rehashed_is_rejected_by_the_box_recheck(base: Path, tmp_path: Path) -> None:
    d = _copy(base, tmp_path / "a")

    def widen(b: dict) -> None:
        e = next(e for e in b["conditions"] if e["reading"] == "structural")
        e["holds_on"] = e["claim_holds_on"] = [[b["lo"], b["hi"]]]
        e["fails_on"], e["verdict"], e["claim"], e["refuted_at"] = [], "holds", "holds", None

    _edit_box(d, 1, widen)
    doc = _load(d)
    doc["rows"][1]["cells"] = [{"lo": 1.0, "hi": 3.0, "verdict": HOLDS, "conditions": []}]
    _save(d, doc)
    code, out, err = _recheck(d)
    _no_crash(code, err)
    assert code == 1 and "rejected   atlas row limits.surge_max = 20.0" in out, out


@pytest.mark.parametrize(
    "edit, words",
    [
        (lambda d: d["rows"].append({**d["rows"][1], "box_file": "row-02.json"}), "distinct values"),
        (lambda d: d["rows"][0].update(value=-0.0) or d.update(y_lo=-0.0), "not a valid design"),
        (lambda d: d.update(y_key="formulation.kind"), "no real number"),
        (lambda d: d.update(y_key="limits.nosuch"), "no real number"),
        (lambda d: d["rows"][0].update(box_file="row-0\u0661.json"), "box_file"),
    ],
)
def test_malformed_axes_and_rows_are_one_line(base: Path, tmp_path: Path, edit, words: str) -> None:  # noqa: ANN001
    d = _copy(base, tmp_path / "a")
    doc = _load(d)
    edit(doc)
    _save(d, doc)
    code, _, err = _recheck(d)
    assert code == 2 and words in err and err.count("\n") == 1, err


def test_integer_values_for_floats_verify_and_report(base: Path, tmp_path: Path, monkeypatch) -> None:  # noqa: ANN001
    """20 for 20.0 and 1 for 1.0 are the same numbers: verified, and report --atlas draws them."""
    d = _copy(base, tmp_path / "a")
    doc = _load(d)
    doc["rows"][1]["value"], doc["x_lo"], doc["rows"][1]["cells"][0]["lo"] = 20, 1, 1
    _save(d, doc)
    assert _recheck(d)[0] == 0

    def stop(*a, **k):  # noqa: ANN002, ANN003, ANN202
        raise RnmpcError("STOP: the atlas stage passed")

    monkeypatch.setattr(build, "gather", stop)
    err = io.StringIO()
    code = main(["report", "--no-sim", "-o", str(tmp_path / "r"), "--atlas", str(d)], io.StringIO(), err)
    assert code == 2 and "STOP: the atlas stage passed" in err.getvalue(), err.getvalue()


def test_sampled_values_agree_with_the_cells(base: Path, paper) -> None:  # noqa: ANN001
    """A holds cell holds at every sampled value, a refuted one fails the named condition there."""
    doc = _load(base)
    for r in doc["rows"]:
        d = paper.replace(U, r["value"])
        for c in r["cells"]:
            if c["verdict"] not in (HOLDS, REFUTED):
                continue
            for t in (0.0, 1 / 3, 0.9, 1.0):
                x = c["lo"] + (c["hi"] - c["lo"]) * t
                cl = run_checklist(d.replace(W, x), fixes=False, conditions=[EQ33])
                got = {f"{k.id}[{rd}]": v.claim_verdict for k in cl.conditions
                       for rd, v in k.readings.items()}
                if c["verdict"] == HOLDS:
                    assert set(got.values()) == {"holds"}, (r["value"], x, c, got)
                else:
                    assert all(got[n] == "fails" for n in c["conditions"]), (r["value"], x, c, got)


def test_an_output_path_that_is_a_file_writes_nothing(tmp_path: Path) -> None:
    f = tmp_path / "file"
    f.write_text("keep")
    err = io.StringIO()
    argv = ["atlas", "--x", f"{W}=2:2", "--y", f"{U}=15:20", "--rows", "2", "--condition", EQ33, "-o", str(f)]
    assert main(argv, io.StringIO(), err) == 2 and "a file is in the way" in err.getvalue()
    assert f.read_text() == "keep" and sorted(p.name for p in tmp_path.iterdir()) == ["file"]
