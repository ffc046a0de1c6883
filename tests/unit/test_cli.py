"""The CLI is a thin shell: it prints what the API returns and never shows a traceback."""

from __future__ import annotations

import io
import json
import subprocess
import sys

from rnmpc_verify import load_preset
from rnmpc_verify.cli import main


def run(argv):
    out, err = io.StringIO(), io.StringIO()
    code = main(argv, out=out, err=err)
    return code, out.getvalue(), err.getvalue()


def test_design_show_json_equals_api() -> None:
    code, out, err = run(["design", "show", "--format", "json"])
    assert code == 0 and err == ""
    assert json.loads(out) == load_preset().to_dict()


def test_design_show_text_prints_preset() -> None:
    code, out, _ = run(["design", "show"])
    assert code == 0
    # rows of three cells only: a border or wrapped line has fewer (indexing one raised
    # IndexError whenever the set happened to yield it before the gamma row)
    rows = {tuple(c.strip() for c in line.split("│")[1:4]) for line in out.splitlines()}
    rows = {r for r in rows if len(r) == 3}
    assert "tase2024" in out and ("derived", "beam_count", "512") in rows
    assert any(r[1] == "gamma" and r[2] == "2" for r in rows)


def test_bad_file_exits_2_with_one_line(tmp_path) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text("name = 'x'\n[mpc]\ndt = -1\n")
    code, out, err = run(["design", "show", str(bad)])
    assert code == 2 and out == ""
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert "design error" in err


def test_bad_arguments_exit_2() -> None:
    code, _, err = run(["design", "show", "--format", "yaml"])
    assert code == 2 and "invalid choice" in err
    code, _, err = run(["no-such-command"])
    assert code == 2


def test_console_script_bad_file_no_traceback(tmp_path) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text("name = 1\n")
    proc = subprocess.run([sys.executable, "-m", "rnmpc_verify.cli", "design", "show", str(bad)],
                          capture_output=True, text=True)
    assert proc.returncode == 2
    assert proc.stderr.count("\n") == 1 and "Traceback" not in proc.stderr
