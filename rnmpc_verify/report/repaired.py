"""The report's side-by-side section: the paper formulation against the repaired (path-following)
design, on the same world under the same heave.

Let e be the cross-track error n . (p - p_l) to the leg a controller follows (the loop's active
leg for the paper formulation; for the path-following one, the leg its switching rule chose,
read from the run's ``leg_switch`` events by ``control.pathfollow.legs_followed``), e_bar the corridor whose
|e_k| <= e_bar (k >= 1) ``pathfollow.iss`` certifies, and d_min the safety distance (31).

===========================  ==============================================  ==================
row                           meaning                                          code
===========================  ==============================================  ==================
min clearance                 min over plant samples of clearance [m]          ``Metrics``
completion time               time of the last waypoint, None if one missed    ``Metrics``
                              (R_d; a path follower may pass a waypoint
                              farther than R_d: then see the end of the run)
cross-track bound             e_bar when ``pathfollow.iss`` holds, else None    :func:`iss_bound`
max |e| (control samples)     max_k>=1 |e_k|: what the bound speaks of          :func:`cross_track`
max |e| (plant samples)       the same between samples                          :func:`cross_track`
terrain clearance             ``pathfollow.terrain_clearance`` on the chart     :func:`terrain_clearance`
along-track premise slack     min over control samples of how far s_k stays     :func:`along_track_slack`
                              inside the along-track range that condition
                              assumes (< 0: the premise failed on this run)
run monitor                   every certified bound or premise whose slack      ``sim.monitor``
                              went negative on the run (a red line)
solve time p50 / p95 / max    wall time per controller call [s]                 ``solver_stats``
===========================  ==============================================  ==================

Computation (:func:`repaired_section`) returns a frozen :class:`RepairedSection`; the two
renderers only format it. The default heave is the property suite's worst case: w = +w_bar held.
"""

from __future__ import annotations

import html
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..design import Design

__all__ = [
    "FormulationRun",
    "RepairedSection",
    "repaired_section",
    "repaired_runs",
    "plot_section",
    "cross_track",
    "iss_bound",
    "terrain_clearance",
    "along_track_slack",
    "render_markdown",
    "render_html",
]

TITLE = "Paper formulation vs repaired (path following)"


@dataclass(frozen=True)
class FormulationRun:
    """One closed-loop run of one formulation, the numbers of the table."""

    label: str  # "paper" or "repaired"
    design: str  # design name
    formulation: str  # "paper" or "path_following"
    end_reason: str
    end_time: float  # [s], when the run ended (end_reason)
    min_clearance: float  # [m]
    d_min: float  # [m]
    time_below_d_min: float  # [s]
    completion_time: float | None  # [s]
    cross_track_bound: float | None  # [m], certified (None: no certified bound)
    bound_source: str  # which condition gave it, or why there is none
    max_cross_track_ctrl: float  # [m], control samples k >= 1
    max_cross_track_plant: float  # [m], every plant sample
    terrain: str  # pathfollow.terrain_clearance's verdict and margin, or why none applies
    premise_slack: float | None  # [m], along_track_slack (None: paper formulation)
    solve_p50: float  # [s]
    solve_p95: float
    solve_max: float
    steps: int
    statuses: dict[str, int]  # status -> control steps
    negative_slacks: str = "n/a"  # the run monitor's broken bounds ("none"; "n/a: why" where not monitored)

    @property
    def keeps_d_min(self) -> bool:
        return bool(self.min_clearance >= self.d_min)

    @property
    def within_bound(self) -> bool | None:
        b = self.cross_track_bound
        return None if b is None else bool(self.max_cross_track_ctrl <= b)


@dataclass(frozen=True)
class RepairedSection:
    disturbance: dict[str, Any]
    world: str
    runs: tuple[FormulationRun, FormulationRun]  # (paper, repaired)

    def to_json(self) -> dict[str, Any]:
        """Strict JSON: a number that is not finite (no control step to measure) becomes null."""

        def clean(v: Any) -> Any:
            return None if isinstance(v, float) and not math.isfinite(v) else v

        return {
            "disturbance": self.disturbance,
            "world": self.world,
            "runs": [
                {k: clean(v) for k, v in r.__dict__.items()}
                | {"keeps_d_min": r.keeps_d_min, "within_bound": r.within_bound}
                for r in self.runs
            ],
        }


