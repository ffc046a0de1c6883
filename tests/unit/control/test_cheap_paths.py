"""The cheap paths of the RNMPC chain and the bounded fallbacks, by work counts (never by time).

* the certified safe stop and the shifted plan are checks and copies: no solver runs;
* their scalar rollouts and the one-reduction answer check give exactly the numbers of the
  array forms they replaced;
* ``fallback_max_iter`` bounds each fallback's iterations (read from the solver's own
  statistics) and starts the warm IPOPT fallback from the previous answer's multipliers.
"""

from __future__ import annotations

import numpy as np
import pytest

from rnmpc_verify.control.base import Circle, Observation
from rnmpc_verify.control.fallback import safe_plan, shifted_plan
from rnmpc_verify.control.rnmpc import RNMPC
from rnmpc_verify.control.safe import safe_command
from rnmpc_verify.control.solvers import IPOPT_MAX_ITER, SQP_MAX_ITER, Solve, SolveLimits, SolverSet
from rnmpc_verify.control.transcription import PlanCheck, Transcription
from rnmpc_verify.design import load_preset
from rnmpc_verify.errors import DesignError
from rnmpc_verify.model import nominal_numpy

TARGET = (1600.0, 1300.0, 0.0)
HILL = Circle(300.0, 1340.0, 30.0)


@pytest.fixture(scope="module")
def design():
    return load_preset()


class CountingSolvers(SolverSet):
    """Counts every solve (stage, limits, whether multipliers came in); ``fail`` makes the named
    stages fail so that the chain goes on (an injected failure: the controller has no hook)."""

    def __init__(self, fail=()):
        super().__init__(None)
        self.fail = frozenset(fail)
        self.calls: list[tuple[str, SolveLimits | None, bool]] = []
        self.args: list[tuple] = []

    def solve(self, stage, kind, problem, key, w0, p, lbx, ubx, lbg, ubg, lam_x, lam_g, *limits):
        lim = limits[0] if limits else None
        self.calls.append((stage, lim, lam_x is not None))
        self.args.append((kind, problem, key, w0, p, lbx, ubx, lbg, ubg, lam_x, lam_g, lim))
        if stage in self.fail:
            return Solve(None, None, None, "injected failure", 0.0)
        return super().solve(stage, kind, problem, key, w0, p, lbx, ubx, lbg, ubg, lam_x, lam_g, *limits)


def _ctrl(design, **kw) -> RNMPC:
    kw.setdefault("solver", "sqp_qrqp")
    kw.setdefault("compiler", None)
    return RNMPC(design, **kw)


def test_the_certified_safe_stop_and_the_shifted_plan_run_no_solver(design):
    counting = CountingSolvers()
    c = _ctrl(design, solvers=counting)
    x = np.array([200.0, 1300.0, 0.0])
    out = c(Observation(0.0, x, 0, TARGET, (HILL,)))
    assert out.status == "ok" and len(counting.calls) == 1
    # a circle right below: every surge puts x_1 inside it (the step-1 certificate), so the
    # previous plan is shifted (a copy and a check) and then the safe command is held
    below = (Circle(x[0], x[1] + 30.0, 20.0),)
    stages = []
    for k in range(design.mpc.horizon + 1):
        o = c(Observation(1.0 + k, x, 0, TARGET, below))
        stages.append(o.stage)
        assert o.solves == 0 and any(e.startswith("infeasible_step1:") for e in o.events)
    assert stages[0] == "shifted_plan" and stages[-1] == "safe_stop"
    assert len(counting.calls) == 1  # no solver ran after the first call


@pytest.mark.parametrize("seed", range(4))
def test_the_scalar_rollouts_are_the_array_rollouts_bitwise(design, seed):
    rng = np.random.default_rng(seed)
    N, dt, lim = design.mpc.horizon, design.mpc.dt, design.limits
    for _ in range(25):
        x0 = np.array([rng.uniform(0, 4000), rng.uniform(1000, 1500), rng.uniform(-0.3, 0.3)])
        plan, inputs = safe_plan(design, x0)
        ref = [x0]
        for i in range(N):
            u = safe_command(design, float(ref[-1][2]))
            np.testing.assert_array_equal(inputs[i], u)
            ref.append(nominal_numpy(ref[-1], u, dt))
        np.testing.assert_array_equal(plan, np.array(ref))
        prev = np.column_stack([rng.uniform(lim.surge_min, lim.surge_max, N),
                                rng.uniform(-lim.pitch_rate_max, lim.pitch_rate_max, N)])
        got = shifted_plan(design, prev, 0, x0, ())
        assert got is not None
        ref = [x0]
        for i in range(N):
            u = prev[i + 1] if i + 1 < N else safe_command(design, float(ref[-1][2]))
            np.testing.assert_array_equal(got[1][i], u)
            ref.append(nominal_numpy(ref[-1], u, dt))
        np.testing.assert_array_equal(got[0], np.array(ref))


