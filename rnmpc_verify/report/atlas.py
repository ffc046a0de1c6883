"""The atlas (:mod:`rnmpc_verify.atlas`) rendered from its document
(:mod:`rnmpc_verify.documents.atlas`): the terminal text, the figure, and the report's section.

Rendering only: every cell, verdict and name comes from the document.
"""

from __future__ import annotations

import html
from pathlib import Path
from typing import Any

__all__ = ["render_atlas", "plot_atlas", "render_markdown", "render_html", "FIGURE", "TITLE", "caption"]

FIGURE = "atlas.png"
TITLE = "Design-space atlas"
_COLOUR = {"holds": "#2da44e", "refuted": "#cf222e", "undecided": "#d0d7de"}
_UNITS = {
    "limits.heave_max": "w_bar [m/s]",
    "formulation.cruise_speed": "cruise speed u_r [m/s]",
    "limits.surge_max": "surge bound u_bar [m/s]",
    "limits.surge_min": "surge floor u_min [m/s]",
    "formulation.corridor": "corridor e_bar [m]",
    "mpc.dt": "dt [s]",
}


def _v(x: Any) -> str:
    return f"{x:.6g}" if isinstance(x, float) else repr(x)


def _label(key: str) -> str:
    return _UNITS.get(key, key)


def _grouped(names: list[str]) -> list[str]:
    """``id[reading]`` names grouped by condition: ``eq33.horizon [literal, structural]``."""
    by: dict[str, list[str]] = {}
    for n in names:
        cid, _, rest = n.partition("[")
        by.setdefault(cid, []).append(rest.rstrip("]"))
    return [f"{c} [{', '.join(r)}]" for c, r in by.items()]


def _short(names: list[str], n: int = 1) -> str:
    """The figure's label: the first conditions, without their theorem prefix."""
    got = [g.split(".", 1)[-1].split(" [", 1)[0] for g in _grouped(names)]
    return ", ".join(got[:n]) + (f" +{len(got) - n}" if len(got) > n else "")


def _names(c: dict[str, Any], most: int = 4) -> str:
    got = _grouped(c["conditions"])
    more = f" and {len(got) - most} more" if len(got) > most else ""
    return "; ".join(got[:most]) + more


def _scope(doc: dict[str, Any]) -> str:
    s = doc["scope"]
    return ", ".join(s) if len(s) <= 4 else f"{len(s)} ({s[0]}, ..., {s[-1]})"


def _cell_text(c: dict[str, Any], key: str) -> str:
    at = f"{key} = {_v(c['lo'])}" if c["lo"] == c["hi"] else f"{key} in [{_v(c['lo'])}, {_v(c['hi'])}]"
    if c["verdict"] == "holds":
        return f"{at}: holds (every condition mapped certified)"
    if c["verdict"] == "refuted":
        return f"{at}: refuted: {_names(c)}"
    return f"{at}: undecided: not proved: {_names(c)}"


def caption(doc: dict[str, Any]) -> str:
    name = doc["design_file"].get("name", "?")
    return (
        f"{name}: {doc['x_key']} against {doc['y_key']}. Each band is the design at that "
        f"{doc['y_key']} exactly, its cells boxes of {doc['x_key']} (green: every condition "
        "certified at every value of the cell; red: a condition refuted at every value, named; "
        "grey: undecided). Nothing is claimed between bands. The star is the file's own design."
    )


def render_atlas(doc: dict[str, Any]) -> str:
    """The terminal form: one line per cell, row by row."""
    d = doc["design_file"]
    out = [
        f"atlas of {d.get('name', '?')}: {doc['x_key']} in [{_v(doc['x_lo'])}, {_v(doc['x_hi'])}] "
        f"(every value, as boxes) at {len(doc['rows'])} values of {doc['y_key']} "
        f"in [{_v(doc['y_lo'])}, {_v(doc['y_hi'])}] (those values only)",
        f"conditions mapped: {_scope(doc)}; readings: {', '.join(doc['readings'])}",
    ]
    for r in doc["rows"]:
        out.append(f"{doc['y_key']} = {_v(r['value'])} ({r['box_file']})")
        out.extend(f"  {_cell_text(c, doc['x_key'])}" for c in r["cells"])
    n = {v: sum(c["verdict"] == v for r in doc["rows"] for c in r["cells"]) for v in _COLOUR}
    out.append(", ".join(f"{k} cells {v}" for k, v in n.items()))
    return "\n".join(out) + "\n"