def _legs_followed(design: Design, traj: Any) -> np.ndarray:
    """The leg followed at each control sample (``sim.monitor.legs_followed``)."""
    from ..sim.monitor import legs_followed

    return legs_followed(design, traj)


def cross_track(design: Design, traj: Any) -> tuple[float, float]:
    """(max_k>=1 |e_k| at control samples, max |e| at every plant sample) [m]."""
    from ..control.pathfollow import Legs

    legs = Legs.of(design)
    followed = _legs_followed(design, traj)
    if len(followed) == 0:
        return math.nan, math.nan
    e_ctrl = [abs(legs.errors(x, int(lg))[0]) for x, lg in zip(traj.states_ctrl, followed, strict=True)]
    # plant sample j lies in the hold of the last control sample at or before it
    k = np.clip(np.searchsorted(traj.t_ctrl, traj.t, side="right") - 1, 0, len(followed) - 1)
    e_plant = [abs(legs.errors(x, int(followed[kk]))[0]) for x, kk in zip(traj.states, k, strict=True)]
    return float(max(e_ctrl[1:], default=math.nan)), float(max(e_plant))


def along_track_slack(design: Design, traj: Any) -> float:
    """min over control samples k of the room between s_k and the along-track range that
    ``pathfollow.terrain_clearance`` assumes on the leg followed (terrain.reach: s_k >=
    -(L_l + back_l), s_k <= s_sw(l) + W, s measured from the leg's end) [m]: the run monitor's
    ``terrain_reach`` slack (``sim.monitor``); nan when the design has no switching plan."""
    from ..sim.monitor import monitor

    res = monitor(design, traj)
    return res.slack("terrain_reach").value if res.applies else math.nan


def terrain_clearance(design: Design, iss_holds: bool | None = None) -> str:
    """``pathfollow.terrain_clearance`` of a path-following design, as one line; where
    ``iss_holds`` is False, its proved claim is not established (the cross-track bound it uses
    does not hold; the leg switch, its other premise, is the check's to judge)."""
    if not design.formulation.path_following:
        return "n/a: the paper formulation has no cross-track bound to clear the chart with"
    from ..pathfollow.terrain import evaluate

    res = evaluate(design, "structural")
    m = "n/a" if res.margin is None else f"{res.margin:.2f} m"
    line = f"{res.verdict} (margin {m}, rho {res.values.get('rho', math.nan):.2f} m)"
    if res.verdict == "holds" and iss_holds is False:
        return f"not established: rests on pathfollow.iss, which does not hold (own claim {line})"
    return line


def iss_bound(design: Design) -> tuple[float | None, str]:
    """(e_bar, source) when the design's ISS condition holds (structural reading), else (None, why)."""
    if not design.formulation.path_following:
        return (
            None,
            "none: the paper formulation's Theorem 3 (ISS about x_l) cannot hold "
            "(proofs/test_proof_impossibility.py: no compact set around a waypoint is kept "
            "under held heave)",
        )
    from ..certify.aggregate import decide_alone

    res = decide_alone(design, "pathfollow.iss", "structural")  # decided as the checklist does
    if res.verdict != "holds":
        return None, f"none: pathfollow.iss is {res.verdict}"
    return float(res.values["cross_track_bound"]), "pathfollow.iss (structural): |e_k| <= e_bar, k >= 1"


