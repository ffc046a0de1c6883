"""Semantic mutants of pathfollow.terrain_clearance that the other tests let live.

Each test states why the mutant is wrong; each fails with it applied and passes on the real
code. Only the module's public functions are used (reach, leg_segments, clearance).
"""

from __future__ import annotations

import math
from fractions import Fraction as F
from pathlib import Path

import pytest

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


# --------------------------------------------------------------------------- the reading (evaluate)
# mutmut's survivors in evaluate and its memo: the reading's values are what the repair
# (legs, status, nearest_solid), the report (margin_units) and the registry (blocking) read, and
# its evidence is what the check document carries; each is stated here from the public functions.

LEG_KEYS = {
    "leg",
    "from",
    "to",
    "margin",
    "nearest_solid",
    "margin_is_lower_bound",
    "reach_back",
    "reach_ahead",
    "status",
}
INEQUALITY = "dist(S_l, solid) >= e_bar + v_max dt + R + d_min, every leg"


@pytest.fixture(autouse=True)
def _fresh_clearances() -> None:
    """Each test computes its own clearances: the module remembers them per design text, and a
    mutation run forks every mutant from a process that already holds the real code's answers
    (a remembered answer would hide the mutant)."""
    getattr(terrain, "_SEEN", {}).clear()


def _expected(d):  # noqa: ANN001, ANN202
    """The reading rebuilt from the public parts: the corridor, the switching points, the reach,
    the segments and their exact clearance."""
    from rnmpc_verify.pathfollow.conditions import corridor, terminal

    e_bar = corridor(d, terminal(d).ingredients)
    sw = terrain.switch_points(d, "structural")
    assert sw is not None and math.isfinite(e_bar)
    cl = terrain.clearance(d, terrain.leg_segments(d, e_bar, sw), e_bar)
    return e_bar, sw, cl


def _assert_closed_form(res, cl, verdict: str) -> None:
    """The closed form's result: its verdict, the least leg margin (a verdict that is not
    inconclusive keeps its margin), rho + margin against rho, and rho as its derivation."""
    margin = min(cl.floats())
    assert res.verdict == verdict
    assert res.margin == margin
    assert res.evidence == {
        "kind": "closed_form",
        "inequality": INEQUALITY,
        "lhs": margin + float(cl.rho),
        "rhs": float(cl.rho),
    }
    assert res.derivation == {"rho": cl.rho}


@pytest.mark.parametrize("legs", ["flat", "repaired", "paper"])
def test_the_reading_is_what_the_repair_and_the_report_read(legs: str) -> None:
    """Mutants of the reading's values and evidence (keys, texts, the leg's ends, the lower-bound
    flag, the status thresholds, lhs = margin + rho, the margin's None, the derivation, the
    memo's key and its arguments): every field equals its definition from the public parts, and
    the status of a leg is the kernel's verdict on that leg's exact terms."""
    d = _two_level_legs() if legs == "flat" else load_design(str(PRESET))
    if legs == "paper":
        d = d.replace("mission.waypoints", PAPER_LEGS)
    e_bar, sw, cl = _expected(d)
    res = terrain.evaluate(d, "structural")
    v = res.values
    assert set(v) == {"world", "corridor", "margin_units", "rho", "legs"}
    assert v["world"] == d.world.name and v["corridor"] == e_bar
    assert v["margin_units"] == "m of clearance beyond rho"  # the report prints the margin in these
    assert v["rho"] == float(cl.rho)
    pts = terrain.leg_points(d)
    reaches = terrain.reach(d, e_bar, sw)
    assert len(v["legs"]) == len(pts) - 1 == len(reaches)
    status = {"holds": "clear", "fails": "blocked"}
    for j, leg in enumerate(v["legs"]):
        assert set(leg) == LEG_KEYS
        assert leg["leg"] == j and leg["from"] == list(pts[j]) and leg["to"] == list(pts[j + 1])
        assert leg["margin"] == cl.floats()[j]
        assert leg["nearest_solid"] == cl.where[j]
        assert leg["margin_is_lower_bound"] is (cl.where[j] is None)
        assert (leg["reach_back"], leg["reach_ahead"]) == reaches[j]
        assert leg["status"] == status[settle(cl.leg_margins(j))[0]]
    _assert_closed_form(res, cl, "fails" if legs == "paper" else "holds")


def test_two_designs_get_their_own_readings() -> None:
    """Mutants of the memo (its key, its test): the reading is remembered per design text, so a
    second design (other legs) gets its own answer, and asking again gives the same one."""
    d = load_design(str(PRESET))
    other = d.replace("mission.waypoints", PAPER_LEGS)
    a, b = terrain.evaluate(d, "structural"), terrain.evaluate(other, "structural")
    assert (a.verdict, b.verdict) == ("holds", "fails")
    assert len(a.values["legs"]) != len(b.values["legs"])
    assert terrain.evaluate(d, "structural").values == a.values


def test_an_exact_tie_leaves_every_leg_clear() -> None:
    """Mutants of the leg status (``x >= 1``, ``x > 0`` for ``x >= 0``): a clearance of exactly rho
    holds (a proved sign 0), so the leg is clear, not undecided."""
    e_bar = F(str(load_design(str(PRESET)).formulation.corridor))
    rho = e_bar + F("20") + F("8.75") + F("7")  # e_bar + u_bar dt + R + d_min (no heave here)
    z = float(F("1450") - rho)
    d = load_design(str(PRESET)).replace("world.name", "flat").replace("limits.heave_max", 0.0)
    d = d.replace("disturbance.amplitude", 0.0).replace("vehicle.collision_radius", 8.75)
    d = d.replace("mission.start", [0.0, z, 0.0]).replace("mission.waypoints", [[1600.0, z], [4000.0, z]])
    res = terrain.evaluate(d, "structural")
    assert res.verdict == "holds" and res.margin == 0.0
    assert [leg["status"] for leg in res.values["legs"]] == ["clear", "clear"]


def test_a_reach_the_loop_may_leave_is_inconclusive_with_its_reason() -> None:
    """Mutants of the inconclusive branch (its verdict, values, None margin and evidence, and the
    arrival-radius text): R_d = 95 m > |s_sw| gives an inconclusive reading that says why, with no
    margin and a closed-form evidence of kind only; R_d exactly |s_sw| switches at the window's
    edge, which the reach covers (>, not >=)."""
    d = load_design(str(PRESET)).replace("mission.arrival_radius", 95.0)
    res = terrain.evaluate(d, "structural")
    assert res.verdict == "inconclusive" and res.margin is None
    assert res.evidence == {"kind": "closed_form"}
    assert set(res.values) == {"world", "corridor", "margin_units", "blocking"}
    assert res.values["blocking"].endswith(
        "so the loop may switch legs before the certified switching window"
    )
    assert terrain.exact_margins(d, "structural") is None
    sw = terrain.switch_points(load_design(str(PRESET)), "structural")
    assert sw is not None
    edge = min(-s for s in sw if s is not None and s < 0)
    at = load_design(str(PRESET)).replace("mission.arrival_radius", edge)
    e_bar, at_sw, _ = _expected(at)
    why = terrain.unbounded(at, e_bar, at_sw)
    assert why is None or "arrival radius" not in why


def _inside(wps, x0: float, x1: float):  # noqa: ANN001, ANN202
    """The plan's points strictly between x0 and x1 (a lift's ramp and stretch ends)."""
    return [p for p in wps if x0 < p[0] < x1]


def test_a_lift_of_less_than_a_metre_is_made_too() -> None:
    """Mutant ``need > 1`` for ``need > 0``: a leg that comes within rho + pad of the solid by
    less than a metre is still blocked, so it is lifted by that much, not left as it is. Leg 0
    of the paper's legs (level at z = 1300 m over the seamount) raised by all but 0.5 m of the
    lift it needs: the lift the plan makes is then exactly 0.5 m."""
    d = _paper()
    base = terrain.lift_legs(d, RHO, 15.0, 150.0, (0.0, 0.0), pad=PAD)
    assert base is not None
    dz = (1300.0 - base[1][1]) - 0.5  # leg 0 is level at z = 1300 from x = 0
    z = 1300.0 - dz
    up = d.replace("mission.start", [0.0, z, 0.0]).replace(
        "mission.waypoints", [[1600.0, z], *PAPER_LEGS[1:]]
    )
    small = terrain.lift_legs(up, RHO, 15.0, 150.0, (0.0, 0.0), pad=PAD)
    assert small is not None
    lifts = [z - p[1] for p in _inside(small, 0.0, 1600.0)]
    assert lifts and abs(max(lifts) - 0.5) < 1e-6, lifts


def test_a_stretch_short_by_less_than_a_metre_is_widened_too() -> None:
    """Mutant ``short > 1`` for ``short > 0``: a stretch shorter than min_leg by half a metre is
    widened to exactly min_leg."""
    d = _paper()
    free = terrain.lift_legs(d, RHO, 15.0, 1.0, (0.0, 0.0), pad=PAD)
    assert free is not None
    natural = free[2][0] - free[1][0]  # leg 0's stretch, where min_leg = 1 m asks for nothing
    assert natural > 1.0
    wide = terrain.lift_legs(d, RHO, 15.0, natural + 0.5, (0.0, 0.0), pad=PAD)
    assert wide is not None
    assert abs((wide[2][0] - wide[1][0]) - (natural + 0.5)) < 1e-9


