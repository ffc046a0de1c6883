"""Kill tests of mutmut's mutants of the kernel's document re-checks and helpers
(``.ci/mutation kernel_docs``): ``kernel/box.py`` (the re-check of ``check --box`` documents and
the one derivation of every box claim), ``kernel/tolerance.py`` (the re-check of ``tolerance``
documents), ``kernel/shape.py`` (the keys an evidence object may hold) and ``kernel/printing.py``
(sympy's texts, each shared subexpression printed once).

Each test says what the mutant would get wrong: a box claim it would derive too wide or too
narrow, a forged box or tolerance document it would accept, an honest one it would reject, a
key of unknown meaning it would carry through, a text that is not sympy's. The documents are
small (one probe of the paper preset's closed-form conditions; a tolerance of the horizon) and
built once per process (a module-level cache, not a fixture: mutmut forks each mutant from a
process that already ran these tests, so they are built by the real code, and only the re-check
runs under the mutant).
"""

from __future__ import annotations

import copy
import json
import math
from dataclasses import dataclass
from types import SimpleNamespace
from typing import Any

import pytest
import sympy as sp

from rnmpc_verify.errors import CertificateError
from rnmpc_verify.kernel import box as kbox
from rnmpc_verify.kernel import shape
from rnmpc_verify.kernel.box import (
    CLOSED_FORM,
    MONOTONE,
    NONE,
    POINT,
    Box,
    BoxError,
    Route,
    check_box_spec,
    derive,
    exact,
    parse_box,
    recheck_box_document,
    route_of,
)
from rnmpc_verify.kernel.expr import LimitError
from rnmpc_verify.kernel.printing import srepr, sstr
from rnmpc_verify.kernel.recheck import REJECTED, VERIFIED, Line
from rnmpc_verify.kernel.tolerance import is_tolerance_document, recheck_tolerance_document
from rnmpc_verify.settings import READINGS

W = "limits.heave_max"
EQ33, R3, P1, L1 = "eq33.horizon", "remark3.tightened_sets", "property1.lipschitz", "lemma1.prediction_error"
_CACHE: dict[str, Any] = {}


def _paper() -> Any:
    if "paper" not in _CACHE:
        from rnmpc_verify import load_preset

        _CACHE["paper"] = load_preset("tase2024")
    return _CACHE["paper"]


def _box_doc() -> dict[str, Any]:
    """[1, 2] of w_bar, one probe (at 2): eq33 (closed form) and property1 (monotone) hold over
    the box, remark3 (no route) fails at 2 in the literal reading, lemma1 is inconclusive."""
    if "box" not in _CACHE:
        from rnmpc_verify.box import box_check
        from rnmpc_verify.documents.box import box_document

        b = box_check(_paper(), Box(W, 1.0, 2.0), conditions=[EQ33, R3])
        _CACHE["box"] = json.loads(json.dumps(box_document(b)))
    return copy.deepcopy(_CACHE["box"])


def _tol_doc() -> dict[str, Any]:
    """The horizon's tolerance for eq33 (structural): N = 5 holds, 6 is refuted, 0 invalid."""
    if "tol" not in _CACHE:
        from rnmpc_verify.documents.tolerance import tolerance_document
        from rnmpc_verify.tolerance import tolerance

        t = tolerance(_paper(), ["mpc.horizon"], [EQ33], ("structural",), steps=4, bisections=2)
        _CACHE["tol"] = json.loads(json.dumps(tolerance_document(t)))
    return copy.deepcopy(_CACHE["tol"])


@dataclass(frozen=True)
class _Spec:
    id: str
    depends_on: tuple[str, ...] = ()


# --------------------------------------------------------------------------- printing


def test_the_printers_give_sympys_text_of_a_shared_dag() -> None:
    x, y = sp.symbols("x y")
    a = sp.sin(x) + y**2
    b = a * a + sp.Float("0.5") * a
    for t in (a, b, b + 1, sp.Rational(1, 3) * b - a, sp.Tuple(a, b, a), x, sp.Float("0.25"), sp.Integer(3)):
        assert srepr(t) == sp.srepr(t)
        assert sstr(t) == str(t)
    assert srepr(1) == sp.srepr(1) and sstr("a") == "a"


def test_the_printers_remember_by_identity_and_the_order_is_sympys_default() -> None:
    # one printer prints two equal-but-distinct objects each by its own text; the memo is per call
    x = sp.Symbol("x")
    e = sp.Add(x**2, x, sp.Integer(1), evaluate=False)
    assert sstr(e) == str(e) and sstr(e) != "1 + x + x**2"
    p = sp.Symbol("p", positive=True)
    q = sp.Symbol("p")
    assert srepr(sp.Tuple(p + 1, q + 1)) == sp.srepr(sp.Tuple(p + 1, q + 1))
    assert sstr(x / 3 + sp.Rational(1, 2)) == "x/3 + 1/2"


def test_the_printers_remember_each_non_atomic_subexpression_with_its_object() -> None:
    # the memo is what makes a DAG print in linear time: each distinct non-atomic subexpression
    # once, kept with its object (so its id is not reused), and a remembered text is used again
    from rnmpc_verify.kernel import printing

    x, y = sp.symbols("x y")
    a = sp.sin(x) + y**2
    b = a * a + sp.Float("0.5") * a + sp.cos(a)
    subs = {id(e): e for e in sp.preorder_traversal(b) if e.args}
    for cls, text in ((printing._Str, str), (printing._Repr, sp.srepr)):
        p = cls()
        assert p.doprint(b) == text(b)
        assert set(p._memo) == set(subs)
        assert all(p._memo[k][0] is e and p._memo[k][1] == text(e) for k, e in subs.items())
        # sympy's cache may hand back an equal object made earlier: seed the one that is printed
        target = b + 1
        seed = next(e for e in sp.preorder_traversal(target) if e == a)
        p = cls()
        p._memo[id(seed)] = (seed, "SEEN")
        got = p.doprint(target)
        assert "SEEN" in got and text(a) not in got
        p = cls()
        p._memo[id(seed)] = (sp.Integer(7), "SEEN")  # another object under the id: not its text
        assert p.doprint(seed) == text(a)


# --------------------------------------------------------------------------- the box itself


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("limits.heave_max", "--box 'limits.heave_max': write KEY=LO:HI, e.g. limits.heave_max=1.5:2.0"),
        ("limits.heave_max=1", "--box 'limits.heave_max=1': write KEY=LO:HI, e.g. limits.heave_max=1.5:2.0"),
        ("=1:2", "--box '=1:2': write KEY=LO:HI, e.g. limits.heave_max=1.5:2.0"),
        ("mpc.dt=0.5:1", "--box mpc.dt: a box may span limits.heave_max (no other key has a route yet)"),
        ("limits.heave_max=a:2", "--box 'limits.heave_max=a:2': LO and HI must be numbers"),
        ("limits.heave_max=1:b", "--box 'limits.heave_max=1:b': LO and HI must be numbers"),
        ("limits.heave_max=nan:2", "--box limits.heave_max: LO and HI must be finite, got nan:2"),
        ("limits.heave_max=1:inf", "--box limits.heave_max: LO and HI must be finite, got 1:inf"),
        ("limits.heave_max=2:1", "--box limits.heave_max: LO = 2.0 > HI = 1.0"),
    ],
)
def test_parse_box_says_what_is_wrong(text: str, message: str) -> None:
    with pytest.raises(BoxError) as exc:
        parse_box(text)
    assert str(exc.value) == message


def test_parse_box_reads_the_key_and_both_ends() -> None:
    assert parse_box("limits.heave_max=1.5:2") == Box(W, 1.5, 2.0)
    assert parse_box("limits.heave_max=2:2") == Box(W, 2.0, 2.0)
    assert parse_box("limits.heave_max=-1e3:1e3") == Box(W, -1000.0, 1000.0)


def test_parse_box_hi_keeps_the_rest_after_the_first_colon() -> None:
    with pytest.raises(BoxError, match="LO and HI must be numbers"):
        parse_box("limits.heave_max=1:2:3")


@pytest.mark.parametrize(
    ("key", "lo", "hi", "message"),
    [
        ("mpc.dt", 1.0, 2.0, "--box mpc.dt: a box may span limits.heave_max"),
        ("limits.nothing", 1.0, 2.0, "--box limits.nothing: a box may span limits.heave_max"),
        (W, 1, 2.0, "--box limits.heave_max: the ends must be finite numbers"),
        (W, 1.0, 2, "--box limits.heave_max: the ends must be finite numbers"),
        (W, math.nan, 2.0, "--box limits.heave_max: the ends must be finite numbers"),
        (W, 1.0, math.inf, "--box limits.heave_max: the ends must be finite numbers"),
        (W, -math.inf, 2.0, "--box limits.heave_max: the ends must be finite numbers"),
        (W, 3.0, 2.0, "--box limits.heave_max: LO = 3.0 > HI = 2.0"),
    ],
)
def test_check_box_spec_says_what_is_wrong(key: str, lo: float, hi: float, message: str) -> None:
    with pytest.raises(BoxError) as exc:
        check_box_spec(_paper(), key, lo, hi)
    assert str(exc.value) == message


def test_check_box_spec_needs_a_number_of_the_file_and_valid_ends() -> None:
    from rnmpc_verify.design import design_from_dict

    d = _paper()
    check_box_spec(d, W, 0.0, 1e30)  # both ends of the valid range
    check_box_spec(d, W, 2.0, 2.0)
    for bad in (True, "2", None):
        raw = copy.deepcopy(d.raw)
        raw["limits"]["heave_max"] = bad
        fake = SimpleNamespace(raw=raw, replace=d.replace)
        with pytest.raises(BoxError) as exc:
            check_box_spec(fake, W, 1.0, 2.0)
        assert str(exc.value) == "--box limits.heave_max: the design file has no number at limits.heave_max"
    raw = copy.deepcopy(d.raw)
    raw["limits"] = 3  # not a table
    with pytest.raises(BoxError, match="no number at"):
        check_box_spec(SimpleNamespace(raw=raw, replace=d.replace), W, 1.0, 2.0)
    raw = copy.deepcopy(d.raw)
    raw["limits"]["heave_max"] = 2  # an integer of the file is a number
    check_box_spec(design_from_dict(raw, source="test"), W, 1.0, 2.0)
    for lo, hi, end in ((1e-300, 2.0, "1e-300"), (1.0, 1e31, "1e+31"), (-1.0, 2.0, "-1.0")):
        with pytest.raises(BoxError) as exc:
            check_box_spec(d, W, lo, hi)
        msg = str(exc.value)
        assert msg.startswith(f"--box limits.heave_max: {end} is outside the key's valid range (")
        assert msg.endswith(")") and "heave_max" in msg[len("--box limits.heave_max: ") + len(end) :]


