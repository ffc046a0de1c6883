"""Property tests of the theory modules over designs built constructively from valid ranges."""

from __future__ import annotations

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from rnmpc_verify import load_preset, model
from rnmpc_verify.settings import HOLDS
from rnmpc_verify.theory import eq23, lemma1, property1, theorem2

PRESET = load_preset()

designs = st.builds(
    lambda u, w, dt, n: (PRESET.replace("limits.surge_max", u).replace("limits.heave_max", w)
                         .replace("mpc.dt", dt).replace("mpc.horizon", n)),
    st.floats(0.5, 30.0), st.floats(0.0, 5.0), st.floats(0.05, 2.0), st.integers(1, 8))


@given(designs)
def test_literal_bounds_dominate_structural(d) -> None:  # noqa: ANN001
    """Property: the literal constants are never smaller than the structural (tight) ones."""
    assert property1.lipschitz(d, "literal") >= property1.lipschitz(d, "structural") - 1e-12
    lit, stc = lemma1.tightening_radii(d, "literal"), lemma1.tightening_radii(d, "structural")
    for a, b in zip(lit.position, stc.position):
        assert a >= b - 1e-9 * max(1.0, b)


@given(designs, st.integers(0, 2**32 - 1))
def test_structural_radius_bounds_a_simulated_plant(d, seed: int) -> None:  # noqa: ANN001
    """Property: with the same inputs, the disturbed plant stays within the structural radius of
    the nominal prediction at every step (random inputs in U, disturbances |w| <= w_bar)."""
    rng = np.random.default_rng(seed)
    n, dt, wbar = d.mpc.horizon, d.mpc.dt, d.limits.heave_max
    radii = lemma1.tightening_radii(d, "structural").position
    x = np.array([100.0, 1300.0, rng.uniform(-0.7, 0.7)])
    xh = x.copy()
    for i in range(n):
        u = np.array([rng.uniform(0, d.limits.surge_max),
                      rng.uniform(-d.limits.pitch_rate_max, d.limits.pitch_rate_max)])
        w = wbar * rng.uniform(-1, 1)
        x = x + dt * model.continuous_numpy(x, u, w)
        xh = model.nominal_numpy(xh, u, dt)
        assert np.linalg.norm(x - xh) <= radii[i + 1] * (1 + 1e-12) + 1e-9


@given(designs)
def test_admissible_choice_satisfies_34(d) -> None:  # noqa: ANN001
    """Property: whenever terminal_parameters calls its choice admissible, (34) holds for it and
    eps_f lies in the (23) interval."""
    for r in ("literal", "structural"):
        tp = eq23.terminal_parameters(d, r)
        if not tp.admissible:
            assert tp.reason
            continue
        lo, hi = eq23.level_coefficients(d, r)
        assert lo * tp.epsilon**2 <= tp.epsilon_f * (1 + 1e-12) <= hi * tp.epsilon**2 * (1 + 1e-9)
        assert theorem2.evaluate(d, r, tp.epsilon, tp.epsilon_f).verdict == HOLDS
