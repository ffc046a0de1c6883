"""The kernel's SOS re-check (``kernel.sos_check``) on hand-made certificates: an honest
Putinar certificate verifies; a Gram matrix, a multiplier or an equality term edited breaks
the identity or positive semidefiniteness and is refused with that reason; the facts the
kernel derives from a claim hold on its set S (a fact false somewhere on S would let a false
claim be "certified"); and every size limit refuses its next value. Written to kill mutmut's
mutants of sos_check.py (``.ci/mutation kernel``).
"""

from __future__ import annotations

import copy
import math
from fractions import Fraction
from types import SimpleNamespace
from typing import Any

import pytest
import sympy as sp

from rnmpc_verify.errors import CertificateError
from rnmpc_verify.kernel import sos_check
from rnmpc_verify.kernel.expr import GrammarError, LimitError
from rnmpc_verify.kernel.sos_check import (
    exact_psd,
    gram_poly,
    gram_work,
    monomials,
    pdict,
    poly_acc,
    polynomial_form,
    recheck_sos,
)

x, y = sp.symbols("x y", real=True)
R = sp.Rational


def problem(vs: list, box: list, f: Any, cons: tuple = ()) -> Any:
    return SimpleNamespace(
        name="p", description="d", variables=tuple(vs), box=tuple(box), objective=f, constraints=tuple(cons)
    )


#: x - 2 <= 0 on [-1, 1]:  2 - x = (1 - x + x^2) + 1 * (1 - x^2)
LIN = problem([x], [(-1, 1)], x - 2)
LIN_CERT = {
    "half_degree": 1,
    "sigma0": {"basis": [[0], [1]], "gram": [["1", "-1/2"], ["-1/2", "1"]]},
    "multipliers": [{"basis": [[0]], "gram": [["1"]]}],
}
#: cos x - 2 <= 0 on [-1, 1] over (c, s):  2 - c = (1 - c + c^2 + s^2) - (c^2 + s^2 - 1)
TRIG = problem([x], [(-1, 1)], sp.cos(x) - 2)
TRIG_CERT = {
    "half_degree": 1,
    "sigma0": {
        "basis": [[0, 0], [1, 0], [0, 1]],
        "gram": [["1", "-1/2", "0"], ["-1/2", "1", "0"], ["0", "0", "1"]],
    },
    "multipliers": [{"basis": [[0, 0]], "gram": [["0"]]}, {"basis": [[0, 0]], "gram": [["0"]]}],
    "equality_multipliers": [{"monomials": [[0, 0]], "coeffs": ["-1"]}],
}
#: -4 - x^2 <= 0 on [-1, 1]: 4 + x^2 = 5 - (1 - x^2): the identity holds with a negative multiplier
NEG = problem([x], [(-1, 1)], -4 - x**2)
NEG_CERT = {
    "half_degree": 1,
    "sigma0": {"basis": [[0], [1]], "gram": [["5", "0"], ["0", "0"]]},
    "multipliers": [{"basis": [[0]], "gram": [["-1"]]}],
}


def ok(p: Any, cert: dict) -> tuple[bool, str]:
    return recheck_sos(copy.deepcopy(cert), p, "w")


def test_honest_certificates_verify() -> None:
    assert ok(LIN, LIN_CERT) == (
        True,
        "-objective = SOS + sum of SOS x 1 valid facts + equality terms, identity and PSD checked exactly",
    )
    assert ok(TRIG, TRIG_CERT)[0] is True
    assert "x 2 valid facts" in ok(TRIG, TRIG_CERT)[1]
    # a zero-padded sigma0 basis and an explicit empty list of equality multipliers
    c = copy.deepcopy(LIN_CERT)
    c["equality_multipliers"] = []
    assert ok(LIN, c)[0] is True


def _edit(cert: dict, path: list, value: Any) -> dict:
    c = copy.deepcopy(cert)
    node = c
    for k in path[:-1]:
        node = node[k]
    node[path[-1]] = value
    return c


