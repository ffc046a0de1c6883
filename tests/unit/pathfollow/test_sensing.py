"""pathfollow.sensing: the beam-gap lemma against brute-force ray casts, alpha* against the
sonar's range, and the condition's evidence re-checked (a forged alpha* rejected)."""

from __future__ import annotations

import copy
import json
import math
import tomllib
from pathlib import Path

import numpy as np
import pytest
import sympy as sp

from rnmpc_verify.pathfollow import sensing
from rnmpc_verify.sim.world import World

PRESET = Path(__file__).parents[3] / "rnmpc_verify" / "presets" / "tase2024_repaired.toml"


def _lipschitz_world(rng: np.random.Generator, slope: float) -> World:
    x = np.arange(0.0, 1000.0 + 1.0, 2.0)
    steps = rng.uniform(-slope, slope, x.size - 1) * 2.0
    z = 600.0 + np.concatenate([[0.0], np.cumsum(steps)])  # z down; |dz/dx| <= slope
    return World("lipschitz", x, z)


@pytest.mark.parametrize("seed", range(6))
def test_the_beam_below_a_solid_point_returns_within_the_wedge(seed: int) -> None:
    """Property: for graph terrain of any slope, the beam just below the direction of a solid point
    q0 at horizontal distance X returns at range <= X / cos(phi_i), from no lower than
    hidden_height(X, phi0, dbeta) below q0 (where the beam descends)."""
    rng = np.random.default_rng(seed)
    world = _lipschitz_world(rng, slope=float(rng.uniform(0.05, 3.0)))
    beta, step = math.radians(71.54), math.radians(float(rng.choice([0.28, 1.0, 3.0])))
    count = int(math.floor(2 * beta / step + 1e-9)) + 1
    ox = float(rng.uniform(200.0, 400.0))
    oz = float(world.seabed_depth(ox)) - float(rng.uniform(10.0, 60.0))
    pitch = float(rng.uniform(-0.3, 0.3))
    first = pitch + beta
    r_max = 400.0
    hits = world.fan_cast(np.array([ox, oz]), first, step, count, r_max)
    checked = 0
    for xq in np.arange(ox + 3.0, ox + 250.0, 1.7):
        zq = float(world.seabed_depth(xq)) + float(rng.uniform(0.0, 5.0))  # on or below the surface
        X = xq - ox
        phi0 = math.atan2(-(zq - oz), X)  # up-positive, as the beams
        i = math.ceil((first - phi0) / step - 1e-12)  # the beam at or just below phi0
        if not (0 <= i < count) or not (first - i * step < 0):
            continue
        a_i = first - i * step
        d = hits[i]
        assert math.isfinite(d), (xq, zq, i)
        assert d <= X / math.cos(a_i) * (1 + 1e-9) + 1e-9
        hit_up = -(oz - d * math.sin(a_i))
        assert hit_up >= -zq - sensing.hidden_height(X, phi0, step) - 1e-6
        checked += 1
    assert checked > 20


def _inputs(range_m: int, psi_deg: int = 3) -> sensing.SensingInputs:
    deg = lambda v: sp.Rational(v) * sp.pi / 180  # noqa: E731
    beta, dbeta = deg("71.54"), deg("0.28")
    n = int(2 * 71.54 / 0.28 + 1e-9) + 1
    return sensing.SensingInputs(
        u_lo=sp.Integer(16),
        u_hi=sp.Integer(20),
        w=sp.Integer(2),
        q=deg(5),
        theta_bar=deg(45),
        dt=sp.Integer(1),
        rate=sp.Integer(5),
        r_s=sp.Integer(range_m),
        beta=beta,
        beta_low=(n - 1) * dbeta - beta,
        dbeta=dbeta,
        l_b=sp.Rational("5.2"),
        d=sp.Rational("15.76"),
        e_bar=sp.Integer(30),
        psi_c=deg(psi_deg),
    )


LEG = sensing.LegInput(sp.Integer(0), sp.Integer(5), ((10.0, sp.Rational(1, 20)),), sp.Rational(1, 20))


def _alpha_star(range_m: int) -> sensing.Bisection:
    p = sensing.plan(_inputs(range_m), (LEG,))
    assert isinstance(p, sensing.Plan)
    return sensing.bisect_slope(p, sp.Integer(10))


