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
import time
from pathlib import Path
from typing import Any

from ..errors import RnmpcError

__all__ = ["CampaignStore", "load_rows", "load_meta", "ROWS_FILE", "META_FILE", "FORMAT"]

ROWS_FILE = "rows.parquet"
META_FILE = "campaign.json"
FORMAT = "rnmpc-verify campaign v1"


def load_meta(directory: str | Path) -> dict[str, Any]:
    from ..documents.files import load_json

    path = Path(directory) / META_FILE
    try:  # a regular file within the size limit, no duplicate key, bounded nesting (one guard)
        meta = load_json(path, RnmpcError, allow_nan=True)
    except RnmpcError as exc:
        raise RnmpcError(f"{directory}: not a campaign directory ({exc})") from None
    if not (isinstance(meta, dict) and meta.get("format") == FORMAT):
        raise RnmpcError(f"{path}: not a campaign metadata file (format {meta.get('format')!r})")
    return meta


def load_rows(directory: str | Path) -> list[dict[str, Any]]:
    """Every finished row of the campaign in ``directory``, sorted by row index, no duplicates."""
    import pyarrow.parquet as pq

    d = Path(directory)
    for _ in range(20):
        # A running campaign may consolidate while this reads: a part that vanished is already in
        # rows.parquet (replaced atomically before the parts are dropped), so list again.
        files = [d / ROWS_FILE] if (d / ROWS_FILE).is_file() else []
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


def _read_table(pq: Any, f: Path) -> Any:
    try:
        return pq.read_table(f)
    except FileNotFoundError:
        raise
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
