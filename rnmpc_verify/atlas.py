"""``rnmpc-verify atlas FILE --x KEY=LO:HI --y KEY=LO:HI -o DIR``: a 2-D slice of the design
space, each cell certified to hold, refuted, or undecided.

The x axis is a parameter box (:mod:`.box`: the key must be one a box spans). The y axis is cut into
``rows`` values from LO to HI (and the file's own value, when it lies between them); each row is the
box of x on the design with the y key set to the row's value, checked as ``check --box`` checks it
(on the file's own row, at the file's own x as well, so that the star sits on a decided value).
The row's cells are derived from the box's entries by the kernel (:func:`.kernel.atlas.cells`): a
cell holds where every condition and its premises hold for every x in it, is refuted where one
condition is refuted at every x in it (named), and is undecided elsewhere (the conditions not proved
named). Between two rows nothing is claimed: no condition declares a route over the y key, so a row
speaks for its own y value only, and the picture draws each row as a band with the gaps left blank.
"""

from __future__ import annotations

from collections.abc import Callable, Collection, Sequence
from dataclasses import dataclass
from typing import Any

from .box import BISECTIONS, MAX_PROBES, Box, BoxError, BoxResult, box_check, check_box_spec
from .design import Design
from .errors import DesignError
from .kernel.atlas import AtlasError, cells, check_y_spec
from .settings import EULER_READINGS

__all__ = [
    "atlas_of_axes",
    "AtlasError",
    "Atlas",
    "AtlasRow",
    "atlas",
    "row_values",
    "ROWS",
    "MAX_ROWS",
    "MAX_PROBES",
    "parse_axis",
]

#: rows of the atlas by default, and at most
ROWS, MAX_ROWS = 3, 16


@dataclass(frozen=True)
class AtlasRow:
    value: float
    box: BoxResult
    cells: tuple[dict[str, Any], ...]


@dataclass(frozen=True)
class Atlas:
    design: Design
    x: Box
    y_key: str
    y_lo: float
    y_hi: float
    rows: tuple[AtlasRow, ...]


def _value(design: Design, key: str) -> float | None:
    node: Any = design.raw
    for part in key.split("."):
        node = node.get(part) if isinstance(node, dict) else None
    return float(node) if isinstance(node, (int, float)) and not isinstance(node, bool) else None


def parse_axis(flag: str, text: str) -> tuple[str, float, float]:
    """``KEY=LO:HI`` of ``--x`` or ``--y`` (numbers checked, not yet against a design)."""
    from .kernel.box import parse_range

    return parse_range(flag, text, AtlasError, "formulation.cruise_speed=10:20")


def row_values(design: Design, key: str, lo: float, hi: float, rows: int) -> tuple[float, ...]:
    """``rows`` values from lo to hi, evenly spaced (12 significant digits, as a file would hold
    them), with the file's own value added when it lies in [lo, hi]."""
    got = {lo, hi} if rows > 1 else {lo}
    for i in range(1, rows - 1):
        t = i / (rows - 1)
        v = float(f"{lo * (1 - t) + hi * t:.12g}")  # (hi - lo) may overflow or cancel; this cannot
        if lo < v < hi:  # rounding may leave the axis: such a row is not drawn
            got.add(v)
    own = _value(design, key)
    if own is not None and lo <= own <= hi:
        got.add(own)
    return tuple(sorted(got))


Tell = Callable[[str], None]


def atlas(
    design: Design,
    x: Box,
    y_key: str,
    y_lo: float,
    y_hi: float,
    rows: int = ROWS,
    readings: Sequence[str] = EULER_READINGS,
    budget_s: float | None = None,
    bisections: int = BISECTIONS,
    progress: Tell | None = None,
    conditions: Collection[str] | None = None,
    max_probes: int = MAX_PROBES,
) -> Atlas:
    """The atlas of ``design`` (module docstring). Every row's design is validated, and its box
    checked against it, before the first row is checked."""
    from .progress import Step

    if not 1 <= rows <= MAX_ROWS:
        raise AtlasError(f"--rows: from 1 to {MAX_ROWS}, got {rows}")
    if not 1 <= max_probes <= MAX_PROBES:
        raise AtlasError(f"--probes: from 1 to {MAX_PROBES}, got {max_probes}")
    check_box_spec(design, x.key, x.lo, x.hi)
    check_y_spec(design, y_key, x.key, y_lo, y_hi)
    values = row_values(design, y_key, y_lo, y_hi, rows)
    if len(values) > MAX_ROWS:
        raise AtlasError(f"--rows: {len(values)} rows with the file's own value, at most {MAX_ROWS}")
    variants = []
    for v in values:
        try:
            d = design.replace(y_key, v)
            check_box_spec(d, x.key, x.lo, x.hi)
        except (DesignError, BoxError) as exc:
            raise AtlasError(f"--y {y_key} = {v!r}: {exc}") from None
        variants.append(d)
    tell: Tell = progress or (lambda m: None)
    x0, own_y = _value(design, x.key), _value(design, y_key)
    own_x = (x0,) if x0 is not None and x.lo <= x0 <= x.hi else ()
    out = []
    for i, (v, d) in enumerate(zip(values, variants, strict=True)):
        tell(Step("atlas", i, len(values), f"{y_key} = {v!r}", unit="rows"))
        b = box_check(
            d,
            x,
            readings=readings,
            budget_s=budget_s,
            bisections=bisections,
            conditions=conditions,
            max_probes=max_probes,
            also=own_x if v == own_y else (),
        )
        probes = [p for p, _ in b.probes]
        out.append(AtlasRow(v, b, tuple(cells(b.entries, x.lo, x.hi, probes))))
    tell(Step("atlas", len(values), len(values), "done", unit="rows"))
    return Atlas(design, x, y_key, y_lo, y_hi, tuple(out))


def atlas_of_axes(
    design: Design,
    x: str,
    y: str,
    rows: int | None = None,
    conditions: Sequence[str] | None = None,
    reading: str = "both",
    bisections: int | None = None,
    probes: int | None = None,
    budget_s: float | None = None,
    progress: Tell | None = None,
) -> Atlas:
    """:func:`atlas` from the command's words: ``--x KEY=LO:HI`` (a box key), ``--y KEY=LO:HI``,
    ``--condition`` ids of the design's formulation, ``--reading`` one reading or ``both`` (the
    Euler readings); every one checked (AtlasError, one line) before any work."""
    from .kernel.box import KEYS, parse_range
    from .theory import registry

    xbox = Box(*parse_range("--x", x, AtlasError, "limits.heave_max=1.0:2.2", KEYS))
    try:
        check_box_spec(design, xbox.key, xbox.lo, xbox.hi)
    except BoxError as exc:
        raise AtlasError(str(exc).replace("--box", "--x", 1)) from None
    ykey, ylo, yhi = parse_axis("--y", y)
    kind = design.formulation.kind
    for cid in conditions or ():
        if cid not in registry.ids(kind):
            raise AtlasError(f"--condition {cid}: not a condition of the {kind} formulation")
    return atlas(
        design,
        xbox,
        ykey,
        ylo,
        yhi,
        rows=rows or ROWS,
        readings=EULER_READINGS if reading == "both" else (reading,),
        budget_s=budget_s,
        bisections=BISECTIONS if bisections is None else bisections,
        progress=progress,
        conditions=conditions,
        max_probes=probes or MAX_PROBES,
    )