def test_exact_is_the_decimal_of_the_file() -> None:
    assert exact(0.1) == sp.Rational(1, 10) and exact(2) == 2 and isinstance(exact(2), sp.Rational)
    assert exact(1e-300) == sp.Rational(1, 10**300)


# --------------------------------------------------------------------------- routes


class _Cond(SimpleNamespace):
    def monotone_in(self, key: str) -> Any:
        return self.mono

    def boundary(self, ctx: Any, key: str) -> Any:
        if isinstance(self.bound, BaseException):
            raise self.bound
        return self.bound


def _cond(mono: Any = None, forall: bool = False, bound: Any = None) -> _Cond:
    return _Cond(mono=mono, forall=forall, bound=bound)


def test_a_one_value_box_is_routed_by_its_point() -> None:
    r = route_of(_cond(), _paper(), "literal", W, 2.0, 2.0)
    assert r == Route(POINT, ("the box is one value: its check decides",))


def test_the_monotone_route_and_its_refusals() -> None:
    from rnmpc_verify.theory.monotone import Monotone, Rate

    d = _paper()
    rising = Monotone(W, "an argument", lambda d, s: (Rate("r", s**2),), fixed="at hi")
    r = route_of(_cond(rising, forall=True), d, "literal", W, 1.0, 2.0)
    assert r.kind == MONOTONE and r.fixed == "at hi" and r.margins == ()
    assert r.notes == ("an argument", "r = w_bar**2: d/dw_bar = 2*w_bar >= 0 on the box (arb)")
    falling = Monotone(W, "an argument", lambda d, s: (Rate("f", 3 - s),))
    r = route_of(_cond(falling), d, "literal", W, 1.0, 2.0)
    assert r == Route(
        NONE,
        (
            "its rates are not proved monotone on the box",
            "f = 3 - w_bar: d/dw_bar = -1 not proved >= 0 on the box",
        ),
    )
    # the rates are certified on the box's exact ends: w^2 rises on [1/2, 2], not on [-1, 2]
    assert route_of(_cond(rising), d, "literal", W, 0.5, 2.0).kind == MONOTONE
    assert route_of(_cond(rising), d, "literal", W, -1.0, 2.0).kind == NONE
    assert route_of(_cond(rising), d, "literal", W, -1.0, -0.5).kind == NONE
    dip = Monotone(W, "a", lambda d, s: (Rate("t", (s - sp.Rational(3, 2)) ** 2),))
    assert route_of(_cond(dip), d, "literal", W, 1.6, 2.0).kind == MONOTONE
    assert route_of(_cond(dip), d, "literal", W, 1.0, 1.4).kind == NONE
    away = Monotone(W, "a", lambda d, s: (Rate("r", s),), applies=lambda design: "a reason")
    r = route_of(_cond(away, bound=([sp.Integer(1)], None)), d, "literal", W, 1.0, 2.0)
    assert r == Route(NONE, ("its monotonicity in limits.heave_max does not cover this design: a reason",))


def test_the_closed_form_route_takes_the_margins_in_the_keys_symbol_only() -> None:
    from rnmpc_verify.theory.monotone import key_symbol

    d, w = _paper(), key_symbol(W)
    none = Route(NONE, ("no route over a box of limits.heave_max: the condition declares none",))
    m = [3 - w, w**2 + 1]
    r = route_of(_cond(bound=(m, w)), d, "literal", W, 1.0, 2.0)
    assert r == Route(CLOSED_FORM, ("margin 3 - w_bar >= 0", "margin w_bar**2 + 1 >= 0"), tuple(m))
    assert route_of(_cond(bound=([sp.Integer(2)], w)), d, "literal", W, 1.0, 2.0).kind == CLOSED_FORM
    x = sp.Symbol("x")
    for bound in (
        ([3 - x], x),  # another symbol
        ([3 - w, x], w),  # a margin that reads another symbol
        ([x - w], w),
        (m, sp.Symbol("w_bar")),  # not the theory's symbol (its assumptions differ)
        None,
        ArithmeticError("a"),
        ValueError("b"),
        TypeError("c"),
    ):
        assert route_of(_cond(bound=bound), d, "literal", W, 1.0, 2.0) == none, bound
    assert route_of(_cond(bound=(m, w), forall=True), d, "literal", W, 1.0, 2.0) == none
    with pytest.raises(KeyError):
        route_of(_cond(bound=KeyError("d")), d, "literal", W, 1.0, 2.0)


def test_the_boundary_is_asked_in_the_reading_and_for_the_key() -> None:
    from rnmpc_verify.theory.monotone import key_symbol

    seen = []

    class Cond(_Cond):
        def boundary(self, ctx: Any, key: str) -> Any:
            seen.append((ctx.reading, ctx.design is _paper(), key))
            return ([key_symbol(W)], key_symbol(W))

        def monotone_in(self, key: str) -> Any:
            seen.append(key)
            return None

    route_of(Cond(forall=False), _paper(), "structural", W, 1.0, 2.0)
    assert seen == [W, ("structural", True, W)]


# --------------------------------------------------------------------------- the derivation


def test_intervals_intersect_and_merge_at_their_touching_ends() -> None:
    assert kbox._intersect([(1.0, 2.0)], [(2.0, 3.0)]) == [(2.0, 2.0)]
    assert kbox._intersect([(1.0, 2.0)], [(2.5, 3.0)]) == []
    assert kbox._intersect([(1.0, 3.0), (0.0, 1.5)], [(1.0, 2.0)]) == [(1.0, 1.5), (1.0, 2.0)]
    assert kbox._intersect([(0.0, 4.0)], [(3.0, 5.0), (1.0, 2.0), (1.0, 2.0)]) == [(1.0, 2.0), (3.0, 4.0)]
    assert kbox._merge([(2.0, 3.0), (1.0, 2.0)]) == [(1.0, 3.0)]
    assert kbox._merge([(1.0, 1.5), (2.0, 3.0)]) == [(1.0, 1.5), (2.0, 3.0)]
    assert kbox._merge([(1.0, 3.0), (1.5, 2.0)]) == [(1.0, 3.0)]
    assert kbox._merge([(1.0, 2.0), (1.5, 4.0), (5.0, 5.0)]) == [(1.0, 4.0), (5.0, 5.0)]
    assert kbox._merge([]) == []


def test_the_route_kinds_are_named() -> None:
    assert (POINT, MONOTONE, CLOSED_FORM, NONE) == ("point", "monotone", "closed_form", "none")
    assert (kbox.HOLDS, kbox.FAILS, kbox.UNDECIDED, kbox.NOT_ESTABLISHED) == (
        "holds",
        "fails",
        "inconclusive",
        "not established",
    )
    assert kbox.KEYS == (W,)


def _one(route: Route, verdicts: dict[float, str], lo: float = 1.0, hi: float = 3.0) -> dict[str, Any]:
    (e,) = derive(
        [_Spec("a")], {("a", "s"): route}, W, lo, hi, {v: {("a", "s"): x} for v, x in verdicts.items()}
    )
    return e


def _entry(
    route: str,
    verdict: str,
    claim: str,
    claim_holds_on: list,
    holds_on: list,
    fails_on: list,
    refuted_at: float | None,
    notes: tuple[str, ...] = ("n",),
    fixed: str = "",
) -> dict[str, Any]:
    return {
        "condition": "a",
        "reading": "s",
        "route": route,
        "route_notes": list(notes),
        "fixed": fixed,
        "verdict": verdict,
        "claim": claim,
        "claim_holds_on": claim_holds_on,
        "holds_on": holds_on,
        "fails_on": fails_on,
        "refuted_at": refuted_at,
    }


def test_the_point_route_is_its_one_check() -> None:
    r = Route(POINT, ("n",))
    assert _one(r, {2.0: "holds"}, 2.0, 2.0) == _entry(
        POINT, "holds", "holds", [[2.0, 2.0]], [[2.0, 2.0]], [], None
    )
    assert _one(r, {2.0: "fails"}, 2.0, 2.0) == _entry(POINT, "fails", "fails", [], [], [[2.0, 2.0]], 2.0)
    assert _one(r, {2.0: "inconclusive"}, 2.0, 2.0) == _entry(
        POINT, "inconclusive", "inconclusive", [], [], [], None
    )
    assert _one(r, {}, 2.0, 2.0) == _entry(POINT, "inconclusive", "inconclusive", [], [], [], None)


def test_the_none_route_claims_its_checked_values_only() -> None:
    r = Route(NONE, ("n",))
    got = _one(r, {1.0: "holds", 2.0: "fails", 2.5: "holds", 3.0: "fails"})
    assert got == _entry(
        NONE,
        "fails",
        "fails",
        [[1.0, 1.0], [2.5, 2.5]],
        [[1.0, 1.0], [2.5, 2.5]],
        [[2.0, 2.0], [3.0, 3.0]],
        2.0,
    )
    assert _one(r, {3.0: "holds"}) == _entry(
        NONE, "inconclusive", "inconclusive", [[3.0, 3.0]], [[3.0, 3.0]], [], None
    )


def test_the_monotone_route_holds_below_its_largest_hold_and_fails_above_its_least_refutation() -> None:
    r = Route(MONOTONE, ("n",), fixed="f")
    got = _one(r, {1.0: "holds", 1.5: "holds", 2.0: "inconclusive", 2.5: "fails", 3.0: "fails"})
    assert got == _entry(MONOTONE, "fails", "fails", [[1.0, 1.5]], [[1.0, 1.5]], [[2.5, 3.0]], 2.5, fixed="f")
    got = _one(r, {2.0: "holds", 3.0: "inconclusive"})
    assert got == _entry(
        MONOTONE, "inconclusive", "inconclusive", [[1.0, 2.0]], [[1.0, 2.0]], [], None, fixed="f"
    )
    got = _one(r, {3.0: "holds"})
    assert got == _entry(MONOTONE, "holds", "holds", [[1.0, 3.0]], [[1.0, 3.0]], [], None, fixed="f")
    got = _one(r, {3.0: "fails"})
    assert got == _entry(MONOTONE, "fails", "fails", [], [], [[3.0, 3.0]], 3.0, fixed="f")
    got = _one(r, {1.0: "fails", 3.0: "inconclusive"})
    assert got == _entry(MONOTONE, "fails", "fails", [], [], [[1.0, 3.0]], 1.0, fixed="f")
    # a hold above (or at) a refutation contradicts the declaration: its probes only
    note = "holds at 3.0 above a refutation at 2.0: the monotone argument is not used"
    got = _one(r, {1.0: "holds", 2.0: "fails", 3.0: "holds"})
    assert got == _entry(MONOTONE, "fails", "fails", [], [], [[2.0, 2.0]], 2.0, notes=("n", note), fixed="f")
    got = _one(r, {2.0: "fails", 1.0: "fails"})
    assert got == _entry(MONOTONE, "fails", "fails", [], [], [[1.0, 3.0]], 1.0, fixed="f")


