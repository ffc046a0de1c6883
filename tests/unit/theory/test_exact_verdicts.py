"""Every closed form's verdict is what its exact margin terms prove, never a float's rounding.

Each case is a condition with a boundary built from binary-exact numbers (an exact tie: the
margin is 0 exactly), so the verdict is known by hand on both sides: at the tie (holds for a
non-strict inequality, fails for a strict one), a few ulps and 1e-15 (relative) either side.
"""

from __future__ import annotations

import math
from fractions import Fraction

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rnmpc_verify import load_preset
from rnmpc_verify.design import Design
from rnmpc_verify.settings import FAILS, HOLDS, INCONCLUSIVE
from rnmpc_verify.theory import registry
from rnmpc_verify.theory.condition import ReadingContext

PRESET = load_preset()


def _design(changes: list[tuple[str, object]]) -> Design:
    d = PRESET
    for k, v in changes:
        d = d.replace(k, v)
    return d


def _around(x: float) -> list[float]:
    """x, 1..3 ulps either side, and x (1 -+ 1e-15)."""
    out, lo, hi = [x], x, x
    for _ in range(3):
        lo, hi = math.nextafter(lo, -math.inf), math.nextafter(hi, math.inf)
        out += [lo, hi]
    return out + [x * (1 - 1e-15), x * (1 + 1e-15)]


# (condition, reading, the other changes, key, tie value, how a key value is written,
#  the verdict at the tie, whether values above the tie hold); each tie is worked out by hand
TIES = [
    # (33): R/(sqrt(3^2 + 4^2) 0.5) = 20/2.5 = 8 = N
    (
        "eq33.horizon",
        "literal",
        [("limits.surge_max", 3.0), ("limits.heave_max", 4.0), ("mpc.dt", 0.5), ("mpc.horizon", 8)],
        "sonar.range",
        20.0,
        None,
        HOLDS,
        True,
    ),
    # structural (33) without heave (r = 0): N u dt + R + d_min = 100 + 15 = l_B + R_sonar
    (
        "eq33.horizon",
        "structural",
        [
            ("limits.heave_max", 0.0),
            ("vehicle.collision_radius", 8.5),
            ("mpc.safe_distance", 6.5),
            ("vehicle.sonar_offset", 5.0),
        ],
        "sonar.range",
        110.0,
        None,
        HOLDS,
        True,
    ),
    # Remark 3: R + d_min + r_4 = 8.5 + 6.5 + 4*2 = 23 = l_B + R_sonar
    (
        "remark3.tightened_sets",
        "structural",
        [("vehicle.collision_radius", 8.5), ("mpc.safe_distance", 6.5), ("vehicle.sonar_offset", 5.0)],
        "sonar.range",
        18.0,
        None,
        HOLDS,
        True,
    ),
    # Remark 3 literal, N = 2: R + d_min + gamma = 8.5 + 6.5 + 0.25 = 15.25 = l_B + R_sonar
    (
        "remark3.tightened_sets",
        "literal",
        [
            ("mpc.horizon", 2),
            ("limits.heave_max", 0.25),
            ("vehicle.collision_radius", 8.5),
            ("mpc.safe_distance", 6.5),
            ("vehicle.sonar_offset", 5.0),
        ],
        "sonar.range",
        10.25,
        None,
        HOLDS,
        True,
    ),
    # Lemma 2: lambda(P) > lambda_max(Q) is strict, P = Q = I/2 is a tie
    ("lemma2.cost_bounds", "literal", [("mpc.Q", [0.5, 0.5, 0.5])], "mpc.P", 0.5, "diag", FAILS, True),
    ("lemma2.cost_bounds", "structural", [("mpc.Q", [0.5, 0.5, 0.5])], "mpc.P", 0.5, "diag", FAILS, True),
    # (21) second: dt^2/2 + q3 + r2 + dt k2 = 0.5 + 0.25 + 0.25 - 1 = 0 (k2 = -1, dt = 1, P = I/2)
    ("eq21.terminal_gains", "literal", [("mpc.R", [1e-4, 0.25])], "mpc.Q", 0.25, "q3", HOLDS, False),
    ("eq21.terminal_gains", "structural", [("mpc.R", [1e-4, 0.25])], "mpc.Q", 0.25, "q3", HOLDS, False),
    # (23) with eps set: eps <= u_bar/|k1| = 20/1280 = 1/64 (no heave: (34) bounds nothing)
    (
        "eq23.terminal_level",
        "literal",
        [("limits.heave_max", 0.0), ("terminal.k1", -1280.0)],
        "terminal.epsilon",
        0.015625,
        None,
        HOLDS,
        False,
    ),
    (
        "eq23.terminal_level",
        "structural",
        [("limits.heave_max", 0.0), ("terminal.k1", -1280.0)],
        "terminal.epsilon",
        0.015625,
        None,
        HOLDS,
        False,
    ),
    # (34) without heave: lambda_max(P) eps^2 - eps_f = 0.5 * 0.25 - 0.125 = 0
    (
        "theorem2.recursive_feasibility",
        "literal",
        [("limits.heave_max", 0.0), ("terminal.epsilon", 0.5)],
        "terminal.epsilon_f",
        0.125,
        None,
        HOLDS,
        False,
    ),
]


def _value(how: str | None, v: float) -> object:
    if how == "diag":
        return [v, v, v]
    if how == "q3":
        return [0.06, 0.06, v]
    return v


