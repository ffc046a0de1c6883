"""A campaign directory: metadata, rows streamed to Parquet, resumption.

Layout of ``DIR``::

    campaign.json          what was run: design (raw file dict), seed, scenario count, controllers,
                           reading, the specifications and the scenario distribution
    rows/part-NNNNNN.parquet   rows as they finished, each part written whole and renamed into
                               place (a crash loses at most the rows of one flush interval)
    rows.parquet           every row, one file, rewritten (atomically) at the end and on Ctrl-C

:func:`load_rows` reads ``rows.parquet`` and the parts, keeping one row per row index (a part
that survived a consolidation repeats rows; the first copy wins, they are identical).
"""

from __future__ import annotations

import os
import stat
import time
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, StrictInt, ValidationError

from ..errors import RnmpcError

__all__ = ["CampaignMeta", "CampaignStore", "load_rows", "load_meta", "ROWS_FILE", "META_FILE", "FORMAT"]

ROWS_FILE = "rows.parquet"
META_FILE = "campaign.json"
FORMAT = "rnmpc-verify campaign v1"


class _Spec(BaseModel):
    model_config = ConfigDict(extra="forbid")
    name: str = Field(max_length=200)
    formula: str = Field(max_length=4000)
    meaning: str = Field(max_length=4000)


class CampaignMeta(BaseModel):
    """``campaign.json``, as :func:`.runner.campaign_metadata` writes it: every field the readers
    index is typed and bounded here, so a hostile or edited file is refused by name (exit 2)."""

    model_config = ConfigDict(extra="forbid")
    format: Literal["rnmpc-verify campaign v1"]
    version: str = Field(max_length=100)
    campaign_id: str = Field(max_length=400)
    design_name: str = Field(max_length=400)
    design_sha256: str = Field(pattern=r"^[0-9a-f]{64}$")
    design_raw: dict[str, Any]
    seed: StrictInt = Field(ge=0, le=2**63 - 1)
    scenarios: StrictInt = Field(ge=1, le=100_000)  # campaign.cli.MAX_SCENARIOS
    controllers: list[Literal["rnmpc", "dva"]] = Field(min_length=1, max_length=2)
    reading: Literal["literal", "structural", "sampled"]
    # campaigns before the family have none
    family: Literal["random", "adversarial_heave", "uncharted", "uncharted_outside"] = "random"
    distribution: dict[str, Any]
    specifications: list[_Spec] = Field(max_length=64)
    waypoint_time_bounds_s: list[float | None] = Field(max_length=10_000)
    rows: str = Field(max_length=1000)


def load_meta(directory: str | Path) -> dict[str, Any]:
    """``DIR/campaign.json``, validated (:class:`CampaignMeta`) and bound to its design: the
    design's digest must be that of ``design_raw`` (an edited design would mix two designs' rows)."""

    from ..documents.files import load_json

    path = Path(directory) / META_FILE
    try:  # a regular file within the size limit, no duplicate key, bounded nesting (one guard)
        meta = load_json(path, RnmpcError, allow_nan=True)
    except RnmpcError as exc:
        raise RnmpcError(f"{directory}: not a campaign directory ({exc})") from None
    if not isinstance(meta, dict):
        raise RnmpcError(
            f"{path}: not a campaign metadata file (a JSON {type(meta).__name__}, not an object)"
        )
    if meta.get("format") != FORMAT:
        raise RnmpcError(f"{path}: not a campaign metadata file (format {str(meta.get('format'))[:80]!r})")
    try:
        CampaignMeta.model_validate(meta)
    except ValidationError as exc:
        e = exc.errors()[0]
        where = ".".join(str(x) for x in e["loc"]) or "(top level)"
        raise RnmpcError(f"{path}: {where}: {e['msg']}") from None
    from .runner import design_digest

    if design_digest(meta["design_raw"]) != meta["design_sha256"]:
        raise RnmpcError(f"{path}: design_raw is not the design of design_sha256 (the file was edited)")
    return meta