def _own(doc: dict[str, Any], key: str) -> float | None:
    node: Any = doc["design_file"]
    for part in key.split("."):
        node = node.get(part) if isinstance(node, dict) else None
    return float(node) if isinstance(node, (int, float)) and not isinstance(node, bool) else None


def plot_atlas(doc: dict[str, Any], path: str | Path) -> Path:
    """The atlas as a figure: a band per row, a rectangle per cell, a tick per one-value cell."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Patch, Rectangle

    rows = doc["rows"]
    ys = [r["value"] for r in rows]
    gaps = [b - a for a, b in zip(ys, ys[1:], strict=False) if b > a]
    step = min(gaps) if gaps else max(abs(ys[0]) * 0.2, 1.0)
    half = 0.3 * step
    x_lo, x_hi = doc["x_lo"], doc["x_hi"]
    span = (x_hi - x_lo) or max(abs(x_lo) * 0.1, 1.0)
    fig, ax = plt.subplots(figsize=(9.0, 1.6 + 1.1 * len(rows)))
    for r in rows:
        y = r["value"]
        for c in r["cells"]:
            colour = _COLOUR[c["verdict"]]
            if c["lo"] == c["hi"]:
                ax.plot([c["lo"], c["lo"]], [y - half, y + half], color=colour, lw=2.5, zorder=3)
                continue
            ax.add_patch(Rectangle((c["lo"], y - half), c["hi"] - c["lo"], 2 * half, color=colour, lw=0))
            if c["verdict"] == "refuted" and (c["hi"] - c["lo"]) > 0.08 * span:
                ax.text(
                    (c["lo"] + c["hi"]) / 2,
                    y,
                    _short(c["conditions"], 2),
                    ha="center",
                    va="center",
                    fontsize=7,
                    color="white",
                    clip_on=True,
                )
        last: tuple[float, str] | None = None
        for c in r["cells"]:
            if c["verdict"] != "refuted" or c["lo"] != c["hi"]:
                continue
            text = _short(c["conditions"])
            if last is not None and (last[1] == text or c["lo"] - last[0] < 0.15 * span):
                continue
            last = (c["lo"], text)
            ax.annotate(
                text,
                (c["lo"], y + half),
                xytext=(0, 3),
                textcoords="offset points",
                ha="center",
                fontsize=6,
                color=_COLOUR["refuted"],
            )
    ox, oy = _own(doc, doc["x_key"]), _own(doc, doc["y_key"])
    if ox is not None and oy is not None:
        ax.plot([ox], [oy], marker="*", ms=14, color="black", mec="white", zorder=5, ls="none")
    ax.set_xlim(min(x_lo, ox if ox is not None else x_lo) - 0.03 * span, max(x_hi, ox or x_hi) + 0.03 * span)
    y_all = ys + ([oy] if oy is not None else [])
    ax.set_ylim(min(y_all) - step * 0.6, max(y_all) + step * 0.6)
    ax.set_yticks(ys)
    ax.set_xlabel(_label(doc["x_key"]) + " (every value: boxes)")
    ax.set_ylabel(_label(doc["y_key"]) + " (these values only)")
    fig.suptitle(f"{doc['design_file'].get('name', '?')}: design-space atlas", fontsize=10)
    handles: list[Any] = [Patch(color=c, label=v) for v, c in _COLOUR.items()]
    handles.append(plt.Line2D([], [], marker="*", color="black", ls="none", ms=10, label="the file's design"))
    ax.legend(
        handles=handles, loc="lower center", bbox_to_anchor=(0.5, 1.0), ncol=4, fontsize=8, frameon=False
    )
    fig.tight_layout()
    out = Path(path)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def _table(doc: dict[str, Any]) -> list[tuple[str, str, str, str]]:
    out = []
    for r in doc["rows"]:
        for c in r["cells"]:
            where = _v(c["lo"]) if c["lo"] == c["hi"] else f"[{_v(c['lo'])}, {_v(c['hi'])}]"
            names = (
                "; ".join(_grouped(c["conditions"])) if c["verdict"] != "holds" else "every condition mapped"
            )
            out.append((_v(r["value"]), where, c["verdict"], names))
    return out


def _range_text(pieces: list[list[float]], x0: float | None, lo: float, hi: float, unit: str) -> str:
    """The piece of ``pieces`` that holds the file's value x0, with an open end where the box ends."""
    at = next(((a, b) for a, b in pieces if x0 is not None and a <= x0 <= b), None)
    if at is None:
        return "not proved at the file's value"
    a, b = at
    if a == b:
        return f"at {_v(a)} {unit} only (no route over the box)".replace("  ", " ")
    left = f"{_v(a)}" if a > lo else f"{_v(a)} (the box's end)"
    right = f"{_v(b)}" if b < hi else f"{_v(b)} (the box's end)"
    return f"[{left}, {right}] {unit}".strip()


