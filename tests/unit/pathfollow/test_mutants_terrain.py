"""Semantic mutants of pathfollow.terrain_clearance that the other tests let live.

Each test states why the mutant is wrong; each fails with it applied and passes on the real
code. Only the module's public functions are used (reach, leg_segments, clearance).
"""

from __future__ import annotations

import math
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


# --------------------------------------------------------------------------- the leg plan (lift_legs)
# mutmut's survivors in lift_legs and its ceiling: the plan is floats (only the exact check
# decides), but a wrong plan is a repair that blocks or climbs more than it needs.

PAPER_LEGS = [[1600.0, 1300.0], [2100.0, 1350.0], [3800.0, 1250.0], [4000.0, 1300.0]]
RHO, PAD = 65.86, 2.0


def _paper():  # noqa: ANN202
    return load_design(str(PRESET)).replace("mission.waypoints", PAPER_LEGS)


def _clearances(d, wps):  # noqa: ANN001, ANN202
    """The simulator's distance to the solid of points every metre along each planned leg."""
    import numpy as np

    from rnmpc_verify.sim.world import make_world

    dd = d.replace("mission.waypoints", [list(p) for p in wps])
    w = make_world(dd)
    pts = terrain.leg_points(dd)
    out = []
    for a, b in zip(pts, pts[1:], strict=False):
        t = np.linspace(0.0, 1.0, int(math.dist(a, b)) + 2)[:, None]
        out.append(float(np.min(w.clearances(np.array(a) + t * (np.array(b) - np.array(a)), 0.0))))
    return out


def test_the_lift_clears_the_solid_by_rho_plus_pad_and_no_more() -> None:
    """Mutants of the lift (its ceiling's circles, the blocked test, the ramps' start and end,
    the lift per metre): every planned leg keeps rho + pad from the charted solid (else the
    repair is blocked), and the lifted stretches and ramps touch rho + pad (the least lift that
    clears, not a guess: a mutant that lifts more makes the climb steeper than it needs)."""
    d = _paper()
    wps = terrain.lift_legs(d, RHO, 15.0, 150.0, (0.0, 0.0), pad=PAD)
    assert wps is not None
    cl = _clearances(d, wps)
    assert min(cl) >= RHO + PAD - 0.01, cl
    touching = [c for c in cl if c <= RHO + PAD + 0.01]
    assert len(touching) >= 4, cl  # the ramps and stretches over the seamount and the wreck


def test_the_reaches_move_the_ramps_ends_only() -> None:
    """Mutants of ``reaches``: the ramp up starts reaches[0] earlier and the ramp back ends
    reaches[1] later, onto the same stretch (the neighbouring legs' S_l reach that far)."""
    d = _paper()
    near = terrain.lift_legs(d, RHO, 15.0, 150.0, (0.0, 0.0), pad=PAD)
    far = terrain.lift_legs(d, RHO, 15.0, 150.0, (122.0, 152.0), pad=PAD)
    assert near is not None and far is not None and len(near) == len(far)
    (a0, b0), (a1, b1) = near[0], far[0]
    assert abs(a1 - (a0 - 122.0)) < 1e-9 and b0 == b1 == 1300.0  # the first ramp starts earlier
    assert near[1:3] == far[1:3]  # the same stretch
    assert abs(far[3][0] - (near[3][0] + 152.0)) < 1e-9  # the ramp back ends later
    cl = _clearances(d, far)
    assert min(cl) >= RHO + PAD - 0.01


def test_a_short_stretch_is_widened_to_the_least_leg() -> None:
    """Mutants of the min_leg rule: a stretch shorter than min_leg is widened by the shortfall,
    half on each side, to exactly min_leg; a lift that cannot keep min_leg from the leg's ends
    gives None."""
    d = _paper()
    base = terrain.lift_legs(d, RHO, 15.0, 150.0, (0.0, 0.0), pad=PAD)
    wide = terrain.lift_legs(d, RHO, 15.0, 250.0, (0.0, 0.0), pad=PAD)
    assert base is not None and wide is not None
    assert base[2][0] - base[1][0] < 250.0
    assert abs((wide[2][0] - wide[1][0]) - 250.0) < 1e-9
    mid = lambda w: 0.5 * (w[1][0] + w[2][0])  # noqa: E731
    assert abs(mid(wide) - mid(base)) < 1e-9 and wide[1][1] == base[1][1]
    assert terrain.lift_legs(d, RHO, 15.0, 300.0, (0.0, 0.0), pad=PAD) is None


def test_the_pad_adds_to_rho() -> None:
    """Mutant of the pad (its default, its sign): the legs keep rho + pad, and the default pad is
    1 m: with pad 0 the stretch lies 1 m deeper than with the default."""
    d = _paper()
    p0 = terrain.lift_legs(d, RHO, 15.0, 150.0, (0.0, 0.0), pad=0.0)
    p1 = terrain.lift_legs(d, RHO, 15.0, 150.0, (0.0, 0.0))
    assert p0 is not None and p1 is not None
    assert abs(p0[1][1] - p1[1][1] - 1.0) < 0.05
    assert min(_clearances(d, p1)) >= RHO + 1.0 - 0.01


def test_the_margins_are_every_legs_terms() -> None:
    """Clearance.margins() is every leg's terms in leg order (the kernel settles them all)."""
    d = _two_level_legs()
    segs = terrain.leg_segments(d, E_BAR, (None,))
    w = flat_world(depth=1450.0, discs=((800.0, 1200.0, 5.0),))
    cl = terrain.clearance(d, segs, E_BAR, w)
    assert cl.margins() == cl.leg_margins(0) + cl.leg_margins(1)
    assert len(cl.margins()) == 4
    ms = terrain.exact_margins(load_design(str(PRESET)), "structural")
    assert ms is not None and all(m.label.startswith("leg ") for m in ms)