def _groupwise_check(tr: Transcription, g, w, lbx, ubx, lbg, x0, tol) -> PlanCheck:
    """The answer check one group at a time, as it was written before the one-reduction form."""
    lo = np.maximum(lbx - w, w - ubx)
    return PlanCheck(
        initial=float(np.max(np.abs(w[tr.ix[0]] - x0))),
        dynamics=float(np.max(np.abs(g[tr.ig_dyn]))),
        surge=float(max(0.0, np.max(lo[tr.iu[:, 0]]))),
        pitch_rate=float(max(0.0, np.max(lo[tr.iu[:, 1]]))),
        pitch=float(max(0.0, np.max(lo[tr.ix[1:, 2]]))),
        obstacle=float(max(0.0, np.max(lbg[tr.ig_obs] - g[tr.ig_obs]))),
        terminal=0.0,
        finite=bool(np.all(np.isfinite(g))),
        tol=tol,
    )


def test_the_answer_check_is_the_groupwise_check(design):
    c = _ctrl(design)
    rng = np.random.default_rng(7)
    for M in c.buckets:
        tr = c._transcription(M)
        gfun = c.gfun(M)
        for n_used in range(M + 1):
            x0 = np.array([500.0, 1300.0, 0.1])
            circles = [(0.0, Circle(520.0 + 30 * m, 1340.0, 10.0 + m), 25.76 + m) for m in range(n_used)]
            p, lbg, ubg = c._parameters(tr, x0, np.array(TARGET), circles)
            lbx, ubx = tr.lbx.copy(), tr.ubx.copy()
            lbx[tr.ix[0]] = ubx[tr.ix[0]] = x0
            for scale in (0.0, 1.0, 30.0):
                w = c.warm_guess(tr, x0) + scale * rng.standard_normal(tr.nx)
                got = tr.check(gfun, w, p, lbx, ubx, lbg, ubg, x0, False, 1e-6)
                (g,), _ = gfun(w, p)
                assert got == _groupwise_check(tr, g, w, lbx, ubx, lbg, x0, 1e-6)


def test_bounded_fallbacks_stop_within_their_iterations(design):
    bound = 3
    counting = CountingSolvers(fail={"sqp_qrqp"})
    c = _ctrl(design, solvers=counting, fallback_max_iter=bound)
    x = np.array([200.0, 1300.0, 0.0])
    # the first call's primary fails on purpose: the cold fallback runs, bounded
    c(Observation(0.0, x, 0, TARGET, (HILL,)))
    counting.fail = frozenset({"sqp_qrqp", "cold"})
    out = c(Observation(1.0, x, 0, TARGET, (HILL,)))
    stages = [s for s, _, _ in counting.calls]
    assert stages[0] == "sqp_qrqp" and "ipopt_warm" in stages, (stages, out.events)
    for (stage, lim, warm), args in zip(counting.calls, counting.args, strict=True):
        if stage == "sqp_qrqp":
            assert lim is None  # the primary keeps its own limit
            continue
        # only the warm IPOPT fallback starts from multipliers, once a checked answer left some
        assert lim == SolveLimits(bound, warm_start=warm) and (not warm or stage == "ipopt_warm")
        if stage in counting.fail:
            continue
        kind, problem, key, w0, p, lbx, ubx, lbg, ubg, lam_x, lam_g, lim = args
        fn = counting.function(kind, problem, key, lim).function
        kw = {"x0": w0, "p": p, "lbx": lbx, "ubx": ubx, "lbg": lbg, "ubg": ubg}
        if lam_x is not None:
            kw |= {"lam_x0": lam_x, "lam_g0": lam_g}
        fn(**kw)
        assert fn.stats()["iter_count"] <= bound, stage


def test_the_warm_ipopt_fallback_starts_from_the_previous_multipliers_only_when_asked(design):
    x = np.array([200.0, 1300.0, 0.0])
    seen = {}
    for mult in (False, True):
        counting = CountingSolvers()
        c = _ctrl(design, solvers=counting, fallback_max_iter=5, fallback_multipliers=mult)
        c(Observation(0.0, x, 0, TARGET, (HILL,)))  # a checked primary answer: multipliers kept
        counting.fail = frozenset({"sqp_qrqp", "cold"})
        c(Observation(1.0, x, 0, TARGET, (HILL,)))
        seen[mult] = [(s, lim, lam) for s, lim, lam in counting.calls if s == "ipopt_warm"]
    assert seen[False] == [("ipopt_warm", SolveLimits(5, False), False)]
    assert seen[True] == [("ipopt_warm", SolveLimits(5, True), True)]


def test_a_bound_at_the_solvers_own_limit_is_the_same_solver(design):
    """No second solver (no second compile) for a bound that changes nothing."""
    c = _ctrl(design)
    tr, key = c._transcription(2), c.config_key(2)
    s = SolverSet(None)
    assert s.function("sqp_qrqp", tr, key, SolveLimits(SQP_MAX_ITER)) is s.function("sqp_qrqp", tr, key)
    assert s.function("sqp_qrqp", tr, key, SolveLimits(500)) is s.function("sqp_qrqp", tr, key)
    assert s.function("ipopt", tr, key, SolveLimits(IPOPT_MAX_ITER)) is s.function("ipopt", tr, key)
    assert s.function("ipopt", tr, key, SolveLimits(IPOPT_MAX_ITER - 1)) is not s.function("ipopt", tr, key)
    assert s.function("ipopt", tr, key, SolveLimits(500, True)) is not s.function("ipopt", tr, key)


@pytest.mark.parametrize("bad", [0, -3, 2.5, True, "10"])
def test_fallback_max_iter_must_be_a_positive_integer(design, bad):
    with pytest.raises(DesignError, match="fallback_max_iter"):
        _ctrl(design, fallback_max_iter=bad)