def test_the_closed_form_route_holds_on_the_stretches_its_margins_prove() -> None:
    from rnmpc_verify.theory.monotone import key_symbol

    w = key_symbol(W)
    # 2 - w: > 0 on [1, 1.5], 0 at 2, < 0 on [2.5, 3]: a stretch touching 2 is undecided
    r = Route(CLOSED_FORM, ("n",), (2 - w,))
    got = _one(r, {1.5: "holds", 2.5: "fails", 3.0: "fails"})
    assert got == _entry(CLOSED_FORM, "fails", "fails", [[1.0, 1.5]], [[1.0, 1.5]], [[2.5, 3.0]], 2.5)
    # a probe refuted inside a stretch its margins prove is not claimed to hold
    r = Route(CLOSED_FORM, ("n",), (4 - w,))
    got = _one(r, {2.0: "fails", 3.0: "holds"})
    assert got == _entry(CLOSED_FORM, "fails", "fails", [], [], [[2.0, 2.0]], 2.0)
    got = _one(r, {3.0: "holds"})
    assert got == _entry(CLOSED_FORM, "holds", "holds", [[1.0, 3.0]], [[1.0, 3.0]], [], None)
    # every margin must be proved: one undecided on a stretch leaves it undecided
    r = Route(CLOSED_FORM, ("n",), (4 - w, 2 - w))
    got = _one(r, {1.5: "holds", 3.0: "inconclusive"})
    assert got == _entry(CLOSED_FORM, "inconclusive", "inconclusive", [[1.0, 1.5]], [[1.0, 1.5]], [], None)
    # one margin proved < 0 on a stretch refutes it
    r = Route(CLOSED_FORM, ("n",), (4 - w, w - 2))
    got = _one(r, {1.5: "inconclusive", 3.0: "inconclusive"})
    assert got == _entry(CLOSED_FORM, "fails", "fails", [], [], [[1.0, 1.5]], None)
    # a constant margin, and a one-value stretch (a probe at the low end)
    assert _one(Route(CLOSED_FORM, ("n",), (sp.Integer(1),)), {3.0: "inconclusive"})["claim_holds_on"] == [
        [1.0, 3.0]
    ]
    assert _one(Route(CLOSED_FORM, ("n",), (sp.Integer(-1),)), {3.0: "inconclusive"})["fails_on"] == [
        [1.0, 3.0]
    ]
    got = _one(Route(CLOSED_FORM, ("n",), (w - 1,)), {1.0: "inconclusive", 3.0: "inconclusive"}, 1.0, 3.0)
    assert got["claim_holds_on"] == [] and got["fails_on"] == []


def test_positive_is_proved_on_the_whole_stretch_or_at_its_one_value() -> None:
    from rnmpc_verify.theory.monotone import key_symbol

    w = key_symbol(W)
    assert kbox._positive(w - 1, W, 1.5, 3.0)
    assert not kbox._positive(w - 1, W, 1.0, 3.0)  # 0 at 1
    assert not kbox._positive(w - 2, W, 1.0, 3.0)
    assert kbox._positive(w - 1, W, 1.5, 1.5)
    assert not kbox._positive(w - 1, W, 1.0, 1.0)
    assert not kbox._positive(w - 1, W, 0.5, 0.5)
    assert kbox._positive(sp.Integer(1), W, 1.0, 3.0) and not kbox._positive(sp.Integer(0), W, 1.0, 3.0)
    # the ends are the file's decimals: w - 1/10 is 0 at the box's end 0.1 (its binary float is above)
    assert not kbox._positive(w - sp.Rational(1, 10), W, 0.1, 1.0)
    assert not kbox._positive(w - sp.Rational(1, 10), W, 0.1, 0.1)
    assert kbox._positive(w - sp.Rational(1, 10), W, 0.1000000000000001, 1.0)


def test_a_premise_narrows_and_a_cycle_is_refused() -> None:
    mono = Route(MONOTONE, ("n",))
    specs = [_Spec("p"), _Spec("q"), _Spec("a", ("p", "q"))]
    v = {
        2.0: {("p", "s"): "holds", ("q", "s"): "holds", ("a", "s"): "holds"},
        3.0: {("p", "s"): "fails", ("q", "s"): "holds", ("a", "s"): "holds"},
    }
    routes = {("p", "s"): mono, ("q", "s"): mono, ("a", "s"): mono}
    got = {e["condition"]: e for e in derive(specs, routes, W, 1.0, 3.0, v)}
    assert [e["condition"] for e in derive(specs, routes, W, 1.0, 3.0, v)] == ["p", "q", "a"]
    assert got["a"]["verdict"] == "not established" and got["a"]["claim"] == "holds"
    assert got["a"]["holds_on"] == [[1.0, 2.0]] and got["a"]["claim_holds_on"] == [[1.0, 3.0]]
    assert got["q"]["verdict"] == "holds" and got["p"]["verdict"] == "fails"
    # a premise with no route in this reading holds nowhere
    got = {e["condition"]: e for e in derive(specs, {("a", "s"): mono}, W, 1.0, 3.0, v)}
    assert got["a"]["holds_on"] == [] and got["a"]["verdict"] == "not established"
    # a premise in another reading is not this one's
    routes2 = {("p", "t"): mono, ("q", "s"): mono, ("a", "s"): mono}
    v2 = {3.0: {("p", "t"): "holds", ("q", "s"): "holds", ("a", "s"): "holds"}}
    got = {(e["condition"], e["reading"]): e for e in derive(specs, routes2, W, 1.0, 3.0, v2)}
    assert got["a", "s"]["holds_on"] == []
    # a transitive premise
    chain = [_Spec("p"), _Spec("q", ("p",)), _Spec("a", ("q",))]
    got = {e["condition"]: e for e in derive(chain, routes, W, 1.0, 3.0, v)}
    assert got["a"]["holds_on"] == [[1.0, 2.0]] and got["q"]["holds_on"] == [[1.0, 2.0]]
    cyc = [_Spec("p", ("a",)), _Spec("a", ("p",))]
    with pytest.raises(ValueError, match=r"^(a|p): its dependencies form a cycle$"):
        derive(cyc, {("p", "s"): mono, ("a", "s"): mono}, W, 1.0, 3.0, v)
    with pytest.raises(ValueError, match=r"^a: its dependencies form a cycle$"):
        derive([_Spec("a", ("a",))], {("a", "s"): mono}, W, 1.0, 3.0, v)
    # a premise shared by two paths (a diamond) is no cycle
    diamond = [_Spec("p"), _Spec("q", ("p",)), _Spec("r", ("p",)), _Spec("a", ("q", "r"))]
    routes3 = {(c, "s"): mono for c in "pqra"}
    v3 = {3.0: {(c, "s"): "holds" for c in "pqra"}}
    assert all(e["verdict"] == "holds" for e in derive(diamond, routes3, W, 1.0, 3.0, v3))


def test_a_premise_that_holds_on_pieces_leaves_the_dependent_on_those_pieces() -> None:
    none, mono = Route(NONE, ("n",)), Route(MONOTONE, ("n",))
    specs = [_Spec("p"), _Spec("a", ("p",))]
    v = {
        1.0: {("p", "s"): "holds", ("a", "s"): "holds"},
        2.0: {("p", "s"): "holds"},
        3.0: {("a", "s"): "holds"},
    }
    got = {e["condition"]: e for e in derive(specs, {("p", "s"): none, ("a", "s"): mono}, W, 1.0, 3.0, v)}
    assert got["a"]["holds_on"] == [[1.0, 1.0], [2.0, 2.0]] and got["a"]["verdict"] == "not established"
    assert got["p"]["verdict"] == "inconclusive" and got["p"]["claim"] == "inconclusive"


def test_a_verdict_fails_on_its_own_claim_only() -> None:
    mono = Route(MONOTONE, ("n",))
    specs = [_Spec("p"), _Spec("a", ("p",))]
    v = {3.0: {("p", "s"): "fails", ("a", "s"): "inconclusive"}}
    got = {e["condition"]: e for e in derive(specs, {("p", "s"): mono, ("a", "s"): mono}, W, 1.0, 3.0, v)}
    assert got["a"]["verdict"] == "inconclusive" and got["a"]["refuted_at"] is None
    assert got["p"]["verdict"] == "fails" and got["p"]["refuted_at"] == 3.0


def test_entries_for_routes_the_scope_in_the_readings_each_condition_has() -> None:
    d = _paper()
    got = kbox.entries_for(d, W, 1.0, 2.0, ["structural"], {2.0: {(EQ33, "structural"): "holds"}}, [EQ33])
    assert [(e["condition"], e["reading"], e["route"], e["verdict"]) for e in got] == [
        (EQ33, "structural", CLOSED_FORM, "holds")
    ]
    got = kbox.entries_for(d, W, 1.0, 2.0, ["literal", "structural"], {2.0: {}}, [EQ33, P1])
    assert [(e["condition"], e["reading"]) for e in got] == [
        (P1, "literal"),
        (P1, "structural"),
        (EQ33, "literal"),
        (EQ33, "structural"),
    ]


# --------------------------------------------------------------------------- the box re-check

HONEST_BOX = (
    "verified   box probe limits.heave_max = 2.0[-]: rebuilt 8 claims of its check; re-checked\n"
    "verified   property1.lipschitz[literal]"
    ": rebuilt its box claim (monotone); holds: holds on [[1.0, 2.0]], its claim fails on []\n"
    "verified   property1.lipschitz[structural]"
    ": rebuilt its box claim (monotone); holds: holds on [[1.0, 2.0]], its claim fails on []\n"
    "verified   lemma1.prediction_error[literal]"
    ": rebuilt its box claim (none); inconclusive: holds on [[2.0, 2.0]], its claim fails on []\n"
    "verified   lemma1.prediction_error[structural]"
    ": rebuilt its box claim (none); inconclusive: holds on [[2.0, 2.0]], its claim fails on []\n"
    "verified   remark3.tightened_sets[literal]"
    ": rebuilt its box claim (none); fails: holds on [], its claim fails on [[2.0, 2.0]]\n"
    "verified   remark3.tightened_sets[structural]"
    ": rebuilt its box claim (none); inconclusive: holds on [[2.0, 2.0]], its claim fails on []\n"
    "verified   eq33.horizon[literal]"
    ": rebuilt its box claim (closed_form); holds: holds on [[1.0, 2.0]], its claim fails on []\n"
    "verified   eq33.horizon[structural]"
    ": rebuilt its box claim (closed_form); holds: holds on [[1.0, 2.0]], its claim fails on []\n"
    "8 claims of the embedded check documents re-checked\n"
    "9 of 9 claims bound and verified, 0 rejected\n"
)


