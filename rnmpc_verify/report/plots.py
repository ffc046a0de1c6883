"""Plots of closed-loop runs (rendering only: every number comes from a Trajectory and a World).

:func:`plot_runs` draws one or more trajectories over the world's section (z down, equal axes so
circles are circles, waypoints with their arrival circles to scale, the obstacle circles the
first run's controller used at a few samples, each kind with a legend entry), a zoomed section
around each run's closest approach, the clearance against d_min, the pitch against theta_bar,
the inputs and the heave against their bounds, and the solve time against dt.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.patches import Circle as CirclePatch  # noqa: E402
from matplotlib.patches import Patch, Polygon  # noqa: E402
from matplotlib.transforms import offset_copy  # noqa: E402

if TYPE_CHECKING:
    from matplotlib.axes import Axes

    from ..design import Limits
    from ..sim.closed_loop import Trajectory
    from ..sim.world import World

__all__ = ["plot_runs", "plot_design_runs"]

_COLOURS = ("tab:blue", "tab:red", "tab:green", "tab:purple")


def plot_design_runs(
    design: Any, runs: Sequence[Trajectory], world: World, path: str | Path, title: str
) -> Path:
    """:func:`plot_runs` with every bound drawn from ``design`` (d_min, pitch, arrival radius,
    input limits, dt)."""
    return plot_runs(
        runs,
        world,
        path,
        d_min=design.mpc.safe_distance,
        pitch_bound=design.limits.pitch_max,
        arrival_radius=design.mission.arrival_radius,
        limits=design.limits,
        dt=design.mpc.dt,
        title=title,
    )


def _within(v: Any, span: np.ndarray, reach: float) -> Any:
    """``v`` clipped to ``reach`` beyond ``span``'s range (NaN drawn at its middle)."""
    return np.clip(np.nan_to_num(v, nan=span.mean()), span.min() - reach, span.max() + reach)


