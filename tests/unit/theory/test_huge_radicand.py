"""A square root of a huge rational is never formed by sympy (it factors the radicand, and every
product holding the root factors it again): on such a design eq23's exact margin is built from
unformed powers and settled by the kernel's enclosures, with the verdict the formed roots give.

The design is one that ``bench_check.py --designs 20`` drew: its (34) root in the literal reading
has a 39 021-bit radicand, and ``check`` ran eight minutes in sympy's factoring before.
"""

from __future__ import annotations

import sympy as sp

from rnmpc_verify.design import design_from_dict, load_preset
from rnmpc_verify.kernel.margins import settle
from rnmpc_verify.theory import registry
from rnmpc_verify.theory.condition import ReadingContext
from rnmpc_verify.theory.eq23 import _eps_f_terms
from rnmpc_verify.theory.exact import SQRT_FACTOR_BITS, radicand_too_large

HUGE = {
    "name": "any_design",
    "vehicle": {"collision_radius": 1.0, "sonar_offset": 1.0},
    "limits": {
        "surge_min": 0.0,
        "surge_max": 6.470872989096305,
        "pitch_rate_max_deg": 0.001232503323962704,
        "pitch_max_deg": 0.2,
        "heave_max": 0.0011907993772728375,
    },
    "mpc": {
        "dt": 0.027074017817710704,
        "horizon": 188,
        "Q": [
            [0.0019291931558104165, -0.0001858829565362628, -7.598715024878991e-06],
            [-0.0001858829565362628, 0.00042356979383447265, 0.00042357597151069165],
            [-7.598715024878991e-06, 0.00042357597151069165, 0.02119314698462508],
        ],
        "R": [[2.470299482495068e-09, 0.0], [0.0, 2.6048895581789182e-08]],
        "P": [4.935015821586501, 0.166781467356244, 1.0],
        "safe_distance": 0.0,
    },
    "terminal": {"k1": 0.2179582688628068, "k2": 0.0, "pitch_max_deg": 1.0000000000000002e-06, "epsilon_f": 1.0},
}


def _design():
    raw = load_preset().raw
    for section, values in HUGE.items():
        raw[section] = values if not isinstance(values, dict) else {**raw.get(section, {}), **values}
    raw["sonar"] = {**raw["sonar"], "half_swath_deg": 2.5, "beam_step_deg": 0.005, "range": 0.023561000190345197,
                    "rate_hz": 21.160887045346204}
    raw["mission"] = {**raw["mission"], "start": [-0.2469296270483693, 0.6932885493494646, -0.2],
                      "waypoints": [[0.7137763852136368, 0.6932885493494646]], "arrival_radius": 48230.22125815788,
                      "workspace": [[-0.2469296270483693, 0.7530703729516307],
                                    [0.6932885493494646, 1.6932885493494645]]}
    return design_from_dict(raw)


def test_the_bound_on_a_radicand():
    assert not radicand_too_large(sp.Rational(2**SQRT_FACTOR_BITS - 1, 3))
    assert radicand_too_large(sp.Rational(2**SQRT_FACTOR_BITS, 3))
    assert radicand_too_large(sp.Rational(3, 2**SQRT_FACTOR_BITS))
    assert not radicand_too_large(sp.Symbol("x") ** 2)
    assert not radicand_too_large(sp.sqrt(2) * 2**600)


def test_unformed_roots_settle_as_the_formed_ones():
    """The terms built unformed prove the same verdict as the terms sympy forms, where both can
    be built (a radicand just past the bound, and small ones)."""
    big = sp.Rational(2**600 + 1, 3**100)
    for k, alpha, roots, highs in [
        (sp.Rational(1, 3), sp.Rational(2), [big, sp.Rational(5, 7)], [sp.Rational(10**95)]),
        (sp.Rational(1, 3), sp.Rational(2), [big, sp.Rational(5, 7)], [sp.Rational(10**85)]),
        (sp.Rational(0), sp.Rational(3), [sp.Rational(5), sp.Rational(7, 3), sp.Rational(1, 9)], [sp.Rational(1)]),
    ]:
        with sp.evaluate(False):
            unformed = _eps_f_terms([], list(highs), k, alpha, roots)
        lows = [(k + sp.sqrt(roots[0])) / (2 * alpha), sp.sqrt(roots[1])]
        his = list(highs) + [sp.sqrt(r) for r in roots[2:]]
        formed = [h for h in his] + [h - lo for h in his for lo in lows]
        assert [float(t.value) for t in unformed] == [float(f) for f in formed]
        assert settle(unformed)[0] == settle(formed)[0]
    assert settle(_eps_f_terms([], [sp.Rational(10**95)], sp.Rational(1, 3), sp.Rational(2), [big, 1]))[0] == "holds"


def test_a_design_with_a_huge_radicand_gets_its_exact_verdict():
    d = _design()
    cond = registry.get("eq23.terminal_level")
    ctx = ReadingContext(d, "literal")
    terms = cond.exact_margins(ctx)
    roots = [a for t in terms for a in sp.preorder_traversal(t.value)
             if isinstance(a, sp.Pow) and a.exp == sp.S.Half and radicand_too_large(a.base)]
    assert roots, "the literal reading's (34) root is past the bound: built unformed"
    res = ctx.result(cond)
    assert res.verdict == "fails" and "exact_verdict" not in res.values  # the floats' verdict, proved
