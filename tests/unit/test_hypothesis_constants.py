"""The public strategies draw the same examples whatever the process imported before.

hypothesis takes some of its numbers from the literal constants of the project modules already
imported, so a derandomized draw depended on import order: importing ``theory.registry`` first
changed the 7th of 20 ``any_design()`` examples. :func:`rnmpc_verify.testing.load_every_module`
loads them all before the first draw (``tests/conftest.py`` calls it)."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

_DRAW = """
import json
import rnmpc_verify
{pre}
from hypothesis import HealthCheck, Phase, given, seed, settings
from rnmpc_verify.testing import any_design, load_every_module
load_every_module()
out = []
@seed(0)
@settings(max_examples=12, database=None, phases=[Phase.generate], deadline=None,
          suppress_health_check=list(HealthCheck))
@given(any_design())
def draw(d):
    out.append([d.mpc.horizon, d.mpc.dt, d.limits.surge_max, d.limits.heave_max])
draw()
print(json.dumps(out))
"""


def _draws(pre: str) -> list:
    proc = subprocess.run([sys.executable, "-c", _DRAW.format(pre=pre)], capture_output=True, text=True, check=True)
    return json.loads(proc.stdout)


@pytest.mark.parametrize("pre", ["import rnmpc_verify.theory.registry", "import rnmpc_verify.pathfollow.repair"])
def test_any_design_draws_do_not_depend_on_what_was_imported_first(pre):
    assert _draws(pre) == _draws("")


def test_every_module_is_loaded():
    from rnmpc_verify.testing import load_every_module

    assert load_every_module() > 150
    assert "rnmpc_verify.campaign.falsify" in sys.modules and "rnmpc_verify.report.atlas" in sys.modules
