"""The preset's honest check document, computed once per session (what ``check --format json``
prints)."""

from __future__ import annotations

import copy
import json
from typing import Any

import pytest


@pytest.fixture(scope="session")
def honest() -> dict[str, Any]:
    from rnmpc_verify.certify.checklist import run_checklist
    from rnmpc_verify.design import load_preset

    return json.loads(json.dumps(run_checklist(load_preset()).to_json(), allow_nan=False))


@pytest.fixture()
def doc(honest: dict[str, Any]) -> dict[str, Any]:
    return copy.deepcopy(honest)


