"""Paths and streams an attacker (or an unlucky shell) hands the CLI: a name too long for the file
system, a loop of links, a link as the output directory, a closed standard output, an early-closed
pipe under PYTHONUNBUFFERED, a local cluster of 100 000 workers, an uncharted class taller than
the sea is deep. Each gets exit 2 and one line naming the thing, before any work; never a
traceback, never exit 3, never a silently cut document."""

from __future__ import annotations

import io
import os
import subprocess
import sys
from pathlib import Path

import pytest

from rnmpc_verify.cli import _whole_writes, main

ROOT = Path(__file__).resolve().parents[2]
LONG = "x" * 300  # past NAME_MAX (255) on every common file system


def _run(argv: list[str]) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    return main(argv, out=out, err=err), out.getvalue(), err.getvalue()


def _one_line(err: str) -> str:
    lines = [ln for ln in err.splitlines() if not ln.startswith("20")]  # progress lines carry a time
    assert len(lines) == 1 and "Traceback" not in err, err
    return lines[0]


def test_a_design_file_name_too_long_is_a_design_error(tmp_path: Path) -> None:
    for cmd in (["design", "show"], ["check"], ["prove"]):
        code, _, err = _run([*cmd, str(tmp_path / f"{LONG}.toml")])
        assert code == 2, (cmd, err)
        assert "too long" in _one_line(err).lower(), err


def test_an_output_directory_name_too_long_is_refused_before_any_work(tmp_path: Path) -> None:
    code, _, err = _run(["simulate", "tase2024", "--controller", "dva", "-o", str(tmp_path / LONG)])
    assert code == 2 and "cannot write" in _one_line(err) and "too long" in err.lower(), err
    assert list(tmp_path.iterdir()) == []


def test_a_loop_of_links_and_a_link_as_output_are_refused(tmp_path: Path) -> None:
    (tmp_path / "a").symlink_to(tmp_path / "b")
    (tmp_path / "b").symlink_to(tmp_path / "a")
    (tmp_path / "real").mkdir()
    (tmp_path / "link").symlink_to(tmp_path / "real")
    for out in ("a", "a/x", "link"):
        code, _, err = _run(["simulate", "tase2024", "--controller", "dva", "-o", str(tmp_path / out)])
        assert code == 2 and "cannot write" in _one_line(err), (out, err)
    assert "symbolic link" in _run(["simulate", "tase2024", "-o", str(tmp_path / "link")])[2]
    # nothing was replaced or left beside them
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a", "b", "link", "real"]
    assert (tmp_path / "link").is_symlink() and list((tmp_path / "real").iterdir()) == []


def _shell(cmd: str, **env: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        ["bash", "-c", cmd],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=ROOT,
        env={**os.environ, **env},
    )


def test_a_closed_standard_output_is_exit_2_with_one_line() -> None:
    p = _shell(f"{sys.executable} -m rnmpc_verify.cli design show tase2024 >&-")
    assert p.returncode == 2, p.stderr
    assert _one_line(p.stderr) == "rnmpc-verify: cannot write the output: standard output is closed"


def test_an_early_closed_pipe_is_reported_under_pythonunbuffered() -> None:
    """python -u writes through a raw file, whose write to a pipe may take part of the bytes:
    the document was cut and the run said nothing (exit 1, the verdict). Now: exit 2, one line."""
    cmd = (
        f"{sys.executable} -m rnmpc_verify.cli check tase2024 --format json --budget 0.05 | head -c 10 "
        ">/dev/null; exit ${PIPESTATUS[0]}"
    )
    p = _shell(cmd, PYTHONUNBUFFERED="1")
    assert p.returncode == 2, p.stderr[-500:]
    assert "Broken pipe" in _one_line(p.stderr), p.stderr[-500:]


def test_whole_writes_wraps_only_a_raw_stream_and_leaves_its_descriptor_open(tmp_path: Path) -> None:
    buffered = io.TextIOWrapper(io.BytesIO(), encoding="utf-8")
    assert _whole_writes(buffered) is buffered
    assert _whole_writes(None) is None
    raw = io.FileIO(tmp_path / "out", "wb")
    text = io.TextIOWrapper(raw, encoding="utf-8", write_through=True)  # what python -u has
    wrapped = _whole_writes(text)
    assert wrapped is not None and wrapped is not text
    wrapped.write("y" * 100_000)
    wrapped.close()  # closes its duplicate descriptor only
    text.write("z")
    text.close()
    assert (tmp_path / "out").read_bytes() == b"y" * 100_000 + b"z"


def test_a_local_cluster_is_bounded_before_it_starts(tmp_path: Path) -> None:
    code, _, err = _run(
        ["campaign", "tase2024", "--scenarios", "1", "--falsify", "0", "--workers", "100000",
         "-o", str(tmp_path / "c")]
    )
    assert code == 2 and "--workers must lie in 1..64" in _one_line(err), err
    assert not (tmp_path / "c").exists()


@pytest.mark.parametrize("family", ["inside", "outside"])
def test_an_uncharted_class_taller_than_the_sea_is_deep_is_refused(tmp_path: Path, family: str) -> None:
    preset = (ROOT / "rnmpc_verify" / "presets" / "tase2024_repaired.toml").read_text(encoding="utf-8")
    design = tmp_path / "d.toml"
    # the chart's shallowest seabed is about 1.45 km deep; outside the class the bumps are 1.5 H
    height = 5000.0 if family == "inside" else 1000.0
    design.write_text(preset + f"\n[world.unknown]\nmax_slope_deg = 30.0\nmax_height = {height}\n", "utf-8")
    code, _, err = _run(
        ["campaign", str(design), "--uncharted", family, "--scenarios", "2", "--falsify", "0",
         "--workers", "1", "-o", str(tmp_path / "c")]
    )
    assert code == 2 and "to the surface" in _one_line(err), err
    assert not (tmp_path / "c").exists()