def test_the_honest_box_document_rechecks_line_by_line() -> None:
    doc = _box_doc()
    assert kbox.is_box_document(doc) and not is_tolerance_document(doc)
    rep = recheck_box_document(doc)
    assert rep.render() == HONEST_BOX
    assert rep.notes == ("8 claims of the embedded check documents re-checked",)
    assert rep.lines[0] == Line(
        "box probe limits.heave_max = 2.0", "-", VERIFIED, "8 claims of its check", "re-checked"
    )
    assert rep.exit_code == 0
    for not_box in ({**doc, "kind": "rnmpc-verify tolerance"}, [doc], None):
        assert not kbox.is_box_document(not_box)


def _rebox(edit: Any) -> Any:
    doc = _box_doc()
    edit(doc)
    return recheck_box_document(doc)


def _rejected(rep: Any) -> list[Line]:
    assert rep.exit_code == 1
    return [x for x in rep.lines if x.status == REJECTED]


def test_probes_that_are_not_distinct_or_miss_the_upper_end_are_rejected() -> None:
    bad = Line("box probes", "-", REJECTED, "the probes", "distinct values, the box's upper end among them")
    rep = _rebox(lambda d: d["probes"].append(copy.deepcopy(d["probes"][0])))
    assert rep.lines[0] == bad and len(rep.lines) == 3 and rep.notes == ()
    rep = _rebox(lambda d: d.update(hi=2.5))
    assert rep.lines == (
        bad,
        Line("box probe limits.heave_max = 2.0", "-", VERIFIED, "8 claims of its check", "re-checked"),
    )

    def two(d: dict) -> None:  # distinct values, the upper end among them: only the new one is wrong
        q = copy.deepcopy(d["probes"][0])
        q["value"] = 1.5
        d["probes"].insert(0, q)

    rep = _rebox(two)
    assert _rejected(rep) == [
        Line(
            "box probe limits.heave_max = 1.5",
            "-",
            REJECTED,
            "its check document",
            "not of the design with that one change",
        )
    ]


def test_a_probe_outside_the_box_or_of_no_valid_design_is_rejected() -> None:
    def outside(value: float) -> Any:
        def edit(d: dict) -> None:
            q = copy.deepcopy(d["probes"][0])
            q["value"] = value
            d["probes"].insert(0, q)

        return edit

    for v in (0.5, 2.5, math.nan, math.inf):
        rep = _rebox(outside(v))
        assert rep.lines[0] == Line(
            f"box probe limits.heave_max = {v!r}", "-", REJECTED, "the probe", "outside the box"
        )
        assert len(rep.lines) == 2 and rep.lines[1].status == VERIFIED
    # the box's ends are in it: a probe at lo is checked (and is not of the design at lo)
    rep = _rebox(outside(1.0))
    assert rep.lines[0].rebuilt == "its check document"

    def invalid(d: dict) -> None:  # in [0, 2], below 2^-256: no design holds it
        d["lo"] = 0.0
        outside(1e-300)(d)

    rep = _rebox(invalid)
    first = rep.lines[0]
    assert (first.condition, first.status, first.rebuilt) == (
        "box probe limits.heave_max = 1e-300",
        REJECTED,
        "the probe",
    )
    assert first.message.startswith("not a valid design: [limits].heave_max must be 0 or at least 2^-256")
    assert first.message.endswith("got 1e-300")


def test_a_probes_check_document_binds_its_design_and_readings() -> None:
    where = "box probe limits.heave_max = 2.0"

    def sha(d: dict) -> None:
        d["probes"][0]["check"]["design_sha256"] = "0" * 64

    def file(d: dict) -> None:  # the probe's design changed in another key, and rehashed
        from rnmpc_verify.documents.serial import sha256_of

        c = d["probes"][0]["check"]
        c["design_file"]["limits"]["surge_max"] = 19.0
        c["design_sha256"] = sha256_of(c["design_file"])

    def readings(d: dict) -> None:
        d["probes"][0]["check"]["readings"] = ["literal"]

    def missing(d: dict) -> None:
        del d["probes"][0]["check"]["design_file"]

    for edit, why in (
        (sha, "not of the design with that one change"),
        (file, "not of the design with that one change"),
        (missing, "not of the design with that one change"),
        (readings, "not in the document's readings"),
    ):
        rep = _rebox(edit)
        assert rep.lines == (Line(where, "-", REJECTED, "its check document", why),), edit.__name__
        assert rep.notes == ()


def test_a_probes_rejected_claim_is_named() -> None:
    def nested(d: dict) -> None:  # the refuted claim inside the probe rewritten as holding
        for c in d["probes"][0]["check"]["conditions"]:
            if c["id"] == R3:
                rd = c["readings"]["literal"]
                rd["verdict"] = rd["claim"] = "holds"

    rep = _rebox(nested)
    (line,) = rep.lines
    assert (line.condition, line.reading, line.status, line.rebuilt) == (
        "box probe limits.heave_max = 2.0",
        "-",
        REJECTED,
        "its check document",
    )
    assert line.message.startswith("remark3.tightened_sets[literal]: ")

    def scope(d: dict) -> None:
        d["scope"] = [EQ33]

    rep = _rebox(scope)
    assert rep.lines[0].message == (
        "conditions[-]: the document's conditions are not the registry's (lemma1.prediction_error)"
    )


def test_the_scope_is_passed_to_the_probes_recheck() -> None:
    # the document's scope is a part of the registry: the probes' documents are re-checked in it
    from rnmpc_verify.kernel import recheck

    seen = []
    real = recheck.recheck_check_document

    def spy(doc: Any, scope: Any = None) -> Any:
        seen.append(scope)
        return real(doc, scope=scope)

    mp = pytest.MonkeyPatch()
    mp.setattr(recheck, "recheck_check_document", spy)
    try:
        assert recheck_box_document(_box_doc()).exit_code == 0
    finally:
        mp.undo()
    assert seen == [frozenset({P1, L1, R3, EQ33})]


def test_a_claim_the_probe_leaves_unverified_counts_as_undecided() -> None:
    from rnmpc_verify.kernel import recheck

    real = recheck.recheck_check_document

    def unverify(doc: Any, scope: Any = None) -> Any:
        rep = real(doc, scope=scope)
        lines = tuple(
            Line(x.condition, x.reading, recheck.UNVERIFIED, x.rebuilt, x.message) if x.condition == P1 else x
            for x in rep.lines
        )
        return recheck.RecheckReport(lines, rep.notes)

    mp = pytest.MonkeyPatch()
    mp.setattr(recheck, "recheck_check_document", unverify)
    try:
        rep = recheck_box_document(_box_doc())
    finally:
        mp.undo()
    # property1's claim (route monotone) is then undecided at 2: its stated hold over [1, 2] is not
    # the kernel's (eq33's, a closed form proved on the box, needs no probe's hold)
    bad = {(x.condition, x.reading): x for x in _rejected(rep)}
    assert {(P1, "literal"), (P1, "structural")} <= set(bad) and (EQ33, "literal") not in bad
    assert bad[P1, "literal"] == Line(
        P1, "literal", REJECTED, "its box claim (monotone)", "verdict differs from the kernel's"
    )
    assert rep.lines[0].rebuilt == "8 claims of its check"


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("route", "none"),
        ("route_notes", ["another argument"]),
        ("fixed", "x"),
        ("verdict", "fails"),
        ("claim", "fails"),
        ("claim_holds_on", [[1.0, 1.5]]),
        ("holds_on", [[1.0, 1.5]]),
        ("fails_on", [[2.0, 2.0]]),
        ("refuted_at", 2.0),
    ],
)
def test_each_field_of_an_entry_is_the_kernels(field: str, value: Any) -> None:
    def edit(d: dict) -> None:
        d["conditions"][-1][field] = value

    rep = _rebox(edit)
    assert _rejected(rep) == [
        Line(
            EQ33, "structural", REJECTED, "its box claim (closed_form)", f"{field} differs from the kernel's"
        )
    ]
    assert rep.notes == ("8 claims of the embedded check documents re-checked",)
    assert len(rep.lines) == 9


def test_the_first_differing_field_is_named() -> None:
    def edit(d: dict) -> None:
        d["conditions"][-1].update(verdict="fails", fails_on=[[2.0, 2.0]], refuted_at=2.0)

    assert _rejected(_rebox(edit))[0].message == "verdict differs from the kernel's"


def test_the_entries_are_one_per_condition_and_reading() -> None:
    bad = Line(
        "box conditions", "-", REJECTED, "the entries", "not one per condition and reading of the registry"
    )
    ok = Line("box probe limits.heave_max = 2.0", "-", VERIFIED, "8 claims of its check", "re-checked")
    for edit in (
        lambda d: d["conditions"].pop(),
        lambda d: d["conditions"].append(copy.deepcopy(d["conditions"][0])),
        lambda d: d["conditions"][0].update(reading="sampled"),
        lambda d: d["conditions"][0].update(condition="eq23.terminal_level"),
    ):
        rep = _rebox(edit)
        assert rep.lines == (ok, bad) and rep.notes == ()
    # the order of the entries is free: each is found by its condition and reading
    rep = _rebox(lambda d: d["conditions"].reverse())
    assert rep.exit_code == 0 and len(rep.lines) == 9


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda d: d.update(readings=["literal", "literal"]), "readings: distinct readings of "),
        (lambda d: d.update(readings=["literal", "lateral"]), "readings: distinct readings of "),
        (
            lambda d: d.update(scope=["nope"]),
            "scope: conditions of the paper formulation, in its order, closed under depends_on",
        ),
        (
            lambda d: d.update(scope=[R3, EQ33]),
            "scope: conditions of the paper formulation, in its order, closed under depends_on",
        ),
        (
            lambda d: d.update(scope=[EQ33, R3, L1, P1]),
            "scope: conditions of the paper formulation, in its order, closed under depends_on",
        ),
        (
            lambda d: d.update(scope=[P1, L1, R3, EQ33, "nope"]),
            "scope: conditions of the paper formulation, in its order, closed under depends_on",
        ),
        (lambda d: d.update(key="mpc.dt"), "box: --box mpc.dt: a box may span limits.heave_max"),
        (lambda d: d.update(lo=3.0), "box: --box limits.heave_max: LO = 3.0 > HI = 2.0"),
        (lambda d: d.update(lo=math.nan), "box: --box limits.heave_max: the ends must be finite numbers"),
    ],
)
def test_a_malformed_box_document_is_refused_before_work(edit: Any, message: str) -> None:
    doc = _box_doc()
    edit(doc)
    with pytest.raises(CertificateError) as exc:
        recheck_box_document(doc)
    assert str(exc.value).startswith(message)
    if message.startswith("readings"):
        assert str(exc.value) == f"readings: distinct readings of {READINGS}"