def _refuted_text(pieces: list[list[float]], x0: float | None, unit: str) -> str:
    if x0 is not None and any(a <= x0 <= b for a, b in pieces):
        return "; refuted at the file's value"
    above = [p for p in pieces if x0 is None or p[0] > x0]
    if not above:
        return ""
    a, b = above[0]
    where = f"at {_v(a)}" if a == b else f"on [{_v(a)}, {_v(b)}]"
    return f"; its claim refuted {where} {unit}".rstrip()


def own_row_box(doc: dict[str, Any], folder: Path) -> dict[str, Any] | None:
    """The box document of the file's own row (None when the file's value is not a row)."""
    import json

    from ..documents.serial import sha256_of
    from ..errors import RnmpcError

    y0 = _own(doc, doc["y_key"])
    row = next((r for r in doc["rows"] if r["value"] == y0), None)
    if row is None:
        return None
    box = json.loads((folder / row["box_file"]).read_text(encoding="utf-8"))
    if sha256_of(box) != row["box_sha256"]:  # the copy is the file that was re-checked
        raise RnmpcError(f"--atlas: {row['box_file']} changed while the report was written")
    return dict(box)


def tolerances(
    doc: dict[str, Any], own_box: dict[str, Any], checklist: dict[str, Any]
) -> list[dict[str, str]]:
    """Per condition and reading, its margin (from the report's checklist) beside the certified
    range of the x key that holds the file's value, from the box of the file's own row: where the
    condition, with its premises, holds (and where its own claim holds, when that is wider)."""
    x0 = _own(doc, doc["x_key"])
    unit = _label(doc["x_key"]).rpartition("[")[2].rstrip("]") if "[" in _label(doc["x_key"]) else ""
    margins = {
        (c["id"], r): rd for c in checklist.get("conditions", []) for r, rd in c.get("readings", {}).items()
    }
    out = []
    for e in own_box["conditions"]:
        rd = margins.get((e["condition"], e["reading"]), {})
        m = rd.get("margin")
        mu = str(rd.get("margin_unit") or "")
        margin = "-" if not isinstance(m, (int, float)) else f"{m:.4g} {'' if mu == '1' else mu}".strip()
        held = _range_text(e["holds_on"], x0, doc["x_lo"], doc["x_hi"], unit)
        own = _range_text(e["claim_holds_on"], x0, doc["x_lo"], doc["x_hi"], unit)
        if own.startswith("not proved"):
            own = held
        beyond = _refuted_text(e["fails_on"], x0, unit)
        out.append(
            {
                "condition": e["condition"],
                "reading": e["reading"],
                "verdict": str(rd.get("verdict", "-")),
                "margin": margin,
                "range": beyond[2:]
                if held.startswith("not proved") and beyond == "; refuted at the file's value"
                else held + (f" (its own claim: {own})" if own != held else "") + beyond,
            }
        )
    return out


