"""The campaign section of the report: statistics per specification, the falsifier's worst case,
throughput, and four figures (robustness histograms, the worst runs' trajectories, min clearance
against heave amplitude, the worst runs' inputs u, q and heave w(t) against their bounds with every
row's peak heave and pitch against theirs).

:func:`campaign_section` computes (it re-runs the worst rows from their parameters, which is what
a row promises) and writes the figures; :func:`render_markdown` and :func:`render_html` only render
the frozen :class:`CampaignSection`.
"""

from __future__ import annotations

import base64
import html
import json
import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import RnmpcError
from ..sim.disturbance import FEEDBACK_LAWS

__all__ = [
    "CampaignSection",
    "StatLine",
    "MonitorLine",
    "CampaignFigure",
    "ProfileLine",
    "RowLine",
    "campaign_section",
    "render_markdown",
    "render_html",
    "FIGURES",
]

#: how many rows with a negative slack the section lists by name
MONITOR_ROWS = 30

FIGURES = (
    "campaign_robustness.png",
    "campaign_worst.png",
    "campaign_clearance_heave.png",
    "campaign_inputs.png",
)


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
class ProfileLine:
    """One heave-profile group of the rows: how many, and the least of each slack the run monitor
    keeps (``slacks`` follows _SLACK_COLUMNS; a cell is "-" where no row of the group has it)."""

    controller: str
    profile: str
    runs: int
    slacks: tuple[str, ...]
    negative: int  # rows with a broken bound or premise (cli.row_violations) or no answer
    incomplete: int  # rows that did not end "completed"


@dataclass(frozen=True)
class RowLine:
    """One row of the campaign as the report lists it (the Parquet row holds every field)."""

    row: int
    controller: str
    profile: str
    slacks: tuple[str, ...]
    end: str
    negative: bool


#: (column of the row, cell format) of the slacks the profile and row tables show, in their order
_SLACK_COLUMNS = (
    ("min_clearance", "{:.2f}"),
    ("mon_max_cross_track_ratio", "{:.4f}"),
    ("mon_tube_slack_m", "{:+.4f}"),
    ("mon_switch_slack", "{:+.5f}"),
    ("mon_progress_slack_m", "{:+.4f}"),
    ("mon_terrain_reach_slack_m", "{:+.2f}"),
    ("mon_arrival_slack_s", "{:+.1f}"),
    ("mon_cruise_pitch_slack_deg", "{:+.2f}"),
)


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
    profiles: tuple[ProfileLine, ...] = ()  # the rows grouped by heave profile (adversarial family)
    row_lines: tuple[RowLine, ...] = ()  # every row (adversarial family)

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
    design_raw: Mapping[str, Any] | None = None,
) -> CampaignSection:
    """Build the section of the campaign in ``directory``; figures go to ``figures_dir``.
    ``design_raw``: the report's design; a campaign of another design is refused (a report speaks
    of one design, and its campaign section would show another's rows under its name)."""
    from .cli import summarize
    from .runner import design_digest
    from .store import load_meta, load_rows

    meta = load_meta(directory)  # a bad DIR fails here, before any work
    if design_raw is not None and design_digest(dict(design_raw)) != meta["design_sha256"]:
        raise RnmpcError(
            f"--campaign {directory}: the campaign ran another design ({meta['design_name']}, design_sha256 "
            f"{meta['design_sha256'][:12]}) than this report's ({design_digest(dict(design_raw))[:12]})"
        )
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
                ("CMA-ES" if f.get("method", "cma") == "cma" else "random search")
                + f" over {f['segments']} piecewise-constant heave segments of "
                f"{f['segment_s']:.1f} s within +-w_bar"
                + (f" and {f['world_mounts']} seamounts" if f.get("world_mounts") else "")
                + (
                    f" and {len(f['best_bumps'])} bumps "
                    + ("of" if f.get("uncharted") == "inside" else "outside")
                    + " the uncharted class"
                    if f.get("best_bumps")
                    else ""
                )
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
            *(
                (
                    (
                        "worst bumps (centre, plateau width, plateau height) [m]",
                        "; ".join(f"({c:.0f}, {w:.0f}, {h:.2f})" for c, w, h in f["best_bumps"]),
                    ),
                )
                if f.get("best_bumps")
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
    adversarial = s.get("family") == "adversarial_heave"
    labels = _profile_labels(rows, s.get("adversarial_search") or {}) if adversarial else {}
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
        CampaignFigure(
            f"{rel}/{FIGURES[3]}",
            "the worst rows' inputs u and q and heave w(t) against their bounds (re-simulated), and "
            "every row's peak |w| / w_bar and max |theta| / theta_bar (1: the bound)",
        ),
    )
    _plot_histograms(rows, figdir / FIGURES[0])
    shown, runs = _plot_worst(meta, picks, figdir / FIGURES[1])
    _plot_clearance_heave(rows, meta, figdir / FIGURES[2])
    _plot_inputs(rows, meta, runs, figdir / FIGURES[3])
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
        profiles=_profile_lines(rows, labels) if adversarial else (),
        row_lines=_row_lines(rows, labels) if adversarial else (),
    )