def plot_runs(
    runs: Sequence[Trajectory],
    world: World,
    path: str | Path,
    *,
    d_min: float,
    pitch_bound: float,
    arrival_radius: float,
    title: str | None = None,
    circle_samples: int = 12,
    limits: Limits | None = None,
    dt: float | None = None,
    run_limits: Sequence[Limits] | None = None,
) -> Path:
    """Write a PNG of ``runs``; returns the path.

    Panels: the section (equal axes) over the whole mission; beside it, per run (up to two), a
    zoomed section (equal axes) around its closest approach; the clearance against d_min and the
    pitch against +-theta_bar; with ``limits``, the inputs u and q against their bounds and the
    heave w(t) against +-w_bar; with ``dt``, each controller call's solve time against dt (a
    wall-clock measurement). Every panel has axis labels and every bound a legend entry.
    ``run_limits`` (one per run, runs of different designs): each design's surge floor u_under is
    drawn, naming the runs it bounds.
    """
    if not runs:
        raise ValueError("plot_runs needs at least one trajectory")
    wps = np.array(runs[0].waypoints)
    # the view reaches at most `reach` beyond the mission: a run pushed out of it (a heave of
    # 1e30 m/s put the vehicle at z = 1e26 m after one step) is drawn to the view's edge; at
    # such coordinates cz - 150 == cz + 150 in floats and matplotlib's transform was singular
    mx = np.append(wps[:, 0], runs[0].states[0, 0])
    mz = np.append(wps[:, 1], runs[0].states[0, 1])
    reach = max(float(np.ptp(mx)), float(np.ptp(mz)), 1000.0)
    xs = _within(np.concatenate([r.states[:, 0] for r in runs]), mx, reach)
    zs = _within(np.concatenate([r.states[:, 1] for r in runs]), mz, reach)
    x_lo = min(xs.min(), wps[:, 0].min()) - 100
    x_hi = max(xs.max(), wps[:, 0].max()) + 100
    z_top = min(zs.min(), wps[:, 1].min()) - 60
    m = (world.seabed_x >= x_lo) & (world.seabed_x <= x_hi)
    z_bot = max(float(world.seabed_z[m].max()) + 20, zs.max() + 60)
    # equal axes: the section's height follows its aspect ratio (within readable limits)
    aspect = float(np.clip((z_bot - z_top) / (x_hi - x_lo), 0.08, 1.0))
    extra = (limits is not None) + (limits is not None or dt is not None)
    heights = [max(0.6, 10 * aspect), 2.2, 1, 1] + [1.1] * extra
    fig = plt.figure(figsize=(12, 7.4 + 12 * aspect + 2.3 * extra), constrained_layout=True)
    gs = fig.add_gridspec(len(heights), 2, height_ratios=heights)
    ax = fig.add_subplot(gs[0, :])
    first = runs[0]
    _section(ax, runs, world, wps, arrival_radius, circle_samples, (x_lo, x_hi, z_bot, z_top))
    # the legend under the section, in columns: beside it, its nine entries made the row as tall
    # as the legend, and the 13:1 strip floated in white space
    below = offset_copy(ax.transAxes, fig=fig, y=-30, units="points")  # under the x label
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, 0.0), bbox_transform=below, ncol=5, fontsize=8)
    ax.set_title((title or f"world {first.world}") + ": the whole mission (equal axes)")

    for i, r in enumerate(runs[:2]):
        axz = fig.add_subplot(gs[1, i] if len(runs) > 1 else gs[1, :])
        k = int(np.argmin(r.clearance))
        cx, cz = float(_within(r.states[k, 0], mx, reach)), float(_within(r.states[k, 1], mz, reach))
        half = 150.0
        _section(
            axz, runs, world, wps, arrival_radius, 0, (cx - half, cx + half, cz + half / 2, cz - half / 2)
        )
        (mark,) = axz.plot(
            [cx],
            [cz],
            "o",
            mfc="none",
            mec=_COLOURS[i % 4],
            ms=9,
            label=f"{r.controller} closest: {float(r.clearance[k]):.2f} m at t = {float(r.t[k]):.0f} s",
        )
        axz.legend(handles=[mark], loc="lower left", fontsize=7)  # the overview's legend names the rest
        axz.set_title(f"{r.controller}: closest approach (zoom, equal axes)", fontsize=9)

    axc = fig.add_subplot(gs[2, :])
    for i, r in enumerate(runs):
        axc.plot(r.t, r.clearance, color=_COLOURS[i % 4], lw=1.0, label=f"{r.controller} clearance")
    axc.axhline(d_min, color="k", ls="--", lw=0.8, label=f"d_min = {d_min:g} m")
    axc.axhline(0.0, color="k", lw=0.5, label="0 (collision)")
    top = max(float(np.percentile(r.clearance, 60)) for r in runs)
    axc.set_ylim(min(-5.0, min(float(r.clearance.min()) for r in runs) - 5), max(top, 3 * d_min))
    axc.set_ylabel("clearance [m]")
    axc.set_xlabel("t [s]")
    axc.set_title("clearance of the collision disc against d_min", fontsize=9)
    axc.legend(loc="upper right", fontsize=8)

    axp = fig.add_subplot(gs[3, :])
    for i, r in enumerate(runs):
        axp.plot(
            r.t, np.degrees(r.states[:, 2]), color=_COLOURS[i % 4], lw=1.0, label=f"{r.controller} pitch"
        )
    _bounds(axp, np.degrees(pitch_bound), f"+-theta_bar = {np.degrees(pitch_bound):g} deg")
    axp.set_ylabel("pitch [deg]")
    axp.set_xlabel("t [s]")
    axp.set_title("pitch against its bound", fontsize=9)
    axp.legend(loc="upper right", fontsize=8)

    row = 4
    if limits is not None:
        axu, axq = fig.add_subplot(gs[row, 0]), fig.add_subplot(gs[row, 1])
        for i, r in enumerate(runs):
            axu.step(
                r.t_ctrl,
                r.inputs[:, 0],
                where="post",
                color=_COLOURS[i % 4],
                lw=0.9,
                label=f"{r.controller} u",
            )
            axq.step(
                r.t_ctrl,
                np.degrees(r.inputs[:, 1]),
                where="post",
                color=_COLOURS[i % 4],
                lw=0.9,
                label=f"{r.controller} q",
            )
        axu.axhline(limits.surge_max, color="k", ls="--", lw=0.8, label=f"u_bar = {limits.surge_max:g} m/s")
        floors: dict[float, list[str]] = {}
        for r, lim in zip(runs, run_limits or [limits] * len(runs), strict=True):
            floors.setdefault(float(lim.surge_min), []).append(r.controller)
        for j, (floor, who) in enumerate(sorted(floors.items())):
            named = f" ({', '.join(who)})" if len(floors) > 1 else ""
            axu.axhline(
                floor, color="k", ls=(":", "-.")[j % 2], lw=0.8, label=f"u_under = {floor:g} m/s{named}"
            )
        qb = float(np.degrees(limits.pitch_rate_max))
        _bounds(axq, qb, f"+-q_bar = {qb:g} deg/s")
        for a, lab, what in (
            (axu, "surge u [m/s]", "surge input"),
            (axq, "pitch rate q [deg/s]", "pitch-rate input"),
        ):
            a.set_xlabel("t [s]")
            a.set_ylabel(lab)
            a.set_title(f"{what} against its bounds", fontsize=9)
            a.legend(loc="best", fontsize=7, framealpha=0.85)  # a fixed corner hid the data
        row += 1
    if limits is not None or dt is not None:
        if limits is not None:
            axw = fig.add_subplot(gs[row, 0])
            for i, r in enumerate(runs):
                axw.plot(r.t, r.disturbance, color=_COLOURS[i % 4], lw=0.8, label=f"{r.controller} w(t)")
            _bounds(axw, limits.heave_max, f"+-w_bar = {limits.heave_max:g} m/s")
            axw.set_xlabel("t [s]")
            axw.set_ylabel("heave w [m/s]")
            axw.set_title("heave disturbance against w_bar (Assumption 1)", fontsize=9)
            axw.legend(loc="best", fontsize=7, framealpha=0.85)  # a fixed corner hid the data
        if dt is not None:
            axs = fig.add_subplot(gs[row, 1] if limits is not None else gs[row, :])
            for i, r in enumerate(runs):
                if r.solve_time.size:
                    axs.plot(
                        r.t_ctrl,
                        r.solve_time,
                        ".",
                        ms=2,
                        color=_COLOURS[i % 4],
                        label=f"{r.controller} solve",
                    )
            axs.axhline(dt, color="k", ls="--", lw=0.8, label=f"dt = {dt:g} s (deadline)")
            axs.set_yscale("log")
            axs.set_xlabel("t [s]")
            axs.set_ylabel("solve time [s]")
            axs.set_title("controller wall time per call against dt (measured)", fontsize=9)
            axs.legend(loc="best", fontsize=7, framealpha=0.85)  # a fixed corner hid the data

    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def _bounds(ax: Axes, b: float, label: str) -> None:
    """+-b as two dashed lines with one legend entry."""
    ax.axhline(b, color="k", ls="--", lw=0.8, label=label)
    ax.axhline(-b, color="k", ls="--", lw=0.8)