def load_rows(directory: str | Path) -> list[dict[str, Any]]:
    """Every finished row of the campaign in ``directory``, sorted by row index, no duplicates."""
    import pyarrow.parquet as pq

    d = Path(directory)
    for _ in range(20):
        # A running campaign may consolidate while this reads: a part that vanished is already in
        # rows.parquet (replaced atomically before the parts are dropped), so list again.
        # any entry by that name is read (a FIFO or a link to a device is refused, never skipped)
        files = [d / ROWS_FILE] if os.path.lexists(d / ROWS_FILE) else []
        files += sorted((d / "rows").glob("part-*.parquet"))
        seen: dict[int, dict[str, Any]] = {}
        try:
            for f in files:
                for row in _read_table(pq, f).to_pylist():
                    seen.setdefault(int(row["row"]), row)
        except FileNotFoundError:
            continue
        return [seen[k] for k in sorted(seen)]
    raise RnmpcError(f"{d}: its row files kept changing while being read")


#: a row file's size: a campaign of MAX_SCENARIOS rows is a few hundred MB
MAX_ROWS_BYTES = 4 * 2**30


def _read_table(pq: Any, f: Path) -> Any:
    """The Parquet table in the regular file ``f``, opened once and checked on that handle (a
    FIFO blocked the reader for ever; a link to /dev/zero was skipped as no rows)."""
    try:
        fd = os.open(f, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_NOCTTY", 0))
    except FileNotFoundError:
        if os.path.lexists(f):
            raise RnmpcError(f"{f}: a link to nothing") from None
        raise  # gone since it was listed: consolidated meanwhile (load_rows lists again)
    except OSError as exc:
        raise RnmpcError(f"cannot read {f}: {exc.strerror}") from None
    with os.fdopen(fd, "rb") as fh:
        st = os.fstat(fh.fileno())
        if not stat.S_ISREG(st.st_mode):
            raise RnmpcError(f"{f} is not a regular file (a FIFO, device or socket is never read)")
        if st.st_size > MAX_ROWS_BYTES:
            raise RnmpcError(f"{f}: {st.st_size} bytes is over the limit of {MAX_ROWS_BYTES}")
        try:
            return pq.read_table(fh)
        except Exception as exc:  # noqa: BLE001 - any unreadable file is named, never a traceback
            raise RnmpcError(f"{f}: not a readable Parquet file ({type(exc).__name__}: {exc})") from None


class CampaignStore:
    """Appends rows to ``DIR/rows/`` (flushing at most every ``flush_s`` seconds) and
    consolidates them into ``DIR/rows.parquet``."""

    def __init__(self, directory: str | Path, flush_s: float = 2.0) -> None:
        self.dir = Path(directory)
        (self.dir / "rows").mkdir(parents=True, exist_ok=True)
        self.flush_s = flush_s
        self._buf: list[dict[str, Any]] = []
        self._last = time.monotonic()
        parts = sorted((self.dir / "rows").glob("part-*.parquet"))
        self._next = 1 + max((int(p.stem.split("-")[1]) for p in parts), default=0)

    def append(self, row: dict[str, Any]) -> None:
        self._buf.append(row)
        if time.monotonic() - self._last >= self.flush_s:
            self.flush()

    def flush(self) -> None:
        if not self._buf:
            return
        path = self.dir / "rows" / f"part-{self._next:06d}.parquet"
        _write_atomic(self._buf, path)
        self._next += 1
        self._buf = []
        self._last = time.monotonic()

    def consolidate(self) -> Path:
        """Write every row into ``rows.parquet`` (atomically), then drop the parts."""
        self.flush()
        rows = load_rows(self.dir)
        target = self.dir / ROWS_FILE
        if rows:
            _write_atomic(rows, target)
        for p in sorted((self.dir / "rows").glob("part-*.parquet")):
            p.unlink()
        return target


def _write_atomic(rows: list[dict[str, Any]], path: Path) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    from .rows import row_schema

    table = pa.Table.from_pylist(rows, schema=row_schema())
    tmp = path.with_name(f".{path.name}.tmp")
    pq.write_table(table, tmp)
    os.replace(tmp, path)
