"""The closed-loop figure: the overview beside a zoom on each run's closest approach, the
clearance, pitch, inputs, heave and solve time against their bounds; every panel labelled and
every bound in a legend."""

from __future__ import annotations

import matplotlib.pyplot as plt
import pytest

from rnmpc_verify import load_preset
from rnmpc_verify.report import plots


@pytest.fixture(scope="module")
def figure(tmp_path_factory):
    from rnmpc_verify.control.dva import DVA
    from rnmpc_verify.sim.closed_loop import simulate
    from rnmpc_verify.sim.world import make_world

    d = load_preset().replace("mission.waypoints", [[500.0, 1300.0]])
    traj = simulate(d, DVA(d), name="dva")
    caught = []
    real_close = plt.close

    def keep(fig=None):
        caught.append(fig)
        return real_close(fig)

    plots.plt.close = keep
    try:
        path = plots.plot_runs(
            [traj, traj],
            make_world(d),
            tmp_path_factory.mktemp("fig") / "f.png",
            d_min=d.mpc.safe_distance,
            pitch_bound=d.limits.pitch_max,
            arrival_radius=d.mission.arrival_radius,
            limits=d.limits,
            dt=d.mpc.dt,
        )
    finally:
        plots.plt.close = real_close
    assert path.stat().st_size > 0
    return caught[0]


def test_every_panel_is_labelled(figure) -> None:
    for ax in figure.axes:
        assert ax.get_xlabel() and ax.get_ylabel() and ax.get_title(), ax
    assert sum("closest approach (zoom" in ax.get_title() for ax in figure.axes) == 2


def test_every_bound_is_in_a_legend(figure) -> None:
    texts = " | ".join(
        t.get_text() for ax in figure.axes if ax.get_legend() for t in ax.get_legend().get_texts()
    )
    for bound in (
        "d_min = 7 m",
        "+-theta_bar = 45 deg",
        "u_bar = 20 m/s",
        "+-q_bar = 5 deg/s",
        "+-w_bar",
        "dt = 1 s",
    ):
        assert bound in texts, bound
    assert "closest:" in texts


def test_a_run_pushed_far_out_of_the_mission_is_drawn(tmp_path) -> None:
    """A heave of 1e30 m/s (a valid design: amplitude <= 1e30) put the DVA at z = 1e26 m after
    one step; ``simulate`` then exited 3 (LinAlgError: Singular matrix) while drawing the zoom
    around its closest approach (at 1e26, cz - 150 == cz + 150). The view stops at the
    mission's reach and the files are written."""
    from rnmpc_verify.report.runs import write_run

    d = load_preset().replace("disturbance.amplitude", 1e30)
    files = write_run(d, tmp_path / "run", controller="dva")
    assert not files.completed  # the run ended in the seabed, far below
    assert all(p.stat().st_size > 0 for p in files.files)


def test_an_arrival_circle_far_wider_than_the_view_is_drawn_quickly(tmp_path) -> None:
    """arrival_radius = 1e30 (a valid design): Agg drew the 1e30 m circle for minutes (simulate
    still in savefig after 7 min of CPU). The circle is drawn at most twice the view's diagonal
    wide (a generous hang guard, not a timing)."""
    import signal

    from rnmpc_verify.report.runs import write_run

    def expired(*_):  # noqa: ANN002, ANN202
        raise AssertionError("still drawing after 120 s: a hang")

    d = load_preset().replace("mission.waypoints", [[500.0, 1300.0]]).replace("mission.arrival_radius", 1e30)
    old = signal.signal(signal.SIGALRM, expired)
    signal.alarm(120)
    try:
        files = write_run(d, tmp_path / "run", controller="dva")
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)
    assert all(p.stat().st_size > 0 for p in files.files)