def test_three_readings_and_the_whole_scope_are_read() -> None:
    # a reading a condition lacks is skipped; "sampled" is a reading of the settings
    doc = _box_doc()
    doc["readings"] = ["literal", "structural", "sampled"]
    rep = recheck_box_document(doc)
    assert rep.lines[0].message == "not in the document's readings"


def test_a_box_documents_design_binding_and_depth() -> None:
    rep = _rebox(lambda d: d.update(design_sha256="0" * 64))
    assert rep.lines == (
        Line("design", "-", REJECTED, "the design's sha256", "design_sha256 is not the hash of design_file"),
    )
    doc = _box_doc()
    deep: Any = "x"
    for _ in range(64 - 3):  # the document, its conditions list and an entry: 3 levels
        deep = [deep]
    doc["conditions"][0]["route_notes"] = deep
    with pytest.raises(CertificateError) as exc:
        recheck_box_document(doc)
    assert not isinstance(exc.value, LimitError)  # at the limit: read on, then malformed
    doc["conditions"][0]["route_notes"] = [deep]
    with pytest.raises(LimitError) as exc:
        recheck_box_document(doc)
    assert str(exc.value) == "the document is nested deeper than 64"


# --------------------------------------------------------------------------- the tolerance re-check

HONEST_TOL = """\
verified   tolerance base[-]: rebuilt 1 claims of its check; holds at 5
verified   tolerance mpc.horizon lower inside[-]: rebuilt 1 claims of its check; holds at 1
verified   tolerance mpc.horizon lower outside[-]: rebuilt 0 claims of its check; invalid at 0
verified   tolerance mpc.horizon upper inside[-]: rebuilt 1 claims of its check; holds at 5
verified   tolerance mpc.horizon upper outside[-]: rebuilt 1 claims of its check; refuted at 6
4 claims of the embedded check documents re-checked
only the decided values are claimed: the values between them are not proved
5 of 5 claims bound and verified, 0 rejected
"""


def test_the_honest_tolerance_document_rechecks_line_by_line() -> None:
    doc = _tol_doc()
    assert is_tolerance_document(doc) and not kbox.is_box_document(doc)
    assert not is_tolerance_document([doc]) and not is_tolerance_document({**doc, "kind": "x"})
    rep = recheck_tolerance_document(doc)
    assert rep.render() == HONEST_TOL
    assert rep.notes == (
        "4 claims of the embedded check documents re-checked",
        "only the decided values are claimed: the values between them are not proved",
    )


def _retol(edit: Any) -> Any:
    doc = _tol_doc()
    edit(doc)
    return recheck_tolerance_document(doc)


def _end(d: dict, side: str) -> dict:
    return next(e for e in d["parameters"][0]["ends"] if e["side"] == side)


def test_an_invalid_value_needs_the_invalid_outcome_and_no_check() -> None:
    where = "tolerance mpc.horizon lower outside"

    def outcome(d: dict) -> None:
        _end(d, "lower")["outside"]["outcome"] = "gap"

    def check(d: dict) -> None:
        _end(d, "lower")["outside"]["check"] = copy.deepcopy(d["base"]["check"])

    for edit, says in ((outcome, "gap"), (check, "invalid")):
        rep = _retol(edit)
        bad = _rejected(rep)
        assert bad[0] == Line(
            where,
            "-",
            REJECTED,
            "the value's check document",
            f"mpc.horizon = 0 is not a valid design, the document says {says}",
        )
        assert rep.notes[0] == "4 claims of the embedded check documents re-checked"


def test_a_valid_value_needs_its_check_document() -> None:
    def drop(d: dict) -> None:
        _end(d, "upper")["outside"]["check"] = None

    rep = _retol(drop)
    assert _rejected(rep) == [
        Line(
            "tolerance mpc.horizon upper outside",
            "-",
            REJECTED,
            "the value's check document",
            "refuted at mpc.horizon = 6 with no check document (the design is valid)",
        )
    ]

    def base(d: dict) -> None:
        d["base"]["check"] = None

    rep = _retol(base)
    assert _rejected(rep)[0] == Line(
        "tolerance base",
        "-",
        REJECTED,
        "the value's check document",
        "holds at None = 5 with no check document (the design is valid)",
    )


def test_a_value_check_document_binds_its_design_and_readings() -> None:
    from rnmpc_verify.documents.serial import sha256_of

    where = "tolerance mpc.horizon upper outside"

    def swap(d: dict) -> None:  # the inside value's check presented as the outside one's
        _end(d, "upper")["outside"]["check"] = copy.deepcopy(_end(d, "upper")["inside"]["check"])

    def sha(d: dict) -> None:
        _end(d, "upper")["outside"]["check"]["design_sha256"] = sha256_of(d["design_file"])

    def readings(d: dict) -> None:
        _end(d, "upper")["outside"]["check"]["readings"] = ["literal"]

    for edit, why in (
        (swap, "the check document at mpc.horizon = 6 is not of the design with that one change"),
        (sha, "the check document at mpc.horizon = 6 is not of the design with that one change"),
        (readings, "the check document at mpc.horizon = 6 is not in the document's readings"),
    ):
        assert _rejected(_retol(edit)) == [Line(where, "-", REJECTED, "the value's check document", why)], (
            edit.__name__
        )


def test_a_value_whose_check_does_not_recheck_is_rejected_with_its_line() -> None:
    def forge(d: dict) -> None:  # the refuting claim rewritten as holding
        for c in _end(d, "upper")["outside"]["check"]["conditions"]:
            if c["id"] == EQ33:
                rd = c["readings"]["structural"]
                rd["verdict"] = rd["claim"] = "holds"

    (line,) = _rejected(_retol(forge))
    assert (
        line.condition == "tolerance mpc.horizon upper outside"
        and line.rebuilt == "the value's check document"
    )
    assert line.message.startswith("at mpc.horizon = 6: eq33.horizon[structural] rejected: ")

    def gap(d: dict) -> None:  # a rejected claim is no gap either
        forge(d)
        o = _end(d, "upper")["outside"]
        o["outcome"] = _end(d, "upper")["kind"] = "gap"

    (line,) = _rejected(_retol(gap))
    assert line.message.startswith("at mpc.horizon = 6: eq33.horizon[structural] rejected: ")


def test_an_outcome_the_checks_do_not_give_is_rejected() -> None:
    where = "tolerance mpc.horizon upper outside"

    def relabel(outcome: str) -> Any:
        def edit(d: dict) -> None:
            o = _end(d, "upper")["outside"]
            o["outcome"] = outcome
            _end(d, "upper")["kind"] = outcome

        return edit

    def holds(d: dict) -> None:
        _end(d, "upper")["outside"]["outcome"] = "holds"

    for outcome, edit in (("gap", relabel("gap")), ("holds", holds)):
        assert _rejected(_retol(edit)) == [
            Line(
                where,
                "-",
                REJECTED,
                "the value's check document",
                f"at mpc.horizon = 6 the re-checked verdicts give refuted, the document says {outcome}",
            )
        ]

    def named(cond: str) -> Any:
        def edit(d: dict) -> None:
            _end(d, "upper")["outside"]["condition"] = cond

        return edit

    # refuted names a condition of the scope that fails there
    for cond in ("property1.lipschitz", "nope"):
        assert _rejected(_retol(named(cond)))[0].message == (
            "at mpc.horizon = 6 the re-checked verdicts give gap, the document says refuted"
        )


def test_an_end_needs_a_holding_inside_value_and_its_kinds_outside() -> None:
    where = "tolerance mpc.horizon upper"

    def inside(d: dict) -> None:  # the refuted value presented as the inside one
        e = _end(d, "upper")
        e["inside"] = copy.deepcopy(e["outside"])
        e["outside"]["value"] = 7
        e["outside"]["check"]["design_file"]["mpc"]["horizon"] = 7

    rep = _retol(inside)
    bad = _rejected(rep)
    assert Line(where, "-", REJECTED, "the inside value", "refuted at the inside value") in bad

    def kind(d: dict) -> None:
        _end(d, "upper")["kind"] = "searched"

    assert _rejected(_retol(kind)) == [
        Line(where, "-", REJECTED, "the end", "an outside value exactly when the end is not 'searched'")
    ]

    def kind2(d: dict) -> None:
        _end(d, "upper")["kind"] = "gap"

    assert _rejected(_retol(kind2)) == [
        Line(where, "-", REJECTED, "the outside value", "refuted, the end says gap")
    ]

    def no_outside(d: dict) -> None:
        _end(d, "upper")["outside"] = None

    rep = _retol(no_outside)
    assert _rejected(rep) == [
        Line(where, "-", REJECTED, "the end", "an outside value exactly when the end is not 'searched'")
    ]
    assert [x.condition for x in rep.lines][-1] == where

    def searched(d: dict) -> None:  # a searched end with no outside value: nothing past it claimed
        e = _end(d, "upper")
        e["outside"], e["kind"] = None, "searched"

    rep = _retol(searched)
    assert rep.exit_code == 0 and [x.condition for x in rep.lines] == [
        "tolerance base",
        "tolerance mpc.horizon lower inside",
        "tolerance mpc.horizon lower outside",
        "tolerance mpc.horizon upper inside",
    ]


def test_the_values_of_an_end_are_ordered_about_the_files_value() -> None:
    def order(side: str, a: int, b: Any) -> Line:
        return Line(
            f"tolerance mpc.horizon {side}",
            "-",
            REJECTED,
            "the order",
            f"the values {a!r}, {b!r} are not ordered about 5",
        )

    def upper_inside_at_1(d: dict) -> None:  # a holding value below the file's, as the upper end
        _end(d, "upper")["inside"] = copy.deepcopy(_end(d, "lower")["inside"])

    assert _rejected(_retol(upper_inside_at_1)) == [order("upper", 1, 6)]

    def lower_inside_at_5(d: dict) -> None:  # the file's own value is an inside value
        _end(d, "lower")["inside"] = copy.deepcopy(d["base"])

    assert _retol(lower_inside_at_5).exit_code == 0

    def lower_inside_at_6(d: dict) -> None:
        _end(d, "lower")["inside"] = copy.deepcopy(_end(d, "upper")["outside"])

    bad = _rejected(_retol(lower_inside_at_6))
    assert bad == [
        Line("tolerance mpc.horizon lower", "-", REJECTED, "the inside value", "refuted at the inside value"),
        order("lower", 6, 0),
    ]

    def upper_outside_at_1(d: dict) -> None:  # refuted beyond? it is below the inside value
        _end(d, "upper")["outside"] = copy.deepcopy(_end(d, "lower")["inside"])
        _end(d, "upper")["kind"] = "refuted"

    assert order("upper", 5, 1) in _rejected(_retol(upper_outside_at_1))