def _intro(doc: dict[str, Any], where: str) -> str:
    return (
        f"{doc['x_key']} against {doc['y_key']}, each row a parameter box of {doc['x_key']} on the "
        f"design with {doc['y_key']} set to the row's value, over {_scope(doc)} in the "
        f"{', '.join(doc['readings'])} reading(s). Every cell's verdict is re-checkable: "
        f"`rnmpc-verify recheck {where}` re-checks each row's box document and derives every cell "
        "again. Nothing is claimed between rows."
    )


def _tolerance_intro(doc: dict[str, Any]) -> str:
    y0 = _own(doc, doc["y_key"])
    return (
        f"Each condition's margin beside the certified range of {doc['x_key']} around the file's value, "
        f"from the box of the file's own row ({doc['y_key']} = {_v(y0)}): the values where the "
        "condition, with its premises, is proved for every value."
    )


def render_markdown(
    doc: dict[str, Any], where: str, figure: str | None = None, tol: list[dict[str, str]] | None = None
) -> str:
    out = [f"\n## {TITLE}\n", _intro(doc, where) + "\n"]
    if tol:
        out += [_tolerance_intro(doc) + "\n", f"| condition | reading | verdict | margin | {doc['x_key']} |"]
        out += ["|---|---|---|---|---|"]
        out += [
            "| "
            + " | ".join(
                t[k].replace("|", "\\|") for k in ("condition", "reading", "verdict", "margin", "range")
            )
            + " |"
            for t in tol
        ]
        out.append("")
    out += [f"| {doc['y_key']} | {doc['x_key']} | verdict | conditions |", "|---|---|---|---|"]
    out += ["| " + " | ".join(x.replace("|", "\\|") for x in row) + " |" for row in _table(doc)]
    if figure:
        cap = caption(doc)
        out += ["", f"![{cap}]({figure})", "", f"*{cap}*"]
    return "\n".join(out) + "\n"


def render_html(
    doc: dict[str, Any], where: str, png: bytes | None = None, tol: list[dict[str, str]] | None = None
) -> str:
    e = html.escape
    keys = ("condition", "reading", "verdict", "margin", "range")
    tol_html = ""
    if tol:
        rows = "".join("<tr>" + "".join(f"<td>{e(t[k])}</td>" for k in keys) + "</tr>" for t in tol)
        head_t = "".join(
            f"<th>{e(h)}</th>" for h in ("condition", "reading", "verdict", "margin", doc["x_key"])
        )
        tol_html = (
            f'<p>{e(_tolerance_intro(doc))}</p><div style="overflow-x:auto"><table><thead><tr>{head_t}</tr>'
            f"</thead><tbody>{rows}</tbody></table></div>"
        )
    ink = {**_COLOUR, "undecided": "inherit"}
    body = "".join(
        f'<tr><td>{e(a)}</td><td>{e(b)}</td><td style="color:{ink[c]}">{e(c)}</td><td>{e(d)}</td></tr>'
        for a, b, c, d in _table(doc)
    )
    fig = ""
    if png:
        import base64

        src = "data:image/png;base64," + base64.b64encode(png).decode("ascii")
        cap = e(caption(doc))
        fig = f'<figure><img src="{src}" alt="{cap}"><figcaption>{cap}</figcaption></figure>'
    head = f"<tr><th>{e(doc['y_key'])}</th><th>{e(doc['x_key'])}</th><th>verdict</th><th>conditions</th></tr>"
    table = f"<table><thead>{head}</thead><tbody>{body}</tbody></table>"
    return (
        f'<section id="atlas"><h2>{e(TITLE)}</h2><p>{e(_intro(doc, where))}</p>{fig}{tol_html}'
        f'<div style="overflow-x:auto">{table}</div></section>'
    )