def _run(label: str, design: Design, world: Any, dist: Any, options: Any) -> tuple[FormulationRun, Any]:
    from ..sim import compute_metrics, make_controller, simulate

    tr = simulate(
        design, make_controller(design, "rnmpc"), world=world, disturbance=dist, options=options, name=label
    )
    m = compute_metrics(tr, design)
    e_ctrl, e_plant = cross_track(design, tr)
    bound, source = iss_bound(design)
    st = m.solver
    counts: dict[str, int] = {}
    for s in tr.status:
        counts[s] = counts.get(s, 0) + 1
    run = FormulationRun(
        label=label,
        design=design.name,
        formulation=design.formulation.kind,
        end_reason=m.end_reason,
        end_time=float(tr.t[-1]),
        min_clearance=float(m.min_clearance),
        d_min=float(m.d_min),
        time_below_d_min=float(m.time_below_d_min),
        completion_time=m.completion_time,
        cross_track_bound=bound,
        bound_source=source,
        max_cross_track_ctrl=e_ctrl,
        max_cross_track_plant=e_plant,
        terrain=terrain_clearance(design, bound is not None),
        premise_slack=along_track_slack(design, tr) if design.formulation.path_following else None,
        negative_slacks=_negative_slacks(design, tr),
        solve_p50=float(st.solve_time_median_s) if st else float(m.solve_median),
        solve_p95=float(st.solve_time_p95_s) if st else float(m.solve_p95),
        solve_max=float(st.solve_time_max_s) if st else float(m.solve_max),
        steps=int(m.steps),
        statuses=counts,
    )
    return run, tr


def _negative_slacks(design: Design, traj: Any) -> str:
    from ..sim.monitor import monitor

    res = monitor(design, traj)
    if not res.applies:
        return f"n/a: {res.reason}"
    neg = res.negative
    if not neg:
        return "none"
    return "; ".join(f"{s.name} {s.value:+.4g} {s.unit} at t = {s.t:.1f} s" for s in neg)


def repaired_section(
    paper: Design, repaired: Design, *, disturbance: Any = None, options: Any = None
) -> RepairedSection:
    """Both formulations in closed loop on ``paper``'s world under ``disturbance`` (default: the
    constant heave +w_bar of ``paper``), one :class:`FormulationRun` each."""
    return repaired_runs(paper, repaired, disturbance=disturbance, options=options)[0]


def repaired_runs(
    paper: Design, repaired: Design, *, disturbance: Any = None, options: Any = None
) -> tuple[RepairedSection, tuple[Any, Any], Any]:
    """:func:`repaired_section` with the two trajectories (named "paper" and "repaired") and the
    world they ran in, for the section's figure."""
    from ..errors import DesignError
    from ..sim.disturbance import make_disturbance
    from ..sim.world import make_world

    if not repaired.formulation.path_following:
        raise DesignError(f"--repaired: {repaired.name} is not a path-following design ([formulation] kind)")
    world = make_world(paper)
    dist = (
        disturbance
        if disturbance is not None
        else make_disturbance(paper, kind="constant", amplitude=paper.limits.heave_max)
    )
    (p, tp), (r, tr) = (
        _run("paper", paper, world, dist, options),
        _run("repaired", repaired, world, dist, options),
    )
    return RepairedSection(dist.describe(), world.name, (p, r)), (tp, tr), world


#: the section's figure, written by the report (``report --repaired``)
FIGURE = "figures/repaired.png"
FIGURE_CAPTION = (
    "paper formulation vs repaired design under the same heave: the whole mission (equal axes) and a "
    "zoom (equal axes) on each run's closest approach; clearance against d_min; pitch against "
    "+-theta_bar; the inputs u and q against their bounds (u_under per design); the heave w(t) "
    "against +-w_bar; each controller call's solve time against dt"
)


def plot_section(
    paper: Design, repaired: Design, trajectories: tuple[Any, Any], world: Any, path: Any
) -> Any:
    """The section's figure (:func:`.plots.plot_runs` of both runs, each design's surge floor)."""
    from .plots import plot_runs

    return plot_runs(
        list(trajectories),
        world,
        path,
        d_min=paper.mpc.safe_distance,
        pitch_bound=paper.limits.pitch_max,
        arrival_radius=paper.mission.arrival_radius,
        limits=paper.limits,
        run_limits=(paper.limits, repaired.limits),
        dt=paper.mpc.dt,
        title="paper vs repaired under held heave",
    )


# --------------------------------------------------------------------------- rendering only


