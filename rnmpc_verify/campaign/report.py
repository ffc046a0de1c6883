"""The campaign section of the report: statistics per specification, the falsifier's worst case,
throughput, and three figures (robustness histograms, the worst runs' trajectories, min clearance
against heave amplitude).

:func:`campaign_section` computes (it re-runs the worst rows from their parameters, which is what
a row promises) and writes the figures; :func:`render_markdown` and :func:`render_html` only render
the frozen :class:`CampaignSection`.
"""

from __future__ import annotations

import base64
import html
import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import RnmpcError

__all__ = [
    "CampaignSection",
    "StatLine",
    "MonitorLine",
    "CampaignFigure",
    "campaign_section",
    "render_markdown",
    "render_html",
    "FIGURES",
]

#: how many rows with a negative slack the section lists by name
MONITOR_ROWS = 30

FIGURES = ("campaign_robustness.png", "campaign_worst.png", "campaign_clearance_heave.png")


@dataclass(frozen=True)
class StatLine:
    controller: str
    spec: str
    n: int
    violations: int
    cp_upper: str
    worst: str
    statement: str


@dataclass(frozen=True)
class MonitorLine:
    """One line of the run monitor's part: ``red`` where it records a broken bound or premise."""

    controller: str
    what: str
    count: str
    detail: str
    red: bool


@dataclass(frozen=True)
class CampaignFigure:
    path: str  # relative to the report directory
    caption: str


@dataclass(frozen=True)
class CampaignSection:
    title: str
    campaign_id: str
    rows: int
    errors: int
    retried: int
    confidence: float
    distribution: tuple[tuple[str, str], ...]
    specifications: tuple[tuple[str, str, str], ...]  # name, formula, meaning
    statistics: tuple[StatLine, ...]
    falsifier: tuple[tuple[str, str], ...]
    throughput: str
    worst_rows: tuple[tuple[str, str], ...]  # (row, what it shows)
    figures: tuple[CampaignFigure, ...]
    monitor: tuple[MonitorLine, ...] = ()  # the run monitor's counts (sim.monitor)
    monitor_rows: tuple[MonitorLine, ...] = ()  # rows with a negative slack (first MONITOR_ROWS)
    family: str = "random"
    search: tuple[tuple[str, str], ...] = ()  # the adversarial family's CMA-ES searches

    def to_json(self) -> dict[str, Any]:
        return asdict(self)


def _num(v: Any, f: str = "{:+.4g}") -> str:
    if v is None or (isinstance(v, str) and v in ("nan", "inf", "-inf")):
        return str(v) if v is not None else "-"
    return "-" if isinstance(v, float) and math.isnan(v) else f.format(float(v))