@pytest.mark.parametrize(
    "p, cert, message",
    [
        (LIN, _edit(LIN_CERT, ["sigma0", "gram", 0, 0], "2"), "the identity fails: 1 coefficients differ"),
        (LIN, _edit(LIN_CERT, ["sigma0", "gram", 0, 1], "-1"), "the identity fails: 1 coefficients differ"),
        (
            LIN,
            _edit(LIN_CERT, ["multipliers", 0, "gram", 0, 0], "2"),
            "the identity fails: 2 coefficients differ",
        ),
        (
            TRIG,
            _edit(TRIG_CERT, ["equality_multipliers", 0, "coeffs", 0], "-2"),
            "the identity fails: 3 coefficients differ",
        ),
        (
            TRIG,
            _edit(TRIG_CERT, ["equality_multipliers", 0, "coeffs", 0], "0"),
            "the identity fails: 3 coefficients differ",
        ),
        (NEG, NEG_CERT, "multiplier 0's Gram matrix is not PSD"),
        (
            LIN,
            _edit(_edit(LIN_CERT, ["sigma0", "gram", 0, 1], "-1"), ["sigma0", "gram", 1, 0], "-1"),
            "the identity fails: 1 coefficients differ",
        ),
        (LIN, _edit(LIN_CERT, ["sigma0", "gram", 1, 0], "-1"), "the identity fails: 1 coefficients differ"),
        (LIN, _edit(LIN_CERT, ["multipliers"], []), "expected 1 multipliers, found 0"),
        (
            LIN,
            _edit(LIN_CERT, ["multipliers"], [LIN_CERT["multipliers"][0]] * 2),
            "expected 1 multipliers, found 2",
        ),
        (TRIG, _edit(TRIG_CERT, ["equality_multipliers"], []), "one multiplier per equality is required"),
        (
            LIN,
            _edit(LIN_CERT, ["equality_multipliers"], [{"monomials": [], "coeffs": []}]),
            "one multiplier per equality is required",
        ),
        (
            problem([x], [(0, 1)], sp.exp(x) - 9),
            LIN_CERT,
            "the claim is not polynomial after the cos/sin substitution",
        ),
    ],
)
def test_a_wrong_certificate_is_refused(p: Any, cert: dict, message: str) -> None:
    assert ok(p, cert) == (False, message)


def test_the_cos_fact_beyond_half_pi_is_cos_at_most_one() -> None:
    """cos x - 1 <= 0 on [-2, 2] (past pi/2: the only cos fact is 1 - c >= 0): 1 - c = 1 * (1 - c)."""
    p = problem([x], [(-2, 2)], sp.cos(x) - 1)
    cert = {
        "half_degree": 1,
        "sigma0": {"basis": [[0, 0]], "gram": [["0"]]},
        "multipliers": [{"basis": [[0, 0]], "gram": [["1"]]}],
        "equality_multipliers": [{"monomials": [[0, 0]], "coeffs": ["0"]}],
    }
    assert ok(p, cert)[0] is True
    cert["multipliers"][0]["gram"] = [["2"]]
    assert ok(p, cert) == (False, "the identity fails: 2 coefficients differ")


