"""The closed loop's per-interval batches give the per-step answers bit for bit.

``simulate`` integrates a control interval's RK4 substeps in one call (``rk4_steps``), checks the
waypoint chords in plain floats (``chord_distances``) and casts the interval's sonar scans together
(``World.fan_casts``, ``MultibeamSonar.scans``). Each is compared here, exactly, against the per-step
computation it replaced (the loop golden depends on it).
"""

from __future__ import annotations

import numpy as np
import pytest

from rnmpc_verify.design import load_preset
from rnmpc_verify.sim import Disturbance
from rnmpc_verify.sim.plant import _scalar_field, chord_distance, chord_distances, rk4_steps
from rnmpc_verify.sim.sonar import MultibeamSonar, SonarOptions
from rnmpc_verify.sim.world import flat_world, seamounts_world, tase2024_world

WORLDS = {
    "tase2024": lambda: tase2024_world(0),
    "seamounts": lambda: seamounts_world(3),
    "flat+discs": lambda: flat_world(discs=((500.0, 1400.0, 20.0), (2500.0, 1300.0, 40.0))),
}
DESIGN = load_preset()


def _rk4_reference(x, u, w, t, h):
    """The plant step as it was written per step (Eq. 2 lambdified, RK4, numpy state)."""
    f = _scalar_field()
    u0, u1 = float(u[0]), float(u[1])
    x0, z0, th0 = float(x[0]), float(x[1]), float(x[2])
    wm = w(t + 0.5 * h)
    a = f(x0, z0, th0, u0, u1, w(t))
    b = f(x0 + 0.5 * h * a[0], z0 + 0.5 * h * a[1], th0 + 0.5 * h * a[2], u0, u1, wm)
    c = f(x0 + 0.5 * h * b[0], z0 + 0.5 * h * b[1], th0 + 0.5 * h * b[2], u0, u1, wm)
    d = f(x0 + h * c[0], z0 + h * c[1], th0 + h * c[2], u0, u1, w(t + h))
    return np.array([v + (h / 6.0) * (a[i] + 2 * b[i] + 2 * c[i] + d[i])
                     for i, v in enumerate((x0, z0, th0))])


# bang_bang is piecewise constant: rk4_steps integrates it piece by piece (tests/unit/sim/test_heave_jumps.py)
@pytest.mark.parametrize("kind", ["heave_dynamics", "sinusoid"])
def test_rk4_steps_equal_the_per_step_integration(kind):
    g = np.random.default_rng(5)
    w = Disturbance(kind, 0.4, period=17.0, seed=3)
    h = 0.05
    for k in range(30):
        x = np.array([g.uniform(0, 5000), g.uniform(900, 1400), g.uniform(-0.6, 0.6)])
        u = np.array([g.uniform(0, 20), g.uniform(-0.1, 0.1)])
        ts = [(k * 20 + j) * h for j in range(20)]
        got = rk4_steps(x, u, w, ts, h)
        ref, want = x, []
        for t in ts:
            ref = _rk4_reference(ref, u, w, t, h)
            want.append(tuple(ref.tolist()))
        assert got == want
        # a plain callable gives the same as the Disturbance it wraps
        assert rk4_steps(x, u, lambda t: float(w(np.array(t))), ts, h) == got


def test_chord_distances_equal_the_array_form():
    g = np.random.default_rng(6)
    for _ in range(20_000):
        p0, p1, c = g.normal(size=2) * 500, g.normal(size=2) * 500, g.normal(size=2) * 500
        if g.uniform() < 0.1:
            p1 = p0.copy()  # a zero-length chord
        assert chord_distances(*p0, *p1, *c) == chord_distance(p0, p1, c)


def _poses(g: np.random.Generator, m: int) -> np.ndarray:
    x0, z0 = g.uniform(0, 10_000), g.uniform(900, 1470)
    if g.uniform() < 0.5:  # near a seamount, the wreck or a disc, where the fans see solid
        x0 = g.choice([800.0, 3300.0, 3250.0, 500.0, 2500.0]) + g.uniform(-100, 100)
        z0 = g.uniform(1200, 1440)
    k = np.arange(m)
    s = np.column_stack([x0 + 4.0 * k, z0 + g.uniform(-1, 1) * k, g.uniform(-1.5, 1.5, m)])
    if g.uniform() < 0.2:
        s[:, 2] = 0.0
    return s


@pytest.mark.parametrize("name", sorted(WORLDS))
def test_fan_casts_equal_one_fan_cast_per_origin(name):
    w = WORLDS[name]()
    son = MultibeamSonar.from_design(DESIGN)
    g = np.random.default_rng(7)
    hits = 0
    for _ in range(60):
        s = _poses(g, int(g.integers(1, 7)))
        heads = np.array([son.head(st) for st in s])
        for rng in (son.max_range, 30.0):
            many = w.fan_casts(heads, s[:, 2] + son.half_swath, son.beam_step, son.beam_count, rng)
            for i, o in enumerate(heads):
                one = w.fan_cast(o, s[i, 2] + son.half_swath, son.beam_step, son.beam_count, rng)
                assert np.array_equal(many[i], one), (name, s[i], rng)
                hits += int(np.isfinite(one).sum())
    assert hits > 5_000  # the fans hit solid often enough for the comparison to mean something


@pytest.mark.parametrize("name", sorted(WORLDS))
@pytest.mark.parametrize("options", [SonarOptions(),
                                     SonarOptions(split_distance=None, max_circle_radius=15.0)])
def test_scans_equal_one_scan_per_state(name, options):
    w = WORLDS[name]()
    son = MultibeamSonar.from_design(DESIGN, options)
    g = np.random.default_rng(8)
    circles = 0
    for k in range(40):
        s = _poses(g, int(g.integers(1, 7)))
        ts = [0.2 * (5 * k + i) for i in range(s.shape[0])]
        for a, b in zip(son.scans(w, s, ts), [son.scan(w, st, t) for st, t in zip(s, ts, strict=True)],
                        strict=True):
            assert a.t == b.t and np.array_equal(a.state, b.state)
            assert np.array_equal(a.ranges, b.ranges) and np.array_equal(a.valid, b.valid)
            assert np.array_equal(a.points, b.points, equal_nan=True)
            assert a.runs == b.runs and a.circles == b.circles
            circles += len(b.circles)
    assert circles > 20
    assert son.scans(w, np.zeros((0, 3)), []) == []
