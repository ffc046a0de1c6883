"""Synthesized terminal ingredients, certified on the nonlinear error map; and what must not pass."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rnmpc_verify import load_preset
from rnmpc_verify.certify.aggregate import decide_alone
from rnmpc_verify.pathfollow import conditions as cond
from rnmpc_verify.pathfollow.synthesis import synthesize
from rnmpc_verify.settings import FAILS, HOLDS


@pytest.fixture(scope="module")
def design():
    return (load_preset().replace("formulation.kind", "path_following")
            .replace("formulation.corridor", 35.0))


@pytest.fixture(scope="module")
def cert(design):
    return cond.terminal(design)


def ev(d, cid, reading="structural"):
    return decide_alone(d, f"pathfollow.{cid}", reading)


def test_every_claim_certified_with_thin_margins(design, cert) -> None:
    r = ev(design, "terminal_ingredients")
    assert r.verdict == HOLDS and r.evidence["kind"] in ("certificate", "sampled")
    assert all(c["status"] == "certified" for c in r.values["claims"] if c["claim"] != "decrease")
    # a margin pair: the certified room in the pitch-rate bound, and the room found above it
    assert 0 < r.margin <= r.margin_found < 5
    e_ext, p_ext = cert.ingredients.extents
    gam = 2.0 + 20.0 * math.radians(5.0) / 2  # w_bar dt + u_bar q_bar dt^2 / 2 (the vehicle's step)
    assert 5 < e_ext <= 35 - 4 * gam and 0 < math.degrees(p_ext) <= 10


def test_conditions_in_both_readings(design) -> None:
    rf = ev(design, "recursive_feasibility")
    assert rf.verdict == HOLDS and rf.margin >= 0
    lit = ev(design, "recursive_feasibility", "literal")
    # Remark 3's radii grow by L_f = 21 per step: T cannot sit in X_{N-1} of a 35 m corridor
    assert lit.verdict == FAILS and lit.evidence["kind"] == "closed_form" and lit.margin < 0
    iss = ev(design, "iss")
    assert iss.verdict == HOLDS and iss.values["cross_track_bound"] == 35.0
    assert ev(design, "iss", "literal").verdict == FAILS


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
    r = ev(d, "terminal_ingredients")
    assert r.verdict != HOLDS
    assert ev(d, "recursive_feasibility").verdict != HOLDS


def test_a_wrong_gain_is_refuted(design, cert) -> None:
    """Attack: the pitch gain with the wrong sign; invariance is refuted by a re-checked point."""
    ti = cert.ingredients
    d = (design.replace("formulation.gain", [ti.gain[0], -ti.gain[1]])
         .replace("formulation.terminal_set", [list(r) for r in ti.terminal_set])
         .replace("formulation.terminal_cost", [list(r) for r in ti.terminal_cost]))
    r = ev(d, "terminal_ingredients")
    assert [c["status"] for c in r.values["claims"] if c["claim"] == "invariance"] == ["refuted"]
    inv = [e for e in r.evidence["problems"] if e["name"] == "pathfollow.invariance"][0]
    assert inv["evidence"]["kind"] == "counterexample"
    assert ev(d, "terminal_ingredients").verdict == FAILS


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
    r = ev(d, "terminal_ingredients")
    assert r.verdict == FAILS  # invariance is refuted whatever the cost
    assert "no terminal cost" in r.values["blocking"]