def test_the_order_is_strict_past_the_inside_value() -> None:
    doc = _tol_doc()
    up = _end(doc, "upper")
    up["outside"] = copy.deepcopy(up["inside"])  # 5 and 5, with a holding outside value
    up["kind"] = "refuted"
    rep = recheck_tolerance_document(doc)
    assert Line(
        "tolerance mpc.horizon upper", "-", REJECTED, "the order", "the values 5, 5 are not ordered about 5"
    ) in (rep.lines)
    doc = _tol_doc()
    lo = _end(doc, "lower")
    lo["outside"] = copy.deepcopy(lo["inside"])  # 1 and 1
    rep = recheck_tolerance_document(doc)
    assert Line(
        "tolerance mpc.horizon lower", "-", REJECTED, "the order", "the values 1, 1 are not ordered about 5"
    ) in (rep.lines)


def test_the_ends_are_two_exactly_when_the_files_value_holds() -> None:
    bad = Line(
        "tolerance mpc.horizon",
        "-",
        REJECTED,
        "the ends",
        "two ends (lower, upper) exactly when the file's value holds",
    )
    for edit in (
        lambda d: d["parameters"][0]["ends"].pop(),
        lambda d: d["parameters"][0]["ends"].reverse(),
        lambda d: d["parameters"][0]["ends"].clear(),
    ):
        rep = _retol(edit)
        assert rep.lines[1:] == (bad,)
    # a base that is no hold has no ends (and says so in its own line)
    doc = _tol_doc()
    doc["base"]["outcome"] = "gap"
    doc["parameters"][0]["ends"] = []
    rep = recheck_tolerance_document(doc)
    assert rep.lines[1:] == () and rep.lines[0].status == REJECTED


def test_the_files_value_is_the_documents() -> None:
    for value, shown in ((6, "6"), (5.0, "5.0")):

        def edit(d: dict, value: Any = value) -> None:
            d["parameters"][0]["value"] = value

        rep = _retol(edit)
        assert rep.lines[1:] == (
            Line(
                "tolerance mpc.horizon",
                "-",
                REJECTED,
                "the file's value",
                f"the file has 5, the document {shown}",
            ),
        )
    doc = _tol_doc()
    doc["parameters"][0]["key"] = "mission.waypoints"
    with pytest.raises(CertificateError) as exc:
        recheck_tolerance_document(doc)
    assert str(exc.value).startswith("parameters: --param mission.waypoints: ")


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda d: d.update(targets=["no.such"]), "targets: distinct conditions of the paper formulation"),
        (lambda d: d.update(targets=[EQ33, EQ33]), "targets: distinct conditions of the paper formulation"),
        (lambda d: d.update(readings=["structural", "structural"]), "readings: distinct readings of "),
        (lambda d: d.update(readings=["lateral"]), "readings: distinct readings of "),
        (lambda d: d.update(readings=["sampled"]), "targets: a target has none of the document's readings"),
    ],
)
def test_a_malformed_tolerance_document_is_refused_before_work(edit: Any, message: str) -> None:
    doc = _tol_doc()
    edit(doc)
    with pytest.raises(CertificateError) as exc:
        recheck_tolerance_document(doc)
    assert str(exc.value).startswith(message)


def test_a_tolerance_documents_design_binding_and_depth() -> None:
    rep = _retol(lambda d: d.update(design_sha256="0" * 64))
    assert rep.lines == (
        Line("design", "-", REJECTED, "the design's sha256", "design_sha256 is not the hash of design_file"),
    )
    doc = _tol_doc()
    deep: Any = "x"
    for _ in range(64 - 3):  # the document, parameters and a parameter: 3 levels
        deep = [deep]
    doc["parameters"][0]["probes"] = deep
    with pytest.raises(CertificateError) as exc:
        recheck_tolerance_document(doc)
    assert not isinstance(exc.value, LimitError)
    doc["parameters"][0]["probes"] = [deep]
    with pytest.raises(LimitError) as exc:
        recheck_tolerance_document(doc)
    assert str(exc.value) == "the document is nested deeper than 64"


def test_the_scope_of_a_values_recheck_is_the_targets_and_their_premises() -> None:
    from rnmpc_verify.kernel import recheck

    seen = []
    real = recheck.recheck_check_document

    def spy(doc: Any, scope: Any = None) -> Any:
        seen.append(scope)
        return real(doc, scope=scope)

    mp = pytest.MonkeyPatch()
    mp.setattr("rnmpc_verify.kernel.tolerance.recheck_check_document", spy)
    try:
        assert recheck_tolerance_document(_tol_doc()).exit_code == 0
    finally:
        mp.undo()
    assert seen == [frozenset({EQ33})] * 4


def test_an_unverified_claim_is_no_hold_and_is_named() -> None:
    from rnmpc_verify.kernel import recheck

    real = recheck.recheck_check_document

    def unverify(doc: Any, scope: Any = None) -> Any:
        rep = real(doc, scope=scope)
        lines = tuple(
            Line(x.condition, x.reading, recheck.UNVERIFIED, x.rebuilt, "left open") for x in rep.lines
        )
        return recheck.RecheckReport(lines, rep.notes)

    mp = pytest.MonkeyPatch()
    mp.setattr("rnmpc_verify.kernel.tolerance.recheck_check_document", unverify)
    try:
        rep = recheck_tolerance_document(_tol_doc())
    finally:
        mp.undo()
    assert rep.lines[0] == Line(
        "tolerance base",
        "-",
        REJECTED,
        "the value's check document",
        "at None = 5: eq33.horizon[structural] unverified: left open",
    )


def test_a_gap_is_an_undecided_value_with_a_rechecked_document() -> None:
    # a check document the kernel leaves unverified (not rejected) at N = 6 may only give a gap,
    # and a gap is what its own verdicts give (refuted where its claim says fails)
    from rnmpc_verify.kernel import recheck

    real = recheck.recheck_check_document

    def unverify(doc: Any, scope: Any = None) -> Any:
        rep = real(doc, scope=scope)
        if doc["design_file"]["mpc"]["horizon"] != 6:
            return rep
        lines = tuple(
            Line(x.condition, x.reading, recheck.UNVERIFIED, x.rebuilt, "left open") for x in rep.lines
        )
        return recheck.RecheckReport(lines, rep.notes)

    def gap(claim: str) -> Any:
        doc = _tol_doc()
        up = _end(doc, "upper")
        up["outside"]["outcome"] = up["kind"] = "gap"
        for c in up["outside"]["check"]["conditions"]:
            for rd in c["readings"].values():
                rd["verdict"], rd["claim"] = "inconclusive", claim
        mp = pytest.MonkeyPatch()
        mp.setattr("rnmpc_verify.kernel.tolerance.recheck_check_document", unverify)
        try:
            return recheck_tolerance_document(doc)
        finally:
            mp.undo()

    rep = gap("inconclusive")
    assert rep.exit_code == 0
    assert rep.lines[-1] == Line(
        "tolerance mpc.horizon upper outside", "-", VERIFIED, "1 claims of its check", "gap at 6"
    )
    rep = gap("fails")
    assert _rejected(rep) == [
        Line(
            "tolerance mpc.horizon upper outside",
            "-",
            REJECTED,
            "the value's check document",
            "at mpc.horizon = 6 the re-checked verdicts give refuted, the document says gap",
        )
    ]
    # a holds the kernel left unverified is no hold
    rep = _retol(lambda d: None)
    assert rep.exit_code == 0


# --------------------------------------------------------------------------- evidence keys


def _ev(kind: str, method: str) -> dict[str, Any]:
    return {k: 0 for k in shape.EVIDENCE_KEYS[kind, method]} | {"kind": kind, "method": method}


@pytest.mark.parametrize("kind_method", sorted(shape.EVIDENCE_KEYS))
def test_each_evidence_has_its_keys_and_no_other(kind_method: tuple[str, str]) -> None:
    kind, method = kind_method
    ev = _ev(kind, method)
    if (kind, method) == ("sampled", "chain"):
        ev["falsification"], ev["interval"] = None, None
    shape.check_evidence(ev, "w")
    ev["zz_extra"] = 1
    ev["aa_extra"] = 2
    with pytest.raises(CertificateError) as exc:
        shape.check_evidence(ev, "w")
    assert str(exc.value) == "w: unknown key 'aa_extra' (the kernel neither checks nor rebuilds it)"


@pytest.mark.parametrize(("kind", "method"), [("certificate", "interval_bnb"), ("sampled", "interval_bnb")])
def test_a_region_has_its_face_and_tree_and_no_other_key(kind: str, method: str) -> None:
    """A region beside its tree may not carry a key the kernel never reads (schema 3's leaf list,
    a 'proved_by' note): a reader could take it for the checked certificate."""
    ev = _ev(kind, method)
    ev["regions"] = [{"fixed": None, "tree": "o"}, {"tree": "0 o o"}, "not an object", {}]
    shape.check_evidence(ev, "w")  # the other shapes are the certificate check's to refuse
    for k, extra in ((0, "leaves"), (1, "proved_by"), (3, "Tree")):
        bad = {**ev, "regions": [dict(r) if isinstance(r, dict) else r for r in ev["regions"]]}
        bad["regions"][k][extra] = ["/o"]
        with pytest.raises(CertificateError) as exc:
            shape.check_evidence(bad, "w")
        why = "(the kernel neither checks nor rebuilds it)"
        assert str(exc.value) == f"w.regions[{k}]: unknown key {extra!r} {why}"
    shape.check_evidence({**ev, "regions": None}, "w")
    cx = _ev("counterexample", "*") | {"method": "interval_bnb"}
    shape.check_evidence(cx, "w")  # a counterexample has no regions to look into


