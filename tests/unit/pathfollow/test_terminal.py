"""Synthesized terminal ingredients, certified on the nonlinear error map; and what must not pass."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rnmpc_verify import load_preset
from rnmpc_verify.pathfollow import conditions as cond
from rnmpc_verify.pathfollow.synthesis import synthesize
from rnmpc_verify.settings import FAILS, HOLDS


@pytest.fixture(scope="module")
def design():
    return (load_preset().replace("formulation.kind", "path_following")
            .replace("formulation.corridor", 20.0))


@pytest.fixture(scope="module")
def cert(design):
    return cond.certify_terminal(design)


def test_every_claim_certified_with_thin_margins(design, cert) -> None:
    assert all(c[1] == "certified" for c in cert.claims), [(c[0], c[1]) for c in cert.claims]
    r = cond.terminal_ingredients(design, "structural")
    assert r.verdict == HOLDS and r.evidence["kind"] == "certificate"
    # the pitch-rate limit is nearly exhausted: under 0.2 deg/s left, but some
    assert 0 < r.margin < 0.2
    e_ext, p_ext = cert.ingredients.extents
    assert 5 < e_ext <= 20 - 4 * 2.0 and 0 < math.degrees(p_ext) <= 10


def test_conditions_in_both_readings(design) -> None:
    rf = cond.recursive_feasibility(design, "structural")
    assert rf.verdict == HOLDS and rf.margin >= 0
    lit = cond.recursive_feasibility(design, "literal")
    # Remark 3's radii grow by L_f = 21 per step: T cannot sit in X_{N-1} of a 20 m corridor
    assert lit.verdict == FAILS and lit.evidence["kind"] == "closed_form" and lit.margin < 0
    iss = cond.iss(design, "structural")
    assert iss.verdict == HOLDS and iss.values["cross_track_bound"] == 20.0
    assert cond.iss(design, "literal").verdict == FAILS


def test_nonlinear_map_keeps_sampled_points_inside(design, cert) -> None:
    """Consistency: 20000 points of T and heaves |w| <= w_bar, stepped by the Euler error map."""
    ti = cert.ingredients
    pt = np.array(ti.terminal_set)
    rng = np.random.default_rng(1)
    z = rng.normal(size=(20000, 2))
    z /= np.linalg.norm(z, axis=1, keepdims=True)
    r = np.sqrt(rng.uniform(size=(20000, 1)))
    xi = (r * z) @ np.linalg.inv(np.linalg.cholesky(pt))  # xi = L^-T y: xi^T P xi = |y|^2
    assert np.all(np.einsum("ij,jk,ik->i", xi, pt, xi) <= 1 + 1e-12)
    w = rng.uniform(-1, 1, size=20000) * design.limits.heave_max
    dt, ur = design.mpc.dt, ti.cruise_speed
    q = xi @ np.array(ti.gain)
    nxt = np.stack([xi[:, 0] - dt * ur * np.sin(xi[:, 1]) + dt * w * np.cos(xi[:, 1]),
                    xi[:, 1] + dt * q], axis=1)
    assert np.all(np.einsum("ij,jk,ik->i", nxt, pt, nxt) <= 1)
    assert np.all(np.abs(q) <= design.limits.pitch_rate_max)


def test_a_larger_set_is_not_certified(design, cert) -> None:
    """Attack: the file keeps the gain but doubles the set (P_T / 2): |K xi| <= q_bar breaks."""
    ti = cert.ingredients
    big = [[v / 2 for v in row] for row in ti.terminal_set]
    d = design.replace("formulation.gain", list(ti.gain)).replace("formulation.terminal_set", big)
    r = cond.terminal_ingredients(d, "structural")
    assert r.verdict != HOLDS
    assert cond.recursive_feasibility(d, "structural").verdict != HOLDS


def test_a_wrong_gain_is_refuted(design, cert) -> None:
    """Attack: the pitch gain with the wrong sign; invariance is refuted by a re-checked point."""
    ti = cert.ingredients
    d = (design.replace("formulation.gain", [ti.gain[0], -ti.gain[1]])
         .replace("formulation.terminal_set", [list(r) for r in ti.terminal_set])
         .replace("formulation.terminal_cost", [list(r) for r in ti.terminal_cost]))
    c = cond.certify_terminal(d)
    assert c.status("invariance") == "refuted"
    inv = [x for x in c.claims if x[0] == "invariance"][0]
    assert inv[4]["kind"] == "counterexample"
    assert cond.terminal_ingredients(d, "structural").verdict == FAILS


def test_no_set_exists_when_the_pitch_rate_is_too_small(design) -> None:
    """q_bar = 0.5 deg/s cannot hold 2 m/s of heave at 20 m/s: the synthesis says so."""
    from rnmpc_verify.errors import SolverError

    with pytest.raises(SolverError, match="no robustly invariant ellipsoid"):
        synthesize(design.replace("limits.pitch_rate_max_deg", 0.5))


def test_no_terminal_cost_still_gets_an_answer(design, cert) -> None:
    """The wrong-sign gain has no decreasing terminal cost: an answer (not a crash) that says so."""
    ti = cert.ingredients
    d = (design.replace("formulation.gain", [ti.gain[0], -ti.gain[1]])
         .replace("formulation.terminal_set", [list(r) for r in ti.terminal_set]))
    r = cond.terminal_ingredients(d, "structural")
    assert r.verdict == FAILS  # invariance is refuted whatever the cost
    assert "no terminal cost" in r.values["blocking"]
