"""Hypothesis strategies and closed-loop property checks, for your own design's tests.

Point the strategies at your design file and let hypothesis drive the plant and the controller:

.. code-block:: python

    from hypothesis import given, settings
    from rnmpc_verify import load_design
    from rnmpc_verify import testing as rt

    MINE = load_design("my_auv.toml")
    N = MINE.mpc.horizon

    @given(rt.initial_states(MINE), rt.input_sequences(MINE, N), rt.disturbance_sequences(MINE, N))
    def test_lemma1_bounds_my_prediction_error(x0, inputs, heave):
        chk = rt.prediction_error_check(MINE, x0, inputs, heave, "structural")
        assert chk.euler.holds, chk.euler.violations   # the Euler plant of Eq. (4)

    @settings(max_examples=20, deadline=None)
    @given(rt.disturbance_sequences(MINE, 45, segments=3))
    def test_my_rnmpc_keeps_d_min_for_45_s(heave):
        chk = rt.closed_loop_check(MINE, heave, t_max=45.0)
        assert chk.holds, (chk.margin_clearance, chk.worst_clearance_time, chk.end_reason)

For the preset (``load_design(None)``) the first test passes and the second fails: hypothesis
finds w = +w_bar held (Assumption 1 holds) under which the clearance over the first seamount
drops to about 6.66 m, below d_min = 7 m. :func:`designs` varies the design itself
(``@given(rt.designs(base=MINE, vary=("mpc.dt", "limits.heave_max")))``).

The package: :mod:`.strategies` (hypothesis strategies; the only part that needs hypothesis),
:mod:`.checks` (Lemma 1 and closed-loop checks), :mod:`.closed_loop` (the controller's own claims
in closed loop: recursive feasibility, terminal invariance, the tube, arrival, clearance, all from
one run) and :mod:`.independent` (the re-check by another integrator and the world's geometry).
Without hypothesis the checks import and run; a strategy name raises ImportError.

Every strategy builds valid values by construction (no ``assume``): :func:`designs` draws
variants of a design with parameters inside their valid ranges (every draw is a validated
:class:`~rnmpc_verify.design.Design`), :func:`input_sequences` draws inputs inside U (14),
:func:`disturbance_sequences` draws heave samples with |w| <= w_bar (Assumption 1) or within a
``bound`` you give (above w_bar breaks the assumption on purpose), :func:`initial_states` and
:func:`observations` draw states and controller observations. The bounds themselves are drawn
often (worst cases sit on them). The checks return frozen dataclasses with per-step residuals
(positive: the bound holds with that room), never bare booleans, so a failing test shows the
numbers.

Symbols (the model comes from :mod:`rnmpc_verify.model`, the radii from
:func:`rnmpc_verify.theory.lemma1.tightening_radii`; nothing is retyped):

=====================================  ==============================  ======================================
paper                                  meaning                         code
=====================================  ==============================  ======================================
x_{k+1} = x_k + (J + K) dt  (4)        Euler plant with heave w_k      ``PredictionErrorCheck.euler``
x_dot = J + K  (2), RK4 sub-steps      the closed loop's plant (zero-  ``PredictionErrorCheck.continuous``
                                       order hold)
x_hat(k+i|k) = f(x_hat, u)  (5)-(6)    nominal prediction, same        (computed in the checks)
                                       inputs
gamma (L_f^i - 1)/(L_f - 1)  (8)       Lemma 1 radius, literal         ``radius_position`` (= pitch)
                                       reading
i gamma / 0  (structural)              position / pitch radius,        ``radius_position``, ``radius_pitch``
                                       structural
U = {u_min <= u <= u_bar, |q|<=q_bar}  input set (14)                  :func:`input_sequences`
|w| <= w_bar  (Assumption 1)           heave bound                     :func:`disturbance_sequences`
dist >= d_min  (31)                    clearance of the collision      ``ClosedLoopCheck.clearance_residual``
                                       disc
=====================================  ==============================  ======================================

Residual of a prediction step i. Literal reading (a 3-D ball, Remark 3): radius_i - ||e_i||.
Structural reading (separate position and pitch tightenings): min(position_i - ||e_pos,i||,
pitch_i - |e_theta,i|). A step violates the bound when its residual is below
``-PROPERTY_CHECK_TOL * max(1, radius_i, error_i)`` (round-off only).

What the checks measured on the preset (sampled, not certified): the Euler plant stays inside
both readings' radii for every admissible sequence drawn; the continuous plant the closed loop
simulates does not: with q = +-q_bar and w = -+w_bar the zero-order-hold pitch drift adds
about u_bar q_bar dt^2 / 2 (0.87 m) along the heave direction in every step, so the error after
one step is 2.87 m against gamma = 2 m (Lemma 1 covers Eq. 4, not the sampled Eq. 2).
"""