def _profile_labels(rows: list[dict], search: Mapping[str, Any]) -> dict[int, tuple[str, str]]:
    """Row -> (group, this row's profile) for the adversarial family: held, state feedback,
    bang-bang, sinusoid, random piecewise constant, and the two CMA-ES searches by their rows."""
    searched = {}
    for spec, a in search.items():
        name = "CMA-ES on clearance" if spec == "clearance" else "CMA-ES on max |e|/e_bar"
        for i in range(int(a["rows"][0]), int(a["rows"][1]) + 1):
            searched[i] = name
    out = {}
    for r in rows:
        i, kind = int(r["row"]), r.get("scn_heave_kind", "")
        amp, period = float(r.get("scn_heave_amplitude", math.nan)), float(r.get("scn_heave_period", 0.0))
        if i in searched:
            seg = float(r.get("scn_heave_segment", math.nan))
            out[i] = (
                searched[i],
                f"{searched[i]}, {len(r.get('scn_heave_values') or ())} segments of {seg:.1f} s",
            )
        elif r.get("source") == "falsify":  # a search's row whose falsify.json is not (yet) written
            out[i] = ("CMA-ES, search not recorded", "CMA-ES candidate (falsify.json has no record of it)")
        elif kind == "held":
            out[i] = ("held", f"held {float(r['scn_heave_sign']) * amp:+.3g} m/s")
        elif kind == "feedback":
            law = str(r.get("scn_heave_law", ""))
            out[i] = (
                "state feedback",
                f"state feedback {FEEDBACK_LAWS.get(law, law).split(':')[0]}, A = {amp:g} m/s",
            )
        elif kind == "square":
            sign = "+" if float(r["scn_heave_sign"]) > 0 else "-"
            out[i] = ("bang-bang", f"bang-bang, period {period:.3g} s, first {sign}w_bar")
        elif kind == "sinusoid":
            out[i] = (
                "sinusoid",
                f"sinusoid, period {period:.3g} s, phase {float(r['scn_heave_phase']):.3g} rad",
            )
        elif kind == "piecewise":
            seg = float(r.get("scn_heave_segment", math.nan))
            out[i] = ("random piecewise constant", f"random piecewise constant, segments of {seg:.2f} s")
        else:
            out[i] = (str(kind or "?"), str(kind or "?"))
    return out


def _row_bad(r: Mapping[str, Any]) -> bool:
    """A row without an answer, or one the run monitor counts as broken (cli.row_violations)."""
    from .cli import row_violations

    return bool(r.get("error")) or bool(row_violations(r)[0])


def _least(rows: list[dict], col: str, fmt: str) -> str:
    from .cli import _f  # a row's number, NaN where the row has none (the monitor's reading)

    v = [_f(r.get(col)) for r in rows]
    v = [x for x in v if math.isfinite(x)]
    if not v:
        return "-"
    return fmt.format(max(v) if col == "mon_max_cross_track_ratio" else min(v))


def _profile_lines(rows: list[dict], labels: Mapping[int, tuple[str, str]]) -> tuple[ProfileLine, ...]:
    groups: dict[tuple[str, str], list[dict]] = {}
    for r in sorted(rows, key=lambda r: int(r["row"])):
        groups.setdefault((str(r["controller"]), labels[int(r["row"])][0]), []).append(r)
    out = []
    for (ctrl, name), rs in groups.items():
        out.append(
            ProfileLine(
                ctrl,
                name,
                len(rs),
                tuple(_least(rs, col, fmt) for col, fmt in _SLACK_COLUMNS),
                negative=sum(_row_bad(r) for r in rs),
                incomplete=sum(r.get("end_reason") != "completed" for r in rs),
            )
        )
    return tuple(out)


def _row_lines(rows: list[dict], labels: Mapping[int, tuple[str, str]]) -> tuple[RowLine, ...]:
    return tuple(
        RowLine(
            int(r["row"]),
            str(r["controller"]),
            labels[int(r["row"])][1],
            tuple(_least([r], col, fmt) for col, fmt in _SLACK_COLUMNS),
            end=str(r.get("error") and "error" or r.get("end_reason", "")),
            negative=_row_bad(r),
        )
        for r in sorted(rows, key=lambda r: int(r["row"]))
    )