def test_alpha_star_grows_with_the_sonar_range_and_a_40_m_sonar_certifies_none() -> None:
    """A longer sonar sees the slope earlier: alpha* (at H = 10 m) is monotone in the range, and
    with 40 m the escape cannot be certified for any slope (the refuted end is the least probe)."""
    got = {r: _alpha_star(r) for r in (40, 90, 120)}
    assert got[40].certified is None and got[40].refuted == sensing.SLOPE_STEP
    assert got[90].certified is not None and got[120].certified is not None
    assert 0 < got[90].certified < got[120].certified < 90
    # each end is an exact verdict: the certified end's terms hold, the refuted end's witness fails
    p = sensing.plan(_inputs(120), (LEG,))
    assert isinstance(p, sensing.Plan)
    from rnmpc_verify.kernel.margins import settle

    ok, _ = settle([t.margin() for t in p.terms(sensing._tan_deg(got[120].certified), sp.Integer(10))])
    assert ok == "holds"
    wit = p.witness(sensing._tan_deg(got[120].refuted), sp.Integer(10))
    assert wit is not None and settle([wit.margin()])[0] == "fails"


def test_bumps_below_the_charts_room_need_no_sensing() -> None:
    p = sensing.plan(_inputs(40), (LEG,))
    assert isinstance(p, sensing.Plan)
    assert p.holds(math.tan(math.radians(80)), 4.9) and not p.holds(math.tan(math.radians(80)), 5.1)


def _design_text(extra: str) -> str:
    import re

    # a forward-progress floor (the sonar cannot see beneath), and heave slow enough that the
    # watch's descent allowance has a fixed point (at w_bar = 2 m/s leg 1 sinks faster than its
    # fan looks down: no watch, no alpha*)
    body = re.sub(r"(?m)^surge_min = .*$", "surge_min = 16.0", PRESET.read_text(encoding="utf-8"))
    body = re.sub(r"(?m)^heave_max = .*$", "heave_max = 0.5", body)
    assert tomllib.loads(body)["limits"]["surge_min"] == 16.0
    assert tomllib.loads(body)["limits"]["heave_max"] == 0.5
    return body + extra


@pytest.mark.parametrize("argument_holds", [True, False])
def test_with_an_uncharted_class_the_verdict_rests_on_the_premises(
    monkeypatch: pytest.MonkeyPatch, argument_holds: bool
) -> None:
    """The escape argument rests on stated premises (cruise |psi| <= psi_c, ...) and is only a
    sufficient condition: with [world.unknown] neither outcome of it is a verdict of the vehicle,
    so the condition is inconclusive either way, never holds (nor fails without a world that is
    hit)."""
    from rnmpc_verify.design import load_design

    design = load_design(str(PRESET)).replace("world.unknown", {"max_slope_deg": 5.0, "max_height": 1.5})
    fake = sensing.Analysis(
        blocking=None, geometry=(), claim=(), slope=None, height=None, plan=None,
        inputs=_inputs(120), end_terms=(), claim_ok=argument_holds,
    )  # fmt: skip
    monkeypatch.setattr(sensing, "analyse", lambda d, r: fake)
    res = sensing.evaluate(design, "structural")
    assert res.verdict == "inconclusive" and res.margin is None
    assert res.values["argument_holds"] is argument_holds
    assert res.values["reason"].startswith("not established")


