"""Semantic mutants of pathfollow.terrain_clearance that the other tests let live.

Each test states why the mutant is wrong; each fails with it applied and passes on the real
code. Only the module's public functions are used (reach, leg_segments, clearance).
"""

from __future__ import annotations

from pathlib import Path

from rnmpc_verify.design import load_design
from rnmpc_verify.kernel.margins import settle
from rnmpc_verify.pathfollow import terrain
from rnmpc_verify.sim.world import flat_world

PRESET = Path(__file__).parents[3] / "rnmpc_verify" / "presets" / "tase2024_repaired.toml"
E_BAR = 30.0


def _two_level_legs(horizon: int = 5):  # noqa: ANN202
    """Level leg 0 (0 -> 1600 m at z = 1300 m), then leg 1 climbing away (to (2600, 1100))."""
    d = load_design(str(PRESET)).replace("world.name", "flat").replace("mpc.horizon", horizon)
    d = d.replace("mission.start", [0.0, 1300.0, 0.0])
    return d.replace("mission.waypoints", [[1600.0, 1300.0], [2600.0, 1100.0]])


def test_the_forward_reach_grows_by_one_predicted_step_per_horizon_step() -> None:
    """Mutant: the forward reach loses the predictions' N u_bar dt. The nominal predictions
    of (9) run N steps of at most u_bar dt along the leg beyond the vehicle's own reach, and
    every predicted position must keep d_min too; so S_l reaches N u_bar dt further, and each
    step of horizon adds exactly u_bar dt (the vehicle's own reach does not depend on N)."""
    d = load_design(str(PRESET))
    sw = terrain.switch_points(d, "structural")
    assert sw is not None
    step = d.limits.surge_max * d.mpc.dt
    base = terrain.reach(d, E_BAR, sw)
    for extra in (1, 3):
        longer = terrain.reach(d.replace("mpc.horizon", d.mpc.horizon + extra), E_BAR, sw)
        for (b0, f0), (b1, f1) in zip(base, longer, strict=True):
            assert b1 == b0  # entering a leg does not depend on the predictions
            assert abs(f1 - f0 - extra * step) < 1e-9


def test_the_forward_reach_holds_the_whole_prediction() -> None:
    """The same mutant, as the shape of S_l: with no switching point the vehicle's own reach past
    the waypoint is the window W = (u_bar + w_bar) dt, and the predictions add N u_bar dt; the
    segment's forward end lies at least W + N u_bar dt past the waypoint (rounded up, never
    shorter, by at most a centimetre)."""
    d = _two_level_legs()
    lim, dt, n = d.limits, d.mpc.dt, d.mpc.horizon
    seg = terrain.leg_segments(d, E_BAR, (None,))[0]
    past = float(seg.b[0]) - 1600.0
    assert float(seg.b[1]) == 1300.0
    assert past >= (lim.surge_max + lim.heave_max) * dt + n * lim.surge_max * dt
    assert past < (lim.surge_max + lim.heave_max) * dt + n * lim.surge_max * dt + 1e-2


def test_a_disc_only_the_predictions_reach_blocks_the_leg() -> None:
    """The same mutant, as a verdict: a disc on leg 0's line 30 m inside rho of where its
    predictions can reach (beyond the waypoint, past the vehicle's own window but within
    N u_bar dt = 100 m) is a collision of the predicted trajectory with margin -30 m. A reach
    without the predictions ends 100 m short and proves the leg clear."""
    d = _two_level_legs()
    lim, dt, n = d.limits, d.mpc.dt, d.mpc.horizon
    fwd = (lim.surge_max + lim.heave_max) * dt + n * lim.surge_max * dt
    segs = terrain.leg_segments(d, E_BAR, (None,))
    rho = float(terrain.clearance(d, segs, E_BAR, flat_world(depth=1450.0)).rho)
    r_c = 10.0
    disc = (1600.0 + fwd + rho + r_c - 30.0, 1300.0, r_c)
    cl = terrain.clearance(d, segs, E_BAR, flat_world(depth=1450.0, discs=(disc,)))
    got, how = settle(cl.leg_margins(0))
    assert got == "fails", how
    assert abs(float(min(cl.leg_margins(0))) + 30.0) < 1e-2