@pytest.mark.parametrize(
    "cid,reading,base,key,tie,how,at_tie,above_holds", TIES, ids=[f"{t[0]}[{t[1]}]" for t in TIES]
)
def test_a_closed_form_at_its_exact_boundary(cid, reading, base, key, tie, how, at_tie, above_holds):
    """At a binary-exact tie, within 3 ulps and at 1e-15 of it, the verdict is the exact one,
    and the re-check kernel verifies it."""
    cond = registry.get(cid)
    wrong = []
    for x in _around(tie):
        ctx = ReadingContext(_design([*base, (key, _value(how, x))]), reading)
        got = ctx.result(cond).verdict
        want = at_tie if x == tie else HOLDS if (x > tie) == above_holds else FAILS
        if got != want or _kernel_status(cond, ctx) != "verified":
            wrong.append((x, got, want))
    assert not wrong


def test_the_reported_eq33_tie_fails():
    """Property: the review's design (dt 0.7, N 7, range 98.48878108698472) fails (33) exactly:
    R^2 < N^2 (u^2 + w^2) dt^2 in the decimals' rationals, although the float margin is 0.0."""
    d = _design([("mpc.dt", 0.7), ("mpc.horizon", 7), ("sonar.range", 98.48878108698472)])
    q = lambda v: Fraction(repr(v))  # noqa: E731
    assert q(98.48878108698472) ** 2 < 7**2 * (q(20.0) ** 2 + q(2.0) ** 2) * q(0.7) ** 2
    res = ReadingContext(d, "literal").result(registry.get("eq33.horizon"))
    assert res.verdict == FAILS
    assert "exact" in res.values["exact_verdict"]


def test_eq21_needs_both_gains_negative():
    """(19)'s k1, k2 < 0 is part of (21)'s verdict: with k2 >= 0 the second condition cannot
    hold (q3 > 0), and the exact terms say fails too."""
    for k2 in (0.0, 2.0**-256, 1.0):
        res = ReadingContext(_design([("terminal.k2", k2)]), "literal").result(
            registry.get("eq21.terminal_gains")
        )
        assert res.verdict == FAILS
        assert res.values["sign_ok"] is False


def test_an_unproved_sign_is_inconclusive_with_the_reason(monkeypatch):
    """Where the kernel cannot prove a term's sign, a closed form says inconclusive, with why."""
    from rnmpc_verify.kernel import margins

    monkeypatch.setattr(margins, "term_sign", lambda term: None)
    res = ReadingContext(PRESET, "literal").result(registry.get("eq33.horizon"))
    assert res.verdict == INCONCLUSIVE
    assert "could not be proved" in res.values["exact_verdict"]


# --------------------------------------------------------------------------- recheck agrees


def _kernel_status(cond, ctx) -> str:
    """What ``recheck`` says of the closed form's verdict as check states it."""
    from rnmpc_verify.kernel.claims import RebuiltCondition
    from rnmpc_verify.kernel.recheck import _settle_closed

    res = ctx.result(cond)
    rc = RebuiltCondition(cond.id, cond, ReadingContext(ctx.design, ctx.reading), {}, closed=res)
    return _settle_closed(res.verdict, rc)[0]  # raises Rejected on a verdict it refutes


@st.composite
def boundary_designs(draw):
    """A design put at a float-computed boundary of (33), Remark 3 or (34): the float product
    lands within an ulp or two of the exact tie, on either side."""
    dt = draw(st.sampled_from([0.1, 0.3, 0.7, 1.0, 1.3, 0.35]))
    n = draw(st.integers(2, 9))
    u = draw(st.sampled_from([1.0, 3.0, 7.5, 20.0, 13.7]))
    w = draw(st.sampled_from([0.0, 0.5, 2.0, 4.0, 0.3]))
    ch: list[tuple[str, object]] = [
        ("mpc.dt", dt),
        ("mpc.horizon", n),
        ("limits.surge_max", u),
        ("limits.heave_max", w),
    ]
    which = draw(st.sampled_from(["eq33", "remark3", "theorem2"]))
    nudge = draw(st.integers(-2, 2))
    if which == "eq33":
        x = n * math.sqrt(u * u + w * w) * dt
        key = "sonar.range"
    elif which == "remark3":
        x = 8.76 + 7.0 + (n - 1) * w * dt - 5.2
        key = "sonar.range"
        if not x > 0:
            x = 1.0
    else:
        ch.append(("terminal.epsilon", 0.01))
        x = 0.5 * 0.01 * 0.01
        key = "terminal.epsilon_f"
    for _ in range(abs(nudge)):
        x = math.nextafter(x, math.inf if nudge > 0 else -math.inf)
    return _design([*ch, (key, x)])


@settings(max_examples=25, deadline=None)
@given(boundary_designs())
def test_recheck_never_rejects_a_closed_form_verdict(d):
    """Property: for designs at closed-form boundaries, every closed form's holds / fails is
    the one the re-check kernel proves (verified, never rejected nor left unsettled)."""
    for reading in ("literal", "structural"):
        ctx = ReadingContext(d, reading)
        for cond in registry.conditions():
            if cond.forall:
                continue
            status = _kernel_status(cond, ctx)
            assert status == "verified", (cond.id, reading, ctx.result(cond).values.get("exact_verdict"))