def campaign_section(
    directory: str | Path,
    figures_dir: str | Path,
    *,
    rel: str = "figures",
    confidence: float = 0.95,
    worst: int = 3,
) -> CampaignSection:
    """Build the section of the campaign in ``directory``; figures go to ``figures_dir``."""
    from .cli import summarize
    from .store import load_meta, load_rows

    meta = load_meta(directory)  # a bad DIR fails here, before any work
    rows = load_rows(directory)
    if not rows:
        raise RnmpcError(f"--campaign {directory}: the campaign has no finished rows yet")
    s = summarize(directory, confidence=confidence)
    figdir = Path(figures_dir)
    figdir.mkdir(parents=True, exist_ok=True)
    stats = tuple(
        StatLine(
            st["controller"],
            st["spec"],
            st["n"],
            st["violations"],
            "-" if st["n"] == 0 else _num(st["cp_upper"], "{:.4f}"),
            "-" if st["n"] == 0 else _num(st["worst_robustness"]),
            st["statement"],
        )
        for st in s["statistics"]
    )
    f = s.get("falsifier")
    fals: tuple[tuple[str, str], ...] = ()
    if f:
        fals = (
            (
                "method",
                f"CMA-ES over {f['segments']} piecewise-constant heave segments of "
                f"{f['segment_s']:.1f} s within +-w_bar"
                + (f" and {f['world_mounts']} seamounts" if f.get("world_mounts") else "")
                + f", {f['budget']} candidates",
            ),
            ("specification", f["spec"]),
            ("min robustness found", _num(f["best_robustness"])),
            (
                "counterexample row",
                f"{f['best_row']} (re-simulated: {_num(f['resimulated_robustness'])}, "
                f"trajectory reproduced: {f['reproduced']})",
            ),
            ("heave per segment [m/s]", ", ".join(f"{v:+.3f}" for v in f["best_values"])),
            *((f"search space: {k}", v) for k, v in (f.get("search_space") or {}).items()),
            *(
                (
                    (
                        "worst world's seamounts (x, height, width) [m]",
                        "; ".join(f"({x:.0f}, {h:.0f}, {w:.0f})" for x, h, w in f["best_world"]),
                    ),
                )
                if f.get("best_world")
                else ()
            ),
        )
    tp = s.get("throughput") or {}
    thr = (
        f"{tp['rows']} rows in {tp['wall_s']:.1f} s: {tp['scenarios_per_s']:.3f} scenarios/s"
        if tp.get("scenarios_per_s") not in (None, "nan")
        else "not recorded"
    )
    picks = _worst_rows(rows, worst)
    mon, mon_rows = _monitor_lines(s, rows)
    search = tuple(
        (
            "CMA-ES on clearance robustness" if spec == "clearance" else "CMA-ES on 1 - max |e|/e_bar",
            f"{a['budget']} runs (rows {a['rows'][0]}..{a['rows'][1]}), {a['segments']} heave segments of "
            f"{a['segment_s']:.1f} s in +-w_bar; least {_num(a['best_robustness'])} at row {a['best_row']}",
        )
        for spec, a in (s.get("adversarial_search") or {}).items()
    )
    figs = (
        CampaignFigure(
            f"{rel}/{FIGURES[0]}",
            "STL robustness of every i.i.d. row per specification "
            "(< 0: violated); lemma1 rows without a plan are left out",
        ),
        CampaignFigure(
            f"{rel}/{FIGURES[1]}",
            "the worst rows (lowest clearance robustness) and the "
            "falsifier's counterexample, re-simulated from their rows",
        ),
        CampaignFigure(
            f"{rel}/{FIGURES[2]}",
            "min clearance against the heave profile's peak |w|, per heave kind; the line is d_min",
        ),
    )
    _plot_histograms(rows, figdir / FIGURES[0])
    shown = _plot_worst(meta, picks, figdir / FIGURES[1])
    _plot_clearance_heave(rows, meta, figdir / FIGURES[2])
    return CampaignSection(
        title=f"Campaign {meta['campaign_id']}",
        campaign_id=meta["campaign_id"],
        rows=s["rows"],
        errors=s["errors"],
        retried=s["retried_rows"],
        confidence=confidence,
        distribution=tuple((k, str(v)) for k, v in meta["distribution"].items()),
        specifications=tuple((d["name"], d["formula"], d["meaning"]) for d in meta["specifications"]),
        statistics=stats,
        falsifier=fals,
        throughput=thr,
        worst_rows=shown,
        figures=figs,
        monitor=mon,
        monitor_rows=mon_rows,
        family=str(s.get("family", "random")),
        search=search,
    )


def _monitor_lines(
    s: dict[str, Any], rows: list[dict]
) -> tuple[tuple[MonitorLine, ...], tuple[MonitorLine, ...]]:
    """The summary's monitor counts as lines, and the rows with a negative slack (by name)."""
    import json

    lines = []
    for ctrl, c in (s.get("monitor") or {}).items():
        of = c["monitored"]
        bp = ", ".join(f"{k} {v}" for k, v in c["by_premise"].items())
        for what, detail in (
            ("clearance < d_min", ""),
            ("|e| > e_bar", "cross-track slack < 0 (pathfollow.iss)"),
            ("premise slack < 0", bp),
            ("arrival later than certified", f"{c['arrival checked']} rows with certified arrival times"),
            ("any of these", ""),
        ):
            n = c["any"] if what == "any of these" else c[what]
            lines.append(MonitorLine(ctrl, what, f"{n} of {of}", detail, bool(n)))
    named = []
    for r in rows:
        if not r.get("mon_applies") or not r.get("mon_negative"):
            continue
        mon = json.loads(r.get("monitor_json") or "{}")
        neg = [sl for sl in mon.get("slacks", []) if sl.get("negative")]
        what = ", ".join(f"{sl['name']} {sl['value']:+.4g} {sl['unit']} at t = {sl['t']:.1f} s" for sl in neg)
        kind = r.get("scn_heave_kind", "?")
        named.append(
            MonitorLine(str(r["controller"]), f"row {r['row']} ({r['source']}, {kind})", "", what, True)
        )
    return tuple(lines), tuple(named[:MONITOR_ROWS])


def _worst_rows(rows: list[dict], n: int) -> list[dict]:
    iid = sorted(
        (r for r in rows if r["source"] in ("random", "adversarial") and math.isfinite(r["rob_clearance"])),
        key=lambda r: r["rob_clearance"],
    )
    return iid[:n] + [r for r in rows if r["source"] == "falsify"][:1]


# --------------------------------------------------------------------------- figures


