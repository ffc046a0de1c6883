"""What the re-check's cheaper paths must not change: the theory derivations it pays for in a
fresh interpreter (no sp.simplify, no Matrix.diff) give what the slow route gives, and a leaf
bound tightened only down to the sup_bound a document states proves no more than before."""

from __future__ import annotations

import math
from typing import Any

import pytest
import sympy as sp
from kernel_docs import problems, recheck_main


def test_is_zero_exact_on_trig_polynomials_and_falls_back() -> None:
    from rnmpc_verify import model
    from rnmpc_verify.theory.common import is_zero

    th = model.X_SYM[2]
    x, y = sp.symbols("x y", real=True)
    s, c = sp.sin(th), sp.cos(th)
    assert is_zero(x * s**2 + x * c**2 - x)
    assert is_zero((x + y) ** 2 - x**2 - 2 * x * y - y**2)
    assert not is_zero(x * s)
    assert not is_zero(s**2 - c**2)  # zero at pi/4 only: not identically
    assert not is_zero(s + c - 1)
    # outside the complete case (sin^3, sin 2theta, sqrt): sp.simplify decides, as before
    assert is_zero(sp.sin(2 * th) - 2 * s * c)
    assert is_zero(s**3 - s * (1 - c**2))
    assert not is_zero(sp.sqrt(2) * s)


def test_tight_lipschitz_from_the_charpoly_is_the_eigenvalue_one() -> None:
    from rnmpc_verify import model
    from rnmpc_verify.theory import property1
    from rnmpc_verify.theory.common import DT, U_MAX, pythagoras

    a = model.nominal_map().jacobian(sp.Matrix(model.X_SYM))
    eigs = (a.T * a).applyfunc(pythagoras).eigenvals()  # the former route
    u = model.U_SYM[0]
    top = max(eigs, key=lambda e: float(e.subs({u: 1, DT: 1})))
    assert property1.tight_lipschitz_expr() == sp.sqrt(top).subs(u, U_MAX)


def test_disturbance_structure_as_simplify_derives_it() -> None:
    """The structure derived with sp.simplify (the former route), field by field."""
    from rnmpc_verify import model
    from rnmpc_verify.theory import lemma1

    ds = lemma1.disturbance_structure()
    plant, nominal = model.euler_step(), model.nominal_map()
    g = plant.diff(model.W_SYM)
    assert sp.simplify(plant - nominal - g * model.W_SYM) == sp.zeros(3, 1)
    assert ds.entered == tuple(i for i in range(3) if sp.simplify(g[i]) != 0)
    a = nominal.jacobian(sp.Matrix(model.X_SYM))
    reached = set(ds.entered)
    for _ in range(3):
        reached |= {j for j in range(3) if any(sp.simplify(a[j, i]) != 0 for i in reached)}
    assert ds.reached == tuple(sorted(reached))
    assert ds.a_norm == sp.simplify(ds.a_norm) and ds.exact


def _certified(doc: dict[str, Any]) -> dict[str, Any]:
    for c in doc["conditions"]:
        for r, rd in c["readings"].items():
            if rd["evidence"]["kind"] == "closed_form" and "engines" not in rd["evidence"]:
                continue
            for p in problems(doc, c["id"], r):
                ev = p["evidence"]
                if p.get("status") == "certified" and ev.get("method") == "interval_bnb":
                    if isinstance(p.get("sup_bound"), float) and math.isfinite(p["sup_bound"]):
                        return p
    raise AssertionError("the preset has a certified interval problem")


@pytest.mark.parametrize("bound", [-1e300, math.nan, -(10**400)])
def test_a_sup_bound_below_the_proved_bound_is_rejected(doc: dict, tmp_path: Any, bound: Any) -> None:
    """Property: a certificate's leaves are tightened only down to the stated sup_bound, so a
    stated bound below what the leaves prove (or not a number a float holds) is still a
    rejection, never an internal error."""
    p = _certified(doc)
    p["sup_bound"] = bound
    rc, out, err = recheck_main(doc, tmp_path)
    assert rc in (1, 2), out
    assert "sup_bound" in out + err


def test_a_max_found_no_float_holds_is_rejected(doc: dict, tmp_path: Any) -> None:
    p = next(
        p
        for c in doc["conditions"]
        for r, rd in c["readings"].items()
        if "problems" in rd["evidence"] or "engines" in rd["evidence"]
        for p in problems(doc, c["id"], r)
        if p.get("status") == "refuted"
    )
    p["max_found"] = 10**400
    rc, out, _ = recheck_main(doc, tmp_path)
    assert rc == 1 and "max_found" in out, out


def test_a_reading_with_no_rebuilt_condition_is_rejected_not_a_crash(
    honest: dict, monkeypatch: pytest.MonkeyPatch
) -> None:
    """eps, eps_f come from the context the claims were rebuilt in; a reading the registry
    states nothing for still gets its own context (a StopIteration there once crashed)."""
    from rnmpc_verify.kernel import recheck

    real = recheck.rebuild_cached
    monkeypatch.setattr(
        recheck,
        "rebuild_cached",
        lambda d, sha, r, memo=None, scope=None: [] if r == "structural" else real(d, sha, r, memo, scope),
    )
    rep = recheck.recheck_check_document(honest)
    assert rep.exit_code == 1
    assert any(x.rebuilt == "readings" and x.status == recheck.REJECTED for x in rep.lines)
    assert not any(x.condition == "terminal_parameters" for x in rep.lines)  # both readings bound
