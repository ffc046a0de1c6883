"""A campaign directory's files are read as the evidence documents are: a FIFO, a link to a
device, a dangling link or a metadata file that is not an object are refused by name (exit 2
through RnmpcError), never skipped as "no rows", never blocking, never an internal error."""

from __future__ import annotations

import json
import os
import re
import threading
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from rnmpc_verify.campaign.store import load_meta, load_rows
from rnmpc_verify.errors import RnmpcError


def _honest_meta() -> dict:
    from rnmpc_verify.campaign.runner import campaign_metadata
    from rnmpc_verify.design import load_preset

    return campaign_metadata(load_preset(), 2, 0, ("rnmpc",), "structural")


def _campaign(d: Path) -> Path:
    (d / "rows").mkdir(parents=True)
    (d / "campaign.json").write_text(json.dumps(_honest_meta()), "utf-8")
    pq.write_table(pa.table({"row": [0, 1], "x": [1.5, 2.5]}), d / "rows.parquet")
    return d


def _load_within(d: Path, seconds: float = 60.0):
    """load_rows(d) in a thread, with a generous hang guard (a FIFO blocked the reader for ever)."""
    got: list = []

    def go() -> None:
        try:
            got.append(load_rows(d))
        except RnmpcError as exc:
            got.append(exc)

    t = threading.Thread(target=go, daemon=True)
    t.start()
    t.join(seconds)
    assert not t.is_alive(), "load_rows blocked"
    return got[0]


def test_an_honest_directory_reads_its_rows(tmp_path: Path) -> None:
    rows = load_rows(_campaign(tmp_path / "c"))
    assert [r["row"] for r in rows] == [0, 1]


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="no FIFOs here")
@pytest.mark.parametrize("name", ["rows.parquet", "rows/part-000009.parquet"])
def test_a_fifo_row_file_is_refused_not_read(tmp_path: Path, name: str) -> None:
    d = _campaign(tmp_path / "c")
    (d / name).unlink(missing_ok=True)
    os.mkfifo(d / name)
    got = _load_within(d)
    assert isinstance(got, RnmpcError) and "is not a regular file" in str(got) and name in str(got)


@pytest.mark.skipif(not Path("/dev/zero").exists(), reason="no /dev/zero here")
def test_a_link_to_a_device_is_refused_not_skipped(tmp_path: Path) -> None:
    """Regression: rows.parquet -> /dev/zero was skipped (is_file() is false), so the campaign
    looked empty: `simulate --from` said 'no such row' and --resume re-ran the finished rows."""
    d = _campaign(tmp_path / "c")
    (d / "rows.parquet").unlink()
    (d / "rows.parquet").symlink_to("/dev/zero")
    got = _load_within(d)
    assert isinstance(got, RnmpcError) and "is not a regular file" in str(got)


def test_a_dangling_link_is_named(tmp_path: Path) -> None:
    d = _campaign(tmp_path / "c")
    (d / "rows.parquet").unlink()
    (d / "rows.parquet").symlink_to(tmp_path / "nothing")
    got = _load_within(d)
    assert isinstance(got, RnmpcError) and "a link to nothing" in str(got)


@pytest.mark.parametrize("meta", [[1, 2, 3], "text", 7, None])
def test_metadata_that_is_not_an_object_is_refused(tmp_path: Path, meta) -> None:
    """Regression: a campaign.json holding a JSON list raised AttributeError (exit 3)."""
    d = _campaign(tmp_path / "c")
    (d / "campaign.json").write_text(json.dumps(meta), "utf-8")
    with pytest.raises(RnmpcError, match="not a campaign metadata file"):
        load_meta(d)


def test_honest_metadata_loads(tmp_path: Path) -> None:
    assert load_meta(_campaign(tmp_path / "c")) == json.loads(json.dumps(_honest_meta()))


@pytest.mark.parametrize(
    "key, value, says",
    [
        ("campaign_id", None, "campaign_id: Input should be a valid string"),
        ("scenarios", "abc", "scenarios: Input should be a valid integer"),
        ("scenarios", 10**30, "scenarios: Input should be less than or equal to 100000"),
        ("seed", -1, "seed: Input should be greater than or equal to 0"),
        ("controllers", [], "controllers: List should have at least 1 item"),
        ("controllers", ["ipopt"], "controllers.0: Input should be 'rnmpc' or 'dva'"),
        ("distribution", [1], "distribution: Input should be a valid dictionary"),
        ("specifications", [{}], "specifications.0.name: Field required"),
        ("reading", "²³", "reading: Input should be 'literal', 'structural' or 'sampled'"),
        ("extra", 1, "extra: Extra inputs are not permitted"),
    ],
)
def test_a_hostile_metadata_field_is_refused_by_name(tmp_path: Path, key: str, value, says: str) -> None:
    """Regression: the readers indexed campaign.json unchecked (a missing campaign_id was a
    KeyError, a list distribution an AttributeError: exit 3)."""
    d = _campaign(tmp_path / "c")
    meta = _honest_meta()
    meta[key] = value
    (d / "campaign.json").write_text(json.dumps(meta), "utf-8")
    with pytest.raises(RnmpcError, match=re.escape(says)):
        load_meta(d)


def test_an_edited_design_is_refused(tmp_path: Path) -> None:
    """The design a campaign ran must be the one its digest names: rows of two designs would mix."""
    d = _campaign(tmp_path / "c")
    meta = _honest_meta()
    meta["design_raw"]["mpc"]["dt"] = 0.5
    (d / "campaign.json").write_text(json.dumps(meta), "utf-8")
    with pytest.raises(RnmpcError, match="design_raw is not the design of design_sha256"):
        load_meta(d)


def test_a_report_refuses_the_campaign_of_another_design(tmp_path: Path) -> None:
    """A report speaks of one design: the campaign of another design (here the paper preset's,
    under the repaired preset's report) would show that design's rows under this one's name. It is
    refused by campaign_section, and by `report --campaign` as one line, exit 2, before any check."""
    import io

    from rnmpc_verify.campaign.report import campaign_section
    from rnmpc_verify.cli import main
    from rnmpc_verify.design import load_design, load_preset

    d = _campaign(tmp_path / "c")
    repaired = Path(__file__).resolve().parents[3] / "rnmpc_verify" / "presets" / "tase2024_repaired.toml"
    with pytest.raises(RnmpcError, match="the campaign ran another design"):
        campaign_section(d, tmp_path / "fig", design_raw=load_design(repaired).raw)
    # its own design passes the check (and fails later, on the two stand-in rows' missing columns)
    with pytest.raises(Exception) as own:
        campaign_section(d, tmp_path / "fig", design_raw=load_preset().raw)
    assert "another design" not in str(own.value)
    err = io.StringIO()
    rc = main(["report", str(repaired), "--campaign", str(d), "-o", str(tmp_path / "r")], out=io.StringIO(), err=err)
    assert rc == 2
    assert "the campaign ran another design" in err.getvalue() and len(err.getvalue().strip().splitlines()) == 1
    assert not (tmp_path / "r").exists()
