"""Every command that writes checks ``-o`` before any work: exit 2 with one line
``rnmpc-verify: cannot write DIR: <reason>``, and nothing is half-written.

The work itself (checklist, closed loops) is replaced by functions that fail the test if called,
so an exit of 2 (not 3) also shows that the check came first. Root ignores permission bits, so a
read-only file system is a real read-only bind mount where the machine allows one, and a patched
``tempfile.mkdtemp`` raising the errno otherwise.
"""

from __future__ import annotations

import errno
import io
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest

from rnmpc_verify.cli import main
from rnmpc_verify.errors import RnmpcError
from rnmpc_verify.report import writer

COMMANDS = (["report"], ["simulate"], ["compare"])


def _run(argv: list[str]) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    return main(argv, out=out, err=err), out.getvalue(), err.getvalue()


@pytest.fixture()
def no_work(monkeypatch: pytest.MonkeyPatch) -> None:
    """Any simulation or checking fails the test."""
    from rnmpc_verify.certify import checklist
    from rnmpc_verify.report import build
    from rnmpc_verify.sim import closed_loop

    def forbidden(*a, **k):  # noqa: ANN002, ANN003, ANN202
        raise AssertionError("work started before the output directory was checked")

    monkeypatch.setattr(build, "gather", forbidden)
    monkeypatch.setattr(checklist, "run_checklist", forbidden)
    monkeypatch.setattr(closed_loop, "simulate", forbidden)
    monkeypatch.setattr(closed_loop, "compare", forbidden)


def _assert_refused(argv: list[str], target: str, reason: str) -> None:
    code, out, err = _run([*argv, "-o", target])
    assert code == 2, err
    assert out == "" and err.count("\n") == 1 and "Traceback" not in err
    assert err == f"rnmpc-verify: cannot write {target}: {reason}\n" or (
        err.startswith(f"rnmpc-verify: cannot write {target}: ") and reason in err
    ), err


@pytest.mark.parametrize("argv", COMMANDS)
def test_missing_parent(argv: list[str], tmp_path: Path, no_work: None) -> None:
    target = str(tmp_path / "no" / "such" / "dir")
    _assert_refused(argv, target, f"its parent {tmp_path / 'no' / 'such'} does not exist")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("argv", COMMANDS)
def test_file_in_the_way(argv: list[str], tmp_path: Path, no_work: None) -> None:
    f = tmp_path / "out"
    f.write_text("mine")
    _assert_refused(argv, str(f), "a file is in the way")
    assert f.read_text() == "mine" and [p.name for p in tmp_path.iterdir()] == ["out"]
    # a file as the parent
    _assert_refused(argv, str(f / "sub"), f"{f} is a file, not a directory")


@pytest.mark.parametrize("argv", COMMANDS)
def test_proc_path(argv: list[str], no_work: None) -> None:
    if not Path("/proc/self").exists():
        pytest.skip("no /proc on this machine")
    code, _, err = _run([*argv, "-o", "/proc/x"])
    assert code == 2 and err.startswith("rnmpc-verify: cannot write /proc/x: ") and err.count("\n") == 1
    assert not Path("/proc/x").exists()


@pytest.mark.parametrize("argv", COMMANDS)
@pytest.mark.parametrize(
    "code_, words",
    [
        (errno.EROFS, "read-only file system"),
        (errno.EACCES, "permission denied"),
        (errno.ENOSPC, "no space left on device"),
    ],
)
def test_errno_reasons(
    argv: list[str], code_: int, words: str, tmp_path: Path, no_work: None, monkeypatch: pytest.MonkeyPatch
) -> None:
    def refuse(*a, **k):  # noqa: ANN002, ANN003, ANN202
        raise OSError(code_, os.strerror(code_))

    monkeypatch.setattr(writer.tempfile, "mkdtemp", refuse)
    _assert_refused(argv, str(tmp_path / "out"), words)
    assert list(tmp_path.iterdir()) == []


@pytest.fixture()
def read_only_dir(tmp_path: Path):  # noqa: ANN201
    """A real read-only bind mount (root only; skipped where mounting is not allowed)."""
    src, mnt = tmp_path / "src", tmp_path / "ro"
    src.mkdir()
    mnt.mkdir()
    ok = subprocess.run(["mount", "--bind", str(src), str(mnt)], capture_output=True).returncode == 0
    if ok:
        ok = subprocess.run(["mount", "-o", "remount,ro,bind", str(mnt)], capture_output=True).returncode == 0
        if not ok:
            subprocess.run(["umount", str(mnt)], capture_output=True)
    if not ok:
        pytest.skip("cannot make a read-only bind mount here (needs root and mount)")
    try:
        yield mnt
    finally:
        subprocess.run(["umount", str(mnt)], capture_output=True)