def test_the_key_sets_are_the_engines() -> None:
    assert shape.ENTRY_KEYS == {
        "name",
        "description",
        "status",
        "method",
        "notes",
        "max_found",
        "sup_bound",
        "elapsed_s",
        "evidence",
    }
    assert shape.EVIDENCE_KEYS["certificate", "interval_bnb"] == {
        "kind",
        "method",
        "problem",
        "precision_bits",
        "endpoint_precision_bits",
        "box_tightened",
        "reduction",
        "regions",
        "boxes_processed",
        "undecided",
        "undecided_count",
        "undecided_fraction",
        "note",
    }
    assert shape.EVIDENCE_KEYS["sampled", "interval_bnb"] == shape.EVIDENCE_KEYS[
        "certificate", "interval_bnb"
    ] | {"reason"}
    assert shape.EVIDENCE_KEYS["counterexample", "*"] == {
        "kind",
        "method",
        "problem",
        "point",
        "point_float",
        "inequality",
        "lhs",
        "lhs_float",
        "rhs",
        "constraints_at_point",
        "found_by",
    }
    assert shape.EVIDENCE_KEYS["certificate", "sos"] == {
        "kind",
        "method",
        "problem",
        "polynomial_variables",
        "half_degree",
        "facts",
        "sigma0",
        "multipliers",
        "equality_multipliers",
    }
    assert shape.EVIDENCE_KEYS["sampled", "sos"] == {"kind", "method", "reason"}
    assert shape.EVIDENCE_KEYS["sampled", "falsification"] == {
        "kind",
        "method",
        "samples",
        "feasible_samples",
        "local_starts",
        "max_found",
        "exact_checks",
    }
    assert shape.EVIDENCE_KEYS["sampled", "chain"] == {
        "kind",
        "method",
        "falsification",
        "interval",
        "undecided_boxes",
        "sos",
        "max_found",
        "undecided_fraction",
    }
    assert shape._CHAIN_INTERVAL == {"boxes_processed", "undecided_count", "undecided_fraction", "reduction"}
    assert len(shape.EVIDENCE_KEYS) == 7


def test_a_counterexample_of_any_method_and_another_samplers_reason() -> None:
    shape.check_evidence(_ev("counterexample", "*") | {"method": "anything"}, "w")
    with pytest.raises(CertificateError, match=r"^w: unknown key 'reason'"):
        shape.check_evidence(_ev("counterexample", "*") | {"method": "sos", "reason": "r"}, "w")
    shape.check_evidence({"kind": "sampled", "method": "grid", "reason": "r"}, "w")
    with pytest.raises(CertificateError, match=r"^w: unknown key 'point'"):
        shape.check_evidence({"kind": "sampled", "method": "grid", "point": []}, "w")
    for ev, shown in (
        ({"kind": "certificate", "method": "grid"}, "w: no evidence of kind 'certificate' and method 'grid'"),
        (
            {"kind": "k" * 30, "method": "m" * 50},
            f"w: no evidence of kind {'k' * 20!r} and method {'m' * 40!r}",
        ),
        ({}, "w: no evidence of kind 'None' and method 'None'"),
        ({"kind": "closed_form", "method": "*"}, "w: no evidence of kind 'closed_form' and method '*'"),
    ):
        with pytest.raises(CertificateError) as exc:
            shape.check_evidence(ev, "w")
        assert str(exc.value) == shown
    for ev in ([], "x", None):
        with pytest.raises(CertificateError) as exc:
            shape.check_evidence(ev, "w")
        assert str(exc.value) == "w: evidence is an object"


def test_an_unknown_keys_name_is_shown_to_40_characters() -> None:
    ev = {"kind": "sampled", "method": "sos", "reason": "r", "q" * 50: 1, 7: 1}
    with pytest.raises(CertificateError) as exc:
        shape.check_evidence(ev, "w")
    assert str(exc.value) == "w: unknown key '7' (the kernel neither checks nor rebuilds it)"
    del ev[7]
    with pytest.raises(CertificateError) as exc:
        shape.check_evidence(ev, "w")
    assert str(exc.value) == f"w: unknown key {'q' * 40!r} (the kernel neither checks nor rebuilds it)"


def test_a_chains_parts_are_checked_where_they_are() -> None:
    chain = _ev("sampled", "chain")
    chain["falsification"] = _ev("sampled", "falsification") | {"x": 1}
    chain["interval"] = None
    with pytest.raises(CertificateError) as exc:
        shape.check_evidence(chain, "w")
    assert str(exc.value) == "w.falsification: unknown key 'x' (the kernel neither checks nor rebuilds it)"
    chain["falsification"] = {"kind": "counterexample", "method": "m", "point": []}
    shape.check_evidence(chain, "w")
    chain["falsification"] = {"kind": "nope"}
    with pytest.raises(CertificateError, match=r"^w\.falsification: no evidence of kind 'nope'"):
        shape.check_evidence(chain, "w")
    chain["falsification"] = None
    chain["interval"] = {k: 0 for k in shape._CHAIN_INTERVAL}
    shape.check_evidence(chain, "w")
    chain["interval"]["regions"] = []
    with pytest.raises(CertificateError) as exc:
        shape.check_evidence(chain, "w")
    assert str(exc.value) == "w.interval: unknown key 'regions' (the kernel neither checks nor rebuilds it)"
    chain["interval"] = ["regions"]  # not an object: left to the re-check
    shape.check_evidence(chain, "w")
    # only a chain's parts are looked into
    other = _ev("sampled", "falsification") | {"kind": "sampled"}
    shape.check_evidence(other, "w")
    interval = _ev("certificate", "interval_bnb")
    interval["interval"] = 1
    with pytest.raises(CertificateError, match=r"^w: unknown key 'interval'"):
        shape.check_evidence(interval, "w")


def test_a_problem_entry_has_its_keys_and_its_evidence_is_checked() -> None:
    entry = {k: 0 for k in shape.ENTRY_KEYS} | {"evidence": _ev("certificate", "sos")}
    shape.check_entry(entry, "p")
    for bad, shown in (
        ({**entry, "zz": 1}, "p: unknown key 'zz' (the kernel neither checks nor rebuilds it)"),
        (
            {**entry, "evidence": {**entry["evidence"], "zz": 1}},
            "p.evidence: unknown key 'zz' (the kernel neither checks nor rebuilds it)",
        ),
        ({**entry, "evidence": None}, "p.evidence: evidence is an object"),
        ({k: v for k, v in entry.items() if k != "evidence"}, "p.evidence: evidence is an object"),
        ([entry], "p: a problem entry is an object"),
    ):
        with pytest.raises(CertificateError) as exc:
            shape.check_entry(bad, "p")
        assert str(exc.value) == shown
    # a sampled point is left to the re-check (which says what it proves); other sampled ones are not
    shape.check_entry({**entry, "evidence": {"kind": "sampled", "method": "m", "point": [], "zz": 1}}, "p")
    with pytest.raises(CertificateError, match=r"^p\.evidence: unknown key 'points'"):
        shape.check_entry(
            {**entry, "evidence": {"kind": "sampled", "method": "m", "points": [], "zz": 1}}, "p"
        )
    with pytest.raises(CertificateError, match=r"^p\.evidence: unknown key 'zz'"):
        shape.check_entry({**entry, "evidence": {"kind": "sampled", "method": "m", "zz": 1}}, "p")
    with pytest.raises(CertificateError, match=r"^p\.evidence: unknown key 'point'"):
        shape.check_entry(
            {**entry, "evidence": {"kind": "certificate", "method": "sos", "point": [], "zz": 1}}, "p"
        )


def test_nominal_work_counts_leaves_operations_and_precision() -> None:
    from rnmpc_verify.kernel.certs import WORK_PRECISION

    assert WORK_PRECISION == 128
    # 3 leaves and 1 (a tree of t nodes has (t + 1) / 2 leaves); not a string, no tree: none
    regions = [{"tree": "0 o 1 c0 m"}, {"tree": "O"}, {"tree": ["o"]}, {"other": "o"}, ["o", "o"]]
    assert shape.nominal_work({"regions": regions}, 5) == 4 * 5
    assert shape.nominal_work({"regions": regions, "precision_bits": 128}, 5) == 20
    assert shape.nominal_work({"regions": regions, "precision_bits": 129}, 5) == 40
    assert shape.nominal_work({"regions": regions, "precision_bits": 256}, 5) == 40
    assert shape.nominal_work({"regions": regions, "precision_bits": 257}, 5) == 60
    assert shape.nominal_work({"regions": regions, "precision_bits": 1}, 5) == 20
    assert (
        shape.nominal_work({"regions": regions, "precision_bits": 64, "endpoint_precision_bits": 300}, 5)
        == 60
    )
    assert (
        shape.nominal_work({"regions": regions, "precision_bits": 300, "endpoint_precision_bits": 64}, 5)
        == 60
    )
    assert shape.nominal_work({"regions": regions, "precision_bits": 300.0}, 5) == 20  # no int: no precision
    assert shape.nominal_work({"regions": regions, "precision_bits": True}, 5) == 20
    assert shape.nominal_work({"regions": regions, "endpoint_precision_bits": 1000}, 5) == 160
    assert shape.nominal_work({"regions": regions, "precision_bits": -1000}, 5) == 20
    assert shape.nominal_work({"regions": {"tree": "o"}}, 5) == 0
    assert shape.nominal_work({}, 5) == 0
    assert shape.nominal_work({"regions": [{"tree": "o"}]}, 0) == 0
    # a tree is counted from its nodes alone, without reading it (a malformed one is refused by
    # the check): t nodes, (t + 1) // 2 leaves
    assert shape.nominal_work({"regions": [{"tree": "0 1 o o 2 o c1"}]}, 1) == 4
    assert shape.nominal_work({"regions": [{"tree": "0 o"}]}, 1) == 1
    assert shape.nominal_work({"regions": [{"tree": "0 o o o"}]}, 1) == 2
    assert shape.nominal_work({"regions": [{"tree": "14 c12 O"}]}, 1) == 2
    # an open cell ("?", a sampled document's) is no leaf to enclose: it costs nothing
    assert shape.nominal_work({"regions": [{"tree": "0 ? 1 o ?"}]}, 5) == 5
    assert shape.nominal_work({"regions": [{"tree": "?"}]}, 5) == 0
    assert shape.nominal_work({"regions": [{"tree": "0 1 ? ? 2 o m"}, {"tree": "?"}]}, 3) == 6
    assert shape.nominal_work({"regions": [{"tree": "0 ? ?"}], "precision_bits": 4096}, 5) == 0
    assert shape.nominal_work({"regions": [{"tree": "0 ? o"}], "precision_bits": 4096}, 5) == 5 * 32
    # a forged region of "?"s counts 0 leaves, never fewer: it takes no work off another region
    assert shape.nominal_work({"regions": [{"tree": "? ? ?"}]}, 5) == 0
    assert shape.nominal_work({"regions": [{"tree": "0 o o"}, {"tree": "? ? ? ? ?"}]}, 5) == 10