from __future__ import annotations

from typing import Any

from .checks import (
    ClosedLoopCheck,
    PlanContainmentCheck,
    PlantError,
    PredictionErrorCheck,
    closed_loop_check,
    plan_containment_check,
    prediction_error_check,
    run_closed_loop,
    sequence_disturbance,
)
from .closed_loop import (
    ARRIVAL_TIME_FACTOR,
    ArrivalCheck,
    ClearanceCheck,
    ClosedLoopProperties,
    FeasibilityCheck,
    TerminalCheck,
    TubeCheck,
    arrival,
    clearance,
    closed_loop_properties,
    recheck_independently,
    recursive_feasibility,
    terminal_invariance,
    tube_containment,
)
from .independent import IndependentReplay, geometric_clearance, replay_plant

#: the names that need hypothesis, served from :mod:`.strategies` on first use
_STRATEGIES = (
    "VARIABLE_KEYS",
    "DEFAULT_VARY",
    "designs",
    "input_sequences",
    "disturbance_sequences",
    "initial_states",
    "observations",
    "any_design",
    "ANY_DESIGN_RULES",
    "ANY_DESIGN_DECADES",
    "ANY_DESIGN_MAX_HORIZON",
    "ANY_DESIGN_MIN_ANGLE_DEG",
)

__all__ = [
    *_STRATEGIES,
    "sequence_disturbance",
    "PlantError",
    "PredictionErrorCheck",
    "prediction_error_check",
    "PlanContainmentCheck",
    "plan_containment_check",
    "ClosedLoopCheck",
    "closed_loop_check",
    "run_closed_loop",
    "FeasibilityCheck",
    "recursive_feasibility",
    "TerminalCheck",
    "terminal_invariance",
    "TubeCheck",
    "tube_containment",
    "ArrivalCheck",
    "arrival",
    "ARRIVAL_TIME_FACTOR",
    "ClearanceCheck",
    "clearance",
    "ClosedLoopProperties",
    "closed_loop_properties",
    "recheck_independently",
    "IndependentReplay",
    "replay_plant",
    "geometric_clearance",
    "load_every_module",
]


def load_every_module() -> int:
    """Import every module of rnmpc_verify; returns how many.

    Why: hypothesis draws about 5 % of its numbers from the literal constants of the project
    modules already imported. Without this, the examples of a derandomized property test depend on
    which modules earlier tests happened to load in the same process. With every module loaded
    before the first draw, they are the same in every process. The project's ``tests/conftest.py``
    calls this; call it before your own ``@given`` tests for the same reason.
    """
    import importlib
    import pkgutil

    import rnmpc_verify

    names = sorted(m.name for m in pkgutil.walk_packages(rnmpc_verify.__path__, "rnmpc_verify."))
    for name in names:
        importlib.import_module(name)
    return len(names)


def __getattr__(name: str) -> Any:
    if name in _STRATEGIES:
        try:
            from . import strategies
        except ImportError as exc:  # hypothesis is a test dependency, not a runtime one
            raise ImportError(
                f"rnmpc_verify.testing.{name} needs hypothesis: pip install 'rnmpc-verify[testing]'"
            ) from exc
        return getattr(strategies, name)
    raise AttributeError(f"module 'rnmpc_verify.testing' has no attribute {name!r}")
