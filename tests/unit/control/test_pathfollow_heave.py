"""The decisive run of issue 11, Part 4: held worst-case heave w = +w_bar over the first seamount.

On the preset world the paper formulation's RNMPC dips to 6.66 m < d_min = 7 m over the first
seamount (the property suite's counterexample). The claim under test: the repaired
(path-following) design keeps clearance >= d_min there. Both runs cover the first leg (100 s, as
the property suite's).

Measured when this was written, with ``presets/tase2024_repaired.toml`` (corridor 30 m,
u_r = 16 m/s, as ``rnmpc-verify repair`` wrote it): the repaired design does **not** keep d_min:
4.888 m at t = 46 s, x = 757 m. The seamount rises about 55 m above the leg, outside the 30 m
corridor, and climbing in time needs more pitch than the terminal set allows (|psi| <= 9.7 deg
on T, to be reached within N = 5 steps at q_bar = 5 deg/s): from t = 24 s the corridor OCP has no
answer, and the rejoin (corridor and terminal rows free, its cost still pulling toward the leg),
the shifted plan and the safe command alternate over the slope. Wider corridors do not fix it
(measured the same way: 70 m with u_r = 20 m/s: 2.22 m; 100 m with u_r = 20 m/s: 5.39 m).

The test states the claim and is expected to fail on it (strict), like the property suite's
counterexamples: it fails the day the claim holds (XPASS) or the run stops reproducing the dip.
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


@pytest.mark.slow
@pytest.mark.xfail(
    raises=DMinBroken,
    strict=True,
    reason="measured: the repaired design (corridor 30 m, u_r 16 m/s) dips to 4.89 m < d_min = 7 m "
    "over the first seamount under held +w_bar: the seamount blocks its corridor",
)
def test_repaired_design_keeps_d_min_under_held_heave() -> None:
    """Property: under w = +w_bar held, the repaired design keeps clearance >= d_min on the first leg."""
    d = repaired()
    assert d.formulation.path_following
    tr, m = _held(d)
    assert float(np.max(np.abs(tr.disturbance))) <= d.limits.heave_max
    if m.min_clearance < d.mpc.safe_distance:
        i = int(np.argmin(tr.clearance))
        raise DMinBroken(
            f"min clearance {m.min_clearance:.4f} m < d_min = {d.mpc.safe_distance} m "
            f"at t = {tr.t[i]:.2f} s, "
            f"x = {tr.states[i].tolist()}"
        )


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
