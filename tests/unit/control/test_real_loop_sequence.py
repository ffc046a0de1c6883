"""The benchmark's recorded real-loop sequence is what the default RNMPC saw in the preset's closed loop."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from rnmpc_verify.control import RNMPC, Circle, Observation
from rnmpc_verify.design import load_preset

ROOT = Path(__file__).resolve().parents[3]
SEQ = ROOT / "benchmarks" / "data" / "real_loop_observations.json"
GOLD = ROOT / "tests" / "unit" / "sim" / "loop_golden.json"


def test_replaying_the_sequence_gives_the_closed_loop_commands():
    rows = json.loads(SEQ.read_text())["observations"]
    gold = json.loads(GOLD.read_text())["rnmpc/seed0"]
    assert len(rows) == len(gold["status"])
    d = load_preset()
    c = RNMPC(d)
    n = len(gold["inputs"])
    for k, r in enumerate(rows[:n]):
        obs = Observation(r["t"], np.array(r["state"]), r["waypoint_index"], tuple(r["target"]),
                          tuple(Circle(*x) for x in r["circles"]), r["altitude"])
        out = c(obs)
        assert out.status == gold["status"][k], k
        np.testing.assert_allclose(out.u, gold["inputs"][k], rtol=1e-9, atol=1e-12, err_msg=str(k))
