"""Theorem 2 (recursive feasibility, Eq. 34) as obligations: preset statuses; the (34) failure
re-derived from the file's numbers with mpmath intervals."""

from __future__ import annotations

import mpmath
from proof_helpers import assert_expected, for_all_test

from rnmpc_verify import load_preset
from rnmpc_verify.obligations import run_proofs

EXPECTED = {"theorem2.shifted_states": "held", "theorem2.kappa_in_U": "fails",
            "theorem2.shifted_end_in_phi": "fails", "theorem2.shifted_end_in_22": "fails",
            "theorem2.eq34": "fails", "theorem2.eq34_satisfiable": "fails",
            "theorem2.fixed_target": "fails"}


def test_preset(preset_run) -> None:  # noqa: ANN001
    assert_expected(preset_run, "Theorem 2", EXPECTED)


def test_eq34_unsatisfiable_recomputed(preset_run) -> None:  # noqa: ANN001
    """Property: c eps_max / (2 lambda_P L_f^(N-1)) < gamma with eps_max = q_bar/|k2| = 5 deg,
    from the preset file's values (c = 0.06, lambda_P = 0.5, L_f = 21, N = 5, gamma = 2)."""
    d = load_preset()
    raw = d.raw
    mpmath.iv.prec = 200
    eps_max = mpmath.iv.pi * raw["limits"]["pitch_rate_max_deg"] / 180 / abs(raw["terminal"]["k2"])
    lf = 1 + raw["limits"]["surge_max"] * raw["mpc"]["dt"]
    best = mpmath.iv.mpf(6) / 100 * eps_max / (2 * mpmath.iv.mpf(1) / 2 * lf ** (raw["mpc"]["horizon"] - 1))
    assert (best - raw["limits"]["heave_max"] * raw["mpc"]["dt"]).b < 0
    assert str(preset_run.result("theorem2.eq34_satisfiable").exhibit()["epsilon_max"]) == "pi/36"


def test_no_heave_makes_the_shifted_end_point_step_hold() -> None:
    """w_bar = 0: the shifted end point is the old terminal state, so (22) holds there and the
    step turns green; the fixed-target premise still fails (X changes with the sonar)."""
    d = load_preset().replace("mission.waypoints", [[1600.0, 1300.0]]).replace("limits.heave_max", 0.0)
    run = run_proofs(d, only=("theorem2.fixed_target", "theorem2.shifted_end_in_22"))
    by = {r.id: r for r in run.results}
    assert by["theorem2.shifted_end_in_22"].status == "held"
    assert by["theorem2.fixed_target"].status == "fails" and "sonar" in by["theorem2.fixed_target"].reason
    assert "switches" not in by["theorem2.fixed_target"].reason


test_for_all_designs = for_all_test("Theorem 2")
