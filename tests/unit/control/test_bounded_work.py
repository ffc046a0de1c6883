"""The RNMPC's work bounds beyond the fallbacks': the primary solve's iterations (``max_iter``) and
every qrqp QP's (``qp_max_iter``), and :data:`BOUNDED_WORK`, the configuration that uses them.

By work counts and the solvers' own statistics, never by time: each bound reaches the solve it
names, a bound that changes nothing is the same solver, the default passes none (its answers are
the goldens'), and a bounded controller still applies only checked answers.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from rnmpc_verify.control.base import Circle, Observation
from rnmpc_verify.control.transcription import check_plan
from rnmpc_verify.control.rnmpc import BOUNDED_WORK, RNMPC
from rnmpc_verify.control.solvers import (
    IPOPT_MAX_ITER,
    QRQP_MAX_ITER,
    SQP_MAX_ITER,
    SolveLimits,
    SolverSet,
    effective_limits,
    own_max_iter,
    sqp_options,
)
from rnmpc_verify.design import load_preset
from rnmpc_verify.errors import DesignError

from test_cheap_paths import HILL, TARGET, CountingSolvers, _ctrl

ROOT = Path(__file__).resolve().parents[3]
SEQ = ROOT / "benchmarks" / "data" / "real_loop_observations.json"
X = np.array([200.0, 1300.0, 0.0])


@pytest.fixture(scope="module")
def design():
    return load_preset()


def _first_solve(counting: CountingSolvers):
    kind, problem, key, w0, p, lbx, ubx, lbg, ubg, lam_x, lam_g, lim = counting.args[0]
    fn = counting.function(kind, problem, key, lim).function
    fn(x0=w0, p=p, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
    return lim, fn.stats()


def test_the_default_passes_no_bound(design):
    c = RNMPC(design, compiler=None)
    assert c.primary_limits is None and c.qp_max_iter is None and c.fallback_max_iter is None
    counting = CountingSolvers()
    c = _ctrl(design, solvers=counting)
    c(Observation(0.0, X, 0, TARGET, (HILL,)))
    assert counting.calls[0] == ("sqp_qrqp", None, False)


def test_the_qp_bound_reaches_the_primary_and_the_cold_solve(design):
    counting = CountingSolvers(fail={"sqp_qrqp"})
    c = _ctrl(design, solvers=counting, qp_max_iter=1)
    c(Observation(0.0, X, 0, TARGET, (HILL,)))
    stages = {s: lim for s, lim, _ in counting.calls}
    assert stages["sqp_qrqp"] == SolveLimits(SQP_MAX_ITER, False, 1)
    assert stages["cold"] == SolveLimits(SQP_MAX_ITER, False, 1)
    # the bound is in the solver: one QP iteration cannot solve this step's QPs, the unbounded can
    bounded = CountingSolvers()
    _ctrl(design, solvers=bounded, qp_max_iter=1)(Observation(0.0, X, 0, TARGET, (HILL,)))
    plain = CountingSolvers()
    _ctrl(design, solvers=plain)(Observation(0.0, X, 0, TARGET, (HILL,)))
    assert _first_solve(plain)[1]["return_status"] == "Solve_Succeeded"
    assert _first_solve(bounded)[1]["return_status"] != "Solve_Succeeded"


def test_the_primary_bound_stops_within_its_iterations(design):
    counting = CountingSolvers()
    c = _ctrl(design, solvers=counting, max_iter=2)
    c(Observation(0.0, X, 0, TARGET, (HILL,)))
    lim, stats = _first_solve(counting)
    assert counting.calls[0][0] == "sqp_qrqp" and lim == SolveLimits(2, False, None)
    assert stats["iter_count"] <= 2


def test_bounded_fallbacks_carry_the_qp_bound_to_sqp_only(design):
    counting = CountingSolvers(fail={"sqp_qrqp", "cold"})
    c = _ctrl(design, solvers=counting, fallback_max_iter=4, qp_max_iter=50)
    c(Observation(0.0, X, 0, TARGET, (HILL,)))
    got = {s: lim for s, lim, _ in counting.calls}
    assert got["cold"] == SolveLimits(4, False, 50)
    assert got["ipopt_warm"] == SolveLimits(4, False, 50)
    # as it acts: IPOPT has no qrqp QPs, so the QP bound drops out
    assert effective_limits("ipopt", got["ipopt_warm"]) == SolveLimits(4, False, None)


@pytest.mark.parametrize(
    ("kind", "limits", "acts"),
    [
        ("sqp_qrqp", SolveLimits(SQP_MAX_ITER, False, QRQP_MAX_ITER), None),
        ("sqp_qrqp", SolveLimits(500, False, 10**6), None),
        ("sqp_qrqp", SolveLimits(500, False, QRQP_MAX_ITER - 1), SolveLimits(SQP_MAX_ITER, False, QRQP_MAX_ITER - 1)),
        ("sqp_qrqp_codegen", SolveLimits(7, False, 100), SolveLimits(7, False, 100)),
        ("sqp_daqp", SolveLimits(SQP_MAX_ITER, False, 100), None),
        ("sqp_daqp_codegen", SolveLimits(9, False, 100), SolveLimits(9, False, None)),
        ("ipopt", SolveLimits(IPOPT_MAX_ITER, False, 5), None),
        ("fatrop", SolveLimits(1, False, 1), None),
    ],
)
def test_effective_limits_of_the_qp_bound(kind, limits, acts):
    assert effective_limits(kind, limits) == acts


def test_a_qp_bound_at_qrqps_own_limit_is_the_same_solver(design):
    c = _ctrl(design)
    tr, key = c._transcription(2), c.config_key(2)
    s = SolverSet(None)
    same = SolveLimits(SQP_MAX_ITER, False, QRQP_MAX_ITER)
    assert s.function("sqp_qrqp", tr, key, same) is s.function("sqp_qrqp", tr, key)
    assert s.function("sqp_qrqp", tr, key, SolveLimits(SQP_MAX_ITER, False, 99)) is not s.function("sqp_qrqp", tr, key)


def test_the_qp_options_carry_the_bound():
    assert sqp_options("qrqp", 12, 7)["qpsol_options"]["max_iter"] == 7
    assert sqp_options("qrqp")["qpsol_options"]["max_iter"] == QRQP_MAX_ITER
    assert sqp_options("qrqp", 12, 7)["max_iter"] == 12
    assert own_max_iter("sqp_daqp") == SQP_MAX_ITER and own_max_iter("ipopt") == IPOPT_MAX_ITER
    assert own_max_iter("fatrop") is None


@pytest.mark.parametrize("name", ["max_iter", "qp_max_iter"])
@pytest.mark.parametrize("bad", [0, -3, 2.5, True, "10"])
def test_the_bounds_must_be_positive_integers(design, name, bad):
    with pytest.raises(DesignError, match=name):
        _ctrl(design, **{name: bad})


@pytest.mark.parametrize("bad", [0, -1, 1.5, False, "3"])
def test_solve_limits_refuse_a_bad_qp_bound(bad):
    with pytest.raises(DesignError, match="qp_max_iter"):
        SolveLimits(10, False, bad)


@pytest.mark.parametrize("solver", ["ipopt", "fatrop", "sqp_daqp"])
def test_a_qp_bound_needs_a_qrqp_solver(design, solver):
    with pytest.raises(DesignError, match="qp_max_iter bounds qrqp"):
        RNMPC(design, solver=solver, qp_max_iter=10, compiler=None)


def test_bounded_work_applies_only_checked_answers_on_the_recorded_loop(design):
    """The preset's recorded real-loop observations: every answer the bounded controller applies
    keeps the tightened circles, the pitch sets and the dynamics (an independent plan check), and
    every call ends in a named stage."""
    rows = json.loads(SEQ.read_text())["observations"]
    c = RNMPC(design, compiler=None, **BOUNDED_WORK)
    stages = {}
    for r in rows:
        obs = Observation(r["t"], np.array(r["state"]), r["waypoint_index"], tuple(r["target"]),
                          tuple(Circle(*x) for x in r["circles"]), r["altitude"])
        out = c(obs)
        stages[out.stage] = stages.get(out.stage, 0) + 1
        if out.status == "ok":
            chk = check_plan(design, out.plan, out.plan_inputs, obs.state, obs.circles,
                             c.position_radii, c.pitch_radii)
            assert chk.ok, (r["t"], chk.worst())
        lim = design.limits
        assert lim.surge_min - 1e-9 <= out.u[0] <= lim.surge_max + 1e-9
        assert abs(out.u[1]) <= lim.pitch_rate_max + 1e-9
    assert set(stages) <= {"sqp_qrqp_codegen", "cold", "ipopt_warm", "shifted_plan", "safe_stop"}, stages
    assert stages.get("sqp_qrqp_codegen", 0) > len(rows) // 2