def _monitor_lines(
    s: dict[str, Any], rows: list[dict]
) -> tuple[tuple[MonitorLine, ...], tuple[MonitorLine, ...]]:
    """The summary's monitor counts as lines, and the rows with a negative slack (by name)."""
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


def _alike(v: np.ndarray) -> bool:
    """Every value the same to 9 digits (a bound every row meets by its tolerance)."""
    return float(v.max() - v.min()) <= 1e-9 * max(1.0, float(np.abs(v).max()))


def _plot_histograms(rows: list[dict], path: Path) -> None:
    from .specs import SPEC_NAMES

    plt = _plt()
    fig, axes = plt.subplots(2, 3, figsize=(13, 7), constrained_layout=True)
    # the scenario rows (random draws or the adversarial family), not the falsifier's candidates;
    # an adversarial campaign has no "random" row, and its panels were empty
    iid = [r for r in rows if r["source"] in ("random", "adversarial")]
    for ax, spec in zip(axes.flat, SPEC_NAMES, strict=True):
        shown = []
        for ctrl in sorted({r["controller"] for r in iid}):
            v = np.array([r[f"rob_{spec}"] for r in iid if r["controller"] == ctrl], float)
            v = v[np.isfinite(v)]
            if v.size:
                shown.append(v)
                # one value for every row: a bar as wide as a twentieth of the panel, not a sliver
                lo, hi = float(v.min()), float(v.max())
                span = (lo - 0.5, hi + 0.5) if _alike(v) else None
                ax.hist(
                    v,
                    bins=min(30, max(5, v.size // 4)),
                    range=span,
                    alpha=0.6,
                    label=f"{ctrl} ({v.size} rows)",
                )
        ax.axvline(0.0, color="k", lw=1, label="0 (< 0: violated)")
        if not shown:
            ax.text(
                0.5, 0.5, "no row with a finite robustness", ha="center", va="center", transform=ax.transAxes
            )
        elif all(_alike(v) for v in shown):
            vals = ", ".join(f"{float(v.mean()):+.4g}" for v in shown)
            ax.text(0.5, 0.9, f"every row: {vals}", ha="center", va="top", transform=ax.transAxes, fontsize=8)
        ax.set_title(spec)
        ax.set_xlabel("robustness")
        ax.set_ylabel("rows")
        ax.legend(fontsize=8)
    fig.savefig(path, dpi=90)
    plt.close(fig)


def _plot_worst(
    meta: Mapping[str, Any], picks: list[dict], path: Path
) -> tuple[tuple[tuple[str, str], ...], list[tuple[str, Any]]]:
    """The worst rows re-simulated: their section and clearance; returns what each shows and
    the (label, trajectory) pairs."""
    from ..design import design_from_dict
    from .rows import run_scenario
    from .scenario import Scenario, build

    plt = _plt()
    design = design_from_dict(meta["design_raw"], source="campaign")
    fig, (ax, axc) = plt.subplots(2, 1, figsize=(12, 8), constrained_layout=True)
    shown = []
    runs = []
    for r in picks:
        scn = Scenario.from_row(r)
        traj, met, _ = run_scenario(design, scn)
        _, world, _ = build(design, scn)
        lbl = f"row {r['row']} ({r['source']}, {r['controller']}, {scn.heave_kind})"
        runs.append((lbl, traj))
        (line,) = ax.plot(traj.states[:, 0], traj.states[:, 1], lw=1.2, label=lbl)
        sx = (traj.states[:, 0].min() - 100, traj.states[:, 0].max() + 100)
        m = (world.seabed_x >= sx[0]) & (world.seabed_x <= sx[1])
        ax.plot(world.seabed_x[m], world.seabed_z[m], color=line.get_color(), lw=0.6, ls="--")
        for poly in world.polygons:
            if poly[:, 0].max() < sx[0] or poly[:, 0].min() > sx[1]:
                continue  # off this run's stretch of the section
            ax.fill(poly[:, 0], poly[:, 1], color=line.get_color(), alpha=0.3)
        axc.plot(traj.t, traj.clearance, color=line.get_color(), lw=1, label=f"row {r['row']}")
        shown.append(
            (
                str(r["row"]),
                f"{lbl}: min clearance {met.min_clearance:.2f} m, clearance "
                f"robustness {r['rob_clearance']:+.3f}",
            )
        )
    wps = np.array(design.mission.waypoints, float)
    ax.plot(wps[:, 0], wps[:, 1], "k+", ms=10, label="waypoints")
    ax.invert_yaxis()
    ax.set_xlabel("x [m]")
    ax.set_ylabel("z [m, down] (dashed: each row's seabed)")
    ax.set_title("the worst rows and the falsifier's counterexample, re-simulated", fontsize=9)
    ax.legend(fontsize=8)
    axc.axhline(0.0, color="k", lw=0.5, label="0 (collision)")
    axc.axhline(
        design.mpc.safe_distance, color="k", lw=1, ls=":", label=f"d_min = {design.mpc.safe_distance:g} m"
    )
    axc.set_xlabel("t [s]")
    axc.set_ylabel("clearance [m]")
    axc.set_title("their clearance against d_min", fontsize=9)
    axc.legend(fontsize=8)
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return tuple(shown), runs


def _plot_inputs(rows: list[dict], meta: Mapping[str, Any], runs: list[tuple[str, Any]], path: Path) -> None:
    """The re-simulated worst rows' u(t), q(t) and w(t) against u_under/u_bar, +-q_bar and
    +-w_bar, and a histogram of every row's peak |w| / w_bar and max |theta| / theta_bar."""
    import json

    from ..design import design_from_dict

    plt = _plt()
    lim = design_from_dict(meta["design_raw"], source="campaign").limits
    fig, axes = plt.subplots(2, 2, figsize=(12, 7), constrained_layout=True)
    (axu, axq), (axw, axh) = axes
    for lbl, traj in runs:
        if traj.t_ctrl.size:
            axu.step(traj.t_ctrl, traj.inputs[:, 0], where="post", lw=0.9, label=lbl)
            axq.step(traj.t_ctrl, np.degrees(traj.inputs[:, 1]), where="post", lw=0.9, label=lbl)
        axw.plot(traj.t, traj.disturbance, lw=0.8, label=lbl)
    axu.axhline(lim.surge_max, color="k", ls="--", lw=0.8, label=f"u_bar = {lim.surge_max:g} m/s")
    axu.axhline(lim.surge_min, color="k", ls=":", lw=0.8, label=f"u_under = {lim.surge_min:g} m/s")
    qb = float(np.degrees(lim.pitch_rate_max))
    for ax, b, lab in (
        (axq, qb, f"+-q_bar = {qb:g} deg/s"),
        (axw, lim.heave_max, f"+-w_bar = {lim.heave_max:g} m/s"),
    ):
        ax.axhline(b, color="k", ls="--", lw=0.8, label=lab)
        ax.axhline(-b, color="k", ls="--", lw=0.8)
    for ax, ylab, what in (
        (axu, "surge u [m/s]", "surge input"),
        (axq, "pitch rate q [deg/s]", "pitch-rate input"),
        (axw, "heave w [m/s]", "heave disturbance"),
    ):
        ax.set_xlabel("t [s]")
        ax.set_ylabel(ylab)
        ax.set_title(f"worst rows: {what} against its bounds", fontsize=9)
        ax.legend(loc="best", fontsize=7, framealpha=0.85)
    done = [r for r in rows if not r.get("error")]
    peak = np.array([r["heave_peak"] for r in done], float) / lim.heave_max
    pitch = []
    for r in done:
        m = json.loads(r.get("metrics_json") or "{}")
        if isinstance(m.get("pitch_max_abs"), (int, float)) and m.get("pitch_bound"):
            pitch.append(float(m["pitch_max_abs"]) / float(m["pitch_bound"]))
    for v, lab in ((peak, "peak |w| / w_bar"), (np.array(pitch, float), "max |theta| / theta_bar")):
        v = v[np.isfinite(v)]
        if v.size:
            axh.hist(
                v,
                bins=30,
                range=(0.0, max(1.1, float(v.max()) * 1.05)),
                alpha=0.6,
                label=f"{lab} ({v.size} rows)",
            )
    axh.axvline(1.0, color="k", ls="--", lw=0.8, label="1: the bound")
    axh.set_xlabel("peak over the run / its bound")
    axh.set_ylabel("rows")
    axh.set_title("every row: heave and pitch against their bounds", fontsize=9)
    axh.legend(loc="best", fontsize=7, framealpha=0.85)
    fig.savefig(path, dpi=90)
    plt.close(fig)


def _plot_clearance_heave(rows: list[dict], meta: Mapping[str, Any], path: Path) -> None:
    plt = _plt()
    d_min = float(meta["design_raw"]["mpc"]["safe_distance"])
    fig, ax = plt.subplots(figsize=(8, 5), constrained_layout=True)
    for kind in sorted({r["scn_heave_kind"] for r in rows}):
        sel = [r for r in rows if r["scn_heave_kind"] == kind and math.isfinite(r["min_clearance"])]
        ax.scatter([r["heave_peak"] for r in sel], [r["min_clearance"] for r in sel], s=14, label=kind)
    ax.axhline(d_min, color="k", lw=1, ls=":", label=f"d_min = {d_min:g} m")
    w_bar = float(meta["design_raw"]["limits"]["heave_max"])
    ax.axvline(w_bar, color="k", lw=0.8, ls="--", label=f"w_bar = {w_bar:g} m/s")
    ax.set_xlabel("heave peak |w| [m/s]")
    ax.set_ylabel("min clearance [m]")
    ax.set_title("min clearance against the heave's peak, per heave kind", fontsize=9)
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
    out += _profiles_markdown(sec)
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


#: the profile and row tables' slack headers (the cells follow _SLACK_COLUMNS)
_SLACK_HEADERS = (
    "min clearance [m]",
    "max |e|/e_bar",
    "tube slack [m]",
    "switch slack",
    "progress slack [m/step]",
    "terrain reach slack [m]",
    "arrival slack [s]",
    "cruise pitch slack [deg]",
)
_PROFILE_HEADERS = ("controller", "heave profile", "runs", *_SLACK_HEADERS, "broken", "not completed")
_ROW_HEADERS = ("row", "controller", "heave profile", *_SLACK_HEADERS, "end")
_PROFILES_NOTE = (
    "Least slack of each group (max |e|/e_bar: the largest); a slack < 0 or clearance < d_min is a "
    'broken bound or premise. "not completed": the run ended another way than inside R_d of the last '
    "waypoint (passing it abeam, within the corridor, is not a broken bound)."
)


def _profile_cells(p: ProfileLine) -> tuple[str, ...]:
    return (p.controller, p.profile, str(p.runs), *p.slacks, str(p.negative), str(p.incomplete))


def _row_cells(r: RowLine) -> tuple[str, ...]:
    return (str(r.row), r.controller, r.profile, *r.slacks, r.end)


def _profiles_markdown(sec: CampaignSection) -> list[str]:
    if not sec.profiles:
        return []

    def line(cells: tuple[str, ...]) -> str:
        return "| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |"

    out = ["\n### Heave profiles\n", _PROFILES_NOTE + "\n", line(_PROFILE_HEADERS)]
    out.append("|" + "---|" * len(_PROFILE_HEADERS))
    out += [line(_profile_cells(p)) for p in sec.profiles]
    out += [f"\n### Every row ({len(sec.row_lines)})\n", line(_ROW_HEADERS), "|" + "---|" * len(_ROW_HEADERS)]
    out += [line(tuple(("**" + c + "**") if r.negative else c for c in _row_cells(r))) for r in sec.row_lines]
    return out


def _profiles_html(sec: CampaignSection) -> str:
    if not sec.profiles:
        return ""
    e = html.escape
    # its own class: "negative-slack" marks the monitor's lines, one per broken premise
    red = ' class="broken-row" style="color:var(--fails,#cf222e);font-weight:600"'

    def table(head: tuple[str, ...], body: list[tuple[bool, tuple[str, ...]]]) -> str:
        h = "".join(f"<th>{e(c)}</th>" for c in head)
        b = "".join(
            f"<tr{red if bad else ''}>" + "".join(f"<td>{e(c)}</td>" for c in cells) + "</tr>"
            for bad, cells in body
        )
        return f'<div class="scroll"><table><tr>{h}</tr>{b}</table></div>'

    return (
        f"<h3>Heave profiles</h3><p>{e(_PROFILES_NOTE)}</p>"
        + table(_PROFILE_HEADERS, [(p.negative > 0, _profile_cells(p)) for p in sec.profiles])
        + f'<details id="campaign-rows"><summary>Every row ({len(sec.row_lines)})</summary>'
        + table(_ROW_HEADERS, [(r.negative, _row_cells(r)) for r in sec.row_lines])
        + "</details>"
    )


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
        '<h3>Run monitor (slack of every certified bound and premise)</h3><div class="scroll"><table><tr>'
        f"<th>controller</th><th>runs with</th><th>count</th><th>detail</th></tr>{body}</table></div>"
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
        f"{sec.confidence})</h3><div class='scroll'><table><tr><th>controller</th><th>specification</th>"
        "<th>N</th>"
        f"<th>violations</th><th>CP upper</th><th>worst robustness</th><th>statement</th></tr>{rows}"
        f"</table></div><p>The bounds hold for this distribution of scenarios:</p><ul>{dist}</ul>"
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
        + _profiles_html(sec)
        + f"<h3>Worst runs</h3><ul>{worst}</ul>{figs}</section>"
    )
