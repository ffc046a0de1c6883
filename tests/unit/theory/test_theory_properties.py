"""Property tests of the theory modules over designs built constructively from valid ranges."""

from __future__ import annotations

from hypothesis import given
from hypothesis import strategies as st

from rnmpc_verify import testing as rt
from rnmpc_verify.settings import HOLDS
from rnmpc_verify.theory import eq23, lemma1, property1, theorem2

# surge_max, heave_max, dt, horizon varied around the preset within their valid ranges
designs = rt.designs()


@given(designs)
def test_literal_bounds_dominate_structural(d) -> None:  # noqa: ANN001
    """Property: the literal constants are never smaller than the structural (tight) ones."""
    assert property1.lipschitz(d, "literal") >= property1.lipschitz(d, "structural") - 1e-12
    lit, stc = lemma1.tightening_radii(d, "literal"), lemma1.tightening_radii(d, "structural")
    for a, b in zip(lit.position, stc.position):
        assert a >= b - 1e-9 * max(1.0, b)


@st.composite
def _plant_cases(draw):  # noqa: ANN001, ANN202
    d = draw(designs)
    n = d.mpc.horizon
    return d, draw(rt.initial_states(d)), draw(rt.input_sequences(d, n)), draw(rt.disturbance_sequences(d, n))


@given(_plant_cases())
def test_structural_radius_bounds_a_simulated_plant(case) -> None:  # noqa: ANN001
    """Property: with the same inputs, the disturbed plant stays within the structural radius of
    the nominal prediction at every step (random inputs in U, disturbances |w| <= w_bar)."""
    d, x0, u, w = case
    chk = rt.prediction_error_check(d, x0, u, w, "structural")
    radii = lemma1.tightening_radii(d, "structural").position
    for i, err in enumerate(chk.euler.error_position[1:]):  # the Euler plant of Eq. (4)
        assert err <= radii[i + 1] * (1 + 1e-12) + 1e-9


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