def test_a_ramp_on_a_sloped_leg_meets_it_at_the_ramp_angle() -> None:
    """Mutant ``th = +atan(slope)`` (the leg's pitch with the wrong sign, z down): the lift per
    metre of a ramp is tan(th + a) - tan(th) up and tan(th) - tan(th - a) back, so on the paper's
    climbing leg 2 (2100, 1350) -> (3800, 1250) the ramp up climbs at exactly th + 15 deg and
    the ramp back descends at th - 15 deg, or less steeply where it ends at the waypoint (the
    level legs cannot tell the sign: th = 0)."""
    d = _paper()
    wps = terrain.lift_legs(d, RHO, 15.0, 150.0, (0.0, 0.0), pad=PAD)
    assert wps is not None
    th = math.atan(100.0 / 1700.0)
    (xa, za), (xp, zp), (xq, zq), *rest = _inside(wps, 2100.0, 3800.0)
    assert abs(-math.atan2(zp - za, xp - xa) - (th + math.radians(15.0))) < 1e-9
    xb, zb = rest[0] if rest else (3800.0, 1250.0)  # a descent cut short ends at the waypoint
    back = -math.atan2(zb - zq, xb - xq)
    assert abs(back - (th - math.radians(15.0))) < 1e-9 if rest else back > th - math.radians(15.0)


def test_a_leg_inside_a_slanted_polygon_meets_the_solid() -> None:
    """Mutants of the polygon's inside test (the crossing of a slanted edge, its half-open rule
    at a vertex's depth): a short leg wholly inside a triangle with slanted sides (it meets no
    edge) lies in the solid, D = 0; legs wholly outside it, beside either slanted side or level
    with its apex, are at their positive distance to the nearest edge."""
    import numpy as np

    from rnmpc_verify.pathfollow.terrain import Segment
    from rnmpc_verify.sim.world import World

    flat = flat_world(depth=1450.0)
    tri = np.array([[0.0, 1400.0], [400.0, 1400.0], [200.0, 1000.0]])  # apex up (z down)
    world = World("tri", flat.seabed_x, flat.seabed_z, polygons=(tri,))

    def d2(a: tuple[float, float], b: tuple[float, float]) -> F:
        s = Segment(0, (F(a[0]), F(a[1])), (F(b[0]), F(b[1])), a, b)
        return terrain.clearance(load_design(str(PRESET)), [s], E_BAR, world).squared[0]

    for a, b in [
        ((60.0, 1300.0), (70.0, 1300.0)),
        ((330.0, 1300.0), (340.0, 1300.0)),
        ((195.0, 1050.0), (205.0, 1050.0)),
    ]:
        assert d2(a, b) == 0, (a, b)  # inside: 50 < x < 350 at z = 1300, 175 < x < 225 at z = 1050
    for a, b in [
        ((20.0, 1300.0), (30.0, 1300.0)),
        ((370.0, 1300.0), (380.0, 1300.0)),
        ((100.0, 1000.0), (150.0, 1000.0)),
        ((250.0, 1000.0), (300.0, 1000.0)),
    ]:
        assert d2(a, b) > 0, (a, b)  # outside, beside a side or level with the apex


# --------------------------------------------------------------------------- the summary line
# mutmut's "no tests" mutants of TerrainCondition.summary (the registry test that calls it is left
# out of the group's fast selection): the line `check` prints for the condition. It must say why
# a reading is inconclusive, and name the legs that are not clear, since a "fails" with its margin
# alone does not tell which leg the repair has to lift.


def _result(verdict: str, margin: float | None, **values: object):  # noqa: ANN202
    from rnmpc_verify.theory.common import ReadingResult

    return ReadingResult(verdict, dict(values), margin, {"kind": "closed_form"})


def test_the_summary_gives_the_blocking_reason() -> None:
    """An inconclusive reading (no reach claimed) is summarized by its reason, not by a rho and a
    margin it does not have."""
    res = _result("inconclusive", None, world="seamount", blocking="leg 0: why it is not bounded")
    assert terrain.CONDITION.summary(res) == "inconclusive: leg 0: why it is not bounded"


def test_the_summary_names_every_leg_that_is_not_clear() -> None:
    """The legs blocked or undecided are listed in leg order, the clear ones not; rho and the
    margin are printed (4 significant digits) beside the verdict."""
    legs = [{"leg": 0, "status": "blocked"}, {"leg": 1, "status": "clear"}, {"leg": 2, "status": "undecided"}]
    res = _result("fails", -12.3456, rho=65.8612, legs=legs)
    assert terrain.CONDITION.summary(res) == "fails: rho = 65.86 m, margin -12.35 m; legs [0, 2] not clear"


def test_the_summary_of_clear_legs_lists_none() -> None:
    """Every leg clear: no list of legs, and no text after the margin; a reading without legs
    (a hand-built one) is summarized the same way."""
    legs = [{"leg": 0, "status": "clear"}, {"leg": 1, "status": "clear"}]
    res = _result("holds", 3.25, rho=65.86, legs=legs)
    assert terrain.CONDITION.summary(res) == "holds: rho = 65.86 m, margin 3.25 m"
    assert terrain.CONDITION.summary(_result("holds", 1.0, rho=2.0)) == "holds: rho = 2 m, margin 1 m"


def test_the_summary_of_the_repaired_and_the_paper_legs() -> None:
    """The summaries of two real readings: the repaired legs hold with every leg clear; the
    paper's legs fail on legs 0 and 2 (the seamount and the wreck)."""
    d = load_design(str(PRESET))
    ok = terrain.CONDITION.summary(terrain.evaluate(d, "structural"))
    assert ok.startswith("holds: rho = ") and ok.endswith(" m") and "not clear" not in ok
    bad = terrain.CONDITION.summary(
        terrain.evaluate(d.replace("mission.waypoints", PAPER_LEGS), "structural")
    )
    assert bad.startswith("fails: rho = ") and bad.endswith("; legs [0, 2] not clear")


# --------------------------------------------------------------------------- the plan's ceiling
# mutmut's survivors in _ceiling, which lift_legs plans under: at every grid x the deepest z whose
# point keeps rho from every seabed vertex and every polygon point. The worlds make_world builds
# all have a 2 m grid and rho of tens of metres, where a ceiling that keeps too little room at a
# few grid points is hidden by the lift's other points; here the ceiling is compared with its
# definition on small hand-made grids (0.5 m steps, rho = 3 m, a multiple of the step).

CEIL_RHO, CEIL_DX = 3.0, 0.5


def _ceiling_reference(x, bed, polygons, rho: float):  # noqa: ANN001, ANN202
    """The definition: every seabed vertex (x_v, z_v) within rho in x (h = |x - x_v| <= rho, the
    point at exactly rho included: it keeps rho) lowers the ceiling at x to z_v - sqrt(rho^2 - h^2);
    every point of a polygon's edges (sampled every 5 mm, ends included) likewise. Vertices past
    the grid's ends do not exist (no wrap-around)."""
    import numpy as np

    c = np.full(len(x), np.inf)
    for xv, zv in zip(x, bed, strict=True):
        h = np.abs(x - xv)
        m = h <= rho
        c[m] = np.minimum(c[m], zv - np.sqrt(rho * rho - h[m] ** 2))
    for p in polygons:
        for i in range(len(p)):
            n = int(np.hypot(*(p[i] - p[i - 1])) / 0.005) + 2
            for px, pz in np.linspace(p[i - 1], p[i], n):
                h = np.abs(x - px)
                m = h <= rho
                c[m] = np.minimum(c[m], pz - np.sqrt(rho * rho - h[m] ** 2))
    return c


def test_the_ceiling_keeps_rho_from_every_seabed_vertex() -> None:
    """Mutants of the seabed circles (the offsets' count k = ceil(rho / dx), the last two offsets
    dropped, the vertex at exactly rho left out, the grid's ends wrapped around or set to NaN):
    the ceiling equals its definition at every grid x of a seabed with spikes at both ends and in
    the middle. A spike at distance exactly rho keeps the ceiling at its own depth; the last
    vertex is no neighbour of the first (np.roll wraps, the code fills the wrapped ends with inf)."""
    import numpy as np

    x = np.arange(0.0, 40.0 + 0.25, CEIL_DX)
    bed = 1000.0 + 2.0 * np.sin(0.7 * x)
    # z down: the spikes are shallower; the last one 5 m above the first, so that a wrapped
    # neighbour (the last vertex 0.5 m "left" of the first grid x) would lower the ceiling there
    bed[0], bed[40], bed[-1] = 975.0, 980.0, 970.0
    got = terrain._ceiling(x, bed, (), CEIL_RHO, CEIL_DX)
    want = _ceiling_reference(x, bed, (), CEIL_RHO)
    assert np.all(np.isfinite(got))
    assert np.array_equal(got, want), np.flatnonzero(got != want)
    assert got[40 + 6] == got[40 - 6] == 980.0  # the middle spike, exactly rho away


@pytest.mark.parametrize("shape", ["box", "thin triangle"])
def test_the_ceiling_keeps_rho_from_every_polygon_edge(shape: str) -> None:
    """Mutants of the polygon edges' sampling (the sample count from the wrong edge or vertex,
    50 points, 1.5 m or 2 m apart, the vertex before the previous as an edge's start, the point
    at exactly rho left out): the ceiling lies within 3 cm of its definition (edges sampled at
    0.5 m: a sample within 0.26 m of every edge point, 3 - sqrt(9 - 0.26^2) < 1.2 cm lower
    ceiling missed) and never deeper than 10 um past it, over a 60 m box (long edges: 120 samples)
    and a thin triangle (a 60 m edge next to a 1 m one). The box's side is exactly rho from a grid
    x: the ceiling there is the box's top."""
    import numpy as np

    x = np.arange(0.0, 80.0 + 0.25, CEIL_DX)
    bed = np.full_like(x, 2000.0)  # far below: the polygon decides the ceiling near it
    if shape == "box":
        poly = np.array([[10.0, 900.0], [70.0, 900.0], [70.0, 950.0], [10.0, 950.0]])
    else:
        poly = np.array([[10.0, 900.0], [70.0, 900.0], [70.0, 901.0]])
    got = terrain._ceiling(x, bed, (poly,), CEIL_RHO, CEIL_DX)
    want = _ceiling_reference(x, bed, (poly,), CEIL_RHO)
    assert np.all(got >= want - 1e-5), np.flatnonzero(got < want - 1e-5)
    assert np.all(got <= want + 0.03), float(np.max(got - want))
    assert got[14] == 900.0 and got[146] == 900.0  # x = 7 and 73: the sides exactly rho away


