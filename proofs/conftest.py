"""The preset's proof run, computed once for the proof wrappers."""

from __future__ import annotations

import pytest

from rnmpc_verify import load_preset
from rnmpc_verify.obligations import ProofRun, run_proofs


@pytest.fixture(scope="session")
def preset_run() -> ProofRun:
    return run_proofs(load_preset())