@pytest.mark.slow
def test_recheck_verifies_the_sensing_evidence_and_rejects_a_forged_alpha_star(tmp_path: Path) -> None:
    """check's document re-checks (the sensing line verified); a document whose alpha* is raised
    is rejected on that condition."""
    import io

    from rnmpc_verify.cli import main

    design = tmp_path / "d.toml"
    design.write_text(_design_text("\n[world.unknown]\nmax_slope_deg = 5.0\nmax_height = 1.5\n"), "utf-8")
    out = io.StringIO()
    main(["check", str(design), "--format", "json"], out=out, err=io.StringIO())
    doc = json.loads(out.getvalue())
    sensing = next(c for c in doc["conditions"] if c["id"] == "pathfollow.sensing")
    assert sensing["readings"]["structural"]["values"]["alpha_star_deg"]["certified"] is not None
    (tmp_path / "doc.json").write_text(json.dumps(doc), "utf-8")
    rout = io.StringIO()
    main(["recheck", str(tmp_path / "doc.json")], out=rout, err=io.StringIO())
    line = next(x for x in rout.getvalue().splitlines() if "pathfollow.sensing" in x)
    assert line.startswith("verified"), line
    forged = copy.deepcopy(doc)
    cond = next(c for c in forged["conditions"] if c["id"] == "pathfollow.sensing")
    cond["readings"]["structural"]["values"]["alpha_star_deg"]["certified"] = 89.999
    (tmp_path / "forged.json").write_text(json.dumps(forged), "utf-8")
    fout = io.StringIO()
    code = main(["recheck", str(tmp_path / "forged.json")], out=fout, err=io.StringIO())
    line = next(x for x in fout.getvalue().splitlines() if "pathfollow.sensing" in x)
    assert code == 1 and line.startswith("rejected"), line


def test_a_bin_without_a_watch_says_why_with_a_term_the_kernel_proves() -> None:
    """No progress, a fan that does not look below the leg, a descent allowance with no fixed point
    (the vehicle sinks faster than it advances times the fan's downward look): each is a
    NoWindow whose exact term the kernel proves false; plan() names the leg and the pitch bin."""
    from dataclasses import replace

    from rnmpc_verify.kernel.margins import settle

    deg = lambda v: sp.Rational(v) * sp.pi / 180  # noqa: E731
    cases = [
        (_inputs(120), (deg(72), deg(75)), "the fan's lowest beam does not look below"),
        (replace(_inputs(120, 24), u_lo=sp.Rational(1, 2)), (deg(0), deg(12)), "no forward progress"),
        (replace(_inputs(120, 24), u_lo=sp.Integer(5)), (deg(0), deg(12)), "the descent allowance does not converge"),
    ]
    for s, (a, b), start in cases:
        got = sensing.window(s, LEG, a, b)
        assert isinstance(got, sensing.NoWindow) and got.reason.startswith(start), got
        assert settle([got.term.margin()])[0] == "fails", got.term.label
    s = replace(_inputs(120, 24), u_lo=sp.Integer(5))
    p = sensing.plan(s, (LEG, LEG))
    assert not isinstance(p, sensing.Plan)
    j, reason, term = p
    assert j == 0 and reason.startswith("pitch error [0, 12] deg: the descent allowance does not converge")
    assert term.label == "leg 0, pitch error [0, 12] deg: the descent allowance converges: k xdot_lo - r_d > 0"
    assert "k xdot_lo - r_d = -" in reason
    # with the fast vehicle of the other tests every bin has its watch
    assert isinstance(sensing.plan(_inputs(120), (LEG,)), sensing.Plan)


@pytest.mark.parametrize(
    "key, value, start",
    [
        ("limits.surge_min", 0.6, "pitch error [-24.3, -12.1] deg: no forward progress"),
        ("sonar.half_swath_deg", 30.0, "pitch error [-24.3, -12.1] deg: the descent allowance does not converge"),
        ("limits.heave_max", 4.5, "pitch error [-12.1, 0] deg: the descent allowance does not converge"),
        (None, None, "pitch error [0, 12.1] deg: the descent allowance does not converge"),
    ],
)
def test_the_repaired_presets_variants_block_on_a_term_the_kernel_proves(key, value, start) -> None:  # noqa: ANN001
    """Found by a fuzz of 91 variants of the repaired preset (surge, heave, sonar, pitch limits):
    every design blocked for want of a watch names the bin and the reason, and the kernel proves
    its term false, so the blocking line is exact, not a float's opinion."""
    from rnmpc_verify.design import load_design
    from rnmpc_verify.kernel.margins import settle

    design = load_design(str(PRESET))
    if key is not None:
        design = design.replace(key, value)
    a = sensing.analyse(design, "structural")
    assert a.blocking is not None and a.blocking.startswith(f"leg 0: no watch: {start}"), a.blocking
    assert settle([a.geometry[-1].margin()])[0] == "fails"