# --------------------------------------------------------------------------- the plan's bounds
# mutmut's survivors in lift_legs that change its answer only where a float lands exactly on a
# bound (a grid x on a leg's end, need = 0, a ramp or stretch end exactly min_leg from a
# waypoint). Each bound is the docstring's: "within rho + pad" blocks (a leg exactly rho + pad
# away keeps it), a leg's ends are its points, and "within min_leg" is strictly closer.


def _flat(start: list[float], wps: list[list[float]]):  # noqa: ANN001, ANN202
    d = load_design(str(PRESET)).replace("world.name", "flat")  # seabed at 1450 m, grid x = 0, 2, 4, ...
    return d.replace("mission.start", [*start, 0.0]).replace("mission.waypoints", wps)


FLAT_CEILING = 1450.0 - (RHO + PAD)  # the flat world's ceiling at every grid x (h = 0 decides)


def test_a_leg_exactly_rho_plus_pad_above_the_seabed_is_not_lifted() -> None:
    """Mutant ``need >= 0``: a level leg at exactly the ceiling keeps rho + pad (a keep-out is
    >=, as in the exact check), so the plan is the legs themselves, not a lift of 0 m (which
    starts at the leg's start: no plan)."""
    z = FLAT_CEILING
    d = _flat([0.0, z], [[1600.0, z], [4000.0, z]])
    assert terrain.lift_legs(d, RHO, 15.0, 150.0, (0.0, 0.0), pad=PAD) == [(1600.0, z), (4000.0, z)]


def test_a_leg_blocked_only_at_its_start_or_its_end_has_no_plan() -> None:
    """Mutants ``x > x0`` and ``x < x1``: a leg's ends are points of the leg. A first leg that
    starts 0.5 m too deep at a grid x and climbs away at once (every other grid x clear), or a
    last leg that ends so, is blocked where no ramp can lift it (the ramp would start before the
    leg's start, or end after its end): no plan, not the legs unlifted."""
    deep = FLAT_CEILING + 0.5
    first = _flat([100.0, deep], [[300.0, deep - 160.0], [2000.0, deep - 160.0]])
    last = _flat([100.0, deep - 160.0], [[1800.0, deep - 160.0], [2000.0, deep]])
    for d in (first, last):
        assert terrain.lift_legs(d, RHO, 15.0, 150.0, (0.0, 0.0), pad=PAD) is None


def _one_leg(x1: float, x0: float = 0.0):  # noqa: ANN202
    """The paper's leg 0 (level at z = 1300 m over the seamount), from x0 to x1 only."""
    d = _paper().replace("mission.start", [x0, 1300.0, 0.0])
    return d.replace("mission.waypoints", [[x1, 1300.0]])


def test_a_lift_exactly_min_leg_from_a_waypoint_is_planned() -> None:
    """Mutants of the min_leg bounds (``<`` for ``<=``: the ramp's start exactly min_leg after the
    leg's start, the stretch's end exactly min_leg before the leg's end, the ramp back ending
    exactly at the waypoint, or exactly min_leg before it): each is not *within* min_leg, so the
    plan is made; where the ramp back ends exactly min_leg before the waypoint it gets its own
    point there (the last stretch at the leg's depth is then exactly min_leg long). The leg's end
    is moved onto the bound; the lift over the seamount does not depend on it."""
    p = terrain.lift_legs(_paper(), RHO, 15.0, 150.0, (0.0, 0.0), pad=PAD)
    assert p is not None
    (xa, _), _, _, (xb, _) = p[:4]
    x0 = xa - 150.0
    assert x0 + 150.0 == xa  # the tie is exact in floats
    at_start = terrain.lift_legs(
        _paper().replace("mission.start", [x0, 1300.0, 0.0]), RHO, 15.0, 150.0, (0.0, 0.0), pad=PAD
    )
    assert at_start is not None and at_start[:4] == p[:4]
    x1 = xb + 150.0
    assert x1 - 150.0 == xb
    at_end = terrain.lift_legs(_one_leg(x1), RHO, 15.0, 150.0, (0.0, 0.0), pad=PAD)
    assert at_end == [*p[:4], (x1, 1300.0)]  # (xb, 1300) kept: the ramp back ends before the waypoint
    on_end = terrain.lift_legs(_one_leg(xb), RHO, 15.0, 150.0, (0.0, 0.0), pad=PAD)
    assert on_end == [*p[:3], (xb, 1300.0)]  # the ramp back ends at the waypoint itself
    steep = terrain.lift_legs(_paper(), RHO, 45.0, 150.0, (0.0, 0.0), pad=PAD)
    assert steep is not None
    xq = steep[2][0]
    assert xq + 150.0 >= steep[3][0]  # the ramp back (106 m at 45 deg) is shorter than min_leg
    stretch_end = terrain.lift_legs(_one_leg(xq + 150.0), RHO, 45.0, 150.0, (0.0, 0.0), pad=PAD)
    assert stretch_end == [*steep[:3], (xq + 150.0, 1300.0)]


def test_a_stretch_that_ends_within_min_leg_of_the_waypoint_has_no_plan() -> None:
    """Mutant ``xq - min_leg <= x1``: the stretch at the lift's height must end min_leg before the
    leg's end (else the last piece, the ramp back, is shorter than min_leg). At 45 deg the ramp
    back is 106 m long; a leg that ends where that ramp ends leaves 106 m < 150 m: no plan."""
    steep = terrain.lift_legs(_paper(), RHO, 45.0, 150.0, (0.0, 0.0), pad=PAD)
    assert steep is not None
    xq, xb = steep[2][0], steep[3][0]
    assert xb - xq < 150.0
    assert terrain.lift_legs(_one_leg(xb), RHO, 45.0, 150.0, (0.0, 0.0), pad=PAD) is None


# --------------------------------------------------------------------------- the reach's premises
# mutmut's survivors in unbounded: where no reach is claimed.


def test_a_switching_point_after_its_waypoint_counts_as_none() -> None:
    """Mutant ``min(1.0, s)`` for ``min(0.0, s)``: s_sw <= 0 by definition (a switch is never
    claimed past the waypoint, where the leg ends); a planned s = 5 m is read as s_sw = 0, so the
    preset's R_d = 5 m exceeds |s_sw| = 0 m, and the reason says so (not |s_sw| = 1 m)."""
    d = load_design(str(PRESET))
    sw = terrain.switch_points(d, "structural")
    assert sw is not None and d.mission.arrival_radius == 5.0
    why = terrain.unbounded(d, E_BAR, (5.0, *sw[1:]))
    assert why is not None and why.startswith("leg 0: the arrival radius R_d = 5 m exceeds |s_sw| = 0 m")


def test_a_last_leg_exactly_as_long_as_its_entry_reach_is_not_bounded() -> None:
    """Mutant ``length >= back + |s_sw|`` for ``length > ...``: a leg no longer than its entry
    reach (here exactly as long, in floats) may be entered at its end, where the rule may skip
    it: no reach is claimed. A leg a metre longer is bounded."""
    d = load_design(str(PRESET))
    wps = [list(p) for p in d.mission.waypoints]
    sw = (*(-20.0 for _ in wps[:-1]), -20.0)
    x, z = wps[-1]
    back = terrain.reach(d.replace("mission.waypoints", [*wps, [x + 500.0, z]]), E_BAR, sw)[-1][0]
    assert (x + back) - x == back  # the leg's length is exactly its entry reach
    tie = d.replace("mission.waypoints", [*wps, [x + back, z]])
    assert terrain.reach(tie, E_BAR, sw)[-1][0] == back
    why = terrain.unbounded(tie, E_BAR, sw)
    assert why is not None and why.startswith(f"leg {len(wps)} ") and "skip" in why, why
    assert terrain.unbounded(d.replace("mission.waypoints", [*wps, [x + back + 1.0, z]]), E_BAR, sw) is None


def test_no_leg_switch_plan_is_inconclusive_with_its_reason() -> None:
    """Mutants of the first inconclusive branch (its reason's key and text, the verdict, the
    values, the None margin, the evidence): a corridor of 3 m is empty once tightened (r_2 =
    5.75 m), so the leg switch plans no switching points and nothing bounds the positions; the
    reading is inconclusive, says why, claims no margin and gives no exact terms."""
    d = load_design(str(PRESET)).replace("formulation.corridor", 3.0)
    assert terrain.switch_points(d, "structural") is None
    res = terrain.evaluate(d, "structural")
    assert res.verdict == "inconclusive" and res.margin is None
    assert res.values == {
        "world": d.world.name,
        "corridor": 3.0,
        "margin_units": "m of clearance beyond rho",
        "blocking": "no corridor, terminal set or leg switch to bound the positions by",
    }
    assert res.evidence == {"kind": "closed_form"}
    assert terrain.exact_margins(d, "structural") is None


# --------------------------------------------------------------------------- the solid's extent
# mutmut's survivors in _in_solid: a segment that meets no boundary is in the solid or not by one
# point. Beyond the grid the simulator's seabed is level at its end depths (np.interp clamps), not
# the first or last edge extended; the flat world cannot tell the two apart, a sloped one can.


