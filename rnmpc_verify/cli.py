"""``rnmpc-verify``: a thin command-line shell over the Python API.

``main(argv) -> int`` never raises: a user error prints one line on stderr and returns 2; an
unexpected failure prints one line and returns 3 (set ``RNMPC_VERIFY_DEBUG=1`` for the
traceback). Each command's handler only parses, calls the API and prints what it returns.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from typing import Any, Callable, Sequence, TextIO

from .errors import DesignError, RnmpcError

__all__ = ["main", "run", "build_parser"]

EXIT_OK, EXIT_FAIL, EXIT_USAGE, EXIT_INTERNAL = 0, 1, 2, 3


class _Parser(argparse.ArgumentParser):
    """argparse that raises instead of exiting, so main() controls output and exit codes."""

    def error(self, message: str) -> None:  # type: ignore[override]
        raise _UsageError(f"{self.prog}: {message}")


class _UsageError(Exception):
    pass


def _design_arg(p: argparse.ArgumentParser) -> None:
    p.add_argument("file", nargs="?", default=None,
                   help="design file (TOML); default: the embedded preset tase2024")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="rnmpc-verify", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", parser_class=_Parser, metavar="COMMAND")

    design = sub.add_parser("design", help="inspect design files")
    dsub = design.add_subparsers(dest="design_command", parser_class=_Parser, metavar="ACTION")
    show = dsub.add_parser("show", help="print the normalised design with derived quantities")
    _design_arg(show)
    show.add_argument("--format", choices=("text", "json"), default="text")
    show.set_defaults(handler=_cmd_design_show)

    check = sub.add_parser("check", help="check every theorem condition of the paper for a design")
    _design_arg(check)
    check.add_argument("--reading", choices=("literal", "structural", "both"), default="both")
    check.add_argument("--format", choices=("text", "json"), default="text")
    check.add_argument("--budget", type=float, default=None, metavar="SECONDS",
                       help="time budget per for-all condition")
    check.set_defaults(handler=_cmd_check)

    recheck = sub.add_parser("recheck", help="re-verify a certificate or counterexample JSON file")
    recheck.add_argument("evidence", help="evidence JSON written by check")
    recheck.set_defaults(handler=_cmd_recheck)

    sim = sub.add_parser("simulate", help="run one closed loop and write its trajectory and plot")
    _design_arg(sim)
    sim.add_argument("--controller", choices=("rnmpc", "dva"), default="rnmpc")
    sim.add_argument("-o", "--output", required=True, metavar="DIR")
    sim.set_defaults(handler=_cmd_simulate)
    return parser


# --------------------------------------------------------------------------- handlers
# Each handler: (args, stdout) -> exit code. Errors propagate to main() as RnmpcError.

def _cmd_design_show(args: argparse.Namespace, out: TextIO) -> int:
    from .design import load_design

    design = load_design(args.file)
    data = design.to_dict()
    if args.format == "json":
        out.write(json.dumps(data, indent=2) + "\n")
        return EXIT_OK
    out.write(_design_text(data))
    return EXIT_OK


def _design_text(data: dict[str, Any]) -> str:
    import math

    lines = [f"design {data['name']}  ({data['source']})"]
    for section, values in data.items():
        if not isinstance(values, dict):
            continue
        lines.append(f"[{section}]")
        for key, val in values.items():
            shown = val
            if isinstance(val, float) and key.startswith(("pitch", "half_swath", "beam_step")):
                shown = f"{val:.6g} rad ({math.degrees(val):.6g} deg)"
            lines.append(f"  {key:<22} {shown}")
    return "\n".join(lines) + "\n"


def _cmd_check(args: argparse.Namespace, out: TextIO) -> int:
    raise RnmpcError("check is not available yet in this build")


def _cmd_recheck(args: argparse.Namespace, out: TextIO) -> int:
    from .certify.evidence import recheck_file

    results = recheck_file(args.evidence)  # CertificateError (malformed) -> exit 2 in main()
    for r in results:
        name = f" {r.problem}" if r.problem else ""
        where = f" at {r.where}" if r.where and r.where != "$" else ""
        out.write(f"{r.status:<8} {r.kind} ({r.method}){name}{where}: {r.message}\n")
    n_fail = sum(not r.ok for r in results)
    n_ver = sum(r.status == "verified" for r in results)
    out.write(f"{n_ver} verified, {n_fail} failed, {len(results) - n_ver - n_fail} skipped "
              "(sampling evidence)\n")
    return EXIT_FAIL if n_fail else EXIT_OK


def _cmd_simulate(args: argparse.Namespace, out: TextIO) -> int:
    raise RnmpcError("simulate is not available yet in this build")


# --------------------------------------------------------------------------- entry points

def main(argv: Sequence[str] | None = None, out: TextIO | None = None,
         err: TextIO | None = None) -> int:
    out = out or sys.stdout
    err = err or sys.stderr
    try:
        args = build_parser().parse_args(list(sys.argv[1:] if argv is None else argv))
        handler: Callable[[argparse.Namespace, TextIO], int] | None = getattr(args, "handler", None)
        if handler is None:
            build_parser().print_help(out)
            return EXIT_USAGE
        return handler(args, out)
    except _UsageError as exc:
        err.write(f"{exc}\n")
        return EXIT_USAGE
    except DesignError as exc:
        err.write(f"rnmpc-verify: design error: {exc}\n")
        return EXIT_USAGE
    except RnmpcError as exc:
        err.write(f"rnmpc-verify: error: {exc}\n")
        return EXIT_USAGE
    except KeyboardInterrupt:
        err.write("rnmpc-verify: interrupted\n")
        return 130
    except Exception as exc:  # noqa: BLE001 - the CLI promises no traceback
        if os.environ.get("RNMPC_VERIFY_DEBUG"):
            raise
        err.write(f"rnmpc-verify: internal error: {type(exc).__name__}: {exc} "
                  "(set RNMPC_VERIFY_DEBUG=1 for the traceback)\n")
        return EXIT_INTERNAL


def run() -> None:
    """Console-script entry point."""
    sys.exit(main())


if __name__ == "__main__":
    run()
