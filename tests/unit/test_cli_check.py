"""``rnmpc-verify check``: the CLI prints what the Python API returns.

The for-all engines run against a time budget, so two runs can differ in how far they got; for
the equality test the checklist's ``decide`` is replaced by the deterministic, seeded sampler
(the same problems, the same interface), in both the CLI run and the API run.
"""

from __future__ import annotations

import io
import json
from pathlib import Path

import pytest

from rnmpc_verify import load_preset
from rnmpc_verify.certify import checklist as cl
from rnmpc_verify.certify.sampling import sample_decide
from rnmpc_verify.cli import main


@pytest.fixture()
def deterministic(monkeypatch: pytest.MonkeyPatch) -> None:
    def det(problem, budget_s=5.0):  # noqa: ANN001, ANN202
        return sample_decide(problem, budget_s=budget_s, n_random=2000, seed=0)

    monkeypatch.setattr(cl, "decide", det)


def _strip_times(obj):  # noqa: ANN001, ANN202
    if isinstance(obj, dict):
        return {k: _strip_times(v) for k, v in obj.items() if k != "elapsed_s"}
    if isinstance(obj, list):
        return [_strip_times(v) for v in obj]
    return obj


@pytest.mark.parametrize("reading", ["both", "literal"])
def test_cli_json_equals_api(deterministic: None, reading: str) -> None:
    out, err = io.StringIO(), io.StringIO()
    rc = main(["check", "--format", "json", "--reading", reading, "--budget", "0.1"], out, err)
    readings = ("literal", "structural") if reading == "both" else (reading,)
    api = cl.run_checklist(load_preset(), readings=readings, budget_s=0.1)
    assert rc == api.exit_code == 1, err.getvalue()
    assert _strip_times(json.loads(out.getvalue())) == _strip_times(
        json.loads(json.dumps(api.to_json())))


def test_cli_text_table(deterministic: None) -> None:
    out, err = io.StringIO(), io.StringIO()
    rc = main(["check", "--budget", "0.1"], out, err)
    text = out.getvalue()
    assert rc == 1
    for spec in cl.SPECS:
        assert spec.id in text
    assert "FAILS" in text and "HOLDS" in text and "what would make it hold" in text


def test_cli_bad_file_exits_2(tmp_path: Path) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text("name = 'x'\n[mpc]\ndt = -1\n")
    err = io.StringIO()
    assert main(["check", str(bad)], io.StringIO(), err) == 2
    assert "design error" in err.getvalue()
    assert main(["check", str(tmp_path / "missing.toml")], io.StringIO(), io.StringIO()) == 2


def test_cli_bad_budget_exits_2() -> None:
    err = io.StringIO()
    assert main(["check", "--budget", "0"], io.StringIO(), err) == 2
    assert "budget" in err.getvalue()