# --------------------------------------------------------------------------- survivors of the first pass


def test_every_key_a_box_may_span_is_named(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(kbox, "KEYS", (W, "limits.surge_max"))
    with pytest.raises(BoxError) as exc:
        parse_box("mpc.dt=1:2")
    assert str(exc.value) == (
        "--box mpc.dt: a box may span limits.heave_max, limits.surge_max (no other key has a route yet)"
    )
    with pytest.raises(BoxError) as exc:
        check_box_spec(_paper(), "mpc.dt", 1.0, 2.0)
    assert str(exc.value) == "--box mpc.dt: a box may span limits.heave_max, limits.surge_max"


def test_the_key_ends_at_the_first_equals_sign() -> None:
    # "KEY=1=1:2": the key is KEY and LO is "1=1", not a number (not the key "KEY=1")
    with pytest.raises(BoxError) as exc:
        parse_box("limits.heave_max=1=1:2")
    assert str(exc.value) == "--box 'limits.heave_max=1=1:2': LO and HI must be numbers"


def test_the_whole_registry_is_a_scope_and_a_target_list() -> None:
    from rnmpc_verify.theory import registry

    known = [c.id for c in registry.conditions("paper")]
    doc = _box_doc()
    doc["scope"], doc["key"] = known, "mpc.dt"  # the scope is read, then the box is refused
    with pytest.raises(CertificateError) as exc:
        recheck_box_document(doc)
    assert str(exc.value) == "box: --box mpc.dt: a box may span limits.heave_max"
    doc = _tol_doc()
    doc["targets"], doc["readings"] = known, ["lateral"]  # the targets are read, then the readings
    with pytest.raises(CertificateError) as exc:
        recheck_tolerance_document(doc)
    assert str(exc.value).startswith("readings: distinct readings of ")


def test_every_reading_is_a_tolerance_documents_reading() -> None:
    doc = _tol_doc()
    doc["readings"] = ["literal", "structural", "sampled"]
    rep = recheck_tolerance_document(doc)  # read on: the checks are not in those readings
    assert rep.lines[0].message == "the check document at None = 5 is not in the document's readings"


def _tol_sampled_first() -> dict[str, Any]:
    """The horizon's tolerance in the readings (sampled, structural): eq33 has no sampled reading."""
    if "tol_sampled" not in _CACHE:
        from rnmpc_verify.documents.tolerance import tolerance_document
        from rnmpc_verify.tolerance import tolerance

        t = tolerance(_paper(), ["mpc.horizon"], [EQ33], ("sampled", "structural"), steps=4, bisections=2)
        _CACHE["tol_sampled"] = json.loads(json.dumps(tolerance_document(t)))
    return copy.deepcopy(_CACHE["tol_sampled"])


def test_a_refutation_is_looked_for_in_the_readings_the_condition_has() -> None:
    # eq33 fails at N = 6 in the structural reading; its (absent) sampled reading is no failure
    rep = recheck_tolerance_document(_tol_sampled_first())
    assert rep.exit_code == 0
    assert rep.lines[-1] == Line(
        "tolerance mpc.horizon upper outside", "-", VERIFIED, "1 claims of its check", "refuted at 6"
    )


def test_holds_is_the_verdict_not_the_own_claim() -> None:
    # a target whose own claim holds but whose verdict does not (a premise failing, as the kernel
    # verified it) does not hold: the value is a gap, not a hold
    from rnmpc_verify.kernel import recheck

    real = recheck.recheck_check_document

    def verified(doc: Any, scope: Any = None) -> Any:
        rep = real(doc, scope=scope)
        return recheck.RecheckReport(
            tuple(Line(x.condition, x.reading, VERIFIED, x.rebuilt, x.message) for x in rep.lines), rep.notes
        )

    doc = _tol_doc()
    for c in doc["base"]["check"]["conditions"]:
        c["readings"]["structural"]["verdict"] = "not established"  # its claim still holds
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr("rnmpc_verify.kernel.tolerance.recheck_check_document", verified)
        rep = recheck_tolerance_document(doc)
    assert rep.lines[0] == Line(
        "tolerance base",
        "-",
        REJECTED,
        "the value's check document",
        "at None = 5 the re-checked verdicts give gap, the document says holds",
    )


def test_every_probe_is_read_after_a_rejected_one() -> None:
    ok = Line("box probe limits.heave_max = 2.0", "-", VERIFIED, "8 claims of its check", "re-checked")

    def first(edit: Any) -> Any:
        def add(d: dict) -> None:
            q = copy.deepcopy(d["probes"][0])
            edit(q)
            d["probes"].insert(0, q)

        return add

    def moved(q: dict) -> None:
        q["value"] = 1.5

    def readings(q: dict) -> None:
        q["value"] = 1.5
        q["check"]["design_file"]["limits"]["heave_max"] = 1.5
        from rnmpc_verify.documents.serial import sha256_of

        q["check"]["design_sha256"] = sha256_of(q["check"]["design_file"])
        q["check"]["readings"] = ["literal"]

    def nested(q: dict) -> None:
        readings(q)
        q["check"]["readings"] = ["literal", "structural"]  # of 1.5 now, its claims still 2.0's

    for edit, rebuilt in (
        (moved, "its check document"),
        (readings, "its check document"),
        (nested, "its check document"),
    ):
        rep = _rebox(first(edit))
        assert len(rep.lines) == 2 and rep.lines[1] == ok, edit.__name__
        assert rep.lines[0].status == REJECTED and rep.lines[0].rebuilt == rebuilt
    assert _rebox(first(readings)).lines[0].message == "not in the document's readings"
    assert _rebox(first(nested)).lines[0].message.startswith("design[-]: ")


def _tol_two_params(edit: Any) -> Any:
    doc = _tol_doc()
    doc["parameters"].insert(0, copy.deepcopy(doc["parameters"][0]))
    edit(doc["parameters"][0])
    return recheck_tolerance_document(doc)


def test_every_parameter_is_read_after_a_rejected_one() -> None:
    honest = recheck_tolerance_document(_tol_doc()).lines
    rep = _tol_two_params(lambda p: p.update(value=6))
    assert rep.lines[1] == Line(
        "tolerance mpc.horizon", "-", REJECTED, "the file's value", "the file has 5, the document 6"
    )
    assert rep.lines[2:] == honest[1:]
    rep = _tol_two_params(lambda p: p["ends"].pop())
    assert rep.lines[1] == Line(
        "tolerance mpc.horizon",
        "-",
        REJECTED,
        "the ends",
        "two ends (lower, upper) exactly when the file's value holds",
    )
    assert rep.lines[2:] == honest[1:]


def test_every_end_is_read_after_a_rejected_one() -> None:
    honest = recheck_tolerance_document(_tol_doc()).lines

    def searched(d: dict) -> None:  # the lower end has an outside value: it is not 'searched'
        _end(d, "lower")["kind"] = "searched"

    rep = _retol(searched)
    assert rep.lines[:3] == (
        honest[0],
        honest[1],
        Line(
            "tolerance mpc.horizon lower",
            "-",
            REJECTED,
            "the end",
            "an outside value exactly when the end is not 'searched'",
        ),
    )
    assert rep.lines[3:] == honest[3:]


def test_a_base_that_does_not_hold_has_no_end() -> None:
    doc = _tol_doc()
    doc["base"]["outcome"] = "gap"
    doc["parameters"][0]["ends"].pop()  # one end: still one too many
    rep = recheck_tolerance_document(doc)
    assert rep.lines[1] == Line(
        "tolerance mpc.horizon",
        "-",
        REJECTED,
        "the ends",
        "two ends (lower, upper) exactly when the file's value holds",
    )


def _box_doc_wide() -> dict[str, Any]:
    """[1, 20] of w_bar for eq33 alone, one bisection: probes at 1, 5.75, 10.5 and 20."""
    if "box_wide" not in _CACHE:
        from rnmpc_verify.box import box_check
        from rnmpc_verify.documents.box import box_document

        b = box_check(_paper(), Box(W, 1.0, 20.0), conditions=[EQ33], bisections=1)
        _CACHE["box_wide"] = json.loads(json.dumps(box_document(b)))
    return copy.deepcopy(_CACHE["box_wide"])


HONEST_WIDE = (
    "verified   box probe limits.heave_max = 1.0[-]: rebuilt 2 claims of its check; re-checked\n"
    "verified   box probe limits.heave_max = 5.75[-]: rebuilt 2 claims of its check; re-checked\n"
    "verified   box probe limits.heave_max = 10.5[-]: rebuilt 2 claims of its check; re-checked\n"
    "verified   box probe limits.heave_max = 20.0[-]: rebuilt 2 claims of its check; re-checked\n"
    "verified   eq33.horizon[literal]: rebuilt its box claim (closed_form); "
    "fails: holds on [[1.0, 10.5]], its claim fails on [[20.0, 20.0]]\n"
    "verified   eq33.horizon[structural]: rebuilt its box claim (closed_form); "
    "fails: holds on [], its claim fails on [[5.75, 20.0]]\n"
    "8 claims of the embedded check documents re-checked\n"
    "6 of 6 claims bound and verified, 0 rejected\n"
)


def test_the_claims_of_every_probe_are_counted() -> None:
    # four probes of two claims each; the literal end sqrt(176) = 13.27 lies in (10.5, 20), the
    # structural one 2.36 in (1, 5.75): no stretch across an end is claimed
    rep = recheck_box_document(_box_doc_wide())
    assert rep.render() == HONEST_WIDE
    assert rep.notes == ("8 claims of the embedded check documents re-checked",)


def test_a_probe_of_no_valid_design_leaves_the_next_probe_read() -> None:
    def invalid(d: dict) -> None:
        d["lo"] = 0.0
        q = copy.deepcopy(d["probes"][0])
        q["value"] = 1e-300
        d["probes"].insert(0, q)

    rep = _rebox(invalid)
    assert len(rep.lines) == 2 and rep.lines[0].status == REJECTED
    assert rep.lines[1] == Line(
        "box probe limits.heave_max = 2.0", "-", VERIFIED, "8 claims of its check", "re-checked"
    )


def test_a_condition_no_spec_declares_rests_on_nothing() -> None:
    # derive's specs give the premises; a routed condition they do not list has none (it is
    # judged on its own claim), it is not an error
    (e,) = derive([], {("a", "s"): Route(MONOTONE, ("n",))}, W, 1.0, 3.0, {3.0: {("a", "s"): "holds"}})
    assert e["verdict"] == "holds" and e["holds_on"] == [[1.0, 3.0]]
