"""The trajectory file is a versioned, validated document and carries the solver's statistics."""

from __future__ import annotations

import json

import numpy as np
import pytest

from rnmpc_verify.design import load_preset
from rnmpc_verify.documents.trajectory import SCHEMA_VERSION, TrajectoryDocument
from rnmpc_verify.errors import SimulationError
from rnmpc_verify.sim import SimOptions, compute_metrics, load_trajectory, make_controller, simulate

DESIGN = load_preset()


@pytest.fixture(scope="module")
def run():
    return simulate(DESIGN, make_controller(DESIGN, "rnmpc"), options=SimOptions(t_max=8.0), name="rnmpc")


def test_round_trip_keeps_every_array_and_the_stages(run, tmp_path):
    run.save(tmp_path)
    doc = json.loads((tmp_path / "trajectory.json").read_text())
    assert doc["schema_version"] == SCHEMA_VERSION and doc["kind"] == "rnmpc-verify trajectory"
    back = load_trajectory(tmp_path)
    for k in ("t", "states", "inputs", "solve_time", "solves", "solver_time", "plans", "circles"):
        np.testing.assert_array_equal(getattr(back, k), getattr(run, k), err_msg=k)
    assert back.status == run.status and back.stage == run.stage
    assert back.events == run.events


def test_solver_statistics_count_what_the_controller_did(run):
    s = run.solver_stats()
    assert s.calls == len(run.status) == 8
    assert s.primary_steps + s.fallback_steps <= s.calls
    assert s.primary_steps == sum(st == "sqp_qrqp_codegen" for st in run.stage)
    assert s.solver_calls == int(run.solves.sum()) >= s.calls
    assert 0 < s.solver_time_s <= float(run.solve_time.sum())
    m = compute_metrics(run, DESIGN)
    assert m.solver == s and m.to_dict()["solver"]["calls"] == 8


def test_dva_has_no_solver_steps():
    tr = simulate(DESIGN, make_controller(DESIGN, "dva"), options=SimOptions(t_max=3.0), name="dva")
    s = tr.solver_stats()
    assert s.primary_steps == 0 and s.fallback_steps == 0 and s.solver_calls == 0


@pytest.mark.parametrize("edit, where", [
    (lambda d: d.update(schema_version=2), "schema_version"),
    (lambda d: d.pop("controller"), "controller"),
    (lambda d: d.update(dt="fast"), "dt"),
    (lambda d: d.update(surprise=1), "surprise"),
])
def test_a_bad_document_is_an_error_naming_the_key(run, tmp_path, edit, where):
    run.save(tmp_path)
    p = tmp_path / "trajectory.json"
    doc = json.loads(p.read_text())
    edit(doc)
    p.write_text(json.dumps(doc))
    with pytest.raises(SimulationError, match=where):
        load_trajectory(tmp_path)


def test_codes_past_the_names_are_rejected(run, tmp_path):
    run.save(tmp_path)
    arr = dict(np.load(tmp_path / "trajectory.npz"))
    arr["stage_code"] = arr["stage_code"] + 99
    np.savez(tmp_path / "trajectory.npz", **arr)
    with pytest.raises(SimulationError, match="stage_code"):
        load_trajectory(tmp_path)


def test_the_schema_is_json_schema():
    schema = TrajectoryDocument.model_json_schema()
    assert "schema_version" in schema["properties"] and "solver" in schema["properties"]
