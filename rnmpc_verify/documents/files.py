"""Reading an input file safely: the one guard every reader of a document or design file uses.

A file is opened without blocking and refused before any of it is read unless it is a regular
file (a FIFO, a device, a socket or a symlink to one would block or never end) of at most
``limit`` bytes; then at most ``limit + 1`` bytes are read, so a file that grows while it is read
is refused too. JSON is parsed with duplicate keys refused (a viewer that keeps the first of two
keys would show another document than the one checked) and its nesting depth bounded, so no
document reaches a recursion limit anywhere downstream. Every refusal is a ``error`` (an
:class:`~rnmpc_verify.errors.RnmpcError` subclass the caller names, exit 2) naming the file.
"""

from __future__ import annotations

import json
import os
import stat
from pathlib import Path
from typing import Any

from ..errors import RnmpcError

__all__ = ["read_text", "load_json", "parse_json", "json_depth", "MAX_JSON_DEPTH", "MAX_DOCUMENT_BYTES"]

#: size of a document file (a check document of the preset is about 0.5 MB).
MAX_DOCUMENT_BYTES = 32 * 2**20
#: nesting depth of a JSON document (a check document nests about 15 deep).
MAX_JSON_DEPTH = 64


def read_text(path: str | Path, limit: int, error: type[RnmpcError], what: str = "file") -> str:
    """The UTF-8 text of the regular file ``path`` of at most ``limit`` bytes (see the module)."""
    p = Path(path)
    try:
        fd = os.open(p, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_NOCTTY", 0))
    except OSError as exc:
        raise error(f"cannot read {what} {str(p)!r}: {exc.strerror}") from None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            kind = "a directory" if stat.S_ISDIR(st.st_mode) else "not a regular file"
            raise error(f"{what} {str(p)!r} is {kind} (a FIFO, device or socket is never read)")
        if st.st_size > limit:
            raise error(f"{what} {str(p)!r}: {st.st_size} bytes is over the limit of {limit}")
        chunks, n = [], 0
        while n <= limit:
            b = os.read(fd, min(1 << 20, limit + 1 - n))
            if not b:
                break
            chunks.append(b)
            n += len(b)
        if n > limit:
            raise error(f"{what} {str(p)!r}: over the limit of {limit} bytes")
    except OSError as exc:
        raise error(f"cannot read {what} {str(p)!r}: {exc.strerror}") from None
    finally:
        os.close(fd)
    try:
        return b"".join(chunks).decode("utf-8")
    except UnicodeDecodeError:
        raise error(f"{what} {str(p)!r} is not UTF-8 text") from None


def _no_duplicates(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in pairs:
        if k in out:
            raise _Duplicate(k)
        out[k] = v
    return out


class _Duplicate(ValueError):
    pass


def json_depth(obj: Any) -> int:
    """The nesting depth of a JSON value (a scalar: 0), without recursion."""
    depth, todo = 0, [(obj, 1)]
    while todo:
        x, d = todo.pop()
        if isinstance(x, dict):
            depth = max(depth, d)
            todo.extend((v, d + 1) for v in x.values())
        elif isinstance(x, list):
            depth = max(depth, d)
            todo.extend((v, d + 1) for v in x)
    return depth


def parse_json(
    text: str, error: type[RnmpcError], where: str, max_depth: int = MAX_JSON_DEPTH, allow_nan: bool = False
) -> Any:
    """``text`` as JSON: no duplicate key, nested at most ``max_depth``, and no NaN or infinity
    literal unless ``allow_nan`` (files Python's ``json.dumps`` wrote by default may hold them)."""

    def constant(name: str) -> Any:
        if allow_nan:
            return float(name)
        raise ValueError(f"{name} is not a JSON number")

    try:
        data = json.loads(text, object_pairs_hook=_no_duplicates, parse_constant=constant)
    except _Duplicate as exc:
        raise error(f"{where}: the key {str(exc)[:80]!r} appears twice in one object") from None
    except RecursionError:
        raise error(f"{where}: JSON nested deeper than {max_depth}") from None
    except ValueError as exc:
        raise error(f"{where} is not JSON: {str(exc)[:120]}") from None
    if json_depth(data) > max_depth:
        raise error(f"{where}: JSON nested deeper than {max_depth}")
    return data


def load_json(
    path: str | Path, error: type[RnmpcError], limit: int = MAX_DOCUMENT_BYTES, allow_nan: bool = False
) -> Any:
    """The JSON document in file ``path``: :func:`read_text` then :func:`parse_json`."""
    return parse_json(read_text(path, limit, error, "document"), error, str(path), allow_nan=allow_nan)