def _section(
    ax: Axes,
    runs: Sequence[Trajectory],
    world: World,
    wps: np.ndarray,
    arrival_radius: float,
    circle_samples: int,
    box: tuple[float, float, float, float],
) -> None:
    """The x-z section inside ``box`` = (x_lo, x_hi, z_bot, z_top): seabed, obstacles, the runs,
    legs, waypoints and arrival circles; z down, equal axes."""
    x_lo, x_hi, z_bot, z_top = box
    m = (world.seabed_x >= x_lo - 50) & (world.seabed_x <= x_hi + 50)
    ax.fill_between(
        world.seabed_x[m],
        world.seabed_z[m],
        max(z_bot, float(world.seabed_z[m].max(initial=z_bot))) + 50,
        color="sandybrown",
        alpha=0.8,
        label="seabed",
        lw=0,
    )
    shapes: list[Patch] = [Polygon(poly, closed=True) for poly in world.polygons]
    shapes += [CirclePatch((cx, cz), r) for cx, cz, r in world.discs]
    for i, shape in enumerate(shapes):
        shape.set(color="dimgray", alpha=0.9, label="obstacles" if i == 0 else None)
        ax.add_patch(shape)
    first = runs[0]
    if circle_samples and first.circles.size and first.t_ctrl.size:
        ks = np.unique(first.circles[:, 0]).astype(int)
        labelled = False
        for k in ks[:: max(1, len(ks) // circle_samples)]:
            for c in first.circles_at(int(k)):
                ax.add_patch(
                    CirclePatch(
                        (c.x, c.z),
                        c.radius,
                        fill=False,
                        ec=_COLOURS[0],
                        lw=0.5,
                        alpha=0.35,
                        label=None if labelled else f"obstacle circles seen by {first.controller} (sampled)",
                    )
                )
                labelled = True
    for i, r in enumerate(runs):
        ax.plot(r.states[:, 0], r.states[:, 1], color=_COLOURS[i % 4], lw=1.4, label=r.controller)
    start = np.array(first.info.get("start", first.states[0]))[:2]
    ax.plot(*np.vstack([start, wps]).T, "k--", lw=0.7, label="legs")
    ax.plot(wps[:, 0], wps[:, 1], "k+", ms=7, label="waypoints")
    # a circle wider than twice the view's diagonal around a waypoint cannot cross the view;
    # drawn at its true radius (1e30 m) Agg rendered it for minutes
    drawn = min(arrival_radius, 2 * float(np.hypot(x_hi - x_lo, z_bot - z_top)))
    for i, (wx, wz) in enumerate(wps):
        ax.add_patch(
            CirclePatch(
                (wx, wz),
                drawn,
                fill=False,
                ec="k",
                lw=0.8,
                label=f"arrival circles (R_d = {arrival_radius:g} m)" if i == 0 else None,
            )
        )
    ax.set_xlim(x_lo, x_hi)
    ax.set_ylim(z_bot, z_top)  # z down
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("z (depth) [m]")
