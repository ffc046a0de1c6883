"""The parser built for one command line (only that command's arguments) parses it as the whole
parser does: the same namespace, the same help, the same usage errors."""

from __future__ import annotations

import contextlib
import io

import pytest

from rnmpc_verify.cli import COMMANDS, build_parser

LINES = [
    ["check"],
    ["check", "--budget", "2", "--format", "json", "--reading", "literal"],
    ["check", "some.toml", "--box", "limits.heave_max=1:2"],
    ["recheck", "doc.json"],
    ["simulate", "--controller", "dva", "-o", "out"],
    ["compare", "--seeds", "3"],
    ["simulate", "--from", "DIR", "--row", "4"],
    ["campaign", "--scenarios", "12", "-o", "c"],
    ["design", "show", "x.toml"],
    ["report", "-o", "r", "--no-sim"],
    ["atlas", "--x", "limits.heave_max=1:2", "--y", "limits.surge_max=10:20", "-o", "a"],
    ["--version"],
    [],
]


def _parse(parser, argv):
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        try:
            return ("ok", vars(parser.parse_args(argv)))
        except SystemExit as exc:
            return ("exit", exc.code, err.getvalue())
        except Exception as exc:  # noqa: BLE001  # the project's usage error, with its message
            return ("raised", type(exc).__name__, str(exc))


@pytest.mark.parametrize("argv", LINES, ids=lambda a: " ".join(a) or "(none)")
def test_the_parser_for_a_line_parses_it_as_the_whole_parser(argv):
    assert _parse(build_parser(argv), argv) == _parse(build_parser(), argv)


@pytest.mark.parametrize(
    "argv",
    [["check", "--no-such-option"], ["check", "--budget", "nan"], ["simulate", "--controller", "x"],
     ["nosuchcommand"], ["design"], ["campaign", "--scenarios"]],
)
def test_usage_errors_are_the_whole_parsers(argv):
    assert _parse(build_parser(argv), argv) == _parse(build_parser(), argv)


@pytest.mark.parametrize("name", sorted({c.name.partition(" ")[0] for c in COMMANDS}))
def test_each_commands_help_is_the_whole_parsers(name):
    argv = [name, "--help"]
    assert _parse(build_parser(argv), argv) == _parse(build_parser(), argv)


def test_the_other_commands_are_left_without_arguments():
    lazy, whole = build_parser(["check"]), build_parser()

    def options(parser, command):
        sub = next(a for a in parser._actions if a.dest == "command")
        return {s for a in sub.choices[command]._actions for s in a.option_strings}

    assert options(lazy, "simulate") == {"-h", "--help"}
    assert options(lazy, "check") == options(whole, "check")
