"""simulate / compare commands print and write what the Python API returns."""

import io
import json

import numpy as np
import pytest

from rnmpc_verify.cli import main
from rnmpc_verify.design import load_preset
from rnmpc_verify.sim.closed_loop import compare, compute_metrics, load_trajectory, simulate
from rnmpc_verify.control.dva import DVA

PRESET_TEXT = None


def _design_file(tmp_path, **changes):
    import tomllib
    from importlib import resources
    text = resources.files("rnmpc_verify.presets").joinpath("tase2024.toml").read_text("utf-8")
    for key, val in changes.items():
        section, name = key.split(".")
        assert f"\n{name} = " in text
        lines = text.splitlines()
        sec = lines.index(f"[{section}]")
        for i in range(sec + 1, len(lines)):
            if lines[i].startswith(f"{name} "):
                lines[i] = f"{name} = {val}"
                break
        text = "\n".join(lines) + "\n"
    tomllib.loads(text)
    p = tmp_path / "design.toml"
    p.write_text(text)
    return p


def test_simulate_dva_writes_arrays_metrics_and_plot(tmp_path):
    out = io.StringIO()
    rc = main(["simulate", "--controller", "dva", "-o", str(tmp_path / "run")], out=out, err=io.StringIO())
    d = load_preset()
    traj = simulate(d, DVA(d), name="dva")
    m = compute_metrics(traj, d)
    assert rc == (0 if (traj.completed and m.min_clearance >= d.mpc.safe_distance) else 1)
    for f in ("trajectory.npz", "trajectory.json", "metrics.json", "trajectory.png"):
        assert (tmp_path / "run" / f).stat().st_size > 0
    written = json.loads((tmp_path / "run" / "metrics.json").read_text())
    assert written["min_clearance"] == pytest.approx(m.min_clearance)
    assert written["end_reason"] == m.end_reason
    assert f"{m.min_clearance:.2f}" in out.getvalue()
    back = load_trajectory(tmp_path / "run")
    np.testing.assert_allclose(back.states, traj.states)


def test_simulate_exit_0_for_a_clean_run(tmp_path):
    f = _design_file(tmp_path, **{"dva.margin": "30.0"})
    rc = main(["simulate", str(f), "--controller", "dva", "-o", str(tmp_path / "ok")],
              out=io.StringIO(), err=io.StringIO())
    assert rc == 0


def test_simulate_bad_design_is_exit_2(tmp_path):
    err = io.StringIO()
    rc = main(["simulate", str(tmp_path / "missing.toml"), "-o", str(tmp_path)], out=io.StringIO(), err=err)
    assert rc == 2 and "does not exist" in err.getvalue()


def test_compare_api_claims_carry_margins():
    d = load_preset().replace("dva.margin", 30.0)
    res = compare(d, controllers=("dva",))
    (claim,) = res.claims
    m = res.metrics[0]
    assert claim.margin == pytest.approx(d.mpc.safe_distance - m.min_clearance)
    assert claim.verdict == ("holds" if claim.margin > 0 else "fails")


@pytest.mark.slow
def test_compare_command_writes_the_table(tmp_path):
    pytest.importorskip("rnmpc_verify.control.rnmpc")
    out = io.StringIO()
    rc = main(["compare", "-o", str(tmp_path)], out=out, err=io.StringIO())
    doc = json.loads((tmp_path / "comparison.json").read_text())
    broken = any(m["min_clearance"] < m["d_min"] for m in doc["metrics"].values())
    assert rc == (1 if broken else 0)  # a run below d_min (or colliding) exits 1
    assert out.getvalue().count("outcome:") == 2
    assert set(doc["metrics"]) == {"rnmpc", "dva"} and len(doc["claims"]) == 3
    assert (tmp_path / "comparison.png").exists() and (tmp_path / "rnmpc" / "trajectory.npz").exists()
    assert "closest approach wp1" in out.getvalue()
