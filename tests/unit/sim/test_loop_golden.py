"""The preset's closed loop is the same before and after a refactor of control/ or sim/.

``loop_golden.json`` was recorded by ``make_loop_golden.py`` before the split of ``rnmpc.py`` and
``closed_loop.py``: statuses, the fallback chain's events, the first commands and the metrics of
the preset (rnmpc and dva, the two disturbance seeds of ``compare --seeds 2``).
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from make_loop_golden import GOLDEN, run

from rnmpc_verify.design import load_preset

GOLD = json.loads(GOLDEN.read_text("utf-8"))
RTOL = 1e-9


def _design(seed_offset: int):
    base = load_preset()
    return base if seed_offset == 0 else base.replace("disturbance.seed", base.disturbance.seed + seed_offset)


def _same(key: str, got: dict) -> None:
    want = GOLD[key]
    assert got["status"] == want["status"]
    assert got["chain"] == want["chain"]
    np.testing.assert_allclose(got["inputs"], want["inputs"], rtol=RTOL, atol=1e-12)
    np.testing.assert_allclose(got["final_state"], want["final_state"], rtol=RTOL, atol=1e-12)
    for k, v in want["metrics"].items():
        if isinstance(v, (float, list)):
            np.testing.assert_allclose(got["metrics"][k], v, rtol=RTOL, atol=1e-12, err_msg=k)
        else:
            assert got["metrics"][k] == v, k


@pytest.mark.parametrize("name", ["rnmpc", "dva"])
def test_preset_closed_loop_matches_the_golden(name):
    seed = load_preset().disturbance.seed
    _same(f"{name}/seed{seed}", run(_design(0), name))


@pytest.mark.slow
@pytest.mark.parametrize("name", ["rnmpc", "dva"])
def test_second_seed_closed_loop_matches_the_golden(name):
    seed = load_preset().disturbance.seed + 1
    _same(f"{name}/seed{seed}", run(_design(1), name))


def test_the_golden_can_fail():
    """A perturbed command must not match (the comparison is not vacuous)."""
    key = next(iter(GOLD))
    bad = json.loads(json.dumps(GOLD[key]))
    bad["inputs"][3][0] += 1e-6
    with pytest.raises(AssertionError):
        _same(key, bad)
