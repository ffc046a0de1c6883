"""Help, ``--version`` and the command table: the CLI says what it checks and how it exits."""

from __future__ import annotations

import argparse
import io

import pytest

from rnmpc_verify import __version__
from rnmpc_verify.cli import COMMANDS, Command, build_parser, main


def _run(argv: list[str]) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    return main(argv, out=out, err=err), out.getvalue(), err.getvalue()


def test_version() -> None:
    assert _run(["--version"]) == (0, f"rnmpc-verify {__version__}\n", "")


def test_top_level_help_says_what_and_exit_codes() -> None:
    code, out, err = _run(["--help"])
    assert code == 0 and err == ""
    assert "`" not in out  # no literal backticks
    for words in (
        "Yu, Qiao & Shen",
        "literal and the structural reading",
        "certificate or counterexample",
        "exit status:",
        "  0 ",
        "  1 ",
        "  2 ",
        "  3 ",
        "--version",
    ):
        assert words in out, words
    for cmd in ("check", "recheck", "report", "simulate", "compare", "design"):
        assert f"    {cmd}" in out


def test_no_command_prints_help_and_exits_2() -> None:
    code, out, _ = _run([])
    assert code == 2 and "exit status:" in out


def test_recheck_help_names_where_evidence_comes_from() -> None:
    code, out, _ = _run(["recheck", "--help"])
    assert code == 0
    text = " ".join(out.split())
    assert "evidence.json written by 'rnmpc-verify report'" in text
    assert "check --format json" in text and "written by check" not in text and "`" not in out


@pytest.mark.parametrize(
    "argv, msg",
    [
        (["check", "--budget", "-1"], "--budget must be > 0"),
        (["check", "--budget", "abc"], "expected a number, got 'abc'"),
        (["compare", "-o", "x", "--seeds", "0"], "--seeds must lie in 1..1000"),
        # every run is kept for the figures: 10**11 seeds ran for ever
        (["compare", "-o", "x", "--seeds", str(10**11)], "--seeds must lie in 1..1000"),
        (["report", "-o", "x", "--seeds", "1.5"], "expected a number"),
    ],
)
def test_budget_and_seeds_checked_once_while_parsing(argv: list[str], msg: str) -> None:
    code, out, err = _run(argv)
    assert code == 2 and out == "" and msg in err and err.count("\n") == 1


def test_adding_a_command_is_one_entry(monkeypatch: pytest.MonkeyPatch) -> None:
    """A command is an argparse function and a handler; nothing else changes."""
    import rnmpc_verify.cli as cli

    def args(p: argparse.ArgumentParser) -> None:
        cli.design_arg(p)
        cli.output_arg(p, "hello.json")

    def handler(ns: argparse.Namespace, out: io.StringIO) -> int:
        out.write(f"hello {ns.file} -> {ns.output}\n")
        return 0

    monkeypatch.setattr(cli, "COMMANDS", (*COMMANDS, Command("hello", "say hello", args, handler)))
    assert "hello" in build_parser().format_help()
    code, out, _ = _run(["hello", "d.toml", "-o", "somewhere"])
    assert (code, out) == (0, "hello d.toml -> somewhere\n")
    code, _, err = _run(["hello", "-o", "/no/such/dir"])  # its -o is checked like the others
    assert code == 2 and "cannot write /no/such/dir" in err


def test_handlers_are_thin() -> None:
    """Each handler is a few lines over API calls (the issue asks for about 15)."""
    import inspect

    for cmd in COMMANDS:
        lines = [
            ln
            for ln in inspect.getsource(cmd.handler).splitlines()
            if ln.strip() and not ln.strip().startswith(("#", '"""', "from ", "import "))
        ]
        assert len(lines) <= 20, (cmd.name, len(lines))