def _rows(sec: RepairedSection) -> list[tuple[str, str, str]]:
    def num(v: float | None, unit: str, nd: int = 2) -> str:
        return "n/a" if v is None or not math.isfinite(v) else f"{v:.{nd}f} {unit}".strip()

    p, r = sec.runs
    rows = [
        ("formulation", p.formulation, r.formulation),
        ("end of run", *(f"{x.end_reason} at {x.end_time:.1f} s" for x in (p, r))),
        ("min clearance (d_min)", *(f"{num(x.min_clearance, 'm')} ({x.d_min:g} m)" for x in (p, r))),
        ("keeps d_min", *("yes" if x.keeps_d_min else "no" for x in (p, r))),
        ("time below d_min", *(num(x.time_below_d_min, "s", 1) for x in (p, r))),
        ("completion time", *(num(x.completion_time, "s", 1) for x in (p, r))),
        ("cross-track bound (certified)", *(num(x.cross_track_bound, "m") for x in (p, r))),
        ("max cross-track, control samples", *(num(x.max_cross_track_ctrl, "m") for x in (p, r))),
        ("max cross-track, plant samples", *(num(x.max_cross_track_plant, "m") for x in (p, r))),
        (
            "max cross-track within the bound",
            *("n/a" if x.within_bound is None else "yes" if x.within_bound else "no" for x in (p, r)),
        ),
        ("terrain clearance (certified)", p.terrain, r.terrain),
        ("along-track premise slack (measured)", *(num(x.premise_slack, "m") for x in (p, r))),
        ("run monitor: negative slacks", p.negative_slacks, r.negative_slacks),
        (
            "solve time p50 / p95 / max",
            *(
                f"{x.solve_p50 * 1e3:.1f} / {x.solve_p95 * 1e3:.1f} / {x.solve_max * 1e3:.1f} ms"
                for x in (p, r)
            ),
        ),
        ("steps by status", *(", ".join(f"{k} {v}" for k, v in sorted(x.statuses.items())) for x in (p, r))),
    ]
    return [(a, b, c) for a, b, c in rows]


def _intro(sec: RepairedSection) -> str:
    d = sec.disturbance
    p, r = sec.runs
    return (
        f"World {sec.world}, heave {d.get('kind')} amplitude {d.get('amplitude')} m/s "
        f"(peak {d.get('peak')}). Paper design {p.design}, repaired design {r.design}. "
        f"Cross-track bound: paper {p.bound_source}; repaired {r.bound_source}. The certified bound "
        "speaks of runs whose corridor OCP stays feasible; with the terrain clearance it keeps d_min: "
        "every position the legs let the vehicle take, and every prediction, is rho from the charted "
        "solid (its along-track range follows from pathfollow.progress; its slack is measured "
        "here). An obstacle that blocks the corridor "
        "forces rejoin, shifted-plan and safe-command steps (counted below), which the bound does not "
        "cover."
    )


def render_markdown(sec: RepairedSection, figure: str | None = None) -> str:
    """The section; ``figure``: the path of its figure relative to the report, if written."""
    out = [f"\n## {TITLE}\n", _intro(sec) + "\n", "| | paper | repaired |", "|---|---|---|"]
    out += ["| " + " | ".join(c.replace("|", "\\|") for c in row) + " |" for row in _rows(sec)]
    if figure:
        out += ["", f"![{FIGURE_CAPTION}]({figure})", "", f"*{FIGURE_CAPTION}*"]
    return "\n".join(out) + "\n"


def render_html(sec: RepairedSection, png: bytes | None = None) -> str:
    """The section; ``png``: its figure, embedded."""
    e = html.escape
    red = ' class="negative-slack" style="color:var(--fails,#cf222e);font-weight:600"'

    def cell(v: str, label: str) -> str:
        broken = label.startswith("run monitor") and v != "none" and not v.startswith("n/a")
        return f"<td{red if broken else ''}>{e(v)}</td>"

    body = "".join(f"<tr><th>{e(a)}</th>{cell(b, a)}{cell(c, a)}</tr>" for a, b, c in _rows(sec))
    fig = ""
    if png:
        import base64

        src = "data:image/png;base64," + base64.b64encode(png).decode("ascii")
        cap = e(FIGURE_CAPTION)
        fig = f'<figure><img src="{src}" alt="{cap}"><figcaption>{cap}</figcaption></figure>'

    return (
        f'<section id="repaired"><h2>{e(TITLE)}</h2><p>{e(_intro(sec))}</p>'
        f'<div style="overflow-x:auto"><table><thead><tr><th></th><th>paper</th><th>repaired</th>'
        f"</tr></thead><tbody>{body}</tbody></table></div>{fig}</section>"
    )
