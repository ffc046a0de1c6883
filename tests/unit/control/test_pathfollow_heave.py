"""The decisive run of issue 11, Part 4: held worst-case heave w = +w_bar over the seamounts.

On the preset world the paper formulation's RNMPC dips to 6.66 m < d_min = 7 m over the first
seamount (the property suite's counterexample). The claim under test: the repaired
(path-following) design keeps clearance >= d_min there, as its certified conditions say it must:
|e_k| <= e_bar (``pathfollow.iss``) and every position within e_bar + v_max dt of a leg's reach
is rho from the charted solid (``pathfollow.terrain_clearance``), given the along-track premise,
which these runs measure.

History: the first repaired design kept the paper's legs (corridor 30 m, u_r = 16 m/s) and dipped
to 4.888 m at t = 46 s, x = 757 m: the seamount rises 38 m above the leg, inside every corridor
the terminal set allows. ``rnmpc-verify repair`` now lifts the blocked parts of legs 0 and 2 over
the chart (``pathfollow.terrain.lift_legs``); measured with ``presets/tase2024_repaired.toml``:
min clearance 54.76 m under +w_bar and 62.88 m under -w_bar over the whole mission, every call
a checked corridor answer, max |e_k| 10.46 m <= e_bar = 30 m, along-track premise slack >= 22 m.
"""

from __future__ import annotations

import numpy as np
import pytest
from test_pathfollow import repaired

from rnmpc_verify.design import load_preset
from rnmpc_verify.sim import SimOptions, compute_metrics, make_controller, simulate
from rnmpc_verify.sim.disturbance import make_disturbance

T_LEG = 100.0  # [s]: the first leg and the first seamount


class DMinBroken(AssertionError):
    """The repaired design's run goes below d_min."""


def _held(design):  # noqa: ANN001, ANN202
    dist = make_disturbance(design, kind="constant", amplitude=design.limits.heave_max)
    tr = simulate(design, make_controller(design, "rnmpc"), disturbance=dist, options=SimOptions(t_max=T_LEG))
    return tr, compute_metrics(tr, design)


@pytest.mark.slow
def test_paper_formulation_breaks_d_min_under_held_heave() -> None:
    """The premise: the paper formulation goes below d_min over the first seamount."""
    d = load_preset()
    tr, m = _held(d)
    assert float(np.max(np.abs(tr.disturbance))) <= d.limits.heave_max  # Assumption 1 holds
    assert m.min_clearance < d.mpc.safe_distance
    assert m.min_clearance == pytest.approx(6.6567, abs=5e-3)  # measured; the property suite's 6.66 m


@pytest.mark.parametrize("heave", [pytest.param(+1.0, id="held +w_bar"), pytest.param(-1.0, id="held -w_bar")])
def test_repaired_design_keeps_d_min_under_held_heave(heave: float) -> None:
    """Property: under w = +-w_bar held for the whole mission, the repaired design keeps
    clearance >= d_min, every call is a checked corridor answer, |e_k| <= e_bar for k >= 1, and
    the along-track premise of the terrain condition holds on the run."""
    from rnmpc_verify.pathfollow.terrain import evaluate
    from rnmpc_verify.report.repaired import along_track_slack, cross_track

    d = repaired()
    assert d.formulation.path_following
    assert evaluate(d, "structural").verdict == "holds"
    dist = make_disturbance(
        d.replace("disturbance.values", [heave * d.limits.heave_max]).replace("disturbance.kind", "sequence")
    )
    ctrl = make_controller(d, "rnmpc", solver="sqp_qrqp", compiler=None)
    tr = simulate(d, ctrl, disturbance=dist)
    m = compute_metrics(tr, d)
    assert float(np.max(np.abs(tr.disturbance))) == d.limits.heave_max  # held at the bound
    assert tr.end_reason in ("completed", "last_waypoint_missed") and tr.states[-1, 0] > 3990.0
    assert set(tr.status) == {"ok"}
    if m.min_clearance < d.mpc.safe_distance:
        i = int(np.argmin(tr.clearance))
        raise DMinBroken(
            f"min clearance {m.min_clearance:.4f} m < d_min = {d.mpc.safe_distance} m "
            f"at t = {tr.t[i]:.2f} s, x = {tr.states[i].tolist()}"
        )
    e_ctrl, _ = cross_track(d, tr)
    assert 0 < e_ctrl <= d.formulation.corridor
    assert along_track_slack(d, tr) >= 0


@pytest.mark.parametrize(
    "heave",
    [
        pytest.param(+1.0, id="held +w_bar"),
        pytest.param(-1.0, id="held -w_bar", marks=pytest.mark.slow),
    ],
)
def test_certified_cross_track_bound_holds_where_no_obstacle_blocks_the_corridor(heave: float) -> None:
    """Property: with no obstacle (world "flat"), under held heave of either sign, every call is
    a checked corridor answer ("ok") and |e_k| <= e_bar for k >= 1, the bound pathfollow.iss
    certifies (its ``cross_track_bound`` is the corridor), over the whole mission, leg switches
    included."""
    from rnmpc_verify.report.repaired import cross_track

    d = repaired().replace("world.name", "flat")
    n = 400  # [s] checked
    dist = make_disturbance(
        d.replace("disturbance.values", [heave * 2.0]).replace("disturbance.kind", "sequence")
    )
    assert float(np.max(np.abs(dist(np.arange(n, dtype=float))))) == d.limits.heave_max
    ctrl = make_controller(d, "rnmpc", solver="sqp_qrqp", compiler=None)
    tr = simulate(d, ctrl, disturbance=dist)
    assert tr.end_reason in ("completed", "last_waypoint_missed")
    assert set(tr.status) == {"ok"}
    e_ctrl, _ = cross_track(d, tr)
    assert 0 < e_ctrl <= d.formulation.corridor