@pytest.mark.parametrize("argv", COMMANDS)
def test_read_only_file_system(argv: list[str], read_only_dir: Path, no_work: None) -> None:
    _assert_refused(argv, str(read_only_dir / "out"), "read-only file system")


def test_check_output_dir_is_the_api(tmp_path: Path) -> None:
    """The reusable check: a new directory is fine, a foreign non-empty one is refused by name,
    a previous output (holding the marker) is accepted for replacement."""
    assert writer.check_output_dir(tmp_path / "new", "x.json") == tmp_path / "new"
    d = tmp_path / "d"
    d.mkdir()
    (d / "notes.txt").write_text("keep")
    with pytest.raises(RnmpcError, match=r"cannot write .*holds files but no x\.json"):
        writer.check_output_dir(d, "x.json")
    (d / "x.json").write_text("{}")
    assert writer.check_output_dir(d, "x.json") == d


def test_output_dir_is_all_or_nothing(tmp_path: Path) -> None:
    d = tmp_path / "out"
    with writer.output_dir(d, "m.json") as tmp:
        (tmp / "m.json").write_text("1")
    assert (d / "m.json").read_text() == "1"
    with pytest.raises(RuntimeError):
        with writer.output_dir(d, "m.json") as tmp:
            (tmp / "m.json").write_text("2")
            (tmp / "half").write_text("written")
            raise RuntimeError("failed half way")
    assert sorted(p.name for p in d.iterdir()) == ["m.json"] and (d / "m.json").read_text() == "1"
    assert [p.name for p in tmp_path.iterdir()] == ["out"]  # no temporary sibling left


def test_simulate_failure_leaves_nothing(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A failure after the work started (here: the plot) leaves no output and no temporary dir."""
    from rnmpc_verify.report import plots
    from rnmpc_verify.sim import closed_loop

    real = closed_loop.simulate

    def short(design, ctrl, **kw):  # noqa: ANN001, ANN003, ANN202
        from rnmpc_verify.sim.closed_loop import SimOptions

        return real(design, ctrl, **{**kw, "options": SimOptions(t_max=3.0)})

    def boom(*a, **k):  # noqa: ANN002, ANN003, ANN202
        raise RuntimeError("plot exploded")

    monkeypatch.setattr(closed_loop, "simulate", short)
    monkeypatch.setattr(plots, "plot_runs", boom)
    code, _, err = _run(["simulate", "--controller", "dva", "-o", str(tmp_path / "run")])
    assert code == 3 and "plot exploded" in err and err.count("\n") == 1
    assert list(tmp_path.iterdir()) == []


def test_temporary_names_are_hidden_siblings(tmp_path: Path) -> None:
    """The probe and the partial directory are created beside DIR (same file system, so the
    final move is a rename) and removed."""
    seen: list[str] = []
    real = tempfile.mkdtemp

    def spy(*a, **k):  # noqa: ANN002, ANN003, ANN202
        path = real(*a, **k)
        seen.append(path)
        return path

    orig = writer.tempfile.mkdtemp
    writer.tempfile.mkdtemp = spy
    try:
        with writer.output_dir(tmp_path / "out", "m.json") as tmp:
            (tmp / "m.json").write_text("1")
    finally:
        writer.tempfile.mkdtemp = orig
    assert seen and all(Path(p).parent == tmp_path and Path(p).name.startswith(".out.") for p in seen)
    assert [p.name for p in tmp_path.iterdir()] == ["out"]


class _FullStream(io.StringIO):
    """Standard output on a full disk: every write fails as /dev/full's does."""

    def write(self, s: str) -> int:
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))


def test_a_full_standard_output_is_one_line_exit_2() -> None:
    """Regression: ``design show > /dev/full`` was an internal error (OSError, exit 3)."""
    err = io.StringIO()
    assert main(["design", "show", "--format", "json"], out=_FullStream(), err=err) == 2
    lines = err.getvalue().splitlines()
    assert lines == ["rnmpc-verify: cannot write the output (standard output or a file): No space left on device"]


@pytest.mark.skipif(not Path("/dev/full").exists(), reason="no /dev/full on this system")
def test_dev_full_as_standard_output_exits_2() -> None:
    """The same through a real process: the shell's ``> /dev/full``."""
    with open("/dev/full", "w") as full:
        got = subprocess.run(
            [sys.executable, "-m", "rnmpc_verify.cli", "design", "show"],
            stdout=full, stderr=subprocess.PIPE, text=True, timeout=300,
        )
    assert got.returncode == 2, got.stderr
    assert got.stderr.count("\n") == 1 and "No space left on device" in got.stderr