def test_an_equality_multiplier_over_a_kept_variable_and_its_trig_pair() -> None:
    """cos x + x - 4 <= 0 on [-1, 1] over (x, c, s): 4 - x - c = (2 - x - c + x^2 + c^2 + s^2)
    + 1 * (1 - x^2) - (c^2 + s^2 - 1): the equality's monomials are over all three variables."""
    p = problem([x], [(-1, 1)], sp.cos(x) + x - 4)
    form = polynomial_form(p)
    assert [str(v) for v in form.variables] == ["x", "_cos_x", "_sin_x"]
    g = [["2", "-1/2", "-1/2", "0"], ["-1/2", "1", "0", "0"], ["-1/2", "0", "1", "0"], ["0", "0", "0", "1"]]
    zero = {"basis": [[0, 0, 0]], "gram": [["0"]]}
    cert = {
        "half_degree": 1,
        "sigma0": {"basis": [[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], "gram": g},
        "multipliers": [{"basis": [[0, 0, 0]], "gram": [["1"]]}, zero, zero, zero],
        "equality_multipliers": [{"monomials": [[0, 0, 0]], "coeffs": ["-1"]}],
    }
    assert ok(p, cert)[0] is True
    cert["equality_multipliers"][0]["coeffs"] = ["1"]
    assert ok(p, cert)[0] is False


def test_psd_is_checked_for_sigma0_too() -> None:
    """An identity that holds with an indefinite sigma0 is no certificate: 2 - x = (2 - x) + 0."""
    c = _edit(LIN_CERT, ["sigma0", "gram"], [["2", "-1/2"], ["-1/2", "0"]])
    c = _edit(c, ["multipliers", 0, "gram"], [["0"]])
    assert ok(LIN, c) == (False, "sigma0 Gram matrix is not PSD")


def test_an_asymmetric_gram_matrix_is_not_psd() -> None:
    c = _edit(LIN_CERT, ["sigma0", "gram"], [["1", "-1"], ["0", "1"]])
    assert ok(LIN, c) == (False, "sigma0 Gram matrix is not PSD")


def test_facts_beyond_the_half_degree_take_no_multiplier() -> None:
    """A fact of degree above 2 * half_degree is left out (its multiplier would have negative
    degree): x - 2 <= 0 with the cubic constraint x^3 - 8 <= 0 needs only the box's at degree 1."""
    p = problem([x], [(-1, 1)], x - 2, (x**3 - 8,))
    assert ok(p, LIN_CERT)[0] is True
    c = _edit(LIN_CERT, ["half_degree"], 2)
    assert ok(p, c) == (False, "expected 2 multipliers, found 1")
    c["multipliers"] = [{"basis": [[0]], "gram": [["0"]]}, LIN_CERT["multipliers"][0]]
    assert ok(p, c)[0] is True  # degree 3 fits 2 * 2 with a constant multiplier


@pytest.mark.parametrize("half", [0, 5, True, 1.0, "1", None])
def test_half_degree_is_an_integer_from_one_to_four(half: Any) -> None:
    with pytest.raises(LimitError, match=r"^w\.half_degree: an integer in \[1, 4\]$"):
        ok(LIN, _edit(LIN_CERT, ["half_degree"], half))


def test_half_degree_four_is_allowed() -> None:
    c = _edit(LIN_CERT, ["half_degree"], 4)
    c["multipliers"] = [{"basis": [[0]], "gram": [["1"]]}]
    assert ok(LIN, c) == (True, ok(LIN, LIN_CERT)[1])


def test_multipliers_are_lists() -> None:
    for key, value in (("multipliers", {}), ("multipliers", None), ("equality_multipliers", {})):
        with pytest.raises(CertificateError, match=r"^w: multipliers must be lists$"):
            ok(TRIG, _edit(TRIG_CERT, [key], value))


@pytest.mark.parametrize(
    "block, error, message",
    [
        ([], CertificateError, r"^w\.sigma0: a Gram block is an object$"),
        (
            {"basis": "x", "gram": []},
            LimitError,
            r"^w\.sigma0\.basis: a basis is a list of at most 400 monomials$",
        ),
        ({"basis": [[0]] * 401, "gram": []}, LimitError, r"at most 400 monomials$"),
        (
            {"basis": [[0, 0]], "gram": [["1"]]},
            LimitError,
            r"^w\.sigma0\.basis: a monomial is 1 exponents in \[0, 8\]$",
        ),
        ({"basis": [[9]], "gram": [["1"]]}, LimitError, r"a monomial is 1 exponents in \[0, 8\]$"),
        ({"basis": [[-1]], "gram": [["1"]]}, LimitError, r"a monomial is 1 exponents"),
        ({"basis": [[True]], "gram": [["1"]]}, LimitError, r"a monomial is 1 exponents"),
        ({"basis": [0], "gram": [["1"]]}, LimitError, r"a monomial is 1 exponents"),
        (
            {"basis": [[0], [0]], "gram": [["1", "0"], ["0", "1"]]},
            LimitError,
            r"^w\.sigma0\.basis: distinct monomials of degree at most 1$",
        ),
        ({"basis": [[2]], "gram": [["1"]]}, LimitError, r"distinct monomials of degree at most 1$"),
        (
            {"basis": [[0], [1]], "gram": [["1", "0"]]},
            CertificateError,
            r"^w\.sigma0\.gram: the Gram matrix does not match its basis$",
        ),
        ({"basis": [[0], [1]], "gram": [["1", "0"], ["0"]]}, CertificateError, r"does not match its basis$"),
        ({"basis": [[0], [1]], "gram": None}, CertificateError, r"does not match its basis$"),
        ({"basis": [[0], [1]], "gram": ["10", "01"]}, CertificateError, r"does not match its basis$"),
        (
            {"basis": [[0]], "gram": [["0.5"]]},
            LimitError,
            r"^w\.sigma0\.gram: '0\.5' is not a bounded rational",
        ),
        ({"basis": [[0]], "gram": [[1]]}, LimitError, r"is not a bounded rational"),
    ],
)
def test_a_malformed_gram_block_is_a_document_error(block: Any, error: type, message: str) -> None:
    with pytest.raises(error, match=message):
        ok(LIN, _edit(LIN_CERT, ["sigma0"], block))


def test_an_empty_sigma0_and_an_exponent_of_eight() -> None:
    """An empty Gram block is sigma = 0 (its longest entry: none); an equality multiplier's
    monomial may have an exponent up to 2 MAX_DEGREE = 8."""
    assert ok(LIN, _edit(LIN_CERT, ["sigma0"], {"basis": [], "gram": []})) == (
        False,
        "the identity fails: 3 coefficients differ",
    )
    assert ok(NEG, _edit(NEG_CERT, ["multipliers", 0], {"basis": [], "gram": []})) == (
        False,
        "the identity fails: 2 coefficients differ",
    )
    c = _edit(TRIG_CERT, ["equality_multipliers", 0], {"monomials": [[0, 0], [8, 0]], "coeffs": ["-1", "0"]})
    assert ok(TRIG, c)[0] is True
    with pytest.raises(LimitError, match=r"a monomial is 2 exponents in \[0, 8\]"):
        ok(TRIG, _edit(TRIG_CERT, ["equality_multipliers", 0], {"monomials": [[9, 0]], "coeffs": ["0"]}))


def test_a_basis_of_400_is_read_then_checked_for_distinct_monomials() -> None:
    with pytest.raises(LimitError, match=r"^w\.sigma0\.basis: distinct monomials of degree at most 1$"):
        ok(LIN, _edit(LIN_CERT, ["sigma0"], {"basis": [[0]] * 400, "gram": []}))


def test_a_multiplier_of_a_degree_two_fact_at_half_degree_two() -> None:
    """Its room is (2 * 2 - 2) // 2 = 1: a basis of degree 2 is refused."""
    c = _edit(LIN_CERT, ["half_degree"], 2)
    c["multipliers"] = [
        {"basis": [[0], [1], [2]], "gram": [["1", "0", "0"], ["0", "0", "0"], ["0", "0", "0"]]}
    ]
    with pytest.raises(
        LimitError, match=r"^w\.multipliers\[0\]\.basis: distinct monomials of degree at most 1$"
    ):
        ok(LIN, c)
    c["multipliers"] = [{"basis": [[0], [1]], "gram": [["1", "0"], ["0", "0"]]}]
    assert ok(LIN, c)[0] is True


def test_psd_work_exactly_at_the_limit_is_allowed() -> None:
    """Blocks of 80, 23, 4, 3, 3, 1, 1, 1 monomials: 80^3 + 23^3 + ... = 2 * 64^3 exactly."""
    vs = sp.symbols("v0:6", real=True)
    p = problem(list(vs), [(0, 1)] * 6, sum(vs) - 9, (sp.Integer(-1),))
    m3, m2 = monomials(6, 3), monomials(6, 2)

    def block(basis: list) -> dict:
        return {"basis": [list(m) for m in basis], "gram": [["0"] * len(basis) for _ in basis]}

    cert = {
        "half_degree": 3,
        "sigma0": block(m3[:80]),
        "multipliers": [block(m3[:23])] + [block(m2[:k]) for k in (4, 3, 3, 1, 1, 1)],
    }
    assert sum(len(b["basis"]) ** 3 for b in [cert["sigma0"], *cert["multipliers"]]) == 2 * 64**3
    got = recheck_sos(cert, p, "w")
    assert got[0] is False and got[1].startswith("the identity fails")
    cert["multipliers"][-1] = block(m2[:2])
    with pytest.raises(LimitError, match=r"over the limit of 524288$"):
        recheck_sos(cert, p, "w")


def test_a_multiplier_block_is_bounded_by_its_own_room() -> None:
    """The box fact has degree 2: at half degree 1 its multiplier is a constant."""
    with pytest.raises(
        LimitError, match=r"^w\.multipliers\[0\]\.basis: distinct monomials of degree at most 0$"
    ):
        ok(LIN, _edit(LIN_CERT, ["multipliers", 0], {"basis": [[1]], "gram": [["1"]]}))
    with pytest.raises(CertificateError, match=r"^w\.multipliers\[0\]: a Gram block is an object$"):
        ok(LIN, _edit(LIN_CERT, ["multipliers", 0], "G"))


def test_gram_entries_up_to_4096_bits() -> None:
    """The longest entry two 2048-bit integers make is accepted (and costs four units)."""
    big = f"{2**2048 - 1}/{2**2047}"
    c = _edit(LIN_CERT, ["multipliers", 0, "gram", 0, 0], big)
    assert ok(LIN, c) == (False, "the identity fails: 2 coefficients differ")


@pytest.mark.parametrize(
    "block, message",
    [
        ({"monomials": [[0, 0]], "coeffs": ["-1"], "x": 1}, None),
        ("lam", r"^w\.equality_multipliers\[0\]: an object$"),
        (
            {"monomials": [[0, 0]], "coeffs": "-1"},
            r"^w\.equality_multipliers\[0\]\.coeffs: one coefficient per monomial$",
        ),
        ({"monomials": [[0, 0]], "coeffs": ["-1", "0"]}, r"one coefficient per monomial$"),
        (
            {"monomials": [[0]], "coeffs": ["-1"]},
            r"^w\.equality_multipliers\[0\]\.monomials: a monomial is 2 exponents",
        ),
        (
            {"monomials": [[0, 0]], "coeffs": ["-1.0"]},
            r"^w\.equality_multipliers\[0\]\.coeffs: '-1\.0' is not a bounded",
        ),
    ],
)
def test_equality_multipliers(block: Any, message: str | None) -> None:
    c = _edit(TRIG_CERT, ["equality_multipliers", 0], block)
    if message is None:
        assert ok(TRIG, c)[0] is True
    else:
        with pytest.raises(CertificateError, match=message):
            ok(TRIG, c)


def test_an_equality_multiplier_of_higher_degree() -> None:
    """lam = -1 + 0 c: a zero coefficient adds nothing; lam = -c adds c (c^2 + s^2 - 1)."""
    c = _edit(TRIG_CERT, ["equality_multipliers", 0], {"monomials": [[0, 0], [1, 0]], "coeffs": ["-1", "0"]})
    assert ok(TRIG, c)[0] is True
    c = _edit(TRIG_CERT, ["equality_multipliers", 0], {"monomials": [[0, 0], [1, 0]], "coeffs": ["-1", "1"]})
    assert ok(TRIG, c) == (False, "the identity fails: 3 coefficients differ")


def test_distinct_variables() -> None:
    with pytest.raises(GrammarError, match=r"^w\.problem\.variables: 'x' is listed twice$"):
        recheck_sos(LIN_CERT, problem([x, x], [(-1, 1), (-1, 1)], x - 2), "w")


# --------------------------------------------------------------------------- costs


def test_gram_work_is_the_sum_of_cubes_and_refused_past_the_limit() -> None:
    assert sos_check.MAX_GRAM_WORK == 2 * 64**3
    doc = {"sigma0": {"basis": [[0]] * 64}, "multipliers": [{"basis": [[0]] * 64}]}
    assert gram_work(doc, "w") == 2 * 64**3
    assert (
        gram_work({"sigma0": {"basis": [[0]] * 3}, "multipliers": [{"basis": [[0]] * 2}, "x", {}]}, "w") == 35
    )
    assert gram_work({"sigma0": None, "multipliers": None}, "w") == 0
    doc["multipliers"].append({"basis": [[0]]})
    with pytest.raises(
        LimitError,
        match=r"^w: Gram matrices of sizes \[1, 64, 64\] \(sum of size\^3 524289\) are over the limit of 524288$",
    ):
        gram_work(doc, "w")
    # the three largest are named
    doc = {"sigma0": {"basis": [[0]] * 10}, "multipliers": [{"basis": [[0]] * 60}] * 3}
    with pytest.raises(
        LimitError, match=r"^w: Gram matrices of sizes \[60, 60, 60\] \(sum of size\^3 649000\)"
    ):
        gram_work(doc, "w")


def _seven(units_bits: list[int]) -> tuple[Any, dict]:
    """A claim in 7 variables with two constant constraints (facts of degree 0, whose
    multipliers have room 2, as sigma0): three 36 x 36 Gram blocks, and seven box facts
    with 8 x 8 ones. Entry lengths in bits per big block."""
    vs = sp.symbols("v0:7", real=True)
    p = problem(list(vs), [(0, 1)] * 7, sum(vs) - 9, (sp.Integer(-1), sp.Integer(-2)))
    big = monomials(7, 2)
    small = monomials(7, 1)

    def block(basis: list, bits: int | None) -> dict:
        g = [["0"] * len(basis) for _ in basis]
        if bits:
            g[0][0] = f"{2 ** (bits // 2) - 1}/{2 ** (bits - bits // 2 - 1)}"
        return {"basis": [list(m) for m in basis], "gram": g}

    cert = {
        "half_degree": 2,
        "sigma0": block(big, units_bits[0]),
        "multipliers": [block(big, units_bits[1]), block(big, units_bits[2])] + [block(small, None)] * 7,
    }
    return p, cert


def test_long_entries_cost_more_of_the_psd_work() -> None:
    """36^3 per big block, times one unit per 1024 bits of its longest entry (rounded up):
    three blocks at 3 units pass the work limit (and fail the identity), at 4 units they do not."""
    assert len(monomials(7, 2)) == 36
    p, cert = _seven([3072, 3072, 3072])
    assert recheck_sos(cert, p, "w") == (False, "the identity fails: 8 coefficients differ")
    p, cert = _seven([4095, 4095, 4095])
    with pytest.raises(
        LimitError,
        match=r"^w: Gram matrices of sizes \[36, 36, 36\] \(sum of size\^3 563456\) are over the limit of 524288$",
    ):
        recheck_sos(cert, p, "w")
    p, cert = _seven([3073, 3073, 3073])  # 3073 bits: four units
    with pytest.raises(LimitError, match=r"sum of size\^3 563456"):
        recheck_sos(cert, p, "w")
    p, cert = _seven([1, 1, 1])
    assert recheck_sos(cert, p, "w")[0] is False


# --------------------------------------------------------------------------- exact algebra


@pytest.mark.parametrize(
    "G, psd",
    [
        ([], True),
        ([["1"]], True),
        ([["0"]], True),
        ([["-1"]], False),
        ([["-1/1000000"]], False),
        ([["1", "1/2"], ["1/2", "1"]], True),
        ([["1", "1"], ["1", "1"]], True),  # singular: the exact LDL^T's zero pivot
        ([["0", "0"], ["0", "1"]], True),
        ([["0", "1"], ["1", "0"]], False),  # a zero pivot with its row not 0
        ([["1", "2"], ["2", "1"]], False),
        ([["1", "1"], ["1", "1/2"]], False),
        ([["1", "1", "0"], ["1", "1", "0"], ["0", "0", "2"]], True),
        ([["2", "1", "1"], ["1", "2", "1"], ["1", "1", "2"]], True),
        ([["1", "0", "1"], ["0", "1", "0"], ["1", "0", "1"]], True),
        ([["1", "0", "1"], ["0", "1", "0"], ["1", "0", "0"]], False),
        ([["1", "1"], ["0", "1"]], False),  # asymmetric
        ([["1", "0"], ["1", "1"]], False),
        ([["1", "0", "0"], ["0", "1", "1"], ["0", "0", "1"]], False),
        ([["0", "1"], ["1", "1"]], False),  # a zero pivot whose row is not 0, a positive one after it
        ([["0", "0"], ["0", "-1"]], False),  # a zero pivot and zero row, then a negative pivot
        ([["0", "0", "0"], ["0", "1", "0"], ["0", "0", "-1"]], False),
        ([["1", "1", "0"], ["1", "0", "0"], ["0", "0", "1"]], False),  # every row below a pivot eliminated
        ([["1", "1", "1"], ["1", "1", "1"], ["1", "1", "0"]], False),
    ],
)
def test_exact_psd(G: list, psd: bool) -> None:
    assert exact_psd([[Fraction(v) for v in row] for row in G]) is psd


def test_exact_psd_restores_the_precision() -> None:
    from flint import ctx

    old = ctx.prec
    exact_psd([[Fraction(1)]])
    assert ctx.prec == old


def test_monomials_and_gram_polynomials() -> None:
    assert monomials(2, 2) == [(0, 0), (1, 0), (0, 1), (2, 0), (1, 1), (0, 2)]
    assert monomials(3, 0) == [(0, 0, 0)]
    assert len(monomials(3, 3)) == 20
    F = Fraction
    assert gram_poly([(0,), (1,)], [[F(1), F(-1, 2)], [F(-1, 2), F(1)]]) == {
        (0,): F(1),
        (1,): F(-1),
        (2,): F(1),
    }
    assert gram_poly([(1, 0), (0, 1)], [[F(0), F(2)], [F(2), F(0)]]) == {(1, 1): F(4)}
    out = {(0,): F(1)}
    poly_acc(out, {(0,): F(2), (1,): F(3)})
    assert out == {(0,): F(3), (1,): F(3)}
    poly_acc(out, {(1,): F(3)}, -1)
    assert out == {(0,): F(3), (1,): F(0)}
    assert pdict(sp.Poly(R(3, 2) * x**2 - 1, x)) == {(2,): F(3, 2), (0,): F(-1)}


# --------------------------------------------------------------------------- polynomial form


def _value(form: Any, h: sp.Poly, at: dict) -> float:
    return float(h.as_expr().subs({v: at[str(v)] for v in form.variables}))


def _points(form: Any, p: Any, n: int = 41) -> list[dict]:
    """Points of S in the form's variables: a grid of the box, with c = cos v, s = sin v and
    each constant k at its value."""
    (v,) = p.variables
    lo, hi = (float(b) for b in p.box[0])
    out = []
    for i in range(n):
        t = lo + (hi - lo) * i / (n - 1)
        if any(float(g.subs(v, t)) > 0 for g in p.constraints):
            continue
        at = {str(v): t}
        for w in form.variables:
            name = str(w)
            if name == f"_cos_{v}":
                at[name] = math.cos(t)
            elif name == f"_sin_{v}":
                at[name] = math.sin(t)
        kappas = [w for w in form.variables if str(w).startswith("_k")]
        texts = [why.removeprefix("k encloses ") for _, why in form.nonneg if why.startswith("k encloses ")]
        for w, text in zip(kappas, texts, strict=True):
            at[str(w)] = float(sp.sympify(text))
        out.append(at)
    return out


@pytest.mark.parametrize(
    "p",
    [
        problem([x], [(-1, 1)], x - 2),
        problem([x], [(-1, 1)], sp.cos(x) - 2),
        problem([x], [(-R(3, 2), R(1, 2))], sp.sin(x) * x + sp.cos(x)),
        problem([x], [(-2, 2)], sp.cos(x) * x),
        problem([x], [(0, 1)], x - 2, (x - R(1, 2),)),
        problem([x], [(-1, 1)], sp.cos(x + 1) - x),
        problem([x], [(-R(1, 3), R(1, 5))], sp.sin(x) + x**2),
        problem([x], [(R(1, 10), sp.pi / 4)], sp.cos(x) - x),
        problem([x], [(-sp.pi / 2, sp.pi / 2)], sp.sin(x) - x),
    ],
)
def test_every_derived_fact_holds_on_s(p: Any) -> None:
    """A fact h >= 0 that fails somewhere on S would let a certificate prove a false claim."""
    form = polynomial_form(p)
    assert form is not None
    pts = _points(form, p)
    assert pts
    for h, why in form.nonneg:
        for at in pts:
            assert _value(form, h, at) >= -1e-12, (why, at)
    for e in form.equalities:
        for at in pts:
            assert abs(_value(form, e, at)) < 1e-12


def test_the_form_of_a_trig_claim() -> None:
    """cos/sin of a box within [-pi/2, pi/2]: c >= min(cos lo, cos hi), s between sin lo and
    sin hi (tight to 1e-8), v and s of the same sign, c^2 + s^2 = 1."""
    form = polynomial_form(problem([x], [(-R(1, 2), 1)], sp.sin(x) * x - sp.cos(x)))
    names = [str(v) for v in form.variables]
    assert names == ["x", "_cos_x", "_sin_x"]
    whys = [w for _, w in form.nonneg]
    assert whys == [
        "box of x",
        "cos x >= min(cos lo, cos hi)",
        "sin x between sin lo and sin hi",
        "x and sin x have the same sign",
    ]
    c, s = form.variables[1:]
    cmin = form.nonneg[1][0].as_expr() - c
    assert -cmin <= math.cos(1) and math.cos(1) - float(-cmin) < 1e-8
    band = form.nonneg[2][0].as_expr()
    lo_s, hi_s = sorted(float(r) for r in sp.solve(band, s))
    assert lo_s <= math.sin(-0.5) and math.sin(-0.5) - lo_s < 1e-8
    assert hi_s >= math.sin(1) and hi_s - math.sin(1) < 1e-8
    assert form.nonneg[3][0].as_expr() == x * s
    assert [e.as_expr() for e in form.equalities] == [c**2 + s**2 - 1]
    assert form.objective.as_expr() == x * s - c


def test_the_form_beyond_half_pi_and_of_an_unused_variable() -> None:
    form = polynomial_form(problem([x], [(-2, 2)], sp.cos(x) - 2))
    assert [str(v) for v in form.variables] == ["_cos_x", "_sin_x"]  # x itself is not used
    assert [w for _, w in form.nonneg] == ["cos x <= 1"]
    form = polynomial_form(problem([x], [(-1, 2)], sp.cos(x) - 2))
    assert [w for _, w in form.nonneg] == ["cos x <= 1"]
    form = polynomial_form(problem([x], [(-2, 1)], sp.cos(x) - 2))
    assert [w for _, w in form.nonneg] == ["cos x <= 1"]
    # cos lo and cos hi both below... a cos bound never below 0 on [-pi/2, pi/2]
    form = polynomial_form(problem([x], [(-sp.pi / 2, sp.pi / 2)], sp.cos(x) - 2))
    c = form.variables[0]
    assert form.nonneg[0][0].as_expr() == c


def test_the_form_of_irrational_constants_and_boxes() -> None:
    """pi becomes k in a rational enclosure tight to 1e-8; an irrational box end becomes a
    rational one outside it."""
    form = polynomial_form(problem([x], [(0, sp.pi)], x - sp.pi))
    names = [str(v) for v in form.variables]
    assert names == ["x", "_k0"]
    (hx, wx), (hk, wk) = form.nonneg
    assert wx == "box of x" and wk == "k encloses -pi"
    k = form.variables[1]
    lo, hi = sorted(float(r) for r in sp.solve(hk.as_expr(), k))
    assert lo < -math.pi < hi and hi - lo < 1e-8
    lo, hi = sorted(float(r) for r in sp.solve(hx.as_expr(), x))
    assert lo == 0 and math.pi < hi < math.pi + 1e-8
    form = polynomial_form(problem([x], [(-sp.pi, 0)], x + 1))
    lo, hi = sorted(float(r) for r in sp.solve(form.nonneg[0][0].as_expr(), x))
    assert -math.pi - 1e-8 < lo < -math.pi and hi == 0
    form = polynomial_form(problem([x, y], [(0, 1), (0, 1)], x * sp.sqrt(2) + y * sp.pi))
    assert [w for _, w in form.nonneg][2:] == ["k encloses sqrt(2)", "k encloses pi"]


def test_constraints_become_facts_first() -> None:
    form = polynomial_form(problem([x, y], [(0, 1), (-1, 1)], x + y - 3, (x - R(1, 2), y**2 - x)))
    assert [w for _, w in form.nonneg] == ["constraint 0", "constraint 1", "box of x", "box of y"]
    assert [h.as_expr() for h, _ in form.nonneg[:2]] == [R(1, 2) - x, x - y**2]
    assert form.nonneg[3][0].as_expr() == sp.expand((y + 1) * (1 - y))


@pytest.mark.parametrize(
    "p",
    [
        problem([x], [(0, 1)], sp.exp(x)),
        problem([x], [(0, 1)], sp.Abs(x)),
        problem([x], [(0, 1)], sp.Max(x, 0)),
        problem([x], [(0, 1)], x**5),  # degree above 4
        problem([x], [(0, 1)], x**17),  # past the expansion bound
        problem([x], [(0, 1)], sp.sin(x * y)),
        problem([x], [(0, 1)], sp.sin(x / 2)),
        problem([x], [(0, 1)], 1 / (x + 1)),
        problem([x], [(0, 1)], sp.sqrt(x)),
        problem([x], [(0, 1)], sp.Integer(3)),  # no variable
        problem([x, x], [(0, 1), (0, 1)], x),
        problem(sp.symbols("v0:8", real=True), [(0, 1)] * 8, sum(sp.symbols("v0:8", real=True))),
        problem([x], [(0, 1)], x - 2, (sp.tan(x),)),
        problem([x], [(1, 2)], sp.log(x) ** 2),  # a power of what is not polynomial
    ],
)
def test_what_has_no_polynomial_form(p: Any) -> None:
    assert polynomial_form(p) is None


def test_seven_variables_have_a_form() -> None:
    vs = sp.symbols("v0:7", real=True)
    assert polynomial_form(problem(list(vs), [(0, 1)] * 7, sum(vs))) is not None
    assert polynomial_form(problem([x], [(0, 1)], x**4 - 1)) is not None
    assert polynomial_form(problem([x], [(-1, 1)], sp.sin(2 * x) * sp.cos(2 * x))) is not None
    assert polynomial_form(problem([x], [(0, 1)], sp.Float(0.5) * x - 1)).objective.as_expr() == x / 2 - 1


@pytest.mark.parametrize(
    "e, bound",
    [
        (sp.Integer(3), (0, 1)),
        (x, (1, 1)),
        (x + y, (1, 2)),
        (x * y, (2, 1)),
        (3 * x * y, (2, 1)),
        ((x + y) ** 2, (2, 4)),
        ((x + y + 1) ** 3, (3, 27)),
        (x**16, (16, 1)),
        (sp.sin(2 * x), (2, 4)),
        (sp.cos(x + 1), (1, 2)),
        (sp.cos(x - 2 * y), (3, 8)),
        (sp.sin(x) * sp.cos(y) + x, (2, 5)),
        (x**17, None),
        (x**-1, None),
        (sp.sqrt(x), None),
        ((x + y) ** 15, None),  # 2^15 terms
        (sp.sin(x * y), None),
        (sp.sin(x / 2), None),
        (sp.sin(17 * x), None),
        (sp.exp(x), None),
        (sp.Abs(x), None),
    ],
)
def test_expansion_bounds_read_off_the_structure(e: Any, bound: tuple | None) -> None:
    """(degree, terms) bounds of the expansion, read before sympy expands anything (a size
    bomb is refused at the cost of reading it)."""
    assert sos_check._expansion(e) == bound


def test_rational_bounds_of_a_trig_value_are_strict_and_tight() -> None:
    from flint import arb

    v = arb(1).sin()
    lo, hi = sos_check._rational_below(v), sos_check._rational_above(v)
    assert lo < math.sin(1) < hi and hi - lo < 1e-8
    assert sos_check._rational_below(arb(0)) < 0 < sos_check._rational_above(arb(0))
