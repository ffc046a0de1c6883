"""Theorem 1 (terminal invariance, Eqs. 19-23) as obligations: preset statuses, and the
successor that leaves the cone of (22) re-computed from the model with mpmath intervals."""

from __future__ import annotations

import mpmath
import sympy as sp
from proof_helpers import assert_expected

from rnmpc_verify import load_preset, model

EXPECTED = {"theorem1.eq20": "held", "theorem1.eq21_first": "held",
            "theorem1.eq21_second": "held", "theorem1.cross_term": "held", "theorem1.cone": "held",
            "theorem1.no_theta_cross_terms": "held", "theorem1.level_chain": "held",
            "theorem1.terminal_in_phi": "held", "theorem1.successor_in_22": "fails"}


def test_preset(preset_run) -> None:  # noqa: ANN001
    assert_expected(preset_run, "Theorem 1", EXPECTED)


def _iv(v: sp.Expr) -> mpmath.iv.mpf:
    """An exact rational as an mpmath interval (independent of the toolkit's arb helper)."""
    v = sp.Rational(v)
    return mpmath.iv.mpf(int(v.p)) / int(v.q)


def test_successor_counterexample_recomputed(preset_run) -> None:  # noqa: ANN001
    """Property: the exhibit x = x_l + e is in Phi and (22) and f(x, kappa(x)) leaves the cone,
    recomputed with the model's nominal map (5), the preset's gains and mpmath intervals."""
    cx = preset_run.result("theorem1.successor_in_22").exhibit()
    d = load_preset()
    e, theta = cx["e"], cx["theta"]
    assert cx["leg"] == 0 and d.mission.reference_pitches()[0] == 0  # theta_l = 0: theta = e_theta
    from rnmpc_verify.theory.eq23 import terminal_parameters

    eps = sp.Rational(terminal_parameters(d, "literal").epsilon)  # the toolkit's eps (5 deg)
    ex_, ez, eth = (sp.Rational(v) for v in e)
    assert ex_**2 + ez**2 + eth**2 <= eps**2  # in Phi
    assert eth == sp.Rational(theta) and 4 * ez**2 <= ex_**2 and ex_ <= 0 and -theta * ez <= 0
    mpmath.iv.prec = 200
    th = _iv(theta)
    u = d.terminal.k1 * _iv(ex_)  # kappa's surge (19)
    f = model.nominal_map()  # x + dt J(x, u) of (5): the next error is e + dt J
    xs, zs, ths = model.X_SYM
    assert sp.expand(f[0] - xs - model.DT_SYM * model.U_SYM[0] * sp.cos(ths)) == 0
    assert sp.expand(f[1] - zs + model.DT_SYM * model.U_SYM[0] * sp.sin(ths)) == 0
    ex_n = _iv(ex_) + d.mpc.dt * u * mpmath.iv.cos(th)
    ez_n = _iv(ez) - d.mpc.dt * u * mpmath.iv.sin(th)
    assert (4 * ez_n**2 - ex_n**2).a > 0  # x+ off the cone of (22), certainly
