"""Weakened proof obligations that the other proof tests let live: each test puts a design just
on either side of the step's exact threshold, so a step that compares the wrong quantity, or
skips a case, gives the other status. Each fails with its mutant applied and passes on the real
obligations; they use ``run_proofs(design, only=...)`` and the statuses only."""

from __future__ import annotations

import math
from fractions import Fraction

import pytest

from rnmpc_verify import load_preset
from rnmpc_verify.obligations import run_proofs


def _status(design, oid: str):  # noqa: ANN001, ANN202
    return run_proofs(design, only=(oid,)).result(oid)


# --------------------------------------------------------------------------- theorem2.shifted_end_in_phi


@pytest.mark.parametrize(("eps_f", "want"), [(0.08, "held"), (0.1, "fails")])
def test_the_shifted_end_point_compares_the_squared_room(eps_f: float, want: str) -> None:
    """Mutant: eps_f / lambda_min(P) compared with the room eps - gamma, not its square.
    {V <= eps_f} reaches sqrt(eps_f / lambda_min(P)) from x_l, and one disturbance step adds
    gamma, so the step holds iff sqrt(eps_f/lambda) + gamma <= eps, i.e. eps_f/lambda <=
    (eps - gamma)^2. With eps = 1/2, gamma = 1/10, lambda_min(P) = 1/2: the room is 2/5 and
    its square 4/25, so eps_f = 8/100 sits exactly on it (held) and eps_f = 1/10 gives
    sqrt(1/5) + 1/10 = 0.547 > 1/2 (fails); the unsquared room 2/5 > 1/5 would hold both."""
    d = load_preset().replace("terminal.epsilon", 0.5).replace("limits.heave_max", 0.1)
    r = _status(d.replace("terminal.epsilon_f", eps_f), "theorem2.shifted_end_in_phi")
    assert r.status == want, r.reason


# --------------------------------------------------------------------------- (34): L_f^{N-1}


def _eq34_bound(eps: Fraction, eps_f: Fraction) -> Fraction:
    """(lambda_P eps^2 - eps_f) / (L_v L_f^{N-1}), L_v = 2 eps lambda_P, for the preset's
    lambda_max(P) = 1/2, L_f = 1 + u_bar dt = 21, N = 5."""
    lam, lf, n = Fraction(1, 2), Fraction(21), 5
    return (lam * eps**2 - eps_f) / (2 * eps * lam * lf ** (n - 1))


@pytest.mark.parametrize(("scale", "want"), [(0.9, "held"), (1.5, "fails")])
def test_eq34_divides_by_l_f_to_the_n_minus_1(scale: float, want: str) -> None:
    """Mutant: (34)'s right side with L_f^{N-2} (or L_f^N) for L_f^{N-1}. V's mismatch at the
    shifted end point x^(k+N-1|k) is the disturbance propagated over N - 1 steps, L_f^{N-1}
    gamma (Lemma 1), times L_v. With L_f = 21 a wrong power moves the bound by a factor 21:
    gamma at 0.9 of the bound holds and at 1.5 of it fails; L_f^{N-2} holds both, L_f^N fails
    both."""
    bound = _eq34_bound(Fraction(1, 2), Fraction(1, 10))
    d = load_preset().replace("terminal.epsilon", 0.5).replace("terminal.epsilon_f", 0.1)
    d = d.replace("limits.heave_max", float(bound * Fraction(scale)))  # dt = 1: gamma = w_bar
    assert d.mpc.dt == 1.0
    r = _status(d, "theorem2.eq34")
    assert r.status == want, r.reason


@pytest.mark.parametrize(("scale", "want"), [(0.9, "held"), (1.5, "fails")])
def test_eq34_satisfiable_divides_by_l_f_to_the_n_minus_1(scale: float, want: str) -> None:
    """Mutant: the same power in the best case of (34), c eps_max / (2 lambda_P L_f^{N-1})
    (eps_f at its lowest (23) value (lambda_P - c) eps^2). The preset's eps_max is
    q_bar/|k2| = pi/36, c = 0.06, lambda_P = 1/2: gamma at 0.9 of c eps_max / (2 lambda_P
    21^4) is satisfiable and at 1.5 of it is not."""
    best = 0.06 * (math.pi / 36) / (2 * 0.5 * 21**4)
    d = load_preset().replace("limits.heave_max", best * scale)
    r = _status(d, "theorem2.eq34_satisfiable")
    assert r.status == want, r.reason


# --------------------------------------------------------------------------- Remark 3: every i <= N


def test_remark3_checks_the_last_tightened_set() -> None:
    """Mutant: X_i's pitch band checked for i = 1..N-1 only. (9d) constrains the predictions up
    to i = N, so X_N = X ~ B_N must be non-empty too. With w_bar = 1e-5 (gamma = 1e-5, L_f =
    21): r_4 = 0.097 <= pi/4 < r_5 = 2.04, so only the last set is empty; the step fails at
    i = N, and a check that stops at N - 1 calls it held."""
    d = load_preset().replace("limits.heave_max", 1e-5)
    r = _status(d, "remark3.nonempty")
    assert r.status == "fails", r.reason
    assert r.exhibit()["i"] == d.mpc.horizon
    assert _status(load_preset().replace("limits.heave_max", 1e-6), "remark3.nonempty").status == "held"