def test_a_segment_under_the_level_seabed_past_the_grid_is_in_the_solid() -> None:
    """Mutants of the grid-end tests of _in_solid: a seabed whose first and last edges climb
    (z down) towards the middle; a segment wholly past either end of the grid, 20 m below the
    level seabed there (and above where the end edge, extended, would be) meets no boundary and
    lies in the solid: D = 0. 20 m above the level seabed it is 20 m clear."""
    import numpy as np

    from rnmpc_verify.sim.world import World

    world = World("slopes", np.array([0.0, 100.0, 200.0, 300.0]), np.array([1400.0, 1300.0, 1300.0, 1400.0]))

    def d2(x0: float, x1: float, z: float) -> F:
        s = terrain.Segment(0, (F(x0), F(z)), (F(x1), F(z)), (x0, z), (x1, z))
        return terrain.clearance(load_design(str(PRESET)), [s], E_BAR, world).squared[0]

    assert d2(-100.0, -60.0, 1420.0) == 0  # before the grid: the extended edge is at 1500..1460
    assert d2(360.0, 400.0, 1420.0) == 0  # after it: likewise
    assert d2(-100.0, -60.0, 1380.0) == 20**2
    assert d2(360.0, 400.0, 1380.0) == 20**2


def test_a_design_without_a_corridor_reads_the_derived_one() -> None:
    """Mutant ``corridor(design, None)``: a design that sets no corridor has e_bar derived from
    its terminal set (the smallest corridor that holds T in X_{N-1}); the reach and rho are built
    on that e_bar, not on NaN (which would bound nothing)."""
    from rnmpc_verify.pathfollow.conditions import corridor, terminal

    d = load_design(str(PRESET)).replace("formulation.corridor", None)
    e_bar = corridor(d, terminal(d).ingredients)
    assert math.isfinite(e_bar) and e_bar > 0
    res = terrain.evaluate(d, "structural")
    assert res.values["corridor"] == e_bar and res.verdict == "holds"
    assert all(leg["status"] == "clear" for leg in res.values["legs"])


def test_a_segment_under_the_seabed_in_its_first_or_last_interval_is_in_the_solid() -> None:
    """Mutants of the interval _in_solid interpolates in (the first interval's index raised to 1,
    the last's lowered to len - 3): the seabed under a point between two grid x is the edge
    between them. A seabed whose first and last edges climb (z down) towards the ends and is level
    between; a short segment 20 m under the seabed in the first or the last interval (above where
    the level edge next to it would put the seabed) lies in the solid, D = 0; 20 m above it, clear."""
    import numpy as np

    from rnmpc_verify.sim.world import World

    world = World("ends", np.array([0.0, 100.0, 200.0, 300.0]), np.array([1200.0, 1300.0, 1300.0, 1200.0]))

    def d2(x0: float, z0: float) -> F:
        a, b = (x0, z0), (x0 + 2.0, z0 + 2.0)  # parallel to the first edge
        if x0 > 150.0:
            b = (x0 + 2.0, z0 - 2.0)  # parallel to the last edge
        s = terrain.Segment(0, (F(a[0]), F(a[1])), (F(b[0]), F(b[1])), a, b)
        return terrain.clearance(load_design(str(PRESET)), [s], E_BAR, world).squared[0]

    assert d2(50.0, 1270.0) == 0  # the seabed at x = 50 is at 1250
    assert d2(248.0, 1272.0) == 0  # and at x = 248, 1252
    assert d2(50.0, 1230.0) == 200  # (20 / sqrt 2)^2: the edge's distance
    assert d2(248.0, 1232.0) == 200


def test_a_polygon_vertex_near_a_segment_is_at_its_distance_not_met() -> None:
    """Mutant ``d4 == 1`` for ``d4 == 0`` (the collinear-end test of the segments' meeting): a
    segment meets an edge at the edge's end only where that end is collinear with it (cross
    product 0) and on it. A triangle's vertex inside the segment's bounding box with cross product
    exactly 1 lies 1/sqrt(32) m off the segment (0, 1000) -> (4, 1004): D^2 = 1/32, not 0."""
    import numpy as np

    from rnmpc_verify.sim.world import World

    flat = flat_world(depth=1450.0)
    tri = np.array([[2.0, 1002.25], [2.0, 1010.0], [3.0, 1010.0]])  # below the segment's line (z down)
    world = World("vertex", flat.seabed_x, flat.seabed_z, polygons=(tri,))
    s = terrain.Segment(0, (F(0), F(1000)), (F(4), F(1004)), (0.0, 1000.0), (4.0, 1004.0))
    cl = terrain.clearance(load_design(str(PRESET)), [s], E_BAR, world)
    assert cl.squared[0] == F(1, 32)
    assert cl.where[0] == (2.0, 1002.25)


@pytest.mark.parametrize("clockwise", [False, True])
def test_a_segment_that_crosses_an_edge_near_its_end_meets_it(clockwise: bool) -> None:
    """Mutants of the proper-crossing test (a sign compared with 1 instead of 0): two segments
    cross where each one's ends lie strictly on either side of the other's line, however close to
    it (cross products of 0.5 m^2 here). A segment from above a 2 m box (outside: the start is no
    point of the solid) down into it, its start or its end 0.25 m from the box's top, or passing
    0.25 m from the top edge's start or end, meets the box: D = 0 (its start's distance, 1/16 m^2,
    would be a clearance through the solid). Both orientations of the box's vertices."""
    import numpy as np

    from rnmpc_verify.sim.world import World

    flat = flat_world(depth=1450.0)
    box = np.array([[100.0, 1000.0], [102.0, 1000.0], [102.0, 1002.0], [100.0, 1002.0]])
    world = World("box", flat.seabed_x, flat.seabed_z, polygons=(box[::-1] if clockwise else box,))
    for a, b in [
        ((101.0, 999.75), (101.0, 1001.0)),  # the start 0.25 m above the top
        ((101.0, 998.0), (101.0, 1000.25)),  # the end 0.25 m below it
        ((100.25, 999.0), (100.25, 1001.0)),  # 0.25 m from the top edge's one end
        ((101.75, 999.0), (101.75, 1001.0)),  # and from its other end
    ]:
        s = terrain.Segment(0, (F(a[0]), F(a[1])), (F(b[0]), F(b[1])), a, b)
        assert terrain.clearance(load_design(str(PRESET)), [s], E_BAR, world).squared[0] == 0, (a, b)


@pytest.mark.parametrize(
    ("seg", "edge"),
    [
        (((10.0, 5.0), (20.0, 5.0)), ((30.0, 5.0), (40.0, 5.0))),  # level, the edge ahead
        (((30.0, 5.0), (40.0, 5.0)), ((10.0, 5.0), (20.0, 5.0))),  # level, the edge behind
        (((20.0, 5.0), (10.0, 5.0)), ((40.0, 5.0), (30.0, 5.0))),  # the same, both reversed
        (((5.0, 1000.0), (5.0, 1010.0)), ((5.0, 1020.0), (5.0, 1030.0))),  # vertical
        (((5.0, 1030.0), (5.0, 1020.0)), ((5.0, 1010.0), (5.0, 1000.0))),
        (((0.0, 1000.0), (10.0, 1010.0)), ((20.0, 1020.0), (30.0, 1030.0))),  # diagonal
        (((30.0, 1030.0), (20.0, 1020.0)), ((10.0, 1010.0), (0.0, 1000.0))),
        (((1000.0, 1010.0), (1010.0, 1000.0)), ((1020.0, 990.0), (1030.0, 980.0))),  # the other diagonal
        (((30.0, 35.0), (40.0, 35.0)), ((10.0, 35.0), (20.0, 35.0))),  # z = 35 within the x-ranges
        (((10.0, 35.0), (20.0, 35.0)), ((30.0, 35.0), (40.0, 35.0))),
    ],
)
def test_a_collinear_edge_past_a_segments_end_is_at_the_gap(seg, edge) -> None:  # noqa: ANN001
    """Mutants of the collinear test ``on`` (a bound from the other coordinate or a missing one,
    a strict bound): a segment and an edge on one line meet only where one's end lies within the
    other's extent in both x and z. Collinear with a 10 m (or 10 sqrt 2 m) gap between them they do
    not meet: D^2 is the gap's square, in every direction and order of the ends, at small and large
    coordinates (so that a bound read from the other coordinate lands on the wrong side)."""
    import numpy as np

    from rnmpc_verify.sim.world import World

    (c, d) = edge
    # a thin parallelogram on the edge, on the side away from the segment's other points
    off = np.array([d[1] - c[1], c[0] - d[0]]) / math.dist(c, d) * 0.5
    poly = np.array([c, d, np.array(d) + off, np.array(c) + off])
    flat = flat_world(depth=1450.0)
    world = World("collinear", flat.seabed_x, flat.seabed_z, polygons=(poly,))
    (a, b) = seg
    s = terrain.Segment(0, (F(a[0]), F(a[1])), (F(b[0]), F(b[1])), a, b)
    gap = min(math.dist(p, q) for p in (a, b) for q in (c, d))
    got = terrain.clearance(load_design(str(PRESET)), [s], E_BAR, world).squared[0]
    assert got > 0 and abs(float(got) - gap**2) < 1e-9, (float(got), gap**2)


@pytest.mark.parametrize("below", [True, False])
@pytest.mark.parametrize("near_first", [True, False])
def test_a_segment_end_in_an_edges_box_but_off_its_line_does_not_meet_it(
    below: bool, near_first: bool
) -> None:
    """Mutants of the collinear clauses' first test (``d != 0`` or ``d == 1`` for ``d == 0``): a
    segment's end lies on an edge only where it is collinear with it (cross product 0) and within
    its extent; an end within the extent of the diagonal edge (0, 1000) -> (4, 1004) but 1/sqrt(32)
    m off it (cross product -1 or 1), of a triangle on the edge's other side, is at D^2 = 1/32."""
    import numpy as np

    from rnmpc_verify.sim.world import World

    if below:  # the triangle under the diagonal (z down); the end above it, cross product -1
        tri, near, far = [[0.0, 1000.0], [4.0, 1004.0], [0.0, 1004.0]], (2.0, 1001.75), (2.0, 990.0)
    else:  # the triangle above it; the end under it, cross product 1
        tri, near, far = [[0.0, 1000.0], [4.0, 1004.0], [4.0, 1000.0]], (2.0, 1002.25), (2.0, 1010.0)
    flat = flat_world(depth=1450.0)
    world = World("edge", flat.seabed_x, flat.seabed_z, polygons=(np.array(tri),))
    a, b = (near, far) if near_first else (far, near)
    s = terrain.Segment(0, (F(a[0]), F(a[1])), (F(b[0]), F(b[1])), a, b)
    assert terrain.clearance(load_design(str(PRESET)), [s], E_BAR, world).squared[0] == F(1, 32)


