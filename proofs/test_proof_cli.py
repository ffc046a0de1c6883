"""``rnmpc-verify prove``: per theorem, every step with its status; exit 1 naming the failing
steps for the preset; the printed run is the API's run."""

from __future__ import annotations

import io

from rnmpc_verify import load_preset
from rnmpc_verify.cli import main
from rnmpc_verify.obligations import REGISTRY, render_proof_run, run_proofs


def test_prove_preset_lists_every_step_and_exits_1() -> None:
    out, err = io.StringIO(), io.StringIO()
    assert main(["prove"], out=out, err=err) == 1
    text = out.getvalue()
    assert text == render_proof_run(run_proofs(load_preset()))
    for oid in REGISTRY:
        assert f" {oid} " in text, oid
    last = text.strip().splitlines()[-1]
    assert "failing: " in last and "theorem2.eq34" in last and "theorem1.eq20" not in last
    for t in ("Theorem 1: not proved", "Theorem 2: not proved", "Theorem 3: not proved"):
        assert t in text


def test_prove_bad_file_is_one_line_exit_2(tmp_path) -> None:  # noqa: ANN001
    bad = tmp_path / "bad.toml"
    bad.write_text("name = 1\n")
    out, err = io.StringIO(), io.StringIO()
    assert main(["prove", str(bad)], out=out, err=err) == 2
    assert out.getvalue() == "" and len(err.getvalue().strip().splitlines()) == 1


def test_proof_run_document_is_plain_json() -> None:
    """The run as a document (for a report's proof section): JSON types, one entry per step,
    failing ids as in the run."""
    import json

    run = run_proofs(load_preset())
    doc = json.loads(json.dumps(run.to_dict()))
    assert [s["id"] for s in doc["steps"]] == [r.id for r in run.results]
    assert doc["failing"] == list(run.failing) and doc["holds"] is False


def test_exact_values_past_the_str_limit_are_shortened_not_an_internal_error() -> None:
    """dt = 1e30 with N = 200 (valid: both at their limits) makes L_f^(N-1) a 6 000-digit integer;
    Theorem 2's (34) printed its exact right side and a counterexample, and str() of an integer
    past 4300 digits raised ValueError: `prove` and `report` exited 3 (the issue-24 edge sweep,
    seed 30, design 417). The step keeps its verdict and its text names the number by its ends and
    its length."""
    import json
    import sys

    d = load_preset().replace("mpc.dt", 10**30).replace("mpc.horizon", 200)
    run = run_proofs(d)
    eq34 = next(r for r in run.results if r.id == "theorem2.eq34")
    assert eq34.status == "fails" and "digits)" in eq34.reason and len(eq34.reason) < 400
    # (34)'s satisfiability step has a counterexample value of that size (its rhs_max)
    cx = [str(v) for r in run.results for _, v in r.counterexample]
    assert any("digits)" in v for v in cx) and max(map(len, cx)) < 400
    text = render_proof_run(run)
    json.dumps(run.to_dict())
    assert "theorem2.eq34" in text and sys.get_int_max_str_digits() == 4300  # the limit is restored