def write_atlas(a: Any, outdir: str | Path) -> tuple[dict[str, Any], tuple[Path, ...]]:
    """Write the atlas ``a`` into ``outdir``, all or nothing: ``atlas.json``, a box document per row
    (``row-NN.json``), ``atlas.png`` and ``atlas.md``. Returns the document and the files."""
    import json

    from ..documents.atlas import INDEX, atlas_document, row_file
    from ..documents.box import box_document
    from .writer import output_dir

    boxes = [box_document(r.box) for r in a.rows]
    doc = atlas_document(a, boxes)
    shown = Path(outdir)
    names = [INDEX, *(row_file(i) for i in range(len(boxes))), FIGURE, "atlas.md"]
    with output_dir(shown, INDEX) as tmp:
        for i, b in enumerate(boxes):
            (tmp / row_file(i)).write_text(json.dumps(b, allow_nan=False) + "\n", encoding="utf-8")
        (tmp / INDEX).write_text(json.dumps(doc, indent=1, allow_nan=False) + "\n", encoding="utf-8")
        plot_atlas(doc, tmp / FIGURE)
        (tmp / "atlas.md").write_text(render_markdown(doc, str(shown / INDEX), FIGURE), encoding="utf-8")
    return doc, tuple(shown / n for n in names)


def load_atlas(folder: str | Path, design_raw: dict[str, Any], dest: Path) -> dict[str, Any]:
    """The atlas in ``folder`` for a report of ``design_raw``, copied into ``dest`` and re-checked
    there (what is re-checked is what the report embeds): its document. Refused in one line (exit
    2) when it is missing or malformed, of another design, or any of its rows is not verified: a
    report shows only cells the kernel derived."""
    import re

    from ..documents.atlas import INDEX
    from ..documents.files import parse_json, read_text
    from ..documents.serial import sha256_of
    from ..errors import CertificateError, RnmpcError
    from ..kernel.atlas import is_atlas_document, recheck_atlas_document
    from ..kernel.recheck import MAX_FILE_BYTES

    def fail(why: str) -> RnmpcError:
        return RnmpcError(f"--atlas {folder}: {why}")

    where = Path(folder)
    try:
        text = read_text(where / INDEX, MAX_FILE_BYTES, CertificateError, "document")
        doc = parse_json(text, CertificateError, str(where / INDEX))
    except CertificateError as exc:
        raise fail(str(exc)) from None
    if not is_atlas_document(doc):
        raise fail(f"{INDEX} is not an atlas document (rnmpc-verify atlas)")
    if doc.get("design_sha256") != sha256_of(design_raw):
        raise fail("the atlas is of another design than this report's")
    rows = doc.get("rows")
    names = (
        [r.get("box_file") for r in rows]
        if isinstance(rows, list) and all(isinstance(r, dict) for r in rows)
        else []
    )
    if not names or not all(isinstance(n, str) and re.fullmatch(r"row-[0-9]{2}\.json", n) for n in names):
        raise fail("its rows do not name their box documents row-NN.json")
    dest.mkdir()
    (dest / INDEX).write_text(text, encoding="utf-8")
    for n in dict.fromkeys(names):  # read as every document is: a regular file, within the limit
        try:
            (dest / n).write_text(read_text(where / n, MAX_FILE_BYTES, CertificateError, "document"), "utf-8")
        except CertificateError as exc:
            raise fail(str(exc)) from None
    try:
        rep = recheck_atlas_document(doc, dest)
    except CertificateError as exc:
        raise fail(str(exc)) from None
    bad = next((x for x in rep.lines if x.status != "verified"), None)
    if bad is not None or not rep.lines:
        raise fail("not verified: " + ("no rows" if bad is None else f"{bad.condition}: {bad.message}"))
    return dict(doc)