def test_a_polygon_with_a_repeated_vertex_is_measured_as_without_it() -> None:
    """Mutants of the point-to-segment distance on a degenerate segment (den = 0: divided by it,
    or Fraction(None)): a polygon given with a vertex repeated has an edge of length 0, whose
    distance is the distance to that vertex; the clearance is the same as without the repeat."""
    import numpy as np

    from rnmpc_verify.sim.world import World

    flat = flat_world(depth=1450.0)
    box = [[100.0, 1000.0], [200.0, 1000.0], [200.0, 1100.0], [100.0, 1100.0]]
    s = terrain.Segment(0, (F(0), F(950)), (F(50), F(950)), (0.0, 950.0), (50.0, 950.0))
    got = []
    for poly in (box, [box[0], *box]):
        world = World("box", flat.seabed_x, flat.seabed_z, polygons=(np.array(poly),))
        got.append(terrain.clearance(load_design(str(PRESET)), [s], E_BAR, world).squared[0])
    assert got[0] == got[1] == 50**2 + 50**2  # to the box's corner (100, 1000)


def test_the_reach_is_rounded_up_and_by_micrometres_only() -> None:
    """Mutants of the reach's rounding (_up: the 1e-6 added made 1e-7, the factor or the offset
    changed): S_l's ends are the reach rounded to a rational with a small denominator, and only
    ever up (a shorter S_l would leave positions the vehicle takes unchecked), by at most the
    rounding's 1e-6 plus 1e-6 and 1e-9 relative (a longer S_l only claims more than it needs)."""
    import numpy as np

    rng = np.random.default_rng(20261221)
    # 3e-7 .. 4.9e-7 (and as far past 1 or short of 2): the nearest rational of denominator <= 10^6
    # is 0/1 (1/1, 2/1), up to 5e-7 below v, which the 1e-6 added must cover
    edge = [3e-7, 4e-7, 4.9e-7, 1 + 4e-7, 2 - 4.9e-7]
    for v in [0.0, 1e-9, 0.1, 1 / 3, 0.5, 1.0, math.pi / 4, *edge, *rng.uniform(0.0, 2.0, 4000)]:
        got, fv = terrain._up(float(v)), F(float(v))
        assert got >= fv, v
        assert got <= fv * F(1 + 1e-9) + F(1e-9) + F(2, 10**6), v


@pytest.mark.parametrize("past", [0.5, -100.0])
def test_a_forward_reach_short_of_or_just_past_the_waypoint_is_rounded_outwards(past: float) -> None:
    """Mutants of the forward end's rounding for a reach that ends before the waypoint or less than
    a metre past it (a switching point far before the waypoint: s_sw + W + N u_bar dt = 0.5 m or
    -100 m): S_l's forward end lies at or past the reach's end, exactly (a shorter S_l leaves
    positions unchecked), and within a centimetre of it (not on the waypoint's other side)."""
    d = _two_level_legs()
    lim, dt, n = d.limits, d.mpc.dt, d.mpc.horizon
    sw = (-((lim.surge_max + lim.heave_max) * dt + n * lim.surge_max * dt) + past,)
    fwd = terrain.reach(d, E_BAR, sw)[0][1]
    assert (0 < fwd < 1) if past > 0 else (fwd < -90)
    seg = terrain.leg_segments(d, E_BAR, sw)[0]
    assert seg.b[1] == 1300 and seg.b[0] >= F(1600) + F(fwd)
    assert float(seg.b[0]) < 1600.0 + fwd + 1e-2


def test_the_segment_starts_its_entry_reach_before_the_leg() -> None:
    """Mutant ``+_up(back / length)`` for ``-``: S_l begins back_l before the leg's start (the
    vehicle enters a leg up to back_l behind its waypoint), at or before it exactly, within a
    centimetre; not back_l after it (positions on the leg's first metres left unchecked)."""
    d = _two_level_legs()
    segs = terrain.leg_segments(d, E_BAR, (None,))
    for seg, (back, _), x0 in zip(segs, terrain.reach(d, E_BAR, (None,)), (0.0, 1600.0), strict=True):
        ux = 1.0 if seg.leg == 0 else 1000.0 / math.hypot(1000.0, 200.0)  # leg 1 climbs away
        assert float(seg.a[0]) <= x0 - back * ux + 1e-9
        assert float(seg.a[0]) > x0 - back * ux - 1e-2


@pytest.mark.parametrize(("r_d", "dt"), [(5.0, None), (95.0, None), (0.5, None), (5.0, 0.5)])
def test_the_entry_reach_is_the_switching_window_or_the_arrival_radius(r_d: float, dt: float | None) -> None:
    """Mutants of the reach (the window W = (u_bar + w_bar) dt, the previous pair's s_sw, e_bar,
    the loop's R_d + v_max dt with v_max = hypot(u_bar, w_bar)): leg l > 0 is entered within
    |s_sw(l-1)| + W + e_bar of its waypoint by the switching rule, or within R_d + v_max dt where
    the loop's waypoint index moves on first, whichever is farther; leg 0 within W + e_bar of the
    start. Ahead, leg l reaches s_sw(l) + W past its waypoint, the last leg (s_sw = 0) R_d + v_max dt
    if that is farther (the loop ends the run there), and the predictions N u_bar dt more. A planned
    s_sw > 0 counts as 0 (the window starts at the waypoint). At dt = 1/2 too (W is a distance)."""
    d = load_design(str(PRESET)).replace("mission.arrival_radius", r_d)
    if dt is not None:
        d = d.replace("mpc.dt", dt)
    lim, dt, n = d.limits, d.mpc.dt, d.mpc.horizon
    w = (lim.surge_max + lim.heave_max) * dt
    by_loop = r_d + math.hypot(lim.surge_max, lim.heave_max) * dt
    legs = len(d.mission.waypoints)
    sw = tuple(-10.0 * (j % 4 + 1) if j != 2 else 7.0 for j in range(legs - 1))  # -10, -20, +7, -40, ...
    got = terrain.reach(d, E_BAR, sw)
    s_sw = [min(0.0, s) for s in sw] + [0.0]
    back = [w + E_BAR] + [max(abs(s) + w + E_BAR, by_loop) for s in s_sw[:-1]]
    ahead = [s + w for s in s_sw[:-1]] + [max(w, by_loop)]
    assert [b for b, _ in got] == pytest.approx(back, abs=1e-12)
    assert [f for _, f in got] == pytest.approx([a + n * lim.surge_max * dt for a in ahead], abs=1e-12)


def test_the_segments_lie_on_their_legs_lines() -> None:
    """Mutants of S_l's ends (a sign in the z of an end): S_l is leg l's line extended, so both
    its ends lie exactly on the line through the leg's waypoints (the climbing and diving legs of
    the repaired preset; a level leg cannot tell a sign in z)."""
    d = load_design(str(PRESET))
    sw = terrain.switch_points(d, "structural")
    assert sw is not None
    for seg in terrain.leg_segments(d, E_BAR, sw):
        p0, p1 = (F(seg.leg_from[0]), F(seg.leg_from[1])), (F(seg.leg_to[0]), F(seg.leg_to[1]))
        for end in (seg.a, seg.b):
            assert (p1[0] - p0[0]) * (end[1] - p0[1]) == (p1[1] - p0[1]) * (end[0] - p0[0]), seg.leg


def test_where_two_segments_meet_the_nearest_point_is_on_both() -> None:
    """_seg_seg's point is the nearest point of the solid's edge cd (the repair prints it as
    nearest_solid); where the segments meet, that is a point of both, not cd's first end."""
    from fractions import Fraction as F

    from rnmpc_verify.pathfollow.terrain import _seg_seg

    def pt(x: float, z: float) -> tuple[F, F]:
        return (F(x), F(z))

    # a proper crossing: the crossing point
    assert _seg_seg(pt(0, 0), pt(2, 2), pt(0, 2), pt(2, 0)) == (0, pt(1, 1))
    assert _seg_seg(pt(0, 0), pt(3, 1), pt(1, -1), pt(1, 5)) == (0, (F(1), F(1, 3)))
    # an end of ab on cd: that end; an end of cd on ab: that end
    assert _seg_seg(pt(1, 0), pt(1, -3), pt(0, 0), pt(2, 0)) == (0, pt(1, 0))
    assert _seg_seg(pt(0, 0), pt(2, 0), pt(1, 0), pt(1, 5)) == (0, pt(1, 0))
    # apart: the distance and the nearest point on cd, as before
    assert _seg_seg(pt(0, 0), pt(2, 0), pt(1, 1), pt(1, 5)) == (1, pt(1, 1))


# --------------------------------------------------------------------------- fast hand-built worlds
# The worlds make_world builds have a 2 m grid of 5000 seabed vertices, so a reading costs seconds
# and a mutant run of the whole selection about a minute. These tests measure on hand-made worlds
# of a few vertices (milliseconds), where every distance is also known independently: by hand,
# or from the simulator's own distance function (World.clearances, floats) sampled densely along
# the segment. A sampled minimum over-states the least distance by at most half the sampling step
# (the distance is 1-Lipschitz), and never under-states it.

#: the limits of the fast design: rho = e_bar + hypot(20, 15) dt + R + d_min = 2.5 + 6.25 + 1.5 + 0.5
FAST_E_BAR, FAST_RHO = 2.5, F(43, 4)
#: the measuring cap: the least whole metre past rho + MEASURED (floor(rho) + 1 + MEASURED)
FAST_CAP = F(math.floor(FAST_RHO) + 1 + terrain.MEASURED)