def _plt() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _plot_histograms(rows: list[dict], path: Path) -> None:
    from .specs import SPEC_NAMES

    plt = _plt()
    fig, axes = plt.subplots(2, 3, figsize=(13, 7), constrained_layout=True)
    iid = [r for r in rows if r["source"] == "random"]
    for ax, spec in zip(axes.flat, SPEC_NAMES, strict=True):
        for ctrl in sorted({r["controller"] for r in iid}):
            v = np.array([r[f"rob_{spec}"] for r in iid if r["controller"] == ctrl], float)
            v = v[np.isfinite(v)]
            if v.size:
                ax.hist(v, bins=min(30, max(5, v.size // 4)), alpha=0.6, label=f"{ctrl} ({v.size})")
        ax.axvline(0.0, color="k", lw=1)
        ax.set_title(spec)
        ax.set_xlabel("robustness")
        ax.legend(fontsize=8)
    fig.savefig(path, dpi=90)
    plt.close(fig)


def _plot_worst(meta: Mapping[str, Any], picks: list[dict], path: Path) -> tuple[tuple[str, str], ...]:
    from ..design import design_from_dict
    from .rows import run_scenario
    from .scenario import Scenario, build

    plt = _plt()
    design = design_from_dict(meta["design_raw"], source="campaign")
    fig, (ax, axc) = plt.subplots(2, 1, figsize=(12, 8), constrained_layout=True)
    shown = []
    for r in picks:
        scn = Scenario.from_row(r)
        traj, met, _ = run_scenario(design, scn)
        _, world, _ = build(design, scn)
        lbl = f"row {r['row']} ({r['source']}, {r['controller']}, {scn.heave_kind})"
        (line,) = ax.plot(traj.states[:, 0], traj.states[:, 1], lw=1.2, label=lbl)
        sx = (traj.states[:, 0].min() - 100, traj.states[:, 0].max() + 100)
        m = (world.seabed_x >= sx[0]) & (world.seabed_x <= sx[1])
        ax.plot(world.seabed_x[m], world.seabed_z[m], color=line.get_color(), lw=0.6, ls="--")
        for poly in world.polygons:
            if poly[:, 0].max() < sx[0] or poly[:, 0].min() > sx[1]:
                continue  # off this run's stretch of the section
            ax.fill(poly[:, 0], poly[:, 1], color=line.get_color(), alpha=0.3)
        axc.plot(traj.t, traj.clearance, color=line.get_color(), lw=1)
        shown.append(
            (
                str(r["row"]),
                f"{lbl}: min clearance {met.min_clearance:.2f} m, clearance "
                f"robustness {r['rob_clearance']:+.3f}",
            )
        )
    wps = np.array(design.mission.waypoints, float)
    ax.plot(wps[:, 0], wps[:, 1], "k+", ms=10)
    ax.invert_yaxis()
    ax.set_xlabel("x [m]")
    ax.set_ylabel("z [m, down] (dashed: each row's seabed)")
    ax.legend(fontsize=8)
    axc.axhline(design.mpc.safe_distance, color="k", lw=1, ls=":")
    axc.set_xlabel("t [s]")
    axc.set_ylabel("clearance [m]")
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return tuple(shown)


def _plot_clearance_heave(rows: list[dict], meta: Mapping[str, Any], path: Path) -> None:
    plt = _plt()
    d_min = float(meta["design_raw"]["mpc"]["safe_distance"])
    fig, ax = plt.subplots(figsize=(8, 5), constrained_layout=True)
    for kind in sorted({r["scn_heave_kind"] for r in rows}):
        sel = [r for r in rows if r["scn_heave_kind"] == kind and math.isfinite(r["min_clearance"])]
        ax.scatter([r["heave_peak"] for r in sel], [r["min_clearance"] for r in sel], s=14, label=kind)
    ax.axhline(d_min, color="k", lw=1, ls=":")
    ax.set_xlabel("heave peak |w| [m/s]")
    ax.set_ylabel("min clearance [m]")
    ax.legend(fontsize=8)
    fig.savefig(path, dpi=90)
    plt.close(fig)


# --------------------------------------------------------------------------- rendering


def render_markdown(sec: CampaignSection) -> str:
    out = [
        f"\n## {sec.title}\n",
        f"{sec.rows} rows, {sec.errors} without an answer (counted as violations), "
        f"{sec.retried} retried after a worker loss. Throughput: {sec.throughput}.\n",
        f"### Violation bounds (one-sided Clopper-Pearson, confidence {sec.confidence})\n",
        "| controller | specification | N | violations | CP upper | worst robustness | statement |",
        "|---|---|---|---|---|---|---|",
    ]
    out += [
        f"| {s.controller} | {s.spec} | {s.n} | {s.violations} | {s.cp_upper} | {s.worst} | {s.statement} |"
        for s in sec.statistics
    ]
    out.append("\nThe bounds hold for this distribution of scenarios:\n")
    out += [f"- **{k}**: {v}" for k, v in sec.distribution]
    out.append("\n### Specifications (STL, rtamt)\n")
    out += [f"- `{n}`: `{f}` — {m}" for n, f, m in sec.specifications]
    if sec.falsifier:
        out.append("\n### Falsifier's worst case\n")
        out += [f"- {k}: {v}" for k, v in sec.falsifier]
    if sec.search:
        out.append("\n### Adversarial searches\n")
        out += [f"- {k}: {v}" for k, v in sec.search]
    out += _monitor_markdown(sec)
    out.append("\n### Worst runs\n")
    out += [f"- {v}" for _, v in sec.worst_rows]
    out.append("")
    out += [f"![{f.caption}]({f.path})\n\n*{f.caption}*\n" for f in sec.figures]
    return "\n".join(out) + "\n"


def _monitor_markdown(sec: CampaignSection) -> list[str]:
    if not sec.monitor:
        return []
    out = [
        "\n### Run monitor (slack of every certified bound and premise, sim.monitor)\n",
        "| controller | runs with | count | detail |",
        "|---|---|---|---|",
    ]
    for m in sec.monitor:
        mark = "**NEGATIVE** " if m.red else ""
        what, detail = (v.replace("|", "\\|") for v in (m.what, m.detail))
        out.append(f"| {m.controller} | {mark}{what} | {m.count} | {detail} |")
    if sec.monitor_rows:
        out.append(f"\nRows with a negative slack (the first {MONITOR_ROWS}):\n")
        out += [f"- **NEGATIVE** {m.what}: {m.detail}" for m in sec.monitor_rows]
    return out


def _monitor_html(sec: CampaignSection) -> str:
    if not sec.monitor:
        return ""
    e = html.escape
    red = ' class="negative-slack" style="color:var(--fails,#cf222e);font-weight:600"'
    body = "".join(
        f"<tr{red if m.red else ''}><td>{e(m.controller)}</td><td>{e(m.what)}</td><td>{e(m.count)}</td>"
        f"<td>{e(m.detail)}</td></tr>"
        for m in sec.monitor
    )
    named = "".join(f"<li{red}>{e(m.what)}: {e(m.detail)}</li>" for m in sec.monitor_rows)
    return (
        "<h3>Run monitor (slack of every certified bound and premise)</h3><table><tr><th>controller</th>"
        f"<th>runs with</th><th>count</th><th>detail</th></tr>{body}</table>"
        + (f"<p>Rows with a negative slack (the first {MONITOR_ROWS}):</p><ul>{named}</ul>" if named else "")
    )


def render_html(sec: CampaignSection, pngs: Mapping[str, bytes]) -> str:
    e = html.escape
    rows = "".join(
        f"<tr><td>{e(s.controller)}</td><td>{e(s.spec)}</td><td>{s.n}</td><td>{s.violations}</td>"
        f"<td>{e(s.cp_upper)}</td><td>{e(s.worst)}</td><td>{e(s.statement)}</td></tr>"
        for s in sec.statistics
    )
    dist = "".join(f"<li><b>{e(k)}</b>: {e(v)}</li>" for k, v in sec.distribution)
    specs = "".join(
        f"<li><code>{e(n)}</code>: <code>{e(f)}</code> — {e(m)}</li>" for n, f, m in sec.specifications
    )
    fals = "".join(f"<li>{e(k)}: {e(v)}</li>" for k, v in sec.falsifier)
    worst = "".join(f"<li>{e(v)}</li>" for _, v in sec.worst_rows)
    figs = "".join(
        f'<figure><img alt="{e(f.caption)}" src="data:image/png;base64,'
        f'{base64.b64encode(pngs[f.path]).decode()}"><figcaption>{e(f.caption)}</figcaption></figure>'
        for f in sec.figures
        if f.path in pngs
    )
    return (
        f'<section id="campaign"><h2>{e(sec.title)}</h2><p>{sec.rows} rows, {sec.errors} without an '
        f"answer (counted as violations), {sec.retried} retried after a worker loss. Throughput: "
        f"{e(sec.throughput)}.</p><h3>Violation bounds (one-sided Clopper-Pearson, confidence "
        f"{sec.confidence})</h3><table><tr><th>controller</th><th>specification</th><th>N</th>"
        f"<th>violations</th><th>CP upper</th><th>worst robustness</th><th>statement</th></tr>{rows}"
        f"</table><p>The bounds hold for this distribution of scenarios:</p><ul>{dist}</ul>"
        f"<h3>Specifications (STL, rtamt)</h3><ul>{specs}</ul>"
        + (f"<h3>Falsifier's worst case</h3><ul>{fals}</ul>" if fals else "")
        + (
            "<h3>Adversarial searches</h3><ul>"
            + "".join(f"<li>{e(k)}: {e(v)}</li>" for k, v in sec.search)
            + "</ul>"
            if sec.search
            else ""
        )
        + _monitor_html(sec)
        + f"<h3>Worst runs</h3><ul>{worst}</ul>{figs}</section>"
    )
