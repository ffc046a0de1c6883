"""SOS certificates with room: exact facial reduction; answers that do not hinge on a solver's last digits."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from rnmpc_verify.certify import sos
from rnmpc_verify.certify.problem import CERTIFIED, ForallProblem

x, y = sp.symbols("x y", real=True)


def _homogeneous() -> ForallProblem:
    """x^2 + x y - 7 y^2 <= 0 wherever x^2 <= 4 y^2 (a cone; convex in x, so the largest value is
    -y^2 at x = 2 y; the S-lemma multiplier 3/2 leaves [[1/2, -1/2], [-1/2, 1]], positive definite)."""
    return ForallProblem(
        name="cone",
        variables=(x, y),
        box=((-2, 2), (-1, 1)),
        objective=x**2 + x * y - 7 * y**2,
        constraints=(x**2 - 4 * y**2,),
        description="homogeneous quadratic on a cone",
    )


def test_facial_reduction_drops_what_a_homogeneous_claim_cannot_carry():
    """The constant monomial of sigma_0 and the box facts' constant multipliers only reach the constant
    coefficient, which -f lacks: exactly zero in every certificate, so they leave the bases."""
    form = sos.polynomial_form(_homogeneous())
    bases = sos.facial_reduction(form, 1)
    assert (0, 0) not in bases[0] and set(bases[0]) == {(1, 0), (0, 1)}
    kinds = [w for h, w in form.nonneg]
    for basis, why in zip(bases[1:], kinds, strict=True):
        # the cone's multiplier stays; every box fact has a positive constant term and goes
        assert (basis == [(0, 0)]) == why.startswith("constraint"), why


def test_homogeneous_claim_is_certified_with_room():
    """Without the reduction the SDP's optimum is t = 0 (sigma_0's constant entry must vanish)."""
    p = _homogeneous()
    form = sos.polynomial_form(p)
    sol = sos._solve(form, 1, sos.facial_reduction(form, 1))
    assert sol is not None and sol["t"] > 1e-3
    d = sos.sos_decide(p, budget_s=5.0)
    assert d.status == CERTIFIED
    assert sos.recheck_sos(d.evidence, p)[0]


def _perturbed(sol: dict, rng: np.random.Generator, eps: float, relative: bool) -> dict:
    def noise(a: np.ndarray) -> np.ndarray:
        return eps * (np.abs(a) if relative else 1.0) * rng.uniform(-1.0, 1.0, a.shape)

    out = dict(sol)
    out["blocks"] = [(b, G + noise(G), h) for b, G, h in sol["blocks"]]
    out["eqs"] = [(m, lam + noise(lam), e) for m, lam, e in sol["eqs"]]
    return out


@pytest.fixture(scope="module")
def repaired_decrease_sector() -> ForallProblem:
    from rnmpc_verify.design import load_design
    from rnmpc_verify.pathfollow.conditions import terminal

    design = load_design("rnmpc_verify/presets/tase2024_repaired.toml")
    (p,) = terminal(design).of("decrease_sector")
    return p


def test_repaired_preset_decrease_sector_is_certified(repaired_decrease_sector):
    """The repaired preset's decrease claim (issue 22: 'rounding failed (t = -4.42e-09)')."""
    d = sos.sos_decide(repaired_decrease_sector, budget_s=5.0)
    assert d.status == CERTIFIED, d.notes
    assert sos.recheck_sos(d.evidence, repaired_decrease_sector)[0]


@pytest.mark.parametrize("relative", [False, True])
def test_a_solver_answer_perturbed_by_1e7_gives_the_same_certificate(repaired_decrease_sector, relative):
    """Property: the same claim with every number of the solver's answer moved by 1e-7 (absolute, or
    relative to the entry) still rounds to an exactly checked certificate: no flip between runs or
    library versions whose last digits differ."""
    form = sos.polynomial_form(repaired_decrease_sector)
    sol = sos._solve(form, 1, sos.facial_reduction(form, 1))
    assert sol is not None
    rng = np.random.default_rng(22)
    for _ in range(10):
        cert = sos._exact_certificate(form, _perturbed(sol, rng, 1e-7, relative))
        assert cert is not None
        doc = {"half_degree": 1, **cert}
        assert sos.recheck_sos(doc, repaired_decrease_sector)[0]


def test_the_wall_cap_stops_an_sos_decision_and_says_so(monkeypatch):
    """The clock may stop an SOS decision, never decide it: past the cap the answer is inconclusive
    with a note that says the cap stopped it (it said 'SDP infeasible or failed')."""
    from rnmpc_verify.certify import work

    real = work.time.perf_counter
    t0 = real()
    monkeypatch.setattr(work.time, "perf_counter", lambda: t0 + 1e6 * (real() - t0))
    d = sos.sos_decide(_homogeneous(), budget_s=5.0)
    assert d.status != CERTIFIED
    assert any("wall-clock cap" in n for n in d.notes), d.notes