def _fast_design():  # noqa: ANN202
    d = load_design(str(PRESET)).replace("limits.heave_max", 15.0).replace("mpc.dt", 0.25)
    return d.replace("vehicle.collision_radius", 1.5).replace("mpc.safe_distance", 0.5)


_FAST: dict[str, object] = {}


def _fast():  # noqa: ANN202
    """The fast design, built once per process (it does not depend on the terrain module)."""
    if "d" not in _FAST:
        _FAST["d"] = _fast_design()
    return _FAST["d"]


def _zigzag():  # noqa: ANN202
    """A coarse seabed (a vertex every 60 m, 11 of them, no two neighbours at one depth), a
    four-sided polygon with a level top edge, and a disc."""
    import numpy as np

    from rnmpc_verify.sim.world import World

    x = np.arange(0.0, 601.0, 60.0)
    z = np.array([1000.0, 1040.0, 1010.0, 1060.0, 1020.0, 1050.0, 1030.0, 1070.0, 1005.0, 1045.0, 1015.0])
    quad = np.array([[200.0, 900.0], [260.0, 900.0], [250.0, 960.0], [190.0, 950.0]])
    return World("zigzag", x, z, polygons=(quad,), discs=((450.0, 930.0, 6.0),))


def _extended(world):  # noqa: ANN001, ANN202
    """The same solid with the seabed's grid carried on level for 600 m past either end: past
    the grid the chart's seabed is level at its end depths (as np.interp holds it), which the
    simulator's distance function measures only from inside the grid. No discs: each is a term
    of its own (Clearance.discs), not part of D_l."""
    import numpy as np

    from rnmpc_verify.sim.world import World

    x, z = world.seabed_x, world.seabed_z
    dx, k = float(x[1] - x[0]), int(600.0 / float(x[1] - x[0]))
    xs = np.concatenate([x[0] - dx * np.arange(k, 0, -1), x, x[-1] + dx * np.arange(1, k + 1)])
    zs = np.concatenate([np.full(k, z[0]), z, np.full(k, z[-1])])
    return World("extended", xs, zs, polygons=world.polygons)


def _seg(a: tuple[float, float], b: tuple[float, float], leg: int = 0) -> terrain.Segment:
    return terrain.Segment(leg, (F(a[0]), F(a[1])), (F(b[0]), F(b[1])), a, b)


def _sampled(world, s: terrain.Segment, n: int = 4001) -> tuple[float, float]:  # noqa: ANN001
    """(the least simulator distance to the solid over n points of S, half the sampling step);
    negative where a point lies in the solid."""
    import numpy as np

    a, b = np.array([float(v) for v in s.a]), np.array([float(v) for v in s.b])
    pts = a + np.linspace(0.0, 1.0, n)[:, None] * (b - a)
    return float(np.min(world.clearances(pts, 0.0))), 0.5 * float(np.hypot(*(b - a))) / (n - 1)


def _to_segment(p: tuple[float, float], s: terrain.Segment) -> float:
    """The distance of point p to segment S (floats, by projection)."""
    ax, az, bx, bz = (float(v) for v in (*s.a, *s.b))
    t = ((p[0] - ax) * (bx - ax) + (p[1] - az) * (bz - az)) / ((bx - ax) ** 2 + (bz - az) ** 2)
    t = min(1.0, max(0.0, t))
    return math.hypot(p[0] - ax - t * (bx - ax), p[1] - az - t * (bz - az))


# each S: where it lies, and the part of clearance it exercises
ZIGZAG_SEGMENTS = [
    ((100.0, 1000.0), (140.0, 995.0)),  # above a valley: the seabed edges under it
    ((20.0, 1005.0), (30.0, 1005.0)),  # over the first edge (0, 1000) -> (60, 1040)
    ((-80.0, 990.0), (-40.0, 990.0)),  # before the grid: above the level extension at 1000
    ((-30.0, 1003.0), (10.0, 1006.0)),  # from before the grid over the first edge
    ((570.0, 1010.0), (590.0, 1012.0)),  # over the last edge (540, 1045) -> (600, 1015)
    ((640.0, 1000.0), (700.0, 1000.0)),  # after the grid: above the level extension at 1015
    ((220.0, 900.5), (230.0, 900.5)),  # inside the polygon, 0.5 m under its level top edge
    ((130.0, 1100.0), (150.0, 1100.0)),  # under the seabed: in the solid, 30 m from the bed
    ((300.0, 1000.0), (310.0, 1100.0)),  # crossing the seabed
    ((180.0, 920.0), (182.0, 925.0)),  # outside the polygon, beside its slanted left edge
    ((262.0, 930.0), (270.0, 930.0)),  # beside its slanted right edge
    ((400.0, 960.0), (420.0, 990.0)),  # over the seabed, nearer it than the disc
    ((330.0, 700.0), (360.0, 700.0)),  # far above everything: the cap
    ((465.0, 860.0), (470.0, 861.0)),  # 100 m above the seabed: measured, under the cap
]


def test_the_clearance_is_the_least_distance_to_the_solid() -> None:
    """Mutants of clearance's measuring (the seabed edges it takes and their window in x, the
    level half-lines past the grid and their length, the polygons' edges, the best-so-far, the
    in-solid test, the cap and the flag that a distance is measured): on a coarse hand-made
    world, D_l is the least distance from S_l to the solid (0 where S_l meets it or lies in it),
    as the simulator's own distance function finds it sampled every 1.5 cm or less along S_l,
    up to the cap; the nearest point reported is a point of the solid's boundary at that
    distance from S_l; a capped distance is exactly the cap, with no nearest point."""
    import numpy as np

    world = _zigzag()
    chart = _extended(world)
    segs = [_seg(a, b, j) for j, (a, b) in enumerate(ZIGZAG_SEGMENTS)]
    cl = terrain.clearance(_fast(), segs, FAST_E_BAR, world)
    assert len(cl.squared) == len(cl.where) == len(cl.discs) == len(segs)
    for j, s in enumerate(segs):
        near, tol = _sampled(chart, s)
        got = math.sqrt(cl.squared[j])
        if near <= 0:
            assert cl.squared[j] == 0, (j, float(cl.squared[j]))
        elif near > float(FAST_CAP) + tol:
            assert cl.squared[j] == FAST_CAP**2 and cl.where[j] is None, (j, got, cl.where[j])
            continue
        else:
            assert near - tol - 1e-9 <= got <= near + 1e-9, (j, got, near)
        w = cl.where[j]
        assert w is not None, j
        assert abs(chart.distance(np.asarray(w))) < 1e-6, (j, w)  # on the solid's boundary
        if near > 0:
            assert abs(_to_segment(w, s) - got) < 1e-6, (j, w, got)


def test_the_distances_known_by_hand_on_the_coarse_world() -> None:
    """The same world, the distances known exactly: above the level extension before the grid
    10 m, after it 15 m; in the polygon and under the seabed 0; far above, the cap (the least
    whole metre past rho + MEASURED: the margin is reported as at least 100.25 m, between MEASURED
    and MEASURED + 1)."""
    world = _zigzag()
    cl = terrain.clearance(_fast(), [_seg(*ZIGZAG_SEGMENTS[k]) for k in (2, 5, 6, 7, 12)], FAST_E_BAR, world)
    assert cl.squared == (F(10) ** 2, F(15) ** 2, F(0), F(0), FAST_CAP**2)
    (x0, z0), (x1, z1) = cl.where[0], cl.where[1]  # under S, on the level extensions
    assert z0 == 1000.0 and -80.0 <= x0 <= -40.0 and z1 == 1015.0 and 640.0 <= x1 <= 700.0
    assert cl.where[4] is None
    far = float(cl.leg_margins(4)[0])
    assert terrain.MEASURED < far <= terrain.MEASURED + 1 and far == float(FAST_CAP - FAST_RHO)


def test_rho_is_the_sum_of_its_four_terms() -> None:
    """Mutants of rho (a sign, a product for a quotient, the plant's speed bound for the nominal
    model's, a term dropped): rho = e_bar + v_max dt + R + d_min with v_max = hypot(u_bar, w_bar)
    of the plant (heave included): 2.5 + 25 * 0.25 + 1.5 + 0.5 = 43/4 exactly (every term a
    binary float, so the decimal and the float agree)."""
    import sympy as sp

    cl = terrain.clearance(_fast(), [_seg((0.0, 500.0), (1.0, 500.0))], FAST_E_BAR, _zigzag())
    assert cl.rho == sp.Rational(43, 4)


def test_a_solid_just_inside_the_measured_range_is_measured_exactly() -> None:
    """Mutants of the cap and the measuring window (one metre less, the cap's power): a seabed
    rho + MEASURED - 0.5 m under a level S (110.25 m, under the cap 111 m) is measured exactly,
    D^2 = 110.25^2, with its nearest point on the seabed under S; 150 m under it, the cap."""
    import numpy as np

    from rnmpc_verify.sim.world import World

    world = World("level", np.arange(0.0, 601.0, 60.0), np.full(11, 1000.0))
    z = 1000.0 - float(FAST_RHO) - terrain.MEASURED + 0.5
    cl = terrain.clearance(
        _fast(), [_seg((100.0, z), (130.0, z)), _seg((100.0, 850.0), (130.0, 850.0))], FAST_E_BAR, world
    )
    assert cl.squared == (F(441, 4) ** 2, FAST_CAP**2)
    assert cl.where[0] is not None and cl.where[0][1] == 1000.0 and 100.0 <= cl.where[0][0] <= 130.0
    assert cl.where[1] is None


