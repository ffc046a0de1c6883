"""SOS certificates in a bound document: an honest one verifies, every Gram or multiplier edit
is rejected (the preset's own evidence has none, so one is put in with the SOS engine)."""

from __future__ import annotations

import copy
import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
from kernel_docs import cond, recheck_main

CID, READING = "assumption2.terminal_region", "structural"


@pytest.fixture(scope="module")
def sos_doc(honest: dict[str, Any]) -> dict[str, Any]:
    from rnmpc_verify.certify.checklist import forall_problems
    from rnmpc_verify.certify.sos import sos_decide
    from rnmpc_verify.design import load_preset

    d = copy.deepcopy(honest)
    r = cond(d, CID)["readings"][READING]
    p = [q for c, q in forall_problems(load_preset(), READING) if c == CID][1]
    dec = sos_decide(p, budget_s=10.0)
    assert dec.status == "certified", dec.notes
    entry = r["evidence"]["problems"][1]
    assert entry["name"] == p.name
    entry.update(method="sos", sup_bound=0.0, evidence=json.loads(json.dumps(dec.evidence)))
    r["margin"] = -max(e["sup_bound"] for e in r["evidence"]["problems"])
    return d


def _cert(d: dict) -> dict:
    return cond(d, CID)["readings"][READING]["evidence"]["problems"][1]["evidence"]


def _gram(edit: Callable[[list], None], block: str = "sigma0") -> Callable[[dict], None]:
    def m(d: dict) -> None:
        c = _cert(d)
        edit((c[block] if block == "sigma0" else c["multipliers"][0])["gram"])
    return m


def _bump(g: list) -> None:
    g[0][1] = g[1][0] = f"{g[0][1]}1" if "/" in g[0][1] else str(int(g[0][1]) + 1)


def _double(g: list) -> None:
    from fractions import Fraction

    v = 2 * Fraction(g[0][0]) + 1
    g[0][0] = f"{v.numerator}/{v.denominator}"


def _negate_diag(g: list) -> None:
    g[0][0] = "-1"


MUTATIONS: dict[str, Callable[[dict], None]] = {
    "sigma0 off-diagonal edited": _gram(_bump),
    "sigma0 made indefinite": _gram(_negate_diag),
    "sigma0 made asymmetric": _gram(lambda g: g[0].__setitem__(1, "12345/7")),
    "multiplier Gram edited": _gram(_double, "multipliers"),
    "multiplier dropped": lambda d: _cert(d)["multipliers"].pop(),
    "equality multiplier edited": lambda d: _cert(d)["equality_multipliers"][0]["coeffs"].__setitem__(0, "7/3")
    if _cert(d)["equality_multipliers"] else _cert(d)["multipliers"][0]["gram"][0].__setitem__(0, "7/3"),
    "half degree 0": lambda d: _cert(d).__setitem__("half_degree", 0),
    "Gram entry 1e400": _gram(lambda g: g[0].__setitem__(0, "1e400")),
    "basis exponent 10**9": lambda d: _cert(d)["sigma0"]["basis"][0].__setitem__(0, 10 ** 9),
    "basis of 100000 monomials": lambda d: _cert(d)["sigma0"].__setitem__("basis", [[0, 0, 0]] * 100000),
    "certificate of an unbound problem": lambda d: _cert(d)["problem"].__setitem__(
        "objective", "Integer(-1)"),
}


def test_honest_sos_document_verifies(sos_doc: dict, tmp_path: Path) -> None:
    rc, out, err = recheck_main(sos_doc, tmp_path)
    assert rc == 0, out + err
    assert "identity" not in err


@pytest.mark.parametrize("name", list(MUTATIONS))
def test_sos_mutation_is_rejected(name: str, sos_doc: dict, tmp_path: Path) -> None:
    d = copy.deepcopy(sos_doc)
    MUTATIONS[name](d)
    rc, out, err = recheck_main(d, tmp_path)
    assert rc in (1, 2) and "internal error" not in err, out + err
