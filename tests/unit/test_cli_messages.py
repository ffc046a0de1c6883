"""Messages and help: every option says what it does, every error names what the user gave and
what to do instead, library warnings become notes, and nothing points outside the repository."""

from __future__ import annotations

import argparse
import io
import json
import warnings
from pathlib import Path

import pytest

import rnmpc_verify.cli as cli
from rnmpc_verify.cli import build_parser, main

ROOT = Path(__file__).resolve().parents[2]


def _run(argv: list[str]) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    return main(argv, out=out, err=err), out.getvalue(), err.getvalue()


def _options(parser: argparse.ArgumentParser, name: str):
    for a in parser._actions:
        if isinstance(a, argparse._SubParsersAction):
            for sub, p in a.choices.items():
                yield from _options(p, f"{name} {sub}")
        elif not isinstance(a, argparse._HelpAction):
            yield name, "/".join(a.option_strings) or a.dest, a.help


def test_every_option_of_every_command_has_help_text() -> None:
    missing = [f"{cmd}: {opt}" for cmd, opt, text in _options(build_parser(), "rnmpc-verify") if not text]
    assert missing == []


@pytest.mark.parametrize("opt", ["--reading", "--format", "--controller"])
def test_the_options_the_issue_names_are_explained(opt: str) -> None:
    command = "simulate" if opt == "--controller" else "check"
    _, out, _ = _run([command, "--help"])
    line = " ".join(out.split())
    assert opt in line
    after = line.split(opt, 2)[-1]
    assert {"literal", "structural"} <= set(after.split()) or "json" in after or "DVA" in after


def test_design_without_an_action_names_the_action() -> None:
    code, out, err = _run(["design"])
    assert code == 2 and out == ""
    assert "name an action (show)" in err and "rnmpc-verify design show" in err and err.count("\n") == 1


def test_row_without_from_says_what_is_missing(tmp_path: Path) -> None:
    code, _, err = _run(["simulate", "--row", "3", "-o", str(tmp_path / "x")])
    assert code == 2 and "--row 3" in err and "add --from DIR" in err
    assert "drop FILE" not in err and "--disturbance" not in err


def test_from_with_a_design_file_names_what_to_drop(tmp_path: Path) -> None:
    code, _, err = _run(
        ["simulate", "some.toml", "--from", str(tmp_path), "--row", "0", "-o", str(tmp_path / "x")]
    )
    assert code == 2 and "drop FILE" in err and "--disturbance" not in err


def test_recheck_of_the_report_document_points_to_evidence(tmp_path: Path) -> None:
    doc = tmp_path / "report.json"
    doc.write_text(json.dumps({"report": {}, "checklist": {}, "schema_version": "1"}))
    code, _, err = _run(["recheck", str(doc)])
    assert code == 2 and str(doc) in err and str(tmp_path / "evidence.json") in err
    assert "report document" in err and err.count("\n") == 1


def test_repair_help_states_its_exit_codes() -> None:
    _, out, _ = _run(["repair", "--help"])
    text = " ".join(out.split())
    assert "exit 0 repaired, 1 no repaired design found" in text
    _, top, _ = _run(["--help"])
    assert "repair: no repaired design was found" in " ".join(top.split())


def test_a_solver_warning_is_a_note_not_a_raw_warning(monkeypatch: pytest.MonkeyPatch) -> None:
    def noisy(args: argparse.Namespace, out: io.StringIO) -> int:
        for _ in range(3):
            warnings.warn(
                "Solution may be inaccurate. Try another solver, adjusting the solver settings,\n"
                "or solve with verbose=True for more information.",
                UserWarning,
                stacklevel=1,
            )
        return 0

    monkeypatch.setattr(cli, "_cmd_check", noisy)
    monkeypatch.setattr(
        cli,
        "COMMANDS",
        tuple(
            c if c.name != "check" else cli.Command("check", c.help, c.add_args, noisy) for c in cli.COMMANDS
        ),
    )
    code, _, err = _run(["check"])
    assert code == 0
    assert err.count("\n") == 1 and err.startswith("rnmpc-verify: note: Solution may be inaccurate")
    assert "re-checked exactly" in err and "UserWarning" not in err


def test_nothing_points_outside_the_repository() -> None:
    files = [
        ROOT / "README.md",
        *(ROOT / "rnmpc_verify").rglob("*.toml"),
        *(ROOT / "rnmpc_verify").rglob("*.py"),
    ]
    bad = [str(f.relative_to(ROOT)) for f in files if "shared/" in f.read_text("utf-8")]
    assert bad == []