def test_each_disc_is_its_own_term() -> None:
    """Mutants of the discs' terms (the centre's coordinates, the segment's ends, the squared
    distance read as the nearest point, the radius): each leg carries, for every disc, the
    squared distance from the disc's centre to S_l and the disc's radius."""
    world = _zigzag()
    segs = [_seg((640.0, 1000.0), (700.0, 1000.0)), _seg((440.0, 900.0), (460.0, 900.0))]
    cl = terrain.clearance(_fast(), segs, FAST_E_BAR, world)
    # the first: the centre (450, 930) is nearest its end (640, 1000); the second passes 30 m over it
    assert cl.discs == (((F(190**2 + 70**2), F(6)),), ((F(30**2), F(6)),))
    assert float(cl.leg_margins(1)[1]) == pytest.approx(30.0 - 6.0 - 10.75, abs=1e-12)


def test_the_world_of_the_design_is_measured_when_none_is_given() -> None:
    """Mutants of the default world (make_world of the design, or the given one): with no world
    given, the clearance is measured against the design's own [world] (here the flat seabed at
    1450 m: a level S 50 m over it is 50 m clear); a world given is measured instead of it."""
    d = _fast().replace("world.name", "flat")
    s = _seg((100.0, 1400.0), (130.0, 1400.0))
    assert terrain.clearance(d, [s], FAST_E_BAR).squared == (F(50) ** 2,)
    assert terrain.clearance(d, [s], FAST_E_BAR, _zigzag()).squared == (F(0),)  # under the zigzag bed


def _legs_chart(blocked: bool):  # noqa: ANN202
    """A chart for the two legs of _two_level_legs (level leg 0 at z = 1300 m to x = 1600, then
    leg 1 climbing to (2600, 1100)): a level seabed at 1450 m on a 500 m grid (150 m under leg 0),
    and, where ``blocked``, a box across leg 0 and a disc 10 m under it (both within rho of leg 0
    only); else the disc lies 140 m under leg 0 and clears it."""
    import numpy as np

    from rnmpc_verify.sim.world import World

    box = np.array([[800.0, 1280.0], [900.0, 1280.0], [900.0, 1340.0], [800.0, 1340.0]])
    disc = (500.0, 1310.0, 5.0) if blocked else (500.0, 1440.0, 5.0)
    x = np.arange(0.0, 3001.0, 500.0)
    return World("legs", x, np.full(x.size, 1450.0), polygons=(box,) if blocked else (), discs=(disc,))


@pytest.mark.parametrize("blocked", [False, True])
def test_the_reading_on_a_hand_made_chart(blocked: bool, monkeypatch: pytest.MonkeyPatch) -> None:
    """Mutants of the reading (its values, the legs' fields and status, the verdict from every
    leg's signs, lhs = margin + rho, the margin kept where the verdict is not inconclusive, the
    derivation), on a chart of a few vertices (the design's [world] replaced by it): every field
    equals its definition from the public parts; a leg is "blocked" where a term of its own is
    proved negative (leg 0 through the box, its disc term negative too), "clear" where every
    term is proved >= 0; the verdict fails where any leg is blocked (leg 0 here, not the last:
    every leg's signs count), and holds where every leg is clear."""
    from rnmpc_verify.sim import world as sim_world

    d = _two_level_legs()
    chart = _legs_chart(blocked)
    monkeypatch.setattr(sim_world, "make_world", lambda design: chart)
    e_bar, sw, cl = _expected(d)
    assert cl.squared[0] == (0 if blocked else F(150) ** 2)  # the box meets S_0; else the seabed
    res = terrain.evaluate(d, "structural")
    v = res.values
    assert set(v) == {"world", "corridor", "margin_units", "rho", "legs"}
    assert v["world"] == d.world.name and v["corridor"] == e_bar
    assert v["margin_units"] == "m of clearance beyond rho"
    assert v["rho"] == float(cl.rho)
    pts = terrain.leg_points(d)
    reaches = terrain.reach(d, e_bar, sw)
    assert [leg["status"] for leg in v["legs"]] == (["blocked", "clear"] if blocked else ["clear", "clear"])
    for j, leg in enumerate(v["legs"]):
        assert set(leg) == LEG_KEYS
        assert leg["leg"] == j and leg["from"] == list(pts[j]) and leg["to"] == list(pts[j + 1])
        assert leg["margin"] == cl.floats()[j]
        assert leg["nearest_solid"] == cl.where[j] and leg["nearest_solid"] is not None
        assert leg["margin_is_lower_bound"] is False
        assert (leg["reach_back"], leg["reach_ahead"]) == reaches[j]
    _assert_closed_form(res, cl, "fails" if blocked else "holds")
    assert terrain.exact_margins(d, "structural") is not None


def test_an_unbounded_reach_reads_inconclusive_with_its_reason(monkeypatch: pytest.MonkeyPatch) -> None:
    """Mutants of the second inconclusive branch (the reach not bounded: its reason's key, the
    verdict, the values, the None margin, the evidence of kind only): R_d = 60 m past |s_sw| =
    55 m, on the hand-made chart."""
    from rnmpc_verify.sim import world as sim_world

    chart = _legs_chart(False)
    monkeypatch.setattr(sim_world, "make_world", lambda design: chart)
    d = _two_level_legs().replace("mission.arrival_radius", 60.0)
    e_bar, sw, _ = _expected(d)
    why = terrain.unbounded(d, e_bar, sw)
    assert why is not None and why.startswith("leg 0: the arrival radius")
    res = terrain.evaluate(d, "structural")
    assert res.verdict == "inconclusive" and res.margin is None
    assert res.values == {
        "world": d.world.name,
        "corridor": e_bar,
        "margin_units": "m of clearance beyond rho",
        "blocking": why,
    }
    assert res.evidence == {"kind": "closed_form"}
    assert terrain.exact_margins(d, "structural") is None


# --------------------------------------------------------------------------- unbounded, by hand
# The two legs of _two_level_legs with the reach's terms known: W = (20 + 2) * 1 = 22 m, e_bar =
# 35 m, s_sw(0) = -55 m, R_d = 5 m: back_0 = W + e_bar = 57 m, back_1 = max(55 + 22 + 35,
# R_d + hypot(20, 2)) = 112 m; leg 0 is 1600 m long, leg 1 1019.8 m.

SW = (-55.0,)


def test_legs_longer_than_their_reach_inside_the_window_are_bounded() -> None:
    """Mutants of unbounded's reading of the switching points and its tests (the last leg's
    missing s_sw read past the tuple, s_sw = 0 for a planned point, `or` for `and`, the arrival
    test on the unplanned last leg, the length test negated): R_d = 5 m is inside |s_sw| = 55 m,
    and each leg is longer than its entry reach plus |s_sw|, so the reach is bounded (None)."""
    d = _two_level_legs()
    assert [b for b, _ in terrain.reach(d, 35.0, SW)] == [57.0, 112.0]
    assert terrain.unbounded(d, 35.0, SW) is None


@pytest.mark.parametrize(("r_d", "bounded"), [(60.0, False), (55.0, True), (54.0, True)])
def test_an_arrival_radius_past_the_switching_point_is_not_bounded(r_d: float, bounded: bool) -> None:
    """Mutants of the arrival test (its s_sw, R_d, `>=` for `>`, the text): the loop moves its
    waypoint index on within R_d, so R_d > |s_sw| may switch before the certified window: the
    reason names the leg, R_d and |s_sw|. R_d exactly |s_sw| switches at the window's edge, which
    the reach covers."""
    d = _two_level_legs().replace("mission.arrival_radius", r_d)
    why = terrain.unbounded(d, 35.0, SW)
    if bounded:
        assert why is None
    else:
        assert why == (
            "leg 0: the arrival radius R_d = 60 m exceeds |s_sw| = 55 m, "
            "so the loop may switch legs before the certified switching window"
        )


def test_a_leg_no_longer_than_its_reach_is_not_bounded() -> None:
    """Mutants of the length test (the leg's ends, back - |s_sw| for back + |s_sw|, the text):
    leg 0 of 100 m is not longer than back_0 + |s_sw(0)| = 57 + 55 m (though longer than 57 - 55);
    with leg 0 long, a leg 1 of 100 m is not longer than back_1 = 112 m (though leg 0, the leg
    before it, is)."""
    d = _two_level_legs()
    short0 = d.replace("mission.waypoints", [[100.0, 1300.0], [1100.0, 1100.0]])
    assert terrain.unbounded(short0, 35.0, SW) == (
        "leg 0 (100.000 m) is not longer than its entry reach 57.000 m plus |s_sw| = 55 m: "
        "the switching rule may skip it"
    )
    short1 = d.replace("mission.waypoints", [[1600.0, 1300.0], [1700.0, 1300.0]])
    assert terrain.unbounded(short1, 35.0, SW) == (
        "leg 1 (100.000 m) is not longer than its entry reach 112.000 m plus |s_sw| = 0 m: "
        "the switching rule may skip it"
    )


# --------------------------------------------------------------------------- switch_points


def test_the_switching_points_are_the_leg_switchs_plan() -> None:
    """Mutants of switch_points (the plan's key, the pair count's test, the corridor's test): one
    s_sw per consecutive pair, each the switching point the leg switch plans for that pair
    (conditions' plan, which pathfollow.leg_switch certifies); every pair of the repaired preset
    is planned, before its waypoint (s_sw < 0)."""
    from rnmpc_verify.pathfollow.conditions import _switch

    d = load_design(str(PRESET))
    sw = terrain.switch_points(d, "structural")
    pairs, _ = _switch(d, "structural")
    assert sw is not None and len(sw) == len(d.mission.waypoints) - 1 == len(pairs)
    assert list(sw) == [p["switch_point"] for p in pairs]
    assert all(isinstance(s, float) and s < 0 for s in sw)


