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
from collections import Counter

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
    # the first leg's length (its waypoint's x from the start's; the second waypoint is at 2100)
    ("mission.leg_length", MIN_MAGNITUDE, 2000.0),
]


def _set(raw: dict, key: str, value: float) -> None:
    if key == "mission.leg_length":
        raw["mission"]["waypoints"][0][0] = raw["mission"]["start"][0] + value
        return
    sec, leaf = key.split(".")
    raw[sec][leaf] = value


@st.composite
def raw_designs(draw):
    """A design file: one to three keys drawn log-uniformly (or at an end) over the range the
    design rules accept, the horizon in 1..12."""
    import math

    raw = copy.deepcopy(PRESET_RAW)
    raw["mpc"]["horizon"] = draw(st.integers(1, 12))
    for key, lo, hi in draw(
        st.lists(st.sampled_from(SCALARS), min_size=1, max_size=3, unique_by=lambda k: k[0])
    ):
        sign = -1.0 if hi < 0 else 1.0
        a, b = sorted((math.log(abs(lo)), math.log(abs(hi))))
        v = draw(st.one_of(st.sampled_from([abs(lo), abs(hi)]), st.floats(a, b).map(math.exp)))
        _set(raw, key, sign * v)
    return raw


@st.composite
def valid_designs(draw):
    """A validated design of :func:`raw_designs`; a draw the rules refuse is redrawn."""
    try:
        return design_from_dict(draw(raw_designs()), source="drawn.toml")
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


def _print(request: pytest.FixtureRequest, text: str) -> None:
    """The tally, printed past pytest's capture (the closing note quotes it), and appended to
    RNMPC_SWEEP_LOG if set."""
    capman = request.config.pluginmanager.getplugin("capturemanager")
    with capman.global_and_fixture_disabled():
        print(text, flush=True)
    _log(text)


def _log(text: str) -> None:
    if os.environ.get("RNMPC_SWEEP_LOG"):
        with open(os.environ["RNMPC_SWEEP_LOG"], "a") as f:
            f.write(text + "\n")


@pytest.mark.slow
@pytest.mark.nightly
def test_recheck_sweep(request):
    """Property: as above, over RNMPC_RECHECK_SWEEP drawn designs (default 200), each a distinct
    valid design (none is filtered out: a draw the rules refuse fails the sweep's count).

    ``check`` marks no claim as one recheck cannot verify (the design rules keep every statement
    it poses within the kernel's limits, :data:`~rnmpc_verify.design.MIN_MAGNITUDE`), so the
    issue's "exit 1 naming exactly the claims check marked" is exit 0 here. Printed: the designs,
    recheck's exit codes, the claims not verified, the largest CPU time of one check + recheck
    and the process's peak RSS."""
    import random
    import resource
    import time

    from hypothesis import Phase
    from hypothesis import seed as hyp_seed

    from rnmpc_verify.errors import CertificateError

    n = int(os.environ.get("RNMPC_RECHECK_SWEEP", "200"))
    seed = int(os.environ.get("RNMPC_SWEEP_SEED", str(random.randrange(2**32))))
    designs: dict[str, object] = {}
    drawn = [0]

    @hyp_seed(seed)
    @settings(max_examples=4 * n, deadline=None, database=None, phases=[Phase.generate])
    @given(raw=raw_designs())
    def collect(raw):
        if len(designs) < n:
            drawn[0] += 1
            designs.setdefault(json.dumps(raw, sort_keys=True, default=str), raw)

    collect()
    codes: Counter = Counter()
    failures, refused = [], 0
    worst_cpu = (0.0, "")
    for i, raw in enumerate(designs.values()):
        try:
            design = design_from_dict(copy.deepcopy(raw), source="drawn.toml")
        except DesignError as exc:
            refused += 1
            failures.append(f"design {i}: refused by the rules: {exc}")
            continue
        t0 = time.process_time()
        try:
            _, rep = recheck_own(design)
            rc, bad = (
                rep.exit_code,
                [f"{x.condition}[{x.reading}] {x.status}" for x in rep.lines if x.status != "verified"],
            )
        except CertificateError as exc:  # recheck refused check's own document
            rc, bad = 2, [str(exc)[:200]]
        except Exception as exc:  # noqa: BLE001 - an internal error is tallied, then fails the sweep
            rc, bad = 3, [f"{type(exc).__name__}: {str(exc)[:200]}"]
        cpu = time.process_time() - t0
        codes[rc] += 1
        worst_cpu = max(worst_cpu, (cpu, f"design {i}"))
        _log(f"design {i}: exit {rc}, {cpu:.1f} s CPU, not verified: {bad}")
        if rc != 0:  # check marks no claim, so every claim must verify
            failures.append(
                f"design {i}: exit {rc}, not verified: {bad}; design {json.dumps(raw, default=str)}"
            )
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    lines = [
        f"recheck sweep (seed {seed}): {len(designs)} distinct designs of {drawn[0]} drawn, "
        f"{refused} refused by the rules",
        "  recheck of check's own document: "
        + ", ".join(f"exit {rc}: {k}" for rc, k in sorted(codes.items()))
        + " (claims marked unverifiable by check: 0)",
        f"  largest CPU time of one check + recheck: {worst_cpu[0]:.1f} s, {worst_cpu[1]}",
        f"  peak RSS of the process: {rss:.0f} MiB",
        f"  failures: {len(failures)}",
        *(f"    {f}" for f in failures),
    ]
    _print(request, "\n".join(lines))
    assert not failures, "\n".join(lines)
    assert len(designs) >= n, f"only {len(designs)} distinct designs drawn of {n}"
