"""Plots of closed-loop runs (rendering only: every number comes from a Trajectory and a World).

:func:`plot_runs` draws one or more trajectories over the world's section (z down, equal axes so
circles are circles, waypoints with their arrival circles to scale, the obstacle circles the
first run's controller used at a few samples, each kind with a legend entry), the clearance
against d_min, and the pitch against theta_bar.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.patches import Circle as CirclePatch  # noqa: E402
from matplotlib.patches import Patch, Polygon  # noqa: E402

if TYPE_CHECKING:
    from ..sim.closed_loop import Trajectory
    from ..sim.world import World

__all__ = ["plot_runs"]

_COLOURS = ("tab:blue", "tab:red", "tab:green", "tab:purple")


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
) -> Path:
    """Write a PNG with the section, clearance and pitch of ``runs``; returns the path."""
    if not runs:
        raise ValueError("plot_runs needs at least one trajectory")
    xs = np.concatenate([r.states[:, 0] for r in runs])
    zs = np.concatenate([r.states[:, 1] for r in runs])
    wps = np.array(runs[0].waypoints)
    x_lo = min(xs.min(), wps[:, 0].min()) - 100
    x_hi = max(xs.max(), wps[:, 0].max()) + 100
    z_top = min(zs.min(), wps[:, 1].min()) - 60
    m = (world.seabed_x >= x_lo) & (world.seabed_x <= x_hi)
    z_bot = max(float(world.seabed_z[m].max()) + 20, zs.max() + 60)
    # equal axes: the section's height follows its aspect ratio (within readable limits)
    aspect = float(np.clip((z_bot - z_top) / (x_hi - x_lo), 0.08, 1.0))
    fig = plt.figure(figsize=(12, 5.2 + 12 * aspect), constrained_layout=True)
    gs = fig.add_gridspec(3, 1, height_ratios=[max(0.6, 10 * aspect), 1, 1])
    ax, axc, axp = fig.add_subplot(gs[0]), fig.add_subplot(gs[1]), fig.add_subplot(gs[2])
    ax.fill_between(
        world.seabed_x[m], world.seabed_z[m], z_bot, color="sandybrown", alpha=0.8, label="seabed", lw=0
    )
    shapes: list[Patch] = [Polygon(poly, closed=True) for poly in world.polygons]
    shapes += [CirclePatch((cx, cz), r) for cx, cz, r in world.discs]
    for i, shape in enumerate(shapes):
        shape.set(color="dimgray", alpha=0.9, label="obstacles" if i == 0 else None)
        ax.add_patch(shape)
    first = runs[0]
    if first.circles.size and first.t_ctrl.size:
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
    for i, (wx, wz) in enumerate(wps):
        ax.add_patch(
            CirclePatch(
                (wx, wz),
                arrival_radius,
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
    ax.legend(loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=8)
    ax.set_title(title or f"world {first.world}")

    for i, r in enumerate(runs):
        axc.plot(r.t, r.clearance, color=_COLOURS[i % 4], lw=1.0, label=f"{r.controller} clearance")
    axc.axhline(d_min, color="k", ls="--", lw=0.8, label="d_min")
    axc.axhline(0.0, color="k", lw=0.5)
    top = max(float(np.percentile(r.clearance, 60)) for r in runs)
    axc.set_ylim(min(-5.0, min(float(r.clearance.min()) for r in runs) - 5), max(top, 3 * d_min))
    axc.set_ylabel("clearance [m]")
    axc.legend(loc="upper right", fontsize=8)

    for i, r in enumerate(runs):
        axp.plot(
            r.t, np.degrees(r.states[:, 2]), color=_COLOURS[i % 4], lw=1.0, label=f"{r.controller} pitch"
        )
    for s in (1, -1):
        axp.axhline(s * np.degrees(pitch_bound), color="k", ls="--", lw=0.8)
    axp.set_ylabel("pitch [deg]")
    axp.set_xlabel("t [s]")
    axp.legend(loc="upper right", fontsize=8)

    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out
