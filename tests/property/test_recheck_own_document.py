"""What ``check`` writes, ``recheck`` accepts: for random valid designs, including values at the
smallest accepted magnitude and the largest, the re-check of check's own document binds and
verifies every claim (exit 0); it is never refused (exit 2) nor does it reject a claim.

Check's document is built by the API (``run_checklist(..., fixes=False)``: the fixes are
advice that recheck does not bind) with a small work budget; ``test_recheck_sweep`` is the big
sweep (slow, nightly), the default run draws a few designs.
"""

from __future__ import annotations

import copy
import json
import os

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from rnmpc_verify import load_preset
from rnmpc_verify.design import MAX_MAGNITUDE, MIN_MAGNITUDE, design_from_dict
from rnmpc_verify.errors import DesignError

PRESET_RAW = load_preset().raw

#: (key, lowest, highest) of a log-uniform draw; extremes are drawn too.
SCALARS = [
    ("mpc.dt", MIN_MAGNITUDE, 10.0),
    ("limits.surge_max", MIN_MAGNITUDE, 1e3),
    ("limits.heave_max", MIN_MAGNITUDE, 10.0),
    ("limits.pitch_rate_max_deg", MIN_MAGNITUDE, 100.0),
    ("terminal.epsilon", MIN_MAGNITUDE, 1.0),
    ("terminal.epsilon_f", MIN_MAGNITUDE, 1.0),
    ("terminal.k1", -1e3, -MIN_MAGNITUDE),
    ("terminal.k2", -1e3, -MIN_MAGNITUDE),
    ("sonar.range", 1e-3, 1e6),
    ("mission.arrival_radius", MIN_MAGNITUDE, MAX_MAGNITUDE),
]


@st.composite
def valid_designs(draw):
    """A validated design: one to three keys drawn log-uniformly (or at an end) over the range
    the design rules accept, the horizon in 1..12; a draw the rules refuse is redrawn."""
    import math

    raw = copy.deepcopy(PRESET_RAW)
    raw["mpc"]["horizon"] = draw(st.integers(1, 12))
    for key, lo, hi in draw(
        st.lists(st.sampled_from(SCALARS), min_size=1, max_size=3, unique_by=lambda k: k[0])
    ):
        sign = -1.0 if hi < 0 else 1.0
        a, b = sorted((math.log(abs(lo)), math.log(abs(hi))))
        v = draw(st.one_of(st.sampled_from([abs(lo), abs(hi)]), st.floats(a, b).map(math.exp)))
        sec, leaf = key.split(".")
        raw[sec][leaf] = sign * v
    try:
        return design_from_dict(raw, source="drawn.toml")
    except DesignError:
        from hypothesis import reject

        reject()


def recheck_own(design):
    """(check's document, recheck's report of it)."""
    from rnmpc_verify.certify.checklist import run_checklist
    from rnmpc_verify.kernel import recheck_check_document

    doc = json.loads(json.dumps(run_checklist(design, budget_s=0.01, fixes=False).to_json()))
    return doc, recheck_check_document(doc)


def _assert_accepted(design) -> None:
    _, rep = recheck_own(design)
    bad = [(x.condition, x.reading, x.status, x.message[:160]) for x in rep.lines if x.status != "verified"]
    assert rep.exit_code == 0 and not bad, bad


@settings(
    max_examples=2, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much]
)
@given(design=valid_designs())
def test_recheck_accepts_check_own_document(design):
    """Property: recheck of check's own document binds and verifies every claim."""
    _assert_accepted(design)


@pytest.mark.parametrize(
    "key,value",
    [
        ("terminal.epsilon", MIN_MAGNITUDE),
        ("limits.pitch_rate_max_deg", MIN_MAGNITUDE),
        ("mpc.dt", MIN_MAGNITUDE),
    ],
)
def test_the_smallest_accepted_values_recheck(key, value):
    """At the smallest accepted magnitude (eps, q_bar, dt), check's document re-checks (at 1e-300
    recheck refused it: an integer of 2099 bits over the kernel's 2048)."""
    sec, leaf = key.split(".")
    raw = copy.deepcopy(PRESET_RAW)
    raw[sec][leaf] = value
    _assert_accepted(design_from_dict(raw, source="edge.toml"))


@pytest.mark.slow
@pytest.mark.nightly
@settings(
    max_examples=int(os.environ.get("RNMPC_RECHECK_SWEEP", "200")),
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
)
@given(design=valid_designs())
def test_recheck_sweep(design):
    """Property: as above, over many drawn designs."""
    _assert_accepted(design)
