"""Kill tests of mutmut's mutants of the kernel's document re-checks and helpers
(``.ci/mutation kernel_docs``): ``kernel/box.py`` (the re-check of ``check --box`` documents and
the one derivation of every box claim), ``kernel/tolerance.py`` (the re-check of ``tolerance``
documents), ``kernel/shape.py`` (the keys an evidence object may hold) and ``kernel/printing.py``
(sympy's texts, each shared subexpression printed once).

Each test says what the mutant would get wrong: a box claim it would derive too wide or too
narrow, a forged box or tolerance document it would accept, an honest one it would reject, a
key of unknown meaning it would carry through, a text that is not sympy's. The documents are
small (one probe, the paper preset's closed-form conditions) and built once per process.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from rnmpc_verify.kernel import box as kbox
from rnmpc_verify.kernel.box import CLOSED_FORM, MONOTONE, NONE, POINT, Route, derive
from rnmpc_verify.kernel.printing import srepr, sstr

W = "limits.heave_max"


@dataclass(frozen=True)
class _Spec:
    id: str
    depends_on: tuple[str, ...] = ()


# --------------------------------------------------------------------------- printing


def test_the_printers_give_sympys_text_of_a_shared_dag() -> None:
    x, y = sp.symbols("x y")
    a = sp.sin(x) + y**2
    b = a * a + sp.Float("0.5") * a
    for t in (a, b, b + 1, sp.Rational(1, 3) * b - a, sp.Tuple(a, b, a)):
        assert srepr(t) == sp.srepr(t)
        assert sstr(t) == str(t)


# --------------------------------------------------------------------------- the derivation


def test_intervals_intersect_and_merge_at_their_touching_ends() -> None:
    assert kbox._intersect([(1.0, 2.0)], [(2.0, 3.0)]) == [(2.0, 2.0)]
    assert kbox._intersect([(1.0, 2.0)], [(2.5, 3.0)]) == []
    assert kbox._merge([(2.0, 3.0), (1.0, 2.0)]) == [(1.0, 3.0)]
    assert kbox._merge([(1.0, 1.5), (2.0, 3.0)]) == [(1.0, 1.5), (2.0, 3.0)]
    assert kbox._merge([(1.0, 3.0), (1.5, 2.0)]) == [(1.0, 3.0)]


def test_the_route_kinds_are_named() -> None:
    assert (POINT, MONOTONE, CLOSED_FORM, NONE) == ("point", "monotone", "closed_form", "none")
    got = derive(
        [_Spec("a")], {("a", "s"): Route(POINT, ("one",))}, W, 2.0, 2.0, {2.0: {("a", "s"): "holds"}}
    )
    assert got[0]["verdict"] == "holds" and got[0]["holds_on"] == [[2.0, 2.0]]
