"""The one JSON serializer of the toolkit's documents.

Tuples become lists, numpy scalars and exact numbers (``Fraction``, sympy numbers) become
floats, and a non-finite float becomes the string ``"inf"``, ``"-inf"`` or ``"nan"`` (JSON has no
such numbers); anything else is written as its ``str``. Dictionary keys become strings.
"""

from __future__ import annotations

import hashlib
import json
import math
from typing import Any

__all__ = ["to_jsonable", "canonical_json", "sha256_of"]


def to_jsonable(obj: Any) -> Any:
    """``obj`` as plain JSON values (see the module docstring)."""
    if isinstance(obj, dict):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, bool) or obj is None or isinstance(obj, (str, int)):
        return obj
    if isinstance(obj, float) or hasattr(obj, "__float__"):
        try:
            v = float(obj)
        except (TypeError, ValueError):
            return str(obj)
        return v if math.isfinite(v) else ("inf" if v > 0 else "-inf" if v < 0 else "nan")
    return str(obj)


def canonical_json(obj: Any) -> str:
    """Sorted keys, no spaces, no NaN: the text a sha256 is taken of."""
    return json.dumps(to_jsonable(obj), sort_keys=True, separators=(",", ":"), allow_nan=False)


def sha256_of(obj: Any) -> str:
    return hashlib.sha256(canonical_json(obj).encode("utf-8")).hexdigest()


def design_binding(raw: dict[str, Any]) -> dict[str, Any]:
    """The fields that bind a document to its design file and to the toolkit that wrote it:
    ``toolkit_version``, ``design_sha256`` (of ``raw``) and ``design_file`` (``raw`` itself)."""
    from .. import __version__

    return {"toolkit_version": __version__, "design_sha256": sha256_of(raw), "design_file": raw}