def test_a_design_without_a_corridor_plans_on_the_derived_one() -> None:
    """Mutant ``corridor(design, None)`` in switch_points: a design that sets no corridor has
    e_bar derived from its terminal set (finite), so its switching points are planned, not
    refused as if it had no corridor."""
    from rnmpc_verify.pathfollow.conditions import _switch

    d = load_design(str(PRESET)).replace("formulation.corridor", None)
    sw = terrain.switch_points(d, "structural")
    assert sw is not None
    assert list(sw) == [p["switch_point"] for p in _switch(d, "structural")[0]]


@pytest.mark.parametrize(
    ("grid", "a", "b"),
    [
        ((0.0, 60.0), (-20.0, 990.0), (-10.0, 990.0)),  # just before a short grid at x >= 0
        ((1000.0, 1060.0), (-20.0, 990.0), (-10.0, 990.0)),  # 1 km before a grid far from x = 0
        ((0.0, 60.0), (1000.0, 1000.0), (1010.0, 1000.0)),  # 1 km after a short grid
        ((-1060.0, -1000.0), (0.0, 1000.0), (10.0, 1000.0)),  # 1 km after a grid at x < 0
    ],
)
def test_the_level_seabed_past_the_grid_reaches_under_the_whole_segment(grid, a, b) -> None:  # noqa: ANN001
    """Mutants of the half-lines' length (a term of ``far`` subtracted, reach_q subtracted): past
    its grid the seabed is level at its end depth however far S_l lies from the grid and from
    x = 0, so S_l 10 m over it is 10 m clear (not capped, not measured to the half-line's end)."""
    import numpy as np

    from rnmpc_verify.sim.world import World

    world = World("short", np.array(grid), np.array([1000.0, 1010.0]))
    bed = 1000.0 if a[0] < grid[0] else 1010.0
    assert bed - a[1] == 10.0
    cl = terrain.clearance(_fast(), [_seg(a, b)], FAST_E_BAR, world)
    assert cl.squared == (F(100),)
    assert cl.where[0] is not None and cl.where[0][1] == bed and a[0] <= cl.where[0][0] <= b[0]


def test_the_meeting_point_lies_on_both_segments() -> None:
    """Mutants of _meeting_point (the crossing's parameter, a coordinate of a read for another,
    the ends' test): where two segments cross, the point reported is the crossing (3, 5) of
    (1, 3)-(5, 7) and (1, 7)-(5, 3) (ends with distinct nonzero coordinates, so a coordinate
    read from the wrong end or axis lands elsewhere); where they overlap on one line, a point of
    both (an end of one on the other: the crossing's formula has no answer there)."""
    from rnmpc_verify.pathfollow.terrain import _point_seg, _seg_seg

    def pt(x: float, z: float) -> tuple[F, F]:
        return (F(x), F(z))

    assert _seg_seg(pt(1, 3), pt(5, 7), pt(1, 7), pt(5, 3)) == (0, pt(3, 5))
    assert _seg_seg(pt(5, 7), pt(1, 3), pt(5, 3), pt(1, 7)) == (0, pt(3, 5))
    for a, b, c, d in [
        (pt(0, 0), pt(4, 0), pt(2, 0), pt(6, 0)),  # overlapping: b on cd, c on ab
        (pt(0, 0), pt(6, 0), pt(2, 0), pt(4, 0)),  # cd inside ab
        (pt(1, 1), pt(3, 3), pt(0, 0), pt(5, 5)),  # ab inside cd, diagonal
    ]:
        s2, q = _seg_seg(a, b, c, d)
        assert s2 == 0 and _point_seg(q, a, b)[0] == 0 and _point_seg(q, c, d)[0] == 0, (a, b, c, d, q)


def test_a_design_without_terminal_ingredients_has_no_switching_points() -> None:
    """Mutant ``and`` for ``or`` in switch_points' first test: a design whose terminal set cannot
    be synthesized (w_bar = 15 m/s: no robustly invariant ellipsoid; no gain or set in the file)
    has no switching points (None: nothing bounds the positions), even with one leg, where there
    is no pair to plan (an empty plan, (), would claim every pair planned)."""
    from rnmpc_verify.pathfollow.conditions import terminal

    d = load_design(str(PRESET)).replace("formulation.gain", None).replace("formulation.terminal_set", None)
    d = d.replace("limits.heave_max", 15.0).replace("mission.waypoints", [[1600.0, 1300.0]])
    assert terminal(d).ingredients is None and d.formulation.corridor == 35.0
    assert terrain.switch_points(d, "structural") is None


def _assert_measured(world, segs: list[terrain.Segment]) -> terrain.Clearance:  # noqa: ANN001
    """D_l of each S against the sampled simulator distance (as in the zigzag test above)."""
    chart = _extended(world)
    cl = terrain.clearance(_fast(), segs, FAST_E_BAR, world)
    for j, s in enumerate(segs):
        near, tol = _sampled(chart, s)
        assert 0 < near < float(FAST_CAP) - tol, (j, near)  # the cases below are all measured
        got = math.sqrt(cl.squared[j])
        assert near - tol - 1e-9 <= got <= near + 1e-9, (j, got, near)
    return cl


def test_a_long_segment_is_measured_along_its_whole_length() -> None:
    """Mutants of the x-window of seabed edges (its ends read from a z instead of an x): S_l
    longer than the window's margin, its nearest solid near one end, in either direction, is
    measured there, at depths both larger and smaller than its x (a z read for an x then shrinks
    the window from either side)."""
    import numpy as np

    from rnmpc_verify.sim.world import World

    deep = _zigzag()  # x in [0, 600], z about 1000: z > x
    _assert_measured(deep, [_seg((10.0, 990.0), (300.0, 990.0)), _seg((300.0, 990.0), (10.0, 990.0))])
    x = np.arange(1000.0, 1601.0, 60.0)  # x in [1000, 1600], z about 100: z < x
    z = np.array([140.0, 110.0, 160.0, 120.0, 150.0, 130.0, 170.0, 105.0, 145.0, 115.0, 100.0])
    shallow = World("shallow", x, z)
    _assert_measured(shallow, [_seg((1590.0, 95.0), (1300.0, 95.0)), _seg((1300.0, 95.0), (1590.0, 95.0))])


@pytest.mark.parametrize("side", ["after", "before"])
def test_a_spike_just_inside_the_cap_is_measured_on_a_coarse_grid(side: str) -> None:
    """Mutants of the window's edge count (one edge fewer past its end): on a 60 m grid the edge
    that rises to a spike 112 m past S's end (just past the cap) comes within 108 m of S (inside
    the cap, 111 m), so it is measured, not capped; the seabed is 200 m deep elsewhere."""
    import numpy as np

    from rnmpc_verify.sim.world import World

    x = np.arange(0.0, 601.0, 60.0)
    z = np.full(x.size, 1200.0)
    if side == "after":
        z[7] = 1000.0  # x = 420, 112 m past S's end at 308
        s = _seg((200.0, 1000.0), (308.0, 1000.0))
    else:
        z[3] = 1000.0  # x = 180, 112 m before S's start at 292
        s = _seg((292.0, 1000.0), (400.0, 1000.0))
    cl = _assert_measured(World("spike", x, z), [s])
    assert cl.where[0] is not None


def test_a_spike_just_inside_the_cap_is_measured_on_a_fine_grid() -> None:
    """Mutant of the window's margin (reach_q - 1 for reach_q + 1): on a 0.5 m grid a spike
    110.8 m before S's start (inside the cap, 111 m) is measured, not capped."""
    import numpy as np

    from rnmpc_verify.sim.world import World

    x = np.arange(0.0, 400.25, 0.5)
    z = np.full(x.size, 1200.0)
    z[179] = 1000.0  # x = 89.5
    cl = _assert_measured(World("fine", x, z), [_seg((200.3, 1000.0), (210.0, 1000.0))])
    assert cl.where[0] is not None and math.dist(cl.where[0], (89.5, 1000.0)) < 0.5  # on the spike


def test_a_leg_whose_sign_the_kernel_leaves_unproved_is_undecided(monkeypatch: pytest.MonkeyPatch) -> None:
    """Mutants of the "undecided" status and the inconclusive verdict (the status's text, a leg
    with an unproved term called blocked, an unproved sign counted as >= 0, the margin kept):
    where the kernel proves no sign for a term of leg 1 (its answer replaced by None here: no
    design's floats give a term it cannot settle), leg 1 is "undecided", leg 0 stays "clear",
    and the reading is inconclusive with no margin (a clearance not proved is no margin)."""
    from rnmpc_verify.kernel import margins
    from rnmpc_verify.sim import world as sim_world

    d = _two_level_legs()
    chart = _legs_chart(False)
    monkeypatch.setattr(sim_world, "make_world", lambda design: chart)
    _, _, cl = _expected(d)
    unproved = cl.leg_margins(1)
    real = margins.term_sign
    monkeypatch.setattr(margins, "term_sign", lambda t: None if t.value in unproved else real(t))
    res = terrain.evaluate(d, "structural")
    assert [leg["status"] for leg in res.values["legs"]] == ["clear", "undecided"]
    assert res.verdict == "inconclusive" and res.margin is None
    assert res.evidence["lhs"] == min(cl.floats()) + float(cl.rho)  # the measured floats, for the table


def test_the_first_leg_is_entered_within_the_window_and_the_corridor_however_small() -> None:
    """Mutant of leg 0's entry reach floored at 1 m (``max(W + e_bar, 1.0)``): the run starts on
    leg 0 (no switch, no waypoint index moved on), so back_0 = W + e_bar exactly, also where that
    is under a metre (dt = 0.01 s: W = 0.22 m; e_bar = 0.1 m); a leg after it is entered within
    R_d + v_max dt at least."""
    d = load_design(str(PRESET)).replace("mpc.dt", 0.01)
    got = terrain.reach(d, 0.1, (None,) * (len(d.mission.waypoints) - 1))
    assert got[0][0] == pytest.approx(0.32, abs=1e-12)
    assert got[1][0] == pytest.approx(5.0 + math.hypot(20.0, 2.0) * 0.01, abs=1e-12)
